"""The hull as an exact geometric primitive, for the formats that have them (SDF, MJCF): the
parametric shapes' volumes then match the analysis' closed forms exactly, where a mesh would be faceted."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from studio.vehicle.design import Hull

__all__ = ["HullPrimitive", "hull_primitive"]


@dataclass(frozen=True)
class HullPrimitive:
    """A hull shape in body axes, centred on ``Hull.centre_m``. Lengths in m.

    ``ellipsoid``/``sphere``: ``semi_axes_m`` along x, y, z. ``capsule`` (a cylinder with hemispherical
    ends) and ``cylinder`` (flat ends) lie along the body's x axis with ``radius_m``; ``straight_m`` is
    the length of the straight part (a capsule's overall length less its diameter).
    """

    kind: Literal["sphere", "ellipsoid", "capsule", "cylinder"]
    semi_axes_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius_m: float = 0.0
    straight_m: float = 0.0


def hull_primitive(hull: Hull) -> HullPrimitive | None:
    """Return the hull's exact primitive, or None for a mesh or Myring hull (no primitive has its shape)."""
    axes = hull.semi_axes_m
    if axes is not None:
        return HullPrimitive("sphere" if hull.shape == "sphere" else "ellipsoid", semi_axes_m=axes)
    if hull.shape == "cylinder" and hull.length_m is not None and hull.diameter_m is not None:
        radius = hull.diameter_m / 2.0
        if hull.ends == "rounded":
            return HullPrimitive("capsule", radius_m=radius, straight_m=hull.length_m - hull.diameter_m)
        return HullPrimitive("cylinder", radius_m=radius, straight_m=hull.length_m)
    return None

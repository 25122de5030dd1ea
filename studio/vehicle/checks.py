"""Checks of a design against its hull: thrusters mounted on or outside it, plausible scale.

These need the hull geometry, so they live beside the design rather than in its dataclasses. The
YAML loader and the studio run them before accepting a design.
"""

from __future__ import annotations

import numpy as np
import trimesh

from studio.errors import DesignError, position_text
from studio.geometry import mesh_queries
from studio.vehicle.design import Design

__all__ = ["INSIDE_TOLERANCE_M", "check_design", "depth_inside_hull_m", "off_hull_limit_m", "stranded"]

#: A thruster may sit this far below the hull surface (mounting tolerance, mesh faceting).
INSIDE_TOLERANCE_M = 0.002
#: Thrusters farther than this many hull sizes from the hull are taken for a unit mistake.
FAR_FACTOR = 10.0
#: A thruster's duct reaches about half its propeller diameter from its axis; a mounting bracket bridges a
#: quarter diameter more. Beyond that the thruster no longer touches its hull.
DUCT_REACH_OF_D = 0.5
BRACKET_OF_D = 0.25


def off_hull_limit_m(propeller_diameter_m: float, standoff_m: float = 0.0) -> float:
    """Return the stand-off (m) beyond which a thruster of ``propeller_diameter_m`` hangs off its hull.

    Judged against the thruster itself: its duct reaches D/2 from its axis and a bracket bridges D/4 more,
    or the stand-off ``standoff_m`` it was designed with when that is larger (a thruster on a pylon keeps
    its pylon): limit = max(standoff, D/2) + D/4. For a T200 (D = 76 mm) on the hull: 57 mm.
    """
    return (
        max(float(standoff_m), DUCT_REACH_OF_D * propeller_diameter_m) + BRACKET_OF_D * propeller_diameter_m
    )


def stranded(
    design: Design, old_offsets_m: np.ndarray, new_offsets_m: np.ndarray
) -> tuple[tuple[str, float], ...]:
    """Return (name, new stand-off m) of each external thruster a new hull leaves hanging: farther off it
    than ``off_hull_limit_m`` of its own propeller diameter and the stand-off it had on the old hull.

    ``old_offsets_m`` and ``new_offsets_m`` are each thruster's stand-off from the old and new hull
    surfaces (m, + outside), in the design's order.
    """
    from studio.vehicle.jets import propeller_diameters

    diameters = propeller_diameters(design)
    return tuple(
        (t.name, float(new))
        for t, d, old, new in zip(design.thrusters, diameters, old_offsets_m, new_offsets_m)
        if t.mount == "external" and new > off_hull_limit_m(float(d), float(old))
    )


def depth_inside_hull_m(mesh: trimesh.Trimesh, points_m: np.ndarray) -> np.ndarray:
    """Return how deep each point lies inside the hull (m; ≤ 0 when on or outside it)."""
    return mesh_queries.signed_distance(mesh, np.asarray(points_m, dtype=float))


def check_design(design: Design) -> None:
    """Raise DesignError if a thruster is inside the hull or implausibly far from it."""
    from studio.vehicle.analysis import vehicle_hull

    hull = vehicle_hull(design)
    size = float(hull.extents_m.max())
    positions = np.array([t.position_m for t in design.thrusters], dtype=float)
    distance = np.linalg.norm(positions - hull.centroid_m, axis=1)
    far = [i for i, d in enumerate(distance) if d > FAR_FACTOR * size]
    if far:
        i = far[0]
        d = float(distance[i])
        raise DesignError(
            f"thrusters[{i}].position_m",
            f"thruster {design.thrusters[i].name!r} is {d:.4g} m from the hull centre, {d / size:.0f}× the hull's "
            f"size ({size:.3g} m){_also(design, far[1:], distance, 'm', 1.0)}; positions are in metres — is this in "
            "millimetres?",
        )
    depth = depth_inside_hull_m(hull.mesh, positions)
    inside = [
        i
        for i, dep in enumerate(depth)
        if dep > INSIDE_TOLERANCE_M and design.thrusters[i].mount == "external"
    ]
    if inside:
        i = inside[0]
        raise DesignError(
            f"thrusters[{i}].position_m",
            f"thruster {design.thrusters[i].name!r} at {position_text(design.thrusters[i].position_m)} is inside "
            "the hull: it sits "
            f"{depth[i] * 1e3:.1f} mm below its surface{_also(design, inside[1:], depth, 'mm', 1e3)}; external "
            "thrusters mount on or outside the hull (a thruster in a tunnel through the hull takes mount: tunnel)",
        )


def _also(design: Design, others: list[int], values: np.ndarray, unit: str, scale: float) -> str:
    """Name every further offender: "; also 'v-top-front' (3.1 mm), 'v-top-aft' (2.9 mm)"."""
    if not others:
        return ""
    named = ", ".join(f"{design.thrusters[j].name!r} ({values[j] * scale:.3g} {unit})" for j in others)
    return f"; also {named}"

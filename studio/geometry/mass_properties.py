"""Combine a uniform-density hull and point masses into mass, centre of gravity and inertia.

The hull is a homogeneous solid whose density is its mass over its enclosed volume; its inertia comes
from trimesh's polyhedral integration (Eberly, "Polyhedral Mass Properties", 2002), which trimesh
returns about the hull's own centre of mass. Point masses (batteries, thrusters, electronics) have no
inertia of their own. Everything is moved to the common centre of gravity with the parallel-axis
(Huygens–Steiner) theorem, I_o = I_c + m·(|d|²·1 − d·dᵀ) (Fossen 2021, Ch. 3).

The inertia tensor uses the sign convention of Fossen 2021, Ch. 3: positive moments on the diagonal,
products of inertia entering with a minus sign (I[0, 1] = −∫x·y dm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import ArrayLike, NDArray

from studio.errors import DesignError


@dataclass(frozen=True, eq=False)
class MassProperties:
    """Mass, centre of gravity and inertia of the whole vehicle in body coordinates.

    The arrays are read-only copies so a result can be shared without being changed behind its back.
    """

    mass_kg: float
    """Total mass in kg."""
    centre_of_gravity_m: NDArray[np.float64]
    """(3,) float: centre of gravity in body coordinates, metres."""
    inertia_about_cg_kg_m2: NDArray[np.float64]
    """(3, 3) float: inertia tensor about the centre of gravity, body axes, kg·m²."""

    def __post_init__(self) -> None:
        centre = _frozen_array(self.centre_of_gravity_m, (3,), "centre_of_gravity_m")
        inertia = _frozen_array(self.inertia_about_cg_kg_m2, (3, 3), "inertia_about_cg_kg_m2")
        object.__setattr__(self, "mass_kg", float(self.mass_kg))
        object.__setattr__(self, "centre_of_gravity_m", centre)
        object.__setattr__(self, "inertia_about_cg_kg_m2", inertia)


def distributed_mass_properties(
    hull: trimesh.Trimesh,
    hull_mass_kg: float,
    point_masses_kg: ArrayLike,
    point_positions_m: ArrayLike,
) -> MassProperties:
    """Return the mass properties of a uniform-density hull plus point masses.

    Parameters
    ----------
    hull : trimesh.Trimesh
        Closed hull with outward normals, vertices in metres (body frame); it is not modified.
    hull_mass_kg : float
        Mass of the hull solid in kg, spread uniformly through its volume (>= 0).
    point_masses_kg : (K,) float
        Point masses in kg (>= 0); K may be 0.
    point_positions_m : (K, 3) float
        Positions of the point masses in body coordinates, metres.

    Returns
    -------
    MassProperties
        Total mass, centre of gravity and inertia about the centre of gravity.
    """
    if not hull.is_volume:
        raise DesignError(
            "hull",
            "mesh must be one closed, consistently wound solid with positive volume for mass properties; "
            "load it through studio.geometry.load_hull_mesh",
        )
    hull_mass = float(hull_mass_kg)
    if not (math.isfinite(hull_mass) and hull_mass >= 0.0):
        raise DesignError("hull_mass_kg", f"must be a finite mass >= 0 kg, got {hull_mass_kg!r}")
    masses, positions = _require_point_masses(point_masses_kg, point_positions_m)
    total_kg = hull_mass + float(masses.sum())
    if not total_kg > 0.0:
        raise DesignError("hull_mass_kg", "the hull and point masses together must weigh more than 0 kg")

    # trimesh.triangles.mass_properties works on a copy of the triangles, so unlike setting
    # hull.density it leaves the caller's mesh (and its cached properties) untouched.
    hull_props = trimesh.triangles.mass_properties(hull.triangles, density=hull_mass / hull.volume)
    hull_centre = np.asarray(hull_props.center_mass, dtype=np.float64)
    centre = (hull_mass * hull_centre + masses @ positions) / total_kg

    inertia = np.asarray(hull_props.inertia, dtype=np.float64) + _steiner(hull_mass, hull_centre - centre)
    for mass, position in zip(masses, positions, strict=True):
        inertia = inertia + _steiner(float(mass), position - centre)
    # The integrals are symmetric in exact arithmetic; symmetrising removes round-off asymmetry.
    return MassProperties(total_kg, centre, 0.5 * (inertia + inertia.T))


def inertia_about_point(props: MassProperties, point_m: ArrayLike) -> NDArray[np.float64]:
    """Return the inertia tensor about a point, with axes parallel to the body axes.

    Parameters
    ----------
    props : MassProperties
        Mass properties with inertia about the centre of gravity.
    point_m : (3,) float
        Reference point in body coordinates, metres (for example the body origin).

    Returns
    -------
    (3, 3) float
        Inertia about ``point_m`` in kg·m², by the parallel-axis theorem.
    """
    point = np.asarray(point_m, dtype=np.float64)
    if point.shape != (3,) or not np.isfinite(point).all():
        raise DesignError("point_m", f"must be a finite (3,) position in metres, got shape {point.shape}")
    return props.inertia_about_cg_kg_m2 + _steiner(props.mass_kg, props.centre_of_gravity_m - point)


def _steiner(mass_kg: float, offset_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return m·(|d|²·1 − d·dᵀ), the inertia a mass at offset d adds about the origin of d."""
    return mass_kg * (float(offset_m @ offset_m) * np.eye(3) - np.outer(offset_m, offset_m))


def _require_point_masses(
    point_masses_kg: ArrayLike, point_positions_m: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the point masses and positions as float arrays, or raise naming the bad argument."""
    masses = np.asarray(point_masses_kg, dtype=np.float64)
    positions = np.asarray(point_positions_m, dtype=np.float64)
    if masses.ndim != 1:
        raise DesignError("point_masses_kg", f"must have shape (K,), got {masses.shape}")
    if masses.size == 0 and positions.size == 0:
        positions = positions.reshape(0, 3)
    if positions.shape != (masses.size, 3):
        raise DesignError(
            "point_positions_m",
            f"must have shape ({masses.size}, 3) to match point_masses_kg, got {positions.shape}",
        )
    if not (np.isfinite(masses).all() and (masses >= 0.0).all()):
        raise DesignError("point_masses_kg", f"must be finite masses >= 0 kg, got {masses.tolist()}")
    if not np.isfinite(positions).all():
        raise DesignError("point_positions_m", "must be finite positions in metres")
    return masses, positions


def _frozen_array(value: ArrayLike, shape: tuple[int, ...], name: str) -> NDArray[np.float64]:
    """Return a read-only float copy of ``value``, or raise if its shape is not ``shape``."""
    array = np.array(value, dtype=np.float64)
    if array.shape != shape:
        raise DesignError(name, f"must have shape {shape}, got {array.shape}")
    array.setflags(write=False)
    return array

"""Build parametric hull meshes and their analytic volumes and projected areas.

Every mesh is centred on its volume centroid at the origin, with its axis of symmetry along body x
(x forward, y starboard, z down; Fossen 2021, Ch. 2). The analytic twins let tests and the design
core check a mesh against the shape it is meant to be.

Shapes and the function that builds them:

* ``"oval"`` – tri-axial ellipsoid, semi-axes ``(a, b, c)`` along ``(x, y, z)``: :func:`ellipsoid_mesh`;
* ``"sphere"`` – ``a = b = c``: :func:`ellipsoid_mesh`;
* ``"saucer"`` – oblate spheroid, ``a = b > c``: :func:`ellipsoid_mesh`;
* ``"cylinder"`` – capsule (``ends="rounded"``) or plain cylinder (``ends="flat"``): :func:`cylinder_mesh`.
"""

from __future__ import annotations

import math
from typing import Literal, get_args

import numpy as np
import trimesh
from numpy.typing import NDArray

from studio.errors import DesignError

CylinderEnds = Literal["rounded", "flat"]

# Rotating +z onto +x (a right-hand quarter turn about +y) puts trimesh's z-axis primitives on body x.
_Z_TO_X = trimesh.transformations.rotation_matrix(math.pi / 2.0, [0.0, 1.0, 0.0])

# Subdivision 7 already has 327 680 faces, far beyond what a browser view or mass properties need.
_MAX_SUBDIVISIONS = 6
_MIN_SECTIONS = 8


def _require_positive_length(name: str, value: float) -> float:
    """Return ``value`` as a float, or raise if it is not a positive finite length in metres."""
    number = float(value)
    if not (math.isfinite(number) and number > 0.0):
        raise DesignError(name, f"must be a positive finite length in metres, got {value!r}")
    return number


def _require_semi_axes(semi_axes_m: tuple[float, float, float]) -> tuple[float, float, float]:
    """Return the three semi-axes as floats, or raise naming the first bad one."""
    if len(semi_axes_m) != 3:
        raise DesignError("semi_axes_m", f"must hold 3 semi-axes (a, b, c), got {len(semi_axes_m)}")
    a, b, c = (_require_positive_length(f"semi_axes_m[{i}]", s) for i, s in enumerate(semi_axes_m))
    return a, b, c


def _require_ends(ends: str) -> CylinderEnds:
    """Return ``ends`` if it is a known end style, else raise listing the allowed ones."""
    allowed = get_args(CylinderEnds)
    if ends not in allowed:
        raise DesignError("ends", f"must be one of {allowed}, got {ends!r}")
    return ends  # type: ignore[return-value]


def _require_cylinder(length_m: float, diameter_m: float, ends: str) -> tuple[float, float, CylinderEnds]:
    """Validate cylinder arguments; a capsule cannot be shorter than its two hemispheres."""
    length = _require_positive_length("length_m", length_m)
    diameter = _require_positive_length("diameter_m", diameter_m)
    style = _require_ends(ends)
    if style == "rounded" and length < diameter:
        raise DesignError(
            "length_m",
            f"a rounded cylinder needs length_m >= diameter_m (the two hemispherical ends), "
            f"got length_m={length!r} < diameter_m={diameter!r}",
        )
    return length, diameter, style


def ellipsoid_mesh(semi_axes_m: tuple[float, float, float], *, subdivisions: int = 4) -> trimesh.Trimesh:
    """Build a watertight tri-axial ellipsoid mesh centred at the origin.

    Parameters
    ----------
    semi_axes_m : (3,) float
        Semi-axes ``(a, b, c)`` along body ``(x, y, z)`` in metres.
    subdivisions : int
        Icosphere subdivision level, 0–6; level 4 gives 5 120 faces.

    Returns
    -------
    trimesh.Trimesh
        Ellipsoid with outward normals and vertices on the analytic surface.
    """
    a, b, c = _require_semi_axes(semi_axes_m)
    if not (isinstance(subdivisions, int | np.integer) and 0 <= subdivisions <= _MAX_SUBDIVISIONS):
        raise DesignError(
            "subdivisions", f"must be an integer in 0..{_MAX_SUBDIVISIONS}, got {subdivisions!r}"
        )
    # An icosphere is used rather than a UV sphere because its nearly uniform triangles converge faster
    # in volume per face: at subdivision 4 (5 120 faces) it is 0.22 % under 4/3·π·r³, whereas a UV sphere
    # with 4 224 faces is 0.54 % under and one with 7 680 faces still 0.30 % under. Scaling by (a, b, c)
    # is affine, so the ellipsoid keeps exactly the sphere's relative volume error.
    mesh = trimesh.creation.icosphere(subdivisions=int(subdivisions), radius=1.0)
    mesh.apply_scale([a, b, c])
    return mesh


def cylinder_mesh(
    length_m: float, diameter_m: float, *, ends: CylinderEnds, sections: int = 64
) -> trimesh.Trimesh:
    """Build a watertight cylinder along body x, centred at the origin.

    Parameters
    ----------
    length_m : float
        Overall length along x in metres, hemispherical ends included when ``ends="rounded"``.
    diameter_m : float
        Diameter in metres.
    ends : {"rounded", "flat"}
        ``"rounded"`` gives a capsule, ``"flat"`` a plain cylinder with flat end caps.
    sections : int
        Number of facets around the circumference (at least 8).

    Returns
    -------
    trimesh.Trimesh
        Cylinder with outward normals.
    """
    length, diameter, style = _require_cylinder(length_m, diameter_m, ends)
    if not (isinstance(sections, int | np.integer) and sections >= _MIN_SECTIONS):
        raise DesignError("sections", f"must be an integer >= {_MIN_SECTIONS}, got {sections!r}")
    radius = diameter / 2.0
    if style == "rounded":
        # trimesh's capsule height is the distance between the hemisphere centres, not the overall length.
        # Half as many latitude rings as longitude sections keeps the facets on the ends roughly square.
        mesh = trimesh.creation.capsule(
            height=length - diameter, radius=radius, count=[max(int(sections) // 2, 4), int(sections)]
        )
    else:
        mesh = trimesh.creation.cylinder(radius=radius, height=length, sections=int(sections))
    mesh.apply_transform(_Z_TO_X)
    return mesh


def ellipsoid_volume_m3(semi_axes_m: tuple[float, float, float]) -> float:
    """Return the volume 4/3·π·a·b·c of an ellipsoid with semi-axes ``(a, b, c)`` in metres."""
    a, b, c = _require_semi_axes(semi_axes_m)
    return 4.0 / 3.0 * math.pi * a * b * c


def cylinder_volume_m3(length_m: float, diameter_m: float, ends: CylinderEnds) -> float:
    """Return the volume of a flat cylinder (π·r²·L) or capsule (π·r²·(L − 2r) + 4/3·π·r³)."""
    length, diameter, style = _require_cylinder(length_m, diameter_m, ends)
    radius = diameter / 2.0
    if style == "rounded":
        return math.pi * radius**2 * (length - diameter) + 4.0 / 3.0 * math.pi * radius**3
    return math.pi * radius**2 * length


def ellipsoid_projected_areas_m2(semi_axes_m: tuple[float, float, float]) -> NDArray[np.float64]:
    """Return the shadow areas of an ellipsoid seen along body x, y and z.

    Parameters
    ----------
    semi_axes_m : (3,) float
        Semi-axes ``(a, b, c)`` along body ``(x, y, z)`` in metres.

    Returns
    -------
    (3,) float
        ``[π·b·c, π·a·c, π·a·b]`` in m²: the frontal, side and top areas.
    """
    a, b, c = _require_semi_axes(semi_axes_m)
    return math.pi * np.array([b * c, a * c, a * b])


def cylinder_projected_areas_m2(
    length_m: float, diameter_m: float, ends: CylinderEnds
) -> NDArray[np.float64]:
    """Return the shadow areas of a cylinder along body x seen along body x, y and z.

    Parameters
    ----------
    length_m : float
        Overall length along x in metres, hemispherical ends included when rounded.
    diameter_m : float
        Diameter in metres.
    ends : {"rounded", "flat"}
        End style.

    Returns
    -------
    (3,) float
        Frontal area π·r², and the side and top areas (equal by symmetry): L·d when flat,
        (L − d)·d + π·r² when rounded (a rectangle between two half-discs), in m².
    """
    length, diameter, style = _require_cylinder(length_m, diameter_m, ends)
    radius = diameter / 2.0
    frontal = math.pi * radius**2
    side = (length - diameter) * diameter + frontal if style == "rounded" else length * diameter
    return np.array([frontal, side, side])

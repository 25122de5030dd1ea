"""Added mass of a hull: Lamb's ellipsoid, a boundary-element table for cylinders, documented estimates.

Sources
-------
- Lamb, H. (1932), *Hydrodynamics*, 6th ed., §§114–115: translation and rotation of an ellipsoid in
  an ideal fluid.
- ``studio/data/cylinder_added_mass.json``: converged boundary-element solutions (Capytaine, see
  :mod:`studio.physics.bem`) for cylinders with flat and hemispherical ends, written and checked by
  ``tools/make_cylinder_added_mass.py``; read here without Capytaine.
- Fossen, T. I. (2021), *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed., §6.3
  (added mass, SNAME notation) and the prolate-spheroid closed form (Imlay 1961) used as a check.
- Newman, J. N. (1977), *Marine Hydrodynamics*, §4.13: strip theory, 2-D added mass of a circle ρπR².

Sign convention: the added-mass matrix A = diag(−X_udot, −Y_vdot, −Z_wdot, −K_pdot, −M_qdot, −N_rdot)
is positive definite; the SNAME derivatives (X_udot, ...) are negative.
"""

from __future__ import annotations

import functools
import json
import math
from importlib import resources
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.special import elliprd

__all__ = [
    "ADDED_MASS_NAMES",
    "CYLINDER_TABLE_FILE",
    "cylinder_added_mass",
    "cylinder_added_mass_strip",
    "cylinder_table",
    "cylinder_table_range",
    "ellipsoid_added_mass",
    "lamb_coefficients",
]

#: The cylinder table, inside the package (``studio/data/``).
CYLINDER_TABLE_FILE = "cylinder_added_mass.json"

#: SNAME names of the diagonal added-mass derivatives, in ν order [u v w p q r].
ADDED_MASS_NAMES: tuple[str, ...] = ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot")


def lamb_coefficients(semi_axes_m: tuple[float, float, float]) -> tuple[float, float, float]:
    """Return Lamb's (α₀, β₀, γ₀) for an ellipsoid with semi-axes a (x), b (y), c (z).

    α₀ = abc·∫₀^∞ dλ / ((a²+λ)·Δ), Δ = √((a²+λ)(b²+λ)(c²+λ)) (Lamb §114), which is
    (2/3)·abc·R_D(b², c², a²) in Carlson's symmetric form; β₀ and γ₀ follow cyclically.
    They sum to 2; a sphere has 2/3 each.
    """
    a, b, c = (float(s) for s in semi_axes_m)
    if min(a, b, c) <= 0.0 or not all(map(math.isfinite, (a, b, c))):
        raise ValueError(f"semi_axes_m must be positive and finite, got {semi_axes_m}")
    a2, b2, c2 = a * a, b * b, c * c
    k = 2.0 / 3.0 * a * b * c
    return (k * elliprd(b2, c2, a2), k * elliprd(c2, a2, b2), k * elliprd(a2, b2, c2))


def _rotational_term(p2: float, q2: float, g_p: float, g_q: float) -> float:
    """Return Lamb's rotational factor (p²−q²)²(g_q−g_p) / (2(p²−q²) + (p²+q²)(g_p−g_q)).

    For rotation about the axis normal to the p–q plane (Lamb §115). The factor vanishes as p → q
    (a body of revolution spinning about its axis displaces no fluid); the limit is taken explicitly
    because the expression is 0/0 there.
    """
    d = p2 - q2
    if abs(d) <= 1e-12 * (p2 + q2):
        return 0.0
    return d * d * (g_q - g_p) / (2.0 * d + (p2 + q2) * (g_p - g_q))


def ellipsoid_added_mass(semi_axes_m: tuple[float, float, float], rho_kg_m3: float) -> np.ndarray:
    """Return the (6, 6) added-mass matrix of a tri-axial ellipsoid about its centre.

    Translation: A₁₁ = α₀/(2−α₀)·ρV (cyclic). Rotation about x:
    A₄₄ = (ρV/5)·(b²−c²)²(γ₀−β₀) / (2(b²−c²) + (b²+c²)(β₀−γ₀)) (Lamb §115, cyclic for y and z).
    The matrix is diagonal because the ellipsoid has three planes of symmetry.
    """
    a, b, c = semi_axes_m
    alpha, beta, gamma = lamb_coefficients(semi_axes_m)
    rho_v = rho_kg_m3 * 4.0 / 3.0 * math.pi * a * b * c
    a2, b2, c2 = a * a, b * b, c * c
    diag = (
        alpha / (2.0 - alpha) * rho_v,
        beta / (2.0 - beta) * rho_v,
        gamma / (2.0 - gamma) * rho_v,
        rho_v / 5.0 * _rotational_term(b2, c2, beta, gamma),
        rho_v / 5.0 * _rotational_term(c2, a2, gamma, alpha),
        rho_v / 5.0 * _rotational_term(a2, b2, alpha, beta),
    )
    return np.diag(np.abs(diag))


def cylinder_added_mass_strip(
    length_m: float, diameter_m: float, *, rounded_ends: bool, rho_kg_m3: float
) -> np.ndarray:
    """Return a documented (6, 6) added-mass estimate for a cylinder along body x (outside the table).

    No closed form exists, so this is an engineering estimate — against the boundary-element table it is
    −15 % in surge, +13 % in sway and +66 % in pitch/yaw on the 0.5 × 0.2 m capsule (−33 %, +33 %, +114 %
    on the 0.4333 × 0.2 m flat cylinder), so it only serves beyond the table's L/D range (long slender
    cylinders, where strip theory improves):

    - sway, heave, pitch, yaw: strip theory (Newman §4.13) — a circle's 2-D added mass ρπR² per unit
      length integrated over the straight part (ρπR²·L_s and ρπR²·L_s³/12), plus for rounded ends a
      sphere's ½ρ(4/3)πR³ placed at the two end centres (with its parallel-axis share in pitch/yaw);
    - surge: Lamb's axial coefficient of the prolate spheroid with the same overall length and
      diameter, times ρ times the cylinder's own volume (flat ends push more fluid than a spheroid;
      the estimate is low for short, flat-ended cylinders);
    - roll: zero — a circular section spinning about its axis carries no potential flow.
    """
    if length_m <= 0.0 or diameter_m <= 0.0:
        raise ValueError(f"length_m and diameter_m must be positive, got {length_m}, {diameter_m}")
    r = diameter_m / 2.0
    straight = max(length_m - 2.0 * r, 0.0) if rounded_ends else length_m
    volume = math.pi * r * r * straight + (4.0 / 3.0 * math.pi * r**3 if rounded_ends else 0.0)
    strip = rho_kg_m3 * math.pi * r * r
    a_cross = strip * straight
    a_rot = strip * straight**3 / 12.0
    if rounded_ends:
        sphere_half = 0.5 * rho_kg_m3 * 4.0 / 3.0 * math.pi * r**3  # two hemispheres = one sphere
        arm = straight / 2.0 + 3.0 * r / 8.0  # centroid of a hemisphere sits 3R/8 from its base
        a_cross += sphere_half
        a_rot += sphere_half * arm * arm
    half_len = max(length_m / 2.0, r)
    alpha, _, _ = lamb_coefficients((half_len, r, r))
    a_surge = alpha / (2.0 - alpha) * rho_kg_m3 * volume
    return np.diag([a_surge, a_cross, a_cross, 0.0, a_rot, a_rot])


@functools.cache
def cylinder_table() -> dict[str, Any]:
    """Return the shipped cylinder table (parsed JSON, see ``tools/make_cylinder_added_mass.py``)."""
    text = (resources.files("studio") / "data" / CYLINDER_TABLE_FILE).read_text(encoding="utf-8")
    return json.loads(text)


@functools.cache
def _cylinder_splines(ends: str) -> tuple[CubicSpline, CubicSpline, CubicSpline]:
    rows = cylinder_table()["table"][ends]
    x = np.log([row["length_over_diameter"] for row in rows])
    return tuple(CubicSpline(x, [row[name] for row in rows]) for name in ("surge", "sway", "pitch"))  # type: ignore[return-value]


def cylinder_table_range(*, rounded_ends: bool) -> tuple[float, float]:
    """Return the (lowest, highest) L/D the cylinder table covers for this end style."""
    lo, hi = cylinder_table()["length_over_diameter_range"]["rounded" if rounded_ends else "flat"]
    return float(lo), float(hi)


def cylinder_added_mass(
    length_m: float, diameter_m: float, *, rounded_ends: bool, rho_kg_m3: float
) -> np.ndarray:
    """Return the (6, 6) added mass of a cylinder along body x about its centre, from the BEM table.

    A cubic spline in ln(L/D) through converged boundary-element coefficients (surge A₁₁/(ρV), sway and
    heave A₂₂/(ρV), pitch and yaw A₅₅/(ρVL²); roll 0 for a body of revolution), within 2 % of fresh
    solves between the grid points (tests/test_bem.py). ``length_m`` is the overall length, hemispheres
    included for rounded ends.

    Raises
    ------
    ValueError
        If L/D is outside :func:`cylinder_table_range`; :func:`cylinder_added_mass_strip` is the
        documented estimate there.
    """
    if length_m <= 0.0 or diameter_m <= 0.0:
        raise ValueError(f"length_m and diameter_m must be positive, got {length_m}, {diameter_m}")
    ratio = length_m / diameter_m
    lo, hi = cylinder_table_range(rounded_ends=rounded_ends)
    # A hair of slack for an L/D that is the end of the range up to rounding (1.0 for a sphere-capsule).
    if not lo * (1.0 - 1e-9) <= ratio <= hi * (1.0 + 1e-9):
        raise ValueError(f"L/D = {ratio:.4g} is outside the cylinder table's {lo:g}…{hi:g}")
    surge, sway, pitch = (
        float(s(math.log(min(max(ratio, lo), hi))))
        for s in _cylinder_splines("rounded" if rounded_ends else "flat")
    )
    r = diameter_m / 2.0
    if rounded_ends:
        volume = math.pi * r * r * (length_m - diameter_m) + 4.0 / 3.0 * math.pi * r**3
    else:
        volume = math.pi * r * r * length_m
    rho_v = rho_kg_m3 * volume
    rot = max(pitch, 0.0) * rho_v * length_m * length_m
    return np.diag([surge * rho_v, sway * rho_v, sway * rho_v, 0.0, rot, rot])

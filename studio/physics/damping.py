"""Default damping and lift/drag estimates from hull geometry.

These are documented engineering estimates for a design study; a preset or a designer overrides any
coefficient with a measured or CFD value (the paper's vehicle does, for surge).

Sources
-------
- Hoerner, S. F. (1965), *Fluid-Dynamic Drag*, ch. 3 and 6: sphere C_D ≈ 0.47 and disc ≈ 1.17 at
  subcritical Reynolds numbers; streamlined bodies of revolution
  C_D,frontal = C_f·(3·l/d + 4.5·(d/l)^½ + 21·(d/l)²); cross-flow drag of a circular section ≈ 1.2.
- Hoerner's cylinder data as tabulated in White, F. M., *Fluid Mechanics* (Tables 7.2 and 7.3, Re ≈ 10⁵)
  and the *Aeronautical Engineer's Data Book* (Fig. 5.13b): a flat-faced cylinder in axial flow,
  C_D on the frontal area = 1.15, 0.90, 0.85, 0.87, 0.99 at L/D = 0.5, 1, 2, 4, 8 (the disc's 1.17 at 0);
  a finite cylinder in cross flow, C_D on L·D = 0.63, 0.68, 0.74, 0.82, 0.90, 0.98, 1.20 at
  L/D = 1, 2, 5, 10, 20, 40, ∞ (the tip flow around the ends relieves the short ones).
- ITTC 1957 friction line C_f = 0.075 / (log₁₀Re − 2)².
- Fossen 2021, §6.4 (linear + quadratic damping, SNAME names) and the time-constant approach of his
  MSS/PythonVehicleSimulator models for linear damping (T = 20 s in translation, 5 s in rotation here).

Sign convention: D(ν) = −diag(X_u, ...) − diag(X_u|u|·|u|, ...) with X_u, X_u|u| ≤ 0 (Fossen).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "CROSS_FLOW_DRAG_TABLE",
    "FLAT_CYLINDER_AXIAL_DRAG_TABLE",
    "LINEAR_DAMPING_NAMES",
    "QUADRATIC_DAMPING_NAMES",
    "body_drag_coefficient",
    "cylinder_axial_drag_coefficient",
    "cylinder_cross_flow_drag_coefficient",
    "linear_damping_from_time_constants",
    "paper_lift_drag_ratios",
    "rotational_quadratic_damping",
    "stall_angle_deg",
    "translational_quadratic_damping",
]

LINEAR_DAMPING_NAMES: tuple[str, ...] = ("X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r")
QUADRATIC_DAMPING_NAMES: tuple[str, ...] = ("X_u|u|", "Y_v|v|", "Z_w|w|", "K_p|p|", "M_q|q|", "N_r|r|")

SPHERE_DRAG = 0.47
DISC_DRAG = 1.17
CROSS_FLOW_DRAG = 1.2
#: Flat-faced cylinder in axial flow: (L/D, C_D on the frontal area) — Hoerner via White, Table 7.3.
FLAT_CYLINDER_AXIAL_DRAG_TABLE: tuple[tuple[float, float], ...] = (
    (0.0, DISC_DRAG),
    (0.5, 1.15),
    (1.0, 0.90),
    (2.0, 0.85),
    (4.0, 0.87),
    (8.0, 0.99),
)
#: Finite circular cylinder in cross flow: (L/D, C_D on L·D) — Hoerner via White, Table 7.2.
CROSS_FLOW_DRAG_TABLE: tuple[tuple[float, float], ...] = (
    (1.0, 0.63),
    (2.0, 0.68),
    (5.0, 0.74),
    (10.0, 0.82),
    (20.0, 0.90),
    (40.0, 0.98),
    (math.inf, CROSS_FLOW_DRAG),
)
TRANSLATION_TIME_CONSTANT_S = 20.0
ROTATION_TIME_CONSTANT_S = 5.0


def ittc_friction(reynolds: float) -> float:
    """Return the ITTC 1957 skin-friction coefficient C_f = 0.075/(log₁₀Re − 2)²."""
    return 0.075 / (math.log10(max(reynolds, 1e3)) - 2.0) ** 2


def body_drag_coefficient(fineness: float, reynolds_length: float) -> float:
    """Return the frontal-area drag coefficient of a smooth body of fineness l/d along the flow.

    l/d ≥ 2: Hoerner's streamlined-body formula with the ITTC friction coefficient; l/d = 1: the
    sphere (0.47); l/d → 0: the disc (1.17); linear blends between. This is what ellipsoids, meshes and
    round-ended cylinders end-on get; a flat-faced cylinder end-on separates at its front rim instead
    (:func:`cylinder_axial_drag_coefficient`).
    """
    if fineness <= 1.0:
        return DISC_DRAG + (SPHERE_DRAG - DISC_DRAG) * max(fineness, 0.0)
    cf = ittc_friction(reynolds_length)
    inv = 1.0 / max(fineness, 2.0)
    streamlined = cf * (3.0 / inv + 4.5 * math.sqrt(inv) + 21.0 * inv * inv)
    if fineness >= 2.0:
        return streamlined
    return SPHERE_DRAG + (streamlined - SPHERE_DRAG) * (fineness - 1.0)


def cylinder_axial_drag_coefficient(length_over_diameter: float) -> float:
    """Return C_D on the frontal area of a flat-faced cylinder in axial flow (Hoerner; White Table 7.3).

    Linear between the tabulated L/D (0 → the disc, 0.5, 1, 2, 4, 8). Beyond L/D = 8 the rise is skin
    friction on the longer side (4·C_f per unit L/D, with the table's own 0.03 per unit from 4 to 8), so
    it continues on that slope. Hemispherical ends do not separate at the front: use
    :func:`body_drag_coefficient` for them.
    """
    ratio = float(length_over_diameter)
    if not (math.isfinite(ratio) and ratio >= 0.0):
        raise ValueError(
            f"length_over_diameter must be a finite non-negative number, got {length_over_diameter}"
        )
    xs, cds = zip(*FLAT_CYLINDER_AXIAL_DRAG_TABLE)
    if ratio <= xs[-1]:
        return float(np.interp(ratio, xs, cds))
    slope = (cds[-1] - cds[-2]) / (xs[-1] - xs[-2])
    return cds[-1] + slope * (ratio - xs[-1])


def cylinder_cross_flow_drag_coefficient(length_over_diameter: float) -> float:
    """Return C_D on L·D of a finite circular cylinder across the flow (Hoerner; White Table 7.2).

    Linear in ln(L/D) between the tabulated 1, 2, 5, 10, 20, 40 and linear in D/L from 40 to the
    two-dimensional 1.20; below L/D = 1 the table's 0.63 is held (a short drum side-on, no data).
    """
    ratio = float(length_over_diameter)
    if not (ratio > 0.0):
        raise ValueError(f"length_over_diameter must be positive, got {length_over_diameter}")
    xs, cds = zip(*CROSS_FLOW_DRAG_TABLE[:-1])
    if ratio <= xs[-1]:
        return float(np.interp(math.log(max(ratio, xs[0])), np.log(xs), cds))
    if math.isinf(ratio):
        return CROSS_FLOW_DRAG
    # Linear in D/L between (1/40, 0.98) and (0, 1.20).
    fraction = (1.0 / ratio) / (1.0 / xs[-1])
    return CROSS_FLOW_DRAG + (cds[-1] - CROSS_FLOW_DRAG) * fraction


def translational_quadratic_damping(
    drag_coefficients: np.ndarray, projected_areas_m2: np.ndarray, rho_kg_m3: float
) -> np.ndarray:
    """Return (3,) X_u|u|, Y_v|v|, Z_w|w| = −½·ρ·C_D·A (Fossen 2021, Eq. 6.78), all ≤ 0."""
    return -0.5 * rho_kg_m3 * np.asarray(drag_coefficients) * np.asarray(projected_areas_m2)


def rotational_quadratic_damping(
    face_centroids_m: np.ndarray,
    face_normals: np.ndarray,
    face_areas_m2: np.ndarray,
    rho_kg_m3: float,
    *,
    drag_coefficient: float = CROSS_FLOW_DRAG,
) -> np.ndarray:
    """Return (3,) K_p|p|, M_q|q|, N_r|r| (≤ 0) from a panel cross-flow estimate over the hull.

    For a unit rate about axis k each surface panel moves at v = e_k × r. A panel advancing into the
    water (n·v > 0) feels the pressure drag ½ρ·C_D·A·(n·v)² against its normal; the moments of
    those panel forces about axis k add up to the quadratic coefficient. A body of revolution
    spinning about its own axis has n·v = 0 everywhere and gets zero, as it should (skin friction is
    left to the linear term).
    """
    r = np.asarray(face_centroids_m, dtype=float)
    n = np.asarray(face_normals, dtype=float)
    area = np.asarray(face_areas_m2, dtype=float)
    out = np.empty(3)
    for k in range(3):
        axis = np.zeros(3)
        axis[k] = 1.0
        v = np.cross(axis, r)
        vn = np.einsum("ij,ij->i", n, v)
        advancing = vn > 0.0
        force = -0.5 * rho_kg_m3 * drag_coefficient * (area * vn * vn)[:, None] * n
        moment = np.cross(r[advancing], force[advancing])
        out[k] = float(moment[:, k].sum())
    return np.minimum(out, 0.0)


def linear_damping_from_time_constants(mass_matrix_diag: np.ndarray) -> np.ndarray:
    """Return (6,) X_u … N_r = −(M_ii)/T with T = 20 s in translation and 5 s in rotation.

    ``mass_matrix_diag`` is the diagonal of M_RB + M_A. This is Fossen's practical choice when no
    test data exist: it only sets how fast a slow, coasting motion dies away.
    """
    t = np.array([TRANSLATION_TIME_CONSTANT_S] * 3 + [ROTATION_TIME_CONSTANT_S] * 3)
    return -np.asarray(mass_matrix_diag, dtype=float) / t


def paper_lift_drag_ratios() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (alpha_deg, C_L/C_L(10°), C_D/C_D(0°)) read from the paper's Figs. 12–14.

    The paper gives C_L rising by 41, 156, 203 and 214 % from 10° to 20, 30, 40 and 50°, a stall dip
    between 15° and 20°, and C_D rising by 7.82, 32, 48, 91 and 123 % from 0° to 10…50°. The 15° value
    (the peak before the stall dip) is not printed; 1.6·C_L(10°) is read off the shape of Fig. 12.
    Beyond 50° the paper gives no numbers, so the tables stop at 50°.
    """
    alpha = np.array([0.0, 10.0, 15.0, 20.0, 30.0, 40.0, 50.0])
    lift = np.array([0.0, 1.0, 1.6, 1.41, 2.56, 3.03, 3.14])
    drag = np.array([1.0, 1.0782, 1.15, 1.32, 1.48, 1.91, 2.23])
    return alpha, lift, drag


def stall_angle_deg(alpha_deg: np.ndarray, lift_coefficient: np.ndarray) -> float | None:
    """Return the angle of the first local maximum of C_L(α) (the stall), or None if it only rises."""
    cl = np.asarray(lift_coefficient, dtype=float)
    for i in range(1, len(cl) - 1):
        if cl[i] > cl[i - 1] and cl[i] > cl[i + 1]:
            return float(alpha_deg[i])
    return None

"""Open-loop stability of straight motion: the linearised pitch and yaw planes, in closed form.

About steady straight motion at speed U through still water (ν₀ = [U, 0, 0, 0, 0, 0], level), the
generalised force of the 6-DoF model (``studio.sim.dynamics``) changes by J(U)·δν + G·δη to first order,
and ν̇ = M⁻¹(J δν + G δη) (Fossen 2021, §7.5 on straight-line stability; Prestero 2001 for the REMUS
form of the same planes). The terms, each from the model's own formula:

- Coriolis and centripetal, C(ν)ν bilinear in ν: δ(Cν) = Q(ν₀, δν) + Q(δν, ν₀) with
  Q(a, b) = [a_ω × (Mb)_v; a_v × (Mb)_v + a_ω × (Mb)_ω] and M = M_RB + M_A. This holds the Munk moment,
  (A₃₃ − A₁₁)·U·w in pitch and (A₁₁ − A₂₂)·U·v in yaw, which turns a streamlined hull broadside;
- a measured Munk coefficient's difference to M_A's: ΔM_uwa·U·w, ΔN_uva·U·v;
- damping at the drag centres, linearised: −(d_l + 2·d_q·U) along surge, −d_l across (the linear
  surge, sway and yaw parts faded by e^(−k·U) when the design fades them);
- restoring: for a small body rotation δ, Rᵀe_z = e_z + e_z × δ, so δg = −[(W − B)·D; S(W r_g − B r_b)·D]·δ;
- the C_L table's lift, at small angle: −½ρA·U·C_Lα per unit w (v) at the centre of pressure, while D's
  normal part is replaced by the rotated surge drag, −(d_l,x + d_q,x·U) per unit w (v), at the drag centre;
- fins: −½ρS·C_Lα·U·n(n·(δv + δω × r)) at r.

Pitch plane states (w, q, θ), θ̇ = q; yaw plane states (v, r) — heading has no restoring term and only
adds a zero eigenvalue, so it is left out (as ``studio.sim.stability`` does numerically; a test holds
the two to each other). A plane is stable when its characteristic polynomial is Hurwitz: for the
cubic s³ + a₂s² + a₁s + a₀ all aᵢ > 0 and a₂a₁ > a₀; for the quadratic both coefficients > 0.
Everything is vectorised over speeds, so the speed where a plane turns unstable is found on a grid and
refined, in well under a millisecond.

A plane with nothing damping or restoring one of its modes (no rotational damping, BG = 0, a sphere's
yaw) has an eigenvalue on the imaginary axis: it is neither stable nor unstable but neutral, and is
called so (``mode_verdict``) when its slowest mode would change by less than a factor of two within
``NEUTRAL_HORIZON_S``, longer than any run the simulator makes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

__all__ = [
    "NEUTRAL_HORIZON_S",
    "NEUTRAL_RATE_1_S",
    "PLANES",
    "LinearPlanes",
    "Plane",
    "PlaneReport",
    "Verdict",
    "hurwitz_margin",
    "mode_verdict",
    "neutral_mode_words",
    "plane_report",
]

Plane = Literal["pitch", "yaw"]
PLANES: tuple[Plane, ...] = ("pitch", "yaw")
#: Speeds are searched up to this (m/s): beyond it nothing in this studio moves.
MAX_SPEED_M_S = 20.0
_GRID = 161
_REFINE = 48
#: A mode that would not double or halve within this long (s, about 2.3 days; the simulator's longest run
#: is 2e5 s) is neutral: neither damped nor growing on any time the studio looks at.
NEUTRAL_HORIZON_S = 2.0e5
#: The growth (or decay) rate below which a mode is neutral, ln 2 / NEUTRAL_HORIZON_S (1/s).
NEUTRAL_RATE_1_S = math.log(2.0) / NEUTRAL_HORIZON_S

Verdict = Literal["stable", "neutral", "unstable"]


def mode_verdict(eigenvalues: np.ndarray) -> Verdict:
    """Return whether a plane with these eigenvalues (1/s) is ``stable`` (every mode decays faster than
    NEUTRAL_RATE_1_S), ``unstable`` (a mode grows faster than that) or ``neutral`` (its slowest mode
    neither grows nor decays: undamped, or with nothing restoring it)."""
    worst = float(np.max(np.real(np.asarray(eigenvalues)), initial=-math.inf))
    if worst > NEUTRAL_RATE_1_S:
        return "unstable"
    if worst < -NEUTRAL_RATE_1_S:
        return "stable"
    return "neutral"


def neutral_mode_words(eigenvalues: np.ndarray) -> str:
    """Return the words for a neutral plane's slowest mode (see ``mode_verdict``): an undamped oscillation
    at its frequency and period, or a drift that nothing damps or restores."""
    eig = np.asarray(eigenvalues)
    slowest = eig[int(np.argmax(np.real(eig)))]
    omega = abs(float(np.imag(slowest)))
    if omega > NEUTRAL_RATE_1_S:
        return f"an undamped oscillation at {omega:.3g} rad/s ({2.0 * math.pi / omega:.3g} s period)"
    return "a drift that nothing damps or restores"


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # Written out: np.cross costs ~25 µs on two 3-vectors (PHYSICS_NOTES), this ~1 µs.
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _wrench(direction: np.ndarray, point: np.ndarray) -> np.ndarray:
    """[d; r × d]: a unit force along d at r as a body wrench, and also (v + ω × r)·d = [d; r × d]·ν."""
    return np.concatenate([direction, _cross(point, direction)])


@dataclass(frozen=True, eq=False)
class LinearPlanes:
    """The model's numbers the linearisation needs (SI, body frame about the origin; see module doc)."""

    mass_matrix: np.ndarray
    """(6, 6) M_RB + M_A."""
    added_mass: np.ndarray
    """(6, 6) M_A (its diagonal gives the Munk coefficients, A₃₃ − A₁₁ and A₂₂ − A₁₁)."""
    d_lin: np.ndarray
    """(6,) ≥ 0."""
    d_quad: np.ndarray
    """(6,) ≥ 0."""
    d_fade_s_m: float
    drag_centres_m: np.ndarray
    weight_n: float
    buoyancy_n: float
    r_g_m: np.ndarray
    r_b_m: np.ndarray
    half_rho_area_kg_m: float
    """0 without a lift table."""
    lift_slope_per_rad: float
    """C_L'(0) of the table."""
    lift_both_planes: bool
    lift_centre_m: np.ndarray
    munk_delta_kg: np.ndarray
    """(2,) [ΔM_uwa, ΔN_uva]."""
    fin_position_m: np.ndarray
    """(F, 3)."""
    fin_normal: np.ndarray
    """(F, 3)."""
    fin_gain_kg_m: np.ndarray
    """(F,) ½ρ·S·C_Lα."""
    m_inv: np.ndarray = field(init=False, repr=False)
    """(6, 6) (M_RB + M_A)⁻¹, derived."""
    coriolis_per_u: np.ndarray = field(init=False, repr=False)
    """(6, 6) ∂(−C(ν)ν)/∂ν at ν₀ = e₀: the Coriolis part of the force Jacobian per m/s of surge, derived."""
    restoring_jacobian: np.ndarray = field(init=False, repr=False)
    """(6, 3) ∂(−g)/∂δ for a small body rotation δ (roll, pitch, yaw), derived."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "m_inv", np.linalg.inv(self.mass_matrix))
        # C(ν)ν = Q(ν, ν) with Q(a, b) = [a_ω × (Mb)_v; a_v × (Mb)_v + a_ω × (Mb)_ω] is bilinear, so its
        # Jacobian at ν₀ = U·e₀ is U·(Q(e₀, ·) + Q(·, e₀)): Q(e₀, e_j) = [0; e_x × M_v e_j] and
        # Q(e_j, e₀) = [ω_j × a; v_j × a + ω_j × c] with a, c = (M e₀)_v, (M e₀)_ω, i.e. −S(a), −S(c) blocks.
        m = self.mass_matrix
        t = np.zeros((6, 6))
        t[3:6, :] = _skew(np.array([1.0, 0.0, 0.0])) @ m[0:3, :]
        s_a, s_c = _skew(m[0:3, 0]), _skew(m[3:6, 0])
        t[0:3, 3:6] -= s_a
        t[3:6, 0:3] -= s_a
        t[3:6, 3:6] -= s_c
        object.__setattr__(self, "coriolis_per_u", -t)
        w, b = self.weight_n, self.buoyancy_n
        d_dir = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # ∂(Rᵀe_z)/∂δ
        g = np.zeros((6, 3))
        g[:3] = (w - b) * d_dir
        g[3:] = _skew(w * self.r_g_m - b * self.r_b_m) @ d_dir
        object.__setattr__(self, "restoring_jacobian", g)

    @property
    def added_mass_diag(self) -> np.ndarray:
        """(6,) A₁₁ … A₆₆."""
        return np.diag(self.added_mass)

    def with_fin(self, position_m: np.ndarray, normal: np.ndarray, gain_kg_m: float) -> LinearPlanes:
        """Return the planes with one more fin."""
        return replace(
            self,
            fin_position_m=np.vstack([self.fin_position_m, np.asarray(position_m, float)[None]]),
            fin_normal=np.vstack([self.fin_normal, np.asarray(normal, float)[None]]),
            fin_gain_kg_m=np.append(self.fin_gain_kg_m, gain_kg_m),
        )

    def force_jacobian(self, speed_m_s: np.ndarray) -> np.ndarray:
        """Return ∂F/∂ν (K, 6, 6) at the surge speeds (K,) through the water (negative: backwards): the
        generalised force's change per unit velocity."""
        u = np.atleast_1d(np.asarray(speed_m_s, dtype=float))
        # Coriolis and the Munk moment follow the signed speed; drag, lift and fins its magnitude.
        speed = np.abs(u)
        k = u.size
        jac = u[:, None, None] * self.coriolis_per_u[None]
        jac[:, 4, 2] += self.munk_delta_kg[0] * u
        jac[:, 5, 1] += self.munk_delta_kg[1] * u
        fade = np.exp(-self.d_fade_s_m * speed)
        dl = np.tile(self.d_lin, (k, 1))
        for i in (0, 1, 5):
            dl[:, i] = dl[:, i] * fade
        c = self.drag_centres_m
        # Per-axis drag at its centre: force along e_i per unit of (v + ω × c_i)·e_i, and its moment.
        slope = np.stack([dl[:, 0] + 2.0 * self.d_quad[0] * speed, dl[:, 1], dl[:, 2]], axis=1)
        eye = np.eye(3)
        for i in range(3):
            w_i = _wrench(eye[i], c[i])  # force along e_i at c_i; also (v + ω × c_i)·e_i = w_i·ν
            jac -= slope[:, i, None, None] * np.outer(w_i, w_i)[None]
        for i in range(3, 6):
            jac[:, i, i] -= dl[:, i]
        if self.half_rho_area_kg_m > 0.0:
            rotated = (
                dl[:, 0] + self.d_quad[0] * speed
            )  # the surge drag turned with the flow, per unit w or v
            lift = self.half_rho_area_kg_m * self.lift_slope_per_rad * speed
            cp = self.lift_centre_m
            for axis in (2, 1) if self.lift_both_planes else (2,):
                # D's own normal part is replaced: its −d·(v + ω × c)·e_a at c goes, the surge drag turned
                # with the flow comes in at c, and the table's lift at the centre of pressure.
                w_c = _wrench(eye[axis], c[axis])
                w_p = _wrench(eye[axis], cp)
                col = np.zeros(6)
                col[axis] = 1.0
                jac += slope[:, axis, None, None] * np.outer(w_c, w_c)[None]
                jac -= rotated[:, None, None] * np.outer(w_c, col)[None]
                jac -= lift[:, None, None] * np.outer(w_p, col)[None]
        for r, n, gain in zip(self.fin_position_m, self.fin_normal, self.fin_gain_kg_m):
            jac -= (gain * speed)[:, None, None] * self.fin_jacobian_per_gain(r, n)[None]
        return jac

    @staticmethod
    def fin_jacobian_per_gain(position_m: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """Return (6, 6) w·wᵀ with w = [n; r × n]: a fin's −∂F/∂ν per unit of gain·U (F = −k·U·(w·ν)·w)."""
        w = _wrench(np.asarray(normal, dtype=float), np.asarray(position_m, dtype=float))
        return np.outer(w, w)

    def plane_matrices(
        self, plane: Plane, speed_m_s: np.ndarray, *, jacobian: np.ndarray | None = None
    ) -> np.ndarray:
        """Return the state matrices (K, 3, 3) of the pitch plane (w, q, θ) or (K, 2, 2) of yaw (v, r).

        ``jacobian`` (K, 6, 6) replaces ``force_jacobian(speed_m_s)`` (to try fins at one speed)."""
        jac = self.force_jacobian(speed_m_s) if jacobian is None else jacobian
        acc = np.einsum("ij,kjl->kil", self.m_inv, jac)
        acc_att = self.m_inv @ self.restoring_jacobian
        if plane == "pitch":
            a = np.zeros((acc.shape[0], 3, 3))
            a[:, 0:2, 0:2] = acc[:, [2, 4]][:, :, [2, 4]]
            a[:, 0:2, 2] = acc_att[[2, 4], 1]
            a[:, 2, 1] = 1.0
            return a
        if plane == "yaw":
            return acc[:, [1, 5]][:, :, [1, 5]]
        raise ValueError(f"plane must be one of {PLANES}, got {plane!r}")

    def eigenvalues(self, plane: Plane, speed_m_s: float) -> np.ndarray:
        """Return the plane's eigenvalues (1/s) at one speed."""
        return np.linalg.eigvals(self.plane_matrices(plane, np.array([speed_m_s]))[0])

    def margin(self, plane: Plane, speed_m_s: np.ndarray) -> np.ndarray:
        """Return the Hurwitz margin (K,) at the speeds: > 0 where the plane is stable."""
        return hurwitz_margin(self.plane_matrices(plane, speed_m_s))

    def stable_up_to(self, plane: Plane) -> float:
        """Return the speed (m/s) up to which ``plane`` is open-loop stable moving straight ahead.

        0.0 when it is unstable from the slowest speed on (a CG above the CB, say), ``inf`` when it is
        stable up to MAX_SPEED_M_S. Found on a grid and refined to ~1e-6 of the range.
        """
        lo_u, hi_u = 1e-6, MAX_SPEED_M_S
        grid = np.linspace(lo_u, hi_u, _GRID)
        ok = self.margin(plane, grid) > 0.0
        if ok.all():
            return math.inf
        first = int(np.argmin(ok))
        if first == 0:
            return 0.0
        lo, hi = grid[first - 1], grid[first]
        for _ in range(3):
            sub = np.linspace(lo, hi, _REFINE)
            ok = self.margin(plane, sub) > 0.0
            j = int(np.argmin(ok))
            lo, hi = sub[j - 1], sub[j]
        return float(0.5 * (lo + hi))


def hurwitz_margin(a: np.ndarray) -> np.ndarray:
    """Return, per (n, n) matrix of the stack ``a`` (n = 2 or 3), the smallest Hurwitz condition of its
    characteristic polynomial, scaled to be comparable across conditions: > 0 exactly when every
    eigenvalue has a negative real part."""
    n = a.shape[-1]
    tr = np.trace(a, axis1=1, axis2=2)
    det = np.linalg.det(a)
    if n == 2:
        return np.minimum(-tr, det)
    if n != 3:
        raise ValueError(f"planes have 2 or 3 states, got {n}")
    minors = (
        a[:, 0, 0] * a[:, 1, 1]
        - a[:, 0, 1] * a[:, 1, 0]
        + a[:, 0, 0] * a[:, 2, 2]
        - a[:, 0, 2] * a[:, 2, 0]
        + a[:, 1, 1] * a[:, 2, 2]
        - a[:, 1, 2] * a[:, 2, 1]
    )
    a2, a1, a0 = -tr, minors, -det
    return np.minimum(np.minimum(a2, a1), np.minimum(a0, a2 * a1 - a0))


@dataclass(frozen=True)
class PlaneReport:
    """One plane's open-loop stability: the speed up to which it holds and the fin that would extend it."""

    plane: Plane
    stable_up_to_m_s: float
    """inf: stable at every speed searched; 0: unstable even at a crawl."""
    sizing_speed_m_s: float
    fin_area_m2: float | None
    """Added fin area (all fins of the pair together, m²) at ``fin_position_m`` that makes the plane stable
    at ``sizing_speed_m_s``; 0 when it already is; None when no fin of up to ``max_fin_area_m2`` does."""
    fin_position_m: tuple[float, float, float]
    fin_lift_slope_per_rad: float

    def describe(self) -> str:
        """One sentence for the designer."""
        if math.isinf(self.stable_up_to_m_s):
            head = f"{self.plane}: open-loop stable at every speed up to {MAX_SPEED_M_S:g} m/s"
        elif self.stable_up_to_m_s == 0.0:
            head = f"{self.plane}: open-loop unstable even at a crawl"
        else:
            head = f"{self.plane}: open-loop stable up to {self.stable_up_to_m_s:.3g} m/s"
        if self.fin_area_m2 is None:
            return (
                head
                + f"; no tail fin up to the hull's own planform makes it stable at {self.sizing_speed_m_s:g} m/s"
            )
        if self.fin_area_m2 == 0.0:
            return head + f" (stable at the sizing speed {self.sizing_speed_m_s:g} m/s)"
        kind = "horizontal" if self.plane == "pitch" else "vertical"
        return head + (
            f"; {self.fin_area_m2 * 1e4:.3g} cm² more of {kind} tail fin at x = {self.fin_position_m[0]:+.3f} m "
            f"(C_Lα {self.fin_lift_slope_per_rad:.2f}/rad) would make it stable at {self.sizing_speed_m_s:g} m/s"
        )


def plane_report(
    planes: LinearPlanes,
    plane: Plane,
    *,
    sizing_speed_m_s: float,
    fin_position_m: tuple[float, float, float],
    fin_lift_slope_per_rad: float,
    rho_kg_m3: float,
    max_fin_area_m2: float,
) -> PlaneReport:
    """Return ``plane``'s stable speed and the tail-fin area that would make it stable at the sizing speed.

    The fin is a ``horizontal`` one (normal z) for pitch and a ``vertical`` one (normal y) for yaw, at
    ``fin_position_m``; the area is found by bisection (stability grows with a tail fin's area: it adds
    damping and a restoring moment to the plane).
    """
    upto = planes.stable_up_to(plane)
    normal = np.array([0.0, 0.0, 1.0]) if plane == "pitch" else np.array([0.0, 1.0, 0.0])
    speed = np.array([float(sizing_speed_m_s)])
    base = planes.force_jacobian(speed)[0]
    per_area = (
        0.5 * rho_kg_m3 * fin_lift_slope_per_rad * float(sizing_speed_m_s)
    ) * planes.fin_jacobian_per_gain(np.asarray(fin_position_m, dtype=float), normal)

    def stable(areas: np.ndarray) -> np.ndarray:
        jac = base[None] - areas[:, None, None] * per_area[None]
        return hurwitz_margin(planes.plane_matrices(plane, areas, jacobian=jac)) > 0.0

    area: float | None
    if stable(np.array([0.0]))[0]:
        area = 0.0
    else:
        grid = np.concatenate([[0.0], np.geomspace(1e-7 * max_fin_area_m2, max_fin_area_m2, _GRID)])
        ok = stable(grid)
        if not ok.any():
            area = None
        else:
            # Stability grows with a tail fin's area; the first stable area on the grid, then refined.
            j = int(np.argmax(ok))
            lo, hi = grid[j - 1], grid[j]
            for _ in range(3):
                sub = np.linspace(lo, hi, _REFINE)
                k = int(np.argmax(stable(sub)))
                lo, hi = sub[max(k - 1, 0)], sub[k]
            area = float(hi)
    x, y, z = (float(c) for c in fin_position_m)
    return PlaneReport(plane, upto, float(sizing_speed_m_s), area, (x, y, z), fin_lift_slope_per_rad)

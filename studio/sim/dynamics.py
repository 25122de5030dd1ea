"""The 6-DoF equations of motion (Fossen 2021; the paper's Eq. 7), compiled with numba.

    M_RB·ν̇ + M_A·ν̇_r + C_RB(ν)·ν + C_A(ν_r)·ν_r + D(ν_r)·ν_r + g(q) = τ_thrust + τ_lift + τ_fins + τ_ext

with ν_r = ν − ν_c the velocity through the water. For a constant, irrotational current v_c (NED) the
body-frame current changes only by rotation, ν̇_c = [−ω × v_c^b; 0], so M_A·ν̇_r = M_A·ν̇ − M_A·ν̇_c
(Fossen 2021, §10.3). Rigid-body Coriolis uses the absolute velocity, added-mass Coriolis and damping
the relative one. Both Coriolis terms come from the skew-symmetric parametrisation
C(ν) = [[0, −S(M₁₁ν₁ + M₁₂ν₂)], [−S(M₁₁ν₁ + M₁₂ν₂), −S(M₂₁ν₁ + M₂₂ν₂)]] (Fossen 2021, Thm 3.2),
so νᵀC(ν)ν = 0 and the Munk moment of a streamlined hull is kept, as it must be. A design may state a
measured Munk coefficient instead (M_uwa, N_uva in Prestero's 2001 REMUS notation); the difference to
what M_A gives is added as ΔM_uwa·u_r·w_r and ΔN_uva·u_r·v_r.

Damping: D(ν_r)ν_r = d_l ⊙ ν_r + d_q ⊙ |ν_r| ⊙ ν_r with d = −(X_u …) ≥ 0, each translational term
taken at its own drag centre (the centroid of the hull's shadow for flow along that axis, as the
analysis reports it), rotational terms as pure moments. The linear surge, sway and yaw terms may fade
with the speed through the water as e^(−k·U_r) (PythonVehicleSimulator's REMUS 100 takes k = 3 s/m):
at speed, drag and lift carry the damping.

Lift of the hull: when the design gives a C_L(α) table (α = atan2(w_r, |u_r|)), the part of D's force
normal to the flow is taken out where D acts (at the drag centres) and the table's lift is put in at
the stated centre of pressure, so the total lift is the table's, acting where the designer says. Drag
along the flow stays D's: the drag table describes the same physics, and counting both would count it
twice. With ``lift_both_planes`` the same table acts in the horizontal plane on the sideslip
β = atan2(v_r, |u_r|) (a hull of revolution). Without a table, lift is what D gives.

Fixed fins (Fossen 2021, §9.5, small-angle fin lift): a fin at r with unit normal n sees the local
water velocity v = v_r + ω × r and gives the normal force F = −½ρ·S·C_Lα·|v_x|·(v·n)·n at r, i.e. the
lift ½ρSU²·C_Lα·sin α·cos α of a fin at angle of attack α to the flow in its chordwise (x) direction.

Restoring: g(q) = −[f_g + f_b; r_g × f_g + r_b × f_b] with f_g = Rᵀ[0, 0, W], f_b = −Rᵀ[0, 0, B]
(Fossen 2021, Eq. 4.6, written with the rotation matrix instead of Euler angles).

Thrusters (Blanke's bilinear model, ``studio.physics.propeller``). State x = [p_n (3), q (4), ν (6), c (N)]:
NED position, unit quaternion body → NED, body velocity, and each thruster's command written as the thrust
it makes at rest, jets included (the bollard thrust of its shaft speed times its jet share). The command
lags what the loop asks with ċ = (sat(c_cmd) − c)/T, saturated at the thruster's at-rest limits
(``f_min_n``, ``f_max_n``: the analysis' jet-deducted ones). The thrust it makes falls with the advance
speed V_a, the thruster's velocity through the water along its thrust, (v_r + ω × r)·d = b_jᵀν_r (b_j the
thruster's column [d; r × d] of B) for forward thrust and its opposite for reverse:
T = c − g·√c·V_a⁺ (``propeller.command_thrust_kernel``; no credit for inflow from behind). At rest
T = c exactly: a run that never moves is the plain lagged-thrust model. The kernel takes 1/T, so an ideal
actuator (no lag) is 1/T = 0 with the thrust written into the state by the loop, and g = 0.

Power: each thruster draws the electrical power of its curve (``studio.physics.thruster_curve``) at the
bollard thrust of its command, c/s, linear between the measured points (what
``VoltageCurve.power_for_thrust`` gives; the model holds the points as commands, s times the bollard
thrust). ``thruster_power`` sums them, P, which depends on the state alone, so that the integrator can
carry the energy Ė = P with the motion. Every function here is pure: it
writes only into the ``out`` array it is given.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from studio.physics.box_qp import BORROWING
from studio.physics.propeller import command_thrust_kernel

__all__ = [
    "STATE_BASE",
    "ModelArrays",
    "coriolis_times_velocity",
    "derivative_of",
    "lift_force",
    "restoring",
    "stage_powers",
    "state_derivative",
    "thruster_power",
]

#: Index where the thruster states start: 3 position + 4 quaternion + 6 velocity.
STATE_BASE = 13


class ModelArrays(NamedTuple):
    """The compiled equations' inputs, SI units (unit in each name; ``si`` = mixed SI units by row).

    Built by ``SimModel.arrays``; every array is read-only and contiguous. Body frame, about the origin.
    """

    m_rb_si: np.ndarray
    """(6, 6) rigid-body mass matrix M_RB (kg, kg·m, kg·m²)."""
    m_a_si: np.ndarray
    """(6, 6) added mass M_A."""
    m_inv_si: np.ndarray
    """(6, 6) (M_RB + M_A)⁻¹."""
    d_lin_si: np.ndarray
    """(6,) linear damping −[X_u … N_r] ≥ 0 (N·s/m, N·m·s/rad)."""
    d_quad_si: np.ndarray
    """(6,) quadratic damping −[X_u|u| … N_r|r|] ≥ 0 (kg/m, kg·m²)."""
    d_fade_s_m: float
    """k of the e^(−k·U_r) fade of the linear surge, sway and yaw damping (s/m; 0 = no fade)."""
    weight_n: float
    buoyancy_n: float
    r_g_m: np.ndarray
    """(3,) centre of gravity."""
    r_b_m: np.ndarray
    """(3,) centre of buoyancy."""
    drag_centres_m: np.ndarray
    """(3, 3) row k: where the drag for flow along axis k acts."""
    current_ned_m_s: np.ndarray
    """(3,) water velocity, NED."""
    half_rho_area_kg_m: float
    """½ρ·A_ref of the lift table; 0 when the design gives no table."""
    lift_both_planes: bool
    """The table acts on the sideslip too (hull of revolution), not only in the vertical plane."""
    lift_alpha_rad: np.ndarray
    """(K,) table angles, increasing, ≥ 0."""
    lift_cl: np.ndarray
    """(K,) C_L at those angles."""
    lift_centre_m: np.ndarray
    """(3,) centre of pressure of the table's lift."""
    munk_delta_kg: np.ndarray
    """(2,) given minus M_A's Munk coefficients: [ΔM_uwa (pitch), ΔN_uva (yaw)] (kg)."""
    fin_position_m: np.ndarray
    """(F, 3) centre of pressure of each fixed fin."""
    fin_normal: np.ndarray
    """(F, 3) unit normal of each fin (z: horizontal fin, y: vertical fin)."""
    fin_gain_kg_m: np.ndarray
    """(F,) ½ρ·S·C_Lα of each fin."""
    b_si: np.ndarray
    """(6, N) allocation matrix, column [d; r × d]."""
    f_min_n: np.ndarray
    """(N,) the most reverse command, as the thrust it makes at rest (N, ≤ 0; jets included)."""
    f_max_n: np.ndarray
    """(N,) the most forward command, likewise (N)."""
    inv_lag_1_s: np.ndarray
    """(N,) 1/T of each thruster's first-order lag; 0 holds the thrust (ideal actuator)."""
    inflow_gain: np.ndarray
    """(N, 2) g of forward and of reverse thrust (√N·s/m, ``propeller.inflow_gain``): a command c makes
    c − g·√c·V_a⁺; 0 where thrust does not fall with inflow (a thruster without a curve; ideal thrust)."""
    power_command_n: np.ndarray
    """(N, 2, M) the points of each thruster's forward and reverse curve (rising envelope, from 0) as
    commands: the bollard thrust times the jet share (N, ≥ 0, increasing), padded past full throttle."""
    power_w: np.ndarray
    """(N, 2, M) electrical power at those points (W); 0 for a thruster without a curve."""
    power_slope_w_n: np.ndarray
    """(N, 2, M) the power's slope from each point to the next (W/N; 0 from full throttle on)."""
    power_cell_index: np.ndarray
    """(N, 2, G) int32: the last point at or below each of G equal cells from 0 to full throttle, so a
    lookup starts next to its interval (``thruster_power``)."""
    power_cells_per_n: np.ndarray
    """(N, 2) G over the full-throttle command (1/N; 0 for a branch that cannot be commanded)."""
    power_full_n: np.ndarray
    """(N, 2) the full-throttle command of each branch (N): beyond it, full throttle's power."""


@njit(cache=True, inline="always")
def _matvec6(m, v0, v1, v2, v3, v4, v5):
    """Return M·v for a (6, 6) matrix and a vector given as six scalars, as six scalars."""
    return (
        m[0, 0] * v0 + m[0, 1] * v1 + m[0, 2] * v2 + m[0, 3] * v3 + m[0, 4] * v4 + m[0, 5] * v5,
        m[1, 0] * v0 + m[1, 1] * v1 + m[1, 2] * v2 + m[1, 3] * v3 + m[1, 4] * v4 + m[1, 5] * v5,
        m[2, 0] * v0 + m[2, 1] * v1 + m[2, 2] * v2 + m[2, 3] * v3 + m[2, 4] * v4 + m[2, 5] * v5,
        m[3, 0] * v0 + m[3, 1] * v1 + m[3, 2] * v2 + m[3, 3] * v3 + m[3, 4] * v4 + m[3, 5] * v5,
        m[4, 0] * v0 + m[4, 1] * v1 + m[4, 2] * v2 + m[4, 3] * v3 + m[4, 4] * v4 + m[4, 5] * v5,
        m[5, 0] * v0 + m[5, 1] * v1 + m[5, 2] * v2 + m[5, 3] * v3 + m[5, 4] * v4 + m[5, 5] * v5,
    )


@njit(cache=True, inline="always")
def coriolis_times_velocity(m: np.ndarray, nu: np.ndarray, out: np.ndarray, scratch: np.ndarray) -> None:
    """Write C(ν)·ν for the symmetric mass matrix ``m`` into ``out`` (6,). (``scratch`` is unused,
    kept so the signature matches the other kernels.)

    With a = (Mν)[0:3] and c = (Mν)[3:6]: C(ν)ν = [ω × a; v × a + ω × c].
    """
    u, v, w, p, q, r = nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]
    a0, a1, a2, c0, c1, c2 = _matvec6(m, u, v, w, p, q, r)
    out[0] = q * a2 - r * a1
    out[1] = r * a0 - p * a2
    out[2] = p * a1 - q * a0
    out[3] = (v * a2 - w * a1) + (q * c2 - r * c1)
    out[4] = (w * a0 - u * a2) + (r * c0 - p * c2)
    out[5] = (u * a1 - v * a0) + (p * c1 - q * c0)


@njit(cache=True, inline="always")
def restoring(
    rot: np.ndarray, weight: float, buoyancy: float, r_g: np.ndarray, r_b: np.ndarray, out: np.ndarray
) -> None:
    """Write g(q) (6,) for rotation matrix ``rot`` (body → NED) into ``out``."""
    # Rᵀ·[0, 0, 1] is the third row of R: the NED down axis seen in the body frame.
    dx, dy, dz = rot[2, 0], rot[2, 1], rot[2, 2]
    net = weight - buoyancy
    out[0] = -net * dx
    out[1] = -net * dy
    out[2] = -net * dz
    gx, gy, gz = weight * dx, weight * dy, weight * dz
    bx, by, bz = -buoyancy * dx, -buoyancy * dy, -buoyancy * dz
    out[3] = -((r_g[1] * gz - r_g[2] * gy) + (r_b[1] * bz - r_b[2] * by))
    out[4] = -((r_g[2] * gx - r_g[0] * gz) + (r_b[2] * bx - r_b[0] * bz))
    out[5] = -((r_g[0] * gy - r_g[1] * gx) + (r_b[0] * by - r_b[1] * bx))


@njit(cache=True, inline="always")
def _lift_coefficient(alpha: float, table_alpha: np.ndarray, table_cl: np.ndarray) -> float:
    """C_L at α (rad), odd in α; beyond the table's last angle it tapers linearly to 0 at 90°
    (a body with fore–aft symmetry has no lift broadside on)."""
    a = abs(alpha)
    n = table_alpha.shape[0]
    if a >= table_alpha[n - 1]:
        last = table_alpha[n - 1]
        half_pi = 0.5 * math.pi
        cl = table_cl[n - 1] * (half_pi - a) / (half_pi - last) if last < half_pi else table_cl[n - 1]
    elif a <= table_alpha[0]:
        cl = table_cl[0]
    else:
        k = 0
        while table_alpha[k + 1] < a:
            k += 1
        s = (a - table_alpha[k]) / (table_alpha[k + 1] - table_alpha[k])
        cl = table_cl[k] + s * (table_cl[k + 1] - table_cl[k])
    return float(cl) if alpha >= 0.0 else -float(cl)


@njit(cache=True, inline="always")
def lift_force(
    u_r: float,
    w_r: float,
    half_rho_area: float,
    table_alpha: np.ndarray,
    table_cl: np.ndarray,
    out: np.ndarray,
) -> float:
    """Write the table's lift [X, Z] in the vertical plane into ``out`` (2,); return the angle of attack.

    L = ½ρA·U²·C_L(α) normal to the flow: F = ½ρA·U·C_L·[s·w_r, −|u_r|] with s = sign(u_r), which is
    the forward-flight lift (sin α, −cos α)·L and its mirror image when the vehicle moves backwards.
    The same form with v_r for w_r gives the horizontal plane.
    """
    u2 = u_r * u_r + w_r * w_r
    if u2 < 1e-12:
        out[0] = 0.0
        out[1] = 0.0
        return 0.0
    s = 1.0 if u_r >= 0.0 else -1.0
    alpha = math.atan2(w_r, abs(u_r))
    cl = _lift_coefficient(alpha, table_alpha, table_cl)
    speed = math.sqrt(u2)
    out[0] = half_rho_area * speed * cl * s * w_r
    out[1] = -half_rho_area * speed * cl * abs(u_r)
    return alpha


@njit(cache=True, fastmath=True, error_model="numpy", **BORROWING)
def _point_power(f, j, model: ModelArrays):
    """Return (power (W), the curve point below, the command) of thruster j at signed command ``f``: its
    branch's curve, linear between the points, full throttle's beyond them. The point is found from the
    cell the command falls in (``ModelArrays.power_cell_index``) and a step or two up; the walk stops at
    full throttle at the latest (the command is clamped there, and every table has a point beyond it)."""
    c = 1 if f < 0.0 else 0
    command = min(abs(f), model.power_full_n[j, c])
    cells = model.power_cell_index.shape[2]
    k = model.power_cell_index[j, c, min(int(command * model.power_cells_per_n[j, c]), cells - 1)]
    while model.power_command_n[j, c, k + 1] <= command:
        k += 1
    return (
        model.power_w[j, c, k] + (command - model.power_command_n[j, c, k]) * model.power_slope_w_n[j, c, k],
        k,
        command,
    )


@njit(cache=True, inline="always")
def thruster_power(x, model: ModelArrays):
    """Return the thrusters' summed electrical power P (W) in state ``x``: each thruster's curve at the
    bollard thrust of its command (module doc). It depends on the state alone, so the integrator evaluates
    it at each stage for Ė = P (``stage_powers``: the same for the four stages of a step at once)."""
    total = 0.0
    for j in range(model.power_w.shape[0]):
        total += _point_power(x[STATE_BASE + j], j, model)[0]
    return total


@njit(cache=True, inline="always")
def stage_powers(x, k1, k2, k3, half, dt, hint, model: ModelArrays):
    """Return ``thruster_power`` at the four RK4 stage states of a step from ``x`` — the commands c,
    c + h/2·k₁, c + h/2·k₂ and c + h·k₃ — in one pass. A step moves a command little, so the later stages
    mostly stay between the first stage's two curve points, where the curve is linear and the power is the
    first stage's plus the slope times the difference (exact); otherwise each is looked up afresh. This is
    what makes integrating the power every step cheap (a third of four lookups). ``hint`` (N,) int64 holds
    each thruster's curve point of the last call and is updated: the first stage starts there when its
    command is still between the same two points (a hint only: any values give the same powers)."""
    p1 = p2 = p3 = p4 = 0.0
    last = model.power_command_n.shape[2] - 1
    for j in range(model.power_w.shape[0]):
        i = STATE_BASE + j
        f1 = x[i]
        f2 = f1 + half * k1[i]
        f3 = f1 + half * k2[i]
        f4 = f1 + dt * k3[i]
        c = 1 if f1 < 0.0 else 0
        sign = -1.0 if c == 1 else 1.0
        command = min(sign * f1, model.power_full_n[j, c])
        k = hint[j]
        if 0 <= k < last and model.power_command_n[j, c, k] <= command < model.power_command_n[j, c, k + 1]:
            w1 = (
                model.power_w[j, c, k]
                + (command - model.power_command_n[j, c, k]) * model.power_slope_w_n[j, c, k]
            )
        else:
            w1, k, command = _point_power(f1, j, model)
            hint[j] = k
        p1 += w1
        lo, hi = model.power_command_n[j, c, k], model.power_command_n[j, c, k + 1]
        slope = model.power_slope_w_n[j, c, k]
        g2, g3, g4 = sign * f2, sign * f3, sign * f4
        if lo <= g2 < hi and lo <= g3 < hi and lo <= g4 < hi:
            p2 += w1 + (g2 - command) * slope
            p3 += w1 + (g3 - command) * slope
            p4 += w1 + (g4 - command) * slope
        else:
            p2 += _point_power(f2, j, model)[0]
            p3 += _point_power(f3, j, model)[0]
            p4 += _point_power(f4, j, model)[0]
    return p1, p2, p3, p4


@njit(cache=True, error_model="numpy", fastmath=True, inline="always")
def derivative_of(x, c_sat, tau_ext, model: ModelArrays, out):
    """Write ẋ into ``out``: ``state_derivative`` for kernels that inline it (``rk4_step``, four times).
    ``c_sat`` is the command already saturated at ``f_min_n``/``f_max_n`` (it is held over a step, so the
    caller clamps it once); the power is ``thruster_power``'s.

    Every intermediate stays in a local, not an array, so that the compiler keeps it in registers:
    stores to scratch arrays would force reloads, since they might alias the inputs. The model's arrays
    are read where they are used, ``model.b_si[0, j]``, never bound to a name: a named array is one more
    variable alive across the loops, which numba reference-counts (an atomic increment and decrement per
    inlined call that its pruning cannot pair up), while a field read inside one expression is counted
    and released in the same block, where the pruning removes both.
    """
    n = model.b_si.shape[1]
    q0, q1, q2, q3 = x[3], x[4], x[5], x[6]
    u, v, w, p, qq, r = x[7], x[8], x[9], x[10], x[11], x[12]
    # R(q), body → NED (Fossen 2021, Eq. 2.72; the same as quaternion.rotation_matrix).
    r00 = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
    r01 = 2.0 * (q1 * q2 - q3 * q0)
    r02 = 2.0 * (q1 * q3 + q2 * q0)
    r10 = 2.0 * (q1 * q2 + q3 * q0)
    r11 = 1.0 - 2.0 * (q1 * q1 + q3 * q3)
    r12 = 2.0 * (q2 * q3 - q1 * q0)
    r20 = 2.0 * (q1 * q3 - q2 * q0)
    r21 = 2.0 * (q2 * q3 + q1 * q0)
    r22 = 1.0 - 2.0 * (q1 * q1 + q2 * q2)
    # Current in the body frame: v_c^b = Rᵀ v_c^n.
    cn0, cn1, cn2 = model.current_ned_m_s[0], model.current_ned_m_s[1], model.current_ned_m_s[2]
    vc0 = r00 * cn0 + r10 * cn1 + r20 * cn2
    vc1 = r01 * cn0 + r11 * cn1 + r21 * cn2
    vc2 = r02 * cn0 + r12 * cn1 + r22 * cn2
    ur, vr, wr = u - vc0, v - vc1, w - vc2

    # Applied wrench: external + the thrust each command makes at its advance speed b_jᵀν_r (module doc).
    t0, t1, t2, t3, t4, t5 = tau_ext[0], tau_ext[1], tau_ext[2], tau_ext[3], tau_ext[4], tau_ext[5]
    # The thrusters' lag is written here too, in the same pass: ċ = (sat(c_cmd) − c)/T.
    for j in range(n):
        f = x[STATE_BASE + j]
        va = (
            model.b_si[0, j] * ur
            + model.b_si[1, j] * vr
            + model.b_si[2, j] * wr
            + model.b_si[3, j] * p
            + model.b_si[4, j] * qq
            + model.b_si[5, j] * r
        )
        if f >= 0.0:
            thrust = command_thrust_kernel(f, va, model.inflow_gain[j, 0])
        else:
            thrust = -command_thrust_kernel(f, -va, model.inflow_gain[j, 1])
        t0 += model.b_si[0, j] * thrust
        t1 += model.b_si[1, j] * thrust
        t2 += model.b_si[2, j] * thrust
        t3 += model.b_si[3, j] * thrust
        t4 += model.b_si[4, j] * thrust
        t5 += model.b_si[5, j] * thrust
        out[STATE_BASE + j] = (c_sat[j] - f) * model.inv_lag_1_s[j]
    # Rigid-body Coriolis, absolute velocity: with a = (M_RB ν)[0:3], c = (M_RB ν)[3:6],
    # C_RB(ν)ν = [ω × a; v × a + ω × c].
    a0, a1, a2, c0, c1, c2 = _matvec6(model.m_rb_si, u, v, w, p, qq, r)
    t0 -= qq * a2 - r * a1
    t1 -= r * a0 - p * a2
    t2 -= p * a1 - qq * a0
    t3 -= (v * a2 - w * a1) + (qq * c2 - r * c1)
    t4 -= (w * a0 - u * a2) + (r * c0 - p * c2)
    t5 -= (u * a1 - v * a0) + (p * c1 - qq * c0)
    # Added-mass Coriolis, relative velocity.
    a0, a1, a2, c0, c1, c2 = _matvec6(model.m_a_si, ur, vr, wr, p, qq, r)
    t0 -= qq * a2 - r * a1
    t1 -= r * a0 - p * a2
    t2 -= p * a1 - qq * a0
    t3 -= (vr * a2 - wr * a1) + (qq * c2 - r * c1)
    t4 -= (wr * a0 - ur * a2) + (r * c0 - p * c2)
    t5 -= (ur * a1 - vr * a0) + (p * c1 - qq * c0)
    # A measured Munk moment replaces M_A's: only the difference is added.
    t4 += model.munk_delta_kg[0] * ur * wr
    t5 += model.munk_delta_kg[1] * ur * vr
    # Damping, relative velocity, each translational part at its own drag centre c_k (the centroid of
    # the shadow for flow along e_k), so thrust that misses the drag line leaves the moment it should.
    cx1, cx2 = model.drag_centres_m[0, 1], model.drag_centres_m[0, 2]
    cy0, cy2 = model.drag_centres_m[1, 0], model.drag_centres_m[1, 2]
    cz0, cz1 = model.drag_centres_m[2, 0], model.drag_centres_m[2, 1]
    dl0, dl1, dl5 = model.d_lin_si[0], model.d_lin_si[1], model.d_lin_si[5]
    if model.d_fade_s_m > 0.0:
        fade = math.exp(-model.d_fade_s_m * math.sqrt(ur * ur + vr * vr + wr * wr))
        dl0 *= fade
        dl1 *= fade
        dl5 *= fade
    vx = ur + qq * cx2 - r * cx1  # (v_r + ω × c_x)·e_x
    vy = vr + r * cy0 - p * cy2  # (v_r + ω × c_y)·e_y
    vz = wr + p * cz1 - qq * cz0  # (v_r + ω × c_z)·e_z
    fx = -(dl0 + model.d_quad_si[0] * abs(vx)) * vx
    fy = -(dl1 + model.d_quad_si[1] * abs(vy)) * vy
    fz = -(model.d_lin_si[2] + model.d_quad_si[2] * abs(vz)) * vz
    t0 += fx
    t1 += fy
    t2 += fz
    # c × F for F along each axis: c_x × (fx·e_x), c_y × (fy·e_y), c_z × (fz·e_z).
    t3 += -cy2 * fy + cz1 * fz
    t4 += cx2 * fx - cz0 * fz
    t5 += -cx1 * fx + cy0 * fy
    t3 -= (model.d_lin_si[3] + model.d_quad_si[3] * abs(p)) * p
    t4 -= (model.d_lin_si[4] + model.d_quad_si[4] * abs(qq)) * qq
    t5 -= (dl5 + model.d_quad_si[5] * abs(r)) * r
    # Restoring, −g(q) (as ``restoring``): gravity along the NED down axis seen in the body, Rᵀ·e_z.
    weight, buoyancy = model.weight_n, model.buoyancy_n
    net = weight - buoyancy
    t0 += net * r20
    t1 += net * r21
    t2 += net * r22
    gx, gy, gz = weight * r20, weight * r21, weight * r22
    bx, by, bz = -buoyancy * r20, -buoyancy * r21, -buoyancy * r22
    t3 += (model.r_g_m[1] * gz - model.r_g_m[2] * gy) + (model.r_b_m[1] * bz - model.r_b_m[2] * by)
    t4 += (model.r_g_m[2] * gx - model.r_g_m[0] * gz) + (model.r_b_m[2] * bx - model.r_b_m[0] * bz)
    t5 += (model.r_g_m[0] * gy - model.r_g_m[1] * gx) + (model.r_b_m[0] * by - model.r_b_m[1] * bx)
    # Lift from the C_L table: D's force normal to the flow is taken out where D acts and the table's
    # lift put in at the centre of pressure, so the total lift is the table's and nothing is counted
    # twice (module doc).
    hra = model.half_rho_area_kg_m
    if hra > 0.0:
        cp0, cp1, cp2 = model.lift_centre_m[0], model.lift_centre_m[1], model.lift_centre_m[2]
        s_u = 1.0 if ur >= 0.0 else -1.0
        au = abs(ur)
        u2 = ur * ur + wr * wr
        if u2 > 1e-18:
            # With n = (s·w_r, −|u_r|)/U the unit normal along which positive lift acts, D's normal part
            # along·n = (F_D·(s·w_r, −|u_r|))/U² · (s·w_r, −|u_r|) needs no square root; the lift
            # ½ρA·U·C_L·(s·w_r, −|u_r|) needs U once.
            cl = _lift_coefficient(math.atan2(wr, au), model.lift_alpha_rad, model.lift_cl)
            lift = hra * math.sqrt(u2) * cl
            sw = s_u * wr
            along = (fx * sw - fz * au) / u2
            lx, lz = lift * sw, -lift * au
            rx, rz = -along * sw, along * au  # D's normal part, removed at c_x and c_z
            t0 += rx + lx
            t2 += rz + lz
            t3 += cz1 * rz + cp1 * lz
            t4 += cx2 * rx - cz0 * rz + cp2 * lx - cp0 * lz
            t5 += -cx1 * rx - cp1 * lx
        if model.lift_both_planes:
            u2 = ur * ur + vr * vr
            if u2 > 1e-18:
                cl = _lift_coefficient(math.atan2(vr, au), model.lift_alpha_rad, model.lift_cl)
                lift = hra * math.sqrt(u2) * cl
                sv = s_u * vr
                along = (fx * sv - fy * au) / u2
                lx, ly = lift * sv, -lift * au
                rx, ry = -along * sv, along * au  # at c_x and c_y
                t0 += rx + lx
                t1 += ry + ly
                t3 += -cy2 * ry - cp2 * ly
                t4 += cx2 * rx + cp2 * lx
                t5 += -cx1 * rx + cy0 * ry + cp0 * ly - cp1 * lx
    # Fixed fins: F = −k·|v_x|·(v·n)·n at the fin, v the local water velocity v_r + ω × r.
    for j in range(model.fin_gain_kg_m.shape[0]):
        px, py, pz = model.fin_position_m[j, 0], model.fin_position_m[j, 1], model.fin_position_m[j, 2]
        nxf, nyf, nzf = model.fin_normal[j, 0], model.fin_normal[j, 1], model.fin_normal[j, 2]
        lu = ur + qq * pz - r * py
        lv = vr + r * px - p * pz
        lw = wr + p * py - qq * px
        mag = -model.fin_gain_kg_m[j] * abs(lu) * (lu * nxf + lv * nyf + lw * nzf)
        fxf, fyf, fzf = mag * nxf, mag * nyf, mag * nzf
        t0 += fxf
        t1 += fyf
        t2 += fzf
        t3 += py * fzf - pz * fyf
        t4 += pz * fxf - px * fzf
        t5 += px * fyf - py * fxf
    # + M_A·ν̇_c with ν̇_c = [−ω × v_c^b; 0].
    e0 = -(qq * vc2 - r * vc1)
    e1 = -(r * vc0 - p * vc2)
    e2 = -(p * vc1 - qq * vc0)
    if e0 != 0.0 or e1 != 0.0 or e2 != 0.0:
        a0, a1, a2, c0, c1, c2 = _matvec6(model.m_a_si, e0, e1, e2, 0.0, 0.0, 0.0)
        t0 += a0
        t1 += a1
        t2 += a2
        t3 += c0
        t4 += c1
        t5 += c2

    out[0] = r00 * u + r01 * v + r02 * w
    out[1] = r10 * u + r11 * v + r12 * w
    out[2] = r20 * u + r21 * v + r22 * w
    out[3] = 0.5 * (-q1 * p - q2 * qq - q3 * r)
    out[4] = 0.5 * (q0 * p + q2 * r - q3 * qq)
    out[5] = 0.5 * (q0 * qq + q3 * p - q1 * r)
    out[6] = 0.5 * (q0 * r + q1 * qq - q2 * p)
    a0, a1, a2, c0, c1, c2 = _matvec6(model.m_inv_si, t0, t1, t2, t3, t4, t5)
    out[7] = a0
    out[8] = a1
    out[9] = a2
    out[10] = c0
    out[11] = c1
    out[12] = c2


@njit(cache=True)
def state_derivative(
    x: np.ndarray, f_cmd: np.ndarray, tau_ext: np.ndarray, model: ModelArrays, out: np.ndarray
) -> float:
    """Write ẋ into ``out`` for the model's arrays and return the thrusters' power P (W; see ``ModelArrays``
    and the module doc).

    ``f_cmd`` (N,) is the commanded thrust at rest (saturated here), ``tau_ext`` (6,) a body wrench applied
    directly (a disturbance, or the part of an ideal actuator's wrench the thrusters cannot make).
    Coriolis and restoring terms are written out (the same formulas as ``coriolis_times_velocity`` and
    ``restoring``; a test checks they agree).
    """
    c_sat = np.empty(f_cmd.shape[0])
    for j in range(f_cmd.shape[0]):
        c_sat[j] = min(max(f_cmd[j], model.f_min_n[j]), model.f_max_n[j])
    derivative_of(x, c_sat, tau_ext, model, out)
    return thruster_power(x, model)

"""The 6-DoF equations of motion (Fossen 2021; the paper's Eq. 7), compiled with numba.

    M_RB·ν̇ + M_A·ν̇_r + C_RB(ν)·ν + C_A(ν_r)·ν_r + D(ν_r)·ν_r + g(q) = τ_thrust + τ_lift + τ_ext

with ν_r = ν − ν_c the velocity through the water. For a constant, irrotational current v_c (NED) the
body-frame current changes only by rotation, ν̇_c = [−ω × v_c^b; 0], so M_A·ν̇_r = M_A·ν̇ − M_A·ν̇_c
(Fossen 2021, §10.3). Rigid-body Coriolis uses the absolute velocity, added-mass Coriolis and damping
the relative one. Both Coriolis terms come from the skew-symmetric parametrisation
C(ν) = [[0, −S(M₁₁ν₁ + M₁₂ν₂)], [−S(M₁₁ν₁ + M₁₂ν₂), −S(M₂₁ν₁ + M₂₂ν₂)]] (Fossen 2021, Thm 3.2),
so νᵀC(ν)ν = 0 and the Munk moment of a streamlined hull is kept, as it must be.

Damping: D(ν_r)ν_r = d_l ⊙ ν_r + d_q ⊙ |ν_r| ⊙ ν_r with d = −(X_u …) ≥ 0. Lift in the vertical plane
from the design's C_L(α) table, α = atan2(w_r, |u_r|), acting at the centre of buoyancy. The drag table
describes the same physics as D(ν_r) (it is its α-dependence), so drag is taken from D alone and is
never counted twice.

Restoring: g(q) = −[f_g + f_b; r_g × f_g + r_b × f_b] with f_g = Rᵀ[0, 0, W], f_b = −Rᵀ[0, 0, B]
(Fossen 2021, Eq. 4.6, written with the rotation matrix instead of Euler angles).

State x = [p_n (3), q (4), ν (6), f (N)]: NED position, unit quaternion body → NED, body velocity, the
actual thrust of each thruster, which lags the command with ḟ = (sat(f_cmd) − f)/T.
Every function here is pure: it writes only into the ``out`` array it is given.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from studio.physics.quaternion import rotation_matrix_into

__all__ = ["coriolis_times_velocity", "lift_force", "restoring", "state_derivative", "STATE_BASE"]

#: Index where the thruster states start: 3 position + 4 quaternion + 6 velocity.
STATE_BASE = 13


@njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2, out, k):
    out[k] = a1 * b2 - a2 * b1
    out[k + 1] = a2 * b0 - a0 * b2
    out[k + 2] = a0 * b1 - a1 * b0


@njit(cache=True)
def coriolis_times_velocity(m: np.ndarray, nu: np.ndarray, out: np.ndarray, scratch: np.ndarray) -> None:
    """Write C(ν)·ν for the symmetric mass matrix ``m`` into ``out`` (6,); ``scratch`` is (≥ 9,).

    With a = (Mν)[0:3] and b = (Mν)[3:6]: C(ν)ν = [ω × a; v × a + ω × b].
    """
    mv = scratch[0:6]
    tmp = scratch[3:9]
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += m[i, j] * nu[j]
        mv[i] = s
    a0, a1, a2, b0, b1, b2 = mv[0], mv[1], mv[2], mv[3], mv[4], mv[5]
    _cross(nu[3], nu[4], nu[5], a0, a1, a2, out, 0)
    _cross(nu[0], nu[1], nu[2], a0, a1, a2, tmp, 0)
    _cross(nu[3], nu[4], nu[5], b0, b1, b2, tmp, 3)
    out[3] = tmp[0] + tmp[3]
    out[4] = tmp[1] + tmp[4]
    out[5] = tmp[2] + tmp[5]


@njit(cache=True)
def restoring(rot: np.ndarray, weight: float, buoyancy: float, r_g: np.ndarray, r_b: np.ndarray,
              out: np.ndarray) -> None:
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


@njit(cache=True)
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
    return cl if alpha >= 0.0 else -cl


@njit(cache=True)
def lift_force(u_r: float, w_r: float, half_rho_area: float, table_alpha: np.ndarray, table_cl: np.ndarray,
               out: np.ndarray) -> float:
    """Write the lift force [X, Z] in the vertical plane into ``out`` (2,); return the angle of attack.

    L = ½ρA·U²·C_L(α) normal to the flow: F = ½ρA·U·C_L·[s·w_r, −|u_r|] with s = sign(u_r), which is
    the forward-flight lift (sin α, −cos α)·L and its mirror image when the vehicle moves backwards.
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


@njit(cache=True)
def state_derivative(
    x: np.ndarray,
    f_cmd: np.ndarray,
    tau_ext: np.ndarray,
    m_rb: np.ndarray,
    m_a: np.ndarray,
    m_inv: np.ndarray,
    d_lin: np.ndarray,
    d_quad: np.ndarray,
    scalars: np.ndarray,
    r_g: np.ndarray,
    r_b: np.ndarray,
    current_ned: np.ndarray,
    table_alpha: np.ndarray,
    table_cl: np.ndarray,
    b: np.ndarray,
    f_min: np.ndarray,
    f_max: np.ndarray,
    time_constant: np.ndarray,
    out: np.ndarray,
    scratch: np.ndarray,
) -> None:
    """Write ẋ into ``out``. ``scalars`` = [W (N), B (N), ½ρA_ref (kg/m)]; the rest as in the module doc.

    ``f_cmd`` (N,) is the commanded thrust (saturated here), ``tau_ext`` (6,) a body wrench applied
    directly (a disturbance, or an ideal actuator in tests). ``scratch`` is working memory the
    caller owns (≥ 41,), so the hot loop allocates nothing.
    """
    n = f_cmd.shape[0]
    q = x[3:7]
    nu = x[7:13]
    rot = scratch[32:41].reshape((3, 3))
    rotation_matrix_into(q, rot)
    # Current in the body frame: v_c^b = Rᵀ v_c^n.
    vc0 = rot[0, 0] * current_ned[0] + rot[1, 0] * current_ned[1] + rot[2, 0] * current_ned[2]
    vc1 = rot[0, 1] * current_ned[0] + rot[1, 1] * current_ned[1] + rot[2, 1] * current_ned[2]
    vc2 = rot[0, 2] * current_ned[0] + rot[1, 2] * current_ned[1] + rot[2, 2] * current_ned[2]
    nu_r = scratch[0:6]
    rhs = scratch[6:12]
    work = scratch[12:18]
    lift = scratch[18:20]
    dvc = scratch[20:23]
    for i in range(6):
        nu_r[i] = nu[i]
    nu_r[0] -= vc0
    nu_r[1] -= vc1
    nu_r[2] -= vc2

    for i in range(6):
        s = tau_ext[i]
        for j in range(n):
            s += b[i, j] * x[STATE_BASE + j]
        rhs[i] = s
    coriolis_times_velocity(m_rb, nu, work, scratch[23:32])
    for i in range(6):
        rhs[i] -= work[i]
    coriolis_times_velocity(m_a, nu_r, work, scratch[23:32])
    for i in range(6):
        rhs[i] -= work[i] + d_lin[i] * nu_r[i] + d_quad[i] * abs(nu_r[i]) * nu_r[i]
    restoring(rot, scalars[0], scalars[1], r_g, r_b, work)
    for i in range(6):
        rhs[i] -= work[i]
    lift_force(nu_r[0], nu_r[2], scalars[2], table_alpha, table_cl, lift)
    rhs[0] += lift[0]
    rhs[2] += lift[1]
    rhs[3] += r_b[1] * lift[1]
    rhs[4] += r_b[2] * lift[0] - r_b[0] * lift[1]
    rhs[5] += -r_b[1] * lift[0]
    # + M_A·ν̇_c with ν̇_c = [−ω × v_c^b; 0].
    _cross(nu[3], nu[4], nu[5], vc0, vc1, vc2, dvc, 0)
    for i in range(6):
        rhs[i] -= m_a[i, 0] * dvc[0] + m_a[i, 1] * dvc[1] + m_a[i, 2] * dvc[2]

    for i in range(3):
        out[i] = rot[i, 0] * nu[0] + rot[i, 1] * nu[1] + rot[i, 2] * nu[2]
    p, qq, r = nu[3], nu[4], nu[5]
    out[3] = 0.5 * (-q[1] * p - q[2] * qq - q[3] * r)
    out[4] = 0.5 * (q[0] * p + q[2] * r - q[3] * qq)
    out[5] = 0.5 * (q[0] * qq + q[3] * p - q[1] * r)
    out[6] = 0.5 * (q[0] * r + q[1] * qq - q[2] * p)
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += m_inv[i, j] * rhs[j]
        out[7 + i] = s
    for j in range(n):
        target = min(max(f_cmd[j], f_min[j]), f_max[j])
        out[STATE_BASE + j] = (target - x[STATE_BASE + j]) / time_constant[j]

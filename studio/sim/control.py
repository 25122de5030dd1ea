"""The one controller every run uses: pose tracking and attitude hold, LQR-scheduled over the speed.

Both produce a commanded body wrench that the bounded allocator turns into thrusts.

Pose tracking (Fossen 2021, §12.2.6, PID with gravity/buoyancy compensation): with the NED position
error e_n = p − p_d, its body-frame image e_b = Rᵀ·e_n, and the attitude error of the quaternion
q_e = q_d* ⊗ q, ε = 2·sign(q_e,w)·q_e,xyz (the shorter way round). The force part is

    τ_F = g_F(q) − K_p·e_b − K_d·v − K_i·Rᵀ∫e_n dt,

with per-axis gains placed for a critically damped loop at ω = 0.8 rad/s behind the thrusters' lag T
(below). Attitude hold keeps the initial (or a given) attitude with the moment part while the force part
is the commanded wrench.

The moment part is state feedback from LQR on the linearised roll, pitch and yaw planes
(``studio.physics.open_loop``, the same planes the analysis reports), re-derived as the speed changes:

    τ_M,i = f_i − K_θ·ε_i − K_ω·ω_i − K_v·v_r,i − K_τ·(τ_a,i − f_i),    f = g_M(q) + τ_cmd,M − K_i·∫ε dt,

where v_r,i is the through-water velocity the plane couples (w_r in pitch, v_r in yaw, none in roll),
τ_a,i the moment the thrusters make now (their lagged thrust: the simulator's thrust states, on a
vehicle the same first-order model run on the commands, or ESC telemetry) and f the feed-forward the
feedback acts about. Per plane, at surge speed U through the water, the model is the linearised
(θ, ω, v) plane — its Munk moment (A₃₃ − A₁₁)·U·w in pitch and (A₁₁ − A₂₂)·U·v in yaw, the hull's lift at
its centre of pressure, the fins, damping and Coriolis coupling, restoring taken out (g(q) compensates
it) — behind the lag T·τ̇_a = τ_c − τ_a; the gains solve its continuous algebraic Riccati equation
(Laub's Hamiltonian method) with Bryson's weights: an attitude error of 3° (the departure threshold)
may take the plane's whole pure-moment capacity M_max, Q = diag(K², 2MK, ε, ε), R = 1 with
K = M_max/3°, which at rest and without lag is the critically damped PD K_θ = K, K_ω = 2√(MK); the
natural frequency √(K/M) is kept below 0.3 rad per control step (the angle is raised if need be). So
the loop spends the authority there is, and a disturbance the thrusters can counter is held within
about 3°. The gains are solved on a grid of surge speeds (backwards to forwards, beyond the fastest the
layout can go) when a run is set up and interpolated linearly in the loop at the present u_r (clamped
at the grid's ends); K_i = K_θ·ω/10 with ω = 1.5 rad/s (Fossen's rule, a slow integrator).

Why LQR and not gain scheduling over the Munk stiffness alone: the planes are third order (the Munk
moment acts through w, not θ) and at speed their unstable pole, √(k/M) ≈ 9–12 rad/s at 2–2.5 m/s on the
paper's oval, comes up to the thrusters' 1/T = 10 rad/s. A PD whose stiffness is scheduled on k was
measured to lose stability at 2.3 m/s there (its lead is eaten by the lag), and cancelling the Munk
moment outright fails at 1 m/s for the same reason. LQR on the lag-augmented plane feeds back the
thrusters' own state, which is what it takes, and stays stable at every speed on the grid; what remains
is what no gain can buy — moment authority. At the speed where the thrusters cannot make the moment the
loop asks for, the attitude departs, and the run says so (``studio.sim.departure``).

Planes the LQR cannot fully reach. A plane none of whose thrusters makes its moment (B's row is zero: a
single thruster in the plane z = 0 makes no roll or pitch moment) is not held: its gains and its
feed-forward are zero, it runs open loop, and the run says so (``ControllerArrays.held``). Within a held
plane a mode may still be out of the moment's reach — the through-water velocity at rest when nothing
damps it (no linear heave damping: the paper's Eq. 11 model, quadratic drag only, whose slope is zero at
rest; or a lift table, whose linearisation damps w with the surge drag, zero at rest without X_u), which
makes the Riccati equation's Hamiltonian singular. The gains are then solved on the reachable
(controllable) subspace, found by the orthonormal Krylov staircase of (A, B) (Kalman's decomposition),
and act on it alone; the unreached modes keep their open-loop eigenvalues, the fastest-growing of which
is kept per plane (``unreached_rate_1_s``) so a run can say when one grows (more than
``studio.physics.open_loop.NEUTRAL_RATE_1_S``): that part no moment can hold.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numba import njit

from studio.physics.box_qp import BORROWING
from studio.physics.open_loop import MAX_SPEED_M_S, NEUTRAL_RATE_1_S, LinearPlanes
from studio.physics.quaternion import rotation_matrix_into
from studio.sim.dynamics import ModelArrays, restoring

#: numba's options for a kernel only other kernels call (the closed loop's stages, which take its named
#: tuples): no Python wrapper, whose unboxing of every field of the model and the workspace (some 80 arrays)
#: was compiled for each stage and never run. A plain dict, as numba's type stubs do not list the option.
STAGE: dict[str, Any] = {"no_cpython_wrapper": True}

if TYPE_CHECKING:  # the loop's tuples, which the kernels below read by name (``closed_loop`` imports this)
    from studio.sim.closed_loop import Command, Workspace

__all__ = [
    "MODE_HOLD_ATTITUDE",
    "MODE_OPEN_LOOP",
    "MODE_POSE",
    "STAGE",
    "ControllerArrays",
    "care",
    "control_wrench",
    "design_controller",
    "reachable_basis",
    "scheduled_gains",
    "stabilising_gains",
    "update_integral",
]

MODE_OPEN_LOOP = 0
MODE_HOLD_ATTITUDE = 1
MODE_POSE = 2

TRANSLATION_BANDWIDTH_RAD_S = 0.8
ROTATION_BANDWIDTH_RAD_S = 1.5
DAMPING_RATIO = 1.0
#: Errors within which the integral acts (m; rad ≈ 10°).
INTEGRATION_ZONE_M = 0.25
INTEGRATION_ZONE_RAD = 0.175
#: Below these speeds a DoF counts as steady, so its integral acts wherever it is held (m/s, rad/s).
STEADY_SPEED_M_S = 0.02
STEADY_RATE_RAD_S = 0.02
#: The speed grid of the LQR gains: this many intervals each way, up to at least this speed (m/s).
SCHEDULE_INTERVALS = 24
SCHEDULE_MIN_SPEED_M_S = 2.0
#: The grid reaches this factor beyond the fastest the layout can go (its full surge force, plus the current).
SCHEDULE_MARGIN = 1.5
#: Weight of the states the cost leaves free (through-water velocity, thruster moment), relative.
_FREE_WEIGHT = 1e-9
#: The attitude error that may take a plane's whole moment capacity (rad): the departure threshold.
HELD_ANGLE_RAD = math.radians(3.0)
#: The rotation loops' natural frequency stays below this many radians per control step.
MAX_BANDWIDTH_STEPS = 0.3
#: A moment row of B (m: N·m per N of thrust) no larger than this is reached by no thruster.
UNREACHED_LEVER_M = 1e-12
#: The staircase's relative tolerance: a new Krylov direction this small against ‖A‖·‖v‖ reaches nothing.
_REACH_TOLERANCE = 1e-9


class ControllerArrays(NamedTuple):
    """The compiled controller's inputs (see the module doc); DoFs [surge … yaw]."""

    kp_si: np.ndarray
    """(6,) translation K_p (N/m); the rotation entries are the LQR's (0 here)."""
    kd_si: np.ndarray
    """(6,) translation K_d (N·s/m)."""
    bandwidth_rad_s: np.ndarray
    """(6,) ω, for K_i = K·ω/10."""
    schedule_min_m_s: float
    """u_r at the grid's first point (m/s, negative: backwards)."""
    schedule_step_m_s: float
    roll_gains: np.ndarray
    """(4,) [K_θ, K_ω, K_v (0), K_τ] of roll (no speed dependence)."""
    pitch_gains: np.ndarray
    """(S, 4) [K_θ, K_ω, K_v, K_τ] of pitch at each grid speed (N·m/rad, N·m·s/rad, N·s, –)."""
    yaw_gains: np.ndarray
    """(S, 4) the same for yaw."""
    capacity_si: np.ndarray
    """(6,) the layout's largest pure force or moment per DoF, for the integral's clamp (N, N·m)."""
    held: np.ndarray
    """(3,) 1.0 where roll, pitch, yaw are held; 0.0 where no thruster makes that moment and the plane runs
    open loop (no feedback, no feed-forward)."""
    unreached_rate_1_s: np.ndarray
    """(3,) per plane the largest real part (1/s) of a mode its moment cannot reach, over the speed grid
    (−inf: every mode is reached; nan: the plane is not held)."""
    unreached_speed_m_s: np.ndarray
    """(3,) the grid speed through the water (m/s) where that mode is (nan where there is none)."""


def care(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: float) -> np.ndarray:
    """Return X solving AᵀX + XA − XB R⁻¹BᵀX + Q = 0 for stacks (S, n, n), (S, n) and one scalar R.

    Laub's (1979) Hamiltonian method: X = U₂U₁⁻¹ from the stable invariant subspace [U₁; U₂] of
    H = [[A, −BR⁻¹Bᵀ], [−Q, −Aᵀ]] (a test checks it against scipy's ``solve_continuous_are``).
    """
    a = np.asarray(a, dtype=float)
    n = a.shape[-1]
    bb = np.einsum("si,sj->sij", b, b) / r
    h = np.block([[a, -bb], [np.broadcast_to(-q, a.shape), -np.swapaxes(a, 1, 2)]])
    w, v = np.linalg.eig(h)
    order = np.argsort(np.real(w), axis=1)[:, :n]  # the n stable eigenvalues (Hamiltonian: n each side)
    stable = np.take_along_axis(v, order[:, None, :], axis=2)
    x = np.real(stable[:, n:, :] @ np.linalg.inv(stable[:, :n, :]))
    return 0.5 * (x + np.swapaxes(x, 1, 2))


def reachable_basis(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return an orthonormal basis (n, r) of the subspace of (A, b) that the input reaches.

    The Krylov staircase (Kalman's controllability decomposition, orthonormalised as in Arnoldi's method,
    Gram–Schmidt twice): v₁ = b/‖b‖, then A·v_k less its part in the span so far, until a new direction is
    no larger than ``_REACH_TOLERANCE``·‖A‖·‖v_k‖ — the span is then A-invariant.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    n = a.shape[0]
    scale = max(float(np.linalg.norm(a)), 1.0)
    norm_b = float(np.linalg.norm(b))
    if norm_b == 0.0:
        return np.zeros((n, 0))
    basis = [b / norm_b]
    while len(basis) < n:
        v = np.stack(basis, axis=1)
        w = a @ basis[-1]
        for _ in range(2):
            w = w - v @ (v.T @ w)
        size = float(np.linalg.norm(w))
        if size <= _REACH_TOLERANCE * scale:
            break
        basis.append(w / size)
    return np.stack(basis, axis=1)


def _reachable_ranks(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return (S,) the dimension of ``reachable_basis`` for stacks A (S, n, n), b (S, n): the same
    staircase, run on the whole stack at once (most planes are reached in full and need nothing more)."""
    s_count, n = b.shape
    scale = np.maximum(np.linalg.norm(a, axis=(1, 2)), 1.0)
    norm_b = np.linalg.norm(b, axis=1)
    active = norm_b > 0.0
    rank = active.astype(int)
    v = np.zeros((s_count, n, n))
    v[:, :, 0] = b / np.where(active, norm_b, 1.0)[:, None]
    for j in range(1, n):
        w = np.einsum("sij,sj->si", a, v[:, :, j - 1])
        for _ in range(2):
            w = w - np.einsum("sij,sj->si", v[:, :, :j], np.einsum("sij,si->sj", v[:, :, :j], w))
        size = np.linalg.norm(w, axis=1)
        active = active & (size > _REACH_TOLERANCE * scale)
        v[active, :, j] = w[active] / size[active, None]
        rank += active
    return rank


def stabilising_gains(a: np.ndarray, b: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the LQR gains K (S, n) of u = −K·x for the stacks A (S, n, n), b (S, n), the weight Q (n, n)
    and R = 1, and per stack the largest real part (1/s) of a mode b cannot reach (−inf: none).

    Where b reaches every state, or every mode it does not reach decays (faster than
    ``NEUTRAL_RATE_1_S``: the pair is stabilisable), K = bᵀX with X from ``care``, as before. Otherwise
    (``reachable_basis`` T of rank r < n with an unreached mode that does not decay) the Riccati equation
    has no stabilising solution; the gains are solved on the reachable part (TᵀAT, Tᵀb, TᵀQT),
    K = (Tᵀb)ᵀX_r·Tᵀ, and the unreached modes, those of NᵀAN with N completing T, keep their open-loop
    eigenvalues (Kalman's decomposition: they are block-triangular to the rest).
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    s_count, n = a.shape[0], a.shape[1]
    k = np.zeros((s_count, n))
    rate = np.full(s_count, -math.inf)
    riccati = _reachable_ranks(a, b) == n
    reduced = {}
    for i in np.flatnonzero(~riccati):
        t = reachable_basis(a[i], b[i])
        rest = np.linalg.svd(np.eye(n) - t @ t.T)[0][:, : n - t.shape[1]]  # N: the complement of T
        rate[i] = float(np.real(np.linalg.eigvals(rest.T @ a[i] @ rest)).max())
        if rate[i] < -NEUTRAL_RATE_1_S:
            # A decaying unreached mode leaves the Riccati equation its stabilising solution.
            riccati[i] = True
        else:
            reduced[i] = t
    if riccati.any():
        x = care(a[riccati], b[riccati], q, 1.0)
        k[riccati] = np.einsum("si,sij->sj", b[riccati], x)
    for i, t in reduced.items():
        if t.shape[1]:
            bc = t.T @ b[i]
            xc = care((t.T @ a[i] @ t)[None], bc[None], t.T @ q @ t, 1.0)[0]
            k[i] = (bc @ xc) @ t.T
    return k, rate


def _lqr_gains(
    a_plane: np.ndarray, b_plane: np.ndarray, lag_s: float, inertia: float, capacity: float, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Return (S, 4) [K_θ, K_ω, K_v, K_τ] for plane models (S, m, m) over (θ, ω[, v]) with moment
    input columns (S, m), behind a lag (K_τ = 0 without one; K_v = 0 for a plane without v), and (S,) the
    largest real part of a mode the moment cannot reach (``stabilising_gains``). Weights as in the module
    doc."""
    s_count, m = a_plane.shape[0], a_plane.shape[1]
    # Bryson's rule: an error of HELD_ANGLE_RAD may take the plane's whole moment capacity, unless that
    # would put the loop's natural frequency √(K_θ/M) beyond what the control step samples well.
    angle = max(HELD_ANGLE_RAD, capacity / (inertia * (MAX_BANDWIDTH_STEPS / dt) ** 2))
    k_theta = capacity / angle
    weights = [k_theta**2, 2.0 * inertia * k_theta]  # the rate weight makes the rest loop critically damped
    free = _FREE_WEIGHT * weights[0]
    weights += [free] * (m - 2)
    if lag_s > 0.0:
        a = np.zeros((s_count, m + 1, m + 1))
        a[:, :m, :m] = a_plane
        a[:, :m, m] = b_plane
        a[:, m, m] = -1.0 / lag_s
        b = np.zeros((s_count, m + 1))
        b[:, m] = 1.0 / lag_s
        weights.append(free)
    else:
        a, b = a_plane, b_plane
    k, rate = stabilising_gains(a, b, np.diag(weights))  # K = R⁻¹BᵀX
    out = np.zeros((s_count, 4))
    out[:, :m] = k[:, :m]
    if lag_s > 0.0:
        out[:, 3] = k[:, m]
    return out, rate


def _plane_models(
    planes: LinearPlanes, speeds: np.ndarray, axis: int, cross: int | None
) -> tuple[np.ndarray, np.ndarray]:
    """Return the plane's model over (θ, ω, v) — (θ, ω) without a coupled velocity — as (S, m, m) and the
    moment's input column (S, m), restoring left out (the controller compensates it)."""
    acc = np.einsum("ij,sjl->sil", planes.m_inv, planes.force_jacobian(speeds))
    m = 2 if cross is None else 3
    a = np.zeros((speeds.size, m, m))
    b = np.zeros((speeds.size, m))
    a[:, 0, 1] = 1.0  # θ̇ = ω
    a[:, 1, 1] = acc[:, axis, axis]
    b[:, 1] = planes.m_inv[axis, axis]
    if cross is not None:
        a[:, 1, 2] = acc[:, axis, cross]
        a[:, 2, 1] = acc[:, cross, axis]
        a[:, 2, 2] = acc[:, cross, cross]
        b[:, 2] = planes.m_inv[cross, axis]
    return a, b


def _pole_placement(
    inertia: np.ndarray, damping: np.ndarray, lag: np.ndarray, omega: np.ndarray, zeta: float
) -> tuple[np.ndarray, np.ndarray]:
    """Return (K_p, K_d) per DoF placing (s + a)(s² + 2ζωs + ω²), a = 1/T + d/M − 2ζω, for
    M·ẍ + d·ẋ = τ_a behind the lag T (T = 0: K_p = Mω², K_d = 2ζωM − d); ω is lowered where a lag is too
    slow for it (a < 1/(2T))."""
    kp = np.empty(inertia.size)
    kd = np.empty(inertia.size)
    for i in range(inertia.size):
        m, d, t, w = inertia[i], damping[i], lag[i], omega[i]
        if t > 0.0:
            # A slow thruster cannot carry the bandwidth: keep the third pole at a ≥ 1/(2T) by slowing
            # the loop down rather than placing a pole in the right half-plane.
            w = min(w, (0.5 / t + d / m) / (2.0 * zeta))
            a = 1.0 / t + d / m - 2.0 * zeta * w
            kp[i] = t * m * a * w * w
            kd[i] = t * m * (w * w + 2.0 * zeta * w * a) - d
        else:
            kp[i] = m * w * w
            kd[i] = 2.0 * zeta * w * m - d
    return kp, np.maximum(kd, 0.0)


def design_controller(
    *,
    planes: LinearPlanes,
    b: np.ndarray,
    time_constant_s: np.ndarray,
    ideal_thrust: bool,
    capacity_si: np.ndarray,
    moment_capacity_nm: np.ndarray,
    dt: float,
    current_m_s: float = 0.0,
    translation_bandwidth_rad_s: float = TRANSLATION_BANDWIDTH_RAD_S,
    rotation_bandwidth_rad_s: float = ROTATION_BANDWIDTH_RAD_S,
) -> ControllerArrays:
    """Return the controller of a model (see the module doc): ``planes`` its linearisation, ``b`` and
    ``time_constant_s`` its thrusters (the lag of a DoF is the slowest thruster acting on it),
    ``capacity_si`` (6,) its largest pure force/moment per DoF (either way), ``moment_capacity_nm`` (3,)
    the smaller of the two directions' pure moments in roll, pitch, yaw, and ``dt`` the control step."""
    mass = np.asarray(planes.mass_matrix, dtype=float)
    inertia = np.diag(mass).copy()
    omega = np.array([translation_bandwidth_rad_s] * 3 + [rotation_bandwidth_rad_s] * 3)
    lag = np.zeros(6)
    if not ideal_thrust:
        acts = np.abs(np.asarray(b)) > 1e-12
        tc = np.asarray(time_constant_s, dtype=float)
        for i in range(6):
            lag[i] = float(tc[acts[i]].max()) if acts[i].any() else 0.0
    capacity = np.maximum(np.asarray(capacity_si, dtype=float), 1e-9)
    moment = np.maximum(np.asarray(moment_capacity_nm, dtype=float), 1e-9)
    kp, kd = _pole_placement(inertia, np.asarray(planes.d_lin, dtype=float), lag, omega, DAMPING_RATIO)
    kp[3:] = 0.0
    kd[3:] = 0.0
    # The grid reaches past the fastest straight run the layout can make (full surge force against the
    # surge damping), through the water, with the current on top.
    dl, dq = float(planes.d_lin[0]), float(planes.d_quad[0])
    force = float(capacity[0])
    if dq > 0.0:
        top = (-dl + math.sqrt(dl * dl + 4.0 * dq * force)) / (2.0 * dq)
    elif dl > 0.0:
        top = force / dl
    else:
        top = MAX_SPEED_M_S  # nothing drags in surge: no fastest speed, so the grid spans the analysed range
    top = max(SCHEDULE_MIN_SPEED_M_S, SCHEDULE_MARGIN * (top + abs(current_m_s)))
    step = top / SCHEDULE_INTERVALS
    speeds = -top + step * np.arange(2 * SCHEDULE_INTERVALS + 1)
    # A plane whose moment no thruster makes is not held: zero gains (and, in the loop, no feed-forward).
    held = (np.abs(np.asarray(b, dtype=float)[3:6]).max(axis=1, initial=0.0) > UNREACHED_LEVER_M).astype(
        float
    )
    rate = np.full(3, math.nan)
    where = np.full(3, math.nan)
    gains = {}
    for name, axis, cross, grid in (
        ("roll", 3, None, np.zeros(1)),
        ("pitch", 4, 2, speeds),
        ("yaw", 5, 1, speeds),
    ):
        if not held[axis - 3]:
            gains[name] = np.zeros((grid.size, 4))
            continue
        a, bcol = _plane_models(planes, grid, axis, cross)
        gains[name], unreached = _lqr_gains(a, bcol, lag[axis], inertia[axis], moment[axis - 3], dt)
        worst = int(np.argmax(unreached))
        rate[axis - 3] = float(unreached[worst])
        if math.isfinite(rate[axis - 3]):
            where[axis - 3] = float(grid[worst])
    roll = gains["roll"][0]
    arrays = [kp, kd, omega, roll, gains["pitch"], gains["yaw"], capacity, held, rate, where]
    for arr in arrays:
        arr.setflags(write=False)
    return ControllerArrays(
        kp_si=kp,
        kd_si=kd,
        bandwidth_rad_s=omega,
        schedule_min_m_s=float(speeds[0]),
        schedule_step_m_s=float(step),
        roll_gains=roll,
        pitch_gains=gains["pitch"],
        yaw_gains=gains["yaw"],
        capacity_si=capacity,
        held=held,
        unreached_rate_1_s=rate,
        unreached_speed_m_s=where,
    )


@njit(cache=True, **STAGE, **BORROWING)
def scheduled_gains(ctrl: ControllerArrays, model: ModelArrays, x: np.ndarray, ws: Workspace) -> None:
    """Write the gains of this step for state ``x`` into the workspace: K_p/K_θ, K_d/K_ω, K_v, K_τ, K_i
    (6,) each (``ws.kp_si`` … ``ws.ki_si``), and ``ws.feedback`` (12,): [0…2 whether roll, pitch, yaw
    are held (1) or run open loop (0), the coupled through-water velocity of roll, pitch, yaw (0, w_r,
    v_r) in the model's current, 6…11 the thrusters' present wrench B·f, f = ``ws.thrust_n`` (N,) the
    thrust they make now]."""
    current_ned, b, thrust_n = model.current_ned_m_s, model.b_si, ws.thrust_n
    kp, kd, kv, kt, ki, feedback = ws.kp_si, ws.kd_si, ws.kv_si, ws.kt_si, ws.ki_si, ws.feedback
    q0, q1, q2, q3 = x[3], x[4], x[5], x[6]
    c0, c1, c2 = current_ned[0], current_ned[1], current_ned[2]
    # v_c^b = Rᵀ v_c^n, written out (Fossen 2021, Eq. 2.72).
    vc0 = (
        (1.0 - 2.0 * (q2 * q2 + q3 * q3)) * c0
        + 2.0 * (q1 * q2 + q3 * q0) * c1
        + 2.0 * (q1 * q3 - q2 * q0) * c2
    )
    vc1 = (
        2.0 * (q1 * q2 - q3 * q0) * c0
        + (1.0 - 2.0 * (q1 * q1 + q3 * q3)) * c1
        + 2.0 * (q2 * q3 + q1 * q0) * c2
    )
    vc2 = (
        2.0 * (q1 * q3 + q2 * q0) * c0
        + 2.0 * (q2 * q3 - q1 * q0) * c1
        + (1.0 - 2.0 * (q1 * q1 + q2 * q2)) * c2
    )
    ur, vr, wr = x[7] - vc0, x[8] - vc1, x[9] - vc2
    kp_t, kd_t, bandwidth, u0, du, roll, pitch, yaw, _, held, _, _ = ctrl
    # Linear interpolation in the speed grid, clamped at its ends.
    pos = (ur - u0) / du
    last = pitch.shape[0] - 1
    if pos <= 0.0:
        i0, s = 0, 0.0
    elif pos >= last:
        i0, s = last - 1, 1.0
    else:
        i0 = int(pos)
        s = pos - i0
    for i in range(3):
        kp[i] = kp_t[i]
        kd[i] = kd_t[i]
        kv[i] = 0.0
        kt[i] = 0.0
    for j in range(4):
        g_roll = roll[j]
        g_pitch = pitch[i0, j] + s * (pitch[i0 + 1, j] - pitch[i0, j])
        g_yaw = yaw[i0, j] + s * (yaw[i0 + 1, j] - yaw[i0, j])
        if j == 0:
            kp[3], kp[4], kp[5] = g_roll, g_pitch, g_yaw
        elif j == 1:
            kd[3], kd[4], kd[5] = g_roll, g_pitch, g_yaw
        elif j == 2:
            kv[3], kv[4], kv[5] = g_roll, g_pitch, g_yaw
        else:
            kt[3], kt[4], kt[5] = g_roll, g_pitch, g_yaw
    for i in range(6):
        ki[i] = kp[i] * bandwidth[i] / 10.0
    for i in range(3):
        feedback[i] = held[i]
    feedback[3] = 0.0
    feedback[4] = wr
    feedback[5] = vr
    n = b.shape[1]
    for i in range(6):
        s_i = 0.0
        for j in range(n):
            s_i += b[i, j] * thrust_n[j]
        feedback[6 + i] = s_i


@njit(cache=True, **BORROWING)
def pose_errors(
    x: np.ndarray, target_pos: np.ndarray, target_q: np.ndarray, rot: np.ndarray, out: np.ndarray
) -> None:
    """Write [e_n (3, NED), ε (3, body)] into ``out`` (6,) for state ``x``; ``rot`` must hold R(q)."""
    for i in range(3):
        out[i] = x[i] - target_pos[i]
    # q_e = conj(q_d) ⊗ q
    w0, x0, y0, z0 = target_q[0], -target_q[1], -target_q[2], -target_q[3]
    qw, qx, qy, qz = x[3], x[4], x[5], x[6]
    ew = w0 * qw - x0 * qx - y0 * qy - z0 * qz
    ex = w0 * qx + x0 * qw + y0 * qz - z0 * qy
    ey = w0 * qy - x0 * qz + y0 * qw + z0 * qx
    ez = w0 * qz + x0 * qy - y0 * qx + z0 * qw
    s = 2.0 if ew >= 0.0 else -2.0
    out[3] = s * ex
    out[4] = s * ey
    out[5] = s * ez


@njit(cache=True, **STAGE, **BORROWING)
def control_wrench(
    command: Command, model: ModelArrays, x: np.ndarray, wrench_cmd: np.ndarray, ws: Workspace
) -> None:
    """Write the commanded body wrench of ``command``'s mode and pose target into ``ws.tau_si`` (6,), with
    this step's gains and feedback in the workspace (``scheduled_gains``) and the model's restoring
    forces; ``wrench_cmd`` (6,) is the step's row of the wrench schedule.

    ``ws.integral`` (6,) holds ∫e_n dt (NED) and ∫ε dt; the caller updates it (see ``update_integral``).
    ``ws.ctrl_scratch`` is (≥ 21,) caller-owned memory.
    """
    mode, target_pos, target_q = command.mode, command.target_position_m, command.target_quaternion
    weight_n, buoyancy_n, r_g, r_b = model.weight_n, model.buoyancy_n, model.r_g_m, model.r_b_m
    integral, feedback, out, scratch = ws.integral, ws.feedback, ws.tau_si, ws.ctrl_scratch
    kp, kd, kv, kt, ki = ws.kp_si, ws.kd_si, ws.kv_si, ws.kt_si, ws.ki_si
    if mode == MODE_OPEN_LOOP:
        for i in range(6):
            out[i] = wrench_cmd[i]
        return
    rot = scratch[0:9].reshape((3, 3))
    rotation_matrix_into(x[3:7], rot)
    err = scratch[9:15]
    pose_errors(x, target_pos, target_q, rot, err)
    g = scratch[15:21]
    restoring(rot, weight_n, buoyancy_n, r_g, r_b, g)
    for i in range(3, 6):
        if feedback[i - 3] == 0.0:
            # A plane no thruster can turn runs open loop: only the commanded moment, nothing to hold.
            out[i] = wrench_cmd[i] if mode == MODE_HOLD_ATTITUDE else 0.0
            continue
        # The feed-forward the feedback acts about, then the LQR state feedback (module doc).
        ff = g[i] - ki[i] * integral[i] + (wrench_cmd[i] if mode == MODE_HOLD_ATTITUDE else 0.0)
        out[i] = ff - kp[i] * err[i] - kd[i] * x[7 + i] - kv[i] * feedback[i] - kt[i] * (feedback[6 + i] - ff)
    if mode == MODE_HOLD_ATTITUDE:
        for i in range(3):
            out[i] = wrench_cmd[i]
        return
    for i in range(3):
        # Body-frame images of the NED error and of its integral: Rᵀ·e.
        e_b = rot[0, i] * err[0] + rot[1, i] * err[1] + rot[2, i] * err[2]
        i_b = rot[0, i] * integral[0] + rot[1, i] * integral[1] + rot[2, i] * integral[2]
        out[i] = g[i] - kp[i] * e_b - kd[i] * x[7 + i] - ki[i] * i_b


@njit(cache=True, **STAGE, **BORROWING)
def update_integral(
    command: Command, ctrl: ControllerArrays, x: np.ndarray, dt: float, saturated: bool, ws: Workspace
) -> None:
    """Advance the error integrals ``ws.integral`` by one step (forward Euler) of ``command``'s mode and
    pose target, conditionally (K_i: ``ws.ki_si``, this step's; the clamp: ``ctrl.capacity_si``).

    Conditional integration is the anti-windup: while the thrusters cannot deliver, or while a DoF is
    both far from its target (beyond INTEGRATION_ZONE) and still moving (a step in transit, which P
    and D handle), its integral stops growing; it is also clamped where K_i times it alone would ask for
    the layout's full capacity in that DoF. So the integral cancels steady disturbances — a current
    holding the vehicle off its target — without winding up during the transit and overshooting.
    """
    mode, target_pos, target_q = command.mode, command.target_position_m, command.target_quaternion
    integral, ki, capacity, scratch = ws.integral, ws.ki_si, ctrl.capacity_si, ws.ctrl_scratch
    if mode == MODE_OPEN_LOOP or saturated:
        return
    rot = scratch[0:9].reshape((3, 3))
    rotation_matrix_into(x[3:7], rot)
    err = scratch[9:15]
    pose_errors(x, target_pos, target_q, rot, err)
    first = 3 if mode == MODE_HOLD_ATTITUDE else 0
    for i in range(first, 6):
        if i < 3:
            rate = rot[i, 0] * x[7] + rot[i, 1] * x[8] + rot[i, 2] * x[9]  # NED velocity along axis i
            far = abs(err[i]) > INTEGRATION_ZONE_M and abs(rate) > STEADY_SPEED_M_S
        else:
            far = abs(err[i]) > INTEGRATION_ZONE_RAD and abs(x[7 + i]) > STEADY_RATE_RAD_S
        if far:
            continue
        limit = capacity[i] / ki[i] if ki[i] > 0.0 else 0.0
        v = integral[i] + dt * err[i]
        integral[i] = min(max(v, -limit), limit)


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Return the unit quaternion of zyx Euler angles (rad) — for targets given in angles."""
    from studio.physics.quaternion import quat_from_euler

    return quat_from_euler(float(roll), float(pitch), float(yaw))


def angle_wrap(a: np.ndarray) -> np.ndarray:
    """Wrap angles to (−π, π]."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi

"""The compiled simulation loop and its one runner: controller → bounded allocator → RK4, once per step.

Per step k (control held over the step, as on a real vehicle's control cycle):
1. each thruster's advance speed V_a = b_jᵀν_r is taken from the state, and with it the thrust its
   present command makes and the most it can make either way at that inflow (Blanke's bilinear model,
   ``studio.physics.propeller``; at rest, the analysis' jet-deducted limits);
2. the controller's gains are re-derived for the present speed through the water (``control``), and
   it turns the state into a commanded body wrench τ_k (open loop: the scheduled wrench), feeding back the
   thrust the thrusters make now;
3. the bounded allocator turns τ_k into thrusts within those inflow limits, warm-started from the previous
   step — of the thrusts that make τ_k (or its closest wrench), the ones that draw least electrical power
   on the thrusters' power tables at this step's inflow (``power_allocation.inflow_tables``; the power
   report's function on the report's tables), or with ``allocation="least-norm"`` (and for a thruster
   without a curve) the least-norm ones — and leaves the unachieved part τ_k − B·f_k (the least-power
   search of which branches run is held while τ_k stays within 1 % of the wrench it searched for and each
   advance speed within 5 mm/s of its speed then, for 0.05 s at most, ``_hold_bounds``, and only the
   reweighting runs); each thrust is turned into the command that makes it
   at its inflow (``command_for_thrust_kernel``). With ideal thrust the wrench acts as commanded instead
   (least-norm thrusts written straight into the state, no lag, no bounds, no inflow loss);
4. the error integrals advance unless the allocator could not deliver (anti-windup);
5. one RK4 step with the commands held; each lags its command with the thruster's time constant, and the
   thrusters' energy Ė = P is integrated with the motion (``integrator.rk4_step``).

The kernel takes its inputs as named tuples of unit-suffixed arrays — the model (``ModelArrays``), the
controller (``ControllerArrays``), the allocator (``AllocatorArrays``) and the caller-owned memory and
carried state (``Workspace``) — and ``LoopRunner`` builds them once per layout. ``simulate`` runs it in
one piece and the live studio in frame-sized chunks, which give exactly the same run (a test checks).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple, cast

import numpy as np
from numba import njit

from studio.physics.box_qp import BORROWING, read_only
from studio.physics.power_allocation import (
    DEFAULT_MAX_OUTER,
    DEFAULT_REGULARIZATION,
    DEFAULT_TOLERANCE,
    ON_FLOOR,
    Allocation,
    PowerTables,
    allocate_least_power,
    branch_power,
    inflow_tables,
    least_power_fwork_size,
    least_power_iwork_size,
    start_power,
)
from studio.physics.propeller import command_for_thrust_kernel, command_thrust_kernel
from studio.sim.allocator import (
    AllocationWork,
    BoundedAllocator,
    PreparedAllocation,
    allocate_prepared,
    fwork_size,
    iwork_size,
)
from studio.sim.control import (
    MODE_HOLD_ATTITUDE,
    MODE_OPEN_LOOP,
    MODE_POSE,
    STAGE,
    ControllerArrays,
    control_wrench,
    design_controller,
    scheduled_gains,
    update_integral,
)
from studio.sim.dynamics import STATE_BASE, ModelArrays, thruster_power
from studio.sim.integrator import (
    StepWork,
    check_time_step,
    initial_state,
    new_step_work,
    rk4_step,
    state_is_sane,
)
from studio.sim.model import SimModel

__all__ = [
    "STATUS_ALLOCATOR_FAILED",
    "STATUS_DIVERGED",
    "STATUS_OK",
    "AllocatorArrays",
    "Chunk",
    "Command",
    "LoopRunner",
    "Trace",
    "Workspace",
    "new_trace",
    "run_closed_loop",
]

#: ``box_qp.read_only`` as the type checker sees a call of it (an intrinsic, whose typing context numba
#: passes): the least-power allocator takes its tables read-only (``power_allocation.PowerTables``).
_read_only = cast("Callable[[np.ndarray], np.ndarray]", read_only)

STATUS_OK = 0
STATUS_DIVERGED = 1
STATUS_ALLOCATOR_FAILED = 2


class AllocatorArrays(NamedTuple):
    """The bounded allocator's precomputed layout (``BoundedAllocator.prepared``) and bounds, and the ideal
    actuator's least-norm map."""

    prepared: PreparedAllocation
    """H = BᵀWB + εI, BᵀW, ε and the solver's bounds, as ``allocator.allocate_prepared`` takes them."""
    f_min_n: np.ndarray
    f_max_n: np.ndarray
    ideal: bool
    """Skip the bounded allocation: thrusts f = B⁺τ (weighted least norm) with no bounds, no lag."""
    least_norm_si: np.ndarray
    """(N, 6) the moment-weighted pseudo-inverse of B."""
    full_rank: bool
    """B has rank 6: B⁺τ makes τ exactly (the loop's shortcut while no thruster is at a bound)."""
    least_power: bool
    """Allocate for least power (``power_allocation.allocate_least_power``) instead of least norm."""
    wrench_weights: np.ndarray
    """(6,) the diagonal of W."""


class PowerWork(NamedTuple):
    """The least-power allocation's memory within one step (``_search_least_power``, ``_cut_traces``,
    ``_hold_bounds``, ``_reweight_held``); nothing in it is carried from one step to the next."""

    priced_m_s: np.ndarray
    """(N,) each thruster's advance speed as the allocation prices it (m/s): this step's, or 0 within
    ``_STILL_WATER_M_S`` of still water."""
    inflow_command_n: np.ndarray
    """(N, 2, M + 1) the power tables' commands at this step's priced inflow (``priced_m_s``;
    ``power_allocation.inflow_tables``; M: the points of ``ModelArrays.power_command_n``)."""
    inflow_power_w: np.ndarray
    """(N, 2, M + 1) their power (W)."""
    inflow_full_n: np.ndarray
    """(N, 2) their full-throttle commands (N)."""
    cut_lower_n: np.ndarray
    """(N,) the step's bounds with the traces of thrust clamped off (``_cut_traces``)."""
    cut_upper_n: np.ndarray
    cut_f_n: np.ndarray
    """(N,) the thrusts found with the traces off (N)."""
    cut_split_n: np.ndarray
    """(2N,) their forward and reverse parts."""
    cut_state: np.ndarray
    """(2N,) int64 their active set."""
    hold_lower_n: np.ndarray
    """(N,) the step's bounds with the held choice's idle stepped branches clamped off (``_hold_bounds``)."""
    hold_upper_n: np.ndarray
    hold_f_n: np.ndarray
    """(N,) the step's warm start (N), kept to start the search from when the held choice fails."""
    hold_split_n: np.ndarray
    """(2N,) its forward and reverse parts."""
    hold_state: np.ndarray
    """(2N,) int64 its active set."""


class Workspace(NamedTuple):
    """Caller-owned memory of the loop, and the state it carries from one call to the next (integrals,
    the last thrust command — the allocator's warm start — and its active set), so a live run in
    chunks is the one-piece run."""

    allocation: AllocationWork
    """The bounded allocator's active set (carried) and scratch (``allocator.allocate_prepared``)."""
    f_cmd_n: np.ndarray
    """(N,) the allocator's last thrusts (N), carried: its warm start."""
    integral: np.ndarray
    """(6,) ∫e_n dt (NED, m·s) and ∫ε dt (rad·s), carried."""
    energy_j: np.ndarray
    """(1,) the thrusters' energy used since the run began (J), carried."""
    command_n: np.ndarray
    """(N,) this step's commands, as the thrust each makes at rest (N)."""
    advance_m_s: np.ndarray
    """(N,) this step's advance speed into forward thrust of each thruster (m/s)."""
    thrust_n: np.ndarray
    """(N,) the thrust each thruster makes at the start of this step (N)."""
    lower_n: np.ndarray
    """(N,) the allocator's bounds at this step's inflow (N)."""
    upper_n: np.ndarray
    tau_si: np.ndarray
    tau_ext_si: np.ndarray
    kp_si: np.ndarray
    kd_si: np.ndarray
    kv_si: np.ndarray
    kt_si: np.ndarray
    ki_si: np.ndarray
    feedback: np.ndarray
    """(12,) what the controller feeds back besides the state (``control.scheduled_gains``)."""
    ctrl_scratch: np.ndarray
    step: StepWork
    split_n: np.ndarray
    """(2N,) the least-power allocator's forward and reverse parts of the last thrusts, carried."""
    split_state: np.ndarray
    """(2N,) int64 its active set, carried."""
    power_fwork: np.ndarray
    power_iwork: np.ndarray
    asked_for: np.ndarray
    """(6 + 2N,) the wrench and bounds the least-power allocator last solved for (NaN: none), carried."""
    searched_for: np.ndarray
    """(7 + 4N,) what the least-power allocator last searched its on/off choices for: the wrench (6), which
    of its branches started with a step then (2N; 1.0 or 0.0), each thruster's advance speed then (N; m/s),
    the thrusts it found (N; N) and the steps held since (1); NaN: none, carried (``_hold_bounds``)."""
    power: PowerWork
    """The least-power allocation's scratch within a step."""


class Command(NamedTuple):
    """What the loop is asked to do: the mode, the wrench schedule (K or 1, 6) and the pose target."""

    mode: int
    wrench_si: np.ndarray
    target_position_m: np.ndarray
    target_quaternion: np.ndarray


class Trace(NamedTuple):
    """The loop's outputs: states (K + 1, 13 + N); per step the commands (K, N; as the thrust each makes at
    rest), the allocator's thrusts (K, N), the commanded wrench (K, 6) and the part of it not delivered
    (K, 6); per sample the thrust each thruster makes (K + 1, N; at its inflow), the thrusters' power
    (K + 1,; W) and the energy used since the run began (K + 1,; J)."""

    states: np.ndarray
    f_cmd_n: np.ndarray
    thrust_asked_n: np.ndarray
    tau_cmd_si: np.ndarray
    residual_si: np.ndarray
    thrust_n: np.ndarray
    power_w: np.ndarray
    energy_j: np.ndarray


def new_trace(steps: int, n_thrusters: int) -> Trace:
    """Return the (unwritten) outputs of a run of ``steps`` steps for N thrusters."""
    n = n_thrusters
    return Trace(
        np.empty((steps + 1, STATE_BASE + n)),
        np.empty((steps, n)),
        np.empty((steps, n)),
        np.empty((steps, 6)),
        np.empty((steps, 6)),
        np.empty((steps + 1, n)),
        np.empty(steps + 1),
        np.empty(steps + 1),
    )


def new_workspace(n_thrusters: int, power_points: int) -> Workspace:
    """Return a fresh workspace (zero integrals, zero warm start) for N thrusters whose power tables have
    ``power_points`` points (M, ``ModelArrays.power_command_n``'s last axis)."""
    n = n_thrusters
    return Workspace(
        # Zeros, as the loop's work always began (its first call factors H whatever iwork holds).
        allocation=AllocationWork(
            np.zeros(n, dtype=np.int64), np.zeros(fwork_size(n)), np.zeros(iwork_size(n), dtype=np.int64)
        ),
        f_cmd_n=np.zeros(n),
        integral=np.zeros(6),
        energy_j=np.zeros(1),
        command_n=np.zeros(n),
        advance_m_s=np.zeros(n),
        thrust_n=np.zeros(n),
        lower_n=np.zeros(n),
        upper_n=np.zeros(n),
        tau_si=np.zeros(6),
        tau_ext_si=np.zeros(6),
        kp_si=np.zeros(6),
        kd_si=np.zeros(6),
        kv_si=np.zeros(6),
        kt_si=np.zeros(6),
        ki_si=np.zeros(6),
        feedback=np.zeros(12),
        ctrl_scratch=np.zeros(32),
        step=new_step_work(STATE_BASE + n),
        split_n=np.zeros(2 * n),
        split_state=np.zeros(2 * n, dtype=np.int64),
        power_fwork=np.zeros(least_power_fwork_size(n)),
        power_iwork=np.full(least_power_iwork_size(n), -1, dtype=np.int64),
        asked_for=np.full(6 + 2 * n, np.nan),
        searched_for=np.full(7 + 4 * n, np.nan),
        power=PowerWork(
            priced_m_s=np.zeros(n),
            inflow_command_n=np.empty((n, 2, power_points + 1)),
            inflow_power_w=np.empty((n, 2, power_points + 1)),
            inflow_full_n=np.empty((n, 2)),
            cut_lower_n=np.empty(n),
            cut_upper_n=np.empty(n),
            cut_f_n=np.empty(n),
            cut_split_n=np.empty(2 * n),
            cut_state=np.empty(2 * n, dtype=np.int64),
            hold_lower_n=np.empty(n),
            hold_upper_n=np.empty(n),
            hold_f_n=np.empty(n),
            hold_split_n=np.empty(2 * n),
            hold_state=np.empty(2 * n, dtype=np.int64),
        ),
    )


@njit(cache=True, inline="always")
def _thrust_at(x, model: ModelArrays, ws: Workspace):
    """Write each thruster's advance speed b_jᵀν_r into ``ws.advance_m_s`` and the thrust its command makes
    there into ``ws.thrust_n`` (ν_r = ν − [Rᵀv_c; 0] in the model's current, the thrust as
    ``dynamics.derivative_of`` applies it)."""
    b, gain, current = model.b_si, model.inflow_gain, model.current_ned_m_s
    advance, made = ws.advance_m_s, ws.thrust_n
    cn0, cn1, cn2 = current[0], current[1], current[2]
    q0, q1, q2, q3 = x[3], x[4], x[5], x[6]
    ur = x[7] - (
        (1.0 - 2.0 * (q2 * q2 + q3 * q3)) * cn0
        + 2.0 * (q1 * q2 + q3 * q0) * cn1
        + 2.0 * (q1 * q3 - q2 * q0) * cn2
    )
    vr = x[8] - (
        2.0 * (q1 * q2 - q3 * q0) * cn0
        + (1.0 - 2.0 * (q1 * q1 + q3 * q3)) * cn1
        + 2.0 * (q2 * q3 + q1 * q0) * cn2
    )
    wr = x[9] - (
        2.0 * (q1 * q3 + q2 * q0) * cn0
        + 2.0 * (q2 * q3 - q1 * q0) * cn1
        + (1.0 - 2.0 * (q1 * q1 + q2 * q2)) * cn2
    )
    for j in range(b.shape[1]):
        va = b[0, j] * ur + b[1, j] * vr + b[2, j] * wr + b[3, j] * x[10] + b[4, j] * x[11] + b[5, j] * x[12]
        advance[j] = va
        f = x[STATE_BASE + j]
        if f >= 0.0:
            made[j] = command_thrust_kernel(f, va, gain[j, 0])
        else:
            made[j] = -command_thrust_kernel(f, -va, gain[j, 1])


@njit(cache=True)
def run_closed_loop(
    x0,
    dt,
    command: Command,
    model: ModelArrays,
    ctrl: ControllerArrays,
    alloc: AllocatorArrays,
    ws: Workspace,
    trace: Trace,
):
    """Run ``trace.states.shape[0] − 1`` steps from ``x0``; return (steps done, status).

    ``command.wrench_si`` (K or 1, 6) is the scheduled wrench (open loop) or the commanded forces and
    extra moments (attitude hold). A run that diverges or whose allocation fails stops at that step;
    the outputs past the returned count are not meaningful. With ideal thrust the thrust state of the
    sample a step starts from is set to that step's thrusts.
    """
    # The trace, and the fields of the allocator and the workspace the loop itself reads, are unpacked
    # once, here, into the names the loop uses; the stages get the tuples whole and read each field where
    # they use it (``dynamics.derivative_of`` says why): the command, model, controller and workspace go
    # to the controller's stages (``_thrust_at``, ``control.scheduled_gains``, ``control_wrench``,
    # ``update_integral``), the model to ``rk4_step`` and ``thruster_power``, and the model, allocator
    # and workspace to the least-power stages (``_hold_bounds``, ``_reweight_held``,
    # ``_search_least_power``), and the allocator's prepared layout and work (``alloc.prepared``,
    # ``ws.allocation``) to the bounded allocator (``allocator.allocate_prepared``). The stages are called
    # from compiled code only, so they are compiled without the Python wrapper (``STAGE``).
    wrench = command.wrench_si
    states, f_cmd_out, asked_out, tau_cmd_out, residual_out, thrust_out, power_out, energy_out = trace
    alloc_min, alloc_max, ideal = alloc.f_min_n, alloc.f_max_n, alloc.ideal
    least_norm, full_rank, least_power = alloc.least_norm_si, alloc.full_rank, alloc.least_power
    alloc_state, f_cmd, energy_carried, cmd, advance, made = (
        ws.allocation.state,
        ws.f_cmd_n,
        ws.energy_j,
        ws.command_n,
        ws.advance_m_s,
        ws.thrust_n,
    )
    lower, upper, tau, tau_ext = ws.lower_n, ws.upper_n, ws.tau_si, ws.tau_ext_si
    step, asked_for = ws.step, ws.asked_for
    b = model.b_si
    gain = model.inflow_gain
    pw_n, pw_w, pw_full = model.power_command_n, model.power_w, model.power_full_n
    n_steps = states.shape[0] - 1
    n = b.shape[1]
    states[0, :] = x0
    energy = energy_carried[0]
    energy_out[0] = energy
    trial = np.empty(n)
    # The steps a search's choice is held at most (``_HOLD_S``).
    max_held = max(1, int(_HOLD_S / dt))
    root_max, root_min = np.empty(n), np.empty(n)
    for j in range(n):
        root_max[j] = math.sqrt(max(alloc_max[j], 0.0))
        root_min[j] = math.sqrt(max(-alloc_min[j], 0.0))
    # The least-norm shortcut is the allocator's answer only for a layout that controls every DoF, and
    # only while the last allocation left every thruster free.
    free = full_rank
    for j in range(n):
        if alloc_state[j] != 0:
            free = False
    factored = False
    for k in range(n_steps):
        x = states[k]
        kw = k if wrench.shape[0] > 1 else 0
        # Each thruster's advance speed and the thrust its command makes there; below, the most it can make
        # either way: a full command's thrust at that inflow.
        _thrust_at(x, model, ws)
        scheduled_gains(ctrl, model, x, ws)
        control_wrench(command, model, x, wrench[kw], ws)
        shortfall = 0.0
        scale = 1.0
        if ideal:
            # The wrench as commanded: least-norm thrusts in the state (no lag), and what B cannot make
            # (a rank-deficient layout) applied directly, so the vehicle feels exactly τ.
            for j in range(n):
                s = 0.0
                for i in range(6):
                    s += least_norm[j, i] * tau[i]
                f_cmd[j] = s
                cmd[j] = s
                made[j] = s
                x[STATE_BASE + j] = s
            for i in range(6):
                s = tau[i]
                for j in range(n):
                    s -= b[i, j] * f_cmd[j]
                tau_ext[i] = s
                residual_out[k, i] = 0.0
                tau_cmd_out[k, i] = tau[i]
        else:
            for j in range(n):
                # command_thrust_kernel at a full command, its square root taken once per call.
                va = advance[j]
                upper[j] = alloc_max[j] - gain[j, 0] * root_max[j] * va if va > 0.0 else alloc_max[j]
                lower[j] = alloc_min[j] - gain[j, 1] * root_min[j] * va if va < 0.0 else alloc_min[j]
                if upper[j] < 0.0:
                    upper[j] = 0.0
                if lower[j] > 0.0:
                    lower[j] = 0.0
            # While no thruster is at a bound the bounded allocation is the least-norm exact solution,
            # f = B⁺τ (its refinement converges there; allocator doc): tried first, and kept when it
            # stays strictly inside every bound. Otherwise the box QP, warm-started; from its second
            # call on H is the same, so it may reuse its factorisation (skipped steps leave it as it was;
            # the bounds may move with the inflow, which the factor does not depend on).
            inside = free and not least_power
            if inside:
                for j in range(n):
                    s = 0.0
                    for i in range(6):
                        s += least_norm[j, i] * tau[i]
                    if not (lower[j] < s < upper[j]):
                        inside = False
                        break
                    trial[j] = s
            it = 0
            if inside:
                for j in range(n):
                    f_cmd[j] = trial[j]
            elif least_power and _same_problem(asked_for, tau, lower, upper):
                # The same wrench within the same bounds as last step: the same thrusts. (Reweighting
                # from its own answer would creep on, slowly, towards idling a thruster.)
                pass
            elif least_power:
                # The power tables at the step's inflow, as the report prices a steady case (one truth),
                # with the speeds of still water priced as still (``_STILL_WATER_M_S``).
                priced = ws.power.priced_m_s
                _price_still_water(advance, priced)
                inflow_tables(
                    pw_n,
                    pw_w,
                    pw_full,
                    gain,
                    priced,
                    ws.power.inflow_command_n,
                    ws.power.inflow_power_w,
                    ws.power.inflow_full_n,
                )
                # The last search's choice of branches held while the wrench stays within _HOLD_SHARE of
                # the one it searched for (``_hold_bounds``): the reweighting alone, from the last answer,
                # with the branches that answer had off clamped and the floor it was found with.
                held = _hold_bounds(alloc, ws, max_held)
                if held:
                    it, held = _reweight_held(model, alloc, ws)
                if not held:
                    it = _search_least_power(model, alloc, ws)
            else:
                # The allocator's own kernel (``allocator.allocate_prepared``, shared with
                # ``BoundedAllocator`` and the batch), given the prepared layout and its work whole. Its
                # explicit signature also takes ``factored`` as a plain bool: a stage of its own was compiled
                # twice, once for the literal False of the first step (``tests/test_kernel_variants.py``).
                it = allocate_prepared(alloc.prepared, lower, upper, tau, f_cmd, ws.allocation, factored)
                if it >= 0:
                    factored = True
                    free = full_rank
                    for j in range(n):
                        if alloc_state[j] != 0:
                            free = False
            if it < 0:  # either allocator failed: the run stops at this step
                power_out[k] = thruster_power(x, model)
                for j in range(n):
                    thrust_out[k, j] = made[j]
                energy_carried[0] = energy
                return k, STATUS_ALLOCATOR_FAILED
            for i in range(6):
                s = tau[i]
                for j in range(n):
                    s -= b[i, j] * f_cmd[j]
                residual_out[k, i] = s
                tau_cmd_out[k, i] = tau[i]
                tau_ext[i] = 0.0
                shortfall = max(shortfall, abs(s))
                scale = max(scale, abs(tau[i]))
            # Each thrust asked for, as the command that makes it at the thruster's inflow.
            for j in range(n):
                fj = f_cmd[j]
                if fj == 0.0:
                    # Off: no command, no thrust (a command would first have to hold the propeller
                    # against the inflow, ``command_for_thrust_kernel``'s root, before it made any).
                    cmd[j] = 0.0
                elif fj > 0.0:
                    cmd[j] = command_for_thrust_kernel(fj, advance[j], gain[j, 0])
                else:
                    cmd[j] = -command_for_thrust_kernel(fj, -advance[j], gain[j, 1])
        for j in range(n):
            f_cmd_out[k, j] = cmd[j]
            asked_out[k, j] = f_cmd[j]
            thrust_out[k, j] = made[j]
        update_integral(command, ctrl, x, dt, shortfall > 1e-6 * scale, ws)
        power, used = rk4_step(x, cmd, tau_ext, dt, model, states[k + 1], step)
        power_out[k] = power
        energy += used
        energy_out[k + 1] = energy
        if not state_is_sane(states[k + 1]):
            energy_carried[0] = energy - used
            return k, STATUS_DIVERGED
    power_out[n_steps] = thruster_power(states[n_steps], model)
    _thrust_at(states[n_steps], model, ws)
    for j in range(n):
        thrust_out[n_steps, j] = made[j]
    energy_carried[0] = energy
    return n_steps, STATUS_OK


@njit(cache=True, **BORROWING)
def _same_problem(asked_for, tau, lower, upper):
    """Whether τ and the bounds equal those recorded in ``asked_for``; if not, record them (and say False)."""
    n = lower.shape[0]
    same = True
    for i in range(6):
        same = same and asked_for[i] == tau[i]
    for j in range(n):
        same = same and asked_for[6 + j] == lower[j] and asked_for[6 + n + j] == upper[j]
    if not same:
        for i in range(6):
            asked_for[i] = tau[i]
        for j in range(n):
            asked_for[6 + j] = lower[j]
            asked_for[6 + n + j] = upper[j]
    return same


#: An advance speed below this (m/s) is priced as still water by the least-power allocation (its tables, its
#: stepped branches and its traces). Against an inflow V_a that meets its jet a branch starts with the step
#: of the command that holds the propeller, (g·V_a)² (``power_allocation.inflow_tables``), and each stepped
#: branch is an on/off choice the search weighs and the hold keeps (``_hold_bounds``). A vehicle at station
#: is still only to rounding: its verticals meet ±1e-7 m/s, whose sign flips from step to step, and each
#: flip made a branch stepped that was not, for a step of 5e-14 W on a T200 (about 4.7·V_a² W). The choice
#: then never held, the off-search spent its stepped slots on those, and the on-search, seeing one locked
#: out, reweighted afresh: against 0.4 m/s the paper's saucer ran a 3.08-4.88 W sawtooth, 25 % over the
#: report's 3.34 W (now 3.34 W flat), and the sphere swapped its horizontals' fore/aft split (a near tie,
#: the sphere being fore/aft symmetric) 400 times in 10 s (``tests/test_sim_power.py``). At 1 mm/s the step
#: costs a T200 5 µW and shifts its smallest table point by 0.3 % of its thrust: too little to pay for any
#: choice, and far above the rounding of a still vehicle. The thrusts are still commanded, and their limits
#: set, at the true inflow.
_STILL_WATER_M_S = 1e-3


@njit(cache=True, inline="always")
def _price_still_water(advance, priced):
    """Write each advance speed (m/s) as the least-power allocation prices it into ``priced``: the speed
    itself, or 0 within ``_STILL_WATER_M_S`` of still water."""
    for j in range(advance.shape[0]):
        priced[j] = advance[j] if abs(advance[j]) >= _STILL_WATER_M_S else 0.0


#: A least-power thrust below this share of the largest is a trace the reweighting left (as the report's).
_TRACE_SHARE = 0.02
#: The share of power switching the traces off must save.
_CUT_MARGIN = 0.02
#: The last search's choice of running branches is held while each component of the wrench, weighted
#: (W^½τ), stays within this share of the largest of the wrench searched for (``_hold_bounds``).
_HOLD_SHARE = 0.01
#: ... and while each thruster's advance speed stays within this much (m/s) of its speed then: the inflow
#: moves every choice's power (a stepped branch's start, the command that holds its propeller against the
#: water, draws about as V_a³), so a choice searched for at one speed is not the least-power one at another
#: (the paper's oval at 1.5 N against 0.4 m/s ran all four horizontals from its first search as it sped up,
#: where one pair is cheapest; ``tests/test_sim_power.py``).
_HOLD_INFLOW = 0.005
#: ... and for no longer than this (s): a search then runs from the held answer whatever moved, so where
#: the run settles is a search's answer, as it is without the hold. A search keeps a choice it would not
#: pick afresh unless the other saves the steps of the branches it starts (``allocate_least_power``): the
#: paper's oval at 1.5 N against 0.4 m/s may take the aft pair alone where the front pair alone costs up to
#: 20 % less, and leaves it on a step whose wrench and inflow happen to tip the search (about 10 s later
#: without the hold, in 5 of 20 runs perturbed by 1e-9 to 2e-3 m/s of current or 1e-12 m of depth). Searched
#: every 0.2 s, such a run waited up to 40 s; every 0.05 s, 2 of the 20 took the aft pair, for about 10 s.
_HOLD_S = 0.05
#: ... and while no thrust of the held choice's moves more than this share of the largest the search found:
#: on stair-stepped tables the reweighting alone may jump from one local minimum of the power to another
#: that the search would not have kept (the paper's oval at 1.5 N against 0.4 m/s, all four horizontals
#: in a near tie of front- and aft-heavy splits, jumped to the aft-heavy one and on to the aft pair alone,
#: 20 % dearer than the front pair, which the step charged for starting it kept, for up to 27 s searched
#: every 0.2 s).
_HOLD_MOVE = 0.02
#: A held choice must make the wrench to this share of its size (weighted, as ``_HOLD_SHARE``): where the
#: wrench cannot be made, every step searches.
_HOLD_MISS = 1e-7


@njit(cache=True, **STAGE, **BORROWING)
def _hold_bounds(alloc: AllocatorArrays, ws: Workspace, max_held):
    """Whether the last search's choice may be held for the step's τ; if so, write the bounds that hold it
    (``PowerWork.hold_lower_n``, ``hold_upper_n``).

    The on/off choices of the branches that start with a step (``start_power``) are what the least-power
    allocation searches, 16-64 reweightings a call (``allocate_least_power``'s off- and on-searches);
    the rest is the reweighting, which follows the wrench and the inflow smoothly. The choice is held
    while the wrench stays within ``_HOLD_SHARE`` of the one last searched for, every advance speed within
    ``_HOLD_INFLOW`` of its speed then, the same branches start with a step, and for ``max_held`` steps
    at most: the stepped branches the last answer has off are clamped off (their bound set to 0) and the
    others stay free, so each step still finds the least-power thrusts of that choice. A search keeps
    its warm start's choice unless another saves ``_SWITCH_SHARE`` (1 %) of the power, and a choice's
    power moves with the wrench by about the same share as the wrench, so holding it over 1 % of the
    wrench costs at most a percent or two of the power a search would have saved, and only until the
    wrench, the inflow or the clock moves on."""
    searched_for, tau, weights, power = ws.searched_for, ws.tau_si, alloc.wrench_weights, ws.power
    n = ws.lower_n.shape[0]
    if math.isnan(searched_for[0]) or searched_for[6 + 4 * n] >= max_held:
        return False
    scale = 0.0
    for i in range(6):
        scale = max(scale, abs(searched_for[i]) * math.sqrt(weights[i]))
    for i in range(6):
        if abs(tau[i] - searched_for[i]) * math.sqrt(weights[i]) > _HOLD_SHARE * scale:
            return False
    for j in range(n):
        if abs(ws.advance_m_s[j] - searched_for[6 + 2 * n + j]) > _HOLD_INFLOW:
            return False
    hold_lower, hold_upper = power.hold_lower_n, power.hold_upper_n
    for j in range(n):
        hold_lower[j] = ws.lower_n[j]
        hold_upper[j] = ws.upper_n[j]
    for k in range(2 * n):
        stepped = (
            start_power(power.inflow_command_n, power.inflow_power_w, power.inflow_full_n, k % n, k // n)
            > 0.0
        )
        if stepped != (searched_for[6 + k] == 1.0):
            return False
        if stepped and ws.split_n[k] == 0.0:
            if k < n:
                hold_upper[k] = 0.0
            else:
                hold_lower[k - n] = 0.0
    return True


@njit(cache=True, **STAGE, **BORROWING)
def _reweight_held(model: ModelArrays, alloc: AllocatorArrays, ws: Workspace):
    """The reweighting alone from the last answer, within the bounds that hold the last search's choice
    (``_hold_bounds``) and with the floor it was found with; kept if the choice still holds
    (``_still_holds``), else the step's warm start is put back for the search. Returns (the allocator's
    passes or its negative code, whether the choice held)."""
    power = ws.power
    n = ws.f_cmd_n.shape[0]
    for k in range(2 * n):
        power.hold_split_n[k] = ws.split_n[k]
        power.hold_state[k] = ws.split_state[k]
    for j in range(n):
        power.hold_f_n[j] = ws.f_cmd_n[j]
    it = allocate_least_power(
        model.b_si,
        alloc.wrench_weights,
        DEFAULT_REGULARIZATION,
        power.hold_lower_n,
        power.hold_upper_n,
        ws.tau_si,
        PowerTables(
            _read_only(power.inflow_command_n),
            _read_only(power.inflow_power_w),
            _read_only(power.inflow_full_n),
        ),
        ws.f_cmd_n,
        ws.split_n,
        ws.split_state,
        ws.power_fwork,
        ws.power_iwork,
        DEFAULT_MAX_OUTER,
        DEFAULT_TOLERANCE,
        ON_FLOOR if ws.power_iwork[8 * n] == 1 else 0.0,
        False,
    )
    held = it >= 0 and _still_holds(model, alloc, ws)
    if held:
        ws.searched_for[6 + 4 * n] += 1.0
    else:
        for k in range(2 * n):
            ws.split_n[k] = power.hold_split_n[k]
            ws.split_state[k] = power.hold_state[k]
        for j in range(n):
            ws.f_cmd_n[j] = power.hold_f_n[j]
    return it, held


@njit(cache=True, **STAGE, **BORROWING)
def _still_holds(model: ModelArrays, alloc: AllocatorArrays, ws: Workspace):
    """Whether a held choice's thrusts f make τ (to ``_HOLD_MISS``) with the same stepped branches running
    as before (``PowerWork.hold_split_n``, the last step's split; ``Workspace.split_n`` now): a clamped
    branch may be needed, or the reweighting may have run a stepped branch down to 0, which is a new choice
    (at 0 the hold would clamp it off from the next step on, where the search may start it again), and the
    step searches. (Traces of thrust the search kept are held with its choice: ``_cut_traces`` found
    switching them off did not pay.)"""
    b, weights, tau, f, searched_for = (
        model.b_si,
        alloc.wrench_weights,
        ws.tau_si,
        ws.f_cmd_n,
        ws.searched_for,
    )
    was, split = ws.power.hold_split_n, ws.split_n
    n = f.shape[0]
    for k in range(2 * n):
        if searched_for[6 + k] == 1.0 and was[k] > 0.0 and split[k] == 0.0:
            return False
    top = 0.0
    for j in range(n):
        top = max(top, abs(searched_for[6 + 3 * n + j]))
    for j in range(n):
        if abs(f[j] - searched_for[6 + 3 * n + j]) > _HOLD_MOVE * top:
            return False
    miss, scale = 0.0, 0.0
    for i in range(6):
        s = tau[i]
        for j in range(n):
            s -= b[i, j] * f[j]
        w = math.sqrt(weights[i])
        miss = max(miss, abs(s) * w)
        scale = max(scale, abs(tau[i]) * w)
    return miss <= _HOLD_MISS * scale


@njit(cache=True, inline="always")
def _is_trace(f, j, top, advance, gain):
    """Whether thruster j's thrust is a trace reweighting left: not 0, below ``_TRACE_SHARE`` of the largest
    ``top``, against an inflow that meets its jet (its start costs a command that holds the propeller)."""
    va = advance[j] if f[j] > 0.0 else -advance[j]
    g = gain[j, 0] if f[j] > 0.0 else gain[j, 1]
    return f[j] != 0.0 and abs(f[j]) < _TRACE_SHARE * top and va * g > 0.0


@njit(cache=True, **STAGE, **BORROWING)
def _search_least_power(model: ModelArrays, alloc: AllocatorArrays, ws: Workspace):
    """The least-power allocation of the step's τ within its bounds, with its searches on the step's inflow
    tables (``PowerWork``), warm-started from and written into the workspace's thrusts and split; then its
    traces cut (``_cut_traces``); record the wrench and the stepped branches it searched for
    (``_hold_bounds``). Returns the allocator's passes (≥ 0) or its negative code."""
    power, searched_for = ws.power, ws.searched_for
    f = ws.f_cmd_n
    n = f.shape[0]
    it = allocate_least_power(
        model.b_si,
        alloc.wrench_weights,
        DEFAULT_REGULARIZATION,
        ws.lower_n,
        ws.upper_n,
        ws.tau_si,
        PowerTables(
            _read_only(power.inflow_command_n),
            _read_only(power.inflow_power_w),
            _read_only(power.inflow_full_n),
        ),
        f,
        ws.split_n,
        ws.split_state,
        ws.power_fwork,
        ws.power_iwork,
        DEFAULT_MAX_OUTER,
        DEFAULT_TOLERANCE,
        0.0,
        True,
    )
    if it < 0:
        searched_for[0] = np.nan
        return it
    code = _cut_traces(model, alloc, ws)
    if code < 0:
        searched_for[0] = np.nan
        return code
    for i in range(6):
        searched_for[i] = ws.tau_si[i]
    for k in range(2 * n):
        searched_for[6 + k] = (
            1.0
            if start_power(power.inflow_command_n, power.inflow_power_w, power.inflow_full_n, k % n, k // n)
            > 0.0
            else 0.0
        )
    for j in range(n):
        searched_for[6 + 2 * n + j] = ws.advance_m_s[j]
        searched_for[6 + 3 * n + j] = f[j]
    searched_for[6 + 4 * n] = 0.0
    return it


@njit(cache=True, **STAGE, **BORROWING)
def _inflow_power(model: ModelArrays, f, advance):
    """The thrusters' power (W) at thrusts f against their inflow: each command at its inflow, 0 W when off."""
    pw_n, pw_w, gain = model.power_command_n, model.power_w, model.inflow_gain
    total = 0.0
    for j in range(f.shape[0]):
        if f[j] > 0.0:
            total += branch_power(pw_n, pw_w, j, 0, command_for_thrust_kernel(f[j], advance[j], gain[j, 0]))
        elif f[j] < 0.0:
            total += branch_power(pw_n, pw_w, j, 1, command_for_thrust_kernel(f[j], -advance[j], gain[j, 1]))
    return total


@njit(cache=True, **STAGE, **BORROWING)
def _cut_traces(model: ModelArrays, alloc: AllocatorArrays, ws: Workspace):
    """Against an inflow, switch off the traces of thrust reweighting leaves in the workspace's thrusts when
    that makes the same wrench for less power: a trace costs the command that holds its propeller against
    the inflow (the report does the same, ``PowerLayout._least_power``), as priced (``PowerWork.priced_m_s``).
    Returns 0, or the allocator's negative code."""
    b, weights, tau, gain, advance = (
        model.b_si,
        alloc.wrench_weights,
        ws.tau_si,
        model.inflow_gain,
        ws.power.priced_m_s,
    )
    f, split, split_state, iwork, power = ws.f_cmd_n, ws.split_n, ws.split_state, ws.power_iwork, ws.power
    lo2, hi2, f2, split2, state2 = (
        power.cut_lower_n,
        power.cut_upper_n,
        power.cut_f_n,
        power.cut_split_n,
        power.cut_state,
    )
    n = f.shape[0]
    top = 0.0
    for j in range(n):
        top = max(top, abs(f[j]))
    cut = False
    for j in range(n):
        trace = _is_trace(f, j, top, advance, gain)
        lo2[j] = 0.0 if trace else ws.lower_n[j]
        hi2[j] = 0.0 if trace else ws.upper_n[j]
        cut = cut or trace
    if not cut:
        return 0
    for k in range(2 * n):
        split2[k] = split[k]
        state2[k] = split_state[k]
    # The flag the allocator carries between calls (whether its answer is the on-search's) goes with the
    # answer kept (``power_allocation.on_search_slot``: 8N).
    slot = 8 * n
    flag = iwork[slot]
    it = allocate_least_power(
        b,
        weights,
        DEFAULT_REGULARIZATION,
        lo2,
        hi2,
        tau,
        PowerTables(
            _read_only(model.power_command_n), _read_only(model.power_w), _read_only(model.power_full_n)
        ),
        f2,
        split2,
        state2,
        ws.power_fwork,
        iwork,
        DEFAULT_MAX_OUTER,
        DEFAULT_TOLERANCE,
        0.0,
        True,
    )
    if it < 0:
        return it
    miss, miss2, scale = 0.0, 0.0, 0.0
    for i in range(6):
        s1 = tau[i]
        s2 = tau[i]
        for j in range(n):
            s1 -= b[i, j] * f[j]
            s2 -= b[i, j] * f2[j]
        w = math.sqrt(weights[i])
        miss = max(miss, abs(s1) * w)
        miss2 = max(miss2, abs(s2) * w)
        scale = max(scale, abs(tau[i]) * w)
    # Only a clear saving switches the traces off, so that a near tie cannot flip from step to step.
    if miss2 <= miss + 1e-9 * scale and _inflow_power(model, f2, advance) < (
        1.0 - _CUT_MARGIN
    ) * _inflow_power(model, f, advance):
        for j in range(n):
            f[j] = f2[j]
        for k in range(2 * n):
            split[k] = split2[k]
            split_state[k] = state2[k]
    else:
        iwork[slot] = flag
    return 0


@dataclass(frozen=True, eq=False)
class Chunk:
    """What one ``LoopRunner.run`` produced: ``done`` steps (``states`` has done + 1 rows, from the
    chunk's start), the per-step records, and the status (``STATUS_*``)."""

    t0_s: float
    states: np.ndarray
    f_cmd_n: np.ndarray
    """(done, N) each step's commands, as the thrust each makes at rest (N): what the lag follows."""
    tau_cmd_si: np.ndarray
    residual_si: np.ndarray
    done: int
    status: int
    thrust_asked_n: np.ndarray
    """(done, N) the allocator's thrusts (N), at each step's inflow."""
    thrust_n: np.ndarray
    """(done + 1, N) the thrust each thruster makes at each sample (N, at its inflow)."""
    power_w: np.ndarray
    """(done + 1,) the thrusters' electrical power at each sample (W)."""
    energy_j: np.ndarray
    """(done + 1,) the thrusters' energy used since the run began, at each sample (J)."""


class LoopRunner:
    """The one runner of the compiled loop for a model, shared by ``simulate`` and the live studio.

    Builds the model's, controller's and allocator's arrays once per layout, validates the step against
    the thrusters' lags, and keeps the vehicle's state and the loop's carried state between ``run``
    calls. ``max_wrench`` (6, 2) is the layout's most negative and most positive pure force/moment per
    DoF (the analysis' ``max_wrench``): the controller's weights and the integrals' clamp.
    """

    def __init__(
        self,
        model: SimModel,
        max_wrench: np.ndarray,
        *,
        dt: float,
        ideal_thrust: bool = False,
        allocation: Allocation = "least-power",
    ) -> None:
        if not ideal_thrust:
            check_time_step(dt, model.time_constant_s, model.thruster_names)
        self.dt = float(dt)
        self.ideal_thrust = bool(ideal_thrust)
        self.source_model = model
        self.model = model.ideal() if ideal_thrust else model
        self.max_wrench = np.asarray(max_wrench, dtype=float)
        if allocation not in ("least-power", "least-norm"):
            raise ValueError(f"allocation must be 'least-power' or 'least-norm', got {allocation!r}")
        #: How the thrusts are chosen: least power needs every thruster's curve, else least norm.
        self.allocation: Allocation = (
            "least-power" if allocation == "least-power" and model.has_power else "least-norm"
        )
        self.allocator = _allocator(model, ideal_thrust, self.allocation == "least-power")
        self.workspace = new_workspace(model.n_thrusters, self.model.arrays.power_command_n.shape[2])
        self.x = initial_state(model.n_thrusters)
        self.t_s = 0.0

    @functools.cached_property
    def controller(self) -> ControllerArrays:
        """The controller's gain schedule, designed on first use (a few ms; cached per layout), so a layout
        edit under a running live simulation costs its designer nothing until the next frame."""
        return _controller(self.source_model, self.max_wrench, self.ideal_thrust, self.dt)

    @property
    def n_thrusters(self) -> int:
        """N."""
        return self.model.n_thrusters

    def reset_controller(self) -> None:
        """Zero the integrals (a new command) without touching the vehicle."""
        self.workspace.integral[:] = 0.0

    def set_state(self, x: np.ndarray, *, t_s: float | None = None, energy_j: float | None = None) -> None:
        """Put the vehicle in state ``x`` (13 + N), optionally at time ``t_s`` with ``energy_j`` used so far."""
        self.x = np.array(x, dtype=float)
        if t_s is not None:
            self.t_s = float(t_s)
        if energy_j is not None:
            self.workspace.energy_j[0] = float(energy_j)

    @property
    def energy_j(self) -> float:
        """The thrusters' energy used since the run began (J)."""
        return float(self.workspace.energy_j[0])

    def run(self, steps: int, command: Command) -> Chunk:
        """Advance ``steps`` steps under ``command`` and return what happened (see ``Chunk``)."""
        n = self.n_thrusters
        trace = new_trace(steps, n)
        done, status = run_closed_loop(
            self.x,
            self.dt,
            command,
            self.model.arrays,
            self.controller,
            self.allocator,
            self.workspace,
            trace,
        )
        t0 = self.t_s
        self.x = trace.states[done].copy()
        self.t_s = t0 + done * self.dt
        return Chunk(
            t0,
            trace.states[: done + 1],
            trace.f_cmd_n[:done],
            trace.tau_cmd_si[:done],
            trace.residual_si[:done],
            int(done),
            int(status),
            trace.thrust_asked_n[:done],
            trace.thrust_n[: done + 1],
            trace.power_w[: done + 1],
            trace.energy_j[: done + 1],
        )


def command(
    mode: int, wrench_si: np.ndarray | None, target_position_m: np.ndarray, target_quaternion: np.ndarray
) -> Command:
    """Return a ``Command`` with arrays of the kernel's dtype and shape (a (6,) wrench is held)."""
    if mode not in (MODE_OPEN_LOOP, MODE_HOLD_ATTITUDE, MODE_POSE):
        raise ValueError(f"unknown mode {mode!r}")
    w = np.zeros((1, 6)) if wrench_si is None else np.ascontiguousarray(np.atleast_2d(wrench_si), dtype=float)
    return Command(
        int(mode),
        w,
        np.ascontiguousarray(target_position_m, dtype=float),
        np.ascontiguousarray(target_quaternion, dtype=float),
    )


#: Controller designs by model and step: a run set up again for the same layout (the comparison's
#: bisections, the benchmark, a live reset) does not solve its Riccati equations again.
_CONTROLLERS: dict[tuple, ControllerArrays] = {}
_CACHE_SIZE = 64


def _controller(model: SimModel, max_wrench: np.ndarray, ideal_thrust: bool, dt: float) -> ControllerArrays:
    key = (
        model.still_water_key,
        np.asarray(max_wrench, dtype=float).tobytes(),
        bool(ideal_thrust),
        float(dt),
        round(float(np.linalg.norm(model.current_ned)), 9),
    )
    found = _CONTROLLERS.get(key)
    if found is None:
        found = _design(model, max_wrench, ideal_thrust, dt)
        if len(_CONTROLLERS) >= _CACHE_SIZE:
            _CONTROLLERS.pop(next(iter(_CONTROLLERS)))
        _CONTROLLERS[key] = found
    return found


def _design(model: SimModel, max_wrench: np.ndarray, ideal_thrust: bool, dt: float) -> ControllerArrays:
    return design_controller(
        planes=model.linear_planes(),
        b=model.b,
        time_constant_s=model.time_constant_s,
        ideal_thrust=ideal_thrust,
        capacity_si=np.abs(max_wrench).max(axis=1),
        moment_capacity_nm=np.minimum(-max_wrench[3:, 0], max_wrench[3:, 1]),
        dt=dt,
        current_m_s=float(np.linalg.norm(model.current_ned)),
    )


#: Allocator layouts by content (B, limits, reference length, drive): a run set up again for the same
#: layout (``simulate`` per call, a live reset) does not factor B again (a pseudo-inverse, a rank and the
#: box QP's matrices, 0.4 ms of a 10 s least-norm run's 4.6 ms). Every array in them is read-only.
_ALLOCATORS: dict[tuple, AllocatorArrays] = {}


def _allocator(model: SimModel, ideal_thrust: bool, least_power: bool) -> AllocatorArrays:
    key = (
        np.asarray(model.b, dtype=float).tobytes(),
        np.asarray(model.f_min, dtype=float).tobytes(),
        np.asarray(model.f_max, dtype=float).tobytes(),
        float(model.reference_length_m),
        bool(ideal_thrust),
        bool(least_power),
    )
    found = _ALLOCATORS.get(key)
    if found is None:
        found = _build_allocator(model, ideal_thrust, least_power)
        if len(_ALLOCATORS) >= _CACHE_SIZE:
            _ALLOCATORS.pop(next(iter(_ALLOCATORS)))
        _ALLOCATORS[key] = found
    return found


def _build_allocator(model: SimModel, ideal_thrust: bool, least_power: bool) -> AllocatorArrays:
    alloc = BoundedAllocator.from_layout(
        model.b, model.f_min, model.f_max, reference_length_m=model.reference_length_m
    )
    # Weighted least norm: scale the moment rows by 1/L (as the allocator weighs them) before the
    # pseudo-inverse, so a rank-deficient layout's best fit treats N and N·m alike.
    sqrt_w = np.sqrt(alloc.wrench_weights)
    least_norm = np.linalg.pinv(sqrt_w[:, None] * np.asarray(model.b)) * sqrt_w[None, :]
    least_norm = np.ascontiguousarray(least_norm)
    least_norm.setflags(write=False)
    full_rank = bool(np.linalg.matrix_rank(sqrt_w[:, None] * np.asarray(model.b)) == 6)
    return AllocatorArrays(
        alloc.prepared,
        alloc.f_min_n,
        alloc.f_max_n,
        bool(ideal_thrust),
        least_norm,
        full_rank,
        bool(least_power),
        np.ascontiguousarray(alloc.wrench_weights),
    )

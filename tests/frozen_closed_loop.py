"""The closed loop's kernel as main had it at a38cba9, before its least-power stages took the model,
allocator and workspace named tuples (issue 24 item 4): a frozen copy, for ``tests/test_least_power_tuples.py``
and ``tests/test_loop_tuples.py``.

Verbatim from ``studio/sim/closed_loop.py`` at a38cba9 (``Workspace``, ``new_workspace``, ``run_closed_loop``
and the least-power stages it calls positionally, ``_hold_bounds`` to ``_cut_traces``), and at its end the
controller's stages it calls positionally, verbatim from b7f3001 (``_thrust_at``, ``scheduled_gains``,
``control_wrench``, ``update_integral``, before they too took the tuples), and the bounded allocator's
kernel it calls positionally, ``allocate_prepared``, verbatim from ``studio/sim/allocator.py`` at fdafa33
(before it took the prepared layout and its work as tuples), except that nothing is cached (``cache=False``):
numba keys a cached kernel on its own file only, and these inline ``studio``'s kernels, which
``studio._numba_cache`` guards for ``studio``'s own caches but not for this file's. The one line not verbatim
unpacks ``AllocatorArrays``, whose prepared layout is now a tuple of its own (``allocator.PreparedAllocation``).
One change since is made here as in ``studio`` so that the comparison stays meaningful: the least-power
stages price an advance speed within ``_STILL_WATER_M_S`` of still water as still (``priced``, written by
``studio``'s own ``_price_still_water`` and passed to ``inflow_tables`` and ``_cut_traces``; the hold still
compares the true speeds).
What the copy did not change it imports from ``studio``, so both loops run the same compiled least-power
allocator, box QP and integrator.
Delete this file and its tests when the loop is meant to behave differently.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple, cast

import numpy as np
from numba import njit, types

from studio.physics.box_qp import BORROWING, F1, F1_IN, F2_IN, I1, read_only, solve_box_qp
from studio.physics.power_allocation import (
    DEFAULT_MAX_OUTER,
    DEFAULT_REGULARIZATION,
    DEFAULT_TOLERANCE,
    ON_FLOOR,
    PowerTables,
    allocate_least_power,
    branch_power,
    inflow_tables,
    least_power_fwork_size,
    least_power_iwork_size,
    start_power,
)
from studio.physics.propeller import command_for_thrust_kernel, command_thrust_kernel
from studio.physics.quaternion import rotation_matrix_into
from studio.sim.allocator import _REFINE_TOL, fwork_size, iwork_size
from studio.sim.closed_loop import (
    _CUT_MARGIN,
    _HOLD_INFLOW,
    _HOLD_MISS,
    _HOLD_MOVE,
    _HOLD_S,
    _HOLD_SHARE,
    _TRACE_SHARE,
    STATUS_ALLOCATOR_FAILED,
    STATUS_DIVERGED,
    STATUS_OK,
    AllocatorArrays,
    Command,
    Trace,
    _price_still_water,
    _same_problem,
)
from studio.sim.control import (
    INTEGRATION_ZONE_M,
    INTEGRATION_ZONE_RAD,
    MODE_HOLD_ATTITUDE,
    MODE_OPEN_LOOP,
    STEADY_RATE_RAD_S,
    STEADY_SPEED_M_S,
    ControllerArrays,
    pose_errors,
)
from studio.sim.dynamics import STATE_BASE, ModelArrays, restoring, thruster_power
from studio.sim.integrator import StepWork, new_step_work, rk4_step, state_is_sane

#: ``box_qp.read_only`` as the type checker sees it. The frozen kernels call today's least-power allocator,
#: which takes its tables as one read-only ``PowerTables`` since oracle32: only those three calls changed.
_read_only = cast("Callable[[np.ndarray], np.ndarray]", read_only)


class Workspace(NamedTuple):
    """Caller-owned memory of the loop, and the state it carries from one call to the next (integrals,
    the last thrust command — the allocator's warm start — and its active set), so a live run in
    chunks is the one-piece run."""

    fwork: np.ndarray
    iwork: np.ndarray
    alloc_state: np.ndarray
    """(N,) int64, carried."""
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


def new_workspace(n_thrusters: int) -> Workspace:
    """Return a fresh workspace (zero integrals, zero warm start) for N thrusters."""
    n = n_thrusters
    return Workspace(
        fwork=np.zeros(fwork_size(n)),
        iwork=np.zeros(iwork_size(n), dtype=np.int64),
        alloc_state=np.zeros(n, dtype=np.int64),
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
    )


@njit(cache=False)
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
    # The command, trace, allocator and workspace are unpacked once, here, into the names the loop uses;
    # the model goes on whole to ``rk4_step`` and ``thruster_power``, which read each field where they
    # use it (``dynamics.derivative_of`` says why).
    mode, wrench, target_pos, target_q = command
    states, f_cmd_out, asked_out, tau_cmd_out, residual_out, thrust_out, power_out, energy_out = trace
    (
        prepared,
        alloc_min,
        alloc_max,
        ideal,
        least_norm,
        full_rank,
        least_power,
        wrench_weights,
    ) = alloc
    h, btw, eps, max_iter, max_refine = prepared
    (
        fwork,
        iwork,
        alloc_state,
        f_cmd,
        integral,
        energy_carried,
        cmd,
        advance,
        made,
        lower,
        upper,
        tau,
        tau_ext,
        kp,
        kd,
        kv,
        kt,
        ki,
        feedback,
        scratch,
        step,
        split,
        split_state,
        power_fwork,
        power_iwork,
        asked_for,
        searched_for,
    ) = ws
    capacity = ctrl.capacity_si
    b = model.b_si
    gain = model.inflow_gain
    pw_n, pw_w, pw_full = model.power_command_n, model.power_w, model.power_full_n
    current = model.current_ned_m_s
    cn0, cn1, cn2 = current[0], current[1], current[2]
    weight, buoyancy, r_g, r_b = model.weight_n, model.buoyancy_n, model.r_g_m, model.r_b_m
    n_steps = states.shape[0] - 1
    n = b.shape[1]
    states[0, :] = x0
    energy = energy_carried[0]
    energy_out[0] = energy
    trial = np.empty(n)
    priced = np.empty(n)
    # The power tables at each step's inflow, as the report prices a steady case (one truth).
    in_n, in_w, in_full = (
        np.empty((n, 2, pw_n.shape[2] + 1)),
        np.empty((n, 2, pw_n.shape[2] + 1)),
        np.empty((n, 2)),
    )
    cut_lower, cut_upper, cut_f = np.empty(n), np.empty(n), np.empty(n)
    cut_split, cut_state = np.empty(2 * n), np.empty(2 * n, dtype=np.int64)
    hold_lower, hold_upper, hold_f = np.empty(n), np.empty(n), np.empty(n)
    hold_split, hold_state = np.empty(2 * n), np.empty(2 * n, dtype=np.int64)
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
        _thrust_at(x, cn0, cn1, cn2, b, gain, advance, made)
        scheduled_gains(ctrl, x, current, b, made, kp, kd, kv, kt, ki, feedback)
        control_wrench(
            mode,
            x,
            wrench[kw],
            target_pos,
            target_q,
            integral,
            kp,
            kd,
            kv,
            kt,
            ki,
            feedback,
            weight,
            buoyancy,
            r_g,
            r_b,
            tau,
            scratch,
        )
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
                _price_still_water(advance, priced)
                inflow_tables(pw_n, pw_w, pw_full, gain, priced, in_n, in_w, in_full)
                # The last search's choice of branches held while the wrench stays within _HOLD_SHARE of
                # the one it searched for (``_hold_bounds``): the reweighting alone, from the last answer,
                # with the branches that answer had off clamped and the floor it was found with.
                held = _hold_bounds(
                    searched_for,
                    tau,
                    wrench_weights,
                    advance,
                    max_held,
                    in_n,
                    in_w,
                    in_full,
                    split,
                    lower,
                    upper,
                    hold_lower,
                    hold_upper,
                )
                if held:
                    for k2 in range(2 * n):
                        hold_split[k2] = split[k2]
                        hold_state[k2] = split_state[k2]
                    for j in range(n):
                        hold_f[j] = f_cmd[j]
                    it = allocate_least_power(
                        b,
                        wrench_weights,
                        DEFAULT_REGULARIZATION,
                        hold_lower,
                        hold_upper,
                        tau,
                        PowerTables(_read_only(in_n), _read_only(in_w), _read_only(in_full)),
                        f_cmd,
                        split,
                        split_state,
                        power_fwork,
                        power_iwork,
                        DEFAULT_MAX_OUTER,
                        DEFAULT_TOLERANCE,
                        ON_FLOOR if power_iwork[8 * n] == 1 else 0.0,
                        False,
                    )
                    held = it >= 0 and _still_holds(
                        b, wrench_weights, tau, f_cmd, searched_for, hold_split, split
                    )
                    if held:
                        searched_for[6 + 4 * n] += 1.0
                    else:
                        for k2 in range(2 * n):
                            split[k2] = hold_split[k2]
                            split_state[k2] = hold_state[k2]
                        for j in range(n):
                            f_cmd[j] = hold_f[j]
                if not held:
                    it = _search_least_power(
                        b,
                        wrench_weights,
                        lower,
                        upper,
                        tau,
                        pw_n,
                        pw_w,
                        pw_full,
                        gain,
                        advance,
                        priced,
                        in_n,
                        in_w,
                        in_full,
                        f_cmd,
                        split,
                        split_state,
                        power_fwork,
                        power_iwork,
                        cut_lower,
                        cut_upper,
                        cut_f,
                        cut_split,
                        cut_state,
                        searched_for,
                    )
            else:
                it = allocate_prepared(
                    h,
                    btw,
                    eps,
                    lower,
                    upper,
                    tau,
                    f_cmd,
                    alloc_state,
                    fwork,
                    iwork,
                    max_iter,
                    max_refine,
                    factored,
                )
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
        update_integral(
            mode, x, target_pos, target_q, integral, dt, shortfall > 1e-6 * scale, ki, capacity, scratch
        )
        power, used = rk4_step(x, cmd, tau_ext, dt, model, states[k + 1], step)
        power_out[k] = power
        energy += used
        energy_out[k + 1] = energy
        if not state_is_sane(states[k + 1]):
            energy_carried[0] = energy - used
            return k, STATUS_DIVERGED
    power_out[n_steps] = thruster_power(states[n_steps], model)
    _thrust_at(states[n_steps], cn0, cn1, cn2, b, gain, advance, made)
    for j in range(n):
        thrust_out[n_steps, j] = made[j]
    energy_carried[0] = energy
    return n_steps, STATUS_OK


@njit(cache=False)
def _hold_bounds(
    searched_for,
    tau,
    weights,
    advance,
    max_held,
    in_n,
    in_w,
    in_full,
    split,
    lower,
    upper,
    hold_lower,
    hold_upper,
):
    """Whether the last search's choice may be held for τ; if so, write the bounds that hold it.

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
    n = lower.shape[0]
    if math.isnan(searched_for[0]) or searched_for[6 + 4 * n] >= max_held:
        return False
    scale = 0.0
    for i in range(6):
        scale = max(scale, abs(searched_for[i]) * math.sqrt(weights[i]))
    for i in range(6):
        if abs(tau[i] - searched_for[i]) * math.sqrt(weights[i]) > _HOLD_SHARE * scale:
            return False
    for j in range(n):
        if abs(advance[j] - searched_for[6 + 2 * n + j]) > _HOLD_INFLOW:
            return False
    for j in range(n):
        hold_lower[j] = lower[j]
        hold_upper[j] = upper[j]
    for k in range(2 * n):
        stepped = start_power(in_n, in_w, in_full, k % n, k // n) > 0.0
        if stepped != (searched_for[6 + k] == 1.0):
            return False
        if stepped and split[k] == 0.0:
            if k < n:
                hold_upper[k] = 0.0
            else:
                hold_lower[k - n] = 0.0
    return True


@njit(cache=False)
def _still_holds(b, weights, tau, f, searched_for, was, split):
    """Whether a held choice's thrusts f make τ (to ``_HOLD_MISS``) with the same stepped branches running
    as before (``was``, the last step's split; ``split`` now): a clamped branch may be needed, or the
    reweighting may have run a stepped branch down to 0, which is a new choice (at 0 the hold would clamp
    it off from the next step on, where the search may start it again), and the step searches. (Traces of
    thrust the search kept are held with its choice: ``_cut_traces`` found switching them off did not
    pay.)"""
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


@njit(cache=False, inline="always")
def _is_trace(f, j, top, advance, gain):
    """Whether thruster j's thrust is a trace reweighting left: not 0, below ``_TRACE_SHARE`` of the largest
    ``top``, against an inflow that meets its jet (its start costs a command that holds the propeller)."""
    va = advance[j] if f[j] > 0.0 else -advance[j]
    g = gain[j, 0] if f[j] > 0.0 else gain[j, 1]
    return f[j] != 0.0 and abs(f[j]) < _TRACE_SHARE * top and va * g > 0.0


@njit(cache=False)
def _search_least_power(
    b,
    weights,
    lower,
    upper,
    tau,
    pw_n,
    pw_w,
    pw_full,
    gain,
    advance,
    priced,
    in_n,
    in_w,
    in_full,
    f,
    split,
    split_state,
    fwork,
    iwork,
    lo2,
    hi2,
    f2,
    split2,
    state2,
    searched_for,
):
    """The least-power allocation with its searches on the step's inflow tables, then its traces cut
    (``_cut_traces``); record the wrench and the stepped branches it searched for (``_hold_bounds``).
    Returns the allocator's passes (≥ 0) or its negative code."""
    n = f.shape[0]
    it = allocate_least_power(
        b,
        weights,
        DEFAULT_REGULARIZATION,
        lower,
        upper,
        tau,
        PowerTables(_read_only(in_n), _read_only(in_w), _read_only(in_full)),
        f,
        split,
        split_state,
        fwork,
        iwork,
        DEFAULT_MAX_OUTER,
        DEFAULT_TOLERANCE,
        0.0,
        True,
    )
    if it < 0:
        searched_for[0] = np.nan
        return it
    code = _cut_traces(
        b,
        weights,
        lower,
        upper,
        tau,
        pw_n,
        pw_w,
        pw_full,
        gain,
        priced,
        f,
        split,
        split_state,
        fwork,
        iwork,
        lo2,
        hi2,
        f2,
        split2,
        state2,
    )
    if code < 0:
        searched_for[0] = np.nan
        return code
    for i in range(6):
        searched_for[i] = tau[i]
    for k in range(2 * n):
        searched_for[6 + k] = 1.0 if start_power(in_n, in_w, in_full, k % n, k // n) > 0.0 else 0.0
    for j in range(n):
        searched_for[6 + 2 * n + j] = advance[j]
        searched_for[6 + 3 * n + j] = f[j]
    searched_for[6 + 4 * n] = 0.0
    return it


@njit(cache=False)
def _inflow_power(f, pw_n, pw_w, gain, advance):
    """The thrusters' power (W) at thrusts f against their inflow: each command at its inflow, 0 W when off."""
    total = 0.0
    for j in range(f.shape[0]):
        if f[j] > 0.0:
            total += branch_power(pw_n, pw_w, j, 0, command_for_thrust_kernel(f[j], advance[j], gain[j, 0]))
        elif f[j] < 0.0:
            total += branch_power(pw_n, pw_w, j, 1, command_for_thrust_kernel(f[j], -advance[j], gain[j, 1]))
    return total


@njit(cache=False)
def _cut_traces(
    b,
    weights,
    lower,
    upper,
    tau,
    pw_n,
    pw_w,
    pw_full,
    gain,
    advance,
    f,
    split,
    split_state,
    fwork,
    iwork,
    lo2,
    hi2,
    f2,
    split2,
    state2,
):
    """Against an inflow, switch off the traces of thrust reweighting leaves when that makes the same wrench
    for less power: a trace costs the command that holds its propeller against the inflow (the report does
    the same, ``PowerLayout._least_power``). Returns 0, or the allocator's negative code."""
    n = f.shape[0]
    top = 0.0
    for j in range(n):
        top = max(top, abs(f[j]))
    cut = False
    for j in range(n):
        trace = _is_trace(f, j, top, advance, gain)
        lo2[j] = 0.0 if trace else lower[j]
        hi2[j] = 0.0 if trace else upper[j]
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
        PowerTables(_read_only(pw_n), _read_only(pw_w), _read_only(pw_full)),
        f2,
        split2,
        state2,
        fwork,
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
    if miss2 <= miss + 1e-9 * scale and _inflow_power(f2, pw_n, pw_w, gain, advance) < (
        1.0 - _CUT_MARGIN
    ) * _inflow_power(f, pw_n, pw_w, gain, advance):
        for j in range(n):
            f[j] = f2[j]
        for k in range(2 * n):
            split[k] = split2[k]
            split_state[k] = state2[k]
    else:
        iwork[slot] = flag
    return 0


# The controller's stages and the advance speeds as main had them at b7f3001, before they took the command,
# model, controller and workspace named tuples (issue 24 item 4, the rest): verbatim from
# ``studio/sim/closed_loop.py`` (``_thrust_at``) and ``studio/sim/control.py`` (``scheduled_gains``,
# ``control_wrench``, ``update_integral``), uncached as the rest of this file, for
# ``tests/test_loop_tuples.py`` and ``tests/test_least_power_tuples.py``.


@njit(cache=False, inline="always")
def _thrust_at(x, cn0, cn1, cn2, b, gain, advance, made):
    """Write each thruster's advance speed b_jᵀν_r into ``advance`` and the thrust its command makes there
    into ``made`` (ν_r = ν − [Rᵀv_c; 0], the thrust as ``dynamics.derivative_of`` applies it)."""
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


@njit(cache=False, **BORROWING)
def scheduled_gains(
    ctrl: ControllerArrays,
    x: np.ndarray,
    current_ned: np.ndarray,
    b: np.ndarray,
    thrust_n: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
    kv: np.ndarray,
    kt: np.ndarray,
    ki: np.ndarray,
    feedback: np.ndarray,
) -> None:
    """Write the gains of this step for state ``x``: K_p/K_θ, K_d/K_ω, K_v, K_τ, K_i (6,) each, and
    ``feedback`` (12,): [0…2 whether roll, pitch, yaw are held (1) or run open loop (0), the coupled
    through-water velocity of roll, pitch, yaw (0, w_r, v_r), 6…11 the thrusters' present wrench B·f,
    f = ``thrust_n`` (N,) the thrust they make now]."""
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


@njit(cache=False, **BORROWING)
def control_wrench(
    mode: int,
    x: np.ndarray,
    wrench_cmd: np.ndarray,
    target_pos: np.ndarray,
    target_q: np.ndarray,
    integral: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
    kv: np.ndarray,
    kt: np.ndarray,
    ki: np.ndarray,
    feedback: np.ndarray,
    weight_n: float,
    buoyancy_n: float,
    r_g: np.ndarray,
    r_b: np.ndarray,
    out: np.ndarray,
    scratch: np.ndarray,
) -> None:
    """Write the commanded body wrench for ``mode`` into ``out`` (6,) with this step's gains
    (``scheduled_gains``).

    ``integral`` (6,) holds ∫e_n dt (NED) and ∫ε dt; the caller updates it (see ``update_integral``).
    ``scratch`` is (≥ 21,) caller-owned memory.
    """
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


@njit(cache=False, **BORROWING)
def update_integral(
    mode: int,
    x: np.ndarray,
    target_pos: np.ndarray,
    target_q: np.ndarray,
    integral: np.ndarray,
    dt: float,
    saturated: bool,
    ki: np.ndarray,
    capacity: np.ndarray,
    scratch: np.ndarray,
) -> None:
    """Advance the error integrals by one step (forward Euler), conditionally.

    Conditional integration is the anti-windup: while the thrusters cannot deliver, or while a DoF is
    both far from its target (beyond INTEGRATION_ZONE) and still moving (a step in transit, which P
    and D handle), its integral stops growing; it is also clamped where K_i times it alone would ask for
    the layout's full capacity in that DoF. So the integral cancels steady disturbances — a current
    holding the vehicle off its target — without winding up during the transit and overshooting.
    """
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


@njit(
    types.int64(
        F2_IN,
        F2_IN,
        types.float64,
        F1_IN,
        F1_IN,
        F1_IN,
        F1,
        I1,
        F1,
        I1,
        types.int64,
        types.int64,
        types.boolean,
    ),
    cache=False,
    **BORROWING,
)
def allocate_prepared(
    H: np.ndarray,
    BtW: np.ndarray,
    eps: float,
    f_min: np.ndarray,
    f_max: np.ndarray,
    tau: np.ndarray,
    f_out: np.ndarray,
    state: np.ndarray,
    fwork: np.ndarray,
    iwork: np.ndarray,
    max_iter: int,
    max_refine: int,
    reuse_factor: bool,
) -> int:
    """Allocate τ with a precomputed layout (``prepare_allocation``), warm-started from ``f_out``.

    Stage 0 solves the regularised problem (c = −BᵀWτ, centre 0), whose solution is unique, so the
    answer does not depend on the warm start. Up to ``max_refine`` proximal passes follow (c = −BᵀWτ −
    ε f_k, same H; Rockafellar 1976) to remove the regulariser's bias; they stop once ε‖f_k − f_{k−1}‖∞,
    the unregularised gradient still left on the free thrusters, is below rounding.

    Parameters
    ----------
    H, BtW, eps
        From ``prepare_allocation``: (N, N) float, (N, 6) float, float.
    f_min, f_max : (N,) float
        Thrust bounds in N.
    tau : (6,) float
        Commanded wrench [X Y Z K M N] in N and N·m.
    f_out : (N,) float
        In: warm start (e.g. the previous step's thrusts; zeros for a cold start). Out: thrusts in N.
    state : (N,) int64
        Out: −1 at f_min, +1 at f_max, 0 strictly between.
    fwork : (≥ N² + 4N,) float
        Scratch (``fwork_size(N)`` is always enough).
    iwork : (≥ 2N + 1,) int64
        Scratch.
    max_iter : int
        Bound on subspace solves per box-QP solve.
    max_refine : int
        Bound on refinement passes; 0 solves the literal regularised problem.
    reuse_factor : bool
        True promises that H is the one of the previous call with this fwork and iwork (the usual case
        in a simulation loop), which lets a warm call skip the Cholesky factorisation; see
        ``solve_box_qp``. The refinement passes always reuse the factor within a call.

    Returns
    -------
    int
        Total subspace solves over all passes, or the negative code of ``solve_box_qp`` on failure.
    """
    n = f_out.shape[0]
    c0 = fwork[:n]
    c = fwork[n : 2 * n]
    f_prev = fwork[2 * n : 3 * n]
    qp_work = fwork[3 * n :]
    cmax = 0.0
    for i in range(n):
        s = 0.0
        for k in range(6):
            s -= BtW[i, k] * tau[k]
        c0[i] = s
        cmax = max(cmax, abs(s))
    total = solve_box_qp(H, c0, f_min, f_max, f_out, state, qp_work, iwork, max_iter, reuse_factor)
    if total < 0 or eps == 0.0:
        return total
    hmax = 0.0
    for i in range(n):
        for j in range(n):
            hmax = max(hmax, abs(H[i, j]))
    for _ in range(max_refine):
        for i in range(n):
            f_prev[i] = f_out[i]
            c[i] = c0[i] - eps * f_out[i]
        it = solve_box_qp(H, c, f_min, f_max, f_out, state, qp_work, iwork, max_iter, True)
        if it < 0:
            return it
        total += it
        dmax = 0.0
        fmax = 0.0
        for i in range(n):
            d = abs(f_out[i] - f_prev[i])
            dmax = max(dmax, d)
            fmax = max(fmax, abs(f_out[i]))
        if eps * dmax <= _REFINE_TOL * (cmax + hmax * fmax):
            break
    return total

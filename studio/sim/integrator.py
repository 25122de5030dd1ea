"""Fixed-step RK4 over the compiled dynamics, with the control input held over each step.

RK4 at dt = 0.01 s is well inside its stability limit for these vehicles (PHYSICS_NOTES) and, unlike
forward Euler, accurate to micrometres over a 10 s manoeuvre. The one stiff part is the thruster lag
ḟ = (f_cmd − f)/T: RK4 is stable for it while dt/T < 2.785 (the real-axis limit of its stability
region), so ``check_time_step`` refuses a lag the step cannot integrate, with the numbers, before a run
starts (an ideal actuator has no lag to integrate). The quaternion is renormalised after every step.
The thrusters' energy is integrated with the motion: ``rk4_step`` returns the RK4 increment of Ė = P over
the step (from the four stages' powers), so a run's energy is RK4's integral of its power, not a sum of
samples.
Results go into preallocated arrays; a step that produces NaN/inf or a runaway state stops the run
and reports the step, so no garbage is ever returned as a trajectory.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from studio.errors import DesignError
from studio.physics.box_qp import BORROWING
from studio.sim.dynamics import STATE_BASE, ModelArrays, derivative_of, stage_powers

__all__ = [
    "BLOW_UP_SPEED",
    "RK4_LAG_LIMIT",
    "StepWork",
    "check_time_step",
    "initial_state",
    "new_step_work",
    "rk4_step",
    "run_open_loop",
    "state_is_sane",
]

#: A body speed or rate beyond this (m/s or rad/s) is a blow-up, not a vehicle.
BLOW_UP_SPEED = 1.0e3
#: dt/T above which RK4 is unstable on ẏ = −y/T (the real-axis edge of its stability region is
#: λ·dt = −2.785). Refused with a margin: at dt/T = 2.5 a step still damps an error to 0.65 of itself.
RK4_LAG_LIMIT = 2.5


class StepWork(NamedTuple):
    """Caller-owned memory for ``rk4_step``: four stage derivatives and the stage state, (13 + N,) each, the
    saturated command held over the step (≥ N,), and where each thruster's power was last found on its
    curve (≥ N,) int64, a hint that only speeds the next lookup (``dynamics.stage_powers``) — empty for a
    step that looks up no power (``rk4_step``)."""

    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    k4: np.ndarray
    stage: np.ndarray
    held: np.ndarray
    power_point: np.ndarray


def new_step_work(n_state: int) -> StepWork:
    """Return zeroed ``StepWork`` for a state of ``n_state`` entries."""
    k1, k2, k3, k4, stage, held = (np.zeros(n_state) for _ in range(6))
    return StepWork(k1, k2, k3, k4, stage, held, np.zeros(n_state, dtype=np.int64))


def check_time_step(dt: float, time_constants_s: np.ndarray, names: tuple[str, ...]) -> None:
    """Refuse a step that RK4 cannot integrate against the fastest thruster lag (see module doc).

    Raises DesignError naming ``thrusters[i].time_constant_s`` with the step, the lag and the bound.
    """
    for i, tc in enumerate(np.asarray(time_constants_s, dtype=float)):
        if dt / tc > RK4_LAG_LIMIT:
            raise DesignError(
                f"thrusters[{i}].time_constant_s",
                f"{tc:g} s ({names[i]}) is below what RK4 at dt = {dt:g} s can integrate: it needs a lag of "
                f"at least dt/{RK4_LAG_LIMIT:g} = {dt / RK4_LAG_LIMIT:.3g} s (stable while dt/T < 2.785); "
                f"use dt ≤ {RK4_LAG_LIMIT * tc:.3g} s, or ideal thrust (no lag)",
            )


@njit(cache=True, fastmath=True, error_model="numpy", **BORROWING)
def rk4_step(x, f_cmd, tau_ext, dt, model: ModelArrays, out, work: StepWork):
    """Write the state after one RK4 step of ``dt`` from ``x`` into ``out`` (x is not modified); return the
    thrusters' power at ``x`` (W) and the energy they use over the step (J) — or (0, 0) when
    ``work.power_point`` is empty, for a caller that reads neither (``run_open_loop``, a motion-only batch):
    the lookups are about a fifth of a step. The choice rides in the work's shape rather than in a flag
    argument so that every caller compiles the same single variant (a constant flag from compiled code is
    typed as a literal, one more compilation of this kernel per value).

    The energy is one more state, Ė = P, integrated by the same four stages (P of each stage's state):
    RK4 on the augmented state [x, E]. E feeds nothing back, so it is returned rather than stored in x.

    Every loop steps through this one kernel: the closed loop, the open loop and the batch. It borrows
    its arrays (``BORROWING``: no reference counts, which were 43 % of an open-loop step when it took
    them), so a call costs what passing the model's fields costs. The four stages run through one
    inlined ``derivative_of``, not four: numba's inlining and typing of each copy, not LLVM, was most of
    the compile (four copies in this kernel and in each loop that inlined the step took 80 s of CPU for
    the open loop alone, measured with ``benchmarks/compile.py --groups``).
    """
    n = x.shape[0]
    half = 0.5 * dt
    # The command is held over the step, so it is saturated once, here, for all four stages.
    for j in range(f_cmd.shape[0]):
        work.held[j] = min(max(f_cmd[j], model.f_min_n[j]), model.f_max_n[j])
    # Stage s evaluates the equations at work.stage (x itself first, copied) into k_{s+1}, then sets the
    # next stage's state x + h/2·k₁, x + h/2·k₂, x + h·k₃.
    for i in range(n):
        work.stage[i] = x[i]
    for s in range(4):
        if s == 0:
            k = work.k1
        elif s == 1:
            k = work.k2
        elif s == 2:
            k = work.k3
        else:
            k = work.k4
        derivative_of(work.stage, work.held, tau_ext, model, k)
        if s < 3:
            h = dt if s == 2 else half
            for i in range(n):
                work.stage[i] = x[i] + h * k[i]
    p1 = p2 = p3 = p4 = 0.0
    if work.power_point.shape[0] > 0:
        p1, p2, p3, p4 = stage_powers(x, work.k1, work.k2, work.k3, half, dt, work.power_point, model)
    sixth = dt / 6.0
    for i in range(n):
        out[i] = x[i] + sixth * (work.k1[i] + 2.0 * (work.k2[i] + work.k3[i]) + work.k4[i])
    inv = 1.0 / math.sqrt(out[3] * out[3] + out[4] * out[4] + out[5] * out[5] + out[6] * out[6])
    out[3] *= inv
    out[4] *= inv
    out[5] *= inv
    out[6] *= inv
    return p1, sixth * (p1 + 2.0 * (p2 + p3) + p4)


@njit(cache=True)
def state_is_sane(x) -> bool:
    """False when the state holds NaN/inf or body speeds beyond BLOW_UP_SPEED."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    for i in range(7, 13):
        if abs(x[i]) > BLOW_UP_SPEED:
            return False
    return True


@njit(cache=True)
def run_open_loop(x0, f_cmd_steps, tau_ext_steps, dt, model: ModelArrays, states):
    """Integrate from ``x0`` with per-step commands; write states[k] at t = k·dt; return steps done.

    ``f_cmd_steps`` (K, N) and ``tau_ext_steps`` (K, 6) give the input held over step k (a single row
    is held for the whole run). ``states`` is (K + 1, 13 + N). Returns K, or the index of the first
    step whose result was not sane (the run stops there).
    """
    n_steps = states.shape[0] - 1
    m = x0.shape[0]
    states[0, :] = x0
    work = StepWork(
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.zeros(0, dtype=np.int64),  # no power lookups: nothing here reads them
    )
    # Each step's inputs are copied into arrays of this kernel's own, so that ``rk4_step`` is called with
    # the same types whatever the caller passed (a read-only command, as the allocator returns it, or a
    # strided one would each compile another variant of it, which is most of a cold compile).
    f_cmd = np.empty(f_cmd_steps.shape[1])
    tau_ext = np.empty(6)
    for k in range(n_steps):
        # Element by element: a slice assignment makes views, and their reference counts, every step.
        kf = k if f_cmd_steps.shape[0] > 1 else 0
        kt = k if tau_ext_steps.shape[0] > 1 else 0
        for j in range(f_cmd.shape[0]):
            f_cmd[j] = f_cmd_steps[kf, j]
        for j in range(6):
            tau_ext[j] = tau_ext_steps[kt, j]
        rk4_step(states[k], f_cmd, tau_ext, dt, model, states[k + 1], work)
        if not state_is_sane(states[k + 1]):
            return k
    return n_steps


def initial_state(
    n_thrusters: int, *, position_m=(0.0, 0.0, 0.0), quaternion=(1.0, 0.0, 0.0, 0.0), velocity=(0.0,) * 6
) -> np.ndarray:
    """Return x0 = [p, q, ν, f = 0]."""
    x = np.zeros(STATE_BASE + n_thrusters)
    x[0:3] = position_m
    q = np.asarray(quaternion, dtype=float)
    x[3:7] = q / np.linalg.norm(q)
    x[7:13] = velocity
    return x

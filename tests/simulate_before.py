"""simulate() as it was before its result assembly was compiled (main at a38cba9, issue 24 item 5), to hold
the new assembly to the old one's numbers (``tests/test_simulate_assembly.py``).

``simulate_before`` is the old ``simulate`` verbatim, and ``DepartureWatchBefore`` the old departure watch's
``observe`` and ``_diagnose`` (their window a deque of per-step rows); the numpy helpers they call are
imported from the package, where they are unchanged (``attitude_error``, ``angle_of_attack``,
``relative_velocity``, ``unwrapped_rpy``, ``step_metrics``), except the stability summary's copy, which was
``copy.deepcopy`` of a cached summary and is a deep copy of one solved afresh here. The compiled loop is the package's own: both assemblies read the same
``LoopRunner`` run.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from studio.errors import DesignError
from studio.findings import Finding
from studio.physics.allocation import DOF_NAMES
from studio.physics.open_loop import MAX_SPEED_M_S
from studio.physics.power_allocation import Allocation
from studio.physics.quaternion import quat_from_euler
from studio.sim.closed_loop import STATUS_ALLOCATOR_FAILED, STATUS_DIVERGED, LoopRunner, command
from studio.sim.control import MODE_HOLD_ATTITUDE, MODE_OPEN_LOOP, MODE_POSE
from studio.sim.departure import (
    DEPARTURE_THRESHOLD_RAD,
    DIAGNOSIS_WINDOW_S,
    OVERSHOOT_ALLOWANCE,
    ROTATION_PLANES,
    Departure,
    DepartureWatch,
    attitude_error,
    commanded_rotation,
    munk_stiffness,
    relative_velocity,
)
from studio.sim.integrator import initial_state
from studio.sim.metrics import step_metrics
from studio.sim.model import SimModel
from studio.sim.simulate import (
    ANGLE_TOLERANCE_RAD,
    MAX_STEPS,
    POSITION_TOLERANCE_M,
    SimulationResult,
    _as_analysis,
    _energy_summary,
    _held,
    _runs_of,
    _stability_summary,
    _vector,
    _wrench_steps,
    angle_of_attack,
    departure_watch,
    hold_findings,
    stalled,
    unwrapped_rpy,
)
from studio.vehicle.analysis import Analysis
from studio.vehicle.design import Design

__all__ = ["DepartureWatchBefore", "simulate_before"]


def stability_summary(model: SimModel, peak_speed_m_s: float) -> dict[str, Any]:
    """The old ``stability_summary``'s answer, deep-copied as it was (solved afresh: no cache here)."""
    return copy.deepcopy(_stability_summary(model, peak_speed_m_s))


@dataclass
class DepartureWatchBefore(DepartureWatch):
    """The old departure watch: its last window of steps a deque of (saturated, short, residual) rows."""

    _recent: deque = field(default_factory=deque)

    @property
    def _window_steps(self) -> int:
        return max(1, int(round(DIAGNOSIS_WINDOW_S / self.dt_s)))

    def observe(
        self,
        t0_s: float,
        states: np.ndarray,
        target_q: np.ndarray,
        f_cmd: np.ndarray,
        residual: np.ndarray,
        tau_cmd: np.ndarray,
        error: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> Departure | None:
        """Look at a chunk: ``states`` (K + 1, ·) from t0_s, the K steps' thrust commands, residuals and
        commanded wrenches (``error``: their ``attitude_error`` against ``target_q``, if already at hand).
        Return the departure if it happened in this chunk (only the first one)."""
        if self.fired is not None or states.shape[0] == 0:
            return None
        rotvec, angle = attitude_error(states[:, 3:7], target_q) if error is None else error
        steps = f_cmd.shape[0]
        start = 0 if math.isinf(self.smallest_error_rad) else 1  # row 0 repeats the last chunk's end
        prior = np.minimum.accumulate(np.concatenate([[self.smallest_error_rad], angle[start:]]))[:-1]
        beyond = angle[start:] > prior + DEPARTURE_THRESHOLD_RAD + self.allowance_rad
        hit = int(np.argmax(beyond)) + start if beyond.any() else -1
        upto = steps if hit < 0 else hit
        # Keep the last DIAGNOSIS_WINDOW_S of per-step saturation and shortfall for the diagnosis.
        keep = min(upto, self._window_steps)
        if keep:
            f, res, tau = f_cmd[upto - keep : upto], residual[upto - keep : upto], tau_cmd[upto - keep : upto]
            at_bound = (np.abs(f - self.f_max_n) < 1e-9 * (1 + np.abs(self.f_max_n))) | (
                np.abs(f - self.f_min_n) < 1e-9 * (1 + np.abs(self.f_min_n))
            )
            sat = at_bound & (np.abs(f) > 0)
            short = np.any(np.abs(res) > 1e-6 * np.maximum(1.0, np.abs(tau)), axis=1).tolist()
            self._recent.extend(zip(list(sat), short, list(res)))
            while len(self._recent) > self._window_steps:
                self._recent.popleft()
        self.smallest_error_rad = float(
            min(
                self.smallest_error_rad,
                angle[start : (hit if hit >= 0 else len(angle))].min(initial=math.inf),
            )
        )
        if hit < 0:
            return None
        self.fired = self._diagnose(t0_s + hit * self.dt_s, states[hit], rotvec[hit], float(angle[hit]))
        return self.fired

    def _diagnose(self, t_s: float, x: np.ndarray, rotvec: np.ndarray, angle: float) -> Departure:
        axis = int(np.argmax(np.abs(rotvec)))
        v_r = relative_velocity(x[None], self.current_ned)[0]
        speed = float(np.linalg.norm(v_r))
        k = munk_stiffness(self.planes, v_r, axis)
        g = float(self.restoring_nm_per_rad[axis])
        cap = float(self.authority_nm[axis])
        sat_names: tuple[str, ...] = ()
        short_moment = 0.0
        short_any = False
        if self._recent:
            sat = np.array([r[0] for r in self._recent])
            short = np.array([r[1] for r in self._recent])
            res = np.array([r[2] for r in self._recent])
            short_any = bool(short.any())
            sat_names = tuple(n for j, n in enumerate(self.thruster_names) if sat[:, j].any())
            short_moment = float(np.abs(res[:, 3 + axis]).max())
        closed = self.closed_loop and self.held[axis]
        if closed and short_any:
            cause = "authority"
        elif g < 0.0 and -g >= k:
            cause = "static"
        else:
            cause = "hydrodynamic"
        return Departure(
            t_s=t_s,
            speed_m_s=speed,
            error_rad=angle,
            plane=ROTATION_PLANES[axis],
            cause=cause,
            munk_stiffness_nm_per_rad=k,
            restoring_stiffness_nm_per_rad=g,
            authority_nm=cap,
            saturated_thrusters=sat_names if cause == "authority" else (),
            moment_short_nm=short_moment if cause == "authority" else 0.0,
            closed_loop=closed,
        )


def _watch_before(watch: DepartureWatch) -> DepartureWatchBefore:
    """The same watch, as the old class."""
    fields = {
        f.name: getattr(watch, f.name)
        for f in dataclasses.fields(DepartureWatch)
        if f.init and not f.name.startswith("_")
    }
    return DepartureWatchBefore(**fields)


def simulate_before(
    design: Design | Analysis,
    *,
    duration_s: float,
    dt: float = 0.01,
    wrench: Any = None,
    hold_attitude: bool = False,
    target: Sequence[float] | None = None,
    current_ned_m_s: Sequence[float] | None = None,
    initial_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    initial_rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0),
    initial_velocity: tuple[float, ...] = (0.0,) * 6,
    ideal_thrust: bool = False,
    model: SimModel | None = None,
    allocation: Allocation = "least-power",
) -> SimulationResult:
    """Simulate ``design`` for ``duration_s``.

    Modes: ``target`` = (x, y, z, roll, pitch, yaw) (m, NED; rad) → pose tracking; else ``wrench``
    (body frame, N and N·m; constant, per step, or a schedule [(t_s, wrench), …]) applied through the
    allocator, with ``hold_attitude`` keeping the initial attitude by feedback. ``current_ned_m_s``
    overrides the design's water current. ``ideal_thrust``: no lag and no saturation, the controller's
    (or the schedule's) wrench acts exactly as commanded. The controller is the model's own (gain
    scheduled, ``studio.sim.control``), for every caller. A thruster lag the step cannot integrate is
    refused up front (DesignError naming ``thrusters[i].time_constant_s``). ``allocation``: each step's
    thrusts draw least electrical power (``"least-power"``, the power report's split) or are the
    least-norm split (``"least-norm"``) of the wrench.
    """
    if allocation not in ("least-power", "least-norm"):
        raise DesignError("allocation", f"must be 'least-power' or 'least-norm', got {allocation!r}")
    if target is not None and (wrench is not None or hold_attitude):
        raise DesignError("target", "pose tracking takes no wrench and no --hold-attitude")
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise DesignError("duration_s", f"must be > 0 s, got {duration_s!r}")
    if not (math.isfinite(dt) and 0 < dt <= 0.1):
        raise DesignError("dt", f"must be in (0, 0.1] s for RK4 on these vehicles, got {dt!r}")
    n_steps = int(round(duration_s / dt))
    if n_steps < 1 or n_steps > MAX_STEPS:
        raise DesignError("duration_s", f"gives {n_steps} steps of {dt} s; allowed 1 … {MAX_STEPS}")
    analysis = _as_analysis(design)
    model = model or SimModel.from_analysis(analysis)
    if current_ned_m_s is not None:
        model = model.with_current(_vector("current", current_ned_m_s, 3))
    runner = LoopRunner(model, analysis.max_wrench, dt=dt, ideal_thrust=ideal_thrust, allocation=allocation)

    x0 = initial_state(
        model.n_thrusters,
        position_m=_vector("initial_position_m", initial_position_m, 3),
        quaternion=quat_from_euler(*_vector("initial_rpy_rad", initial_rpy_rad, 3)),
        velocity=_vector("initial_velocity", initial_velocity, 6),
    )
    steps = _wrench_steps(wrench, n_steps, dt)
    allowance = 0.0
    if target is not None:
        tgt = _vector("target", target, 6)
        mode, mode_name = MODE_POSE, "pose tracking"
        target_pos, target_q = tgt[:3], quat_from_euler(*tgt[3:])
        allowance = OVERSHOOT_ALLOWANCE * float(attitude_error(x0[3:7], target_q)[1])
    else:
        mode, mode_name = (
            (MODE_HOLD_ATTITUDE, "attitude hold") if hold_attitude else (MODE_OPEN_LOOP, "open loop")
        )
        target_pos, target_q = x0[0:3].copy(), x0[3:7].copy()

    runner.set_state(x0, t_s=0.0)
    chunk = runner.run(n_steps, command(mode, steps, target_pos, target_q))
    done, status = chunk.done, chunk.status
    states, f_cmd, tau_cmd, residual = chunk.states, chunk.f_cmd_n, chunk.tau_cmd_si, chunk.residual_si
    # f_cmd: the commands (what the lag follows and what saturates); the allocator's thrusts are separate.
    k = done + 1  # samples that are valid
    t = np.arange(k) * dt
    quat = states[:, 3:7]
    nu = states[:, 7:13]
    alpha, speed = angle_of_attack(quat, nu, model.current_ned)
    err_vec, err = attitude_error(quat, target_q)

    warnings: list[Finding] = []
    if status == STATUS_DIVERGED:
        warnings.append(
            Finding(
                "run-diverged",
                "error",
                f"the run diverged at t = {done * dt:.2f} s (NaN or a runaway state) and was stopped there; "
                "the results end at the last sane state",
                {"t_s": done * dt},
            )
        )
    if status == STATUS_ALLOCATOR_FAILED:
        warnings.append(
            Finding(
                "allocation-failed",
                "error",
                f"thrust allocation failed at t = {done * dt:.2f} s; the run was stopped",
                {"t_s": done * dt},
            )
        )
    held = _held(runner)
    if mode != MODE_OPEN_LOOP:
        warnings.extend(hold_findings(runner, analysis.max_wrench))
    # A departure is watched for unless the schedule itself turns the vehicle (an open-loop moment).
    departure = None
    if mode != MODE_OPEN_LOOP or not np.any(steps[:, 3:6] != 0.0):
        watch = _watch_before(departure_watch(runner, analysis, mode=mode, allowance_rad=allowance))
        departure = watch.observe(0.0, states, target_q, f_cmd, residual, tau_cmd, error=(err_vec, err))
        if departure is not None:
            warnings.append(departure.finding())
    stall_rad = model.stall_angle_rad
    beyond = stalled(alpha, speed, stall_rad)
    if stall_rad is not None and beyond.any():
        warnings.append(
            Finding(
                "stall",
                "warning",
                f"angle of attack beyond the {math.degrees(stall_rad):.0f}° stall angle of the "
                f"C_L table for {_runs_of(beyond, dt):.2f} s (max {math.degrees(np.abs(alpha[beyond]).max()):.0f}°)",
                {
                    "stall_angle_rad": stall_rad,
                    "duration_s": _runs_of(beyond, dt),
                    "max_angle_of_attack_rad": float(np.abs(alpha[beyond]).max()),
                },
            )
        )
    n = model.n_thrusters
    lim_max, lim_min = runner.model.f_max, runner.model.f_min
    at_bound = (np.abs(f_cmd - lim_max) < 1e-9 * (1 + lim_max)) | (
        np.abs(f_cmd - lim_min) < 1e-9 * (1 - lim_min)
    )
    saturated = at_bound & (np.abs(f_cmd) > 0) if done else np.zeros((0, n), bool)
    if saturated.any():
        which = [model.thruster_names[j] for j in range(n) if saturated[:, j].any()]
        warnings.append(
            Finding(
                "saturated",
                "warning",
                f"thrusters saturated for {_runs_of(saturated.any(axis=1), dt):.2f} s of {done * dt:.2f} s "
                f"({', '.join(which)})",
                {"duration_s": _runs_of(saturated.any(axis=1), dt), "run_s": done * dt},
                subject=", ".join(which),
            )
        )
    shortfall = np.abs(residual) > 1e-6 * np.maximum(1.0, np.abs(tau_cmd))
    if shortfall.any():
        dofs = [DOF_NAMES[i] for i in range(6) if shortfall[:, i].any()]
        warnings.append(
            Finding(
                "wrench-short",
                "warning",
                f"commanded wrench not achieved for {_runs_of(shortfall.any(axis=1), dt):.2f} s "
                f"(short in {', '.join(dofs)}; worst {np.abs(residual).max():.3g})",
                {
                    "duration_s": _runs_of(shortfall.any(axis=1), dt),
                    "worst_residual": float(np.abs(residual).max()),
                },
                subject=", ".join(dofs),
            )
        )

    rpy = unwrapped_rpy(quat)
    thrust = states[:, 13:]
    made = chunk.thrust_n
    power = chunk.power_w if model.has_power else None
    energy_wh = chunk.energy_j[-1] / 3600.0 if model.has_power else None
    if power is not None and ideal_thrust:
        beyond_curve = (thrust > model.f_max) | (thrust < model.f_min)
        if beyond_curve.any():
            warnings.append(
                Finding(
                    "power-beyond-full-throttle",
                    "warning",
                    f"ideal thrust beyond the thrusters' full throttle for {_runs_of(beyond_curve.any(axis=1), dt):.2f} s: "
                    "the power there is full throttle's, so the energy is a lower bound",
                    {"duration_s": _runs_of(beyond_curve.any(axis=1), dt)},
                )
            )
    summary: dict[str, Any] = {
        "mode": mode_name,
        "ideal_thrust": ideal_thrust,
        "duration_s": float(t[-1]),
        "dt_s": dt,
        "diverged": status != 0,
        "final_position_m": states[-1, 0:3].tolist(),
        "final_attitude_quaternion_wxyz": quat[-1].tolist(),
        "final_attitude_rpy_rad": rpy[-1].tolist(),
        "final_attitude_error_rad": float(err[-1]),
        "max_attitude_error_rad": float(err.max()),
        "final_velocity_body": nu[-1].tolist(),
        "mean_velocity_last_1s": nu[max(0, k - int(round(1.0 / dt))) :].mean(axis=0).tolist(),
        "max_thrust_fraction": float(
            np.max(
                np.abs(thrust) / np.maximum(np.where(thrust >= 0.0, model.f_max, -model.f_min), 1e-12),
                initial=0.0,
            )
        ),
        "current_ned_m_s": model.current_ned.tolist(),
        # Per plane, whether the controller acts on it in this mode (a plane no thruster turns never).
        "planes_held": {plane: mode != MODE_OPEN_LOOP and h for plane, h in zip(ROTATION_PLANES, held)},
        **_energy_summary(analysis, energy_wh, float(t[-1])),
        "departure": None
        if departure is None
        else {
            "t_s": departure.t_s,
            "speed_m_s": departure.speed_m_s,
            "plane": departure.plane,
            "cause": departure.cause,
            "saturated_thrusters": list(departure.saturated_thrusters),
        },
    }
    # Open-loop stability at the run's peak speed through the water (the final one can be a crawl).
    peak = float(np.linalg.norm(relative_velocity(states, model.current_ned), axis=1).max())
    summary["stability"] = stability_summary(model, peak)
    for plane in ("pitch", "yaw"):
        # Nothing holds a plane in an open-loop run, nor one the controller cannot hold (``held``).
        if held[ROTATION_PLANES.index(plane)] and mode != MODE_OPEN_LOOP:
            continue
        st = summary["stability"]
        if st[f"{plane}_stable"] or st[f"{plane}_neutral"]:
            continue
        upto = st[f"{plane}_stable_up_to_m_s"]
        upto = MAX_SPEED_M_S if upto is None else upto
        warnings.append(
            Finding(
                "open-loop-unstable",
                "warning",
                f"open-loop unstable in {plane} above {upto:.3g} m/s and nothing holds it: this run "
                f"reached {peak:.3g} m/s through the water",
                {"stable_up_to_m_s": upto, "peak_speed_m_s": peak},
                subject=plane,
            )
        )
    if mode == MODE_POSE:
        track = np.concatenate(
            [states[:, 0:3], commanded_rotation(x0[3:7], target_q)[None, :] + err_vec], axis=1
        )
        delta = commanded_rotation(x0[3:7], target_q)
        metrics = {}
        for i, name in enumerate(DOF_NAMES):
            if i < 3:
                metrics[name] = step_metrics(
                    t, track[:, i], start=float(x0[i]), target=float(tgt[i])
                ).to_dict()
            else:
                metrics[name] = step_metrics(t, track[:, i], start=0.0, target=float(delta[i - 3])).to_dict()
        summary["manoeuvre"] = metrics
        pos_err = states[-1, 0:3] - tgt[:3]
        summary["final_pose_error"] = [*pos_err.tolist(), *err_vec[-1].tolist()]
        if status == 0 and (np.linalg.norm(pos_err) > POSITION_TOLERANCE_M or err[-1] > ANGLE_TOLERANCE_RAD):
            warnings.append(
                Finding(
                    "target-not-settled",
                    "warning",
                    f"did not settle on the target: final error {np.linalg.norm(pos_err) * 100:.1f} cm, "
                    f"{math.degrees(err[-1]):.2f}° (geodesic)",
                    {
                        "position_error_m": float(np.linalg.norm(pos_err)),
                        "attitude_error_rad": float(err[-1]),
                    },
                )
            )
    return SimulationResult(
        t_s=t,
        position_m=states[:, 0:3],
        quaternion=quat,
        attitude_rpy_rad=rpy,
        attitude_target=np.asarray(target_q, dtype=float),
        attitude_error_rad=err,
        attitude_error_vector_rad=err_vec,
        velocity_body=nu,
        thrust_n=made,
        thrust_command_n=chunk.thrust_asked_n,
        thruster_command_n=f_cmd,
        thruster_state_n=thrust,
        power_w=power,
        energy_wh=energy_wh,
        wrench_command=tau_cmd,
        wrench_residual=residual,
        angle_of_attack_rad=alpha,
        thruster_names=model.thruster_names,
        mode=mode_name,
        ideal_thrust=ideal_thrust,
        warnings=tuple(warnings),
        departure=departure,
        diverged=status != 0,
        summary=summary,
    )

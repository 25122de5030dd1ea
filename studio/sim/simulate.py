"""Run a design: open loop, attitude hold or pose tracking; results, warnings and a summary.

``simulate(design, duration_s=…, …)`` is the one call the CLI, the comparison and the optimiser use (the
live studio drives the same ``LoopRunner`` in chunks). The numbers come from the same analysis the studio
shows (``SimModel.from_analysis``), the loop is the compiled, gain-scheduled controller → bounded
allocator → RK4 of ``closed_loop``, and the result says plainly what happened: stall, saturation,
unachieved wrench, divergence (the run stops; no garbage follows), a departure from the commanded
attitude with its time, speed and cause (``departure``), and open-loop stability at the run's peak
speed with the speed at which each plane turns unstable. Attitude errors are geodesic angles between
quaternions; Euler angles are for plots only and come unwrapped.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from studio.errors import DesignError
from studio.findings import Finding
from studio.physics.allocation import DOF_NAMES
from studio.physics.open_loop import MAX_SPEED_M_S, NEUTRAL_RATE_1_S, mode_verdict, neutral_mode_words
from studio.physics.power_allocation import Allocation
from studio.physics.quaternion import quat_from_euler
from studio.sim.closed_loop import STATUS_ALLOCATOR_FAILED, STATUS_DIVERGED, LoopRunner, command
from studio.sim.control import MODE_HOLD_ATTITUDE, MODE_OPEN_LOOP, MODE_POSE
from studio.sim.departure import (
    OVERSHOOT_ALLOWANCE,
    ROTATION_PLANES,
    Departure,
    DepartureWatch,
    command_flags,
    commanded_rotation,
    continuous_rpy,
    relative_velocity,
    track,
)
from studio.sim.integrator import initial_state
from studio.sim.metrics import step_metrics_of
from studio.sim.model import SimModel
from studio.vehicle.analysis import Analysis, analyze
from studio.vehicle.design import Design

__all__ = [
    "SimulationResult",
    "angle_of_attack",
    "departure_watch",
    "hold_findings",
    "simulate",
    "stability_summary",
    "stalled",
    "unwrapped_rpy",
]

#: Relative water speed below which the angle of attack is meaningless (m/s).
STALL_MIN_SPEED_M_S = 0.1
MAX_STEPS = 2_000_000
#: Pose tracking that ends farther than this from its target is reported.
POSITION_TOLERANCE_M = 0.05
ANGLE_TOLERANCE_RAD = math.radians(3.0)


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """A simulated run. Rows are samples at t_s; SI units, NED positions, body velocities."""

    t_s: np.ndarray
    position_m: np.ndarray
    """(K, 3) NED."""
    quaternion: np.ndarray
    """(K, 4) body → NED, [w x y z]."""
    attitude_rpy_rad: np.ndarray
    """(K, 3) zyx Euler angles, unwrapped in time, for plots only (never for errors)."""
    attitude_target: np.ndarray
    """(4,) the commanded attitude: the target (pose), or the initial attitude (hold, open loop)."""
    attitude_error_rad: np.ndarray
    """(K,) geodesic angle between the attitude and the commanded one."""
    attitude_error_vector_rad: np.ndarray
    """(K, 3) rotation vector from the commanded attitude, in its body frame."""
    velocity_body: np.ndarray
    """(K, 6) ν = [u v w p q r]."""
    thrust_n: np.ndarray
    """(K, N) the thrust each thruster makes (N): its command's, less what its inflow takes."""
    thrust_command_n: np.ndarray
    """(K − 1, N) what the allocator asked of each thruster over each step (N, at that step's inflow)."""
    thruster_command_n: np.ndarray
    """(K − 1, N) the command that makes it, as the thrust it makes at rest (N; jets included): what each
    thruster's lag follows. Equal to ``thrust_command_n`` at rest, larger at inflow."""
    thruster_state_n: np.ndarray
    """(K, N) each thruster's lagged command, as the thrust it makes at rest (N): the state."""
    power_w: np.ndarray | None
    """(K,) the thrusters' summed electrical power (W); None unless every thruster has a curve."""
    energy_wh: float | None
    """The thrusters' energy over the run (Wh): RK4's integral of ``power_w`` (Ė = P) with the motion."""
    wrench_command: np.ndarray
    """(K − 1, 6) the controller's (or the schedule's) body wrench."""
    wrench_residual: np.ndarray
    """(K − 1, 6) the part of it the thrusters could not deliver."""
    angle_of_attack_rad: np.ndarray
    """(K,) α = atan2(w_r, |u_r|) through the water."""
    thruster_names: tuple[str, ...]
    mode: str
    ideal_thrust: bool
    warnings: tuple[Finding, ...]
    departure: Departure | None
    diverged: bool
    summary: dict[str, Any]

    def attitude_track(self) -> np.ndarray:
        """Return (K, 3) the rotation made good from the start towards the commanded attitude, per body
        axis: Δ + e(t) with Δ the commanded rotation's vector and e the error's. From 0 to Δ along a
        step (beyond it on overshoot), at any attitude, 90° pitch included."""
        return (
            commanded_rotation(self.quaternion[0], self.attitude_target)[None, :]
            + self.attitude_error_vector_rad
        )

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON form (``auv-studio simulate --json``)."""
        return {
            "t_s": self.t_s.tolist(),
            "position_m": self.position_m.tolist(),
            "attitude_quaternion_wxyz": self.quaternion.tolist(),
            "attitude_error_rad": self.attitude_error_rad.tolist(),
            "attitude_rpy_rad": self.attitude_rpy_rad.tolist(),
            "velocity_body": self.velocity_body.tolist(),
            "thrust_n": {name: self.thrust_n[:, i].tolist() for i, name in enumerate(self.thruster_names)},
            "power_w": None if self.power_w is None else self.power_w.tolist(),
            "warnings": [w.to_dict() for w in self.warnings],
            "summary": self.summary,
        }


def _as_analysis(design: Design | Analysis) -> Analysis:
    return design if isinstance(design, Analysis) else analyze(design)


def _vector(name: str, value: Any, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (n,) or not np.isfinite(arr).all():
        raise DesignError(name, f"must be {n} finite numbers, got {value!r}")
    return arr


def _error_of(q: np.ndarray, q_target: np.ndarray) -> tuple[np.ndarray, float]:
    """Return ``attitude_error(q, q_target)`` for one attitude (4,) — (rotation vector (3,), geodesic angle)
    — the same numbers, from the run's compiled pass (``departure.track``) on a state of that attitude
    (half the time of numpy's fifty calls on four numbers)."""
    row = np.zeros((1, 13))
    row[0, 3:7] = q
    seen = track(row, q_target, _STILL, _NO_THRUSTERS, _NO_THRUSTERS, with_rpy=False)
    return seen.error_vector_rad[0], float(seen.error_rad[0])


_STILL = np.zeros(3)
_NO_THRUSTERS = np.zeros(0)


def _wrench_steps(wrench: Any, n_steps: int, dt: float) -> np.ndarray:
    """A constant (6,) wrench, a per-step (K, 6) array, or a schedule [(t, wrench), …] held from t on."""
    if wrench is None:
        return np.zeros((1, 6))
    if (
        isinstance(wrench, (list, tuple))
        and wrench
        and isinstance(wrench[0], (list, tuple))
        and len(wrench[0]) == 2
    ):
        times = [float(t) for t, _ in wrench]
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise DesignError("wrench", "schedule times must increase")
        out = np.zeros((n_steps, 6))
        t = np.arange(n_steps) * dt
        for t0, w in wrench:
            out[t >= float(t0) - 1e-12] = _vector("wrench", w, 6)
        return out
    arr = np.asarray(wrench, dtype=float)
    if arr.shape == (6,):
        return _vector("wrench", arr, 6).reshape(1, 6)
    if arr.shape == (n_steps, 6) and np.isfinite(arr).all():
        return arr
    raise DesignError(
        "wrench",
        f"must be 6 numbers [X Y Z K M N], a ({n_steps}, 6) array or a schedule, got shape {arr.shape}",
    )


def angle_of_attack(
    quat: np.ndarray, nu: np.ndarray, current_ned: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Return (α, relative speed in the vertical plane) along a trajectory."""
    states = np.zeros((quat.shape[0], 13))
    states[:, 3:7] = quat
    states[:, 7:13] = nu
    v_r = relative_velocity(states, current_ned)
    return np.arctan2(v_r[:, 2], np.abs(v_r[:, 0])), np.hypot(v_r[:, 0], v_r[:, 2])


def stalled(alpha: np.ndarray, speed: np.ndarray, stall_angle_rad: float | None) -> np.ndarray:
    """Where the flow meets the hull beyond the C_L table's stall angle (bool, like ``alpha``).

    Oblique flow only: near 90° the flow is broadside (pure heave through the water), where a body has
    cross-flow drag but no lift to lose; below STALL_MIN_SPEED_M_S the angle means nothing.
    """
    a = np.abs(np.asarray(alpha, dtype=float))
    if stall_angle_rad is None:
        return np.zeros(a.shape, dtype=bool)
    return (
        (a > stall_angle_rad)
        & (a < 0.5 * math.pi - stall_angle_rad)
        & (np.asarray(speed) > STALL_MIN_SPEED_M_S)
    )


def _runs_of(mask: npt.ArrayLike, dt: float) -> float:
    """Return how long ``mask`` (one flag per step of ``dt`` s) is set, s."""
    return float(np.count_nonzero(mask)) * dt


def unwrapped_rpy(quat: np.ndarray) -> np.ndarray:
    """Return zyx Euler angles (K, 3) of a quaternion track, continuous in time (for plots; see
    ``departure.continuous_rpy``)."""
    return continuous_rpy(np.ascontiguousarray(quat, dtype=float))


def departure_watch(
    runner: LoopRunner, analysis: Analysis, *, mode: int, allowance_rad: float = 0.0
) -> DepartureWatch:
    """Return a departure watch for a run of ``runner`` (``simulate`` and the live studio share it)."""
    planes = runner.model.linear_planes()
    restoring = -np.array([planes.restoring_jacobian[3 + i, i] for i in range(3)])
    cap = np.minimum(-analysis.max_wrench[3:, 0], analysis.max_wrench[3:, 1])
    return DepartureWatch(
        closed_loop=mode != MODE_OPEN_LOOP,
        planes=planes,
        restoring_nm_per_rad=restoring,
        authority_nm=cap,
        current_ned=np.asarray(runner.model.current_ned, dtype=float),
        f_min_n=np.asarray(runner.model.f_min),
        f_max_n=np.asarray(runner.model.f_max),
        thruster_names=runner.model.thruster_names,
        dt_s=runner.dt,
        allowance_rad=allowance_rad,
        held=_held(runner),
    )


def _held(runner: LoopRunner) -> tuple[bool, bool, bool]:
    """Per roll, pitch, yaw: whether the run's controller holds that plane (``ControllerArrays.held``)."""
    roll, pitch, yaw = (bool(h) for h in runner.controller.held)
    return roll, pitch, yaw


def hold_findings(runner: LoopRunner, max_wrench: np.ndarray) -> list[Finding]:
    """Return what the controller of ``runner`` cannot hold, in words: each plane no thruster turns (it runs
    open loop), and each plane with a mode its moment cannot reach that grows (the hold acts on the rest).
    ``max_wrench`` (6, 2) is the layout's pure force/moment range per DoF (the analysis' ``max_wrench``)."""
    ctrl = runner.controller
    out = []
    for i, plane in enumerate(ROTATION_PLANES):
        low, high = -float(max_wrench[3 + i, 0]) + 0.0, float(max_wrench[3 + i, 1]) + 0.0
        if not ctrl.held[i]:
            out.append(
                Finding(
                    "plane-not-held",
                    "warning",
                    f"{plane} is not held: no thruster makes a {plane} moment (0 N·m either way), so {plane} "
                    "runs open loop",
                    {
                        "moment_capacity_nm": min(low, high),
                        "moment_positive_nm": high,
                        "moment_negative_nm": low,
                    },
                    subject=plane,
                )
            )
            continue
        rate = float(ctrl.unreached_rate_1_s[i])
        if rate > NEUTRAL_RATE_1_S:
            speed = float(ctrl.unreached_speed_m_s[i]) + 0.0
            out.append(
                Finding(
                    "plane-mode-unreached",
                    "warning",
                    f"{plane} is held only in part: at {speed:.3g} m/s through the water a mode growing at "
                    f"{rate:.3g} 1/s (doubling every {math.log(2.0) / rate:.2g} s) is one no {plane} moment "
                    "reaches; the hold acts on the rest",
                    {"growth_rate_1_s": rate, "speed_m_s": speed},
                    subject=plane,
                )
            )
    return out


_STABLE_SPEEDS: dict[str, dict[str, float]] = {}


def stable_speeds(model: SimModel) -> dict[str, float]:
    """Return per plane the speed up to which ``model`` is open-loop stable (cached per still-water model)."""
    key = model.still_water_key
    found = _STABLE_SPEEDS.get(key)
    if found is None:
        planes = model.linear_planes()
        found = {plane: planes.stable_up_to(plane) for plane in ("pitch", "yaw")}
        if len(_STABLE_SPEEDS) >= 64:
            _STABLE_SPEEDS.pop(next(iter(_STABLE_SPEEDS)))
        _STABLE_SPEEDS[key] = found
    return found


#: Stability summaries by the model's still-water physics and the peak speed (the planes do not depend on
#: the current): a run repeated (the comparison, a live reset, the benchmark) does not solve the planes'
#: eigenvalues again (0.8 ms of a 10 s least-norm run's 4.6 ms).
_STABILITY: dict[tuple[str, float], dict[str, Any]] = {}


def stability_summary(model: SimModel, peak_speed_m_s: float) -> dict[str, Any]:
    """Return open-loop stability at the run's peak speed through the water, per plane with the speed
    up to which it is stable (``studio.physics.open_loop``), JSON-ready (a fresh copy per call)."""
    key = (model.still_water_key, float(peak_speed_m_s))
    found = _STABILITY.get(key)
    if found is None:
        found = _stability_summary(model, peak_speed_m_s)
        if len(_STABILITY) >= 64:
            _STABILITY.pop(next(iter(_STABILITY)))
        _STABILITY[key] = found
    return _fresh(found)


def _fresh(value: Any) -> Any:
    """A copy of a JSON-like value (dicts and lists copied, numbers, strings and None shared as they are
    immutable): ``copy.deepcopy``'s result without its memo, for the stability summary of every run."""
    if isinstance(value, dict):
        return {k: _fresh(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_fresh(v) for v in value]
    return value


def _stability_summary(model: SimModel, peak_speed_m_s: float) -> dict[str, Any]:
    planes = model.linear_planes()
    out: dict[str, Any] = {"speed_m_s": peak_speed_m_s}
    described = []
    speeds = stable_speeds(model)
    for plane in ("pitch", "yaw"):
        eig = planes.eigenvalues(plane, max(peak_speed_m_s, 1e-6))
        verdict = mode_verdict(eig)
        upto = speeds[plane]
        out[f"{plane}_eigenvalues"] = [[float(e.real), float(e.imag)] for e in eig]
        out[f"{plane}_stable"] = verdict == "stable"
        out[f"{plane}_neutral"] = verdict == "neutral"
        out[f"{plane}_stable_up_to_m_s"] = None if math.isinf(upto) else upto
        limit = "at every speed" if math.isinf(upto) else f"up to {upto:.3g} m/s"
        if verdict == "stable":
            described.append(
                f"open-loop stable in {plane} at the run's peak {peak_speed_m_s:.3g} m/s (stable {limit})"
            )
        elif verdict == "neutral":
            # Nothing damps or restores the slowest mode (no rotational damping, BG = 0, a sphere's yaw).
            described.append(
                f"neutral in {plane} at the run's peak {peak_speed_m_s:.3g} m/s: {neutral_mode_words(eig)}, "
                "so a disturbance there neither grows nor decays"
            )
        else:
            worst = float(np.real(eig).max())
            described.append(
                f"open-loop unstable in {plane} at the run's peak {peak_speed_m_s:.3g} m/s: stable only "
                f"{limit}, and a disturbance doubles every {math.log(2.0) / worst:.2g} s above it"
            )
    out["described"] = described
    return out


def _energy_summary(analysis: Analysis, energy_wh: float | None, duration_s: float) -> dict[str, Any]:
    """The run's energy (Wh), mean power (W) and, with a battery, the endurance at that mean load (h):
    battery energy over thruster power plus hotel load, and over thruster power alone (as the power report
    gives it for steady cases, ``studio.vehicle.performance``). None where there is no power figure."""
    e = analysis.design.electrical
    mean = None if energy_wh is None or duration_s <= 0.0 else energy_wh * 3600.0 / duration_s
    out: dict[str, Any] = {
        "energy_wh": energy_wh,
        "mean_power_w": mean,
        "hotel_load_w": e.hotel_load_w,
        "endurance_h": None,
        "endurance_thrusters_only_h": None,
    }
    if e.battery is not None and mean is not None:
        load = mean + e.hotel_load_w
        out["endurance_h"] = e.battery.energy_wh / load if load > 0.0 else None
        out["endurance_thrusters_only_h"] = e.battery.energy_wh / mean if mean > 0.0 else None
    return out


def simulate(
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
        allowance = OVERSHOOT_ALLOWANCE * _error_of(x0[3:7], target_q)[1]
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
    # Every per-sample figure below (errors, angle of attack, Euler angles, peak speed, thrust fraction)
    # in one compiled pass: the numbers of angle_of_attack, attitude_error, unwrapped_rpy and
    # relative_velocity, bit for bit (``departure.track``).
    seen = track(states, target_q, model.current_ned, model.f_min, model.f_max, with_rpy=True)
    alpha, speed = seen.angle_of_attack_rad, seen.speed_xz_m_s
    err_vec, err = seen.error_vector_rad, seen.error_rad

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
        watch = departure_watch(runner, analysis, mode=mode, allowance_rad=allowance)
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
    flags = command_flags(
        f_cmd, lim_min, 1e-9 * (1 - lim_min), lim_max, 1e-9 * (1 + lim_max), residual, tau_cmd
    )
    if flags.saturated_steps:
        which = [model.thruster_names[j] for j in range(n) if flags.saturated_by_thruster[j]]
        saturated_s = float(flags.saturated_steps) * dt
        warnings.append(
            Finding(
                "saturated",
                "warning",
                f"thrusters saturated for {saturated_s:.2f} s of {done * dt:.2f} s ({', '.join(which)})",
                {"duration_s": saturated_s, "run_s": done * dt},
                subject=", ".join(which),
            )
        )
    if flags.short_steps:
        dofs = [DOF_NAMES[i] for i in range(6) if flags.short_by_dof[i]]
        short_s = float(flags.short_steps) * dt
        worst = flags.worst_residual
        warnings.append(
            Finding(
                "wrench-short",
                "warning",
                f"commanded wrench not achieved for {short_s:.2f} s (short in {', '.join(dofs)}; worst {worst:.3g})",
                {"duration_s": short_s, "worst_residual": worst},
                subject=", ".join(dofs),
            )
        )

    rpy = seen.rpy_rad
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
        "max_thrust_fraction": seen.max_thrust_fraction,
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
    peak = seen.peak_speed_m_s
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
        delta = _error_of(target_q, x0[3:7])[0]  # commanded_rotation(x0[3:7], target_q)
        made_good = np.concatenate([states[:, 0:3], delta[None, :] + err_vec], axis=1)
        steps_of = step_metrics_of(
            t,
            made_good,
            starts=[*x0[0:3].tolist(), 0.0, 0.0, 0.0],
            targets=[*tgt[0:3].tolist(), *delta.tolist()],
        )
        summary["manoeuvre"] = {name: m.to_dict() for name, m in zip(DOF_NAMES, steps_of)}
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

"""The live 6-DoF simulation behind the studio's animation: resumable, editable while it runs.

``LiveSimulation`` drives the same ``LoopRunner`` as ``simulate`` (``studio.sim.closed_loop``): the same
gain-scheduled controller, bounded allocator and RK4, its state carried between calls, so advancing it
in frame-sized chunks gives exactly the run ``simulate`` would give in one piece (a test checks this).
Each frame says what the run says: per-thruster thrust, command and saturation, the wrench the
thrusters could not make, the attitude error from the commanded attitude (geodesic), and the findings
so far — a departure from the commanded attitude with its time, speed and cause
(``studio.sim.departure``), open-loop instability once the run is faster than a plane's stable speed,
divergence. A layout edit swaps the model under the running vehicle: the pose and velocity carry on,
thrusters keep their state by name. ``reset`` puts the vehicle back at the design pose (the origin,
level, at rest) and returns that frame, so a paused view can draw it. ``LiveRunner`` drives it from a
background thread at a fixed frame rate and hands each frame to a callback — the UI thread never
integrates anything.

The API a Simulate panel uses: ``drive_wrench`` / ``track`` / ``set_current`` / ``set_ideal_thrust``
to command, ``advance`` (through ``LiveRunner``) or ``frame()`` to read, ``reset()`` to start over,
``thrust_limits_n`` to scale bars and ``capacity_si`` to scale wrench sliders; ``LiveFrame.findings``
holds at most one finding per code and subject (the latest), for coalesced notifications.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from studio.findings import Finding
from studio.physics.quaternion import quat_from_euler, quat_to_euler
from studio.sim.closed_loop import STATUS_ALLOCATOR_FAILED, STATUS_OK, LoopRunner, command
from studio.sim.control import MODE_HOLD_ATTITUDE, MODE_OPEN_LOOP, MODE_POSE
from studio.sim.departure import (
    OVERSHOOT_ALLOWANCE,
    ROTATION_PLANES,
    Departure,
    DepartureWatch,
    attitude_error,
    relative_velocity,
    track,
)
from studio.sim.integrator import initial_state
from studio.sim.model import SimModel
from studio.sim.simulate import departure_watch, hold_findings, stable_speeds
from studio.vehicle.analysis import Analysis

__all__ = ["FRAME_SHARE", "TRAIL_STEP_M", "LiveFrame", "LiveRunner", "LiveSimulation", "frame_wait_s"]

log = logging.getLogger(__name__)
TRAIL_LENGTH = 600
#: The trail takes a new point once the vehicle is this far from the trail's last point (m): a vehicle at
#: rest or creeping leaves the trail as it is, so the view has nothing to resend (it resent all 600
#: points every frame, ~230 kB/s to each tab for a vehicle hovering in place); 5 mm is a hundredth of a
#: small vehicle's length, and the vehicle's own body covers the trail's end.
TRAIL_STEP_M = 0.005
#: The share of the time the live run's frames (advance and drawing) may take: the rest is left to the
#: studio's other threads, which share the GIL with it (a run falling behind used to go back to back).
FRAME_SHARE = 0.5


def frame_wait_s(due_s: float, now_s: float, cost_s: float, share: float = FRAME_SHARE) -> float:
    """How long the live run waits before its next frame (s): until the frame is due (``due_s``), and at
    least ``cost_s·(1 − share)/share`` after a frame that took ``cost_s`` of CPU, so frames take at most
    ``share`` of the time — on a machine too busy for the frame rate the run slows down instead of hogging the GIL."""
    if not 0.0 < share <= 1.0:
        raise ValueError(f"share must be in (0, 1], got {share!r}")
    return max(due_s - now_s, max(0.0, cost_s) * (1.0 - share) / share, 0.0)


@dataclass(frozen=True)
class LiveFrame:
    """One published state: time (s), NED position (m), quaternion, body velocity, thrusts (N), and what
    the run has found so far."""

    t_s: float
    position_m: np.ndarray
    quaternion: np.ndarray
    velocity_body: np.ndarray
    thrust_n: np.ndarray
    """(N,) actual thrust of each thruster."""
    saturated: np.ndarray
    """(N,) bool: the thruster's command is at its limit."""
    residual: np.ndarray
    """(6,) the part of the last commanded wrench the thrusters could not deliver."""
    diverged: bool
    thrust_command_n: np.ndarray | None = None
    """(N,) the last thrust command."""
    thrust_fraction: np.ndarray | None = None
    """(N,) thrust over the limit in its direction (−1…1 within the limits; beyond with ideal thrust)."""
    thruster_names: tuple[str, ...] = ()
    attitude_error_rad: float = 0.0
    """Geodesic angle from the commanded attitude (the hold or pose target)."""
    speed_through_water_m_s: float = 0.0
    departure: Departure | None = None
    """The run's departure from the commanded attitude, once it happened (until the next command)."""
    findings: tuple[Finding, ...] = ()
    """What the run found so far, one finding per code and subject (the latest)."""
    power_w: float | None = None
    """The thrusters' electrical power now (W); None when a thruster has no power curve."""
    energy_wh: float | None = None
    """The thrusters' energy used since the last Reset (Wh); None when a thruster has no power curve."""

    @property
    def attitude_rpy_rad(self) -> np.ndarray:
        """zyx Euler angles, for display."""
        return quat_to_euler(self.quaternion)


class LiveSimulation:
    """A simulation that advances on demand and accepts edits between chunks (see module doc)."""

    def __init__(self, analysis: Analysis, *, dt: float = 0.01, ideal_thrust: bool = False) -> None:
        self.dt = dt
        self.ideal_thrust = bool(ideal_thrust)
        self._lock = threading.RLock()
        self.mode = MODE_HOLD_ATTITUDE
        self.wrench = np.zeros(6)
        self.target_pos = np.zeros(3)
        self.target_q = np.array([1.0, 0.0, 0.0, 0.0])
        self.current_ned = np.array(analysis.design.water.current_ned_m_s, dtype=float)
        self._install(analysis, keep_state=False)

    # -- model ------------------------------------------------------------------------------------
    def _install(self, analysis: Analysis, *, keep_state: bool) -> None:
        model = SimModel.from_analysis(analysis).with_current(self.current_ned)
        runner = LoopRunner(model, analysis.max_wrench, dt=self.dt, ideal_thrust=self.ideal_thrust)
        n = model.n_thrusters
        if keep_state:
            old_names, old_x = self.model.thruster_names, self.x
            x = initial_state(n)
            x[:13] = old_x[:13]
            for j, name in enumerate(model.thruster_names):
                if name in old_names:
                    x[13 + j] = old_x[13 + old_names.index(name)]
            runner.set_state(x, t_s=self.t, energy_j=self._runner.energy_j)  # an edit keeps the energy used
            runner.workspace.integral[:] = self._runner.workspace.integral
        else:
            runner.set_state(initial_state(n), t_s=0.0)
            self.trail: list[np.ndarray] = [np.zeros(3)]
            #: Counts the changes of ``trail`` (a new point, a reset): the view redraws it when this moved.
            self.trail_revision = getattr(self, "trail_revision", 0) + 1
            self._findings: dict[str, Finding] = {}
            self._peak_speed = 0.0
        self.model = model
        self.analysis = analysis
        self._runner = runner
        self.f_cmd = np.zeros(n)
        self.power_w = 0.0
        self.residual = np.zeros(6)
        self.diverged = False
        self._new_watch()

    def _new_watch(self) -> None:
        """Watch for a departure from the present command on (a new command starts a new watch)."""
        allowance = 0.0
        if self.mode == MODE_POSE:
            allowance = OVERSHOOT_ALLOWANCE * float(attitude_error(self.x[3:7], self.target_q)[1])
        self._watch: DepartureWatch | None = (
            None
            if self.mode == MODE_OPEN_LOOP and np.any(self.wrench[3:] != 0.0)
            else departure_watch(self._runner, self.analysis, mode=self.mode, allowance_rad=allowance)
        )
        self.departure: Departure | None = None
        self._findings = {
            k: v
            for k, v in getattr(self, "_findings", {}).items()
            if not k.startswith(("departure", "plane-"))
        }
        if self.mode != MODE_OPEN_LOOP:
            # What the controller cannot hold (a plane no thruster turns runs open loop), as simulate() says:
            # fixed for a layout and a mode, so said once per watch, not per chunk.
            for finding in hold_findings(self._runner, self.analysis.max_wrench):
                self._findings[f"{finding.code}:{finding.subject}"] = finding

    @property
    def x(self) -> np.ndarray:
        """The state [p, q, ν, f] (13 + N)."""
        return self._runner.x

    @property
    def t(self) -> float:
        """Simulated time since the last reset (s)."""
        return self._runner.t_s

    @property
    def integral(self) -> np.ndarray:
        """The controller's error integrals (6,)."""
        return self._runner.workspace.integral

    @property
    def thrust_limits_n(self) -> np.ndarray:
        """(N, 2) each thruster's [−reverse, +forward] limit (N), for bars."""
        return np.stack([self.model.f_min, self.model.f_max], axis=1)

    @property
    def capacity_si(self) -> np.ndarray:
        """(6, 2) the layout's most negative and most positive pure force/moment per DoF, for sliders."""
        return np.array(self.analysis.max_wrench)

    def set_design(self, analysis: Analysis) -> None:
        """Swap in an edited layout; the vehicle keeps its pose, velocity and thruster states by name."""
        with self._lock:
            self._install(analysis, keep_state=True)

    def set_current(self, current_ned_m_s: np.ndarray) -> None:
        """Change the water current (NED, m/s) under the running vehicle."""
        with self._lock:
            self.current_ned = np.asarray(current_ned_m_s, dtype=float)
            self._install(self.analysis, keep_state=True)

    def set_ideal_thrust(self, ideal: bool) -> None:
        """Switch ideal thrust (no lag, no saturation) on or off under the running vehicle."""
        with self._lock:
            self.ideal_thrust = bool(ideal)
            self._install(self.analysis, keep_state=True)

    # -- drive modes ------------------------------------------------------------------------------
    def drive_wrench(self, wrench: np.ndarray, *, hold_attitude: bool = True) -> None:
        """Apply a body wrench (N, N·m) through the allocator; optionally hold the present attitude."""
        with self._lock:
            self.wrench = np.asarray(wrench, dtype=float).copy()
            self.mode = MODE_HOLD_ATTITUDE if hold_attitude else MODE_OPEN_LOOP
            # Held, or (open loop) the attitude departures are measured from: where it is now.
            self.target_q = self.x[3:7].copy()
            self._runner.reset_controller()
            self._new_watch()

    def track(self, position_m: np.ndarray, rpy_rad: np.ndarray) -> None:
        """Track a pose target (NED m; roll, pitch, yaw rad)."""
        with self._lock:
            self.mode = MODE_POSE
            self.target_pos = np.asarray(position_m, dtype=float).copy()
            self.target_q = quat_from_euler(*np.asarray(rpy_rad, dtype=float))
            self._new_watch()

    def reset(self) -> LiveFrame:
        """Back to the design pose: at rest at the origin, level; trail, findings and integrals cleared.
        Returns that frame (also when the runner is paused, so the view can show it at once)."""
        with self._lock:
            self._install(self.analysis, keep_state=False)
            self.target_q = np.array([1.0, 0.0, 0.0, 0.0])
            if self.mode != MODE_POSE:
                self.target_pos = np.zeros(3)
            self._new_watch()
            return self.frame()

    # -- stepping ---------------------------------------------------------------------------------
    def advance(self, seconds: float) -> LiveFrame:
        """Integrate ``seconds`` of simulated time (whole steps) and return the new frame."""
        steps = max(1, int(round(seconds / self.dt)))
        with self._lock:
            if not self.diverged:
                cmd = command(self.mode, self.wrench, self.target_pos, self.target_q)
                chunk = self._runner.run(steps, cmd)
                if chunk.done:
                    self.residual = chunk.residual_si[-1].copy()
                    self.f_cmd = chunk.f_cmd_n[-1].copy()
                    self.power_w = float(chunk.power_w[-1])
                if chunk.status != STATUS_OK:
                    self.diverged = True
                    what = "allocation failed" if chunk.status == STATUS_ALLOCATOR_FAILED else "diverged"
                    self._findings["run-diverged"] = Finding(
                        "run-diverged",
                        "error",
                        f"the live run {what} at t = {self.t:.2f} s and was stopped; press Reset",
                        {"t_s": self.t},
                    )
                    log.warning("live simulation stopped at t = %.2f s (status %d)", self.t, chunk.status)
                self._observe(chunk)
                self._extend_trail()
            return self.frame()

    def _extend_trail(self) -> None:
        """Add the vehicle's position to the trail once it is ``TRAIL_STEP_M`` from the trail's last point
        (the oldest points beyond ``TRAIL_LENGTH`` dropped); nearer, the trail stays as it is."""
        position = self.x[0:3]
        if float(np.linalg.norm(position - self.trail[-1])) < TRAIL_STEP_M:
            return
        self.trail.append(position.copy())
        del self.trail[:-TRAIL_LENGTH]
        self.trail_revision += 1

    def _observe(self, chunk) -> None:
        """Update the departure watch and the stability findings from a chunk."""
        # One compiled pass gives the watch its attitude errors and this its peak speed through the water.
        seen = track(
            chunk.states, self.target_q, self.current_ned, self.model.f_min, self.model.f_max, with_rpy=False
        )
        if self._watch is not None and self.departure is None:
            dep = self._watch.observe(
                chunk.t0_s,
                chunk.states,
                self.target_q,
                chunk.f_cmd_n,
                chunk.residual_si,
                chunk.tau_cmd_si,
                error=(seen.error_vector_rad, seen.error_rad),
            )
            if dep is not None:
                self.departure = dep
                self._findings[dep.code] = dep.finding()
        closed = self.mode != MODE_OPEN_LOOP
        speed = seen.peak_speed_m_s
        if speed > self._peak_speed:
            self._peak_speed = speed
            for plane, upto in stable_speeds(self.model).items():
                if speed > upto and math.isfinite(upto):
                    held = closed and bool(self._runner.controller.held[ROTATION_PLANES.index(plane)])
                    self._findings[f"open-loop-unstable:{plane}"] = Finding(
                        "open-loop-unstable",
                        "info" if held else "warning",
                        f"open-loop unstable in {plane} above {upto:.3g} m/s; the run has reached "
                        f"{speed:.3g} m/s through the water"
                        + (" (the controller holds it)" if held else " and nothing holds it"),
                        {"stable_up_to_m_s": upto, "peak_speed_m_s": speed},
                        subject=plane,
                    )

    def frame(self) -> LiveFrame:
        """Return the present state as a frame (without advancing)."""
        with self._lock:
            m = self.model
            f = self.f_cmd
            at_max = np.abs(f - m.f_max) < 1e-9 * (1 + np.abs(m.f_max))
            at_min = np.abs(f - m.f_min) < 1e-9 * (1 + np.abs(m.f_min))
            saturated = (at_max | at_min) & (np.abs(f) > 0)
            x = self.x
            thrust = x[13:].copy()
            limit = np.where(thrust >= 0.0, m.f_max, -m.f_min)
            fraction = np.where(limit > 0, thrust / np.maximum(np.abs(limit), 1e-12), 0.0)
            if self.ideal_thrust:
                design = self._runner.source_model
                limit = np.where(thrust >= 0.0, design.f_max, -design.f_min)
                fraction = thrust / np.maximum(np.abs(limit), 1e-12)
            v_r = relative_velocity(x[None], self.current_ned)[0]
            return LiveFrame(
                self.t,
                x[0:3].copy(),
                x[3:7].copy(),
                x[7:13].copy(),
                thrust,
                saturated,
                self.residual.copy(),
                self.diverged,
                thrust_command_n=f.copy(),
                thrust_fraction=fraction,
                thruster_names=m.thruster_names,
                attitude_error_rad=float(attitude_error(x[3:7], self.target_q)[1]),
                speed_through_water_m_s=float(np.linalg.norm(v_r)),
                departure=self.departure,
                power_w=self.power_w if m.has_power else None,
                energy_wh=self._runner.energy_j / 3600.0 if m.has_power else None,
                findings=tuple(self._findings.values()),
            )

    # The studio's panel reads the frame through this name.
    _frame = frame


class LiveRunner:
    """Advance a LiveSimulation from a background thread at ``fps`` frames a second, × ``speed``.

    With a ``ready`` event the thread advances nothing until it is set, playing or not: the studio sets it
    once the simulator's kernels are compiled (``studio.ui.warmup``), so the first Play never compiles
    them inside the simulation's lock, which edits and every tab's view of the run wait on.
    """

    def __init__(
        self,
        sim: LiveSimulation,
        on_frame: Callable[[LiveFrame], None],
        *,
        fps: float = 30.0,
        ready: threading.Event | None = None,
    ) -> None:
        self.sim = sim
        self.on_frame = on_frame
        self.fps = fps
        self.speed = 1.0
        self.ready = ready if ready is not None else threading.Event()
        if ready is None:
            self.ready.set()
        self.playing = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="live-simulation", daemon=True)
        self.frames = 0

    def start(self) -> None:
        """Start the thread (paused until ``play``)."""
        self._thread.start()

    def play(self) -> None:
        self.playing.set()

    def pause(self) -> None:
        self.playing.clear()

    def reset(self) -> LiveFrame:
        """Reset the simulation to the design pose and hand that frame to the callback, playing or not."""
        frame = self.sim.reset()
        try:
            self.on_frame(frame)
        except Exception:
            log.exception("live frame callback failed")
        return frame

    def stop(self) -> None:
        """Stop the thread and wait for it."""
        self._stop.set()
        self.playing.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)

    def _loop(self) -> None:
        period = 1.0 / self.fps
        next_time = time.perf_counter()
        while not self._stop.is_set():
            self.playing.wait()
            if self._stop.is_set():
                break
            if not self.ready.is_set():
                self._stop.wait(0.05)  # the kernels are still being compiled elsewhere
                next_time = time.perf_counter()
                continue
            # The frame's cost is this thread's CPU time, not the wall time: on a loaded machine a frame
            # of 11 ms of CPU took 55 ms of wall time waiting for a core, and resting as long again held
            # the run at 9 frames a second (the page's pose rate with it) while it held the GIL for 11 ms.
            started = time.thread_time()
            frame = self.sim.advance(period * self.speed)
            try:
                self.on_frame(frame)
            except Exception:
                log.exception("live frame callback failed")
            self.frames += 1
            next_time += period
            now = time.perf_counter()
            delay = frame_wait_s(next_time, now, time.thread_time() - started)
            if delay > 0:
                self._stop.wait(delay)
            if next_time < now + delay:
                next_time = now + delay  # fell behind (slow machine): do not try to catch up

"""The shared live run as the studio drives it: its settings, Play/Pause/Reset/steps, and every frame shown.

``StudioSimulation`` is a part of ``studio.ui.studio.Studio`` (a mixin: its methods are the studio's);
the run itself is ``studio.ui.live`` on its own thread, prepared by ``studio.ui.warmup``.
"""

from __future__ import annotations

import math
import threading
from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import viser
from viser._messages import LiteralColor

from studio.errors import vector_text
from studio.physics.allocation import DOF_NAMES
from studio.sim.simulate import angle_of_attack, stalled
from studio.ui.live import LiveFrame, LiveRunner, LiveSimulation
from studio.ui.panels.simulate import DRIVES
from studio.ui.scene import SceneView
from studio.ui.session import DesignSession
from studio.ui.tab import TabView
from studio.ui.text import md_text
from studio.ui.warmup import SimulatorWarmup

__all__ = ["StudioSimulation"]

#: Samples kept for the plots, and how many animation frames between plot refreshes.
PLOT_SAMPLES = 600
PLOT_EVERY_FRAMES = 10
#: The water-current arrow is redrawn at the vehicle every this many frames.
FOLLOW_EVERY_FRAMES = 3
#: The standard step per DoF for one-click manoeuvres: 1 m, 20°, 20°, 45° (as studio.sim.manoeuvres).
STEP_SIZES = (1.0, 1.0, 1.0, math.radians(20.0), math.radians(20.0), math.radians(45.0))

#: The notification colour of a finding's severity.
SEVERITY_COLOUR: dict[str, LiteralColor] = {"error": "red", "warning": "orange", "info": "blue"}


class StudioSimulation:
    """The one live run every tab shares: its settings and controls, and each frame in every tab."""

    server: viser.ViserServer
    session: DesignSession
    tabs: dict[int, TabView]
    scene: SceneView
    live: LiveSimulation
    runner: LiveRunner
    simulator: SimulatorWarmup
    sim_ready: threading.Event
    sim_settings: dict[str, Any]
    target: viser.TransformControlsHandle
    trail: viser.LineSegmentsHandle
    _lock: threading.RLock
    _scene_wanted: threading.Event
    _history: deque
    _thrust_history: deque
    _frames: int
    #: The ``LiveSimulation.trail_revision`` the trail node shows.
    _trail_drawn: int = -1
    _flags: dict[str, bool]
    _notified: set[tuple[str, str | None]]

    # Methods of the other parts, named for the type checker only (at run time they are the studio's own).
    if TYPE_CHECKING:

        def _draw_current(self) -> None: ...

        def _each_tab(self, what: str, show: Callable[[TabView], object]) -> None: ...

    # ------------------------------------------------------------------ simulation

    def sim_set(self, **changes) -> None:
        """Change the shared run's settings from one tab; every tab's Simulate panel shows them."""
        self.sim_settings.update(changes)
        if "speed" in changes:
            self.runner.speed = float(changes["speed"])
        with self._lock:
            if self.sim_ready.is_set():  # until then only recorded: the warm-up applies them
                if "current" in changes:
                    self.live.set_current(np.array(changes["current"], dtype=float))
                if "ideal" in changes:
                    self.live.set_ideal_thrust(bool(changes["ideal"]))
                self._drive()
            else:  # the marker is the scene's, not the run's: it shows the setting at once
                self._show_target()
        if "current" in changes:
            self._scene_wanted.set()
        self._each_tab("the run's settings", lambda tab: tab.simulate.show_settings(self.sim_settings))

    def _show_target(self) -> bool:
        """Show the pose target's marker at the settings' target while the drive is the pose target, hide
        it otherwise; return whether it is the pose target."""
        s = self.sim_settings
        pose = s["drive"] == "pose target"
        self.target.visible = pose
        if pose and not np.allclose(self.target.position, s["target_pos"]):
            self.target.position = np.array(s["target_pos"], dtype=float)
        return pose

    def _drive(self) -> None:
        """Give the run the settings' drive (the simulator is ready)."""
        s = self.sim_settings
        if self._show_target():
            self.live.track(
                np.array(s["target_pos"], dtype=float), np.radians(np.array(s["target_rpy"], dtype=float))
            )
        else:
            self.live.drive_wrench(np.array(s["wrench"], dtype=float), hold_attitude=s["drive"] == DRIVES[0])

    def sim_play(self) -> None:
        """Play the shared run; while the simulator is still being prepared, say so (it starts once ready)."""
        with self._lock:
            ready = self.sim_ready.is_set()
            if ready:
                self._drive()
            self.runner.play()
        if not ready:
            self._say_status(self.simulator.progress + " The run starts as soon as it is ready.")

    def _say_status(self, text: str) -> None:
        """Show ``text`` in every tab's Simulate status."""

        def show(tab: TabView) -> None:
            tab.simulate.status.content = text

        self._each_tab("the run's status", show)

    def _show_preparing(self, text: str) -> None:
        """The warm-up's progress, in every tab's Simulate status (from the warm-up thread)."""
        if self.sim_ready.is_set():
            return
        if self.runner.playing.is_set():
            text += " The run starts as soon as it is ready."
        self._say_status(text)

    def _simulator_ready(self) -> None:
        """The kernels are compiled: give the run the latest design and settings, then let it run."""
        with self._lock:
            s = self.sim_settings
            self.live.set_current(np.array(s["current"], dtype=float))
            self.live.set_ideal_thrust(bool(s["ideal"]))
            self.live.set_design(self.session.analysis)
            self._drive()
            self.sim_ready.set()
            playing = self.runner.playing.is_set()
        if not playing:
            self._say_status("the simulator is ready: press Play")

    def sim_pause(self) -> None:
        self.runner.pause()
        self._say_status("paused")

    def sim_reset(self) -> None:
        """Back to the design pose with the plots and trail cleared, also when paused."""
        with self._lock:
            ready = self.sim_ready.is_set()
        if ready:
            self.runner.reset()  # hands the design-pose frame to _on_frame, playing or not
        self._history.clear()
        self._thrust_history.clear()
        self._notified.clear()
        with self.server.atomic():
            self.trail.points = np.zeros((1, 2, 3), dtype=np.float32)
        names = self.session.design.thruster_names
        said = "reset to the design pose" + (" (running)" if self.runner.playing.is_set() else "")

        def show(tab: TabView) -> None:
            tab.simulate.show_history(np.zeros((0, 7)), np.zeros((0, len(names))), names)
            tab.simulate.findings.content = ""
            tab.simulate.status.content = said

        self._each_tab("the run's reset", show)

    def sim_step(self, dof: str) -> None:
        """One-click manoeuvre: track a target one standard step away in ``dof`` from the present pose."""
        k = DOF_NAMES.index(dof)
        pos = self.live.x[0:3].copy()
        # Before the simulator is ready the vehicle has not moved from the design pose (level).
        rpy = (
            np.degrees(np.array(self.live.frame().attitude_rpy_rad))
            if self.sim_ready.is_set()
            else np.zeros(3)
        )
        if k < 3:
            pos[k] += STEP_SIZES[k]
        else:
            rpy[k - 3] += math.degrees(STEP_SIZES[k])
        self.sim_set(
            drive="pose target", target_pos=[float(v) for v in pos], target_rpy=[float(v) for v in rpy]
        )
        self.sim_play()

    def _on_target_drag(self, event) -> None:
        if getattr(event, "client", None) is None:
            return
        self.sim_set(drive="pose target", target_pos=[float(v) for v in self.target.position])

    def _notify(self, kind: str, title: str, body: str, color: LiteralColor) -> None:
        """Tell every tab, once per kind: a repeat updates the tab's note of that kind instead of adding one."""
        self._each_tab(f"the {kind} note", lambda tab: tab.notify(kind, title, body, color))

    def _warn_on_changes(self, frame: LiveFrame) -> None:
        m = self.live.model
        alphas, speeds = angle_of_attack(frame.quaternion[None], frame.velocity_body[None], m.current_ned)
        alpha = float(alphas[0])
        flags = {
            "saturated": bool(frame.saturated.any()),
            "stall": bool(stalled(alphas, speeds, m.stall_angle_rad)[0]),
            "diverged": frame.diverged,
        }
        names = [n for n, s in zip(m.thruster_names, frame.saturated) if s]
        texts: dict[str, tuple[str, str, LiteralColor]] = {
            "saturated": ("Thrusters saturated", f"at their limits: {', '.join(names)}", "orange"),
            "stall": (
                "Beyond the stall angle",
                f"angle of attack {math.degrees(alpha):.0f}° exceeds the C_L table's stall",
                "orange",
            ),
            "diverged": ("Simulation diverged", "the run stopped; press Reset", "red"),
        }
        for key, on in flags.items():
            if on and not self._flags.get(key, False):
                self._notify(key, *texts[key])
            self._flags[key] = on

    def _on_frame(self, frame: LiveFrame) -> None:
        self._warn_on_changes(frame)
        self._history.append((frame.t_s, *frame.velocity_body[0:3], *np.degrees(frame.attitude_rpy_rad)))
        self._thrust_history.append(np.asarray(frame.thrust_n, dtype=float))
        self._frames += 1
        a = self.live.analysis
        with self._lock, self.server.atomic():
            self.scene.vehicle.position = tuple(frame.position_m)
            self.scene.vehicle.wxyz = tuple(frame.quaternion)
            if frame.thrust_n.size == len(a.design.thrusters):
                self.scene.update_thrust(a, frame.thrust_n, frame.saturated)
            if self.live.trail_revision != self._trail_drawn:  # only when the trail changed
                self._trail_drawn = self.live.trail_revision
                trail = np.array(self.live.trail)
                if len(trail) >= 2:
                    self.trail.points = np.stack([trail[:-1], trail[1:]], axis=1)
            if self._frames % FOLLOW_EVERY_FRAMES == 0:
                self._draw_current()
        # Every frame, as the vehicle moves (every third lagged 15 cm behind a 15 N surge, far enough to carry
        # a framed vehicle off the canvas's edge), and at once: the page applies the pose and each tab's camera
        # as they come (two messages), so between them it holds the vehicle moved and the camera not yet; the
        # status and the plots were computed and sent in that gap. A camera that moved less than 1 cm is not
        # sent.
        self._each_tab("the camera's follow", lambda tab: tab.follow())
        self._report_findings(frame)
        rpy = np.degrees(frame.attitude_rpy_rad)
        saturated = [
            n for n, on in zip(frame.thruster_names or a.design.thruster_names, frame.saturated) if on
        ]
        status = (
            "**the simulation diverged and stopped** — press Reset"
            if frame.diverged
            else f"t {frame.t_s:.1f} s · position {vector_text(frame.position_m, 'm', 2)} · roll/pitch/yaw "
            f"{vector_text(rpy, '°', 1)}"
            + (
                f" · thrusters {frame.power_w:.1f} W, {frame.energy_wh:.3g} Wh used"
                if frame.power_w is not None and frame.energy_wh is not None
                else ""
            )
            + (f" · **saturated: {md_text(', '.join(saturated))}**" if saturated else "")
        )
        plots: tuple[np.ndarray, np.ndarray] | None = None
        if self._frames % PLOT_EVERY_FRAMES == 0 and len(self._history) >= 2:
            history = np.array(self._history)
            thrust = np.array([f for f in self._thrust_history if len(f) == len(a.design.thrusters)])
            if len(thrust) == len(history):
                plots = (history, thrust)

        def show(tab: TabView) -> None:
            tab.simulate.status.content = status
            if plots is not None:
                tab.simulate.show_history(*plots, a.design.thruster_names)

        self._each_tab("the live run's frame", show)

    def _report_findings(self, frame: LiveFrame) -> None:
        """Show what the run found (a departure and its cause, open-loop instability) in every tab's Simulate
        panel, and notify each new one once (one note per kind, the latest replacing the one before)."""
        findings = frame.findings
        if not findings:
            return
        from studio.ui.panels.analysis import findings_html

        html_text = findings_html(findings)

        def show(tab: TabView) -> None:
            if tab.simulate.findings.content != html_text:
                tab.simulate.findings.content = html_text

        self._each_tab("the run's findings", show)
        for f in findings:
            key = (f.code, f.subject)
            if key in self._notified:
                continue
            self._notified.add(key)
            self._notify(f.code, f.code.replace("-", " ").capitalize(), f.text, SEVERITY_COLOUR[f.severity])

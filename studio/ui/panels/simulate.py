"""The Simulate tab: play the live 6-DoF run (shared by every tab), drive it by a wrench or a pose target,
set the current and the speed, step a DoF in one click, follow it with the camera, and plot velocity,
attitude and each thruster's thrust against time in seconds."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
import viser
from viser import uplot

from studio.errors import vector_text
from studio.physics.allocation import DOF_NAMES
from studio.ui.widgets import VectorBox, read_boxes, set_if_changed
from studio.vehicle.analysis import Analysis

__all__ = ["DRIVES", "SimulatePanel"]

DRIVES = ("wrench, attitude held", "wrench, open loop", "pose target")
_SECONDS: dict[str, uplot.Scale] = {"x": uplot.Scale(time=False)}


def _plot(gui: viser.GuiApi, title: str, unit: str, labels: tuple[str, ...], colours: tuple[str, ...]):
    series = (uplot.Series(label="t (s)"),) + tuple(
        uplot.Series(label=label, stroke=colour) for label, colour in zip(labels, colours)
    )
    return gui.add_uplot(
        (np.zeros(1),) * (len(labels) + 1),
        series,
        title=f"{title} ({unit})",
        aspect=2.0,
        scales=_SECONDS,
        axes=({"label": "t (s)"}, {"label": unit}),
    )


_PALETTE = (
    "#1f77b4",
    "#2ca02c",
    "#d62728",
    "#ff7f0e",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#7f7f7f",
    "#bcbd22",
    "#17becf",
)


class SimulateHost(Protocol):
    """What the Simulate panel needs of the shared live run: its settings and the controls that drive it."""

    sim_settings: dict[str, Any]

    def sim_play(self) -> None: ...
    def sim_pause(self) -> None: ...
    def sim_reset(self) -> None: ...
    def sim_step(self, dof: str) -> None: ...
    def sim_set(self, **changes) -> None: ...


class SimulatePanel:
    """Handles of the Simulate tab in one browser tab; its values mirror the shared run's settings.

    ``run`` is the shared live run, ``analysis`` the design's when the panel is built (the sliders' reach
    and the thrust plot's series), ``say`` the tab's status line and ``container`` the tab the panel sits
    in (the thrust plot is rebuilt there when the thrusters change)."""

    def __init__(
        self,
        gui: viser.GuiApi,
        run: SimulateHost,
        analysis: Analysis,
        *,
        say: Callable[[str], None],
        container: viser.GuiTabHandle,
    ) -> None:
        self.run_host = run
        self._say = say
        self._container = container
        state = run.sim_settings
        self.run = gui.add_button_group(
            "run",
            ("Play", "Pause", "Reset"),
            hint="Reset: back to the design pose, plots cleared (also when paused)",
        )
        self.speed = gui.add_slider("speed (× real time)", 0.25, 4.0, 0.25, state["speed"])
        self.drive = gui.add_dropdown("drive", DRIVES, initial_value=state["drive"])
        capacity = analysis.max_wrench
        self.wrench = []
        for k, dof in enumerate(DOF_NAMES):
            reach = float(max(abs(capacity[k, 0]), abs(capacity[k, 1]), 0.1))
            unit = "N" if k < 3 else "N·m"
            self.wrench.append(
                gui.add_slider(
                    f"{dof} ({unit})",
                    -round(reach, 1),
                    round(reach, 1),
                    0.1,
                    float(state["wrench"][k]),
                    hint=f"commanded {dof}, within the layout's capacity ±{reach:.1f} {unit}",
                )
            )
        # Text boxes in a form: what is typed stays as typed; Set (or Enter in a box) commits them.
        self.form = gui.add_form(None)
        with self.form:
            self.target_pos = VectorBox(
                gui,
                "target",
                tuple(state["target_pos"]),
                unit="m",
                decimals=3,
                axes=("north", "east", "down"),
                hint="pose target position in metres, NED",
            )
            self.target_rpy = VectorBox(
                gui,
                "target",
                tuple(state["target_rpy"]),
                unit="°",
                decimals=1,
                axes=("roll", "pitch", "yaw"),
                hint="pose target attitude, degrees",
            )
            self.current = VectorBox(
                gui,
                "current",
                tuple(state["current"]),
                unit="m/s",
                decimals=3,
                axes=("north", "east", "down"),
                hint="water velocity over ground, metres per second, NED",
            )
        self.set_water = gui.add_button(
            "Set target and current", hint="use the target and current above (Enter in a box)"
        )
        self.step_dof = gui.add_dropdown("step manoeuvre", DOF_NAMES, initial_value="surge")
        self.step = gui.add_button("Step (1 m / 20° / 45° from here)")
        self.ideal = gui.add_checkbox(
            "ideal thrust",
            False,
            hint="the wrench as commanded: no thruster lag, no saturation (a textbook model)",
        )
        self.follow = gui.add_checkbox("camera follows the vehicle", True)
        self.status = gui.add_markdown("paused")
        self.findings = gui.add_html("")
        n = len(analysis.design.thrusters)
        self.plots = {
            "velocity": _plot(gui, "velocity", "m/s", ("u", "v", "w"), _PALETTE[:3]),
            "attitude": _plot(gui, "attitude", "°", ("roll", "pitch", "yaw"), _PALETTE[:3]),
            "thrust": _plot(gui, "thrust per thruster", "N", analysis.design.thruster_names, _PALETTE * 4)
            if n
            else None,
        }
        self._thrust_names = analysis.design.thruster_names
        self._gui = gui
        self._wire()

    def _wire(self) -> None:
        live = self.run_host
        actions = {"Play": live.sim_play, "Pause": live.sim_pause, "Reset": live.sim_reset}
        self.run.on_click(lambda e: actions[e.target.value]())
        self.step.on_click(lambda _e: live.sim_step(self.step_dof.value))
        self.speed.on_update(lambda e: live.sim_set(speed=float(self.speed.value)) if e.client else None)
        self.drive.on_update(lambda e: live.sim_set(drive=self.drive.value) if e.client else None)
        for handle in self.wrench:
            handle.on_update(
                lambda e: live.sim_set(wrench=[float(s.value) for s in self.wrench]) if e.client else None
            )
        self.set_water.on_click(lambda _e: self.commit())
        self.form.on_submit(lambda _e: self.commit())

    def commit(self) -> None:
        """Use the typed target and current: every box must hold a complete number, else nothing changes
        and each bad box says why under it."""
        boxes = (*self.target_pos.boxes, *self.target_rpy.boxes, *self.current.boxes)
        values, problems = read_boxes(boxes)
        if problems:
            self._say(f"**Not set:** {'; '.join(problems)} — nothing changed.")
            return
        self.run_host.sim_set(
            target_pos=list(values[0:3]), target_rpy=list(values[3:6]), current=list(values[6:9])
        )
        self.show_settings(self.run_host.sim_settings, force=True)
        self._say(
            f"pose target {vector_text(values[0:3], 'm', 3)}, {vector_text(values[3:6], '°', 1)}; "
            f"current {vector_text(values[6:9], 'm/s', 3)} (north, east, down)"
        )

    def show_settings(self, state: dict, *, force: bool = False) -> None:
        """Show the shared run's settings (another tab, a step or the target gizmo changed them); a box the
        designer is typing in keeps its text unless ``force`` (after a commit here)."""
        set_if_changed(self.speed, "value", float(state["speed"]))
        set_if_changed(self.drive, "value", state["drive"])
        for handle, value in zip(self.wrench, state["wrench"]):
            set_if_changed(handle, "value", float(np.clip(value, handle.min, handle.max)))
        self.target_pos.show(state["target_pos"], force=force)
        self.target_rpy.show(state["target_rpy"], force=force)
        self.current.show(state["current"], force=force)
        set_if_changed(self.ideal, "value", bool(state["ideal"]))

    def show_capacity(self, capacity: np.ndarray) -> None:
        """Rescale the wrench sliders to the layout's capacity (after a layout edit)."""
        for k, handle in enumerate(self.wrench):
            reach = round(float(max(abs(capacity[k, 0]), abs(capacity[k, 1]), 0.1)), 1)
            set_if_changed(handle, "min", -reach)
            set_if_changed(handle, "max", reach)

    def show_thrusters(self, names: tuple[str, ...]) -> None:
        """Rebuild the per-thruster thrust plot when the layout's thrusters change (same place in the tab)."""
        if names == self._thrust_names:
            return
        old = self.plots["thrust"]
        order = old.order if old is not None else None
        if old is not None:
            old.remove()
        with self._container:
            self.plots["thrust"] = self._gui.add_uplot(
                (np.zeros(1),) * (len(names) + 1),
                (uplot.Series(label="t (s)"),)
                + tuple(uplot.Series(label=n, stroke=c) for n, c in zip(names, _PALETTE * 4)),
                title="thrust per thruster (N)",
                aspect=2.0,
                scales=_SECONDS,
                axes=({"label": "t (s)"}, {"label": "N"}),
                order=order,
            )
        self._thrust_names = names

    def show_history(self, history: np.ndarray, thrust: np.ndarray, names: tuple[str, ...]) -> None:
        """Plot ``history`` rows (t, u, v, w, roll, pitch, yaw in degrees) and ``thrust`` (N per thruster)."""
        if len(history) < 2:
            empty = np.zeros(1)
            self.plots["velocity"].data = (empty,) * 4
            self.plots["attitude"].data = (empty,) * 4
            if self.plots["thrust"] is not None:
                self.plots["thrust"].data = (empty,) * (len(self._thrust_names) + 1)
            return
        cols = history.T
        self.plots["velocity"].data = (cols[0], cols[1], cols[2], cols[3])
        self.plots["attitude"].data = (cols[0], cols[4], cols[5], cols[6])
        if (
            self.plots["thrust"] is not None
            and thrust.shape[1] == len(self._thrust_names)
            and names == self._thrust_names
        ):
            self.plots["thrust"].data = (cols[0], *thrust.T)

"""The studio's two redraw threads: the shared scene, a moment behind the text, and the Analysis report.

``StudioRedraw`` is a part of ``studio.ui.studio.Studio`` (a mixin: its methods are the studio's; the
studio starts the threads on ``_scene_loop`` and ``_report_loop``).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import viser

from studio.ui.live import LiveSimulation
from studio.ui.scene import SceneView, bounding_sphere, frame_camera, vehicle_points_m
from studio.ui.session import DesignSession
from studio.ui.tab import DEFAULT_ASPECT, DEFAULT_FOV_RAD, TabView
from studio.vehicle.analysis import Analysis

__all__ = ["StudioRedraw"]

log = logging.getLogger("studio.ui.studio")  # the studio's one logger, as before it was split

#: How long the scene redraw waits behind the text it goes with (s).
SCENE_DEFER_S = 0.03
#: The Analysis report is computed once the design has been quiet this long (s) …
REPORT_QUIET_S = 0.5
#: … or this long after the first change it waits on, whichever comes first (s).
REPORT_LATEST_S = 2.0


class StudioRedraw:
    """The shared scene and every tab's Analysis report, each redrawn from its own thread."""

    server: viser.ViserServer
    session: DesignSession
    tabs: dict[int, TabView]
    scene: SceneView
    live: LiveSimulation
    current_arrow: viser.ArrowsHandle
    scene_options: dict[str, bool]
    _lock: threading.RLock
    _closing: threading.Event
    _scene_wanted: threading.Event
    _scene_pending: Analysis
    _report_wanted: threading.Event
    _reported: Analysis | None

    # Methods of the other parts, named for the type checker only (at run time they are the studio's own).
    if TYPE_CHECKING:

        def _show_in(self, tab: TabView, what: str, show: Callable[[TabView], object]) -> bool: ...

        def _each_tab(self, what: str, show: Callable[[TabView], object]) -> None: ...

    def set_scene_options(self, **options: bool) -> None:
        """Show or hide the envelopes, or make the hull opaque, for everyone; every tab's boxes follow."""
        framing = options.get("envelopes", self.scene_options["envelopes"]) != self.scene_options["envelopes"]
        self.scene_options.update(options)

        def show(tab: TabView) -> None:
            tab.hull.show_scene_options(self.scene_options)
            if framing:  # the envelopes come or go: frame what is drawn
                tab.view("Fit view")

        self._each_tab("the scene options", show)
        self._scene_wanted.set()

    def flush_scene(self) -> None:
        """Bring the scene up to date now (what the scene thread would do a moment later)."""
        with self._lock, self.server.atomic():
            self._redraw_scene(self._scene_pending)

    def _scene_loop(self) -> None:
        while not self._closing.is_set():
            self._scene_wanted.wait()
            self._scene_wanted.clear()
            if self._closing.is_set():
                break
            self._closing.wait(SCENE_DEFER_S)
            try:
                with self._lock, self.server.atomic():
                    self._redraw_scene(self._scene_pending)
            except Exception:
                log.exception("scene redraw failed")

    def _report_loop(self) -> None:
        """Show the latest design's report in every tab's Analysis tab, computed here: its performance part
        (top speeds, least-power holds) takes 0.1–0.4 s of CPU, and computed in the refresh it held every
        drag's answer and every other change behind it (the soak's stalls). Changes that land meanwhile
        are shown together, as the latest."""
        while not self._closing.is_set():
            self._report_wanted.wait()
            # Wait for the design to be quiet a moment (a drag, four tabs dragging), but not for ever: one
            # report for a burst of changes, and its CPU (which the drags' answers share) not spent on
            # layouts that were gone before anyone could read their report.
            first_s = time.monotonic()
            while True:
                self._report_wanted.clear()
                if self._closing.wait(REPORT_QUIET_S) or not self._report_wanted.is_set():
                    break
                if time.monotonic() - first_s >= REPORT_LATEST_S:
                    break
            self._report_wanted.clear()
            if self._closing.is_set():
                break
            try:
                self._show_report(self.session.analysis)
            except Exception:
                log.exception("showing the analysis report failed")

    def _show_report(self, a: Analysis) -> None:
        """Show ``a``'s report in every tab (its own frame: a departed tab is not kept alive by the loop; a tab
        that leaves while it is shown neither stops the others' reports nor is kept by a logged traceback)."""
        a.performance  # noqa: B018 - computed once here (the analysis caches it), off every lock
        for tab in list(self.tabs.values()):
            if a is not self.session.analysis:
                return  # a newer change has set _report_wanted: that one is shown next
            self._show_in(tab, "the analysis report", lambda t: t.analysis_panel.show(a))
        self._reported = a

    def report_shown(self, timeout_s: float = 60.0) -> bool:
        """Wait until every tab's Analysis report shows the current design (for tests and scripts)."""
        end = time.monotonic() + timeout_s
        while self._reported is not self.session.analysis or self._report_wanted.is_set():
            if time.monotonic() > end:
                return False
            time.sleep(0.02)
        return True

    def _redraw_scene(self, a: Analysis) -> None:
        self.scene.draw(
            a, envelopes=self.scene_options["envelopes"], opaque_hull=self.scene_options["opaque"]
        )
        # A thruster a tab holds by its gizmo stays drawn where that drag put it (its preview on this
        # design): drawn back on the design, it jumped under the pointer while another tab's commit was
        # redrawn (the shared scene shows every held drag, each preview over the design in turn).
        # So do the thrusters a held hull handle re-seats and the CG and CB of a held component's or hull
        # handle's drag (their previews move them; drawn back on the design, they jumped the same way).
        if a is self.session.analysis:
            revision = self.session.revision
            for tab in list(self.tabs.values()):
                held = tab.held_preview(revision)
                if held is not None:
                    self.scene.preview_layout(held)
                for view in (tab.components, tab.hull_handles):
                    held = view.held_preview(revision)
                    if held is not None:
                        self.scene.preview_layout(held)
                        self.scene.cg.position = tuple(held.mass.centre_of_gravity_m)
                        self.scene.cb.position = tuple(held.centre_of_buoyancy_m)
        self._draw_current()

    def _draw_current(self) -> None:
        cur = np.asarray(self.live.current_ned, dtype=float)
        speed = float(np.linalg.norm(cur))
        self.current_arrow.visible = speed > 1e-9
        if speed > 1e-9:
            # At the vehicle, upstream of it, pointing with the water: the arrow shows where the flow goes.
            size = float(self.session.analysis.hull.extents_m.max())
            at = np.asarray(self.live.x[0:3], dtype=float)
            start = at - (0.8 * size) * cur / speed + np.array([0.0, 0.0, -0.6 * size])
            self.current_arrow.points = np.array(
                [[start, start + 0.3 * size * cur / max(speed, 0.3)]], dtype=np.float32
            )

    def frame_initial_camera(self, a: Analysis) -> None:
        """Frame the vehicle for every tab that connects from now on (iso view, vehicle filling the view)."""
        centre, radius = bounding_sphere(vehicle_points_m(a))
        position, up = frame_camera(centre, radius, "iso", DEFAULT_FOV_RAD, aspect=DEFAULT_ASPECT)
        cam = self.server.initial_camera
        cam.up = tuple(up)
        cam.look_at = tuple(centre)
        cam.position = tuple(position)

    def vehicle_position(self) -> np.ndarray:
        """Where the running vehicle is now (NED, m)."""
        return np.asarray(self.live.x[0:3], dtype=float)

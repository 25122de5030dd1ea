"""The browser studio: one shared design, one shared scene and live run, and a view per browser tab.

The studio holds handles, not physics. Every edit goes through the ``DesignSession`` (one design shared
by all tabs, undoable, autosaved) and every number comes from ``studio.vehicle``. The scene everyone sees
(``SceneView``) and the live 6-DoF run (``studio.ui.live``, on its own thread) are the server's; each
browser tab gets a ``TabView`` with its own GUI, selection and camera. When the design changes — from any
tab, undo/redo, a preset, an upload, the optimiser — every tab is refreshed from the new design, and the
scene follows a moment later from its own thread (on a software renderer a scene change blocks the page
for ~150 ms, and the numbers should not wait behind it).

The live run's kernels are compiled at start, in the background (``studio.ui.warmup``), with every tab's
Simulate status saying so; until they are ready the run's settings are only recorded, and the run's
thread waits, so neither an edit nor another tab ever waits on a compile. Tabs are built concurrently
by the studio's own few builders; a tab that leaves while its view is built is let go at once, and one that
leaves while the studio writes to it stops no other tab's update and is not kept alive (``_show_in``).

This module holds the studio's life: what it is made of, its tabs coming and going, and its close. Its
other concerns are parts of the same class, each in its own module naming what it uses of the rest:
edits and their fan-out to every tab (``studio_edits``), what an uploaded hull would do to the
thrusters (``studio_uploads``), thruster drags (``studio_drags``), the scene and report threads
(``studio_redraw``) and the live run's controls and frames (``studio_sim``).
"""

from __future__ import annotations

import logging
import threading
import traceback
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import viser

from studio.geometry.surface import HullSurface
from studio.io.presets import PRESETS_DIR, USER_PRESETS_DIR
from studio.ui.added_mass_watch import AddedMassWatch
from studio.ui.drag_queue import DragQueue
from studio.ui.live import LiveRunner, LiveSimulation
from studio.ui.panels.simulate import DRIVES
from studio.ui.release_trace import install_from_env
from studio.ui.scene import SceneView
from studio.ui.session import DesignSession
from studio.ui.studio_drags import StudioDrags
from studio.ui.studio_edits import StudioEdits
from studio.ui.studio_redraw import StudioRedraw
from studio.ui.studio_sim import PLOT_SAMPLES, StudioSimulation
from studio.ui.studio_uploads import StudioUploads
from studio.ui.tab import TabView
from studio.ui.text import md_code, md_text
from studio.ui.warmup import SimulatorWarmup
from studio.vehicle.analysis import Analysis

__all__ = ["Studio"]

log = logging.getLogger(__name__)

#: How many browser tabs' views are built at once.
TAB_BUILDERS = 2


class Studio(StudioEdits, StudioUploads, StudioDrags, StudioRedraw, StudioSimulation):
    """The studio on one viser server (see module doc)."""

    def __init__(
        self,
        server: viser.ViserServer,
        session: DesignSession,
        *,
        presets_dir: Path = PRESETS_DIR,
        user_presets_dir: Path = USER_PRESETS_DIR,
        fps: float = 30.0,
        resumed_from: Path | None = None,
    ) -> None:
        self.server = server
        self.session = session
        self.presets_dir = presets_dir
        self.user_presets_dir = user_presets_dir
        self.resumed_from = resumed_from
        self._lock = threading.RLock()
        self._standoffs: dict[tuple[int, tuple[float, float, float]], tuple[HullSurface, float]] = {}
        self.tabs: dict[int, TabView] = {}
        self.scene = SceneView(server.scene)
        self.scene.on_thruster_click = self._on_thruster_click
        self.surface: HullSurface | None = None
        self._surface_key: object = None
        self.scene_options = {"envelopes": False, "opaque": False}
        self.sim_settings = {
            "speed": 1.0,
            "drive": DRIVES[0],
            "wrench": [0.0] * 6,
            "target_pos": [1.0, 0.0, 0.0],
            "target_rpy": [0.0, 0.0, 0.0],
            "current": list(session.design.water.current_ned_m_s),
            "ideal": False,
        }
        self.target = server.scene.add_transform_controls(
            "/target",
            scale=0.15,
            disable_rotations=True,
            disable_sliders=True,
            position=(1.0, 0.0, 0.0),
            visible=False,
        )
        self.target.on_update(self._on_target_drag)
        self.trail = server.scene.add_line_segments(
            "/trail", np.zeros((1, 2, 3)), (60, 60, 60), thickness=2.0, thickness_units="screen"
        )
        self.current_arrow = server.scene.add_arrows(
            "/vehicle-current",
            np.zeros((1, 2, 3)),
            (0, 150, 200),
            shaft_radius=0.004,
            head_radius=0.01,
            head_length=0.02,
        )
        #: Released drags committed but not yet settled (``_drags_settled``): (tab, what to say, changed).
        self._released: list[tuple[TabView | None, str, bool]] = []
        self.drags = DragQueue(self.preview_drag, self._commit_release, settle=self._drags_settled)
        self.live = LiveSimulation(session.analysis)
        #: Set once the simulator's kernels are compiled and the run holds the latest design and settings.
        self.sim_ready = threading.Event()
        self.runner = LiveRunner(self.live, self._on_frame, fps=fps, ready=self.sim_ready)
        self.simulator = SimulatorWarmup(
            session.analysis, on_progress=self._show_preparing, on_ready=self._simulator_ready
        )
        #: Browser tabs that left (newest last, bounded): a view finished after its tab left is dropped.
        self._departed: deque[int] = deque(maxlen=4096)
        self._builder = ThreadPoolExecutor(max_workers=TAB_BUILDERS, thread_name_prefix="studio-tab")
        self._history: deque = deque(maxlen=PLOT_SAMPLES)
        self._thrust_history: deque = deque(maxlen=PLOT_SAMPLES)
        self._frames = 0
        #: The save error every tab was last told of (None: saved).
        self._save_error_shown: str | None = None
        self._flags: dict[str, bool] = {}
        self._notified: set[tuple[str, str | None]] = set()
        self._closing = threading.Event()
        self._scene_wanted = threading.Event()
        self._scene_pending = session.analysis
        self._ensure_surface(session.analysis)
        self.frame_initial_camera(session.analysis)
        with server.atomic():
            self._redraw_scene(session.analysis)
        self._scene_thread = threading.Thread(target=self._scene_loop, name="studio-scene", daemon=True)
        self._scene_thread.start()
        self._report_wanted = threading.Event()
        #: The analysis every tab's report showed last (tabs are built showing the current one).
        self._reported: Analysis | None = session.analysis
        self._report_thread = threading.Thread(target=self._report_loop, name="studio-report", daemon=True)
        self._report_thread.start()
        self.added_mass = AddedMassWatch(self._show_added_mass, lambda label: session.reanalyse(label=label))
        self.added_mass.check(session.analysis)
        session.subscribe(lambda _s, label: self._on_change(label))
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)
        #: With ``AUV_STUDIO_RELEASE_TRACE`` set: when each gizmo release arrived (for benchmarks/stress.py).
        self.release_trace = install_from_env(server)
        self.runner.start()
        self.simulator.start()

    # ------------------------------------------------------------------ tabs

    def _connect(self, client: viser.ClientHandle) -> None:
        # Views are built by the studio's own few builders, not on viser's thread pool: a burst of tabs
        # then neither fills the pool that runs every tab's clicks nor shares the CPU among dozens of
        # half-built views; a tab that left before its turn costs nothing, and at most ``TAB_BUILDERS``
        # views of departed tabs are ever finished in vain.
        future = self._builder.submit(self._build, client)
        future.add_done_callback(_log_failure)

    def _left(self, client: viser.ClientHandle) -> bool:
        """Whether the browser tab ``client`` has gone (its socket may close before viser says so)."""
        if client.client_id in self._departed or client.client_id not in self.server.get_clients():
            return True
        state = getattr(client._websock_connection, "_state", None)
        return bool(getattr(getattr(state, "message_buffer", None), "done", False))

    def _build(self, client: viser.ClientHandle) -> None:
        with self._lock:
            if client.client_id in self.tabs or self._left(client):
                return  # built already, or gone before its turn came: a burst costs nothing for those
        try:
            tab = TabView(self, client)  # outside the studio's lock: it reads the design, writes its own GUI
        except Exception as err:
            # The half-built view is nobody's to close: the traceback (kept by whoever logs it) must not
            # keep it alive through its frames' locals.
            traceback.clear_frames(err.__traceback__)
            if self._left(client):
                # The tab closed while its view was being built: nothing to show it any more.
                log.info("browser tab %s left while its view was built", client.client_id)
                return
            raise
        with self._lock:
            gone = self._left(client) or client.client_id in self.tabs
            if not gone:
                self.tabs[client.client_id] = tab
        if gone:
            # The tab left (or another build won) while this view was built: release it now, or it would
            # be refreshed on every edit for as long as the studio runs.
            tab.close()
            return
        self._report_wanted.set()  # a change may have landed while the view was built: its report follows
        self._show_in(tab, "the new tab's greeting", self._greet)

    def _greet(self, tab: TabView) -> None:
        """Show a newly built tab what changed while it was built, and what the studio resumed."""
        tab.hull.show_added_mass(self.added_mass.status)
        if not self.sim_ready.is_set():
            tab.simulate.status.content = self.simulator.progress
        if self.session.save_error is not None:
            tab.say(self._save_note())
        if self.resumed_from is not None:
            tab.say(
                f"Resumed your working design **{md_text(self.session.design.name)}** from {md_code(self.resumed_from)} "
                "(the undo history starts now). Files → Open the default vehicle to start afresh."
            )
            tab.client.add_notification(
                "Resumed your working design",
                f"{self.session.design.name}, from {self.resumed_from}",
                color="blue",
                auto_close_seconds=8.0,
            )

    def _show_in(self, tab: TabView, what: str, show: Callable[[TabView], object]) -> bool:
        """Call ``show(tab)`` to show ``what`` in one browser tab, unless it has left; True if it was shown.

        A tab may leave at any moment, its socket closing before viser says so; a write to it then raises
        (viser's closed-connection warning, an error under the test suite's warnings-as-errors). That tab is
        let go quietly. Any other failure is logged as text, and the other tabs are still shown: a logged
        traceback keeps its frames' locals, and the frame of a fan-out to every tab holds every tab's view —
        a departed tab's view, with the list of them all, lived as long as the log record (the report
        thread's write to a tab that had just left: "3 views for 2 open tabs" after a burst of reloads)."""
        client_id = tab.client.client_id
        if self.tabs.get(client_id) is not tab:
            return False  # it left since the caller listed the tabs
        try:
            show(tab)
        except Exception as err:  # noqa: BLE001 - one tab's failure must not stop the others' (logged)
            if not (self._left(tab.client) or self.tabs.get(client_id) is not tab):
                text = "".join(traceback.format_exception(err))
                log.error("refreshing tab %s (%s) failed:\n%s", client_id, what, text)
            return False
        return True

    def _each_tab(self, what: str, show: Callable[[TabView], object]) -> None:
        """Call ``show(tab)`` to show ``what`` in every open browser tab (``_show_in``)."""
        for tab in list(self.tabs.values()):
            self._show_in(tab, what, show)

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            self._departed.append(client.client_id)
            tab = self.tabs.pop(client.client_id, None)
        if tab is not None:
            tab.close()

    @property
    def url(self) -> str:
        """The address of the studio's page (http://host:port)."""
        return f"http://{self.server.get_host()}:{self.server.get_port()}"

    def tab(self, client_id: int) -> TabView:
        """The view of the browser tab ``client_id``."""
        return self.tabs[client_id]

    def _on_thruster_click(self, client: viser.ClientHandle, name: str) -> None:
        tab = self.tabs.get(client.client_id)
        if tab is not None:
            tab.select(name)

    def close(self) -> None:
        """Stop the simulation, its warm-up, the drag worker, the scene thread and every tab's optimiser."""
        self.simulator.close()
        self._builder.shutdown(wait=False, cancel_futures=True)
        for tab in list(self.tabs.values()):
            tab.close()
        self.drags.close()
        self.added_mass.close()
        self._closing.set()
        self._scene_wanted.set()
        self._report_wanted.set()
        self._scene_thread.join(timeout=5.0)
        self._report_thread.join(timeout=5.0)
        self.runner.stop()
        if self.release_trace is not None:
            self.release_trace.close()


def _log_failure(future: Future) -> None:
    """Log a view build that failed (a thread pool would otherwise keep the exception to itself)."""
    if not future.cancelled() and future.exception() is not None:
        log.error("building a browser tab's view failed", exc_info=future.exception())

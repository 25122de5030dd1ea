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
thread waits, so neither an edit nor another tab ever waits on a compile. Tabs are built concurrently,
each on its own thread of viser's pool; a tab that leaves while its view is built is let go at once.
"""

from __future__ import annotations

import logging
import math
import re
import threading
import time
import traceback
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import viser
from viser._messages import LiteralColor

from studio.errors import DesignError, vector_text
from studio.geometry.mesh_io import mesh_from_bytes
from studio.geometry.surface import HullSurface, slide
from studio.io.presets import PRESETS_DIR, USER_PRESETS_DIR
from studio.physics.allocation import DOF_NAMES
from studio.sim.simulate import angle_of_attack, stalled
from studio.ui.added_mass_watch import AddedMassWatch
from studio.ui.drag_queue import DragQueue
from studio.ui.live import LiveFrame, LiveRunner, LiveSimulation
from studio.ui.panels.simulate import DRIVES
from studio.ui.scene import SceneView, bounding_sphere, frame_camera, vehicle_points_m
from studio.ui.session import DesignSession
from studio.ui.tab import DEFAULT_ASPECT, DEFAULT_FOV_RAD, TabView
from studio.ui.text import md_code, md_text
from studio.ui.warmup import SimulatorWarmup
from studio.vehicle import edits
from studio.vehicle.analysis import Analysis, analyze
from studio.vehicle.checks import stranded
from studio.vehicle.design import Design

__all__ = ["Studio"]

log = logging.getLogger(__name__)

#: How long the scene redraw waits behind the text it goes with (s).
SCENE_DEFER_S = 0.03
#: The Analysis report is computed once the design has been quiet this long (s) …
REPORT_QUIET_S = 0.5
#: … or this long after the first change it waits on, whichever comes first (s).
REPORT_LATEST_S = 2.0
#: Samples kept for the plots, and how many animation frames between plot refreshes.
PLOT_SAMPLES = 600
PLOT_EVERY_FRAMES = 10
#: The water-current arrow is redrawn at the vehicle every this many frames.
FOLLOW_EVERY_FRAMES = 3
#: The standard step per DoF for one-click manoeuvres: 1 m, 20°, 20°, 45° (as studio.sim.manoeuvres).
STEP_SIZES = (1.0, 1.0, 1.0, math.radians(20.0), math.radians(20.0), math.radians(45.0))

#: How many browser tabs' views are built at once.
TAB_BUILDERS = 2

_THRUSTER_FIELD = re.compile(r"thrusters\[(\d+)\]")


#: The notification colour of a finding's severity.
SEVERITY_COLOUR: dict[str, LiteralColor] = {"error": "red", "warning": "orange", "info": "blue"}


class Studio:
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
            client.add_notification(
                "Resumed your working design",
                f"{self.session.design.name}, from {self.resumed_from}",
                color="blue",
                auto_close_seconds=8.0,
            )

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

    # ------------------------------------------------------------------ edits

    def describe(self, err: Exception) -> str:
        """Say what was wrong in words: a thruster by its name, not ``thrusters[2]``."""
        text = str(err)
        names = self.session.design.thruster_names

        def named(match: re.Match) -> str:
            i = int(match.group(1))
            return f"thruster {names[i]!r}" if i < len(names) else match.group(0)

        return _THRUSTER_FIELD.sub(named, text)

    def edit(self, fn, label: str, *, deliver: bool = True) -> tuple[bool, str, str]:
        """Apply ``fn(design)`` as one undoable step; return (done, what to tell the tab as Markdown, the
        same in plain words — the refusal itself, for a note that shows it whole). ``deliver`` False: the
        tabs are refreshed at the session's next delivery (``DesignSession.edit``)."""
        try:
            self.session.edit(fn, label=label, deliver=deliver)
        except DesignError as err:
            described = self.describe(err)
            return False, f"**Not applied:** {md_text(described)}", described
        return True, md_text(label), label

    def history_note(self) -> str:
        """Say where the undo history starts when it is empty after a restart."""
        if self.resumed_from is not None:
            return (
                " (the history starts at this start of the studio; earlier edits are in the saved file only)"
            )
        return ""

    def opened(self) -> None:
        """A design was opened: the run starts again at its pose."""
        self.sim_reset()

    def preset_saved(self, _path: Path) -> None:
        """A preset was saved: every tab's Files list shows it at once."""
        for tab in list(self.tabs.values()):
            tab.files.refresh_presets()

    def _uploaded_surface(self, content: bytes, file_name: str) -> HullSurface | None:
        """The surface an uploaded hull mesh would have, placed at the design's hull centre (None when the
        mesh is unusable or the present hull is not known yet)."""
        try:
            mesh = mesh_from_bytes(
                content, file_type=Path(file_name).suffix, scale_m_per_unit=1.0, field="hull.file"
            )
        except DesignError:
            return None
        mesh.apply_translation(np.asarray(self.session.design.hull.centre_m, dtype=float))
        return HullSurface(mesh) if self.surface is not None else None

    def reseat_offer(
        self, content: bytes, file_name: str
    ) -> tuple[tuple[tuple[str, float], ...], Design] | None:
        """For an uploaded hull that would swallow or strand thrusters: which would move, and the design with
        them re-seated on it (None when the mesh itself is unusable)."""
        new_surface = self._uploaded_surface(content, file_name)
        if new_surface is None or self.surface is None:
            return None
        new, moved = edits.reseat_thrusters(self.session.design, self.surface, new_surface)
        return (moved, new) if moved else None

    def stranded_by(self, content: bytes, file_name: str) -> tuple[tuple[str, float], ...]:
        """The thrusters (name, stand-off m) an uploaded hull would leave hanging off it
        (``studio.vehicle.checks.stranded``); empty when none would, or the mesh is unusable."""
        new_surface = self._uploaded_surface(content, file_name)
        if new_surface is None or self.surface is None:
            return ()
        design = self.session.design
        points = [t.position_m for t in design.thrusters]
        old = np.array([self.surface.offset_of(p) for p in points])
        return stranded(design, old, np.array([new_surface.offset_of(p) for p in points]))

    # ------------------------------------------------------------------ dragging

    def _standoff(self, surface: HullSurface, position_m: tuple[float, float, float]) -> float:
        """The stand-off of a committed thruster position from ``surface``, measured once per (surface,
        position): every event of a drag slides from the same committed pose, and measuring it again each
        time was half of a preview's slide (the same call, so the same number)."""
        key = (id(surface), position_m)
        hit = self._standoffs.get(key)
        if hit is None or hit[0] is not surface:
            hit = (surface, surface.offset_of(np.array(position_m)))
            if len(self._standoffs) >= 64:
                self._standoffs.clear()
            self._standoffs[key] = hit
        return hit[1]

    def _slid(self, design: Design, surface: HullSurface, name: str, point_m: np.ndarray, owner):
        """Where thruster ``name`` goes when dragged toward ``point_m``, as the dragging tab's direction mode
        and mirror setting say: (position, direction, mirror)."""
        t = design.thrusters[design.thruster_names.index(name)]
        mode = owner.thrusters.mode.value if owner is not None else "free"
        mirror = bool(owner.thrusters.mirror.value) if owner is not None else False
        position, direction = slide(
            surface,
            np.array(t.position_m),
            np.array(t.direction),
            np.asarray(point_m, float),
            mode=mode,
            offset_m=self._standoff(surface, t.position_m),
        )
        return position, direction, mirror

    def preview_drag(
        self, name: str, point_m: np.ndarray, seq: int | None = None, owner=None
    ) -> Analysis | None:
        """While a gizmo is dragged: slide the thruster toward ``point_m`` and show that layout's verdict in
        the dragging tab — without an undo step (the release commits it). A preview that a release or
        another edit overtook while it was computed is not shown."""
        revision = self.session.revision
        design = self.session.design
        surface = self.surface
        if name not in design.thruster_names or surface is None:
            return None
        position, direction, mirror = self._slid(design, surface, name, point_m, owner)
        try:
            preview, _ = edits.move_thruster(design, name, position, direction, mirror=mirror)
            a = analyze(preview)
        except DesignError:
            return None
        with self._lock:
            if self.drags.is_stale(seq) or self.session.revision != revision:
                return None
            if owner is not None:
                owner.show_preview(a, name)
            self.scene.preview_layout(a)
        return a

    def drag_release(self, name: str, point_m: np.ndarray, owner=None) -> bool:
        """Commit the drag of ``name`` ending at ``point_m``: one undo step, labelled with the names moved;
        every tab shows it and the dragging tab says what moved."""
        ok = self._commit_release(name, point_m, owner)
        self._drags_settled()
        return ok

    def _commit_release(self, name: str, point_m: np.ndarray, owner=None) -> bool:
        """The drag worker's half of ``drag_release``: commit the drag, and leave refreshing the tabs to
        ``_drags_settled``, which the worker calls once no other release is queued — so a burst of releases
        from several tabs costs one refresh, not one each with every release waiting behind the others'."""
        design = self.session.design
        surface = self.surface
        if name not in design.thruster_names or surface is None:
            self._released.append(
                (owner, f"**Not applied:** {md_text(name)} was deleted while it was dragged", False)
            )
            return False
        position, direction, mirror = self._slid(design, surface, name, point_m, owner)
        moved: list[tuple[str, ...]] = []
        changed: list[bool] = []

        def change(current: Design) -> Design:
            new, names = edits.move_thruster(current, name, position, direction, mirror=mirror)
            moved[:] = [names]
            changed[:] = [new != current]
            return new

        label = f"drag {name}"
        ok, message, _ = self.edit(change, label, deliver=False)
        said = md_text(f"dragged {' and '.join(moved[0])}") if ok and moved else message
        self._released.append((owner, said, ok and bool(changed) and changed[0]))
        return ok

    def _drags_settled(self) -> None:
        """After a burst of releases: refresh every tab once (the session delivers the committed drags), then
        answer each dragging tab. A release that changed nothing (refused, or slid back where it was) still
        puts that tab's gizmo, marker, numbers, verdict and the scene back on the design — the page left
        them where the pointer let go, on the preview's layout."""
        self.session.deliver()
        released, self._released = self._released, []
        unchanged = False
        for owner, said, changed in released:
            if owner is None:
                continue
            if not changed and owner.client.client_id in self.tabs:
                owner.refresh(self.session.analysis, "", report=False)
                unchanged = True
            owner.say(said)
        if unchanged:
            self._scene_pending = self.session.analysis
            self._scene_wanted.set()

    # ------------------------------------------------------------------ redraw

    def _on_change(self, label: str) -> None:
        a = self.session.analysis
        new_hull = (a.design.hull, a.design.water.density_kg_m3) != self._surface_key
        self._ensure_surface(a)
        for tab in list(self.tabs.values()):
            try:
                tab.refresh(a, label, report=False)  # the report follows from its own thread
            except Exception:
                log.exception("refreshing tab %s failed", tab.client.client_id)
        self._report_wanted.set()
        with self._lock:
            if self.sim_ready.is_set():  # until then the warm-up installs the latest design itself
                self.live.set_design(a)
        self._scene_pending = a
        self._scene_wanted.set()
        self.added_mass.check(a)
        for tab in list(self.tabs.values()):
            tab.hull.show_added_mass(self.added_mass.status)
        if new_hull:
            # A new hull (an upload, a preset, an undo) may be of another size: frame it, every tab keeping
            # its direction of view.
            self.frame_initial_camera(a)
            for tab in list(self.tabs.values()):
                tab.view("Fit view")
        self._show_save_error()

    def _save_note(self) -> str:
        """What every tab says while the design cannot be saved."""
        return (
            f"**Not saved:** {md_text(self.session.save_error)}. Your design is kept in memory (do not close the "
            "studio); it is saved at the next change once the folder can be written; Files → Download keeps a copy."
        )

    def _show_save_error(self) -> None:
        """Tell every tab when saves start failing, and when they work again."""
        error = self.session.save_error
        if error == self._save_error_shown:
            return
        self._save_error_shown = error
        for tab in list(self.tabs.values()):
            if error is not None:
                tab.say(self._save_note())
                tab.notify("save", "Not saved", f"{error}; the design is kept in memory", "red")
            else:
                tab.notify(
                    "save", "Saved again", f"the design is saved to {self.session.working_file}", "green"
                )

    def _show_added_mass(self, text: str) -> None:
        """The boundary-element solve's progress, in every tab's Hull panel and status line."""
        for tab in list(self.tabs.values()):
            tab.hull.show_added_mass(text)
            tab.say(text)

    def _ensure_surface(self, a: Analysis) -> None:
        key = (a.design.hull, a.design.water.density_kg_m3)
        if key != self._surface_key:
            self.surface = HullSurface(a.hull.mesh)
            self._surface_key = key

    def set_scene_options(self, **options: bool) -> None:
        """Show or hide the envelopes, or make the hull opaque, for everyone; every tab's boxes follow."""
        framing = options.get("envelopes", self.scene_options["envelopes"]) != self.scene_options["envelopes"]
        self.scene_options.update(options)
        for tab in list(self.tabs.values()):
            tab.hull.show_scene_options(self.scene_options)
            if framing:  # the envelopes come or go: frame what is drawn
                tab.view("Fit view")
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
        """Show ``a``'s report in every tab (its own frame: a departed tab is not kept alive by the loop)."""
        a.performance  # noqa: B018 - computed once here (the analysis caches it), off every lock
        for tab in list(self.tabs.values()):
            if a is not self.session.analysis:
                return  # a newer change has set _report_wanted: that one is shown next
            tab.analysis_panel.show(a)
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
        if "current" in changes:
            self._scene_wanted.set()
        for tab in list(self.tabs.values()):
            tab.simulate.show_settings(self.sim_settings)

    def _drive(self) -> None:
        s = self.sim_settings
        pose = s["drive"] == "pose target"
        self.target.visible = pose
        if pose:
            if not np.allclose(self.target.position, s["target_pos"]):
                self.target.position = np.array(s["target_pos"], dtype=float)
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
            text = self.simulator.progress + " The run starts as soon as it is ready."
            for tab in list(self.tabs.values()):
                tab.simulate.status.content = text

    def _show_preparing(self, text: str) -> None:
        """The warm-up's progress, in every tab's Simulate status (from the warm-up thread)."""
        if self.sim_ready.is_set():
            return
        if self.runner.playing.is_set():
            text += " The run starts as soon as it is ready."
        for tab in list(self.tabs.values()):
            tab.simulate.status.content = text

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
            for tab in list(self.tabs.values()):
                tab.simulate.status.content = "the simulator is ready: press Play"

    def sim_pause(self) -> None:
        self.runner.pause()
        for tab in self.tabs.values():
            tab.simulate.status.content = "paused"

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
        for tab in list(self.tabs.values()):
            tab.simulate.show_history(np.zeros((0, 7)), np.zeros((0, len(names))), names)
            tab.simulate.findings.content = ""
            tab.simulate.status.content = "reset to the design pose" + (
                " (running)" if self.runner.playing.is_set() else ""
            )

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
        for tab in list(self.tabs.values()):
            tab.notify(kind, title, body, color)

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
            trail = np.array(self.live.trail)
            if len(trail) >= 2:
                self.trail.points = np.stack([trail[:-1], trail[1:]], axis=1)
            if self._frames % FOLLOW_EVERY_FRAMES == 0:
                self._draw_current()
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
        plot = self._frames % PLOT_EVERY_FRAMES == 0 and len(self._history) >= 2
        if plot:
            history = np.array(self._history)
            thrust = np.array([f for f in self._thrust_history if len(f) == len(a.design.thrusters)])
        for tab in list(self.tabs.values()):
            tab.simulate.status.content = status
            if plot and len(thrust) == len(history):
                tab.simulate.show_history(history, thrust, a.design.thruster_names)
            # Every frame, as the vehicle moves (every third lagged 15 cm behind a 15 N surge, far enough
            # to carry a framed vehicle off the canvas's edge); a camera that moved less than 1 cm is not sent.
            tab.follow()

    def _report_findings(self, frame: LiveFrame) -> None:
        """Show what the run found (a departure and its cause, open-loop instability) in every tab's Simulate
        panel, and notify each new one once (one note per kind, the latest replacing the one before)."""
        findings = frame.findings
        if not findings:
            return
        from studio.ui.panels.analysis import findings_html

        html_text = findings_html(findings)
        for tab in list(self.tabs.values()):
            if tab.simulate.findings.content != html_text:
                tab.simulate.findings.content = html_text
        for f in findings:
            key = (f.code, f.subject)
            if key in self._notified:
                continue
            self._notified.add(key)
            self._notify(f.code, f.code.replace("-", " ").capitalize(), f.text, SEVERITY_COLOUR[f.severity])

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


def _log_failure(future: Future) -> None:
    """Log a view build that failed (a thread pool would otherwise keep the exception to itself)."""
    if not future.cancelled() and future.exception() is not None:
        log.error("building a browser tab's view failed", exc_info=future.exception())

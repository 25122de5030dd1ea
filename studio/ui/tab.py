"""One browser tab of the studio: its own GUI, its own selection, its own camera — on the shared design.

Every tab builds its panels in ``client.gui`` and owns the one fact no other tab shares: which thruster it
has selected (``TabView.selected``, changed only by :meth:`TabView.select`). Its gizmo, highlight and
label for that thruster live in ``client.scene``. Whenever the design changes — an edit here or in
another tab, undo/redo, a preset, an upload, the optimiser — the studio calls :meth:`TabView.refresh`,
which shows the current design's values in every field; nothing a tab shows is left from before.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import threading

import numpy as np
import viser
from viser._messages import LiteralColor

from studio.errors import quantity_text
from studio.ui import tab_thruster_edits as thruster_edits
from studio.ui.component_scene import ComponentsView
from studio.ui.drag_queue import GizmoHold, submit_gizmo_drags
from studio.ui.drag_said import fresh_answer
from studio.ui.file_actions import FileActions
from studio.ui.first_window import send_alone
from studio.ui.host import StudioHost
from studio.ui.hull_handles import HullHandlesView
from studio.ui.panels.analysis import AnalysisPanel
from studio.ui.panels.compare import build_compare_panel
from studio.ui.panels.files import FilesPanel
from studio.ui.panels.hull import HullPanel
from studio.ui.panels.optimise import OptimizePanel, build_optimize_panel
from studio.ui.panels.power import PowerPanel
from studio.ui.panels.simulate import SimulatePanel
from studio.ui.panels.thrusters import ThrustersPanel
from studio.ui.panels.verdict import VerdictPanel
from studio.ui.tab_camera import DEFAULT_ASPECT, DEFAULT_FOV_RAD, TabCamera
from studio.ui.text import md_text
from studio.ui.widgets import when_ready
from studio.vehicle.analysis import Analysis
from studio.vehicle.design import Design, Hull
from studio.vehicle.hull_edits import Resized, replace_hull

__all__ = ["DEFAULT_ASPECT", "DEFAULT_FOV_RAD", "TabView"]

log = logging.getLogger(__name__)


def _serialised(method):
    """Run ``method`` holding the tab's lock: a pick (viser's thread pool), a refresh (the thread that
    committed a change), an undo here and a drag preview (the drag worker) each write the selection's
    dropdown and gizmo, and interleaved they left the gizmo on the thruster picked before (soak: a tab
    waited 30 s) or wrote to the one another had just removed."""

    @functools.wraps(method)
    def locked(self, *args, **kwargs):
        with self._lock:
            return method(self, *args, **kwargs)

    return locked


SELECTED_RGB = (30, 120, 255)
#: Where the selection's name sits, from its highlight (m, body frame: −z is up).
LABEL_ABOVE_M = (0.0, 0.0, -0.06)
#: How long a click on the verdict strip waits for its tab's view to be built (s): a longer build failed.
BUILD_WAIT_S = 300.0


class TabView:
    """The studio in one browser tab (see module doc)."""

    def __init__(self, studio: StudioHost, client: viser.ClientHandle) -> None:
        self._lock = threading.RLock()  # see _serialised
        self.studio = studio
        self.client = client
        self.selected: str | None = studio.session.design.thruster_names[0]
        #: The design this tab last showed: a thruster renamed since (here or in another tab) is followed.
        self._shown_design: Design | None = None
        self._notes: dict[str, viser.NotificationHandle] = {}
        self._built = False  # the browser may send a pick before every panel exists
        self._ready = threading.Event()  # every panel exists: the verdict strip's clicks wait for it
        self.gizmo: viser.TransformControlsHandle | None = None
        #: Whether this tab's browser holds ``gizmo`` now, and where (``submit_gizmo_drags``).
        self._gizmo_hold: GizmoHold | None = None
        #: The last preview shown while the gizmo is held: (the session revision it was computed on, it).
        self._held_preview: tuple[int, Analysis] | None = None
        gui = client.gui
        main = gui.main_panel
        main.dock_right()
        main.set_width(440)
        self.verdict_window = gui.add_panel()
        with self.verdict_window.add_tab("Verdict"):
            self.verdict = VerdictPanel(gui, self.analysis)
        # Wired now: the page shows the strip at once, and a click before its callback existed was lost
        # (the panels below take seconds when the first report waits for its performance: CI's lost Undo).
        edit_actions = {"Undo": self.undo, "Redo": self.redo, "Deselect": lambda: self.select(None)}
        after = functools.partial(when_ready, self._ready, wait_s=BUILD_WAIT_S)
        self.verdict.edit.on_click(after(lambda which: edit_actions.get(which, lambda: self.view(which))()))
        self.verdict.views.on_click(after(self.view))
        self.verdict.collapse.on_click(after(lambda _v: self.collapse_verdict(not self.verdict.collapsed)))
        # Floating over a corner of the scene (the vehicle is framed in the middle): in view on every tab
        # and while dragging, and sized to its lines (a docked panel takes half the column). It starts at
        # the bottom left and moves to another corner when the selected thruster would be under it.
        self.camera = TabCamera(
            studio,
            client,
            self.verdict_window,
            selected_point=self._selected_point,
            following=lambda: bool(self.simulate.follow.value),
        )
        self.file_ops = FileActions(studio, client, self.say)
        # The verdict goes out on its own window, GUI messages only (the page applies those at once, not
        # at its next 3-D frame), then the ~350 messages of the panels as one batch; the theme and the
        # selection's marker, which wait for a frame, come with them (benchmarks/fresh_tab.py).
        send_alone(client)
        with client.atomic():
            gui.configure_theme(control_width="large", show_share_button=False, show_logo=False)
            self.highlight = client.scene.add_icosphere(
                "/vehicle/selected",
                radius=0.03,
                color=SELECTED_RGB,
                opacity=0.35,
                cast_shadow=False,
                visible=False,
            )
            # The name rides on the highlight (a child just above it): one pose message per move of the
            # selection, not one for the marker and one for its name.
            self.label = client.scene.add_label(
                "/vehicle/selected/label", "", position=LABEL_ABOVE_M, font_screen_scale=0.8, visible=False
            )
            self._build_panels(gui)
            self.file_ops.attach(self.files)
            self._built = True
            self.camera.start()
            self.refresh(self.analysis, "", report=False)  # the report thread shows it (requested once built)
        self._ready.set()

    def _build_panels(self, gui: viser.GuiApi) -> None:
        """Build the tabs of the control panel, one panel per concern, in the order they are shown."""
        studio = self.studio
        self.tabs = gui.add_tab_group()
        with self.tabs.add_tab("Thrusters"):
            self.thrusters = ThrustersPanel(gui, self)
        with self.tabs.add_tab("Hull"):
            self.hull = HullPanel(gui, self)
            self.hull_handles = HullHandlesView(gui, self)
        with self.tabs.add_tab("Components"):
            self.components = ComponentsView(gui, self)
        with self.tabs.add_tab("Power"):
            self.power = PowerPanel(
                gui,
                lambda: studio.session.design,
                lambda fn, label: self._edit(fn, label, panel=self.power),
            )
        with self.tabs.add_tab("Analysis"):
            self.analysis_panel = AnalysisPanel(gui, self.analysis)
        self.simulate_tab = self.tabs.add_tab("Simulate")
        with self.simulate_tab:
            self.simulate = SimulatePanel(
                gui, studio, self.analysis, say=self.say, container=self.simulate_tab
            )
        with self.tabs.add_tab("Compare"):
            self.compare = build_compare_panel(
                gui,
                lambda: studio.session.design,
                presets_dir=studio.presets_dir,
                user_dir=studio.user_presets_dir,
                on_saved=studio.preset_saved,
            )
        with self.tabs.add_tab("Optimise"):
            self.optimise = OptimizePanel(
                self.client,
                studio.session,
                build_optimize_panel(gui, studio.session.design),
                scene_root="/vehicle",
            )
        with self.tabs.add_tab("Files"):
            self.files = FilesPanel(gui, self.file_ops)

    # ------------------------------------------------------------------ state

    @property
    def design(self) -> Design:
        """The shared design."""
        return self.studio.session.design

    @property
    def analysis(self) -> Analysis:
        """The shared design's analysis."""
        return self.studio.session.analysis

    def index(self) -> int:
        """The selected thruster's index in the design."""
        return self.design.thruster_names.index(self.selected)

    def standoff(self, name: str) -> float | None:
        """The stand-off of thruster ``name`` from the hull (m), or None before the hull is known."""
        surface = self.studio.surface
        if surface is None:
            return None
        t = self.design.thrusters[self.design.thruster_names.index(name)]
        return float(surface.offset_of(t.position_m))

    def say(self, text: str) -> None:
        """Show what the studio did (or refused) in this tab's status line: ``text`` is Markdown, any name
        in it escaped (``studio.ui.text.md_text``)."""
        self.verdict.status.content = text

    def answer(self, text: str) -> None:
        """Say ``text`` as the answer to this tab's own action, numbered when the status line already says
        it (``drag_said.fresh_answer``: viser sends no unchanged text, and the page could not tell)."""
        with self._lock:
            self.say(fresh_answer(text, self.verdict.status.content))

    # ------------------------------------------------------------------ selection

    @_serialised
    def select(self, name: str | None) -> None:
        """Make ``name`` this tab's selected thruster (None: none): the one place the selection changes."""
        if name is not None and name not in self.design.thruster_names:
            return
        self.selected = name
        if self._built:
            if name is not None:
                self.components.pick(None)  # one gizmo at a time: the thruster's
            self._show_selection(force=True)

    @_serialised
    def _show_selection(self, *, force: bool = False) -> None:
        """Show the selection in the scene and the Thrusters panel (``force``: over what is typed too)."""
        design = self.design
        if self.selected is None:
            self.thrusters.clear()
            self.highlight.visible = False
            self.label.visible = False
            if self.gizmo is not None:
                self.gizmo.remove()
                self.gizmo = None
            return
        t = design.thrusters[design.thruster_names.index(self.selected)]
        held = self.holding(t.name)
        if not held:  # a held drag's numbers and marker are its preview's (``refresh``)
            self.thrusters.show(t, force=force)
            self._mark(t.position_m)
        self.highlight.visible = True
        self.label.text = t.name
        self.label.visible = True
        self._place_gizmo(t)
        self.camera.keep_selection_clear()

    def holding(self, name: str) -> bool:
        """True while this tab's browser holds the gizmo of thruster ``name`` (mouse down on it)."""
        return (
            self.gizmo is not None
            and self.gizmo.name == f"/vehicle/drag/{name}"
            and self._gizmo_hold is not None
            and self._gizmo_hold.held
        )

    def held_preview(self, revision: int) -> Analysis | None:
        """The preview this tab shows of its held drag, if the gizmo is held now and the preview was
        computed on the design of ``revision`` (the current one: an older preview is gone with its design)."""
        shown = self._held_preview
        if shown is None or shown[0] != revision or self.selected is None or not self.holding(self.selected):
            return None
        return shown[1]

    def _mark(self, position_m) -> None:
        """Put the selection's highlight at ``position_m`` (its name, a child, goes with it)."""
        self.highlight.position = position_m

    def _place_gizmo(self, t) -> None:
        if self.gizmo is None or self.gizmo.name != f"/vehicle/drag/{t.name}":
            if self.gizmo is not None:
                self.gizmo.remove()
            self.gizmo = self.client.scene.add_transform_controls(
                f"/vehicle/drag/{t.name}",
                scale=0.08,
                disable_rotations=True,
                disable_sliders=True,
                depth_test=False,
                position=t.position_m,
            )
            self._gizmo_hold = submit_gizmo_drags(self.gizmo, t.name, self.studio.drags, self)
            self._held_preview = None
        elif self.holding(t.name):
            pass  # under the pointer: a refresh moving it made it jump there (``refresh``)
        elif not np.allclose(self.gizmo.position, t.position_m):
            self.gizmo.position = t.position_m

    # ------------------------------------------------------------------ refresh

    @_serialised
    def refresh(self, a: Analysis, label: str, *, report: bool = True) -> None:
        """Show analysis ``a`` of the current design in every panel of this tab (``report`` False: all but
        the Analysis tab's report, which the studio shows once it is computed)."""
        names = a.design.thruster_names
        self.selected = _followed(self.selected, self._shown_design, a.design)
        self._shown_design = a.design
        self.verdict.update(a)
        self.hull.show(a.design)
        self.hull_handles.show(a)
        self.components.show(a)
        self.power.show(a.design)
        if report:
            self.analysis_panel.show(a)
        self.simulate.show_capacity(a.max_wrench)
        self.simulate.show_thrusters(names)
        self.files.show_open(a.design.name)
        self._show_selection()
        self._preview_held()
        if label:
            self.say(md_text(_said(label)))

    def _preview_held(self) -> None:
        """While this tab's browser holds a thruster's gizmo: leave the gizmo, the marker and the numbers
        where the drag put them (``_show_selection``; sent back to the design they jumped under the
        pointer) and preview the held position again on the refreshed design — another tab's edit with
        this drag on top, as the release will commit it."""
        hold = self._gizmo_hold
        name = self.selected
        if name is None or hold is None or not self.holding(name):
            return
        point_m = hold.reported_m
        if point_m is not None:
            self.studio.drags.submit(name, point_m, release=False, owner=self)

    @_serialised
    def show_preview(self, a: Analysis, name: str, revision: int | None = None) -> None:
        """While a thruster is dragged: the verdict and the thruster's numbers of the layout under the pointer
        (``revision``: the session revision it was computed on, kept for ``held_preview``)."""
        if revision is not None and self.holding(name):
            self._held_preview = (revision, a)
        self.verdict.update(a)
        t = a.design.thrusters[a.design.thruster_names.index(name)]
        if name == self.selected:
            self.thrusters.show(t, force=True)  # a drag is newer than anything typed
        # The page applies a batch of panel-only messages at once, but one that also moves scene nodes
        # waits for the next 3-D frame (on a software renderer, a few hundred ms while dragging): send the
        # numbers on their own first, then the scene's part.
        self.client.flush()
        if name == self.selected:
            self._mark(t.position_m)

    # ------------------------------------------------------------------ camera

    def view(self, which: str) -> None:
        """Frame the vehicle from ``which`` (``TabCamera.view``)."""
        self.camera.view(which)

    def _selected_point(self) -> np.ndarray | None:
        """The selected thruster's body-frame position (m), or None when none is selected."""
        if self.selected is None or self.selected not in self.design.thruster_names:
            return None
        return np.asarray(self.design.thrusters[self.index()].position_m, dtype=float)

    def collapse_verdict(self, collapsed: bool) -> None:
        """Collapse the verdict window to one line (or expand it), sized to match."""
        self.verdict.set_collapsed(collapsed)
        self.camera.size_verdict(collapsed)

    def set_scene_options(self, **options: bool) -> None:
        """Change the scene options every tab shares (envelopes, opaque hull)."""
        self.studio.set_scene_options(**options)

    # ------------------------------------------------------------------ edits

    def _edit(self, fn, label: str, *, panel=None) -> bool:
        """Apply ``fn`` as one undoable step; a refusal is said in the status line and in full in
        ``panel``'s note (the Thrusters panel unless another is given)."""
        ok, message, plain = self.studio.edit(fn, label)
        self.say(message)
        if not ok:
            (panel or self.thrusters).say_note(plain)
        return ok

    def _show_committed(self) -> None:
        """After a commit or undo here: every box shows the design, over what was typed."""
        self.hull.show(self.design, force=True)
        self.power.show(self.design, force=True)
        self._show_selection(force=True)

    def undo(self) -> None:
        label = self.studio.session.undo_label()
        if self.studio.session.undo():
            self._show_committed()
            self.say(md_text(f"undone: {label}"))
        else:
            self.say("nothing to undo" + self.studio.history_note())

    def redo(self) -> None:
        label = self.studio.session.redo_label()
        if self.studio.session.redo():
            self._show_committed()
            self.say(md_text(f"redone: {label}"))
        else:
            self.say("nothing to redo")

    def apply_numbers(self, position, direction) -> None:
        thruster_edits.apply_numbers(self, position, direction)

    def snap_selected(self) -> None:
        thruster_edits.snap_selected(self)

    def make_twin_mirror(self) -> None:
        thruster_edits.make_twin_mirror(self)

    def rename(self, new: str) -> None:
        thruster_edits.rename(self, new)

    def add_thruster(self) -> None:
        thruster_edits.add_thruster(self)

    def duplicate(self) -> None:
        thruster_edits.duplicate(self)

    def delete(self) -> None:
        thruster_edits.delete(self)

    def apply_hull(self, fields: dict) -> None:
        shape, dims = fields["shape"], fields["dimensions"]
        done: list[Resized] = []

        def change(design: Design) -> Design:
            hull = Hull(shape=shape, centre_m=design.hull.centre_m, **dims)
            mass = dataclasses.replace(
                design.mass, mass_kg=fields["mass_kg"], centre_of_gravity_m=fields["cg_m"]
            )
            # The thrusters re-seated and the components kept inside, as the new hull requires: one step.
            new, resized = replace_hull(
                dataclasses.replace(design, mass=mass), hull, surface=self.studio.surface
            )
            done.append(resized)
            return new

        label = f"hull {shape}, mass {quantity_text(fields['mass_kg'], 'kg', 3)}"
        if self._edit(change, label, panel=self.hull):
            self.hull.show(self.design, force=True)
            if done and done[-1].said:
                self.say(md_text(f"{label} ({done[-1].said})"))

    def make_neutral(self) -> None:
        a = self.analysis
        mass = float(a.design.water.density_kg_m3 * a.displaced_volume_m3)
        if self._edit(
            lambda d: dataclasses.replace(d, mass=dataclasses.replace(d.mass, mass_kg=mass)),
            f"mass set to {quantity_text(mass, 'kg', 3)} for neutral buoyancy",
            panel=self.hull,
        ):
            self.hull.show(self.design, force=True)

    def notify(self, kind: str, title: str, body: str, color: LiteralColor) -> None:
        """Show a notification of ``kind``; a later one of the same kind updates it instead of stacking."""
        note = self._notes.pop(kind, None)
        if note is not None and not note._impl.removed:
            note.remove()  # the latest of a kind replaces the one before it: never a stack of them
        self._notes[kind] = self.client.add_notification(title, body, color=color, auto_close_seconds=8.0)

    def follow(self) -> None:
        """Keep the running vehicle in view (``TabCamera.follow``)."""
        self.camera.follow()

    def close(self) -> None:
        """Stop this tab's optimiser run and its component and hull-handle drags."""
        self.optimise.close()
        self.components.close()
        self.hull_handles.close()


def _followed(selected: str | None, before: Design | None, after: Design) -> str | None:
    """The thruster a tab that had ``selected`` in ``before`` shows in ``after``: the same one, under its new
    name if it was renamed (same place in the list, a name ``before`` did not have); none stays none; the
    first thruster if it is gone."""
    names = after.thruster_names
    if selected is None or selected in names:
        return selected
    if before is not None and selected in before.thruster_names and len(before.thrusters) == len(names):
        renamed = names[before.thruster_names.index(selected)]
        if renamed not in before.thruster_names:
            return renamed
    return names[0] if names else None


def _said(label: str) -> str:
    """What the status line says after a change labelled ``label`` (undo/redo say what they undid)."""
    for verb in ("undo ", "redo "):
        if label.startswith(verb):
            return f"{verb.strip()}ne: {label[len(verb) :]}"
    return label

"""The hull's size handles in one browser tab's scene, with the hull's volume and net buoyancy beside them.

With "size handles in the scene" ticked (Hull tab), a parametric hull carries one single-axis gizmo per
size it takes (:func:`studio.vehicle.hull_edits.hull_handles`): the length at the nose tip, the width or
diameter on the starboard side, the height under the keel, a Myring hull's nose and tail joints on top. A
drag previews the resized vehicle as a thruster drag does: the events go through a
:class:`~studio.ui.drag_queue.DragQueue` (previews coalesced, the release in order), each preview is the
edit itself (:func:`~studio.vehicle.hull_edits.resize_hull`: the hull, the thrusters re-seated, the
components kept inside) analysed without an undo step, and shows that analysis — the hull drawn where it
would be, the volume, net buoyancy, CB, trim and the verdict, the added mass its fast estimate (said so;
the boundary-element solve runs once the hull is committed). The release commits the same edit as one
undo step; a refused size says why and changes nothing. A mesh hull has no handles, and says so.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING

import numpy as np
import viser

from studio.errors import DesignError, quantity_text
from studio.ui.drag_queue import DragQueue, GizmoHold, submit_gizmo_drags
from studio.ui.drag_said import landed_text
from studio.ui.panels.components import balance_lines
from studio.ui.text import html_text
from studio.ui.widgets import set_if_changed
from studio.vehicle.analysis import Analysis, analyze
from studio.vehicle.design import Design, Hull
from studio.vehicle.hull_edits import (
    HullHandle,
    Resized,
    hull_handles,
    resize_hull,
)

if TYPE_CHECKING:
    from studio.ui.tab import TabView

__all__ = ["HANDLE_ROOT", "PREVIEW", "HullHandlesView", "gizmo_scale_m", "hull_size_html", "hull_size_m"]

log = logging.getLogger(__name__)

HANDLE_ROOT = "/vehicle/hull-handle"
#: The hull as a drag would make it, drawn over the committed one while the handle is held.
PREVIEW = "/vehicle/hull-preview"
PREVIEW_RGB = (30, 120, 255)
#: A handle's arrow is this fraction of the hull's largest extent long, and at least ``MIN_SCALE_M``.
SCALE_OF_SIZE = 0.15
MIN_SCALE_M = 0.06
ON = "size handles in the scene"
MESH_NOTE = (
    "A mesh hull has no size handles: its shape is the file's. Upload it again at another scale, or choose "
    "a shape above and Apply."
)


def gizmo_scale_m(a: Analysis) -> float:
    """The size of the handles' gizmos for the hull of ``a`` (m)."""
    return max(MIN_SCALE_M, SCALE_OF_SIZE * float(np.max(a.hull.extents_m)))


def hull_size_html(a: Analysis, *, dragging: bool = False) -> str:
    """The hull's volume, the vehicle's net buoyancy (the Components tab's row: one function) and where
    the added mass comes from, as HTML rows of class ``auv-hull-size-<what>``."""
    buoyancy = dict(balance_lines(a))["net buoyancy"]
    source = a.hull.added_mass_source
    if source.kind == "estimate":
        added = "estimate" + (
            " while dragging (the boundary-element solve follows the release)"
            if dragging and a.design.hull.shape in ("myring", "mesh")
            else ""
        )
    else:
        added = source.kind
    rows = (
        ("volume", f"{quantity_text(a.displaced_volume_m3 * 1e3, 'L', 3)} displaced"),
        ("net-buoyancy", buoyancy),
        ("added-mass", added),
    )
    body = "".join(
        f'<div class="auv-hull-size-{key}"><b>{html_text(key.replace("-", " "))}</b> {html_text(text)}</div>'
        for key, text in rows
    )
    title = "while dragging (not applied yet)" if dragging else "the hull as it is"
    return f'<div class="auv-hull-size" style="font-size:0.85em"><div style="opacity:0.7">{title}</div>{body}</div>'


class HullHandlesView:
    """The hull's size handles in one tab (see module doc): a checkbox, a note, and the gizmos."""

    def __init__(self, gui: viser.GuiApi, tab: TabView) -> None:
        self.tab = tab
        self.enabled = gui.add_checkbox(
            ON,
            False,
            hint="drag the hull's length and diameter (a Myring hull's nose and tail too) in the scene",
        )
        self.sizes = gui.add_html("", visible=False)
        #: Why a handle cannot be used, or why the last drag was refused (empty otherwise).
        self.note = gui.add_html("", visible=False)
        self.gizmos: dict[str, viser.TransformControlsHandle] = {}
        #: Whether this tab's browser holds each gizmo now, where, and the preview it was last shown.
        self._holds: dict[str, GizmoHold] = {}
        self.labels: dict[str, viser.LabelHandle] = {}
        self._handles: dict[str, HullHandle] = {}
        self._dragging: str | None = None
        self._scale = 0.0
        self._preview_mesh: viser.MeshHandle | None = None
        self.drags = DragQueue(self._preview, self._release)
        self.enabled.on_update(lambda e: self.show(tab.analysis) if e.client is not None else None)
        self.show(tab.analysis)

    # ------------------------------------------------------------------ showing

    def show(self, a: Analysis) -> None:
        """Show the handles of ``a``'s hull where they are (none when unticked or for a mesh hull)."""
        hull = a.design.hull
        on = bool(self.enabled.value)
        handles = hull_handles(hull) if on else ()
        if on and not handles:
            self._tell(MESH_NOTE)
        elif not on or self.note.content == _note_html(MESH_NOTE):
            self._tell("")
        kinds = tuple(h.kind for h in handles)
        held = self.held_kind() if kinds == tuple(self.gizmos) else None  # other kinds: a new hull's
        point_m = self._holds[held].reported_m if held is not None else None
        if held is not None and point_m is not None:
            self._show_held(held, point_m)
            return
        scale = gizmo_scale_m(a)
        resized = held is None and abs(scale - self._scale) > 1e-3 * scale  # a held gizmo is kept
        if kinds != tuple(self.gizmos) or resized:
            self._remove()
            self._scale = scale
            for h in handles:
                axes = tuple(k == h.axis for k in range(3))
                gizmo = self.tab.client.scene.add_transform_controls(
                    f"{HANDLE_ROOT}/{h.kind}",
                    scale=scale,
                    active_axes=axes,  # type: ignore[arg-type]
                    disable_rotations=True,
                    disable_sliders=True,
                    depth_test=False,
                    position=h.position_m,
                )
                self._holds[h.kind] = submit_gizmo_drags(gizmo, h.kind, self.drags, self)
                self.gizmos[h.kind] = gizmo
                self.labels[h.kind] = self.tab.client.scene.add_label(
                    f"{HANDLE_ROOT}-label/{h.kind}", h.label, font_screen_scale=0.7, position=h.position_m
                )
        self._place(handles)
        set_if_changed(self.sizes, "visible", on)
        if on:
            set_if_changed(self.sizes, "content", hull_size_html(a))

    def held_kind(self) -> str | None:
        """The handle whose gizmo this tab's browser holds now (mouse down on it), if any."""
        return next((kind for kind, hold in self._holds.items() if hold.held and kind in self.gizmos), None)

    def held_preview(self, revision: int) -> Analysis | None:
        """The preview this tab shows of its held drag, if computed on the design of ``revision``."""
        kind = self.held_kind()
        kept = self._holds[kind].kept(revision) if kind is not None else None
        return kept if isinstance(kept, Analysis) else None

    def _show_held(self, kind: str, point_m: np.ndarray) -> None:
        """A refresh while the browser holds the ``kind`` handle at ``point_m`` (another tab's commit
        refreshed every tab): the handles, their labels, the hull drawn and the sizes stay the drag's (sent
        back to the design, the held one jumped under the pointer), and the held position is previewed
        again on the refreshed design — the other tab's edit with this drag on top, as the release will
        commit it."""
        self.drags.submit(kind, point_m, release=False, owner=self)

    def _place(self, handles: tuple[HullHandle, ...]) -> None:
        """Put every handle but the one being dragged (the browser moves that one) at its place."""
        self._handles = {h.kind: h for h in handles}
        held = self.held_kind()
        for h in handles:
            if h.kind in (self._dragging, held):
                continue
            gizmo = self.gizmos.get(h.kind)
            if gizmo is not None and not np.allclose(gizmo.position, h.position_m):
                gizmo.position = h.position_m
        for kind, label in self.labels.items():
            h = self._handles.get(kind)
            if h is not None:
                label.position = h.position_m

    def _remove(self) -> None:
        for node in (*self.gizmos.values(), *self.labels.values()):
            node.remove()
        self.gizmos, self.labels, self._holds = {}, {}, {}

    def _tell(self, text: str) -> None:
        """Say plain ``text`` under the handles box (escaped here; empty: hide the note)."""
        set_if_changed(self.note, "content", _note_html(text) if text else "")
        set_if_changed(self.note, "visible", bool(text))

    def _draw_preview(self, a: Analysis) -> None:
        mesh = a.hull.mesh
        self._preview_mesh = self.tab.client.scene.add_mesh_simple(
            PREVIEW,
            np.asarray(mesh.vertices, dtype=np.float32),
            np.asarray(mesh.faces, dtype=np.uint32),
            color=PREVIEW_RGB,
            opacity=0.3,
            side="double",
            cast_shadow=False,
            receive_shadow=False,
        )

    def _clear_preview(self) -> None:
        if self._preview_mesh is not None:
            self._preview_mesh.remove()
            self._preview_mesh = None

    # ------------------------------------------------------------------ dragging

    def _resized(self, design: Design, kind: str, point_m: np.ndarray) -> tuple[Design, Resized]:
        h = self._handles.get(kind)
        if h is None:
            raise DesignError("hull.shape", f"the hull has no {kind} handle any more (it was replaced)")
        return resize_hull(design, h.kind, float(point_m[h.axis]), surface=self.tab.studio.surface)

    def _preview(self, kind: str, point_m: np.ndarray, seq: int, _owner: object) -> None:
        """Show the vehicle with the ``kind`` handle at ``point_m``, uncommitted (module doc)."""
        studio = self.tab.studio
        revision = studio.session.revision
        try:
            preview, _ = self._resized(studio.session.design, kind, point_m)
            a = analyze(preview)
        except DesignError as err:
            if not self.drags.is_stale(seq):
                self._tell(f"Not this size: {studio.describe(err)}")
            return
        with studio._lock:  # as the thruster preview: never after a commit that overtook it
            if self.drags.is_stale(seq) or studio.session.revision != revision:
                return
            self._dragging = kind
            hold = self._holds.get(kind)
            if hold is not None:
                hold.keep(revision, a)  # what a refresh mid-drag leaves (``show``)
            self._tell("")
            set_if_changed(self.sizes, "content", hull_size_html(a, dragging=True))
            self.tab.verdict.update(a)
            # The numbers first, on their own: a batch that also moves scene nodes waits for a 3-D frame.
            self.tab.client.flush()
            self._draw_preview(a)
            self._place(hull_handles(preview.hull))
            studio.scene.preview_layout(a)  # the thrusters where the re-seat puts them
            studio.scene.cg.position = tuple(a.mass.centre_of_gravity_m)
            studio.scene.cb.position = tuple(a.centre_of_buoyancy_m)

    def _release(self, kind: str, point_m: np.ndarray, _owner: object) -> None:
        """Commit the drag of the ``kind`` handle ending at ``point_m`` as one undo step."""
        studio = self.tab.studio
        done: list[tuple[Resized, Design, bool]] = []  # the last attempt's: what the session committed
        h = self._handles.get(kind)
        what = f"the hull's {h.label if h is not None else kind}"

        def change(design: Design) -> Design:
            new, resized = self._resized(design, kind, point_m)
            done.append((resized, new, new != design))
            return new

        ok, message, plain = studio.edit(change, f"drag {what}")
        self._dragging = None
        self._clear_preview()
        a = studio.session.analysis
        if ok and done and h is not None:  # (no handle: ``_resized`` refused)
            resized, landed, changed = done[-1]
            self._tell("")
            self.show(a)  # the studio's refresh came while the handle was still held: it is placed now
            size = quantity_text(hull_size_m(landed.hull, h), "m", 3)
            self.tab.answer(landed_text(what, size, changed=changed, note=resized.said if changed else ""))
            return
        # Refused: the verdict, the handles and the markers back on the design from the preview's.
        self.tab.refresh(a, "", report=False)
        with studio._lock:
            studio.scene.preview_layout(a)
            studio.scene.cg.position = tuple(a.mass.centre_of_gravity_m)
            studio.scene.cb.position = tuple(a.centre_of_buoyancy_m)
        self.tab.answer(message)
        self._tell(f"Not applied: {plain} — nothing changed.")

    def close(self) -> None:
        """Stop this tab's handle-drag worker."""
        self.drags.close()


def hull_size_m(hull: Hull, handle: HullHandle) -> float:
    """The size ``handle`` sets on ``hull``, as the designer reads it (m): a Myring hull's length handle
    stretches the mid-body, and says the overall length."""
    if hull.shape == "myring" and handle.kind == "length":
        return float(hull.myring.length_m)
    return float(getattr(hull, handle.field))


def _note_html(text: str) -> str:
    return f'<div class="auv-hull-handles-note" style="font-size:0.85em">{html_text(text)}</div>'

"""Dragging a thruster's gizmo: the preview while it moves, the commit on release, one refresh per burst.

``StudioDrags`` is a part of ``studio.ui.studio.Studio`` (a mixin: its methods are the studio's); the
drag queue (``studio.ui.drag_queue``) calls ``preview_drag``, ``_commit_release`` and ``_drags_settled``.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import viser

from studio.errors import DesignError
from studio.geometry.surface import HullSurface, slide
from studio.ui.drag_queue import DragQueue
from studio.ui.drag_said import landed_text, place_text
from studio.ui.release_trace import ReleaseTrace
from studio.ui.scene import SceneView
from studio.ui.session import DesignSession
from studio.ui.tab import TabView
from studio.ui.text import md_text
from studio.vehicle import edits
from studio.vehicle.analysis import Analysis, analyze
from studio.vehicle.design import Design

__all__ = ["StudioDrags"]


class StudioDrags:
    """Thruster drags from any tab: previewed in the dragging tab, committed as one undo step each."""

    server: viser.ViserServer
    session: DesignSession
    surface: HullSurface | None
    tabs: dict[int, TabView]
    scene: SceneView
    drags: DragQueue
    _lock: threading.RLock
    _standoffs: dict[tuple[int, tuple[float, float, float]], tuple[HullSurface, float]]
    _released: list[tuple[TabView | None, str, bool]]
    _scene_wanted: threading.Event
    _scene_pending: Analysis
    release_trace: ReleaseTrace | None

    # Methods of the other parts, named for the type checker only (at run time they are the studio's own).
    if TYPE_CHECKING:

        def edit(self, fn, label: str, *, deliver: bool = True) -> tuple[bool, str, str]: ...

        def _show_in(self, tab: TabView, what: str, show: Callable[[TabView], object]) -> bool: ...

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
                self._show_in(owner, "the drag's preview", lambda tab: tab.show_preview(a, name, revision))
            with self.server.atomic():  # the shared scene's part in one window (SceneView.preview_layout)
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
        landed: list[Design] = []  # what the session committed (the last design ``change`` made)

        def change(current: Design) -> Design:
            new, names = edits.move_thruster(current, name, position, direction, mirror=mirror)
            moved[:] = [names]
            changed[:] = [new != current]
            landed[:] = [new]
            return new

        label = f"drag {name}"
        ok, message, _ = self.edit(change, label, deliver=False)
        if ok and moved:
            now = landed[0]
            said = landed_text(
                name,
                place_text(now.thrusters[now.thruster_names.index(name)].position_m),
                changed=changed[0],
                note=" and ".join(moved[0][1:]) + " mirrored" if changed[0] and len(moved[0]) > 1 else "",
            )
        else:
            said = message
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
            if not changed and self._show_in(
                owner, "the drag put back", lambda tab: tab.refresh(self.session.analysis, "", report=False)
            ):
                unchanged = True
            # A tab that left since its release is let go; the other dragging tabs still get their answers
            # (``Studio._show_in``: before, its failed write stopped this loop and the log kept its view).
            answered = self._show_in(owner, "the drag's answer", lambda tab, said=said: tab.answer(said))
            if answered and self.release_trace is not None:  # benchmarks/stress.py: when each was answered
                self.release_trace.answered(owner.client.client_id, changed)
        if unchanged:
            self._scene_pending = self.session.analysis
            self._scene_wanted.set()

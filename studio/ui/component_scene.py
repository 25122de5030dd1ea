"""The vehicle's mass components in one browser tab's scene, and the Components tab that edits them.

Each component is drawn where it sits — a box, a cylinder along x, or a small sphere for a point — in its
kind's colour (the battery of ``electrical.battery`` as a cube of its volume), red when it pokes out of the
hull or overlaps another. A click picks it; the picked one carries a gizmo. Dragging the gizmo previews
the move live as a thruster drag does: the events go through a :class:`~studio.ui.drag_queue.DragQueue`
(previews coalesced, the release in order), each preview re-analyses the design with the component moved
(kept inside the hull unless external) and shows that analysis's balance — CG, CB, BG, trim, net
buoyancy — in the Components tab, the verdict and the shared CG/CB markers, without an undo step; the
release commits it as one. Everything else is a :mod:`studio.vehicle.component_edits` edit through the
studio's session, so undo and redo are the session's.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import trimesh
import viser

from studio.errors import DesignError
from studio.ui.drag_queue import DragQueue, GizmoHold, submit_gizmo_drags
from studio.ui.drag_said import landed_text, place_text
from studio.ui.panels.balance import BalancePanel
from studio.ui.panels.components import ComponentsPanel
from studio.ui.text import md_text
from studio.vehicle import component_edits as ce
from studio.vehicle.analysis import Analysis, analyze
from studio.vehicle.design import Design

if TYPE_CHECKING:
    from studio.ui.tab import TabView

__all__ = ["KIND_COLOURS", "ComponentScene", "ComponentsView", "component_mesh"]

log = logging.getLogger(__name__)

#: The colour each kind is drawn in, and the colour of one that pokes out or overlaps.
KIND_COLOURS: dict[str, tuple[int, int, int]] = {
    "battery": (235, 190, 30),
    "electronics": (40, 160, 80),
    "payload": (150, 80, 200),
    "foam": (235, 235, 220),
    "ballast": (90, 90, 100),
    "other": (190, 120, 70),
}
FLAGGED_RGB = (215, 30, 30)
#: A point component is drawn as a sphere this big (m).
POINT_RADIUS_M = 0.012
GIZMO = "/vehicle/component-drag"
ROOT = "/vehicle/components"


def component_mesh(info: ce.ComponentInfo) -> trimesh.Trimesh:
    """The component's shape about its own centre, body axes: a box, a cylinder along x, or a sphere."""
    if info.shape == "box" and info.size_m is not None:
        return trimesh.creation.box(extents=info.size_m)
    if info.shape == "cylinder" and info.size_m is not None:
        mesh = trimesh.creation.cylinder(radius=0.5 * info.size_m[1], height=info.size_m[0], sections=24)
        mesh.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2.0, (0.0, 1.0, 0.0)))
        return mesh
    return trimesh.creation.icosphere(subdivisions=2, radius=POINT_RADIUS_M)


class ComponentScene:
    """The components drawn in one tab's ``client.scene``, under the shared ``/vehicle`` frame."""

    def __init__(self, scene: viser.SceneApi, on_click: Callable[[str], None]) -> None:
        self.scene = scene
        self.on_click = on_click
        self._nodes: dict[str, viser.MeshHandle] = {}
        self._key: object = None
        self.label = scene.add_label(f"{ROOT}-label", "", font_screen_scale=0.8, visible=False)

    def draw(
        self, design: Design, selected: str | None, held: dict[str, tuple[float, float, float]] | None = None
    ) -> None:
        """Draw every component of ``design`` (redrawn only when a shape, kind or flag changed; moved
        otherwise) and name the selected one; those in ``held`` (a held drag's preview) where it has them."""
        held = held or {}
        infos = [
            i if i.name not in held else dataclasses.replace(i, position_m=held[i.name])
            for i in ce.components(design)
        ]
        flagged = {n for n, _ in ce.poking_out(design)} | {n for pair in ce.overlapping(design) for n in pair}
        key = tuple((i.name, i.kind, i.shape, i.size_m, i.name in flagged) for i in infos)
        if key != self._key:
            for node in self._nodes.values():
                node.remove()
            self._nodes = {}
            for k, info in enumerate(infos):
                mesh = component_mesh(info)
                node = self.scene.add_mesh_simple(
                    f"{ROOT}/{k}",
                    np.asarray(mesh.vertices, dtype=np.float32),
                    np.asarray(mesh.faces, dtype=np.uint32),
                    color=FLAGGED_RGB if info.name in flagged else KIND_COLOURS[info.kind],
                    # Opaque: drawn before the translucent hull, so seen through it.
                    position=info.position_m,
                    cast_shadow=False,
                    receive_shadow=False,
                )
                name = info.name

                @node.on_click
                def _(_event, name=name) -> None:
                    self.on_click(name)

                self._nodes[info.name] = node
            self._key = key
        else:
            self.move({i.name: i.position_m for i in infos})
        self._name(infos, selected)

    def move(self, positions: dict[str, tuple[float, float, float]]) -> None:
        """Put the named components at ``positions`` (a drag's preview: positions only)."""
        for name, p in positions.items():
            node = self._nodes.get(name)
            if node is not None:
                node.position = p
        if self.label.text in positions:
            self.label.position = tuple(np.asarray(positions[self.label.text]) + [0.0, 0.0, -0.04])

    def _name(self, shown: list[ce.ComponentInfo], selected: str | None) -> None:
        infos = {i.name: i for i in shown}
        if selected is None or selected not in infos:
            self.label.visible = False
            return
        self.label.text = selected
        self.label.position = tuple(np.asarray(infos[selected].position_m) + [0.0, 0.0, -0.04])
        self.label.visible = True


class ComponentsView:
    """The Components tab and the components in the scene of one browser tab (see module doc)."""

    def __init__(self, gui: viser.GuiApi, tab: TabView) -> None:
        self.tab = tab
        self.selected: str | None = None
        self.panel = ComponentsPanel(gui, self, tab.analysis)
        self.balance = BalancePanel(gui, lambda: tab.design, self._edit)
        self.scene = ComponentScene(tab.client.scene, self.pick)
        self.gizmo: viser.TransformControlsHandle | None = None
        self._gizmo_for: str | None = None
        #: Whether this tab's browser holds ``gizmo`` now, where, and the preview it was last shown.
        self._hold: GizmoHold | None = None
        self.drags = DragQueue(self._preview, self._release)
        self.show(tab.analysis, force=True)

    # ------------------------------------------------------------------ showing

    def show(self, a: Analysis, *, force: bool = False) -> None:
        """Show analysis ``a`` of the committed design: the balance, the list, the fields, the scene."""
        design = a.design
        names = {i.name for i in ce.components(design)}
        if self.selected is not None and self.selected not in names:
            self.selected = None  # removed (here, in another tab, or by an undo)
        if self.holding():
            self._show_held(a)
            return
        self.panel.show_balance(a)
        self.balance.show(design)
        selected = None if self.selected is None else ce.component(design, self.selected)
        self.panel.show(ce.components(design), selected, force=force)
        self.scene.draw(design, self.selected)
        self._place_gizmo(selected)

    def holding(self) -> bool:
        """True while this tab's browser holds the selected component's gizmo (mouse down on it)."""
        hold = self._hold
        return self.gizmo is not None and self._gizmo_for == self.selected and hold is not None and hold.held

    def held_preview(self, revision: int) -> Analysis | None:
        """The preview this tab shows of its held drag, if computed on the design of ``revision``."""
        kept = self._hold.kept(revision) if self._hold is not None else None
        return kept[0] if isinstance(kept, tuple) else None

    def _show_held(self, a: Analysis) -> None:
        """A refresh while the browser holds the gizmo (another tab's commit refreshed every tab): the
        gizmo, the dragged components drawn and the balance stay the drag's (sent back to the design they
        jumped under the pointer), and the held position is previewed again on the refreshed design — the
        other tab's edit with this drag on top, as the release will commit it."""
        hold = self._hold
        assert hold is not None and self.selected is not None
        self.balance.show(a.design)
        kept = hold.kept()  # the last preview, whatever design it was computed on
        self.scene.draw(a.design, self.selected, held=kept[1] if isinstance(kept, tuple) else None)
        point_m = hold.reported_m
        if point_m is not None:
            self.drags.submit(self.selected, point_m, release=False, owner=self)

    def _place_gizmo(self, info: ce.ComponentInfo | None) -> None:
        if info is None:
            if self.gizmo is not None:
                self.gizmo.remove()
                self.gizmo, self._gizmo_for = None, None
            return
        if self.gizmo is None or self._gizmo_for != info.name:
            if self.gizmo is not None:
                self.gizmo.remove()
            self.gizmo = self.tab.client.scene.add_transform_controls(
                GIZMO,
                scale=0.08,
                disable_rotations=True,
                depth_test=False,
                position=info.position_m,
            )
            self._gizmo_for = info.name
            self._hold = submit_gizmo_drags(self.gizmo, info.name, self.drags, self)
        elif not np.allclose(self.gizmo.position, info.position_m):
            self.gizmo.position = info.position_m

    # ------------------------------------------------------------------ dragging

    def _mirror(self) -> bool:
        return bool(self.panel.mirror_moves.value)

    def _preview(self, name: str, point_m: np.ndarray, seq: int, _owner: object) -> None:
        """Show the design with ``name`` dragged toward ``point_m`` (stopped at the hull), uncommitted."""
        studio = self.tab.studio
        revision = studio.session.revision
        try:
            preview, moved = ce.move_component(
                studio.session.design, name, point_m, clamp=True, mirror=self._mirror()
            )
            a = analyze(preview)
        except DesignError:
            return
        with studio._lock:  # as the thruster preview: never after a commit that overtook it
            if self.drags.is_stale(seq) or studio.session.revision != revision:
                return
            self.panel.show_balance(a)
            self.panel.show(ce.components(preview), ce.component(preview, name), force=True)
            self.tab.verdict.update(a)
            # The numbers first, on their own: a batch that also moves scene nodes waits for a 3-D frame.
            self.tab.client.flush()
            positions = {n: ce.component(preview, n).position_m for n in moved.names}
            if self._hold is not None:
                self._hold.keep(revision, (a, positions))  # what a refresh mid-drag leaves (``show``)
            self.scene.move(positions)
            studio.scene.cg.position = tuple(a.mass.centre_of_gravity_m)
            studio.scene.cb.position = tuple(a.centre_of_buoyancy_m)

    def _release(self, name: str, point_m: np.ndarray, _owner: object) -> None:
        """Commit the drag of ``name`` ending at ``point_m`` as one undo step."""
        done: list[tuple[ce.Moved, Design, bool]] = []  # the last attempt's: what the session committed

        def change(design: Design) -> Design:
            new, moved = ce.move_component(design, name, point_m, clamp=True, mirror=self._mirror())
            done.append((moved, new, new != design))
            return new

        ok, message, _ = self.tab.studio.edit(change, f"drag {name}")
        if ok and done:
            moved, landed, changed = done[-1]
            notes = [" and ".join(moved.names[1:]) + " mirrored"] if changed and len(moved.names) > 1 else []
            if changed and moved.clamped:
                notes.append("stopped at the hull: it is internal")
            where = place_text(ce.component(landed, name).position_m)
            self.tab.answer(landed_text(name, where, changed=changed, note="; ".join(notes)))
        else:
            self.tab.answer(message)
        # The gizmo goes where the component is (a drag stopped at the hull leaves the pointer beyond it).
        self.show(self.tab.analysis)
        if self.gizmo is not None and self.selected is not None:
            self.gizmo.position = ce.component(self.tab.design, self.selected).position_m

    # ------------------------------------------------------------------ actions (ComponentActions)

    def pick(self, name: str | None) -> None:
        """Make ``name`` this tab's selected component (None: none); a thruster's gizmo gives way."""
        if name is not None and name not in {i.name for i in ce.components(self.tab.design)}:
            return
        self.selected = name
        if name is not None and self.tab.selected is not None:
            self.tab.select(None)  # one gizmo at a time: the component's
        self.show(self.tab.analysis, force=True)

    def _edit(
        self, fn: Callable[[Design], Design], label: str, said: Callable[[], str] | None = None
    ) -> bool:
        ok, message, plain = self.tab.studio.edit(fn, label)
        self.tab.say(md_text(said()) if ok and said is not None else message)
        if ok:
            self.show(self.tab.analysis, force=True)
        else:
            self.panel.say_note(plain)
        return ok

    def apply(self, name: str, fields: dict) -> None:
        info = ce.component(self.tab.design, name)
        position = fields.pop("position_m")
        current = {
            "kind": info.kind,
            "mass_kg": info.mass_kg,
            "shape": info.shape,
            "size_m": info.size_m,
            "mount": info.mount,
        }
        changed = {k: v for k, v in fields.items() if current.get(k) != v}
        moves = tuple(position) != tuple(info.position_m)

        def change(design: Design) -> Design:
            if moves:
                design, _ = ce.move_component(design, name, position, mirror=self._mirror())
            return ce.set_component(design, name, **changed) if changed else design

        self._edit(change, f"set {name} by numbers")

    def rename(self, name: str, new: str) -> None:
        if self._edit(lambda d: ce.rename_component(d, name, new), f"rename {name} → {new.strip()}"):
            self.pick(new.strip())

    def add(self, kind: str) -> None:
        made: list[str] = []

        def change(design: Design) -> Design:
            new, n = ce.add_component(design, kind=kind)
            made.append(n)
            return new

        if self._edit(change, f"add a {kind} component", lambda: f"added {made[-1]} at the hull's centre"):
            self.pick(made[-1])

    def remove(self, name: str) -> None:
        self._edit(lambda d: ce.remove_component(d, name), f"remove {name}")

    def mirror(self, name: str) -> None:
        made: list[str] = []

        def change(design: Design) -> Design:
            new, twin = ce.mirror_component(design, name)
            made.append(twin)
            return new

        if self._edit(change, f"mirror {name}", lambda: f"added {made[-1]}, {name}'s mirror image"):
            self.pick(made[-1])

    def close(self) -> None:
        """Stop this tab's drag worker."""
        self.drags.close()

"""The Thrusters tab: pick a thruster (in this browser tab only), type its position and direction, rename,
add, duplicate, delete; mirror mode; and the offers to snap a thruster that is off the hull back onto it
and to make a twin that is not a mirror image into one."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import viser

from studio.errors import quantity_text
from studio.ui.text import md_text
from studio.ui.widgets import VectorBox, read_boxes, say_note, set_if_changed
from studio.vehicle.design import Design, Thruster
from studio.vehicle.edits import OFF_HULL_M, mirror_check

__all__ = ["DIRECTION_MODES", "ThrustersHost", "ThrustersPanel"]

DIRECTION_MODES = ("free", "normal", "tangent", "fixed-x", "fixed-y", "fixed-z")
#: The thruster list's entry while no thruster is selected (after Esc or Deselect).
NONE = "(none selected)"
NO_SELECTION = "no thruster is selected (Esc): pick one in the list above or click one in the scene"


class ThrustersHost(Protocol):
    """What the Thrusters panel needs of its browser tab: the design, the tab's selection, and the edits
    its buttons ask for (each one undoable step, its outcome said by the tab)."""

    @property
    def design(self) -> Design: ...
    @property
    def selected(self) -> str | None: ...
    def select(self, name: str | None) -> None: ...
    def index(self) -> int: ...
    def standoff(self, name: str) -> float | None: ...
    def apply_numbers(self, position: Sequence[float], direction: Sequence[float]) -> None: ...
    def snap_selected(self) -> None: ...
    def make_twin_mirror(self) -> None: ...
    def rename(self, new: str) -> None: ...
    def add_thruster(self) -> None: ...
    def duplicate(self) -> None: ...
    def delete(self) -> None: ...


class ThrustersPanel:
    """Handles of the Thrusters tab in one browser tab."""

    def __init__(self, gui: viser.GuiApi, tab: ThrustersHost) -> None:
        self.tab = tab
        names = tab.design.thruster_names
        self.pick = gui.add_dropdown(
            "thruster",
            names,
            initial_value=tab.selected or names[0],
            hint="the thruster this tab edits; click one in the scene to pick it",
        )
        self._pick_written = self.pick.value
        # Text boxes in a form: what is typed stays as typed; Apply (or Enter in a box) commits them.
        self.form = gui.add_form(None)
        with self.form:
            self.position = VectorBox(
                gui,
                "position",
                (0.0, 0.0, 0.0),
                unit="m",
                decimals=4,
                hint="mount point in the body frame (x forward, y starboard, z down), metres",
                on_typed=self._typed,
            )
            self.direction = VectorBox(
                gui,
                "direction",
                (1.0, 0.0, 0.0),
                unit="",
                decimals=4,
                hint="the way it pushes the vehicle at positive thrust (unit vector, body frame)",
                on_typed=self._typed,
            )
        self.apply = gui.add_button(
            "Apply position and direction", hint="move the thruster to the numbers above (Enter in a box)"
        )
        #: Why the last Apply, Rename, Duplicate … was refused, or where a duplicate went (wraps in full).
        self.note = gui.add_html("", visible=False)
        self.off_hull = gui.add_markdown("", visible=False)
        self.snap = gui.add_button(
            "Snap onto the hull",
            visible=False,
            hint="put it on the hull under where it is, 30 mm off the surface",
        )
        self.mode = gui.add_dropdown(
            "direction while dragging",
            DIRECTION_MODES,
            initial_value="free",
            hint="free: kept; normal/tangent: follows the hull surface; fixed-x/y/z: a body axis",
        )
        self.mirror = gui.add_checkbox(
            "mirror port/starboard", False, hint="moves also move the thruster's mirror image across y = 0"
        )
        self.mirror_note = gui.add_markdown("", visible=False)
        self.make_mirror = gui.add_button("Make the twin its mirror image", visible=False)
        self.name = gui.add_text("name", tab.selected or names[0], hint="a new name, then Rename (no '/')")
        self._name_written = self.name.value
        self.rename = gui.add_button("Rename")
        self.add = gui.add_button(
            "Add thruster (on top of the hull)",
            hint="a vertical thruster like the selected one, on top of the hull",
        )
        self.duplicate = gui.add_button(
            "Duplicate", hint="its port/starboard mirror image; a centreline thruster is copied 80 mm aft"
        )
        self.delete = gui.add_button("Delete thruster", hint="remove the selected thruster (Delete key)")
        self._wire()

    def _wire(self) -> None:
        tab = self.tab

        def picked(e) -> None:
            if e.client is None:
                return
            tab.select(None if self.pick.value == NONE else self.pick.value)
            self._pick_written = self.pick.value  # what shows now is the studio's to change again

        self.pick.on_update(picked)
        self.apply.on_click(lambda _e: self.commit())
        self.form.on_submit(lambda _e: self.commit())
        self.snap.on_click(lambda _e: tab.snap_selected())
        self.make_mirror.on_click(lambda _e: tab.make_twin_mirror())
        self.mirror.on_update(
            lambda _e: self.show(tab.design.thrusters[tab.index()]) if tab.selected is not None else None
        )
        self.rename.on_click(lambda _e: tab.rename(self.name.value))
        self.add.on_click(lambda _e: tab.add_thruster())
        self.duplicate.on_click(lambda _e: tab.duplicate())
        self.delete.on_click(lambda _e: tab.delete())

    def _typed(self) -> None:
        set_if_changed(self.note, "visible", False)

    def commit(self) -> None:
        """Apply the typed position and direction: every box must hold a complete number, else nothing
        changes and each bad box says why under it."""
        if self.tab.selected is None:
            self.say_note(NO_SELECTION)
            return
        position, bad = read_boxes(self.position.boxes)
        direction, bad_direction = read_boxes(self.direction.boxes)
        if bad or bad_direction:
            self.say_note("nothing changed: " + "; ".join(bad + bad_direction))
            return
        self.tab.apply_numbers(position, direction)

    def say_note(self, text: str, *, refusal: bool = True) -> None:
        """Say ``text`` in full under Apply, red for a refusal."""
        say_note(self.note, text, refusal=refusal)

    def clear(self) -> None:
        """No thruster selected (Esc): the boxes empty, the acting buttons off, and the panel says so."""
        names = self.tab.design.thruster_names
        self._show_pick(NONE, (NONE, *names))
        for box in (*self.position.boxes, *self.direction.boxes):
            box.blank()
        self._show_name("")
        for handle in (self.apply, self.rename, self.duplicate, self.delete, self.snap, self.make_mirror):
            set_if_changed(handle, "disabled", True)
        for handle in (self.off_hull, self.snap, self.mirror_note, self.make_mirror):
            set_if_changed(handle, "visible", False)
        self.say_note(NO_SELECTION, refusal=False)

    def _show_pick(self, name: str, options: tuple[str, ...]) -> None:
        """Show ``name`` in the pick list — unless the designer has just picked another there whose callback
        has not run yet: viser sets the list's value when the message arrives and runs the callback later,
        so a refresh in between wrote the old selection back and the callback then read it (the pick was
        lost: the soak's picks that got no gizmo)."""
        pending = self.pick.value not in (self._pick_written, name) and self.pick.value in options
        set_if_changed(self.pick, "options", options)  # viser moves a value the options lost to the first
        if pending:
            return  # a pick is on its way to tab.select, which shows it
        self._pick_written = name
        set_if_changed(self.pick, "value", name)

    def _show_name(self, name: str, *, force: bool = True) -> None:
        if self.name.value != self._name_written and not force:
            return  # the designer is typing a new name
        self._name_written = name
        set_if_changed(self.name, "value", name)

    def show(self, t: Thruster, *, force: bool = False) -> None:
        """Show thruster ``t``: every field is the design's value, the notes say what is off. A box the
        designer is typing in keeps its text unless ``force`` (a new selection, a commit, a drag)."""
        tab = self.tab
        names = tab.design.thruster_names
        self._show_pick(t.name, names)
        self.position.show(t.position_m, force=force)
        self.direction.show(t.direction, force=force)
        self._show_name(t.name, force=force)
        for handle in (self.apply, self.rename, self.duplicate, self.delete, self.snap, self.make_mirror):
            set_if_changed(handle, "disabled", False)
        if force and self.note.visible and NO_SELECTION in self.note.content:
            set_if_changed(self.note, "visible", False)
        standoff = tab.standoff(t.name)
        far = standoff is not None and standoff > OFF_HULL_M and t.mount == "external"
        set_if_changed(
            self.off_hull,
            "content",
            f"**{md_text(t.name)} is {quantity_text(standoff * 1e3, 'mm', 0)} off the hull** (more than "
            f"{quantity_text(OFF_HULL_M * 1e3, 'mm', 0)})."
            if far and standoff is not None
            else "",
        )
        set_if_changed(self.off_hull, "visible", far)
        set_if_changed(self.snap, "visible", far)
        note, offer = "", False
        if self.mirror.value:
            check = mirror_check(tab.design, t.name)
            if check.twin is None:
                note = f"{md_text(t.name)} has no thruster on the other side: moves act on it alone."
            elif not check.exact:
                note = (
                    f"**{md_text(check.twin)} is not {md_text(t.name)}'s mirror image** "
                    f"({quantity_text(check.position_error_m * 1e3, 'mm')}, "
                    f"{quantity_text(check.direction_error_deg, '°')} off): moves act on {md_text(t.name)} alone."
                )
                offer = True
            else:
                note = f"moves also move {md_text(check.twin)}, its mirror image."
        set_if_changed(self.mirror_note, "content", note)
        set_if_changed(self.mirror_note, "visible", bool(note))
        set_if_changed(self.make_mirror, "visible", offer)

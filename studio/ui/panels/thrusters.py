"""The Thrusters tab: pick a thruster (in this browser tab only), type its position and direction, rename,
add, duplicate, delete; mirror mode; and the offers to snap a thruster that is off the hull back onto it
and to make a twin that is not a mirror image into one."""

from __future__ import annotations

from typing import TYPE_CHECKING

import viser

from studio.ui.text import md_text
from studio.ui.widgets import set_if_changed
from studio.vehicle.design import Thruster
from studio.vehicle.edits import OFF_HULL_M, mirror_check

if TYPE_CHECKING:
    from studio.ui.tab import TabView

__all__ = ["DIRECTION_MODES", "ThrustersPanel"]

DIRECTION_MODES = ("free", "normal", "tangent", "fixed-x", "fixed-y", "fixed-z")


class ThrustersPanel:
    """Handles of the Thrusters tab in one browser tab."""

    def __init__(self, gui: viser.GuiApi, tab: TabView) -> None:
        self.tab = tab
        names = tab.design.thruster_names
        self.pick = gui.add_dropdown(
            "thruster",
            names,
            initial_value=tab.selected or names[0],
            hint="the thruster this tab edits; click one in the scene to pick it",
        )
        self.position = gui.add_vector3(
            "position (m)",
            (0.0, 0.0, 0.0),
            step=0.001,
            hint="mount point in the body frame: x forward, y starboard, z down, metres",
        )
        self.direction = gui.add_vector3(
            "push direction",
            (1.0, 0.0, 0.0),
            step=0.01,
            hint="the way it pushes the vehicle at positive thrust (unit vector, body frame)",
        )
        self.apply = gui.add_button(
            "Apply position and direction", hint="move the thruster to the numbers above"
        )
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
        self.pick.on_update(lambda e: tab.select(self.pick.value) if e.client is not None else None)
        self.apply.on_click(lambda _e: tab.apply_numbers(self.position.value, self.direction.value))
        self.snap.on_click(lambda _e: tab.snap_selected())
        self.make_mirror.on_click(lambda _e: tab.make_twin_mirror())
        self.mirror.on_update(lambda _e: self.show(tab.design.thrusters[tab.index()]))
        self.rename.on_click(lambda _e: tab.rename(self.name.value))
        self.add.on_click(lambda _e: tab.add_thruster())
        self.duplicate.on_click(lambda _e: tab.duplicate())
        self.delete.on_click(lambda _e: tab.delete())

    def show(self, t: Thruster) -> None:
        """Show thruster ``t``: every field is the design's value, the notes say what is off."""
        tab = self.tab
        names = tab.design.thruster_names
        set_if_changed(self.pick, "options", names)
        set_if_changed(self.pick, "value", t.name)
        set_if_changed(self.position, "value", tuple(float(v) for v in t.position_m))
        set_if_changed(self.direction, "value", tuple(float(v) for v in t.direction))
        set_if_changed(self.name, "value", t.name)
        standoff = tab.standoff(t.name)
        far = standoff is not None and standoff > OFF_HULL_M and t.mount == "external"
        set_if_changed(
            self.off_hull,
            "content",
            f"**{md_text(t.name)} is {standoff * 1e3:.0f} mm off the hull** (more than {OFF_HULL_M * 1e3:.0f} mm)."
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
                    f"**{md_text(check.twin)} is not {md_text(t.name)}'s mirror image** ({check.position_error_m * 1e3:.1f} mm, "
                    f"{check.direction_error_deg:.1f}° off): moves act on {md_text(t.name)} alone."
                )
                offer = True
            else:
                note = f"moves also move {md_text(check.twin)}, its mirror image."
        set_if_changed(self.mirror_note, "content", note)
        set_if_changed(self.mirror_note, "visible", bool(note))
        set_if_changed(self.make_mirror, "visible", offer)

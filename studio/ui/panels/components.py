"""The Components tab: the vehicle's balance (CG, CB, BG, trim, net buoyancy — live while a component is
dragged) and its mass components, the battery among them: pick one (here or by clicking it in the scene),
type its kind, mass, position, shape, size and mount, rename, add, remove, mirror.

The panel talks to whoever drives it only through :class:`ComponentActions` (the callbacks it needs), so it
can be built and read without the studio. Its number boxes are the studio's text boxes
(``studio.ui.widgets``), read when Apply is pressed or Enter typed in one.
"""

from __future__ import annotations

import math
from typing import Protocol

import viser

from studio.errors import position_text, quantity_text
from studio.ui.text import html_text
from studio.ui.widgets import NumberBox, VectorBox, read_boxes, say_note, set_if_changed
from studio.vehicle.analysis import Analysis
from studio.vehicle.component_edits import ComponentInfo, overlapping, poking_out
from studio.vehicle.design import COMPONENT_KINDS, COMPONENT_SHAPES
from studio.vehicle.verdict import plain

__all__ = ["NONE", "ComponentActions", "ComponentsPanel", "balance_html", "balance_lines", "problems_html"]

#: The pick list's entry while no component is selected.
NONE = "(none selected)"
MOUNTS = ("internal", "external")


class ComponentActions(Protocol):
    """What the panel asks of the studio (one browser tab's view of it)."""

    def pick(self, name: str | None) -> None: ...
    def apply(self, name: str, fields: dict) -> None: ...
    def rename(self, name: str, new: str) -> None: ...
    def add(self, kind: str) -> None: ...
    def remove(self, name: str) -> None: ...
    def mirror(self, name: str) -> None: ...


def _signed(value: float, unit: str, decimals: int) -> str:
    """``value`` with its sign (+ when it rounds above zero, none at zero) and unit: "+0.012 N"."""
    text = quantity_text(value, unit, decimals)
    return text if text.startswith("\u2212") or float(f"{value:.{decimals}f}") == 0.0 else "+" + text


def balance_lines(a: Analysis) -> list[tuple[str, str]]:
    """The vehicle's static balance from ``a.hydrostatics`` and ``a.mass`` — the numbers the Analysis
    report prints — as (label, words) rows: CG, CB (mm, 0.1 mm), BG (mm, 0.1 mm), trim roll and pitch
    (°, 0.01°) and net buoyancy B − W (N, 1 mN)."""
    hs = a.hydrostatics

    def deg(rad: float | None) -> str:
        return "none (the CG is at the CB)" if rad is None else f"{plain(math.degrees(rad), '+.2f')}°"

    return [
        (
            "CG",
            f"{position_text(a.mass.centre_of_gravity_m)} ({'computed' if a.mass.cg_computed else 'given'})",
        ),
        ("CB", position_text(a.centre_of_buoyancy_m)),
        (
            "BG",
            f"{_signed(hs.metacentric_height_m * 1e3, 'mm', 1)} ({'stable' if hs.statically_stable else 'NOT stable'})",
        ),
        ("trim", f"roll {deg(hs.trim_roll_rad)}, pitch {deg(hs.trim_pitch_rad)}"),
        ("net buoyancy", f"{_signed(hs.net_buoyancy_n, 'N', 3)} (B − W)"),
    ]


def balance_html(a: Analysis) -> str:
    """:func:`balance_lines` as HTML, each row in an element of class ``auv-balance-<label>``."""
    rows = "".join(
        f'<div class="auv-balance-{label.replace(" ", "-")}"><b>{html_text(label)}</b> {html_text(text)}</div>'
        for label, text in balance_lines(a)
    )
    return f'<div class="auv-balance" style="font-size:0.85em;overflow-wrap:anywhere">{rows}</div>'


def problems_html(a: Analysis) -> str:
    """Every internal component that pokes out of the hull and every pair that overlaps, by name."""
    lines = [
        f"{html_text(name)} pokes {html_text(quantity_text(by * 1e3, 'mm', 1))} out of the hull"
        for name, by in poking_out(a.design)
    ] + [f"{html_text(x)} overlaps {html_text(y)}" for x, y in overlapping(a.design)]
    if not lines:
        return ""
    rows = "".join(f'<div style="margin:1px 0">✘ {line}</div>' for line in lines)
    return f'<div class="auv-component-problems" style="color:#c0141c;font-size:0.85em">{rows}</div>'


class ComponentsPanel:
    """Handles of the Components tab in one browser tab."""

    def __init__(self, gui: viser.GuiApi, actions: ComponentActions, a: Analysis) -> None:
        self.actions = actions
        self.balance = gui.add_html(balance_html(a))
        self.problems = gui.add_html(problems_html(a), visible=bool(problems_html(a)))
        self.pick = gui.add_dropdown(
            "component",
            (NONE,),
            initial_value=NONE,
            hint="the component this tab edits; or click one in the scene",
        )
        self.form = gui.add_form(None)
        with self.form:
            self.kind = gui.add_dropdown(
                "kind", COMPONENT_KINDS, initial_value="other", hint="what it is (its colour)"
            )
            self.mass = NumberBox(
                gui,
                "mass (kg)",
                0.0,
                unit="kg",
                decimals=3,
                hint="its mass, part of the vehicle's",
                minimum=0.0,
            )
            self.position = VectorBox(
                gui,
                "position",
                (0.0, 0.0, 0.0),
                unit="m",
                decimals=4,
                hint="its centre in the body frame (x forward, y starboard, z down), metres",
            )
            self.shape = gui.add_dropdown(
                "shape", COMPONENT_SHAPES, initial_value="point", hint="point, box, or cylinder along x"
            )
            self.size = VectorBox(
                gui,
                "size",
                (0.0, 0.0, 0.0),
                unit="m",
                decimals=4,
                hint="box: edges along x, y, z; cylinder: length, diameter, diameter",
            )
            self.mount = gui.add_dropdown(
                "mount",
                MOUNTS,
                initial_value="internal",
                hint="internal: kept inside the hull; external: outside",
            )
        self.apply = gui.add_button(
            "Apply component", hint="set the component to the fields above (Enter in a box)"
        )
        self.note = gui.add_html("", visible=False)
        self.mirror_moves = gui.add_checkbox(
            "mirror port/starboard", False, hint="moves also move the component's mirror image across y = 0"
        )
        self.name = gui.add_text("component name", "", hint="a new name, then Rename")
        self.rename = gui.add_button("Rename component")
        self.mirror = gui.add_button("Add its mirror image", hint="a copy across the centre plane (y → −y)")
        self.remove = gui.add_button("Remove component")
        self.add_kind = gui.add_dropdown("new component", COMPONENT_KINDS, initial_value="ballast")
        self.add = gui.add_button(
            "Add component", hint="a point component of the kind above at the hull's centre"
        )
        self._shown: ComponentInfo | None = None
        self._wire()

    def _wire(self) -> None:
        self.pick.on_update(
            lambda e: (
                self.actions.pick(None if self.pick.value == NONE else self.pick.value)
                if e.client is not None
                else None
            )
        )
        self.apply.on_click(lambda _e: self.commit())
        self.form.on_submit(lambda _e: self.commit())
        self.rename.on_click(lambda _e: self._on_selected(lambda n: self.actions.rename(n, self.name.value)))
        self.mirror.on_click(lambda _e: self._on_selected(self.actions.mirror))
        self.remove.on_click(lambda _e: self._on_selected(self.actions.remove))
        self.add.on_click(lambda _e: self.actions.add(self.add_kind.value))

    def _on_selected(self, fn) -> None:
        if self._shown is None:
            self.say_note("no component is selected: pick one in the list above or click one in the scene")
            return
        fn(self._shown.name)

    def commit(self) -> None:
        """Apply the typed fields: every box must hold a complete number, else nothing changes and each bad
        box says why under it."""
        info = self._shown
        if info is None:
            self.say_note("no component is selected: pick one in the list above or click one in the scene")
            return
        boxes = (self.mass, *self.position.boxes) + (() if self.shape.value == "point" else self.size.boxes)
        values, bad = read_boxes(boxes)
        if bad:
            self.say_note("nothing changed: " + "; ".join(bad))
            return
        fields: dict = {"mass_kg": values[0], "position_m": tuple(values[1:4]), "mount": self.mount.value}
        if not info.is_battery:
            fields["kind"] = self.kind.value
            fields["shape"] = self.shape.value
            fields["size_m"] = tuple(values[4:7]) if self.shape.value != "point" else None
        self.actions.apply(info.name, fields)

    def say_note(self, text: str, *, refusal: bool = True) -> None:
        """Say ``text`` in full under Apply, red for a refusal."""
        say_note(self.note, text, refusal=refusal)

    def show_balance(self, a: Analysis) -> None:
        """Show ``a``'s balance and component problems (also while dragging: a layout not yet committed)."""
        set_if_changed(self.balance, "content", balance_html(a))
        problems = problems_html(a)
        set_if_changed(self.problems, "content", problems)
        set_if_changed(self.problems, "visible", bool(problems))

    def show(
        self, infos: tuple[ComponentInfo, ...], selected: ComponentInfo | None, *, force: bool = False
    ) -> None:
        """List ``infos`` and show ``selected``'s fields (a box being typed in keeps its text unless
        ``force``: a new selection, a commit, a drag)."""
        names = tuple(i.name for i in infos)
        set_if_changed(self.pick, "options", (NONE, *names))
        set_if_changed(self.pick, "value", NONE if selected is None else selected.name)
        new_selection = selected is None or self._shown is None or self._shown.name != selected.name
        self._shown = selected
        force = force or new_selection
        for handle in (self.apply, self.rename, self.remove, self.mirror):
            set_if_changed(handle, "disabled", selected is None)
        if selected is None:
            for box in (self.mass, *self.position.boxes, *self.size.boxes):
                box.blank()
            set_if_changed(self.name, "value", "")
            return
        self.mass.show(selected.mass_kg, force=force)
        self.position.show(selected.position_m, force=force)
        self.size.show(selected.size_m or (0.0, 0.0, 0.0), force=force)
        if force:
            set_if_changed(self.name, "value", selected.name)
            set_if_changed(self.kind, "value", selected.kind)
            set_if_changed(self.shape, "value", selected.shape)
            set_if_changed(self.mount, "value", selected.mount)
        # A battery's kind and shape are its own (a cube of its volume): shown, not edited here.
        set_if_changed(self.kind, "disabled", selected.is_battery)
        set_if_changed(self.shape, "disabled", selected.is_battery)
        for box in self.size.boxes:
            set_if_changed(box.handle, "disabled", selected.is_battery or selected.shape == "point")
        set_if_changed(self.mirror, "disabled", selected.is_battery)

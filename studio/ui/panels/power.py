"""The Power tab: each thruster's model (a catalog model, or a curve file the designer uploads), the supply
voltage and hotel load, and the battery (energy, voltage, mass, volume, position, mount — a component like the
others, its mass carried in the total).

Holds handles, not physics: every button makes one undoable edit through ``studio.vehicle.power_edits``
(the tab's ``edit`` callback), and a refusal is said in full under the buttons. Compare's power and
endurance rows are figured from what is set here (``studio.sim.compare``).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import PurePath

import viser

from studio.errors import DesignError, quantity_text
from studio.physics.thruster_curve import KGF_N
from studio.ui.text import md_text
from studio.ui.widgets import NumberBox, VectorBox, read_boxes, say_note, set_if_changed
from studio.vehicle.catalog import CATALOG
from studio.vehicle.curve_table import CURVE_COLUMNS, MAX_CURVE_BYTES, parse_curve_csv
from studio.vehicle.design import Battery, Design
from studio.vehicle.performance import thruster_curve
from studio.vehicle.power_edits import (
    NO_MODEL,
    add_thruster_curve,
    remove_battery,
    set_battery,
    set_supply,
    set_thruster_model,
)

__all__ = ["ALL_THRUSTERS", "PowerPanel"]

#: The thruster list's entry that sets every thruster's model at once.
ALL_THRUSTERS = "(all thrusters)"
#: What the battery boxes show while the design has no battery (a 4S LiPo of 100 Wh).
BATTERY_DEFAULTS = {"energy_wh": 100.0, "voltage_v": 14.8, "mass_kg": 1.0}
#: Litres per m³: the volume is typed in litres, the design keeps m³.
L_PER_M3 = 1e3

Edit = Callable[[Callable[[Design], Design], str], bool]


class PowerPanel:
    """Handles of the Power tab in one browser tab.

    ``current`` gives the shared design; ``edit(fn, label)`` applies ``fn`` as one undoable step, saying a
    refusal in this panel's note (``say_note``), and returns whether it was applied."""

    def __init__(self, gui: viser.GuiApi, current: Callable[[], Design], edit: Edit) -> None:
        self._current = current
        self._edit = edit
        design = current()
        gui.add_markdown(
            "**Thruster models** (Blue Robotics catalog or your curve file; limits, mass and curve)"
        )
        self.thruster = gui.add_dropdown(
            "set the model of",
            (ALL_THRUSTERS, *design.thruster_names),
            initial_value=design.thruster_names[0],
            hint="the thruster Set thruster model changes (this list is its own, apart from the selection)",
        )
        self.model = gui.add_dropdown(
            "catalog model",
            self._model_options(design),
            initial_value=NO_MODEL,
            hint="T200 and T100 follow the supply voltage; -12V/-16V models are pinned to theirs; your uploaded "
            "curves are listed after them",
        )
        self.set_model = gui.add_button("Set thruster model")
        self.upload_curve = gui.add_upload_button(
            "Upload thruster curve (CSV)",
            mime_type="*/*",
            hint=f"columns {','.join(CURVE_COLUMNS)} (V, µs, rev/min, A, W, kgf) as in the catalog's own files; "
            f"at most {MAX_CURVE_BYTES // 2**10} KiB; it becomes the model of the thruster chosen above",
        )
        #: The chosen thruster's model and its figures at the voltage it runs at.
        self.figures = gui.add_markdown("")
        gui.add_markdown("**Supply**")
        self.form = gui.add_form(None)
        with self.form:
            self.supply = NumberBox(
                gui,
                "supply voltage (V)",
                0.0,
                unit="V",
                decimals=2,
                minimum=1.0,
                maximum=1000.0,
                hint="the voltage the thrusters run at; empty: the battery's, or each model's nominal",
            )
            self.hotel = NumberBox(
                gui,
                "hotel load (W)",
                0.0,
                unit="W",
                decimals=1,
                minimum=0.0,
                maximum=1e5,
                hint="what everything but the thrusters draws (computer, sensors, lights)",
            )
        self.apply_supply = gui.add_button("Apply supply and hotel load")
        gui.add_markdown("**Battery** (its mass is part of the total mass)")
        self.battery_form = gui.add_form(None)
        with self.battery_form:
            self.energy = NumberBox(
                gui,
                "energy (Wh)",
                100.0,
                unit="Wh",
                decimals=1,
                minimum=0.1,
                maximum=1e6,
                hint="usable energy",
            )
            self.voltage = NumberBox(
                gui,
                "battery voltage (V)",
                14.8,
                unit="V",
                decimals=2,
                minimum=1.0,
                maximum=1000.0,
                hint="nominal",
            )
            self.mass = NumberBox(
                gui, "battery mass (kg)", 1.0, unit="kg", decimals=3, minimum=0.0, maximum=1e4, hint="in air"
            )
            self.volume = NumberBox(
                gui,
                "battery volume (L)",
                0.0,
                unit="L",
                decimals=3,
                minimum=0.0,
                maximum=1e4,
                hint="what it displaces when mounted outside the hull, litres",
            )
            self.position = VectorBox(
                gui, "battery at", (0.0, 0.0, 0.0), unit="m", decimals=4, hint="body frame, metres"
            )
        self.mount = gui.add_dropdown(
            "battery mount",
            ("internal", "external"),
            initial_value="internal",
            hint="internal: inside the sealed hull; external: its own housing, its volume adds buoyancy",
        )
        self.apply_battery = gui.add_button("Apply battery")
        self.remove = gui.add_button("Remove battery")
        self.summary = gui.add_markdown("")
        #: Why the last button was refused, in full.
        self.note = gui.add_html("", visible=False)
        self.set_model.on_click(lambda _e: self.commit_model())
        self.upload_curve.on_upload(lambda e: self.commit_curve(e.target.value.name, e.target.value.content))
        # A thruster chosen in "set the model of" shows its own model (over a model chosen before).
        self.thruster.on_update(lambda e: self._show_model(self._current(), force=True) if e.client else None)
        self.apply_supply.on_click(lambda _e: self.commit_supply())
        self.form.on_submit(lambda _e: self.commit_supply())
        self.apply_battery.on_click(lambda _e: self.commit_battery())
        self.battery_form.on_submit(lambda _e: self.commit_battery())
        self.remove.on_click(lambda _e: self.commit_remove())
        #: The design's model(s) of the chosen thruster and its battery's mount as last shown: a refresh
        #: overwrites a model or mount the designer chose (not yet set or applied) only when these changed.
        self._shown_model: tuple[str, frozenset[str | None] | None] | None = None
        self._shown_mount: str | None = None
        self.show(design, force=True)

    def say_note(self, text: str, *, refusal: bool = True) -> None:
        """Say ``text`` in full under the buttons, red for a refusal."""
        say_note(self.note, text, refusal=refusal)

    def _apply(self, fn: Callable[[Design], Design], label: str) -> bool:
        set_if_changed(self.note, "visible", False)
        if self._edit(fn, label):
            self.show(self._current(), force=True)
            return True
        return False

    def commit_model(self) -> None:
        """Give the chosen thruster (or every thruster) the chosen catalog model, as one undoable step."""
        which, model = self.thruster.value, self.model.value
        chosen = None if model == NO_MODEL else model
        design = self._current()
        names = design.thruster_names if which == ALL_THRUSTERS else (which,)

        def change(d: Design) -> Design:
            for name in names:
                d = set_thruster_model(d, name, chosen)
            return d

        self._apply(change, f"{'every thruster' if which == ALL_THRUSTERS else which} model {model}")

    def commit_curve(self, file_name: str, content: bytes) -> None:
        """Read an uploaded curve file and make it the chosen thruster's (or every thruster's) model, as one
        undoable step; a file that fails its checks is refused in full and changes nothing."""
        which = self.thruster.value
        design = self._current()
        names = design.thruster_names if which == ALL_THRUSTERS else (which,)
        shown_name = PurePath(file_name).name
        try:
            text = bytes(content).decode("utf-8")
        except UnicodeDecodeError:
            self.say_note(f"nothing changed: {shown_name} is not UTF-8 text; save the curve as a CSV file")
            return
        stem = PurePath(shown_name).stem.strip()[:48] or "curve"
        name = f"{stem} (yours)" if stem in CATALOG else stem
        try:
            table = parse_curve_csv(text, name=name, file_name=shown_name)
        except DesignError as err:
            self.say_note(f"nothing changed: {err}")
            return
        self._apply(
            lambda d: add_thruster_curve(d, table, names),
            f"{'every thruster' if which == ALL_THRUSTERS else which} curve {name}",
        )

    def commit_supply(self) -> None:
        """Apply the supply voltage (an empty box: none named) and the hotel load as typed."""
        boxes = [self.hotel] + ([self.supply] if self.supply.text.strip() else [])
        values, problems = read_boxes(boxes)
        if problems:
            self.say_note("nothing changed: " + "; ".join(problems))
            return
        hotel, supply = values[0], (values[1] if len(values) > 1 else None)
        said = f"supply {quantity_text(supply, 'V', 2)}" if supply is not None else "no supply voltage named"
        self._apply(
            lambda d: set_supply(d, supply_voltage_v=supply, hotel_load_w=hotel),
            f"{said}, hotel load {quantity_text(hotel, 'W', 1)}",
        )

    def commit_battery(self) -> None:
        """Fit the battery as typed (replacing any before it), as one undoable step."""
        values, problems = read_boxes(
            [self.energy, self.voltage, self.mass, self.volume, *self.position.boxes]
        )
        if problems:
            self.say_note("nothing changed: " + "; ".join(problems))
            return
        energy, voltage, mass, volume_l = values[:4]
        name = b.name if (b := self._current().electrical.battery) is not None else "battery"
        try:
            battery = Battery(
                energy_wh=energy,
                voltage_v=voltage,
                mass_kg=mass,
                volume_m3=volume_l / L_PER_M3,
                position_m=(values[4], values[5], values[6]),
                mount="external" if self.mount.value == "external" else "internal",
                name=name,
            )
        except DesignError as err:
            self.say_note(f"nothing changed: electrical.battery.{err}")
            return
        self._apply(
            lambda d: set_battery(d, battery),
            f"battery {quantity_text(energy, 'Wh', 1)} at {quantity_text(voltage, 'V', 2)}",
        )

    def commit_remove(self) -> None:
        """Remove the battery, as one undoable step."""
        self._apply(remove_battery, "remove the battery")

    @staticmethod
    def _model_options(design: Design) -> tuple[str, ...]:
        return (NO_MODEL, *CATALOG, *(c.name for c in design.thruster_curves))

    def _show_model(self, design: Design, *, force: bool = False) -> None:
        """Show the chosen thruster's model and figures; a model the designer chose keeps its choice unless
        ``force`` or the chosen thruster's model in the design changed since it was last shown."""
        which = self.thruster.value
        options = self._model_options(design)
        set_if_changed(self.model, "options", options)
        models = {t.model for t in design.thrusters} if which == ALL_THRUSTERS else None
        if which != ALL_THRUSTERS and which in design.thruster_names:
            models = {design.thrusters[design.thruster_names.index(which)].model}
        shown = (which, frozenset(models) if models is not None else None)
        changed = force or shown != self._shown_model or self.model.value not in options
        self._shown_model = shown
        if changed and models is not None and len(models) == 1:
            (model,) = models
            set_if_changed(self.model, "value", model if model in options else NO_MODEL)
        set_if_changed(self.figures, "content", self._figures_text(design, which))

    @staticmethod
    def _figures_text(design: Design, which: str) -> str:
        """The chosen thruster's model and its figures at the voltage it runs at (the analysis's curve)."""
        if which not in design.thruster_names:
            return ""
        t = design.thrusters[design.thruster_names.index(which)]
        curve, volts = thruster_curve(design, t)
        limits = (
            f"full throttle {quantity_text(t.max_forward_n / KGF_N, 'kgf', 2)} forward, "
            f"{quantity_text(t.max_reverse_n / KGF_N, 'kgf', 2)} reverse"
        )
        if curve is None or volts is None:
            return f"{md_text(which)}: no model with a curve; {limits} as given, so no power figures."
        mine = " (your curve)" if any(c.name == t.model for c in design.thruster_curves) else ""
        return (
            f"{md_text(which)}: **{md_text(t.model or '')}**{mine} at {quantity_text(volts, 'V', 1)}: {limits}, "
            f"up to {quantity_text(curve.max_power_w, 'W', 0)}."
        )

    def show(self, design: Design, *, force: bool = False) -> None:
        """Show the design's models, supply and battery; a box being typed in keeps its text unless
        ``force`` (after a commit here or an undo)."""
        set_if_changed(self.thruster, "options", (ALL_THRUSTERS, *design.thruster_names))
        if self.thruster.value not in self.thruster.options:
            set_if_changed(self.thruster, "value", ALL_THRUSTERS)
        self._show_model(design, force=force)
        e = design.electrical
        if e.supply_voltage_v is not None:
            self.supply.show(e.supply_voltage_v, force=force)
        elif force or not self.supply.typing:
            self.supply.blank()  # none named: an empty box, still open for typing
            set_if_changed(self.supply.handle, "disabled", False)
        self.hotel.show(e.hotel_load_w, force=force)
        b = e.battery
        lumped = next((c for c in design.mass.components if c.name == "battery"), None)
        self.energy.show(b.energy_wh if b else BATTERY_DEFAULTS["energy_wh"], force=force)
        self.voltage.show(
            b.voltage_v if b else e.supply_voltage_v or BATTERY_DEFAULTS["voltage_v"], force=force
        )
        mass = b.mass_kg if b else lumped.mass_kg if lumped else BATTERY_DEFAULTS["mass_kg"]
        self.mass.show(mass, force=force)
        self.volume.show((b.volume_m3 if b else 0.0) * L_PER_M3, force=force)
        self.position.show(
            b.position_m if b else lumped.position_m if lumped else (0.0, 0.0, 0.0), force=force
        )
        mount = b.mount if b else "internal"
        if force or mount != self._shown_mount:
            set_if_changed(self.mount, "value", mount)
        self._shown_mount = mount
        set_if_changed(self.remove, "disabled", b is None)
        if b is not None:
            text = (
                f"Battery **{md_text(b.name)}**: {quantity_text(b.energy_wh, 'Wh', 1)} at "
                f"{quantity_text(b.voltage_v, 'V', 2)}, {quantity_text(b.mass_kg, 'kg', 3)}, {b.mount}."
            )
        elif lumped is not None:
            text = (
                f"No battery is set: the component **{md_text(lumped.name)}** is only a mass, so Compare's "
                "endurance rows have nothing to figure. Apply battery makes it one (its mass and place kept)."
            )
        else:
            text = "No battery is set: Compare's endurance rows need one."
        set_if_changed(self.summary, "content", text)

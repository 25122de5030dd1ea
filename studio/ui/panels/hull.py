"""The Hull tab: shape and dimensions (only the fields the chosen shape takes are shown), mass and CG, the
neutral-mass button, the envelopes and the hull's transparency. Every field shows the current design."""

from __future__ import annotations

import math
from typing import Any, Protocol

import viser

from studio.ui.text import md_text
from studio.ui.widgets import NumberBox, VectorBox, read_boxes, say_note, set_if_changed
from studio.vehicle.analysis import Analysis
from studio.vehicle.design import SHAPE_FIELDS, Design

__all__ = ["DIMENSIONS", "HullHost", "HullPanel"]

#: Dimension field → (label with unit, tooltip, unit, decimals, lowest, highest, design value per box
#: unit). Lengths are typed in metres; the Myring tail's half-angle in degrees (the design keeps radians).
DIMENSIONS: dict[str, tuple[str, str, str, int, float, float, float]] = {
    "length_m": ("length (m)", "overall length along x, metres", "m", 4, 0.01, 100.0, 1.0),
    "width_m": ("width (m)", "overall width along y, metres", "m", 4, 0.01, 100.0, 1.0),
    "height_m": ("height (m)", "overall height along z, metres", "m", 4, 0.01, 100.0, 1.0),
    "diameter_m": (
        "diameter (m)",
        "overall diameter, metres (a Myring hull's mid-body)",
        "m",
        4,
        0.01,
        100.0,
        1.0,
    ),
    "nose_length_m": (
        "nose length a (m)",
        "Myring nose, from its tip to the mid-body, metres",
        "m",
        4,
        0.01,
        100.0,
        1.0,
    ),
    "mid_length_m": (
        "mid-body length b (m)",
        "Myring parallel mid-body, metres (0: none)",
        "m",
        4,
        0.0,
        100.0,
        1.0,
    ),
    "tail_length_m": (
        "tail length c (m)",
        "Myring tail, from the mid-body to its tip, metres",
        "m",
        4,
        0.01,
        100.0,
        1.0,
    ),
    "nose_exponent": (
        "nose exponent n",
        "Myring nose shape: 2 elliptic, larger blunter (0.5–10)",
        "",
        2,
        0.5,
        10.0,
        1.0,
    ),
    "tail_half_angle_rad": (
        "tail half-angle θ (°)",
        "Myring tail's angle to the axis at its tip, degrees (REMUS 100: 25°)",
        "°",
        2,
        0.0,
        89.0,
        math.pi / 180.0,
    ),
}
SHAPES = tuple(k for k in SHAPE_FIELDS if k != "mesh")


class HullHost(Protocol):
    """What the Hull panel needs of its browser tab: the design and its analysis, the status line, the
    edits its buttons ask for, and the shared scene options."""

    @property
    def design(self) -> Design: ...
    @property
    def analysis(self) -> Analysis: ...
    def say(self, text: str) -> None: ...
    def apply_hull(self, fields: dict[str, Any]) -> None: ...
    def make_neutral(self) -> None: ...
    def set_scene_options(self, **options: bool) -> None: ...


class HullPanel:
    """Handles of the Hull tab in one browser tab."""

    def __init__(self, gui: viser.GuiApi, tab: HullHost) -> None:
        self.tab = tab
        design = tab.design
        self.shape = gui.add_dropdown(
            "shape",
            SHAPES,
            initial_value=_shape(design),
            hint="parametric hull shape; a mesh hull comes from Files → Upload hull mesh",
        )
        self.mesh_note = gui.add_markdown("", visible=False)
        #: The boundary-element solve of a mesh hull: its progress, then its result (empty otherwise).
        self.added_mass_note = gui.add_markdown("", visible=False)
        # Text boxes in a form: what is typed stays as typed; Apply (or Enter in a box) commits them.
        self.forms = [gui.add_form(None)]
        with self.forms[-1]:
            self.dims = {
                k: NumberBox(
                    gui, label, 0.2, unit=unit, decimals=places, minimum=low, maximum=high, hint=hint
                )
                for k, (label, hint, unit, places, low, high, _) in DIMENSIONS.items()
            }
        self.ends = gui.add_dropdown(
            "cylinder ends",
            ("rounded", "flat"),
            initial_value="rounded",
            hint="rounded: hemispherical ends, counted in the length; flat: discs",
        )
        self.forms.append(gui.add_form(None))
        with self.forms[-1]:
            self.mass = NumberBox(
                gui,
                "mass (kg)",
                design.mass.mass_kg,
                unit="kg",
                decimals=3,
                minimum=0.01,
                maximum=1e6,
                hint="total mass, kilograms (thrusters and components included)",
            )
        self.cg_given = gui.add_checkbox(
            "CG given (else computed)",
            design.mass.centre_of_gravity_m is not None,
            hint="computed: the hull as a uniform solid plus the point masses",
        )
        self.forms.append(gui.add_form(None))
        with self.forms[-1]:
            self.cg = VectorBox(
                gui,
                "CG",
                (0.0, 0.0, 0.0),
                unit="m",
                decimals=4,
                hint="centre of gravity in the body frame, metres (used when 'CG given')",
            )
        self.apply = gui.add_button("Apply hull and mass", hint="use the numbers above (Enter in a box)")
        #: Why the last Apply was refused, in full (the status line under the verdict is short).
        self.note = gui.add_html("", visible=False)
        self.neutral = gui.add_button(
            "Make neutrally buoyant (set mass)", hint="set the mass to ρ × displaced volume"
        )
        self.envelopes = gui.add_checkbox(
            "draw force and torque envelopes",
            False,
            hint="the attainable force (N) and torque (N·m) sets, beside the vehicle",
        )
        self.opaque = gui.add_checkbox(
            "opaque hull", False, hint="draw the hull solid instead of see-through"
        )
        self.shape.on_update(lambda e: self._shape_changed() if e.client is not None else None)
        self.apply.on_click(lambda _e: self.commit())
        for form in self.forms:
            form.on_submit(lambda _e: self.commit())
        self.neutral.on_click(lambda _e: tab.make_neutral())
        self.envelopes.on_update(
            lambda e: tab.set_scene_options(envelopes=self.envelopes.value) if e.client else None
        )
        self.opaque.on_update(lambda e: tab.set_scene_options(opaque=self.opaque.value) if e.client else None)
        #: What of the design's hull and mass the choices above last showed (shape, ends, CG given), so
        #: that a refresh overwrites a choice the designer made only when the design's own changed.
        self._shown_choices: tuple[str, str | None, bool] | None = None
        self.show(design)

    def commit(self) -> None:
        """Apply the hull and mass fields as typed; a box that holds no complete number in range says so
        under it, and nothing changes."""
        set_if_changed(self.note, "visible", False)
        try:
            fields = self.read()
        except ValueError as err:
            self.tab.say(f"**Not applied:** {md_text(err)} — nothing changed.")
            return
        self.tab.apply_hull(fields)

    def say_note(self, text: str, *, refusal: bool = True) -> None:
        """Say ``text`` in full under Apply, red for a refusal."""
        say_note(self.note, text, refusal=refusal)

    def read(self) -> dict:
        """Return the hull and mass fields as typed: shape, its dimensions, mass, CG or None.

        Raises ValueError naming every box that holds no complete number in range (each says so too)."""
        shape = self.shape.value
        keys = [k for k in SHAPE_FIELDS[shape] if k in self.dims]
        boxes = [self.dims[k] for k in keys] + [self.mass]
        if self.cg_given.value:
            boxes += list(self.cg.boxes)
        values, problems = read_boxes(boxes)
        if problems:
            raise ValueError("; ".join(problems))
        dims: dict[str, float | str] = {
            k: v * DIMENSIONS[k][6] for k, v in zip(keys, values[: len(keys)], strict=True)
        }
        if "ends" in SHAPE_FIELDS[shape]:
            dims["ends"] = self.ends.value
        cg = tuple(values[len(keys) + 1 :]) if self.cg_given.value else None
        return {"shape": shape, "dimensions": dims, "mass_kg": values[len(keys)], "cg_m": cg}

    def _shape_changed(self) -> None:
        self._visibility(self.shape.value)

    def _visibility(self, shape: str) -> None:
        wanted = SHAPE_FIELDS.get(shape, ())
        for k, box in self.dims.items():
            box.visible = k in wanted
        set_if_changed(self.ends, "visible", "ends" in wanted)

    def show_added_mass(self, text: str) -> None:
        """Say how the mesh hull's boundary-element added mass is coming along (empty: nothing to say)."""
        set_if_changed(self.added_mass_note, "content", text)
        set_if_changed(self.added_mass_note, "visible", bool(text))

    def show_scene_options(self, options: dict) -> None:
        """Show the shared scene options (another tab may have changed them)."""
        set_if_changed(self.envelopes, "value", bool(options["envelopes"]))
        set_if_changed(self.opaque, "value", bool(options["opaque"]))

    def show(self, design: Design, *, force: bool = False) -> None:
        """Show the design's hull and mass (after any edit, undo, open or another tab's change); a box the
        designer is typing in keeps its text, and a shape, ends or "CG given" the designer chose keeps the
        choice (and the shape's boxes), unless ``force`` (after a commit or undo here) or the design's own
        shape, ends or CG changed since they were last shown."""
        hull = design.hull
        given = design.mass.centre_of_gravity_m
        choices = (hull.shape, hull.ends, given is not None)
        shown = self._shown_choices
        self._shown_choices = choices
        if force or shown is None or choices[0] != shown[0]:
            set_if_changed(self.shape, "value", _shape(design))
            self._visibility(hull.shape if hull.shape != "mesh" else "")
        for k, box in self.dims.items():
            value = getattr(hull, k)
            if value is not None:
                box.show(float(value) / DIMENSIONS[k][6], force=force)
        if hull.ends is not None and (force or shown is None or choices[1] != shown[1]):
            set_if_changed(self.ends, "value", hull.ends)
        is_mesh = hull.shape == "mesh"
        set_if_changed(self.mesh_note, "visible", is_mesh)
        set_if_changed(
            self.mesh_note,
            "content",
            "The hull is a mesh (Files → Upload hull mesh); choose a shape and Apply to replace it."
            if is_mesh
            else "",
        )
        self.mass.show(float(design.mass.mass_kg), force=force)
        if force or shown is None or choices[2] != shown[2]:
            set_if_changed(self.cg_given, "value", given is not None)
        self.cg.show(tuple(given or self.tab.analysis.mass.centre_of_gravity_m), force=force)


def _shape(design: Design) -> str:
    return design.hull.shape if design.hull.shape != "mesh" else "oval"

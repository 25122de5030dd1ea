"""Read and write designs as YAML (schema version 1), the serialisation of ``studio.vehicle.design``.

Reading uses the bounded ``studio.io.yaml_text.read_yaml`` (no aliases, no duplicate keys), rejects
unknown keys, checks every value's type and unit, and raises ``DesignError`` naming the field path (``thrusters[2].max_forward_n``). A thruster may name a
catalog ``model`` whose data-sheet values fill the fields it leaves out, or one of the design's own
``thruster_curves`` (a designer's table, kept inline so the file is whole). ``save`` → ``load`` is an
exact round trip. The schema is documented field by field in ``docs/design-schema.md``.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from studio.errors import DesignError, shown
from studio.io.mapping import MISSING, MappingReader, as_number, as_vector
from studio.io.yaml_text import read_yaml
from studio.vehicle import catalog
from studio.vehicle.curve_table import CURVE_COLUMNS, CurveTable
from studio.vehicle.design import (
    COMPONENT_KINDS,
    COMPONENT_SHAPES,
    SCHEMA_VERSION,
    SHAPE_FIELDS,
    AnalysisSettings,
    Battery,
    Design,
    Electrical,
    Fin,
    Hull,
    Hydrodynamics,
    LiftDragTable,
    MassSpec,
    MunkCoefficients,
    PointMass,
    StabilityInputs,
    Thruster,
    Water,
    WaterKind,
    at_field,
)

__all__ = ["design_from_dict", "design_to_dict", "dumps", "load_design", "loads", "save_design"]

#: libyaml's emitter when PyYAML was built with it: the studio autosaves on every drag, and the pure
#: Python emitter takes ~20 ms for a design. Same safe representer, so the text is the same.
_BASE_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


class _DUMPER(_BASE_DUMPER):  # type: ignore[misc, valid-type]
    """The safe dumper, never writing anchors and aliases (the reader refuses them: alias bombs), with
    lists of plain numbers and words inline, as the presets are written."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def _represent_list(dumper: yaml.SafeDumper, data: list[Any]) -> yaml.Node:
    flat = all(isinstance(v, (int, float, str, bool)) or v is None for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flat)


_DUMPER.add_representer(list, _represent_list)


def _build(path: str, factory: Callable[..., Any], **kwargs: Any) -> Any:
    with at_field(path):
        return factory(**kwargs)


_HULL_UNITS = {
    "length_m": "m",
    "width_m": "m",
    "height_m": "m",
    "diameter_m": "m",
    "nose_length_m": "m",
    "mid_length_m": "m",
    "tail_length_m": "m",
    "nose_exponent": "(dimensionless)",
    "tail_half_angle_rad": "rad",
    "scale_m_per_unit": "m per unit",
}


def _mesh_path(name: str, base_dir: Path, mesh_root: Path | None, field: str) -> str:
    """Resolve a hull mesh path against ``base_dir``; inside ``mesh_root`` only, when one is given."""
    if "\x00" in name or len(name) > 1024:
        raise DesignError(field, "must be a file path of at most 1024 characters without NUL")
    try:
        path = (base_dir / name).resolve()
    except (OSError, ValueError, RuntimeError) as err:
        raise DesignError(field, f"is not a usable path ({type(err).__name__})") from None
    if mesh_root is not None:
        root = Path(mesh_root).resolve()
        if not path.is_relative_to(root):
            # The same words whether or not such a file exists: an upload must not probe the disk.
            raise DesignError(
                field,
                f"an uploaded design may only name a mesh inside the studio's {root.name}/ folder "
                "(upload the mesh itself with 'Upload hull mesh')",
            )
    return str(path)


def _hull(s: MappingReader, base_dir: Path, mesh_root: Path | None = None) -> Hull:
    shape = s.choice("shape", tuple(SHAPE_FIELDS), "oval")
    kwargs: dict[str, Any] = {"shape": shape}
    for key in SHAPE_FIELDS[shape]:
        if key in _HULL_UNITS:
            kwargs[key] = s.number(key, _HULL_UNITS[key], None)
        elif key == "ends":
            kwargs[key] = s.text(key, None)
        elif key == "file":
            name = s.text(key, None)
            kwargs[key] = None if name is None else _mesh_path(name, base_dir, mesh_root, s.field(key))
    kwargs["centre_m"] = s.vector("centre_m", 3, "m", (0.0, 0.0, 0.0))
    s.finish(("shape", *SHAPE_FIELDS[shape], "centre_m"))
    return _build(s.path, Hull, **kwargs)


_COMPONENT_KEYS = ("name", "mass_kg", "position_m", "kind", "shape", "size_m", "volume_m3", "mount")


def _component_dict(c: PointMass) -> dict[str, Any]:
    """A component's YAML mapping: the optional keys only when they differ from their defaults."""
    item: dict[str, Any] = {"name": c.name, "mass_kg": c.mass_kg, "position_m": _floats(c.position_m)}
    if c.kind != "other":
        item["kind"] = c.kind
    if c.shape != "point":
        item["shape"] = c.shape
    if c.size_m is not None:
        item["size_m"] = _floats(c.size_m)
    if c.volume_m3 is not None:
        item["volume_m3"] = c.volume_m3
    if c.mount != "internal":
        item["mount"] = c.mount
    return item


def _mass(s: MappingReader) -> MassSpec:
    rows = s.items("inertia_kg_m2", None, what="3×3 matrix (3 rows of 3) in kg·m²")
    inertia = None
    if rows is not None:
        if len(rows) != 3:
            raise DesignError(
                s.field("inertia_kg_m2"), f"must be a 3×3 matrix (3 rows of 3) in kg·m², got {shown(rows)}"
            )
        inertia = tuple(
            as_vector(row, f"{s.field('inertia_kg_m2')}[{i}]", 3, "kg·m²") for i, row in enumerate(rows)
        )
    components = []
    for c in s.sections("components"):
        comp = _build(
            c.path,
            PointMass,
            name=c.text("name"),
            mass_kg=c.number("mass_kg", "kg"),
            position_m=c.vector("position_m", 3, "m"),
            kind=c.choice("kind", COMPONENT_KINDS, "other"),
            shape=c.choice("shape", COMPONENT_SHAPES, "point"),
            size_m=c.vector("size_m", 3, "m", None),
            volume_m3=c.number("volume_m3", "m³", None),
            mount=c.choice("mount", ("internal", "external"), "internal"),
        )
        c.finish(_COMPONENT_KEYS)
        components.append(comp)
    spec = _build(
        s.path,
        MassSpec,
        mass_kg=s.number("mass_kg", "kg"),
        centre_of_gravity_m=s.vector("centre_of_gravity_m", 3, "m", None),
        inertia_kg_m2=inertia,
        components=tuple(components),
    )
    s.finish(("mass_kg", "centre_of_gravity_m", "inertia_kg_m2", "components"))
    return spec


_THRUSTER_KEYS = (
    "name",
    "model",
    "mount",
    "position_m",
    "direction",
    "max_forward_n",
    "max_reverse_n",
    "time_constant_s",
    "mass_kg",
    "volume_m3",
    "propeller_diameter_m",
)


def _thruster_curves(s: MappingReader) -> tuple[CurveTable, ...]:
    """The designer's own curves: each a name, its source and its rows under the named columns."""
    curves = []
    for c in s.sections("thruster_curves"):
        columns = tuple(str(v) for v in c.items("columns", what="list of column names"))
        if columns != CURVE_COLUMNS:
            raise DesignError(
                c.field("columns"), f"must be [{', '.join(CURVE_COLUMNS)}], got {list(columns)}"
            )
        rows = []
        for k, row in enumerate(c.items("rows", what="list of rows")):
            if not isinstance(row, list):
                raise DesignError(f"{c.field('rows')}[{k}]", f"must be a row [{', '.join(CURVE_COLUMNS)}]")
            rows.append(tuple(as_number(v, f"{c.field('rows')}[{k}][{j}]", None) for j, v in enumerate(row)))
        curves.append(
            _build(c.path, CurveTable, name=c.text("name"), rows=tuple(rows), source=c.text("source", ""))
        )
        c.finish(("name", "source", "columns", "rows"))
    return tuple(curves)


def _thruster(
    s: MappingReader, supply_voltage_v: float | None = None, curves: tuple[CurveTable, ...] = ()
) -> Thruster:
    model_name = s.text("model", None)
    fill: dict[str, float] = {}
    if model_name is not None:
        entry = catalog.resolve(model_name, curves)
        if entry is None:
            known = ", ".join(
                [*sorted(catalog.CATALOG), *(f"{c.name} (this design's curve)" for c in curves)]
            )
            raise DesignError(
                s.field("model"), f"unknown thruster model {model_name!r}; known models: {known}"
            )
        fill = {"max_forward_n": entry.max_forward_n, "max_reverse_n": entry.max_reverse_n}
        if not entry.user:
            # A designer's curve gives thrust and power only: mass, volume and spin-up stay the thruster's.
            fill |= {
                "time_constant_s": entry.time_constant_s,
                "mass_kg": entry.mass_kg,
                "volume_m3": entry.volume_m3,
            }
        volts = catalog.model_voltage(entry, supply_voltage_v)
        if volts is not None and volts != entry.voltage_v:
            # A model that follows the supply takes its limits from its curve at the design's voltage.
            try:
                at = catalog.curve_at(entry, volts)
            except DesignError as err:
                raise DesignError(s.field("model"), f"{model_name}: {err.problem}") from None
            fill["max_forward_n"] = at.max_forward_n
            fill["max_reverse_n"] = at.max_reverse_n
    defaults = {"time_constant_s": 0.1, "mass_kg": 0.0, "volume_m3": 0.0}
    units = {
        "max_forward_n": "N",
        "max_reverse_n": "N",
        "time_constant_s": "s",
        "mass_kg": "kg",
        "volume_m3": "m³",
    }
    values = {}
    for key, unit in units.items():
        default = fill.get(key, defaults.get(key, MISSING))
        if default is MISSING and not s.has(key):
            raise DesignError(
                s.field(key),
                "is missing (required unless a catalog model is given; known models: "
                f"{', '.join(sorted(catalog.CATALOG))})",
            )
        values[key] = s.number(key, unit, default)
    direction = s.vector("direction", 3, "(unit vector)")
    thruster = _build(
        s.path,
        Thruster,
        name=s.text("name"),
        position_m=s.vector("position_m", 3, "m"),
        direction=direction,
        model=model_name,
        mount=s.text("mount", "external"),
        propeller_diameter_m=s.number("propeller_diameter_m", "m", None),
        **values,
    )
    s.finish(_THRUSTER_KEYS)
    return thruster


def _electrical(s: MappingReader | None) -> Electrical:
    if s is None:
        return Electrical()
    battery = None
    b = s.section("battery", None)
    if b is not None:
        battery = _build(
            b.path,
            Battery,
            name=b.text("name", "battery"),
            energy_wh=b.number("energy_wh", "Wh"),
            voltage_v=b.number("voltage_v", "V"),
            mass_kg=b.number("mass_kg", "kg"),
            volume_m3=b.number("volume_m3", "m³"),
            position_m=b.vector("position_m", 3, "m", (0.0, 0.0, 0.0)),
            mount=b.text("mount", "internal"),
        )
        b.finish(("name", "energy_wh", "voltage_v", "mass_kg", "volume_m3", "position_m", "mount"))
    electrical = _build(
        s.path,
        Electrical,
        supply_voltage_v=s.number("supply_voltage_v", "V", None),
        battery=battery,
        hotel_load_w=s.number("hotel_load_w", "W", 0.0),
    )
    s.finish(("supply_voltage_v", "battery", "hotel_load_w"))
    return electrical


_WATER_KINDS: tuple[WaterKind, ...] = ("fresh", "sea", "custom")


def _water(s: MappingReader | None) -> Water:
    if s is None:
        return Water()
    kind = s.choice("kind", _WATER_KINDS, "fresh")
    base = Water.of_kind(kind) if kind != "custom" else Water()
    water = _build(
        s.path,
        Water,
        kind=kind,
        density_kg_m3=s.number("density_kg_m3", "kg/m³", base.density_kg_m3 if kind != "custom" else MISSING),
        kinematic_viscosity_m2_s=s.number(
            "kinematic_viscosity_m2_s",
            "m²/s",
            base.kinematic_viscosity_m2_s if kind != "custom" else MISSING,
        ),
        gravity_m_s2=s.number("gravity_m_s2", "m/s²", base.gravity_m_s2),
        current_ned_m_s=s.vector("current_ned_m_s", 3, "m/s", base.current_ned_m_s),
        max_depth_m=s.number("max_depth_m", "m", base.max_depth_m),
        surface_pressure_pa=s.number("surface_pressure_pa", "Pa", base.surface_pressure_pa),
    )
    s.finish(
        (
            "kind",
            "density_kg_m3",
            "kinematic_viscosity_m2_s",
            "gravity_m_s2",
            "current_ned_m_s",
            "max_depth_m",
            "surface_pressure_pa",
        )
    )
    return water


def _coefficients(s: MappingReader | None) -> dict[str, float]:
    if s is None:
        return {}
    # Every key is a coefficient's name: Hydrodynamics refuses the names it does not know.
    return {str(key): as_number(value, s.field(str(key)), "SI units") for key, value in s.data.items()}


def _hydrodynamics(s: MappingReader | None) -> Hydrodynamics:
    if s is None:
        return Hydrodynamics()
    groups = {
        g: _coefficients(s.section(g, None)) for g in ("added_mass", "linear_damping", "quadratic_damping")
    }
    table = None
    t = s.section("lift_drag", None)
    if t is not None:
        table = _build(
            t.path,
            LiftDragTable,
            alpha_deg=t.numbers("alpha_deg", "deg"),
            lift_coefficient=t.numbers("lift_coefficient", "(dimensionless)"),
            drag_coefficient=t.numbers("drag_coefficient", "(dimensionless)"),
            reference_area_m2=t.number("reference_area_m2", "m²", None),
        )
        t.finish(("alpha_deg", "lift_coefficient", "drag_coefficient", "reference_area_m2"))
    hydro = _build(s.path, Hydrodynamics, lift_drag=table, **groups)
    s.finish(("added_mass", "linear_damping", "quadratic_damping", "lift_drag"))
    return hydro


def _analysis(s: MappingReader | None) -> AnalysisSettings:
    if s is None:
        return AnalysisSettings()
    kwargs: dict[str, Any] = {"reference_length_m": s.number("reference_length_m", "m", None)}
    speeds = s.numbers("speeds_m_s", "m/s", None, what="speeds")
    if speeds is not None:
        kwargs["speeds_m_s"] = speeds
    currents = s.numbers("currents_m_s", "m/s", None, what="currents")
    if currents is not None:
        kwargs["currents_m_s"] = currents
    settings = _build(s.path, AnalysisSettings, **kwargs)
    s.finish(("reference_length_m", "speeds_m_s", "currents_m_s"))
    return settings


_FIN_KEYS = ("name", "position_m", "plane", "span_m", "chord_m", "area_m2", "lift_slope_per_rad")
_STABILITY_KEYS = (
    "fins",
    "lift_centre_of_pressure_m",
    "lift_both_planes",
    "munk",
    "linear_damping_fade_s_m",
    "surge_drag_coefficient",
    "fin_sizing_speed_m_s",
)


def _fin(s: MappingReader) -> Fin:
    fin = _build(
        s.path,
        Fin,
        name=s.text("name"),
        position_m=s.vector("position_m", 3, "m"),
        plane=s.text("plane"),
        span_m=s.number("span_m", "m"),
        chord_m=s.number("chord_m", "m", None),
        area_m2=s.number("area_m2", "m²", None),
        lift_slope_per_rad=s.number("lift_slope_per_rad", "per rad", None),
    )
    s.finish(_FIN_KEYS)
    return fin


def _stability(s: MappingReader | None) -> StabilityInputs:
    if s is None:
        return StabilityInputs()
    fins = tuple(_fin(f) for f in s.sections("fins"))
    munk = None
    m = s.section("munk", None)
    if m is not None:
        munk = _build(
            m.path,
            MunkCoefficients,
            m_uwa_kg=m.number("M_uwa", "kg", None),
            n_uva_kg=m.number("N_uva", "kg", None),
            source=m.text("source", ""),
        )
        m.finish(("M_uwa", "N_uva", "source"))
    inputs = _build(
        s.path,
        StabilityInputs,
        fins=fins,
        lift_centre_of_pressure_m=s.vector("lift_centre_of_pressure_m", 3, "m", None),
        lift_both_planes=s.flag("lift_both_planes", False),
        munk=munk,
        linear_damping_fade_s_m=s.number("linear_damping_fade_s_m", "s/m", 0.0),
        surge_drag_coefficient=s.number("surge_drag_coefficient", "(dimensionless)", None),
        fin_sizing_speed_m_s=s.number("fin_sizing_speed_m_s", "m/s", None),
    )
    s.finish(_STABILITY_KEYS)
    return inputs


def _stability_to_dict(st: StabilityInputs) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if st.fins:
        fins = []
        for f in st.fins:
            item: dict[str, Any] = {"name": f.name, "position_m": _floats(f.position_m), "plane": f.plane}
            item["span_m"] = f.span_m
            for key in ("chord_m", "area_m2", "lift_slope_per_rad"):
                if getattr(f, key) is not None:
                    item[key] = getattr(f, key)
            fins.append(item)
        out["fins"] = fins
    if st.lift_centre_of_pressure_m is not None:
        out["lift_centre_of_pressure_m"] = _floats(st.lift_centre_of_pressure_m)
    if st.lift_both_planes:
        out["lift_both_planes"] = True
    if st.munk is not None:
        munk: dict[str, Any] = {}
        if st.munk.m_uwa_kg is not None:
            munk["M_uwa"] = st.munk.m_uwa_kg
        if st.munk.n_uva_kg is not None:
            munk["N_uva"] = st.munk.n_uva_kg
        munk["source"] = st.munk.source
        out["munk"] = munk
    if st.linear_damping_fade_s_m != 0.0:
        out["linear_damping_fade_s_m"] = st.linear_damping_fade_s_m
    for key in ("surge_drag_coefficient", "fin_sizing_speed_m_s"):
        if getattr(st, key) is not None:
            out[key] = getattr(st, key)
    return out


_TOP_KEYS = (
    "schema_version",
    "name",
    "description",
    "body_origin",
    "hull",
    "mass",
    "thrusters",
    "water",
    "hydrodynamics",
    "analysis",
    "electrical",
    "stability",
    "thruster_curves",
)


def design_from_dict(data: Any, *, base_dir: str | Path = ".", mesh_root: str | Path | None = None) -> Design:
    """Build a Design from parsed YAML data; mesh paths resolve against ``base_dir`` and, when
    ``mesh_root`` is given (an uploaded design), must lie inside it."""
    top = MappingReader(data, "")
    version = top.raw("schema_version")
    if version != SCHEMA_VERSION:
        raise DesignError(
            "schema_version",
            f"must be {SCHEMA_VERSION} (this version of AUV Studio reads schema "
            f"{SCHEMA_VERSION}), got {shown(version)}",
        )
    hull = _hull(top.section("hull"), Path(base_dir), None if mesh_root is None else Path(mesh_root))
    mass = _mass(top.section("mass"))
    electrical = _electrical(top.section("electrical", None))
    curves = _thruster_curves(top)
    thrusters = tuple(
        _thruster(t, electrical.voltage_v, curves) for t in top.sections("thrusters", required=True)
    )
    design = Design(
        name=top.text("name"),
        description=top.text("description", ""),
        body_origin=top.text("body_origin", "centre of the hull"),
        hull=hull,
        mass=mass,
        thrusters=thrusters,
        water=_water(top.section("water", None)),
        hydrodynamics=_hydrodynamics(top.section("hydrodynamics", None)),
        analysis=_analysis(top.section("analysis", None)),
        electrical=electrical,
        stability=_stability(top.section("stability", None)),
        thruster_curves=curves,
    )
    top.finish(_TOP_KEYS)
    return design


def loads(
    text: str, *, base_dir: str | Path = ".", check: bool = True, mesh_root: str | Path | None = None
) -> Design:
    """Parse a design from YAML text; with ``check`` also test it against its hull (see check_design).

    The text is read by :func:`studio.io.yaml_text.read_yaml` (bounded: no aliases, no duplicate keys).
    ``mesh_root`` confines the hull mesh path (uploads may only name meshes inside the studio's folder).
    """
    design = design_from_dict(read_yaml(text), base_dir=base_dir, mesh_root=mesh_root)
    if check:
        from studio.vehicle.checks import check_design

        check_design(design)
    return design


def load_design(path: str | Path, *, check: bool = True) -> Design:
    """Read the design file ``path``; a missing or unreadable file is a DesignError too."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise DesignError("", f"cannot read design file {shown(str(path))}: {err}") from None
    return loads(text, base_dir=path.parent, check=check)


def _floats(v: tuple[float, ...]) -> list[float]:
    return [float(x) for x in v]


def design_to_dict(design: Design, *, base_dir: str | Path | None = None) -> dict[str, Any]:
    """Return the YAML-ready dict of ``design``; mesh paths relative to ``base_dir`` when given."""
    h = design.hull
    hull: dict[str, Any] = {"shape": h.shape}
    for key in SHAPE_FIELDS[h.shape]:
        value = getattr(h, key)
        if key == "file" and base_dir is not None:
            value = os.path.relpath(value, Path(base_dir).resolve())
        hull[key] = value
    hull["centre_m"] = _floats(h.centre_m)
    m = design.mass
    mass: dict[str, Any] = {"mass_kg": m.mass_kg}
    if m.centre_of_gravity_m is not None:
        mass["centre_of_gravity_m"] = _floats(m.centre_of_gravity_m)
    if m.inertia_kg_m2 is not None:
        mass["inertia_kg_m2"] = [_floats(row) for row in m.inertia_kg_m2]
    if m.components:
        mass["components"] = [_component_dict(c) for c in m.components]
    thrusters = []
    for t in design.thrusters:
        item: dict[str, Any] = {"name": t.name}
        if t.model is not None:
            item["model"] = t.model
        if t.mount != "external":
            item["mount"] = t.mount
        item.update(
            position_m=_floats(t.position_m),
            direction=_floats(t.direction),
            max_forward_n=t.max_forward_n,
            max_reverse_n=t.max_reverse_n,
            time_constant_s=t.time_constant_s,
            mass_kg=t.mass_kg,
            volume_m3=t.volume_m3,
        )
        if t.propeller_diameter_m is not None:
            item["propeller_diameter_m"] = t.propeller_diameter_m
        thrusters.append(item)
    w = design.water
    water = {
        "kind": w.kind,
        "density_kg_m3": w.density_kg_m3,
        "kinematic_viscosity_m2_s": w.kinematic_viscosity_m2_s,
        "gravity_m_s2": w.gravity_m_s2,
        "current_ned_m_s": _floats(w.current_ned_m_s),
        "max_depth_m": w.max_depth_m,
        "surface_pressure_pa": w.surface_pressure_pa,
    }
    hd = design.hydrodynamics
    hydro: dict[str, Any] = {}
    for group in ("added_mass", "linear_damping", "quadratic_damping"):
        if getattr(hd, group):
            hydro[group] = {k: float(v) for k, v in getattr(hd, group).items()}
    if hd.lift_drag is not None:
        t = hd.lift_drag
        lift_drag: dict[str, Any] = {
            "alpha_deg": _floats(t.alpha_deg),
            "lift_coefficient": _floats(t.lift_coefficient),
            "drag_coefficient": _floats(t.drag_coefficient),
        }
        if t.reference_area_m2 is not None:
            lift_drag["reference_area_m2"] = t.reference_area_m2
        hydro["lift_drag"] = lift_drag
    a = design.analysis
    analysis: dict[str, Any] = {"speeds_m_s": _floats(a.speeds_m_s)}
    if a.reference_length_m is not None:
        analysis["reference_length_m"] = a.reference_length_m
    if a.currents_m_s != AnalysisSettings().currents_m_s:
        analysis["currents_m_s"] = _floats(a.currents_m_s)
    out: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "name": design.name,
        "description": design.description,
        "body_origin": design.body_origin,
        "hull": hull,
        "mass": mass,
        "thrusters": thrusters,
        "water": water,
    }
    if hydro:
        out["hydrodynamics"] = hydro
    out["analysis"] = analysis
    e = design.electrical
    if e != Electrical():
        electrical: dict[str, Any] = {}
        if e.supply_voltage_v is not None:
            electrical["supply_voltage_v"] = e.supply_voltage_v
        if e.battery is not None:
            b = e.battery
            electrical["battery"] = {
                "name": b.name,
                "energy_wh": b.energy_wh,
                "voltage_v": b.voltage_v,
                "mass_kg": b.mass_kg,
                "volume_m3": b.volume_m3,
                "position_m": _floats(b.position_m),
                "mount": b.mount,
            }
        electrical["hotel_load_w"] = e.hotel_load_w
        out["electrical"] = electrical
    stability = _stability_to_dict(design.stability)
    if stability:
        out["stability"] = stability
    if design.thruster_curves:
        out["thruster_curves"] = [
            {
                "name": c.name,
                "source": c.source,
                "columns": list(CURVE_COLUMNS),
                "rows": [list(r) for r in c.rows],
            }
            for c in design.thruster_curves
        ]
    return out


#: The units line every written design carries under its name.
UNITS_COMMENT = (
    "Units: SI (m, kg, s, N, N·m, Pa). Frames: body x forward, y starboard, z down; earth NED.\n"
    "Every field is described in docs/design-schema.md."
)


def header_comment(path: str | Path) -> str | None:
    """Return the comment block at the top of a design file (its ``#`` lines before the first key), or None.

    The studio writes it back when it autosaves to a designer's own file, so the sources and notes a
    preset carries in its header survive editing.
    """
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    head = []
    for line in lines:
        if line.startswith("#") or (head and not line.strip()):
            head.append(line)
        else:
            break
    while head and not head[-1].strip():
        head.pop()
    return "\n".join(head) + "\n" if head else None


def _default_header(design: Design) -> str:
    lines = [design.name, *design.description.splitlines(), "", *UNITS_COMMENT.splitlines()]
    return "".join(f"# {line}".rstrip() + "\n" for line in lines)


def _commented(text: str) -> str:
    """Return ``text`` with every line a YAML comment (a newline in a description can inject no YAML)."""
    return "".join(
        (line if line.startswith("#") else f"# {line}").rstrip() + "\n" for line in text.splitlines()
    )


def dumps(
    design: Design,
    *,
    base_dir: str | Path | None = None,
    derived: dict[str, Any] | None = None,
    header: str | None = None,
) -> str:
    """Return the YAML text of ``design``, written as a person writes it.

    A comment header comes first: ``header`` when given (every line commented), else the design's name,
    its description and the units convention. Keys follow the schema's order; vectors and matrix rows are
    written inline (``[0.1, 0.15, 0.0]``). ``derived`` (analysis figures) is written after the design as
    a clearly marked comment block, so the file stays a design and nothing derived is ever read back.
    """
    body = yaml.dump(
        design_to_dict(design, base_dir=base_dir),
        Dumper=_DUMPER,
        sort_keys=False,
        allow_unicode=True,
        width=110,
    )
    text = _commented(header) if header is not None else _default_header(design)
    text += body
    if derived:
        lines = yaml.safe_dump(derived, sort_keys=False, allow_unicode=True).splitlines()
        text += "# --- derived (informational; recomputed from the design above, ignored on load) ---\n"
        text += "".join(f"# {line}\n" for line in lines)
    return text


def save_design(
    design: Design, path: str | Path, *, derived: dict[str, Any] | None = None, header: str | None = None
) -> None:
    """Write ``design`` to ``path`` (atomically: a failed write never leaves half a file)."""
    path = Path(path)
    text = dumps(design, base_dir=path.parent, derived=derived, header=header)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)

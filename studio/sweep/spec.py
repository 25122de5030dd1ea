"""Design sweeps, the spec: the base design and the variables to vary, read from a mapping.

A sweep spec (``docs/sweep.md``) names a base design (a preset or a design file) and the variables to
vary: any numeric field of the design file by its path (``hull.length_m``, ``thrusters[2].position_m[0]``),
the angle the named thrusters are turned by about a body axis, and how many of the base design's thrusters
are kept. ``mode: grid`` takes the cartesian product of the variables' values (row-major: the last variable
varies fastest); ``mode: random`` draws ``samples`` variants with ``numpy.random.default_rng(seed)``.
``load_sweep_spec`` reads a spec file through ``studio.io.yaml_text`` (the one YAML reader).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from studio.errors import DesignError, shown
from studio.io.design_yaml import design_to_dict, load_design
from studio.io.mapping import MappingReader, as_number, as_whole, described, is_number, join_path
from studio.io.presets import preset_path
from studio.io.yaml_text import read_yaml_file
from studio.sweep.metrics import METRIC_COLUMNS
from studio.vehicle.design import Design

__all__ = [
    "MAX_VARIANTS",
    "SweepRange",
    "SweepSpec",
    "SweepVariable",
    "Variant",
    "load_sweep_spec",
    "sweep_spec_from_dict",
]

SweepMode = Literal["grid", "random"]
VariableKind = Literal["field", "thruster_angle", "thruster_count"]
Axis = Literal["x", "y", "z"]

MODES: tuple[SweepMode, ...] = ("grid", "random")
KINDS: tuple[VariableKind, ...] = ("field", "thruster_angle", "thruster_count")
AXES: tuple[Axis, ...] = ("x", "y", "z")
#: A sweep larger than this is taken for a mistake (a range with far too many steps).
MAX_VARIANTS = 100_000
_RESERVED = ("variant", "error", *METRIC_COLUMNS)


# ----------------------------------------------------------------------------------------------------
# The spec.


@dataclass(frozen=True)
class SweepRange:
    """Values from ``min`` to ``max``: ``steps`` evenly spaced ones in a grid, uniform draws in random mode."""

    min: float
    max: float
    steps: int | None = None


@dataclass(frozen=True)
class SweepVariable:
    """One swept quantity and its values (or range), in its unit: the field's own, degrees for
    ``thruster_angle``, a whole number of thrusters for ``thruster_count``.

    ``field``: set the numeric value at ``path`` of the design data (``field`` is the path as written).
    ``thruster_angle``: turn the direction of each of ``thrusters`` about body axis ``axis`` by the angle
    (right-handed); with ``mirror`` a thruster with y < 0 is turned by the opposite angle, which keeps a
    port/starboard-symmetric layout symmetric for axes x and z. ``thruster_count``: keep the first N
    thrusters of the design (after the other variables are applied).
    """

    kind: VariableKind
    name: str
    """The variable's CSV column."""
    values: tuple[float, ...] | None = None
    value_range: SweepRange | None = None
    field: str | None = None
    path: tuple[str | int, ...] = ()
    thrusters: tuple[str, ...] = ()
    axis: Axis | None = None
    mirror: bool = False

    @property
    def span(self) -> SweepRange:
        """Return the range of a variable given by one (not by a list of values)."""
        if self.value_range is None:
            raise ValueError(f"variable {self.name} is given by values, not by a range")
        return self.value_range

    def grid_values(self) -> tuple[float | int, ...]:
        """Return the values a grid takes: the explicit ones, or the range's evenly spaced steps."""
        if self.values is not None:
            return self.values
        r = self.span
        if self.kind == "thruster_count":
            return tuple(range(int(r.min), int(r.max) + 1))
        if r.steps is None:
            raise ValueError(f"variable {self.name}: a grid range needs its number of steps")
        return tuple(float(v) for v in np.linspace(r.min, r.max, r.steps))

    def sample(self, rng: np.random.Generator, n: int) -> list[float | int]:
        """Return ``n`` random values: uniform picks from the list, or uniform draws from the range."""
        if self.values is not None:
            return [self.values[int(i)] for i in rng.integers(0, len(self.values), size=n)]
        r = self.span
        if self.kind == "thruster_count":
            return [int(v) for v in rng.integers(int(r.min), int(r.max) + 1, size=n)]
        return [float(v) for v in rng.uniform(r.min, r.max, size=n)]

    def describe(self) -> str:
        """Return what the variable does and over which values, in words."""
        unit = {"thruster_angle": " deg", "thruster_count": " thrusters"}.get(self.kind, "")
        if self.values is not None:
            span = ", ".join(f"{v:g}" for v in self.values) + unit
        elif self.span.steps is not None:
            r = self.span
            span = f"{r.min:g} … {r.max:g}{unit} in {r.steps} steps"
        else:
            r = self.span
            span = f"{r.min:g} … {r.max:g}{unit}"
        if self.kind == "field":
            what = f"field {self.field}"
        elif self.kind == "thruster_angle":
            what = f"turn {', '.join(self.thrusters)} about {self.axis}" + (
                " (opposite angle where y < 0)" if self.mirror else ""
            )
        else:
            what = "keep the first N thrusters"
        return f"{what}: {span}"


@dataclass(frozen=True)
class SweepSpec:
    """A design sweep: the base design, how variants are chosen, and the variables (``docs/sweep.md``)."""

    base: str
    """The base as the spec names it: a preset name or a design file path."""
    base_design: Design
    mode: SweepMode
    variables: tuple[SweepVariable, ...]
    samples: int | None = None
    """Random mode: how many variants to draw."""
    seed: int | None = None
    """Random mode: the generator's seed; the same seed gives the same variants."""
    name: str = ""
    description: str = ""

    @property
    def variable_names(self) -> tuple[str, ...]:
        """Return the variables' column names, in spec order."""
        return tuple(v.name for v in self.variables)

    @property
    def draws(self) -> int:
        """Return how many variants random mode draws (``samples``)."""
        if self.samples is None:
            raise ValueError("a grid sweep draws no samples; it takes every combination")
        return self.samples

    @property
    def n_variants(self) -> int:
        """Return how many variants the sweep evaluates."""
        if self.mode == "random":
            return self.draws
        return math.prod(len(v.grid_values()) for v in self.variables)

    @property
    def title(self) -> str:
        """Return the sweep's name, or one made from the base design's."""
        return self.name or f"sweep of {self.base_design.name}"


@dataclass(frozen=True)
class Variant:
    """One candidate of a sweep: its number and the value of each spec variable (spec order)."""

    index: int
    values: tuple[float | int, ...]


_SEGMENT = re.compile(r"([^.\[\]\s]+)((?:\[\d+\])*)")


def _parse_path(text: Any, where: str) -> tuple[str | int, ...]:
    """Split ``hull.length_m`` / ``thrusters[2].position_m[0]`` into keys and indices."""
    if not isinstance(text, str) or not text.strip():
        raise DesignError(where, f"must be a field path such as hull.length_m, got {described(text)}")
    out: list[str | int] = []
    for part in text.strip().split("."):
        m = _SEGMENT.fullmatch(part)
        if m is None:
            raise DesignError(
                where,
                f"{shown(text)} is not a field path: write keys joined by dots with [i] indices, "
                "e.g. hull.length_m or thrusters[2].position_m[0]",
            )
        out.append(m.group(1))
        out.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return tuple(out)


def _path_text(path: Sequence[str | int]) -> str:
    text = ""
    for p in path:
        text = join_path(text, p)
    return text


def _resolve(data: Any, path: tuple[str | int, ...], where: str) -> float:
    """Return the number at ``path`` of the design data; DesignError says where the path goes wrong."""
    node = data
    for depth, key in enumerate(path):
        here = _path_text(path[:depth]) or "the design"
        if isinstance(key, int):
            if not isinstance(node, list):
                raise DesignError(where, f"{here} is {described(node)}, not a list: [{key}] does not apply")
            if key >= len(node):
                raise DesignError(where, f"{here} has {len(node)} item(s); index [{key}] is out of range")
            node = node[key]
        else:
            if not isinstance(node, dict):
                raise DesignError(where, f"{here} is {described(node)}, not a mapping: .{key} does not apply")
            if key not in node:
                raise DesignError(
                    where,
                    f"{here} has no key {shown(key)} (it has {', '.join(map(str, node))}); a swept "
                    "field must be given in the base design",
                )
            node = node[key]
    if not is_number(node):
        raise DesignError(
            where,
            f"{_path_text(path)} holds {described(node)}, not a number; only numeric fields can be swept",
        )
    return float(node)


def _values(
    r: MappingReader, key: str, *, whole: bool, low: int | None = None, high: int | None = None
) -> tuple[float, ...] | tuple[int, ...]:
    where = r.field(key)
    raw = r.items(key, what="list of values")
    if not raw:
        raise DesignError(where, "needs at least one value")
    if whole:
        return tuple(as_whole(v, f"{where}[{i}]", low=low, high=high) for i, v in enumerate(raw))
    return tuple(as_number(v, f"{where}[{i}]") for i, v in enumerate(raw))


def _range(
    r: MappingReader, key: str, mode: str, *, whole: bool, low: int | None = None, high: int | None = None
) -> SweepRange:
    s = r.section(key)
    if whole:
        s.finish(("min", "max"))
        lo, hi = s.whole("min", low=low), s.whole("max", low=low)
        if high is not None and hi > high:
            raise DesignError(s.field("max"), f"must be ≤ {high} (the base design's thrusters), got {hi}")
        if hi < lo:
            raise DesignError(s.field("max"), f"must be ≥ min ({lo}), got {hi}")
        return SweepRange(float(lo), float(hi))
    s.finish(("min", "max", "steps"))
    lo, hi = s.number("min"), s.number("max")
    if hi <= lo:
        raise DesignError(
            s.field("max"), f"must exceed min ({lo:g}), got {hi:g}; for one value give values: [{lo:g}]"
        )
    if mode == "grid":
        if not s.has("steps"):
            raise DesignError(s.field("steps"), "is missing: a grid needs the number of evenly spaced values")
        return SweepRange(lo, hi, s.whole("steps", low=2))
    if s.has("steps"):
        raise DesignError(
            s.field("steps"), "applies to grid mode only; random mode draws uniformly from [min, max]"
        )
    return SweepRange(lo, hi)


def _thruster_names(r: MappingReader, base: dict[str, Any]) -> tuple[str, ...]:
    """Return the thruster names a thruster_angle variable turns, each one of the base design's, once."""
    names = [t["name"] for t in base["thrusters"]]
    raw = r.raw("thrusters", None)
    if not isinstance(raw, list) or not raw:
        raise DesignError(
            r.field("thrusters"),
            f"must be a non-empty list of thruster names (the base design has "
            f"{', '.join(names)}), got {described(raw)}",
        )
    for i, n in enumerate(raw):
        if n not in names:
            raise DesignError(
                f"{r.field('thrusters')}[{i}]",
                f"names no thruster of the base design: {shown(n)} (it has {', '.join(names)})",
            )
        if n in raw[:i]:
            raise DesignError(f"{r.field('thrusters')}[{i}]", f"lists {shown(n)} twice")
    return tuple(raw)


def _variable(r: MappingReader, mode: str, base: dict[str, Any]) -> SweepVariable:
    var_kind = r.choice("kind", KINDS, "field")
    n_thrusters = len(base["thrusters"])
    extra: dict[str, Any]
    if var_kind == "field":
        r.finish(("kind", "name", "field", "values", "range"))
        if not r.has("field"):
            raise DesignError(
                r.field("field"), "is missing: name the design field to sweep, e.g. hull.length_m"
            )
        path = _parse_path(r.raw("field"), r.field("field"))
        _resolve(base, path, r.field("field"))
        extra = {"field": _path_text(path), "path": path}
        default_name = _path_text(path)
        values_key, range_key, whole = "values", "range", False
    elif var_kind == "thruster_angle":
        r.finish(("kind", "name", "thrusters", "axis", "mirror", "values_deg", "range_deg"))
        thrusters = _thruster_names(r, base)
        axis = r.raw("axis", None)
        if axis not in AXES:
            raise DesignError(
                r.field("axis"), f"must be one of {', '.join(AXES)} (a body axis), got {shown(axis)}"
            )
        mirror = r.flag("mirror", False)
        if mirror and axis == "y":
            raise DesignError(
                r.field("mirror"),
                "a turn about y already keeps port/starboard symmetry; mirror "
                "(the opposite angle where y < 0) applies to axes x and z",
            )
        extra = {"thrusters": thrusters, "axis": axis, "mirror": mirror}
        default_name = f"angle_{axis}_deg"
        values_key, range_key, whole = "values_deg", "range_deg", False
    else:
        r.finish(("kind", "name", "values", "range"))
        extra = {}
        default_name = "thruster_count"
        values_key, range_key, whole = "values", "range", True
    given = [k for k in (values_key, range_key) if r.has(k)]
    if len(given) != 1:
        raise DesignError(
            r.field(values_key),
            f"give exactly one of {values_key} (a list) or {range_key} "
            f"(min, max{', steps' if mode == 'grid' and not whole else ''})"
            + ("; got both" if len(given) == 2 else ""),
        )
    limits = {"low": 1, "high": n_thrusters} if whole else {}
    if given[0] == values_key:
        extra["values"] = _values(r, values_key, whole=whole, **limits)
    else:
        extra["value_range"] = _range(r, range_key, mode, whole=whole, **limits)
    name = r.text("name", default_name, nonempty=True)
    if name in _RESERVED:
        raise DesignError(
            r.field("name") if r.has("name") else r.path,
            f"column name {shown(name)} is taken by a result column; give the variable another name",
        )
    return SweepVariable(kind=var_kind, name=name, **extra)


_TOP_KEYS = ("name", "description", "base", "mode", "samples", "seed", "variables")


def _base(value: Any, base_dir: Path) -> Design:
    if not isinstance(value, str) or not value.strip():
        raise DesignError(
            "base",
            f"must name a preset (e.g. paper-oval-hover) or a design file, got {described(value)}",
        )
    if value.endswith((".yaml", ".yml")):
        path = base_dir / value
    else:
        try:
            path = preset_path(value)
        except DesignError as err:
            raise DesignError("base", f"{err.problem}; a design file's name ends in .yaml") from None
    try:
        return load_design(path)
    except DesignError as err:
        raise DesignError("base", f"design {shown(str(path))} is not valid: {err}") from None


def sweep_spec_from_dict(data: Any, base_dir: str | Path = ".") -> SweepSpec:
    """Build a SweepSpec from parsed YAML data; a base design file resolves against ``base_dir``.

    Raises DesignError naming the field path (``variables[2].values``) for anything that does not fit.
    """
    top = MappingReader(data, "")
    top.finish(_TOP_KEYS)
    if not top.has("base"):
        raise DesignError("base", "is missing: name a preset (e.g. paper-oval-hover) or a design file")
    base_name = top.raw("base")
    design = _base(base_name, Path(base_dir))
    mode = top.choice("mode", MODES, "grid")
    samples = seed = None
    if mode == "random":
        if not top.has("samples"):
            raise DesignError("samples", "is missing: random mode needs the number of variants to draw")
        samples = top.whole("samples", low=1, high=MAX_VARIANTS)
        seed = top.whole("seed", 0, low=0)
    else:
        for key in ("samples", "seed"):
            if top.has(key):
                raise DesignError(
                    key, "applies to random mode only (mode: random); a grid takes every combination"
                )
    raw = top.raw("variables", None)
    if not isinstance(raw, list) or not raw:
        raise DesignError("variables", f"must be a non-empty list of variables, got {described(raw)}")
    base = design_to_dict(design)
    variables = tuple(_variable(r, mode, base) for r in top.sections("variables"))
    seen: dict[str, int] = {}
    counts = 0
    for i, v in enumerate(variables):
        if v.name in seen:
            raise DesignError(
                f"variables[{i}].name",
                f"column {shown(v.name)} is also variables[{seen[v.name]}]'s; give one of them a distinct name",
            )
        seen[v.name] = i
        if v.kind == "thruster_count":
            counts += 1
            if counts > 1:
                raise DesignError(f"variables[{i}].kind", "only one thruster_count variable may be given")
    spec = SweepSpec(
        base=base_name,
        base_design=design,
        mode=mode,
        variables=variables,
        samples=samples,
        seed=seed,
        name=top.text("name", ""),
        description=top.text("description", ""),
    )
    if spec.n_variants > MAX_VARIANTS:
        raise DesignError(
            "variables",
            f"the grid has {spec.n_variants} variants, more than {MAX_VARIANTS}; use fewer "
            "steps or mode: random",
        )
    return spec


def load_sweep_spec(path: str | Path) -> SweepSpec:
    """Read the sweep spec file ``path`` (through the bounded YAML reader); a missing file or invalid
    YAML is a DesignError too. A base design file in it resolves against the spec's folder."""
    path = Path(path)
    return sweep_spec_from_dict(read_yaml_file(path, what="sweep spec"), path.parent)

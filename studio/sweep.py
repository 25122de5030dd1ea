"""Design sweeps: evaluate a grid or a random sample of variants of one design, in parallel or serially.

A sweep spec (``docs/sweep.md``) names a base design (a preset or a design file) and the variables to
vary: any numeric field of the design file by its path (``hull.length_m``, ``thrusters[2].position_m[0]``),
the angle the named thrusters are turned by about a body axis, and how many of the base design's thrusters
are kept. ``mode: grid`` takes the cartesian product of the variables' values (row-major: the last variable
varies fastest); ``mode: random`` draws ``samples`` variants with ``numpy.random.default_rng(seed)``.

Every variant is made by editing the base design's YAML data (the design as ``dumps`` writes it, every
field explicit) and reading it back through the normal loader and hull checks, so a variant is validated
exactly like a designer's file: an invalid one (a thruster swallowed by a grown hull, a mass below what it
carries) becomes a row whose ``error`` names the field, not a crash. Each valid variant is scored by
``studio.analysis.analyze`` and reduced to one row of figures (rank, lost DoF, conditioning, the twelve
signed capacities, buoyancy, BG, thrust–drag offsets, the N−1 check, mass, volume).

Variants are scored through :class:`studio.parallel.Evaluator` (serially, on a local Dask cluster or on
the designer's own) by one pure module-level function, ``evaluate_variant``; each variant is scored on its
own, so the rows do not depend on where or in which batch a variant ran.
"""

from __future__ import annotations


import copy
import dataclasses
import csv
import io
import itertools
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml

from studio.analysis import NEUTRAL_TOLERANCE, Analysis, analyze
from studio.design import Design
from studio.errors import DesignError
from studio.io.design_yaml import design_from_dict, design_to_dict, load_design
from studio.parallel import SERIAL, Evaluator
from studio.physics.allocation import DOF_NAMES
from studio.presets import preset_path

__all__ = [
    "KEY_METRICS",
    "MAX_VARIANTS",
    "METRIC_COLUMNS",
    "KeyMetric",
    "SweepRange",
    "SweepResult",
    "SweepSpec",
    "SweepVariable",
    "Variant",
    "evaluate_variant",
    "pinned_base",
    "load_sweep_spec",
    "run_sweep",
    "sweep_spec_from_dict",
    "variant_design",
    "variant_metrics",
    "variants",
]

SweepMode = Literal["grid", "random"]
VariableKind = Literal["field", "thruster_angle", "thruster_count"]
Axis = Literal["x", "y", "z"]

MODES: tuple[str, ...] = ("grid", "random")
KINDS: tuple[str, ...] = ("field", "thruster_angle", "thruster_count")
AXES: tuple[str, ...] = ("x", "y", "z")
#: A sweep larger than this is taken for a mistake (a range with far too many steps).
MAX_VARIANTS = 100_000
#: Variants are sent to the evaluator in about this many batches, with a progress report after each ...
PROGRESS_BATCHES = 20
#: ... but a cluster gets at least this many variants per worker a batch: each batch costs a round trip
#: of some 30 ms (scheduling, gathering), a variant 3–30 ms, so smaller batches would mostly wait.
CLUSTER_BATCH_PER_WORKER = 64

_FORCE_UNIT = ("n", "n", "n", "nm", "nm", "nm")
#: The figures of one variant, in CSV order (units in the names: n = N, nm = N·m, m, kg, m3 = m³).
METRIC_COLUMNS: tuple[str, ...] = (
    "thrusters",
    "rank",
    "lost_dofs",
    "condition_number",
    "sigma_min",
    *(f"capacity_{dof}_{sign}_{_FORCE_UNIT[k]}" for k, dof in enumerate(DOF_NAMES) for sign in ("pos", "neg")),
    "worst_force_capacity_n",
    "worst_moment_capacity_nm",
    "net_buoyancy_n",
    "neutral",
    "bg_m",
    *(f"thrust_drag_offset_{dof}_m" for dof in DOF_NAMES[:3]),
    "worst_n_minus_one_ratio",
    "mass_kg",
    "displaced_volume_m3",
)
_RESERVED = ("variant", "error", *METRIC_COLUMNS)


@dataclass(frozen=True)
class KeyMetric:
    """A figure the summary and the report rank variants by: higher or lower is better (of |value| if
    ``absolute``)."""

    column: str
    label: str
    unit: str
    better: Literal["higher", "lower"]
    absolute: bool = False

    @property
    def criterion(self) -> str:
        """Return which value is best, in words."""
        if self.absolute:
            return "nearest 0"
        return "highest" if self.better == "higher" else "lowest"

    def key(self, value: Any) -> float | None:
        """Return the number to rank ``value`` by (larger is better), or None if it cannot be ranked."""
        if value is None or isinstance(value, (bool, str)) or not math.isfinite(value):
            return None
        v = abs(value) if self.absolute else float(value)
        # Figures equal to round-off (a capacity the swept field does not touch) tie, and the earlier
        # variant wins, rather than whichever the last bit favours.
        v = float(f"{v:.10g}")
        return v if self.better == "higher" else -v


KEY_METRICS: tuple[KeyMetric, ...] = (
    KeyMetric("worst_force_capacity_n", "worst force capacity", "N", "higher"),
    KeyMetric("worst_moment_capacity_nm", "worst moment capacity", "N·m", "higher"),
    KeyMetric("sigma_min", "σ_min (scaled)", "", "higher"),
    KeyMetric("condition_number", "condition number", "", "lower"),
    KeyMetric("worst_n_minus_one_ratio", "worst N−1 capacity ratio", "", "higher"),
    KeyMetric("net_buoyancy_n", "net buoyancy B − W", "N", "lower", absolute=True),
    KeyMetric("bg_m", "BG (CG below CB)", "m", "higher"),
)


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

    def grid_values(self) -> tuple[float | int, ...]:
        """Return the values a grid takes: the explicit ones, or the range's evenly spaced steps."""
        if self.values is not None:
            return self.values
        r = self.value_range
        if self.kind == "thruster_count":
            return tuple(range(int(r.min), int(r.max) + 1))
        return tuple(float(v) for v in np.linspace(r.min, r.max, r.steps))

    def sample(self, rng: np.random.Generator, n: int) -> list[float | int]:
        """Return ``n`` random values: uniform picks from the list, or uniform draws from the range."""
        if self.values is not None:
            return [self.values[int(i)] for i in rng.integers(0, len(self.values), size=n)]
        r = self.value_range
        if self.kind == "thruster_count":
            return [int(v) for v in rng.integers(int(r.min), int(r.max) + 1, size=n)]
        return [float(v) for v in rng.uniform(r.min, r.max, size=n)]

    def describe(self) -> str:
        """Return what the variable does and over which values, in words."""
        unit = {"thruster_angle": " deg", "thruster_count": " thrusters"}.get(self.kind, "")
        if self.values is not None:
            span = ", ".join(f"{v:g}" for v in self.values) + unit
        elif self.value_range.steps is not None:
            r = self.value_range
            span = f"{r.min:g} … {r.max:g}{unit} in {r.steps} steps"
        else:
            r = self.value_range
            span = f"{r.min:g} … {r.max:g}{unit}"
        if self.kind == "field":
            what = f"field {self.field}"
        elif self.kind == "thruster_angle":
            what = (f"turn {', '.join(self.thrusters)} about {self.axis}"
                    + (" (opposite angle where y < 0)" if self.mirror else ""))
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
    def n_variants(self) -> int:
        """Return how many variants the sweep evaluates."""
        if self.mode == "random":
            return int(self.samples)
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


def _kind(value: Any) -> str:
    return {dict: "a mapping", list: "a list", str: "text", bool: "true/false", type(None): "nothing"}.get(
        type(value), type(value).__name__
    )


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _parse_path(text: Any, where: str) -> tuple[str | int, ...]:
    """Split ``hull.length_m`` / ``thrusters[2].position_m[0]`` into keys and indices."""
    if not isinstance(text, str) or not text.strip():
        raise DesignError(where, f"must be a field path such as hull.length_m, got {_kind(text)} {text!r}")
    out: list[str | int] = []
    for part in text.strip().split("."):
        m = _SEGMENT.fullmatch(part)
        if m is None:
            raise DesignError(where, f"{text!r} is not a field path: write keys joined by dots with [i] indices, "
                              "e.g. hull.length_m or thrusters[2].position_m[0]")
        out.append(m.group(1))
        out.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return tuple(out)


def _path_text(path: Sequence[str | int]) -> str:
    text = ""
    for p in path:
        text += f"[{p}]" if isinstance(p, int) else (f".{p}" if text else p)
    return text


def _resolve(data: Any, path: tuple[str | int, ...], where: str) -> float:
    """Return the number at ``path`` of the design data; DesignError says where the path goes wrong."""
    node = data
    for depth, key in enumerate(path):
        here = _path_text(path[:depth]) or "the design"
        if isinstance(key, int):
            if not isinstance(node, list):
                raise DesignError(where, f"{here} is {_kind(node)}, not a list: [{key}] does not apply")
            if key >= len(node):
                raise DesignError(where, f"{here} has {len(node)} item(s); index [{key}] is out of range")
            node = node[key]
        else:
            if not isinstance(node, dict):
                raise DesignError(where, f"{here} is {_kind(node)}, not a mapping: .{key} does not apply")
            if key not in node:
                raise DesignError(where, f"{here} has no key {key!r} (it has {', '.join(map(str, node))}); a swept "
                                  "field must be given in the base design")
            node = node[key]
    if not _is_number(node):
        raise DesignError(where, f"{_path_text(path)} holds {_kind(node)} {node!r}, not a number; only numeric "
                          "fields can be swept")
    return float(node)


class _Reader:
    """A spec mapping being read: typed getters that name the field, and an unknown-key check."""

    def __init__(self, data: Any, path: str) -> None:
        if not isinstance(data, dict):
            raise DesignError(path, f"must be a mapping of keys to values, got {_kind(data)}")
        self.data = data
        self.path = path

    def field(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def has(self, key: str) -> bool:
        return key in self.data

    def finish(self, allowed: Sequence[str]) -> None:
        for key in self.data:
            if key not in allowed:
                raise DesignError(self.field(str(key)), f"unknown key; allowed here: {', '.join(allowed)}")

    def number(self, key: str) -> float:
        value = self.data.get(key)
        if not _is_number(value) or not math.isfinite(value):
            raise DesignError(self.field(key), f"must be a finite number, got {_kind(value)} {value!r}")
        return float(value)

    def whole(self, key: str, low: int) -> int:
        value = self.data.get(key)
        if not isinstance(value, int) or isinstance(value, bool):
            raise DesignError(self.field(key), f"must be a whole number, got {_kind(value)} {value!r}")
        if value < low:
            raise DesignError(self.field(key), f"must be ≥ {low}, got {value}")
        return value

    def text(self, key: str, default: str | None = None) -> str:
        if key not in self.data and default is not None:
            return default
        value = self.data.get(key)
        if not isinstance(value, str) or (default is None and not value.strip()):
            raise DesignError(self.field(key), f"must be text, got {_kind(value)} {value!r}")
        return value


def _values(r: _Reader, key: str, *, whole: bool, low: int | None = None, high: int | None = None) -> tuple:
    raw = r.data[key]
    where = r.field(key)
    if not isinstance(raw, list):
        raise DesignError(where, f"must be a list of values, got {_kind(raw)} {raw!r}")
    if not raw:
        raise DesignError(where, "needs at least one value")
    out = []
    for i, v in enumerate(raw):
        if whole:
            if not isinstance(v, int) or isinstance(v, bool):
                raise DesignError(f"{where}[{i}]", f"must be a whole number, got {_kind(v)} {v!r}")
            if not low <= v <= high:
                raise DesignError(f"{where}[{i}]", f"must be within {low} … {high}, got {v}")
            out.append(int(v))
        else:
            if not _is_number(v) or not math.isfinite(v):
                raise DesignError(f"{where}[{i}]", f"must be a finite number, got {_kind(v)} {v!r}")
            out.append(float(v))
    return tuple(out)


def _range(r: _Reader, key: str, mode: str, *, whole: bool, low: int | None = None,
           high: int | None = None) -> SweepRange:
    s = _Reader(r.data[key], r.field(key))
    if whole:
        s.finish(("min", "max"))
        lo, hi = s.whole("min", low), s.whole("max", low)
        if hi > high:
            raise DesignError(s.field("max"), f"must be ≤ {high} (the base design's thrusters), got {hi}")
        if hi < lo:
            raise DesignError(s.field("max"), f"must be ≥ min ({lo}), got {hi}")
        return SweepRange(float(lo), float(hi))
    s.finish(("min", "max", "steps"))
    for k in ("min", "max"):
        if not s.has(k):
            raise DesignError(s.field(k), "is missing (required)")
    lo, hi = s.number("min"), s.number("max")
    if hi <= lo:
        raise DesignError(s.field("max"), f"must exceed min ({lo:g}), got {hi:g}; for one value give values: [{lo:g}]")
    if mode == "grid":
        if not s.has("steps"):
            raise DesignError(s.field("steps"), "is missing: a grid needs the number of evenly spaced values")
        return SweepRange(lo, hi, s.whole("steps", 2))
    if s.has("steps"):
        raise DesignError(s.field("steps"), "applies to grid mode only; random mode draws uniformly from [min, max]")
    return SweepRange(lo, hi)


def _variable(data: Any, where: str, mode: str, base: dict[str, Any]) -> SweepVariable:
    r = _Reader(data, where)
    kind = r.text("kind", "field")
    if kind not in KINDS:
        raise DesignError(r.field("kind"), f"must be one of {', '.join(KINDS)}, got {kind!r}")
    n_thrusters = len(base["thrusters"])
    if kind == "field":
        r.finish(("kind", "name", "field", "values", "range"))
        if not r.has("field"):
            raise DesignError(r.field("field"), "is missing: name the design field to sweep, e.g. hull.length_m")
        path = _parse_path(r.data["field"], r.field("field"))
        _resolve(base, path, r.field("field"))
        extra: dict[str, Any] = {"field": _path_text(path), "path": path}
        default_name = _path_text(path)
        values_key, range_key, whole = "values", "range", False
    elif kind == "thruster_angle":
        r.finish(("kind", "name", "thrusters", "axis", "mirror", "values_deg", "range_deg"))
        names = [t["name"] for t in base["thrusters"]]
        raw = r.data.get("thrusters")
        if not isinstance(raw, list) or not raw:
            raise DesignError(r.field("thrusters"), f"must be a non-empty list of thruster names (the base design has "
                              f"{', '.join(names)}), got {_kind(raw)} {raw!r}")
        for i, n in enumerate(raw):
            if n not in names:
                raise DesignError(f"{r.field('thrusters')}[{i}]", f"names no thruster of the base design: {n!r} "
                                  f"(it has {', '.join(names)})")
            if n in raw[:i]:
                raise DesignError(f"{r.field('thrusters')}[{i}]", f"lists {n!r} twice")
        axis = r.data.get("axis")
        if axis not in AXES:
            raise DesignError(r.field("axis"), f"must be one of {', '.join(AXES)} (a body axis), got {axis!r}")
        mirror = r.data.get("mirror", False)
        if not isinstance(mirror, bool):
            raise DesignError(r.field("mirror"), f"must be true or false, got {_kind(mirror)} {mirror!r}")
        if mirror and axis == "y":
            raise DesignError(r.field("mirror"), "a turn about y already keeps port/starboard symmetry; mirror "
                              "(the opposite angle where y < 0) applies to axes x and z")
        extra = {"thrusters": tuple(raw), "axis": axis, "mirror": mirror}
        default_name = f"angle_{axis}_deg"
        values_key, range_key, whole = "values_deg", "range_deg", False
    else:
        r.finish(("kind", "name", "values", "range"))
        extra = {}
        default_name = "thruster_count"
        values_key, range_key, whole = "values", "range", True
    given = [k for k in (values_key, range_key) if r.has(k)]
    if len(given) != 1:
        raise DesignError(r.field(values_key), f"give exactly one of {values_key} (a list) or {range_key} "
                          f"(min, max{', steps' if mode == 'grid' and not whole else ''})"
                          + ("; got both" if len(given) == 2 else ""))
    limits = {"low": 1, "high": n_thrusters} if whole else {}
    if given[0] == values_key:
        extra["values"] = _values(r, values_key, whole=whole, **limits)
    else:
        extra["value_range"] = _range(r, range_key, mode, whole=whole, **limits)
    name = r.text("name") if r.has("name") else default_name
    if name in _RESERVED:
        raise DesignError(r.field("name") if r.has("name") else where,
                          f"column name {name!r} is taken by a result column; give the variable another name")
    return SweepVariable(kind=kind, name=name, **extra)


_TOP_KEYS = ("name", "description", "base", "mode", "samples", "seed", "variables")


def _base(value: Any, base_dir: Path) -> Design:
    if not isinstance(value, str) or not value.strip():
        raise DesignError("base", f"must name a preset (e.g. paper-oval-hover) or a design file, got {_kind(value)} "
                          f"{value!r}")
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
        raise DesignError("base", f"design {str(path)!r} is not valid: {err}") from None


def sweep_spec_from_dict(data: Any, base_dir: str | Path = ".") -> SweepSpec:
    """Build a SweepSpec from parsed YAML data; a base design file resolves against ``base_dir``.

    Raises DesignError naming the field path (``variables[2].values``) for anything that does not fit.
    """
    top = _Reader(data, "")
    top.finish(_TOP_KEYS)
    if not top.has("base"):
        raise DesignError("base", "is missing: name a preset (e.g. paper-oval-hover) or a design file")
    design = _base(top.data["base"], Path(base_dir))
    mode = top.text("mode", "grid")
    if mode not in MODES:
        raise DesignError("mode", f"must be one of {', '.join(MODES)}, got {mode!r}")
    samples = seed = None
    if mode == "random":
        if not top.has("samples"):
            raise DesignError("samples", "is missing: random mode needs the number of variants to draw")
        samples = top.whole("samples", 1)
        if samples > MAX_VARIANTS:
            raise DesignError("samples", f"must be at most {MAX_VARIANTS}, got {samples}")
        seed = top.whole("seed", 0) if top.has("seed") else 0
    else:
        for key in ("samples", "seed"):
            if top.has(key):
                raise DesignError(key, "applies to random mode only (mode: random); a grid takes every combination")
    raw = top.data.get("variables")
    if not isinstance(raw, list) or not raw:
        raise DesignError("variables", f"must be a non-empty list of variables, got {_kind(raw)} {raw!r}")
    base = design_to_dict(design)
    variables = tuple(_variable(item, f"variables[{i}]", mode, base) for i, item in enumerate(raw))
    seen: dict[str, int] = {}
    counts = 0
    for i, v in enumerate(variables):
        if v.name in seen:
            raise DesignError(f"variables[{i}].name", f"column {v.name!r} is also variables[{seen[v.name]}]'s; give "
                              "one of them a distinct name")
        seen[v.name] = i
        if v.kind == "thruster_count":
            counts += 1
            if counts > 1:
                raise DesignError(f"variables[{i}].kind", "only one thruster_count variable may be given")
    spec = SweepSpec(
        base=top.data["base"],
        base_design=design,
        mode=mode,
        variables=variables,
        samples=samples,
        seed=seed,
        name=top.text("name", ""),
        description=top.text("description", ""),
    )
    if spec.n_variants > MAX_VARIANTS:
        raise DesignError("variables", f"the grid has {spec.n_variants} variants, more than {MAX_VARIANTS}; use fewer "
                          "steps or mode: random")
    return spec


def load_sweep_spec(path: Path) -> SweepSpec:
    """Read the sweep spec file ``path``; a missing file or invalid YAML is a DesignError too."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise DesignError("", f"cannot read sweep spec {str(path)!r}: {err}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise DesignError("", f"sweep spec {str(path)!r} is not valid YAML{where}: "
                          f"{getattr(err, 'problem', None) or err}") from None
    return sweep_spec_from_dict(data, path.parent)


# ----------------------------------------------------------------------------------------------------
# Variants.


def variants(spec: SweepSpec) -> list[Variant]:
    """Return the sweep's variants: the grid in row-major order, or ``samples`` seeded random draws.

    Random draws are made variable by variable (all samples of the first, then of the second, ...), so
    adding a variable at the end of a spec leaves the earlier variables' draws as they were.
    """
    if spec.mode == "grid":
        combos = itertools.product(*(v.grid_values() for v in spec.variables))
        return [Variant(i, tuple(c)) for i, c in enumerate(combos)]
    rng = np.random.default_rng(spec.seed)
    columns = [v.sample(rng, spec.samples) for v in spec.variables]
    return [Variant(i, tuple(c)) for i, c in enumerate(zip(*columns))]


def _rotate(d: Sequence[float], axis: str, angle_rad: float) -> list[float]:
    """Turn vector ``d`` right-handedly about body axis ``axis`` (the elementary rotations, Fossen 2021 §2.2)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    x, y, z = (float(v) for v in d)
    if axis == "x":
        return [x, c * y - s * z, s * y + c * z]
    if axis == "y":
        return [c * x + s * z, y, -s * x + c * z]
    return [c * x - s * y, s * x + c * y, z]


def _set(data: Any, path: tuple[str | int, ...], value: float) -> None:
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


def _variant_data(base: dict[str, Any], variables: Sequence[SweepVariable], variant: Variant) -> dict[str, Any]:
    """Return the design data of ``variant``: fields and angles in spec order, then the thruster count."""
    data = copy.deepcopy(base)
    data["name"] = f"{base['name']} (variant {variant.index})"
    keep = None
    for var, value in zip(variables, variant.values):
        if var.kind == "field":
            _set(data, var.path, float(value))
        elif var.kind == "thruster_angle":
            angle = math.radians(float(value))
            for t in data["thrusters"]:
                if t["name"] in var.thrusters:
                    sign = -1.0 if var.mirror and t["position_m"][1] < 0.0 else 1.0
                    t["direction"] = _rotate(t["direction"], var.axis, sign * angle)
        else:
            keep = int(value)
    if keep is not None:
        data["thrusters"] = data["thrusters"][:keep]
    return data


def _build_design(data: dict[str, Any]) -> Design:
    from studio.checks import check_design

    design = design_from_dict(data)
    check_design(design)
    return design


def pinned_base(spec: SweepSpec) -> dict[str, Any]:
    """Return the base design's data with its reference length L written out.

    σ_min and the condition number are taken on the moment-scaled matrix, and L defaults to half the hull's
    largest extent; left to default, a longer hull would look worse-conditioned only because L grew. Every
    variant therefore keeps the base's L (a variable on ``analysis.reference_length_m`` still sets it).
    """
    base = spec.base_design
    if base.analysis.reference_length_m is None:
        length = analyze(base).reference_length_m
        base = dataclasses.replace(base, analysis=dataclasses.replace(base.analysis, reference_length_m=length))
    return design_to_dict(base)


def variant_design(spec: SweepSpec, variant: Variant) -> Design:
    """Return the design of ``variant`` (checked like a design file); DesignError if it is invalid."""
    return _build_design(_variant_data(pinned_base(spec), spec.variables, variant))


@dataclass(frozen=True, eq=False)
class SweepContext:
    """What a worker needs to score any variant: the base design's data and the variables. Picklable."""

    base: dict[str, Any]
    variables: tuple[SweepVariable, ...]


def _finite_or_none(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def variant_metrics(a: Analysis) -> dict[str, Any]:
    """Return the figures of one analysed design, keyed by METRIC_COLUMNS (plain Python values).

    ``sigma_min`` is the smallest of the six singular values of the moment-scaled B (0 with fewer than six
    thrusters); capacities are the envelope's signed extremes (``*_neg_*`` ≤ 0); the worst capacities are
    the smallest magnitude over both signs of the three forces and the three moments;
    ``worst_n_minus_one_ratio`` is the smallest remaining-capacity fraction over single thruster failures
    (None when it is undefined); a thrust–drag offset is None when that force cannot be made.
    """
    alloc = a.allocation
    sv = alloc.singular_values
    w = a.max_wrench
    hs = a.hydrostatics
    row: dict[str, Any] = {
        "thrusters": len(a.design.thrusters),
        "rank": int(alloc.rank),
        "lost_dofs": " ".join(alloc.uncontrollable_dofs),
        "condition_number": float(alloc.condition_number),
        "sigma_min": float(sv[-1]) if sv.size == 6 else 0.0,
    }
    for k, dof in enumerate(DOF_NAMES):
        row[f"capacity_{dof}_pos_{_FORCE_UNIT[k]}"] = float(w[k, 1])
        row[f"capacity_{dof}_neg_{_FORCE_UNIT[k]}"] = float(w[k, 0])
    row["worst_force_capacity_n"] = float(min(min(w[k, 1], -w[k, 0]) for k in range(3)))
    row["worst_moment_capacity_nm"] = float(min(min(w[k, 1], -w[k, 0]) for k in range(3, 6)))
    row["net_buoyancy_n"] = float(hs.net_buoyancy_n)
    row["neutral"] = bool(abs(hs.net_buoyancy_n) <= NEUTRAL_TOLERANCE * hs.weight_n)
    row["bg_m"] = float(hs.metacentric_height_m)
    for k, dof in enumerate(DOF_NAMES[:3]):
        row[f"thrust_drag_offset_{dof}_m"] = _finite_or_none(a.alignment[k].offset_distance_m)
    ratios = [loss.worst_capacity_ratio for loss in a.n_minus_one if math.isfinite(loss.worst_capacity_ratio)]
    row["worst_n_minus_one_ratio"] = float(min(ratios)) if ratios else None
    row["mass_kg"] = float(a.mass.mass_kg)
    row["displaced_volume_m3"] = float(a.displaced_volume_m3)
    return row


def evaluate_variant(context: SweepContext, variant: Variant) -> dict[str, Any]:
    """Return the result row of ``variant``: its number, its values, ``error`` and the figures.

    An invalid variant gives a row whose ``error`` is the loader's message (field path first) and whose
    figures are None. A pure function of its arguments, so it scores a variant the same anywhere.
    """
    row: dict[str, Any] = {"variant": variant.index}
    row.update(zip((v.name for v in context.variables), variant.values))
    try:
        design = _build_design(_variant_data(context.base, context.variables, variant))
    except DesignError as err:
        row["error"] = str(err)
        row.update(dict.fromkeys(METRIC_COLUMNS))
        return row
    row["error"] = ""
    row.update(variant_metrics(analyze(design)))
    return row


# ----------------------------------------------------------------------------------------------------
# Results.


def _short(value: float) -> str:
    """Return ``value`` to 4 significant digits, round-off below 1e-9 shown as 0 (and never −0)."""
    return f"{(0.0 if abs(value) < 1e-9 else value):.4g}"


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        # repr is the shortest text that reads back as the same float ("inf" included).
        return repr(value)
    return str(value)


@dataclass(frozen=True)
class SweepResult:
    """The rows of a sweep, one per variant in variant order, keyed by ``columns``."""

    spec: SweepSpec
    columns: tuple[str, ...]
    rows: tuple[dict[str, Any], ...]

    @property
    def variable_columns(self) -> tuple[str, ...]:
        """Return the swept variables' columns."""
        return self.spec.variable_names

    @property
    def valid_rows(self) -> tuple[dict[str, Any], ...]:
        """Return the rows of the variants that could be analysed."""
        return tuple(r for r in self.rows if not r["error"])

    @property
    def error_rows(self) -> tuple[dict[str, Any], ...]:
        """Return the rows of the invalid variants."""
        return tuple(r for r in self.rows if r["error"])

    def column(self, name: str) -> list[Any]:
        """Return one column's values, in variant order."""
        if name not in self.columns:
            raise KeyError(f"no column {name!r}; columns: {', '.join(self.columns)}")
        return [r[name] for r in self.rows]

    def best(self, metric: KeyMetric, n: int = 1) -> list[dict[str, Any]]:
        """Return up to ``n`` valid rows, best first: by rank (a variant that lost a DoF never beats one
        that did not), then by ``metric``, ties in variant order."""
        ranked = [(r["rank"], metric.key(r[metric.column]), r["variant"], r) for r in self.valid_rows]
        ranked = [t for t in ranked if t[1] is not None]
        ranked.sort(key=lambda t: (-t[0], -t[1], t[2]))
        return [t[3] for t in ranked[:n]]

    def to_csv(self) -> str:
        """Return the table as CSV: one header row, then one row per variant.

        Numbers are written so they read back exactly; true/false for flags; an empty cell where a figure
        does not exist (an invalid variant, a force that cannot be made).
        """
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        for r in self.rows:
            w.writerow([_cell(r[c]) for c in self.columns])
        return buf.getvalue()

    def describe_variant(self, row: dict[str, Any]) -> str:
        """Return ``variant 4: hull.length_m = 0.6, mass.mass_kg = 15``."""
        values = ", ".join(f"{c} = {row[c]:g}" for c in self.variable_columns)
        return f"variant {row['variant']}: {values}"

    def summary(self) -> str:
        """Return a few lines of text: what was swept, how many variants were valid, the best ones."""
        spec = self.spec
        how = ("grid over " + " × ".join(f"{v.name} ({len(v.grid_values())})" for v in spec.variables)
               if spec.mode == "grid" else
               f"random sample (seed {spec.seed}) over {', '.join(spec.variable_names)}")
        lines = [f"{spec.title}: {how}, {len(self.rows)} variants on {spec.base_design.name}",
                 f"{len(self.valid_rows)} analysed, {len(self.error_rows)} invalid"]
        for m in KEY_METRICS:
            top = self.best(m)
            if top:
                unit = f" {m.unit}" if m.unit else ""
                lines.append(f"best {m.label} ({m.criterion}): {_short(top[0][m.column])}{unit} "
                             f"({self.describe_variant(top[0])})")
        for r in self.error_rows[:5]:
            lines.append(f"invalid {self.describe_variant(r)} — {r['error']}")
        if len(self.error_rows) > 5:
            lines.append(f"... and {len(self.error_rows) - 5} more invalid variants")
        return "\n".join(lines)


def run_sweep(
    spec: SweepSpec,
    *,
    evaluator: Evaluator | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SweepResult:
    """Evaluate every variant of ``spec`` and return the table.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    evaluator : Evaluator or None
        Where variants are scored; None = serially in this process. The rows are the same either way.
    progress : callable(done, total) or None
        Called after each batch of variants: about ``PROGRESS_BATCHES`` of them serially, batches of at
        least ``CLUSTER_BATCH_PER_WORKER`` variants per worker on a cluster.
    """
    evaluator = evaluator or Evaluator(SERIAL)
    items = variants(spec)
    context = SweepContext(pinned_base(spec), spec.variables)
    total = len(items)
    size = max(1, math.ceil(total / PROGRESS_BATCHES))
    if evaluator.scheduler != SERIAL:
        size = max(size, CLUSTER_BATCH_PER_WORKER * evaluator.n_workers)
    rows: list[dict[str, Any]] = []
    for start in range(0, total, size):
        rows.extend(evaluator.map(evaluate_variant, context, items[start:start + size]))
        if progress is not None:
            progress(len(rows), total)
    columns = ("variant", *spec.variable_names, "error", *METRIC_COLUMNS)
    return SweepResult(spec, columns, tuple(rows))

"""What a layout optimisation is asked to do: the thrusters to place, their constraints and the objective.

A :class:`LayoutProblem` says which of the design's thrusters stay where they are (``fixed``), how many new
thrusters to place in which :class:`ThrusterGroup` (each with its allowed :class:`DirectionSet`, optional
port/starboard symmetry, centreline placement and a box they must stay in), the stand-off from the hull
surface every placed thruster keeps, the minimum spacing between any two thrusters, the keep-out zones
(:class:`KeepOut`) and the :class:`Objective`. Everything is frozen and checks itself, naming the field, as
the design does; ``problem_from_dict`` reads the same from an ``optimize`` spec file (docs/optimize.md).

Conventions: body frame (x forward, y starboard, z down), metres, unit direction vectors, angles in degrees
only in these specs (converted where used).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import MISSING, dataclass, field, fields
from typing import Any, Literal, TypeVar, get_args

from studio.errors import DesignError, shown
from studio.io.mapping import MappingReader, as_number, as_vector, as_whole, described
from studio.physics.allocation import DOF_NAMES
from studio.vehicle.design import at_field

__all__ = [
    "DIRECTION_KINDS",
    "OBJECTIVE_KINDS",
    "DirectionSet",
    "KeepOut",
    "LayoutProblem",
    "Objective",
    "SearchSettings",
    "ThrusterGroup",
    "problem_from_dict",
]

Vec3 = tuple[float, float, float]
T = TypeVar("T")
DirectionKind = Literal["free", "tangent", "normal", "axes", "cone"]
ObjectiveKind = Literal["capacity", "sigma-min", "mix", "manoeuvre", "power"]
DIRECTION_KINDS: tuple[str, ...] = get_args(DirectionKind)
OBJECTIVE_KINDS: tuple[str, ...] = get_args(ObjectiveKind)

#: Default allowed axes of an ``axes`` direction set: ±x, ±y, ±z.
SIX_AXES: tuple[Vec3, ...] = (
    (1.0, 0.0, 0.0),
    (-1.0, 0.0, 0.0),
    (0.0, 1.0, 0.0),
    (0.0, -1.0, 0.0),
    (0.0, 0.0, 1.0),
    (0.0, 0.0, -1.0),
)


def _vec3(name: str, value: Any, unit: str | None = "m") -> Vec3:
    x, y, z = as_vector(value, name, 3, unit)
    return (x, y, z)


def _unit3(name: str, value: Any) -> Vec3:
    v = _vec3(name, value, None)
    norm = math.sqrt(sum(c * c for c in v))
    if norm < 1e-9:
        raise DesignError(name, f"must not be zero-length, got {list(v)}")
    return (v[0] / norm, v[1] / norm, v[2] / norm)


def _corners(name: str, value: Any) -> tuple[Vec3, Vec3]:
    """Return the (min, max) corners of a box field, each 3 finite numbers; DesignError naming the field."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise DesignError(
            name, f"must be two corners [[xmin, ymin, zmin], [xmax, ymax, zmax]] (m), got {shown(value)}"
        )
    with at_field(name):
        return _vec3("[0]", value[0]), _vec3("[1]", value[1])


def _number(name: str, value: Any, *, low: float | None = None, low_open: bool = False) -> float:
    return as_number(value, name, low=low, low_open=low_open)


@dataclass(frozen=True)
class DirectionSet:
    """Which way a placed thruster may push.

    ``free`` — any unit vector; ``tangent`` — any direction tangent to the hull under the thruster;
    ``normal`` — along the outward hull normal; ``axes`` — one of the listed unit vectors (default ±x ±y ±z);
    ``cone`` — vectored at ``angle_deg`` from ``axis``, at any azimuth about it (90° about z: horizontal).
    """

    kind: DirectionKind = "free"
    axes: tuple[Vec3, ...] = SIX_AXES
    axis: Vec3 = (0.0, 0.0, 1.0)
    angle_deg: float = 90.0

    def __post_init__(self) -> None:
        if self.kind not in DIRECTION_KINDS:
            raise DesignError("kind", f"must be one of {', '.join(DIRECTION_KINDS)}, got {shown(self.kind)}")
        if not self.axes:
            raise DesignError("axes", "needs at least one direction")
        with at_field("axes"):
            object.__setattr__(self, "axes", tuple(_unit3(f"[{i}]", a) for i, a in enumerate(self.axes)))
        object.__setattr__(self, "axis", _unit3("axis", self.axis))
        angle = _number("angle_deg", self.angle_deg)
        if not 0.0 <= angle <= 180.0:
            raise DesignError("angle_deg", f"must be within [0, 180]°, got {shown(angle)}")


@dataclass(frozen=True)
class ThrusterGroup:
    """``count`` new thrusters that share a direction set, named ``{name}1``, ``{name}2`` …

    ``symmetric`` places them as port/starboard mirror pairs (``count`` even; the pair is named
    ``{name}{k}p``/``{name}{k}s``); ``centreline`` keeps them on the plane y = 0 (their directions too).
    ``within_m`` is a box (min corner, max corner) their positions must stay in. ``model`` names the
    catalog thruster; None takes the problem's template.
    """

    count: int
    directions: DirectionSet = field(default_factory=DirectionSet)
    name: str = "T"
    symmetric: bool = False
    centreline: bool = False
    within_m: tuple[Vec3, Vec3] | None = None
    model: str | None = None

    def __post_init__(self) -> None:
        as_whole(self.count, "count", low=1)
        if not isinstance(self.name, str) or not self.name.strip():
            raise DesignError("name", f"must be a non-empty name prefix, got {shown(self.name)}")
        if self.symmetric and self.centreline:
            raise DesignError(
                "symmetric", "and centreline exclude each other: a centreline thruster is its own mirror"
            )
        if self.symmetric and self.count % 2:
            raise DesignError(
                "count",
                f"a symmetric group places mirror pairs, so it needs an even count, got "
                f"{self.count}; put an odd thruster in its own group with centreline: true",
            )
        d = self.directions
        if self.centreline:
            if d.kind in ("tangent", "cone"):
                raise DesignError(
                    "directions.kind",
                    f"{shown(d.kind)} is not available on the centreline; use free "
                    "(any direction in the x-z plane), normal or axes",
                )
            if d.kind == "axes" and not any(abs(a[1]) < 1e-9 for a in d.axes):
                raise DesignError(
                    "directions.axes", "a centreline thruster needs at least one axis with y = 0"
                )
        if self.symmetric:
            if d.kind == "axes":
                for i, a in enumerate(d.axes):
                    if not any(
                        max(abs(a[0] - b[0]), abs(a[1] + b[1]), abs(a[2] - b[2])) < 1e-9 for b in d.axes
                    ):
                        raise DesignError(
                            f"directions.axes[{i}]",
                            f"{list(a)} has no mirror image (y → −y) in the "
                            "set; a symmetric group needs both",
                        )
            along_y = abs(abs(d.axis[1]) - 1.0) < 1e-9
            if d.kind == "cone" and not (
                abs(d.axis[1]) < 1e-9 or (along_y and abs(d.angle_deg - 90.0) < 1e-9)
            ):
                raise DesignError(
                    "directions.axis",
                    "a symmetric group's cone axis must lie in the x-z plane (or "
                    "along ±y with angle_deg 90), so that the mirror image of a direction is on the "
                    "cone too: mirroring turns a ±y axis round, and θ from it into 180° − θ",
                )
        if self.within_m is not None:
            lo, hi = _corners("within_m", self.within_m)
            if any(a > b for a, b in zip(lo, hi)):
                raise DesignError("within_m", f"min corner {list(lo)} must not exceed max corner {list(hi)}")
            object.__setattr__(self, "within_m", (lo, hi))
        if self.model is not None:
            from studio.vehicle.catalog import CATALOG

            if self.model not in CATALOG:
                raise DesignError(
                    "model",
                    f"unknown thruster model {shown(self.model)}; known: {', '.join(sorted(CATALOG))}",
                )

    @property
    def names(self) -> tuple[str, ...]:
        """Return the names of the thrusters this group places, in placement order."""
        if self.symmetric:
            return tuple(f"{self.name}{k + 1}{side}" for k in range(self.count // 2) for side in ("s", "p"))
        return tuple(f"{self.name}{k + 1}" for k in range(self.count))


@dataclass(frozen=True)
class KeepOut:
    """A region no placed thruster may be in: a sphere (``centre_m``, ``radius_m``) or a box (``min_m``, ``max_m``)."""

    name: str
    shape: Literal["sphere", "box"]
    centre_m: Vec3 | None = None
    radius_m: float | None = None
    min_m: Vec3 | None = None
    max_m: Vec3 | None = None

    def __post_init__(self) -> None:
        if self.shape == "sphere":
            if (
                self.centre_m is None
                or self.radius_m is None
                or self.min_m is not None
                or self.max_m is not None
            ):
                raise DesignError(
                    "shape", "a sphere keep-out takes centre_m and radius_m (and no min_m/max_m)"
                )
            object.__setattr__(self, "centre_m", _vec3("centre_m", self.centre_m))
            object.__setattr__(self, "radius_m", _number("radius_m", self.radius_m, low=0.0, low_open=True))
        elif self.shape == "box":
            if (
                self.min_m is None
                or self.max_m is None
                or self.centre_m is not None
                or self.radius_m is not None
            ):
                raise DesignError("shape", "a box keep-out takes min_m and max_m (and no centre_m/radius_m)")
            lo, hi = _vec3("min_m", self.min_m), _vec3("max_m", self.max_m)
            if any(a >= b for a, b in zip(lo, hi)):
                raise DesignError(
                    "max_m", f"must exceed min_m on every axis, got min {list(lo)} max {list(hi)}"
                )
            object.__setattr__(self, "min_m", lo)
            object.__setattr__(self, "max_m", hi)
        else:
            raise DesignError("shape", f"must be 'sphere' or 'box', got {shown(self.shape)}")


@dataclass(frozen=True)
class Objective:
    """What "better" means (all terms in newtons, so they add; see docs/optimize.md).

    ``capacity`` — the worst pure-axis capacity over the required ``dofs``, both signs, moments divided by
    the reference length L (N·m / m), or as a fraction of ``targets`` when given (N, N·m per DoF).
    ``sigma-min`` — the smallest singular value of the moment-scaled allocation matrix restricted to the
    required DoF rows, with each column scaled by its thruster's mean bound ((max fwd + max rev)/2), N.
    ``mix`` — ``capacity`` weight × capacity + ``sigma_min`` weight × σ_min − ``offset`` weight × the
    parasitic moment (over L) of full thrust along each required translation acting off its drag line −
    ``n_minus_one`` weight × the capacity lost when the worst single thruster fails.
    ``manoeuvre`` — simulated: for each required translation, 0.9 × its capacity commanded for
    ``manoeuvre_duration_s`` from rest with the attitude held, in the full 6-DoF model; the slowest speed made
    good along the axis, less what went off it (m/s). It also enters ``mix`` with the ``manoeuvre`` weight
    (N per m/s). ``targets`` apply to ``capacity`` only.
    ``power`` — the electrical power (W, from the thrusters' curves at the design's supply voltage) to hold
    station, level, against a head-on current of ``power_current_m_s``, thrust falling with each thruster's
    inflow (``studio.vehicle.performance``); maximised as −W. A layout that cannot hold station ranks below
    every one that can, by how far it falls short. Every thruster needs a catalog model with a curve.
    """

    kind: ObjectiveKind = "capacity"
    dofs: tuple[str, ...] = DOF_NAMES
    targets: tuple[float, ...] | None = None
    capacity_weight: float = 1.0
    sigma_min_weight: float = 0.0
    offset_weight: float = 1.0
    n_minus_one_weight: float = 0.5
    manoeuvre_weight: float = 0.0
    manoeuvre_duration_s: float = 10.0
    power_current_m_s: float = 0.4

    def __post_init__(self) -> None:
        if self.kind not in OBJECTIVE_KINDS:
            raise DesignError("kind", f"must be one of {', '.join(OBJECTIVE_KINDS)}, got {shown(self.kind)}")
        dofs = tuple(self.dofs)
        if not dofs:
            raise DesignError("dofs", f"needs at least one of {', '.join(DOF_NAMES)}")
        for i, d in enumerate(dofs):
            if d not in DOF_NAMES:
                raise DesignError(f"dofs[{i}]", f"must be one of {', '.join(DOF_NAMES)}, got {shown(d)}")
        if len(set(dofs)) != len(dofs):
            raise DesignError("dofs", f"lists a DoF twice: {list(dofs)}")
        object.__setattr__(self, "dofs", tuple(d for d in DOF_NAMES if d in dofs))
        if self.targets is not None:
            targets = tuple(self.targets)
            if len(targets) != len(dofs):
                raise DesignError(
                    "targets", f"needs one value per required DoF ({len(dofs)}), got {len(targets)}"
                )
            for i, t in enumerate(targets):
                _number(f"targets[{i}]", t, low=0.0, low_open=True)
            order = dict(zip(dofs, targets))
            object.__setattr__(self, "targets", tuple(float(order[d]) for d in self.dofs))
        for name in (
            "capacity_weight",
            "sigma_min_weight",
            "offset_weight",
            "n_minus_one_weight",
            "manoeuvre_weight",
        ):
            _number(name, getattr(self, name), low=0.0)
        _number("manoeuvre_duration_s", self.manoeuvre_duration_s, low=0.0, low_open=True)
        _number("power_current_m_s", self.power_current_m_s, low=0.0)
        uses_manoeuvre = self.kind == "manoeuvre" or (self.kind == "mix" and self.manoeuvre_weight > 0)
        if uses_manoeuvre and not set(self.dofs) & {"surge", "sway", "heave"}:
            raise DesignError(
                "dofs", "the manoeuvre score needs a translation (surge, sway or heave) among the DoF"
            )
        if self.targets is not None and self.kind != "capacity":
            raise DesignError(
                "targets",
                f"apply to the capacity objective only (a fraction of a target does not add "
                f"to the newtons of the {shown(self.kind)} objective's other terms)",
            )

    @property
    def dof_indices(self) -> tuple[int, ...]:
        """Return the indices (0 = surge … 5 = yaw) of the required DoF."""
        return tuple(DOF_NAMES.index(d) for d in self.dofs)


@dataclass(frozen=True)
class LayoutProblem:
    """Place ``groups`` of thrusters on the hull around the ``fixed`` ones to maximise ``objective``.

    Every placed thruster sits ``offset_m`` off the hull surface along its normal (0: on the surface), at
    least ``min_spacing_m`` from every other thruster (centre to centre), outside every ``keep_out`` zone.
    Thrusters of the design not listed in ``fixed`` are replaced. ``template`` names the catalog model for
    groups that name none; None takes the limits of the design's first replaced thruster (or T200-16V).
    ``frame_m`` (min corner, max corner) mounts them on the faces of that box instead — an ROV's frame around
    the hull — with the stand-off measured from the faces.
    """

    groups: tuple[ThrusterGroup, ...]
    objective: Objective = field(default_factory=Objective)
    fixed: tuple[str, ...] = ()
    offset_m: float = 0.03
    min_spacing_m: float = 0.1
    keep_out: tuple[KeepOut, ...] = ()
    template: str | None = None
    frame_m: tuple[Vec3, Vec3] | None = None

    def __post_init__(self) -> None:
        if self.frame_m is not None:
            lo, hi = _corners("frame_m", self.frame_m)
            if any(a >= b for a, b in zip(lo, hi)):
                raise DesignError(
                    "frame_m", f"max corner {list(hi)} must exceed min corner {list(lo)} on every axis"
                )
            object.__setattr__(self, "frame_m", (lo, hi))
        if not self.groups:
            raise DesignError("groups", "needs at least one group of thrusters to place")
        object.__setattr__(self, "groups", tuple(self.groups))
        if isinstance(self.fixed, str) or not all(isinstance(n, str) for n in self.fixed):
            raise DesignError("fixed", f"must be a list of thruster names, got {shown(self.fixed)}")
        object.__setattr__(self, "fixed", tuple(self.fixed))
        object.__setattr__(self, "keep_out", tuple(self.keep_out))
        _number("offset_m", self.offset_m, low=0.0)
        _number("min_spacing_m", self.min_spacing_m, low=0.0)
        names = [n for g in self.groups for n in g.names]
        seen = set()
        for i, g in enumerate(self.groups):
            for n in g.names:
                if n in seen or n in self.fixed:
                    raise DesignError(
                        f"groups[{i}].name",
                        f"would name a thruster {shown(n)} twice; give the groups different name prefixes",
                    )
                seen.add(n)
        if len(names) + len(self.fixed) > 24:
            raise DesignError(
                "groups", f"places {len(names)} thrusters beside {len(self.fixed)} fixed; at most 24 in all"
            )
        if self.template is not None:
            from studio.vehicle.catalog import CATALOG

            if self.template not in CATALOG:
                raise DesignError(
                    "template",
                    f"unknown thruster model {shown(self.template)}; known: {', '.join(sorted(CATALOG))}",
                )

    @property
    def n_placed(self) -> int:
        """Return the number of thrusters the optimiser places."""
        return sum(g.count for g in self.groups)


@dataclass(frozen=True)
class SearchSettings:
    """How hard to search: differential evolution, then a Nelder–Mead refinement of the best.

    ``population`` is scipy's ``popsize`` (members per free parameter); ``seed`` makes a run repeatable.
    """

    seed: int = 0
    max_generations: int = 150
    population: int = 10
    tolerance: float = 1e-7
    local_max_evaluations: int = 2000
    local_starts: int = 1
    """Refine from this many distinct best members of the final population, the budget shared between them."""
    keep_best: int = 5

    def __post_init__(self) -> None:
        for name, low in (
            ("max_generations", 1),
            ("population", 4),
            ("local_max_evaluations", 0),
            ("local_starts", 1),
            ("keep_best", 1),
        ):
            as_whole(getattr(self, name), name, low=low)
        as_whole(self.seed, "seed", low=0)
        _number("tolerance", self.tolerance, low=0.0)


def _build(
    cls: type[T], data: Any, where: str, nested: dict[str, Callable[[Any, str], Any]] | None = None
) -> T:
    """Build dataclass ``cls`` from a YAML mapping, refusing unknown keys, errors prefixed with ``where``.

    The mapping's keys are the dataclass's fields; ``nested`` converts the fields that hold other
    mappings or lists of them. The dataclass checks the values itself (it is built from code too).
    """
    r = MappingReader(data, where)
    names = [f.name for f in fields(cls)]  # type: ignore[arg-type]  # cls is a dataclass
    r.finish(names, owner=cls.__name__)
    required = [
        f.name
        for f in fields(cls)  # type: ignore[arg-type]
        if f.default is MISSING and f.default_factory is MISSING
    ]
    kwargs: dict[str, Any] = {}
    for name in names:
        if not r.has(name):
            if name in required:
                raise DesignError(
                    r.field(name), f"is missing (required: {cls.__name__} needs {', '.join(required)})"
                )
            continue
        value = r.raw(name)
        if nested and name in nested:
            value = nested[name](value, r.field(name))
        elif isinstance(value, list):
            value = tuple(tuple(v) if isinstance(v, list) else v for v in value)
        kwargs[name] = value
    with at_field(where):
        return cls(**kwargs)


def _list(conv: Callable[[Any, str], T]) -> Callable[[Any, str], tuple[T, ...]]:
    def build(data: Any, where: str) -> tuple[T, ...]:
        if not isinstance(data, list):
            raise DesignError(where, f"must be a list, got {described(data)}")
        return tuple(conv(item, f"{where}[{i}]") for i, item in enumerate(data))

    return build


def _direction_set(data: Any, where: str) -> DirectionSet:
    return _build(DirectionSet, data, where)


def _group(data: Any, where: str) -> ThrusterGroup:
    return _build(ThrusterGroup, data, where, {"directions": _direction_set})


def _keep_out(data: Any, where: str) -> KeepOut:
    return _build(KeepOut, data, where)


def _objective(data: Any, where: str) -> Objective:
    return _build(Objective, data, where)


def problem_from_dict(data: Any, where: str = "problem") -> LayoutProblem:
    """Return the LayoutProblem of an ``optimize`` spec mapping (docs/optimize.md); errors name the field."""
    return _build(
        LayoutProblem,
        data,
        where,
        {
            "groups": _list(_group),
            "keep_out": _list(_keep_out),
            "objective": _objective,
        },
    )

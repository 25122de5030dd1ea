"""The vehicle design: hull, mass, thrusters, water and hydrodynamic overrides, as frozen dataclasses.

Conventions (see README "Conventions"): SI units; body frame x forward, y starboard, z down, with
its origin stated in ``Design.body_origin``; positions in metres in that frame. A design stores what
the designer gave; everything derived (volume, added mass, allocation, ...) is computed by
``studio.vehicle.analysis`` and never stored twice. Each dataclass checks its own fields on construction and
raises ``DesignError`` naming the field, so a design built in the UI is checked like one read from YAML.
Edits make a new value with ``dataclasses.replace``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Literal, TypeVar

from studio.errors import DesignError, shown
from studio.geometry.myring import MyringShape
from studio.physics.added_mass import ADDED_MASS_NAMES
from studio.physics.damping import LINEAR_DAMPING_NAMES, QUADRATIC_DAMPING_NAMES
from studio.vehicle.curve_table import CurveTable

__all__ = [
    "COMPONENT_KINDS",
    "COMPONENT_SHAPES",
    "DEFAULT_SPEEDS_M_S",
    "FRESH_WATER",
    "MAX_THRUSTERS",
    "MAX_THRUSTER_CURVES",
    "SCHEMA_VERSION",
    "SEA_WATER",
    "SHAPE_FIELDS",
    "AnalysisSettings",
    "Battery",
    "Component",
    "Design",
    "Electrical",
    "Fin",
    "FinPlane",
    "Hull",
    "HullShape",
    "Hydrodynamics",
    "LiftDragTable",
    "MassSpec",
    "MunkCoefficients",
    "PointMass",
    "StabilityInputs",
    "Thruster",
    "Water",
    "at_field",
]

SCHEMA_VERSION = 1
MAX_THRUSTERS = 64
#: A design may carry this many of the designer's own thruster curves (inline: see curve_table's bounds).
MAX_THRUSTER_CURVES = 4

Vec3 = tuple[float, float, float]
T = TypeVar("T")
HullShape = Literal["oval", "sphere", "cylinder", "saucer", "myring", "mesh"]
WaterKind = Literal["fresh", "sea", "custom"]

#: Which dimension fields each hull shape takes (all required, no others allowed).
SHAPE_FIELDS: dict[str, tuple[str, ...]] = {
    "oval": ("length_m", "width_m", "height_m"),
    "sphere": ("diameter_m",),
    "cylinder": ("length_m", "diameter_m", "ends"),
    "saucer": ("diameter_m", "height_m"),
    "myring": (
        "nose_length_m",
        "mid_length_m",
        "tail_length_m",
        "diameter_m",
        "nose_exponent",
        "tail_half_angle_rad",
    ),
    "mesh": ("file", "scale_m_per_unit"),
}
_MYRING_FIELDS = SHAPE_FIELDS["myring"]
_DIMENSION_FIELDS = (
    "length_m",
    "width_m",
    "height_m",
    "diameter_m",
    "ends",
    "nose_length_m",
    "mid_length_m",
    "tail_length_m",
    "nose_exponent",
    "tail_half_angle_rad",
    "file",
    "scale_m_per_unit",
)

#: (density kg/m³, kinematic viscosity m²/s): fresh water at 20 °C (293.2 K, the paper's Table 2) and
#: sea water at 15 °C, 35 g/kg (ITTC 7.5-02-01-03).
FRESH_WATER = (998.19, 1.002e-6)
SEA_WATER = (1025.0, 1.1883e-6)
_WATER_KINDS: dict[str, tuple[float, float]] = {"fresh": FRESH_WATER, "sea": SEA_WATER}

DEFAULT_SPEEDS_M_S: tuple[float, ...] = (0.4, 0.8, 1.2)


@contextmanager
def at_field(prefix: str) -> Iterator[None]:
    """Prefix the field path of any DesignError raised inside with ``prefix`` (``thrusters[2]``)."""
    try:
        yield
    except DesignError as err:
        inner = err.field
        joined = (
            prefix if not inner else (f"{prefix}{inner}" if inner.startswith("[") else f"{prefix}.{inner}")
        )
        raise DesignError(joined, err.problem) from None


#: The largest magnitude each unit may take: generous for any hovering vehicle or ROV, yet small enough
#: that products and squares stay finite (1e300 m hulls and components 1e12 m away broke the analysis
#: with overflow). A value beyond it is a unit slip or a corrupt file, never a design.
_MAGNITUDE = {
    "m": 2e4,
    "kg": 1e6,
    "N": 1e6,
    "s": 1e3,
    "m³": 1e3,
    "kg·m²": 1e9,
    "m/s": 50.0,
    "m/s²": 100.0,
    "Pa": 1e8,
    "m²": 1e4,
    "m per unit": 1e3,
    "SI units": 1e9,
    "(dimensionless)": 1e3,
    "deg": 360.0,
}

#: Longest names: thruster and component names label scene nodes and file names.
MAX_NAME_CHARS = 64
MAX_DESIGN_NAME_CHARS = 120
MAX_DESCRIPTION_CHARS = 4000


def _finite(name: str, value: float, unit: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DesignError(name, f"must be a number in {unit}, got {shown(value)}")
    if not math.isfinite(value):
        raise DesignError(name, f"must be finite, got {shown(value)}")
    limit = _MAGNITUDE.get(unit)
    if limit is not None and abs(value) > limit:
        raise DesignError(
            name, f"must be at most {limit:g} {unit} in size, got {value:.4g} — is the unit right?"
        )


def _at_least(name: str, value: float, low: float, unit: str, why: str) -> None:
    if value < low:
        raise DesignError(name, f"must be at least {low:g} {unit} ({why}), got {value:.4g}")


def _positive(name: str, value: float, unit: str) -> None:
    _finite(name, value, unit)
    if value <= 0.0:
        raise DesignError(name, f"must be > 0 {unit}, got {shown(value)}")


def _non_negative(name: str, value: float, unit: str) -> None:
    _finite(name, value, unit)
    if value < 0.0:
        raise DesignError(name, f"must be ≥ 0 {unit}, got {shown(value)}")


def _vec3(name: str, value: Vec3, unit: str) -> None:
    if not isinstance(value, tuple) or len(value) != 3:
        raise DesignError(name, f"must be 3 numbers [x, y, z] in {unit}, got {shown(value)}")
    for i, v in enumerate(value):
        _finite(f"{name}[{i}]", v, unit)


def _name(name: str, value: str, *, max_chars: int = MAX_NAME_CHARS, path_safe: bool = False) -> None:
    if not isinstance(value, str) or not value.strip():
        raise DesignError(name, f"must be a non-empty string, got {shown(value)}")
    if len(value) > max_chars:
        raise DesignError(name, f"must be at most {max_chars} characters, got {len(value)}")
    if not value.isprintable():
        raise DesignError(
            name, f"must be printable text on one line (no newline or control characters), got {shown(value)}"
        )
    if path_safe and ("/" in value or "\\" in value):
        raise DesignError(
            name, f"must not contain '/' or '\\' (it names scene nodes and files), got {shown(value)}"
        )


def _given(value: T | None, name: str) -> T:
    """Return a hull field its shape takes: present, as construction checked (SHAPE_FIELDS)."""
    if value is None:
        raise DesignError(name, "is not given: this hull's shape does not take it")
    return value


@dataclass(frozen=True)
class Hull:
    """The hull: a parametric shape or a watertight mesh file, placed in the body frame.

    Shapes (the paper's Table 1): ``oval`` — tri-axial ellipsoid of full length × width × height;
    ``sphere`` — diameter; ``cylinder`` — overall length and diameter along x, ``ends`` rounded
    (hemispheres, counted in the length) or flat; ``saucer`` — oblate spheroid of diameter and
    height (height < diameter); ``myring`` — the torpedo profile of Myring (1976): nose, mid-body and tail
    lengths, diameter, nose exponent and tail half-angle (:mod:`studio.geometry.myring`); ``mesh`` — an STL/OBJ/GLB/PLY file, vertices × ``scale_m_per_unit``.
    """

    shape: HullShape = "oval"
    length_m: float | None = None
    width_m: float | None = None
    height_m: float | None = None
    diameter_m: float | None = None
    ends: Literal["rounded", "flat"] | None = None
    nose_length_m: float | None = None
    mid_length_m: float | None = None
    tail_length_m: float | None = None
    nose_exponent: float | None = None
    tail_half_angle_rad: float | None = None
    file: str | None = None
    """Absolute path once loaded (a YAML design gives it relative to the design file)."""
    scale_m_per_unit: float | None = None
    centre_m: Vec3 = (0.0, 0.0, 0.0)
    """Where the shape's own centre (the mesh's coordinate origin) sits in the body frame."""

    def __post_init__(self) -> None:
        if self.shape not in SHAPE_FIELDS:
            raise DesignError("shape", f"must be one of {', '.join(SHAPE_FIELDS)}, got {shown(self.shape)}")
        wanted = SHAPE_FIELDS[self.shape]
        for name in _DIMENSION_FIELDS:
            value = getattr(self, name)
            if name in wanted and value is None:
                raise DesignError(
                    name, f"is required for shape {shown(self.shape)} (it takes {', '.join(wanted)})"
                )
            if name not in wanted and value is not None:
                raise DesignError(
                    name, f"does not apply to shape {shown(self.shape)} (it takes {', '.join(wanted)})"
                )
        for name in ("length_m", "width_m", "height_m", "diameter_m", "nose_length_m", "tail_length_m"):
            if getattr(self, name) is not None:
                _positive(name, getattr(self, name), "m")
        if self.scale_m_per_unit is not None:
            _positive("scale_m_per_unit", self.scale_m_per_unit, "m per unit")
        if self.mid_length_m is not None:
            _non_negative("mid_length_m", self.mid_length_m, "m")
        for name in ("nose_exponent", "tail_half_angle_rad"):
            if getattr(self, name) is not None:
                _finite(name, getattr(self, name), "(dimensionless)")
        if self.shape == "myring":
            self.myring  # noqa: B018 - builds the profile, which checks the exponent and the tail angle
        for name in ("length_m", "width_m", "height_m", "diameter_m", "nose_length_m", "tail_length_m"):
            if getattr(self, name) is not None:
                _at_least(name, getattr(self, name), 0.01, "m", "a hull smaller than 1 cm is a unit slip")
        if self.scale_m_per_unit is not None:
            _at_least(
                "scale_m_per_unit", self.scale_m_per_unit, 1e-6, "m per unit", "micrometres per file unit"
            )
        if self.ends is not None and self.ends not in ("rounded", "flat"):
            raise DesignError("ends", f"must be 'rounded' or 'flat', got {shown(self.ends)}")
        if self.shape == "cylinder" and self.ends == "rounded" and self.cylinder[0] < self.cylinder[1]:
            raise DesignError(
                "length_m",
                f"a rounded cylinder's overall length ({self.length_m} m) must be at least its diameter "
                f"({self.diameter_m} m), the two hemispherical ends",
            )
        if self.shape == "saucer" and _given(self.height_m, "height_m") >= _given(
            self.diameter_m, "diameter_m"
        ):
            raise DesignError(
                "height_m",
                f"a saucer (oblate spheroid) must be flatter than wide: height {self.height_m} m ≥ diameter "
                f"{self.diameter_m} m; use 'sphere' or 'oval'",
            )
        if self.file is not None:
            _name("file", self.file, max_chars=4096)
        _vec3("centre_m", self.centre_m, "m")

    @property
    def semi_axes_m(self) -> Vec3 | None:
        """The ellipsoid semi-axes (a, b, c) along x, y, z, or None for cylinder, Myring and mesh hulls."""
        if self.shape == "oval":
            return (
                _given(self.length_m, "length_m") / 2,
                _given(self.width_m, "width_m") / 2,
                _given(self.height_m, "height_m") / 2,
            )
        if self.shape == "sphere":
            radius = _given(self.diameter_m, "diameter_m") / 2
            return (radius, radius, radius)
        if self.shape == "saucer":
            radius = _given(self.diameter_m, "diameter_m") / 2
            return (radius, radius, _given(self.height_m, "height_m") / 2)
        return None

    @property
    def cylinder(self) -> tuple[float, float, Literal["rounded", "flat"]]:
        """A cylinder hull's (overall length m, diameter m, ends); DesignError for another shape."""
        return (
            _given(self.length_m, "length_m"),
            _given(self.diameter_m, "diameter_m"),
            _given(self.ends, "ends"),
        )

    @property
    def myring(self) -> MyringShape:
        """A Myring hull's profile (its exact volume, centroid and areas); DesignError for another shape."""
        values = [float(_given(getattr(self, name), name)) for name in _MYRING_FIELDS]
        return MyringShape(*values)

    @property
    def mesh_file(self) -> tuple[str, float]:
        """A mesh hull's (file path, metres per file unit); DesignError for another shape."""
        return _given(self.file, "file"), _given(self.scale_m_per_unit, "scale_m_per_unit")


#: What a mass component is: it sets how the studio draws it and what the balance solver may add.
COMPONENT_KINDS = ("battery", "electronics", "payload", "foam", "ballast", "other")
#: A component's shape: a point, a box (edges along body x, y, z) or a cylinder along body x.
COMPONENT_SHAPES = ("point", "box", "cylinder")
ComponentKind = Literal["battery", "electronics", "payload", "foam", "ballast", "other"]
ComponentShape = Literal["point", "box", "cylinder"]
ComponentMount = Literal["internal", "external"]


@dataclass(frozen=True)
class PointMass:
    """A mass component (battery, electronics pod, payload, foam, ballast), for computed CG, inertia and
    buoyancy.

    ``shape`` ``point`` lumps the mass at ``position_m``; ``box`` spreads it uniformly over a box of edges
    ``size_m`` (along body x, y, z) centred there; ``cylinder`` over a cylinder along body x of length
    ``size_m[0]`` and diameter ``size_m[1]`` (= ``size_m[2]``). ``mount`` ``internal``: inside the sealed
    hull, whose volume already holds it (no extra buoyancy); ``external``: outside the hull, its volume
    (``volume_m3``, or the shape's own when None) adds displacement at ``position_m``, like
    ``Battery.mount``.
    """

    name: str
    mass_kg: float
    position_m: Vec3
    kind: ComponentKind = "other"
    shape: ComponentShape = "point"
    size_m: Vec3 | None = None
    volume_m3: float | None = None
    mount: ComponentMount = "internal"

    def __post_init__(self) -> None:
        _name("name", self.name)
        _non_negative("mass_kg", self.mass_kg, "kg")
        _vec3("position_m", self.position_m, "m")
        if self.kind not in COMPONENT_KINDS:
            raise DesignError("kind", f"must be one of {', '.join(COMPONENT_KINDS)}, got {shown(self.kind)}")
        if self.shape not in COMPONENT_SHAPES:
            raise DesignError(
                "shape", f"must be one of {', '.join(COMPONENT_SHAPES)}, got {shown(self.shape)}"
            )
        if self.mount not in ("internal", "external"):
            raise DesignError("mount", f"must be 'internal' or 'external', got {shown(self.mount)}")
        if self.shape == "point":
            if self.size_m is not None:
                raise DesignError(
                    "size_m", "does not apply to a point component (give shape box or cylinder)"
                )
        else:
            if self.size_m is None:
                raise DesignError(
                    "size_m", f"is required for shape {shown(self.shape)}: [x, y, z] edges in m"
                )
            if isinstance(self.size_m, list):
                object.__setattr__(self, "size_m", tuple(self.size_m))
            _vec3("size_m", self.size_m, "m")
            for i, v in enumerate(self.size_m):
                if v <= 0.0:
                    raise DesignError(f"size_m[{i}]", f"must be > 0 m, got {shown(v)}")
            if self.shape == "cylinder" and self.size_m[1] != self.size_m[2]:
                raise DesignError(
                    "size_m",
                    "a cylinder lies along body x: give [length, diameter, diameter] with the two diameters "
                    f"equal, got {shown(list(self.size_m))}",
                )
        if self.volume_m3 is not None:
            _non_negative("volume_m3", self.volume_m3, "m³")
            if self.volume_m3 > 10.0:
                raise DesignError(
                    "volume_m3",
                    f"must be in m³ (1 L = 0.001), got {shown(self.volume_m3)} — is it in litres?",
                )

    @property
    def shape_volume_m3(self) -> float:
        """The shape's own volume: box x·y·z, cylinder π·d²/4·length, 0 for a point (m³)."""
        if self.size_m is None:
            return 0.0
        if self.shape == "box":
            return self.size_m[0] * self.size_m[1] * self.size_m[2]
        return math.pi * self.size_m[1] * self.size_m[1] / 4.0 * self.size_m[0]

    @property
    def displaced_volume_m3(self) -> float:
        """The water it displaces beyond the hull's: its volume when external, 0 when internal (m³)."""
        if self.mount != "external":
            return 0.0
        return self.shape_volume_m3 if self.volume_m3 is None else self.volume_m3


#: The contract's name for a mass component (PointMass keeps its name for existing code).
Component = PointMass


@dataclass(frozen=True)
class MassSpec:
    """Total mass, and either a given CG and inertia or the components to compute them from.

    When ``centre_of_gravity_m`` or ``inertia_kg_m2`` is omitted it is computed from the hull as a
    uniform-density solid carrying the mass not accounted for by ``components`` and thruster masses.
    ``inertia_kg_m2`` is about the CG, in body axes.
    """

    mass_kg: float
    centre_of_gravity_m: Vec3 | None = None
    inertia_kg_m2: tuple[Vec3, Vec3, Vec3] | None = None
    components: tuple[PointMass, ...] = ()

    def __post_init__(self) -> None:
        _positive("mass_kg", self.mass_kg, "kg")
        if self.centre_of_gravity_m is not None:
            _vec3("centre_of_gravity_m", self.centre_of_gravity_m, "m")
        if self.inertia_kg_m2 is not None:
            self._check_inertia()
        for i, comp in enumerate(self.components):
            if not isinstance(comp, PointMass):
                raise DesignError(f"components[{i}]", f"must be a point mass, got {shown(comp)}")
        names = [c.name for c in self.components]
        for i, n in enumerate(names):
            if n in names[:i]:
                raise DesignError(f"components[{i}].name", f"duplicate component name {shown(n)}")

    def _check_inertia(self) -> None:
        rows = self.inertia_kg_m2
        if not isinstance(rows, tuple) or len(rows) != 3:
            raise DesignError("inertia_kg_m2", f"must be a 3×3 matrix in kg·m², got {shown(rows)}")
        for i, row in enumerate(rows):
            _vec3(f"inertia_kg_m2[{i}]", row, "kg·m²")
        for i in range(3):
            for j in range(i):
                if abs(rows[i][j] - rows[j][i]) > 1e-9 * (abs(rows[i][j]) + abs(rows[j][i]) + 1e-12):
                    raise DesignError(
                        f"inertia_kg_m2[{i}][{j}]",
                        f"must equal [{j}][{i}] (symmetric), got {shown(rows[i][j])} vs {shown(rows[j][i])}",
                    )
        import numpy as np

        eig = np.linalg.eigvalsh(np.array(rows, dtype=float))
        if eig[0] <= 0.0:
            raise DesignError(
                "inertia_kg_m2", f"must be positive definite; its eigenvalues are {eig.tolist()}"
            )
        if eig[2] > eig[0] + eig[1] + 1e-9 * eig[2]:
            raise DesignError(
                "inertia_kg_m2",
                f"violates the triangle inequality of principal moments "
                f"({eig.tolist()}): no physical body has it",
            )


@dataclass(frozen=True)
class Thruster:
    """One thruster: where it is, which way it pushes, and how hard.

    Thrust f ∈ [−max_reverse_n, +max_forward_n] acts along ``direction`` (unit, body frame) at
    ``position_m``; first-order lag with ``time_constant_s``. ``model`` names the catalog entry that
    filled the limits, kept for the record.
    """

    name: str
    position_m: Vec3
    direction: Vec3
    max_forward_n: float
    max_reverse_n: float
    time_constant_s: float = 0.1
    mass_kg: float = 0.0
    volume_m3: float = 0.0
    """Displaced volume of the thruster body, added to the hull's buoyancy."""
    model: str | None = None
    mount: Literal["external", "tunnel"] = "external"
    """``external`` thrusters sit on or outside the hull; ``tunnel`` thrusters run through it (the
    cross-body tunnels of a torpedo AUV), so their position may lie inside the hull."""
    propeller_diameter_m: float | None = None
    """Propeller diameter D, the length scale of its jet (interaction) and advance ratio; None takes the
    catalog model's (76 mm for the Blue Robotics thrusters), or 76 mm without a model."""

    def __post_init__(self) -> None:
        _name("name", self.name, path_safe=True)
        if self.mount not in ("external", "tunnel"):
            raise DesignError("mount", f"must be 'external' or 'tunnel', got {shown(self.mount)}")
        _vec3("position_m", self.position_m, "m")
        _vec3("direction", self.direction, "(unit vector)")
        # Scale by the largest component first: squaring components of 1e200 would overflow to inf.
        big = max(abs(float(v)) for v in self.direction)
        norm = big * math.sqrt(sum((float(v) / big) ** 2 for v in self.direction)) if big > 0.0 else 0.0
        if norm < 1e-9:
            raise DesignError("direction", f"must not be zero-length, got {list(self.direction)}")
        if abs(norm - 1.0) > 1e-12:
            object.__setattr__(self, "direction", tuple(float(v) / norm for v in self.direction))
        _positive("max_forward_n", self.max_forward_n, "N")
        _non_negative("max_reverse_n", self.max_reverse_n, "N")
        _positive("time_constant_s", self.time_constant_s, "s")
        _at_least("time_constant_s", self.time_constant_s, 1e-4, "s", "no thruster spins up in under 0.1 ms")
        _non_negative("mass_kg", self.mass_kg, "kg")
        _non_negative("volume_m3", self.volume_m3, "m³")
        if self.model is not None:
            _name("model", self.model)
        if self.propeller_diameter_m is not None:
            _positive("propeller_diameter_m", self.propeller_diameter_m, "m")
            if self.propeller_diameter_m > 5.0:
                raise DesignError(
                    "propeller_diameter_m",
                    f"must be in metres (a T200's is 0.076), got {shown(self.propeller_diameter_m)} — is it in mm?",
                )


@dataclass(frozen=True)
class Battery:
    """The battery: usable energy and voltage, and its mass and volume where it sits.

    Its mass is part of ``MassSpec.mass_kg`` and counts as a point mass at ``position_m`` when the CG or
    inertia is computed. ``mount`` ``internal``: inside the hull, whose volume already holds it (no extra
    buoyancy); ``external``: in its own housing outside, its volume adds to the displacement at
    ``position_m``. ``energy_wh`` is the energy the vehicle may use (after any depth-of-discharge margin).
    """

    energy_wh: float
    voltage_v: float
    mass_kg: float
    volume_m3: float
    position_m: Vec3 = (0.0, 0.0, 0.0)
    mount: Literal["internal", "external"] = "internal"
    name: str = "battery"

    def __post_init__(self) -> None:
        _name("name", self.name)
        _positive("energy_wh", self.energy_wh, "Wh")
        _positive("voltage_v", self.voltage_v, "V")
        if self.voltage_v > 1000.0:
            raise DesignError(
                "voltage_v",
                f"must be in volts (a 4S LiPo is 14.8), got {shown(self.voltage_v)} — is it in mV?",
            )
        _non_negative("mass_kg", self.mass_kg, "kg")
        _non_negative("volume_m3", self.volume_m3, "m³")
        if self.volume_m3 > 10.0:
            raise DesignError(
                "volume_m3", f"must be in m³ (1 L = 0.001), got {shown(self.volume_m3)} — is it in litres?"
            )
        _vec3("position_m", self.position_m, "m")
        if self.mount not in ("internal", "external"):
            raise DesignError("mount", f"must be 'internal' or 'external', got {shown(self.mount)}")


@dataclass(frozen=True)
class Electrical:
    """The electrical supply: the voltage the thrusters run at, the battery, and the hotel load.

    Give ``supply_voltage_v`` or a ``battery`` (the thrusters then run at its voltage); both only if they
    agree. ``hotel_load_w`` is the power everything but the thrusters draws (computer, sensors, lights),
    counted in the endurance.
    """

    supply_voltage_v: float | None = None
    battery: Battery | None = None
    hotel_load_w: float = 0.0

    def __post_init__(self) -> None:
        if self.supply_voltage_v is not None:
            _positive("supply_voltage_v", self.supply_voltage_v, "V")
            if self.supply_voltage_v > 1000.0:
                raise DesignError(
                    "supply_voltage_v",
                    f"must be in volts (a 4S LiPo is 14.8), got {shown(self.supply_voltage_v)}",
                )
        if self.battery is not None and not isinstance(self.battery, Battery):
            raise DesignError("battery", f"must be a battery, got {shown(self.battery)}")
        if (
            self.battery is not None
            and self.supply_voltage_v is not None
            and self.supply_voltage_v != self.battery.voltage_v
        ):
            raise DesignError(
                "supply_voltage_v",
                f"{shown(self.supply_voltage_v)} V conflicts with the battery's {shown(self.battery.voltage_v)} V; the "
                "thrusters run at the battery's voltage, so give one of the two",
            )
        _non_negative("hotel_load_w", self.hotel_load_w, "W")

    @property
    def voltage_v(self) -> float | None:
        """The supply voltage the thrusters run at (V), or None when the design names none."""
        if self.supply_voltage_v is not None:
            return self.supply_voltage_v
        return None if self.battery is None else self.battery.voltage_v


@dataclass(frozen=True)
class Water:
    """The water the vehicle works in. ``kind`` fresh (998.19 kg/m³, 20 °C) or sea (1025) sets the
    density and viscosity; ``custom`` takes both as given."""

    kind: WaterKind = "fresh"
    density_kg_m3: float = FRESH_WATER[0]
    kinematic_viscosity_m2_s: float = FRESH_WATER[1]
    gravity_m_s2: float = 9.81
    current_ned_m_s: Vec3 = (0.0, 0.0, 0.0)
    """Water velocity in the NED earth frame."""
    max_depth_m: float = 50.0
    surface_pressure_pa: float = 101325.0

    def __post_init__(self) -> None:
        if self.kind not in ("fresh", "sea", "custom"):
            raise DesignError("kind", f"must be 'fresh', 'sea' or 'custom', got {shown(self.kind)}")
        _positive("density_kg_m3", self.density_kg_m3, "kg/m³")
        if not 500.0 <= self.density_kg_m3 <= 1500.0:
            raise DesignError(
                "density_kg_m3",
                f"must be in kg/m³ (fresh water 998.19, sea water 1025), got "
                f"{shown(self.density_kg_m3)} — is it in g/cm³?",
            )
        _positive("kinematic_viscosity_m2_s", self.kinematic_viscosity_m2_s, "m²/s")
        if self.kinematic_viscosity_m2_s > 1e-3:
            raise DesignError(
                "kinematic_viscosity_m2_s",
                f"must be in m²/s (water ≈ 1.0e-6), got "
                f"{shown(self.kinematic_viscosity_m2_s)} — is it in mm²/s (cSt)?",
            )
        if self.kind != "custom":
            expected = _WATER_KINDS[self.kind]
            for name, value, exp in (
                ("density_kg_m3", self.density_kg_m3, expected[0]),
                ("kinematic_viscosity_m2_s", self.kinematic_viscosity_m2_s, expected[1]),
            ):
                if value != exp:
                    raise DesignError(
                        name,
                        f"{shown(value)} conflicts with kind {shown(self.kind)} ({shown(exp)}); "
                        "set kind: custom to give your own values",
                    )
        _positive("gravity_m_s2", self.gravity_m_s2, "m/s²")
        _at_least("gravity_m_s2", self.gravity_m_s2, 0.1, "m/s²", "Earth's is 9.81")
        _vec3("current_ned_m_s", self.current_ned_m_s, "m/s")
        depth = self.max_depth_m
        if isinstance(depth, (int, float)) and not isinstance(depth, bool) and depth > 11000.0:
            raise DesignError(
                "max_depth_m", f"must be in metres (the deepest ocean is ~11 000 m), got {shown(depth)}"
            )
        _non_negative("max_depth_m", depth, "m")
        _positive("surface_pressure_pa", self.surface_pressure_pa, "Pa")
        _at_least("surface_pressure_pa", self.surface_pressure_pa, 1e3, "Pa", "one atmosphere is 101 325 Pa")

    @classmethod
    def of_kind(cls, kind: WaterKind, **changes: Any) -> Water:
        """Return water of ``kind`` with its standard density and viscosity."""
        rho, nu = _WATER_KINDS[kind]
        return cls(kind=kind, density_kg_m3=rho, kinematic_viscosity_m2_s=nu, **changes)


@dataclass(frozen=True)
class LiftDragTable:
    """C_L(α) and C_D(α) in the vertical (pitch) plane, on ``reference_area_m2`` (V^(2/3) if None)."""

    alpha_deg: tuple[float, ...]
    lift_coefficient: tuple[float, ...]
    drag_coefficient: tuple[float, ...]
    reference_area_m2: float | None = None

    def __post_init__(self) -> None:
        n = len(self.alpha_deg)
        if n < 2:
            raise DesignError("alpha_deg", f"needs at least 2 angles, got {n}")
        for name in ("lift_coefficient", "drag_coefficient"):
            if len(getattr(self, name)) != n:
                raise DesignError(name, f"needs one value per angle ({n}), got {len(getattr(self, name))}")
        for name in ("alpha_deg", "lift_coefficient", "drag_coefficient"):
            unit = "deg" if name == "alpha_deg" else "(dimensionless)"
            limit = _MAGNITUDE.get(unit, math.inf)
            for i, v in enumerate(getattr(self, name)):
                # What _finite accepts, asked of a plain float first: the analysis builds a default table
                # of 57 values on every new hull damping, and naming each value cost more than checking it.
                if not (type(v) is float and math.isfinite(v) and abs(v) <= limit):
                    _finite(f"{name}[{i}]", v, unit)
        for i in range(1, n):
            if self.alpha_deg[i] <= self.alpha_deg[i - 1]:
                raise DesignError(
                    f"alpha_deg[{i}]",
                    f"angles must increase, got {shown(self.alpha_deg[i - 1])} then {shown(self.alpha_deg[i])}",
                )
        if self.alpha_deg[0] < 0.0 or self.alpha_deg[-1] > 90.0:
            raise DesignError("alpha_deg", "angles must lie in 0…90° (the table is mirrored for negative α)")
        for i, v in enumerate(self.drag_coefficient):
            if v < 0.0:
                raise DesignError(f"drag_coefficient[{i}]", f"must be ≥ 0, got {shown(v)}")
        if self.reference_area_m2 is not None:
            _positive("reference_area_m2", self.reference_area_m2, "m²")


_OVERRIDE_NAMES = {
    "added_mass": ADDED_MASS_NAMES,
    "linear_damping": LINEAR_DAMPING_NAMES,
    "quadratic_damping": QUADRATIC_DAMPING_NAMES,
}


@dataclass(frozen=True)
class Hydrodynamics:
    """Per-coefficient overrides of the values computed from the hull (SNAME names, Fossen's signs).

    ``added_mass``: X_udot … N_rdot (≤ 0); ``linear_damping``: X_u … N_r (≤ 0);
    ``quadratic_damping``: X_u|u| … N_r|r| (≤ 0). Any coefficient not given is computed.
    """

    added_mass: Mapping[str, float] = field(default_factory=dict)
    linear_damping: Mapping[str, float] = field(default_factory=dict)
    quadratic_damping: Mapping[str, float] = field(default_factory=dict)
    lift_drag: LiftDragTable | None = None

    def __post_init__(self) -> None:
        for group, names in _OVERRIDE_NAMES.items():
            values = getattr(self, group)
            for key, value in values.items():
                if key not in names:
                    raise DesignError(f"{group}.{key}", f"unknown coefficient; known: {', '.join(names)}")
                _finite(f"{group}.{key}", value, "SI units")
                if value > 0.0:
                    raise DesignError(
                        f"{group}.{key}",
                        f"must be ≤ 0 in Fossen's sign convention (a positive "
                        f"value would feed energy in), got {shown(value)}",
                    )
            object.__setattr__(self, group, dict(values))


@dataclass(frozen=True)
class AnalysisSettings:
    """How the analysis reports: the length that scales moment rows, the design speeds (Re_V, transit power,
    thrust left) and the currents station keeping is reported against."""

    reference_length_m: float | None = None
    """Moment rows of B are divided by this before the SVD; None = half the hull's largest extent."""
    speeds_m_s: tuple[float, ...] = DEFAULT_SPEEDS_M_S
    currents_m_s: tuple[float, ...] = DEFAULT_SPEEDS_M_S
    """Head-on currents the vehicle holds station against in the power report (m/s)."""

    def __post_init__(self) -> None:
        if self.reference_length_m is not None:
            _positive("reference_length_m", self.reference_length_m, "m")
            _at_least("reference_length_m", self.reference_length_m, 1e-3, "m", "it divides the moment rows")
        if not self.speeds_m_s:
            raise DesignError("speeds_m_s", "needs at least one speed")
        for i, v in enumerate(self.speeds_m_s):
            _positive(f"speeds_m_s[{i}]", v, "m/s")
        if not isinstance(self.currents_m_s, tuple):
            object.__setattr__(self, "currents_m_s", tuple(self.currents_m_s))
        for i, v in enumerate(self.currents_m_s):
            _positive(f"currents_m_s[{i}]", v, "m/s")


FinPlane = Literal["horizontal", "vertical"]
#: Unit normal of a fin's lifting surface per plane: a horizontal fin pushes along z, a vertical along y.
FIN_NORMALS: dict[str, Vec3] = {"horizontal": (0.0, 0.0, 1.0), "vertical": (0.0, 1.0, 0.0)}


def helmbold_lift_slope(aspect_ratio: float) -> float:
    """Return the lift slope C_Lα (1/rad) of a wing of aspect ratio A: 2πA / (2 + √(A² + 4)).

    Helmbold's (1942) low-aspect-ratio correction of lifting-line theory, the form Beard & McLain (2012)
    give and PythonVehicleSimulator's ``coeffLiftDrag`` uses; it tends to 2π for A → ∞ and πA/2
    (slender-wing theory) for A → 0.
    """
    return 2.0 * math.pi * aspect_ratio / (2.0 + math.sqrt(aspect_ratio * aspect_ratio + 4.0))


@dataclass(frozen=True)
class Fin:
    """A fixed fin or stabiliser: lift normal to its plane, proportional to the flow's angle to it.

    ``position_m`` is the fin's centre of pressure (about its quarter chord) in the body frame;
    ``plane`` ``horizontal`` (a stern plane: lift along z, acts in the pitch plane) or ``vertical`` (a
    fixed rudder: lift along y, the yaw plane). The area is ``chord_m``·``span_m`` or ``area_m2`` (give
    one); ``lift_slope_per_rad`` defaults to Helmbold's C_Lα of the aspect ratio span²/area. A pair of
    fins is two fins. Their mass and volume belong in the design's mass and components.
    """

    name: str
    position_m: Vec3
    plane: FinPlane
    span_m: float
    chord_m: float | None = None
    area_m2: float | None = None
    lift_slope_per_rad: float | None = None

    def __post_init__(self) -> None:
        _name("name", self.name)
        _vec3("position_m", self.position_m, "m")
        if self.plane not in FIN_NORMALS:
            raise DesignError("plane", f"must be 'horizontal' or 'vertical', got {self.plane!r}")
        _positive("span_m", self.span_m, "m")
        if (self.chord_m is None) == (self.area_m2 is None):
            raise DesignError("chord_m", "give exactly one of chord_m and area_m2 (the area is chord × span)")
        if self.chord_m is not None:
            _positive("chord_m", self.chord_m, "m")
        if self.area_m2 is not None:
            _positive("area_m2", self.area_m2, "m²")
        if self.lift_slope_per_rad is not None:
            _positive("lift_slope_per_rad", self.lift_slope_per_rad, "per rad")
            if self.lift_slope_per_rad > 2.0 * math.pi:
                raise DesignError(
                    "lift_slope_per_rad",
                    f"{self.lift_slope_per_rad!r} exceeds 2π, the thin-aerofoil limit: is it per degree "
                    "or for another reference area?",
                )

    @property
    def fin_area_m2(self) -> float:
        """The planform area S (m²)."""
        if self.area_m2 is not None:
            return self.area_m2
        assert self.chord_m is not None  # one of the two is given (checked on construction)
        return self.chord_m * self.span_m

    @property
    def aspect_ratio(self) -> float:
        """span²/S."""
        return self.span_m * self.span_m / self.fin_area_m2

    @property
    def lift_slope(self) -> float:
        """C_Lα (1/rad): given, or Helmbold's of the aspect ratio."""
        return (
            self.lift_slope_per_rad
            if self.lift_slope_per_rad is not None
            else helmbold_lift_slope(self.aspect_ratio)
        )

    @property
    def normal(self) -> Vec3:
        """Unit normal of the lifting surface in the body frame."""
        return FIN_NORMALS[self.plane]


@dataclass(frozen=True)
class MunkCoefficients:
    """Measured Munk-moment coefficients to use instead of the ones the added mass gives.

    Prestero's (2001) REMUS notation: pitch M = M_uwa·u·w with M_uwa = −(Z_ẇ − X_u̇) from potential
    flow, yaw N = N_uva·u·v with N_uva = −(X_u̇ − Y_v̇) (kg). ``source`` says where the numbers come from
    (a tank test, CFD, a paper); it is required, so an override never goes unexplained.
    """

    m_uwa_kg: float | None = None
    n_uva_kg: float | None = None
    source: str = ""

    def __post_init__(self) -> None:
        if self.m_uwa_kg is None and self.n_uva_kg is None:
            raise DesignError("M_uwa", "give M_uwa, N_uva or both (or leave munk_moment out)")
        for name, value in (("M_uwa", self.m_uwa_kg), ("N_uva", self.n_uva_kg)):
            if value is not None:
                _finite(name, value, "kg")
        _name("source", self.source)


@dataclass(frozen=True)
class StabilityInputs:
    """What sets open-loop stability beyond the hull's own estimates: fins, where the lift acts, measured
    Munk coefficients, and the damping choices a designer may want to match another simulator or data.

    ``lift_centre_of_pressure_m``: where the lift of ``hydrodynamics.lift_drag`` acts (default: the
    surge drag centre); ``lift_both_planes``: the table also acts on sideslip (a hull of revolution).
    ``linear_damping_fade_s_m``: k of an e^(−k·U) fade of the linear surge, sway and yaw damping with the
    speed through the water (PythonVehicleSimulator's REMUS 100: 3 s/m; default 0, no fade).
    ``surge_drag_coefficient``: C_D on the frontal area instead of the smooth bare-hull estimate (e.g.
    0.42, Allen et al. 2000, for a REMUS 100 with its appendages). ``fin_sizing_speed_m_s``: the speed at
    which the analysis sizes the fin that would make each plane stable (default: the largest of
    ``analysis.speeds_m_s``).
    """

    fins: tuple[Fin, ...] = ()
    lift_centre_of_pressure_m: Vec3 | None = None
    lift_both_planes: bool = False
    munk: MunkCoefficients | None = None
    linear_damping_fade_s_m: float = 0.0
    surge_drag_coefficient: float | None = None
    fin_sizing_speed_m_s: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.fins, tuple):
            object.__setattr__(self, "fins", tuple(self.fins))
        seen: dict[str, int] = {}
        for i, fin in enumerate(self.fins):
            if not isinstance(fin, Fin):
                raise DesignError(f"fins[{i}]", f"must be a fin, got {type(fin).__name__}")
            if fin.name in seen:
                raise DesignError(
                    f"fins[{i}].name", f"duplicate name {fin.name!r} (also fins[{seen[fin.name]}])"
                )
            seen[fin.name] = i
        if self.lift_centre_of_pressure_m is not None:
            _vec3("lift_centre_of_pressure_m", self.lift_centre_of_pressure_m, "m")
        if not isinstance(self.lift_both_planes, bool):
            raise DesignError("lift_both_planes", f"must be true or false, got {self.lift_both_planes!r}")
        _non_negative("linear_damping_fade_s_m", self.linear_damping_fade_s_m, "s/m")
        if self.surge_drag_coefficient is not None:
            _positive("surge_drag_coefficient", self.surge_drag_coefficient, "(dimensionless)")
            if self.surge_drag_coefficient > 3.0:
                raise DesignError(
                    "surge_drag_coefficient",
                    f"{self.surge_drag_coefficient!r} is above 3, more than a flat plate's ≈ 2: is it on the "
                    "frontal area?",
                )
        if self.fin_sizing_speed_m_s is not None:
            _positive("fin_sizing_speed_m_s", self.fin_sizing_speed_m_s, "m/s")


@dataclass(frozen=True)
class Design:
    """A whole vehicle design. ``body_origin`` states in words where the body-frame origin is."""

    name: str
    hull: Hull
    mass: MassSpec
    thrusters: tuple[Thruster, ...]
    water: Water = field(default_factory=Water)
    hydrodynamics: Hydrodynamics = field(default_factory=Hydrodynamics)
    analysis: AnalysisSettings = field(default_factory=AnalysisSettings)
    description: str = ""
    body_origin: str = "centre of the hull"
    electrical: Electrical = field(default_factory=Electrical)
    stability: StabilityInputs = field(default_factory=StabilityInputs)
    thruster_curves: tuple[CurveTable, ...] = ()
    """The designer's own thruster curves (uploaded tables, kept in the design so its file is whole); a
    thruster uses one by naming it as its ``model`` (``studio.vehicle.catalog.resolve``)."""

    def __post_init__(self) -> None:
        _name("name", self.name, max_chars=MAX_DESIGN_NAME_CHARS)
        self._check_thruster_curves()
        for key in ("description", "body_origin"):
            text = getattr(self, key)
            if not isinstance(text, str):
                raise DesignError(key, f"must be text, got {shown(text)}")
            if len(text) > MAX_DESCRIPTION_CHARS:
                raise DesignError(key, f"must be at most {MAX_DESCRIPTION_CHARS} characters, got {len(text)}")
            if "\x00" in text:
                raise DesignError(key, "must not contain NUL characters")
        if not isinstance(self.thrusters, tuple):
            object.__setattr__(self, "thrusters", tuple(self.thrusters))
        n = len(self.thrusters)
        if n == 0:
            raise DesignError("thrusters", "needs at least one thruster; a vehicle with none cannot move")
        if n > MAX_THRUSTERS:
            raise DesignError(
                "thrusters",
                f"has {n} thrusters; at most {MAX_THRUSTERS} are supported "
                "(is this a generated list gone wrong?)",
            )
        seen: dict[str, int] = {}
        for i, t in enumerate(self.thrusters):
            if t.name in seen:
                raise DesignError(
                    f"thrusters[{i}].name", f"duplicate name {shown(t.name)} (also thrusters[{seen[t.name]}])"
                )
            seen[t.name] = i
        battery = self.electrical.battery
        carried = (
            sum(t.mass_kg for t in self.thrusters)
            + sum(c.mass_kg for c in self.mass.components)
            + (battery.mass_kg if battery is not None else 0.0)
        )
        if carried > self.mass.mass_kg * (1.0 + 1e-12):
            raise DesignError(
                "mass.mass_kg",
                f"{shown(self.mass.mass_kg)} kg is less than the thrusters, "
                f"components and battery it must include ({carried:.6g} kg)",
            )
        if battery is not None and battery.name in {c.name for c in self.mass.components}:
            raise DesignError(
                "electrical.battery.name",
                f"{shown(battery.name)} is also a mass component; the battery's mass is counted from "
                "electrical.battery, so remove the component or rename one of them",
            )
        self._check_stability_inputs()

    def _check_thruster_curves(self) -> None:
        """Refuse curves that are not tables, too many of them, or names given twice or taken by the catalog."""
        from studio.vehicle.catalog import CATALOG

        if not isinstance(self.thruster_curves, tuple):
            object.__setattr__(self, "thruster_curves", tuple(self.thruster_curves))
        if len(self.thruster_curves) > MAX_THRUSTER_CURVES:
            raise DesignError(
                "thruster_curves",
                f"has {len(self.thruster_curves)} curves; a design may carry at most {MAX_THRUSTER_CURVES}",
            )
        seen: set[str] = set()
        for i, c in enumerate(self.thruster_curves):
            if not isinstance(c, CurveTable):
                raise DesignError(f"thruster_curves[{i}]", f"must be a curve table, got {shown(c)}")
            _name(f"thruster_curves[{i}].name", c.name)
            if c.name in CATALOG:
                raise DesignError(
                    f"thruster_curves[{i}].name",
                    f"{shown(c.name)} is a catalog model's name; give your curve a name of its own",
                )
            if c.name in seen:
                raise DesignError(f"thruster_curves[{i}].name", f"duplicate name {shown(c.name)}")
            seen.add(c.name)

    def _check_stability_inputs(self) -> None:
        """Refuse stability inputs that contradict the hydrodynamics they modify."""
        st = self.stability
        table = self.hydrodynamics.lift_drag is not None
        if st.lift_centre_of_pressure_m is not None and not table:
            raise DesignError(
                "stability.lift_centre_of_pressure_m",
                "applies to the lift of hydrodynamics.lift_drag, which this design does not give",
            )
        if st.lift_both_planes and not table:
            raise DesignError(
                "stability.lift_both_planes",
                "applies to hydrodynamics.lift_drag, which this design does not give",
            )
        if st.surge_drag_coefficient is not None and "X_u|u|" in self.hydrodynamics.quadratic_damping:
            raise DesignError(
                "stability.surge_drag_coefficient",
                "conflicts with hydrodynamics.quadratic_damping.X_u|u|: give one of the two",
            )

    @property
    def thruster_names(self) -> tuple[str, ...]:
        """Names in thruster (column) order."""
        return tuple(t.name for t in self.thrusters)

"""Edits of a design's mass components, as pure functions: a design in, a new design (or a DesignError) out.

A component is one of ``mass.components`` (a :class:`~studio.vehicle.design.PointMass`) or the battery of
``electrical.battery``, which the studio shows as one more component (kind ``battery``): every function
here takes a component by its name and edits whichever of the two it is, so a drag of the battery moves
``electrical.battery.position_m``.

Adding a component adds its mass to the vehicle's total (``mass.mass_kg``), removing one takes it off,
and changing one's mass changes the total by as much: the rest of the vehicle (the hull, as
``studio.vehicle.analysis`` spreads the remainder) keeps its mass. An internal component is kept inside
the hull: a move that would take any of its shape's sample points out is refused (``clamp=False``, with a
message naming the field) or stopped at the last point inside along the way (``clamp=True``, what a drag
does). In mirror mode a move carries the component's exact port/starboard twin along as its mirror image.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from studio.errors import DesignError, position_text, quantity_text, shown
from studio.vehicle import components as cm
from studio.vehicle.analysis import vehicle_hull
from studio.vehicle.design import (
    COMPONENT_KINDS,
    COMPONENT_SHAPES,
    Battery,
    ComponentMount,
    ComponentShape,
    Design,
    PointMass,
)

__all__ = [
    "BATTERY_FIELD",
    "CENTRELINE_TOLERANCE_M",
    "INSIDE_TOLERANCE_M",
    "ComponentInfo",
    "Moved",
    "add_component",
    "component",
    "component_field",
    "components",
    "mirror_component",
    "mirror_twin",
    "move_component",
    "out_of_hull_m",
    "overlapping",
    "poking_out",
    "remove_component",
    "rename_component",
    "set_component",
]

#: Where the battery lives in the design (its field prefix in errors).
BATTERY_FIELD = "electrical.battery"
#: A component this close to y = 0 is on the centre plane (its own mirror image).
CENTRELINE_TOLERANCE_M = 1e-3
#: A sample point of an internal component may lie this far outside the hull surface: the analysis' own
#: placement tolerance, so an edit refuses exactly what the analysis would flag.
INSIDE_TOLERANCE_M = cm.PLACEMENT_TOLERANCE_M
#: The fields :func:`set_component` takes (``position_m`` goes through :func:`move_component`).
SETTABLE = ("kind", "mass_kg", "shape", "size_m", "volume_m3", "mount")
#: Of those, the ones a battery has (its kind is always battery; it is drawn as a cube of its volume).
BATTERY_SETTABLE = ("mass_kg", "volume_m3", "mount")


@dataclass(frozen=True)
class ComponentInfo:
    """One component as the studio shows it, whether a mass component or the battery."""

    name: str
    field: str
    """Its place in the design: ``mass.components[i]`` or ``electrical.battery``."""
    kind: str
    mass_kg: float
    position_m: tuple[float, float, float]
    shape: str
    size_m: tuple[float, float, float] | None
    """Box edges along x, y, z or cylinder (length, diameter, diameter), m; a battery's cube of its volume."""
    volume_m3: float | None
    mount: str

    @property
    def is_battery(self) -> bool:
        """Whether this is ``electrical.battery`` (not a mass component)."""
        return self.field == BATTERY_FIELD


def _battery_info(b: Battery) -> ComponentInfo:
    edge = float(b.volume_m3) ** (1.0 / 3.0) if b.volume_m3 > 0.0 else 0.0
    return ComponentInfo(
        name=b.name,
        field=BATTERY_FIELD,
        kind="battery",
        mass_kg=float(b.mass_kg),
        position_m=_vec(b.position_m),
        shape="box" if edge > 0.0 else "point",
        size_m=(edge, edge, edge) if edge > 0.0 else None,
        volume_m3=float(b.volume_m3),
        mount=b.mount,
    )


def _component_info(i: int, c: PointMass) -> ComponentInfo:
    return ComponentInfo(
        name=c.name,
        field=f"mass.components[{i}]",
        kind=c.kind,
        mass_kg=float(c.mass_kg),
        position_m=_vec(c.position_m),
        shape=c.shape,
        size_m=None if c.size_m is None else _vec(c.size_m),
        volume_m3=c.volume_m3,
        mount=c.mount,
    )


def components(design: Design) -> tuple[ComponentInfo, ...]:
    """Every component of ``design``: the mass components in order, then the battery if it has one."""
    out = [_component_info(i, c) for i, c in enumerate(design.mass.components)]
    battery = design.electrical.battery
    if battery is not None:
        out.append(_battery_info(battery))
    return tuple(out)


def component(design: Design, name: str) -> ComponentInfo:
    """The component called ``name``; DesignError when there is none (deleted in another tab, say)."""
    for info in components(design):
        if info.name == name:
            return info
    raise DesignError(
        "component", f"no component named {shown(name)}; it may have been removed in another tab"
    )


def component_field(design: Design, name: str) -> str:
    """Where component ``name`` lives in the design (``mass.components[i]`` or ``electrical.battery``)."""
    return component(design, name).field


def _vec(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _index(design: Design, name: str) -> int | None:
    """The index of mass component ``name``, None for the battery; DesignError when neither."""
    info = component(design, name)
    return None if info.is_battery else [c.name for c in design.mass.components].index(name)


def _with_total(design: Design, comps: tuple[PointMass, ...], delta_kg: float) -> Design:
    """``design`` with these mass components and its total mass changed by ``delta_kg``."""
    total = design.mass.mass_kg + delta_kg
    if not total > 0.0:
        raise DesignError(
            "mass.mass_kg", f"would fall to {quantity_text(total, 'kg', 3)}: a vehicle has mass"
        )
    mass = dataclasses.replace(design.mass, mass_kg=total, components=comps)
    return dataclasses.replace(design, mass=mass)


def _replace_component(design: Design, name: str, /, delta_kg: float = 0.0, **changes: Any) -> Design:
    """``design`` with component ``name`` changed by ``changes`` (the battery too) and its total mass by
    ``delta_kg``; a bad value raises DesignError naming the field in full."""
    i = _index(design, name)
    field = component_field(design, name)
    try:
        if i is None:
            battery = design.electrical.battery
            assert battery is not None
            electrical = dataclasses.replace(
                design.electrical, battery=dataclasses.replace(battery, **changes)
            )
            new = dataclasses.replace(design, electrical=electrical)
            if delta_kg:
                mass = dataclasses.replace(new.mass, mass_kg=new.mass.mass_kg + delta_kg)
                new = dataclasses.replace(new, mass=mass)
            return new
        comps = list(design.mass.components)
        comps[i] = dataclasses.replace(comps[i], **changes)
        return _with_total(design, tuple(comps), delta_kg)
    except DesignError as err:
        if err.field.startswith(("mass.", "electrical.")):
            raise
        raise DesignError(f"{field}.{err.field}", err.problem) from None


# ---------------------------------------------------------------------- the hull


def _placed(design: Design, info: ComponentInfo, position_m=None) -> PointMass | Battery:
    """The design's own component (or battery) behind ``info``, at ``position_m`` when given."""
    if info.is_battery:
        source: PointMass | Battery | None = design.electrical.battery
    else:
        k = _index(design, info.name)
        source = None if k is None else design.mass.components[k]
    if source is None:
        raise DesignError("name", f"no component is called {shown(info.name)}")
    return source if position_m is None else dataclasses.replace(source, position_m=_vec(position_m))


def _out_by_m(design: Design, info: ComponentInfo, position_m=None) -> float:
    """How far the component's farthest sample point lies outside the hull (m; ≤ 0 when all inside): the
    analysis' own test (``components.sample_points_m`` and ``outside_depth_m``), so a drag stops where the
    placement finding would start."""
    points = cm.sample_points_m(_placed(design, info, position_m))
    return float(cm.outside_depth_m(design.hull, vehicle_hull(design).mesh, points).max())


def out_of_hull_m(design: Design, name: str, position_m) -> float:
    """How far component ``name`` placed at ``position_m`` would reach outside the design's hull (m; ≤ 0
    when all inside), by the placement finding's own test (:func:`_out_by_m`)."""
    return _out_by_m(design, component(design, name), position_m)


def poking_out(design: Design) -> tuple[tuple[str, float], ...]:
    """(name, m out) of every internal component whose shape reaches outside the hull."""
    out = []
    for info in components(design):
        if info.mount != "internal":
            continue
        by = _out_by_m(design, info)
        if by > INSIDE_TOLERANCE_M:
            out.append((info.name, by))
    return tuple(out)


def overlapping(design: Design) -> tuple[tuple[str, str], ...]:
    """Every pair of components whose shapes overlap (names, in design order), by the analysis' own test
    (``components.overlap``). Points take no room and overlap nothing."""
    comps = design.mass.components
    return tuple((a.name, b.name) for k, a in enumerate(comps) for b in comps[k + 1 :] if cm.overlap(a, b))


# ---------------------------------------------------------------------- edits


def _check_name(design: Design, new: str, old: str | None = None) -> str:
    new = new.strip()
    taken = {i.name for i in components(design)} | set(design.thruster_names)
    taken.discard(old or "")
    if new in taken:
        raise DesignError("name", f"another component or thruster is already called {shown(new)}")
    return new


def _unique(design: Design, base: str) -> str:
    taken = {i.name for i in components(design)} | set(design.thruster_names)
    if base not in taken:
        return base
    k = 2
    while f"{base}-{k}" in taken:
        k += 1
    return f"{base}-{k}"


def add_component(
    design: Design,
    *,
    kind: str = "other",
    mass_kg: float = 0.1,
    position_m=None,
    shape: str = "point",
    size_m=None,
    volume_m3: float | None = None,
    mount: str = "internal",
    name: str | None = None,
) -> tuple[Design, str]:
    """Add a component (named after its kind unless ``name`` is given, made unique) at ``position_m``
    (the hull's centre when None); its mass adds to the total. Returns the design and its name."""
    if kind not in COMPONENT_KINDS:
        raise DesignError("kind", f"must be one of {', '.join(COMPONENT_KINDS)}, got {shown(kind)}")
    new_name = _unique(design, kind) if name is None else _check_name(design, name)
    at = _vec(vehicle_hull(design).centroid_m if position_m is None else position_m)
    field = f"mass.components[{len(design.mass.components)}]"
    try:
        comp = PointMass(
            name=new_name,
            mass_kg=float(mass_kg),
            position_m=at,
            kind=kind,
            shape=cast(ComponentShape, shape),  # PointMass checks it is one of COMPONENT_SHAPES
            size_m=None if size_m is None else _vec(size_m),
            volume_m3=volume_m3,
            mount=cast(ComponentMount, mount),  # and one of internal/external
        )
    except DesignError as err:
        raise DesignError(f"{field}.{err.field}", err.problem) from None
    new = _with_total(design, (*design.mass.components, comp), float(mass_kg))
    if mount == "internal":
        _refuse_outside(new, new_name, at)
    return new, new_name


def remove_component(design: Design, name: str) -> Design:
    """Remove component ``name`` (the battery too: the design then has none); its mass leaves the total."""
    info = component(design, name)
    if info.is_battery:
        electrical = dataclasses.replace(design.electrical, battery=None)
        new = dataclasses.replace(design, electrical=electrical)
        mass = dataclasses.replace(new.mass, mass_kg=new.mass.mass_kg - info.mass_kg)
        if not mass.mass_kg > 0.0:
            raise DesignError("mass.mass_kg", "would fall to zero without the battery")
        return dataclasses.replace(new, mass=mass)
    comps = tuple(c for c in design.mass.components if c.name != name)
    return _with_total(design, comps, -info.mass_kg)


def rename_component(design: Design, old: str, new: str) -> Design:
    """Rename component ``old`` to ``new`` (unique among components and thrusters)."""
    component(design, old)
    return _replace_component(design, old, name=_check_name(design, new, old))


def set_component(design: Design, name: str, /, **fields: Any) -> Design:
    """Set any of ``kind``, ``mass_kg``, ``shape``, ``size_m``, ``volume_m3``, ``mount`` of component
    ``name`` (a battery: ``mass_kg``, ``volume_m3``, ``mount``). A change of mass changes the total by as
    much. An internal component must still fit inside the hull. A point takes no size; a box or
    cylinder needs one (a cylinder's two diameters equal)."""
    info = component(design, name)
    allowed = BATTERY_SETTABLE if info.is_battery else SETTABLE
    for key in fields:
        if key not in allowed:
            raise DesignError(
                f"{info.field}.{key}",
                f"cannot be set here; a {'battery' if info.is_battery else 'component'} takes "
                + ", ".join(allowed),
            )
    changes = dict(fields)
    if "size_m" in changes and changes["size_m"] is not None:
        changes["size_m"] = _vec(changes["size_m"])
    shape = changes.get("shape", info.shape)
    size = changes.get("size_m", None if info.is_battery else info.size_m)
    if not info.is_battery:
        if shape not in COMPONENT_SHAPES:
            raise DesignError(
                f"{info.field}.shape", f"must be one of {', '.join(COMPONENT_SHAPES)}, got {shown(shape)}"
            )
        if shape == "point":
            changes["size_m"] = None
        elif size is None:
            raise DesignError(f"{info.field}.size_m", f"a {shape} needs its size (three lengths in m)")
        else:
            if any(not (math.isfinite(s) and s > 0.0) for s in size):
                raise DesignError(
                    f"{info.field}.size_m", f"every length must be > 0 m, got {shown(list(size))}"
                )
            if shape == "cylinder" and abs(size[1] - size[2]) > 1e-12:
                raise DesignError(
                    f"{info.field}.size_m",
                    f"a cylinder's two diameters (y, z) must be equal, got {shown(size[1])} and {shown(size[2])} m",
                )
    delta = float(fields["mass_kg"]) - info.mass_kg if "mass_kg" in fields else 0.0
    new = _replace_component(design, name, delta, **changes)
    after = component(new, name)
    if after.mount == "internal":
        _refuse_outside(
            new, name, after.position_m, what=f"{info.field}.size_m" if "size_m" in fields else None
        )
    return new


def _refuse_outside(design: Design, name: str, position_m, *, what: str | None = None) -> None:
    info = component(design, name)
    by = _out_by_m(design, info, position_m)
    if by > INSIDE_TOLERANCE_M:
        raise DesignError(
            what or f"{info.field}.position_m",
            f"{shown(name)} at {position_text(position_m)} would reach {quantity_text(by * 1e3, 'mm', 1)} out "
            "of the hull; an internal component stays inside it (mount: external puts it outside)",
        )


@dataclass(frozen=True)
class Moved:
    """What :func:`move_component` did."""

    names: tuple[str, ...]
    """The components moved (the twin too in mirror mode)."""
    position_m: tuple[float, float, float]
    """Where the component went (body frame, m)."""
    clamped: bool
    """Whether it stopped short of where it was asked to go, at the hull."""


def _clamped(design: Design, info: ComponentInfo, target: np.ndarray) -> tuple[np.ndarray, bool]:
    """The farthest point toward ``target`` from where the component is at which it is still inside the
    hull's surface (bisection on the straight line, 0.1 mm), and whether that is short of ``target``. A
    target within the placement tolerance is taken as it is; a clamped drag stops at the surface itself."""
    if _out_by_m(design, info, target) <= INSIDE_TOLERANCE_M:
        return target, False
    start = np.asarray(info.position_m, dtype=float)
    if _out_by_m(design, info, start) > INSIDE_TOLERANCE_M:
        # Already out: a move that brings it farther in is taken, one that takes it farther out is not.
        return (target, False) if _out_by_m(design, info, target) < _out_by_m(design, info) else (start, True)
    lo, hi = 0.0, 1.0
    span = float(np.linalg.norm(target - start))
    while (hi - lo) * span > 1e-4:
        mid = 0.5 * (lo + hi)
        if _out_by_m(design, info, start + mid * (target - start)) <= 0.0:
            lo = mid
        else:
            hi = mid
    return start + lo * (target - start), True


def mirror_twin(design: Design, name: str) -> str | None:
    """The component that is ``name``'s exact mirror image across y = 0 (same kind, mass, shape, size and
    mount, position within 1 mm); None for one on the centre plane or without a twin."""
    info = component(design, name)
    if abs(info.position_m[1]) < CENTRELINE_TOLERANCE_M:
        return None
    mirrored = np.array(info.position_m) * [1.0, -1.0, 1.0]
    for other in components(design):
        if other.name == name or other.is_battery or info.is_battery:
            continue
        same = (other.kind, other.mass_kg, other.shape, other.size_m, other.mount) == (
            info.kind,
            info.mass_kg,
            info.shape,
            info.size_m,
            info.mount,
        )
        if same and float(np.linalg.norm(np.array(other.position_m) - mirrored)) <= 1e-3:
            return other.name
    return None


def move_component(
    design: Design, name: str, position_m, *, clamp: bool = False, mirror: bool = False
) -> tuple[Design, Moved]:
    """Move component ``name`` to ``position_m`` (body frame, m). An internal one must stay inside the
    hull: ``clamp`` stops it where it would leave it (a drag), otherwise such a move is refused naming the
    field. In ``mirror`` mode its exact twin (:func:`mirror_twin`) goes to the mirror image."""
    info = component(design, name)
    try:
        target = np.array(_vec(position_m), dtype=float)
    except (TypeError, ValueError, IndexError):
        raise DesignError(
            f"{info.field}.position_m", f"must be three numbers in m, got {shown(position_m)}"
        ) from None
    if not np.isfinite(target).all():
        raise DesignError(f"{info.field}.position_m", f"must be finite, got {shown(list(position_m))}")
    twin = mirror_twin(design, name) if mirror else None
    clamped = False
    if info.mount == "internal":
        if clamp:
            target, clamped = _clamped(design, info, target)
        else:
            _refuse_outside(design, name, target)
    new = _replace_component(design, name, position_m=_vec(target))
    names = [name]
    if twin is not None:
        new = _replace_component(new, twin, position_m=_vec(target * [1.0, -1.0, 1.0]))
        names.append(twin)
    return new, Moved(tuple(names), _vec(target), clamped)


def mirror_component(design: Design, name: str) -> tuple[Design, str]:
    """Add ``name``'s mirror image across y = 0 (same kind, mass, shape and mount; "port" and "starboard"
    swapped in its name, else "-mirror" appended); its mass adds to the total. Refused for a component on
    the centre plane (its own mirror image), for one that already has its twin, and for the battery (a
    design has one)."""
    info = component(design, name)
    if info.is_battery:
        raise DesignError(
            BATTERY_FIELD, "a design has one battery: add a component of kind battery to mirror it"
        )
    if abs(info.position_m[1]) < CENTRELINE_TOLERANCE_M:
        raise DesignError(
            f"{info.field}.position_m", f"{shown(name)} is on the centre plane: it is its own mirror image"
        )
    twin = mirror_twin(design, name)
    if twin is not None:
        raise DesignError(f"{info.field}", f"{shown(name)} already has its mirror image, {shown(twin)}")
    swapped = name.replace("starboard", "\0").replace("port", "starboard").replace("\0", "port")
    new_name = _unique(design, swapped if swapped != name else f"{name}-mirror")
    return add_component(
        design,
        kind=info.kind,
        mass_kg=info.mass_kg,
        position_m=np.array(info.position_m) * [1.0, -1.0, 1.0],
        shape=info.shape,
        size_m=info.size_m,
        volume_m3=info.volume_m3,
        mount=info.mount,
        name=new_name,
    )

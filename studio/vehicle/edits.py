"""Edits of a design's thrusters, as pure functions: a design in, a new design (and what moved) out.

The studio's buttons and drags call these; they hold no UI state and are tested on their own. Moving in
mirror mode moves the port/starboard twin too; duplicating makes the twin, or for a thruster on the
centreline (which is its own mirror image) an offset copy, never within a thruster's size of another; a thruster typed in far off the hull can be
snapped back onto it; and when a new hull arrives, the thrusters can be re-seated on its surface with
their stand-offs and directions kept.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from studio.errors import DesignError, position_text, quantity_text
from studio.geometry.surface import HullSurface, mirror_y, slide
from studio.vehicle.catalog import CATALOG
from studio.vehicle.design import Design, Thruster
from studio.vehicle.jets import DEFAULT_PROPELLER_DIAMETER_M

__all__ = [
    "CENTRELINE_TOLERANCE_M",
    "OFF_HULL_M",
    "Duplicate",
    "MirrorCheck",
    "add_thruster",
    "delete_thruster",
    "duplicate_thruster",
    "make_mirror_image",
    "mirror_check",
    "move_thruster",
    "off_hull",
    "rename_thruster",
    "reseat_thrusters",
    "snap_to_hull",
    "thruster_size_m",
    "unique_name",
]

#: A thruster this close to y = 0 is on the centreline (its own mirror image).
CENTRELINE_TOLERANCE_M = 1e-3
#: A thruster farther than this from the hull surface is flagged as off the hull.
OFF_HULL_M = 0.1
#: The stand-off a thruster snapped back onto the hull takes (m): the default optimiser stand-off.
SNAP_STANDOFF_M = 0.03
#: The default duplicate of a centreline thruster sits this far aft of it (m), then on the hull.
DUPLICATE_OFFSET_M = 0.08


def _index(design: Design, name: str) -> int:
    try:
        return design.thruster_names.index(name)
    except ValueError:
        raise DesignError(
            "thruster", f"no thruster named {name!r}; it may have been deleted in another tab"
        ) from None


def _replaced(design: Design, changes: dict[int, Thruster]) -> Design:
    thrusters = list(design.thrusters)
    for i, t in changes.items():
        thrusters[i] = t
    return dataclasses.replace(design, thrusters=tuple(thrusters))


def _vec(v) -> tuple[float, float, float]:
    return tuple(float(x) for x in v)  # type: ignore[return-value]


def unique_name(design: Design, base: str) -> str:
    """Return ``base`` or ``base-2``, ``base-3`` …, whichever no thruster has yet."""
    names = set(design.thruster_names)
    if base not in names:
        return base
    k = 2
    while f"{base}-{k}" in names:
        k += 1
    return f"{base}-{k}"


@dataclass(frozen=True)
class MirrorCheck:
    """How a thruster's port/starboard partner relates to it."""

    twin: str | None
    """The thruster nearest its mirror image on the other side (None: none on that side)."""
    exact: bool
    """Whether ``twin`` is the mirror image (position within 1 mm, direction within 0.5°)."""
    position_error_m: float
    direction_error_deg: float


def mirror_check(design: Design, name: str) -> MirrorCheck:
    """Find ``name``'s twin — the thruster nearest its mirror image across y = 0 — and how exact it is."""
    t = design.thrusters[_index(design, name)]
    if abs(t.position_m[1]) < CENTRELINE_TOLERANCE_M:
        return MirrorCheck(None, False, math.inf, math.inf)
    p, d = mirror_y(np.array(t.position_m), np.array(t.direction))
    best, best_err = None, math.inf
    for other in design.thrusters:
        if other.name == name or np.sign(other.position_m[1]) == np.sign(t.position_m[1]):
            continue
        err = float(np.linalg.norm(np.array(other.position_m) - p))
        if err < best_err:
            best, best_err = other, err
    if best is None:
        return MirrorCheck(None, False, math.inf, math.inf)
    angle = math.degrees(math.acos(float(np.clip(np.dot(best.direction, d), -1.0, 1.0))))
    return MirrorCheck(best.name, best_err <= 1e-3 and angle <= 0.5, best_err, angle)


def move_thruster(
    design: Design, name: str, position_m, direction, *, mirror: bool = False
) -> tuple[Design, tuple[str, ...]]:
    """Move and turn thruster ``name``; in ``mirror`` mode its exact twin follows as the mirror image.

    Returns the new design and the names of the thrusters moved (one or two). A twin that is not an
    exact mirror image does not follow (:func:`mirror_check` says so, :func:`make_mirror_image` fixes it).
    """
    i = _index(design, name)
    changes = {
        i: dataclasses.replace(design.thrusters[i], position_m=_vec(position_m), direction=_vec(direction))
    }
    moved = [name]
    if mirror:
        check = mirror_check(design, name)
        if check.twin is not None and check.exact:
            j = _index(design, check.twin)
            p, d = mirror_y(np.asarray(position_m, float), np.asarray(direction, float))
            changes[j] = dataclasses.replace(design.thrusters[j], position_m=_vec(p), direction=_vec(d))
            moved.append(check.twin)
    return _replaced(design, changes), tuple(moved)


def make_mirror_image(design: Design, name: str) -> tuple[Design, str]:
    """Make ``name``'s twin (:func:`mirror_check`) its exact mirror image; return the design and the twin."""
    check = mirror_check(design, name)
    if check.twin is None:
        raise DesignError("thruster", f"{name!r} has no thruster on the other side to mirror")
    t = design.thrusters[_index(design, name)]
    j = _index(design, check.twin)
    p, d = mirror_y(np.array(t.position_m), np.array(t.direction))
    return _replaced(
        design, {j: dataclasses.replace(design.thrusters[j], position_m=_vec(p), direction=_vec(d))}
    ), check.twin


def rename_thruster(design: Design, old: str, new: str) -> Design:
    """Rename thruster ``old`` to ``new`` (the design checks the name)."""
    new = new.strip()
    if new in design.thruster_names and new != old:
        raise DesignError("name", f"another thruster is already called {new!r}")
    i = _index(design, old)
    return _replaced(design, {i: dataclasses.replace(design.thrusters[i], name=new)})


def delete_thruster(design: Design, name: str) -> Design:
    """Remove thruster ``name`` (a design keeps at least one)."""
    _index(design, name)
    return dataclasses.replace(design, thrusters=tuple(t for t in design.thrusters if t.name != name))


def add_thruster(
    design: Design, like: str, position_m, direction, *, name: str = "thruster"
) -> tuple[Design, str]:
    """Add a thruster with ``like``'s model and limits at ``position_m`` pushing along ``direction``."""
    template = design.thrusters[_index(design, like)]
    new_name = unique_name(design, name)
    new = dataclasses.replace(template, name=new_name, position_m=_vec(position_m), direction=_vec(direction))
    return dataclasses.replace(design, thrusters=(*design.thrusters, new)), new_name


@dataclass(frozen=True)
class Duplicate:
    """Where :func:`duplicate_thruster` put the copy, and why there."""

    name: str
    """The copy's name."""
    source: str
    """The thruster copied."""
    position_m: tuple[float, float, float]
    """The copy's mount point, body frame, m."""
    mirror: bool
    """Whether the copy is the source's exact port/starboard mirror image."""
    reason: str
    """Why it is not the mirror image (empty when it is)."""

    @property
    def said(self) -> str:
        """What the studio tells the designer: the name, the place in millimetres, and why there."""
        where = f"duplicated {self.source} as {self.name} at {position_text(self.position_m)}"
        return f"{where}, its mirror image" if self.mirror else f"{where}: {self.reason}"


def thruster_size_m(t: Thruster) -> float:
    """The thruster's outer size (m): its catalog model's nozzle diameter, else its propeller diameter
    (76 mm without one) — the closest two thruster centres may come without their ducts overlapping."""
    if t.model in CATALOG:
        return CATALOG[t.model].nozzle_diameter_m
    return t.propeller_diameter_m or DEFAULT_PROPELLER_DIAMETER_M


def duplicate_thruster(design: Design, name: str, surface: HullSurface) -> tuple[Design, Duplicate]:
    """Add a copy of ``name`` where no thruster is within a thruster's size of it.

    First choice: its port/starboard mirror image (for a thruster off the centreline). When that place is
    taken — its twin already sits there — or for a centreline thruster (its own mirror image), the copy
    slides over the hull from there in steps of ``DUPLICATE_OFFSET_M`` (at least the thruster's size), aft
    first, then forward, at the same stand-off, to the first free place. Raises DesignError, changing
    nothing, when none of those places is free.
    """
    t = design.thrusters[_index(design, name)]
    size = thruster_size_m(t)
    others = [(np.array(o.position_m, dtype=float), max(size, thruster_size_m(o))) for o in design.thrusters]

    def taken_by(p: np.ndarray) -> str | None:
        for other, (q, clearance) in zip(design.thrusters, others, strict=True):
            if float(np.linalg.norm(p - q)) < clearance - 1e-9:
                return other.name
        return None

    centreline = abs(t.position_m[1]) < CENTRELINE_TOLERANCE_M
    if centreline:
        base_p, base_d = np.array(t.position_m, dtype=float), np.array(t.direction, dtype=float)
        new_name = unique_name(design, f"{name}-copy")
        reason = f"{name} is on the centreline (its own mirror image)"
        mirrored = False
    else:
        base_p, base_d = mirror_y(np.array(t.position_m), np.array(t.direction))
        side = "port" if t.position_m[1] > 0 else "starboard"
        base = name.replace("starboard", "port") if side == "port" else name.replace("port", "starboard")
        new_name = unique_name(design, base if base != name else f"{name}-{side}")
        twin = taken_by(base_p)
        if twin is None:
            copy = dataclasses.replace(t, name=new_name, position_m=_vec(base_p), direction=_vec(base_d))
            return dataclasses.replace(design, thrusters=(*design.thrusters, copy)), Duplicate(
                new_name, name, _vec(base_p), True, ""
            )
        reason = f"its mirror image is taken by {twin}"
        mirrored = True
    step = max(DUPLICATE_OFFSET_M, size)
    for k in range(1, 13):
        for sign, way in ((-1.0, "aft"), (1.0, "forward")):
            p, d = slide(surface, base_p, base_d, base_p + [sign * k * step, 0.0, 0.0], mode="free")
            if taken_by(p) is not None:
                continue
            moved = quantity_text(float(np.linalg.norm(p - base_p)) * 1e3, "mm", 0)
            of = "its mirror image" if mirrored else name
            copy = dataclasses.replace(t, name=new_name, position_m=_vec(p), direction=_vec(d))
            return dataclasses.replace(design, thrusters=(*design.thrusters, copy)), Duplicate(
                new_name, name, _vec(p), False, f"{reason}, so it went {moved} {way} of {of} over the hull"
            )
    raise DesignError(
        "thruster",
        f"no free place for a copy of {name!r}: {reason}, and every place up to "
        f"{quantity_text(12 * step * 1e3, 'mm', 0)} fore and aft over the hull is within "
        f"{quantity_text(size * 1e3, 'mm', 0)} (a thruster's size) of another thruster",
    )


def off_hull(
    design: Design, surface: HullSurface, *, limit_m: float = OFF_HULL_M
) -> tuple[tuple[str, float], ...]:
    """Return (name, stand-off m) of every external thruster farther than ``limit_m`` from the hull."""
    out = []
    for t in design.thrusters:
        if t.mount != "external":
            continue
        standoff = surface.offset_of(t.position_m)
        if standoff > limit_m:
            out.append((t.name, standoff))
    return tuple(out)


def snap_to_hull(
    design: Design, name: str, surface: HullSurface, *, standoff_m: float = SNAP_STANDOFF_M
) -> Design:
    """Put thruster ``name`` on the hull under where it is, ``standoff_m`` off the surface (direction kept)."""
    i = _index(design, name)
    t = design.thrusters[i]
    snapped = surface.snap(t.position_m, offset_m=standoff_m)
    return _replaced(design, {i: dataclasses.replace(t, position_m=_vec(snapped.position_m))})


def reseat_thrusters(
    design: Design, old_surface: HullSurface, new_surface: HullSurface, *, tolerance_m: float = 5e-4
) -> tuple[Design, tuple[tuple[str, float], ...]]:
    """Move every external thruster onto the new hull at the stand-off it had on the old one (directions
    kept); return the design and (name, distance moved m) of those that moved more than ``tolerance_m``.

    This is what importing a new hull offers when thrusters would otherwise sit inside or off it.
    """
    changes, moved = {}, []
    for i, t in enumerate(design.thrusters):
        if t.mount != "external":
            continue
        standoff = max(0.0, old_surface.offset_of(t.position_m))
        seated = new_surface.snap(t.position_m, offset_m=standoff).position_m
        shift = float(np.linalg.norm(seated - np.array(t.position_m)))
        if shift > tolerance_m:
            changes[i] = dataclasses.replace(t, position_m=_vec(seated))
            moved.append((t.name, shift))
    return _replaced(design, changes), tuple(moved)

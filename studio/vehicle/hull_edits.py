"""Resizing a parametric hull by its handles, as pure functions: a design in, a new design out.

A parametric hull has a handle per size it takes (:func:`hull_handles`), each a point on the hull that
moves along one body axis: the length at the nose tip (x), the width or diameter on the starboard side
(y), the height under the keel (z), and for a Myring hull the joints of its nose and mid-body and of its
mid-body and tail (x, on top). A handle dragged to a coordinate along its axis makes a new hull
(:func:`dragged_hull`) in which that point is where the pointer put it and what the handle does not size
stays where it was: the tail's tip stays put when the nose is pulled, the other joints when a joint is, the
axis when a diameter is. A Myring hull's length handle lengthens its mid-body ``b`` (nose ``a`` and tail
``c`` keep their shapes, as a survey AUV is lengthened by a mid-body section); its nose handle trades ``a``
for ``b`` and its tail handle ``c`` for ``b``. Every parametric hull's volume centroid sits at
``Hull.centre_m``, so a one-sided change moves ``centre_m`` along x by as much as the centroid moves.

:func:`resize_hull` is the edit, :func:`replace_hull` its half that any new hull takes: the new hull, with
every external thruster re-seated on it at the stand-off it had on the old one (``edits.reseat_thrusters``: a thruster the hull would swallow or leave
hanging goes to its surface), and every internal component that was inside the old hull and would poke out
of the new one moved in — toward the hull's axis at its own x first, toward the hull's centre if that is
not enough. A size below ``MIN_SIZE_M`` (a Myring section below ``MIN_SECTION_M``), above ``MAX_SIZE_M``,
a shape the hull itself refuses, or a component that fits nowhere inside the new hull is refused with a
DesignError naming the field; nothing changes.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from studio.errors import DesignError, quantity_text, shown
from studio.geometry.surface import HullSurface
from studio.vehicle import component_edits as ce
from studio.vehicle.analysis import vehicle_hull
from studio.vehicle.design import Design, Hull
from studio.vehicle.edits import reseat_thrusters

__all__ = [
    "HANDLE_FIELDS",
    "MAX_SIZE_M",
    "MIN_SECTION_M",
    "MIN_SIZE_M",
    "HandleKind",
    "HullHandle",
    "Resized",
    "dragged_hull",
    "hull_handles",
    "replace_hull",
    "resize_hull",
]

HandleKind = Literal["length", "width", "height", "diameter", "nose", "tail"]
"""What a handle sizes: the overall length, width, height or diameter, or a Myring hull's nose or tail."""

#: A handle never makes a length, width, height or diameter smaller than this (m): a few centimetres is a
#: thruster's size, and a hull that small is a slip of the pointer, not an AUV.
MIN_SIZE_M = 0.05
#: … nor larger than this (m): far beyond any hovering AUV; a pointer flung off the canvas, not a design.
MAX_SIZE_M = 20.0
#: A Myring nose or tail is never made shorter than this (m); the mid-body may go to zero.
MIN_SECTION_M = 0.02
#: The hull field each handle sizes, per shape (a Myring hull's length handle sizes its mid-body).
HANDLE_FIELDS: dict[str, dict[HandleKind, str]] = {
    "oval": {"length": "length_m", "width": "width_m", "height": "height_m"},
    "sphere": {"diameter": "diameter_m"},
    "cylinder": {"length": "length_m", "diameter": "diameter_m"},
    "saucer": {"diameter": "diameter_m", "height": "height_m"},
    "myring": {
        "length": "mid_length_m",
        "nose": "nose_length_m",
        "tail": "tail_length_m",
        "diameter": "diameter_m",
    },
    "mesh": {},
}
_AXIS: dict[HandleKind, int] = {"length": 0, "nose": 0, "tail": 0, "width": 1, "diameter": 1, "height": 2}
_LABEL: dict[HandleKind, str] = {
    "length": "length",
    "width": "width",
    "height": "height",
    "diameter": "diameter",
    "nose": "nose length a",
    "tail": "tail length c",
}


@dataclass(frozen=True)
class HullHandle:
    """One size handle of a hull: where it is and the body axis it moves along."""

    kind: HandleKind
    label: str
    """What it sizes, in words ("nose length a")."""
    field: str
    """The hull field it changes (``mid_length_m`` for a Myring hull's length)."""
    axis: int
    """The body axis it moves along: 0 x (forward), 1 y (starboard), 2 z (down)."""
    position_m: tuple[float, float, float]
    """Where it sits, body frame (m)."""


@dataclass(frozen=True)
class Resized:
    """What :func:`resize_hull` did besides the hull."""

    hull: Hull
    thrusters: tuple[tuple[str, float], ...]
    """(name, distance moved m) of each thruster re-seated on the new hull."""
    components: tuple[tuple[str, float], ...]
    """(name, distance moved m) of each component moved to stay inside it."""

    @property
    def said(self) -> str:
        """What changed with the hull, in words (empty when nothing but the hull did)."""
        parts = []
        if self.thrusters:
            parts.append("re-seated " + ", ".join(n for n, _ in self.thrusters) + " on the new hull")
        if self.components:
            parts.append("moved " + ", ".join(n for n, _ in self.components) + " to stay inside it")
        return "; ".join(parts)


def _myring_stations(hull: Hull) -> tuple[float, float, float, float]:
    """Body x of a Myring hull's nose tip, nose/mid-body joint, mid-body/tail joint and tail tip (m)."""
    shape = hull.myring
    nose = float(hull.centre_m[0]) + shape.centroid_from_nose_m
    a, b = shape.nose_length_m, shape.mid_length_m
    return nose, nose - a, nose - a - b, nose - shape.length_m


def _half_sizes(hull: Hull) -> tuple[float, float, float]:
    """Half the hull's extent along x, y and z (m)."""
    if hull.shape == "oval":
        return (float(hull.length_m) / 2, float(hull.width_m) / 2, float(hull.height_m) / 2)  # type: ignore[arg-type]
    if hull.shape == "sphere":
        r = float(hull.diameter_m) / 2  # type: ignore[arg-type]
        return (r, r, r)
    if hull.shape == "saucer":
        r = float(hull.diameter_m) / 2  # type: ignore[arg-type]
        return (r, r, float(hull.height_m) / 2)  # type: ignore[arg-type]
    if hull.shape == "cylinder":
        length, diameter, _ = hull.cylinder
        return (length / 2, diameter / 2, diameter / 2)
    shape = hull.myring
    r = shape.diameter_m / 2
    return (shape.length_m / 2, r, r)


def hull_handles(hull: Hull) -> tuple[HullHandle, ...]:
    """Return the size handles of ``hull`` (none for a mesh hull: its shape is the file's)."""
    fields = HANDLE_FIELDS[hull.shape]
    if not fields:
        return ()
    cx, cy, cz = (float(v) for v in hull.centre_m)
    hx, hy, hz = _half_sizes(hull)
    if hull.shape == "myring":
        nose, joint_a, joint_b, _ = _myring_stations(hull)
        mid = 0.5 * (joint_a + joint_b)
        at: dict[HandleKind, tuple[float, float, float]] = {
            "length": (nose, cy, cz),
            "nose": (joint_a, cy, cz - hy),
            "tail": (joint_b, cy, cz - hy),
            "diameter": (mid, cy + hy, cz),
        }
    else:
        at = {
            "length": (cx + hx, cy, cz),
            "width": (cx, cy + hy, cz),
            "diameter": (cx, cy + hy, cz),
            "height": (cx, cy, cz + hz),
        }
    return tuple(HullHandle(k, _LABEL[k], f, _AXIS[k], at[k]) for k, f in fields.items())


def _bounded(field: str, value_m: float, low_m: float, label: str) -> float:
    if not math.isfinite(value_m):
        raise DesignError(
            f"hull.{field}", f"the {label} handle is not at a finite place, got {shown(value_m)}"
        )
    if value_m < low_m:
        raise DesignError(
            f"hull.{field}",
            f"the {label} would be {quantity_text(value_m * 1e3, 'mm', 0)}, below the "
            f"{quantity_text(low_m * 1e3, 'mm', 0)} a handle allows",
        )
    if value_m > MAX_SIZE_M:
        raise DesignError(
            f"hull.{field}",
            f"the {label} would be {quantity_text(value_m, 'm', 2)}, beyond the "
            f"{quantity_text(MAX_SIZE_M, 'm', 0)} a handle allows",
        )
    return float(value_m)


def _at_field(field: str, make) -> Hull:
    """Build a hull, its refusal naming the hull's field (``hull.<field>``)."""
    try:
        return make()
    except DesignError as err:
        named = err.field if err.field.startswith("hull.") else f"hull.{err.field or field}"
        raise DesignError(named, err.problem) from None


def dragged_hull(hull: Hull, kind: HandleKind, coordinate_m: float) -> Hull:
    """Return ``hull`` with its ``kind`` handle moved to ``coordinate_m`` along the handle's axis (body
    frame, m), what the handle does not size kept in place (module doc).

    Raises DesignError naming the hull field when the hull has no such handle, or the size is out of bounds
    or makes a hull its shape refuses.
    """
    fields = HANDLE_FIELDS[hull.shape]
    if kind not in fields:
        raise DesignError(
            "hull.shape",
            f"a {hull.shape} hull has no {kind} handle"
            + (" (a mesh hull's shape is its file's)" if hull.shape == "mesh" else ""),
        )
    field, label = fields[kind], _LABEL[kind]
    x = float(coordinate_m)
    cx, cy, cz = (float(v) for v in hull.centre_m)
    centre = [cx, cy, cz]
    changes: dict[str, float] = {}
    if hull.shape == "myring":
        nose, joint_a, joint_b, tail = _myring_stations(hull)
        shape = hull.myring
        a, b, c = shape.nose_length_m, shape.mid_length_m, shape.tail_length_m
        if kind == "length":  # the nose slides with its tip; the mid-body takes up the change
            b_new = b + (x - nose)
            if b_new < 0.0:
                raise DesignError(
                    "hull.mid_length_m",
                    f"the length would be {quantity_text((a + b_new + c) * 1e3, 'mm', 0)}, shorter than the "
                    f"nose and tail together ({quantity_text((a + c) * 1e3, 'mm', 0)}): shorten those by their "
                    "own handles",
                )
            _bounded("mid_length_m", a + b_new + c, MIN_SIZE_M, "length")
            changes = {"mid_length_m": b_new}
            nose_new = x
        elif kind == "nose":
            a_new = _bounded("nose_length_m", nose - x, MIN_SECTION_M, label)
            b_new = x - joint_b
            if b_new < 0.0:
                raise DesignError(
                    "hull.nose_length_m", "the nose would run into the tail: the mid-body is used up"
                )
            changes, nose_new = {"nose_length_m": a_new, "mid_length_m": b_new}, nose
        elif kind == "tail":
            c_new = _bounded("tail_length_m", x - tail, MIN_SECTION_M, label)
            b_new = joint_a - x
            if b_new < 0.0:
                raise DesignError(
                    "hull.tail_length_m", "the tail would run into the nose: the mid-body is used up"
                )
            changes, nose_new = {"tail_length_m": c_new, "mid_length_m": b_new}, nose
        else:  # diameter, about the axis; the nose tip stays where it is
            changes = {"diameter_m": _bounded("diameter_m", 2.0 * (x - cy), MIN_SIZE_M, label)}
            nose_new = nose
        new = _at_field(field, lambda: dataclasses.replace(hull, **changes))
        centre[0] = nose_new - new.myring.centroid_from_nose_m
    else:
        hx, _, _ = _half_sizes(hull)
        if kind == "length":  # the tail's end stays
            tail = cx - hx
            length = _bounded(field, x - tail, MIN_SIZE_M, label)
            changes, centre[0] = {field: length}, tail + 0.5 * length
        elif kind in ("width", "diameter"):
            changes = {field: _bounded(field, 2.0 * (x - cy), MIN_SIZE_M, label)}
        else:  # height
            changes = {field: _bounded(field, 2.0 * (x - cz), MIN_SIZE_M, label)}
        new = _at_field(field, lambda: dataclasses.replace(hull, **changes))
    return dataclasses.replace(new, centre_m=(centre[0], centre[1], centre[2]))


def _inward(design: Design, name: str, start: np.ndarray, goal: np.ndarray) -> np.ndarray | None:
    """The point nearest ``start`` on the segment to ``goal`` where component ``name`` is inside the hull
    (bisection, 0.1 mm), or None when it is not inside even at ``goal``."""
    if ce.out_of_hull_m(design, name, goal) > ce.INSIDE_TOLERANCE_M:
        return None
    lo, hi = 0.0, 1.0  # out at lo, in at hi
    span = float(np.linalg.norm(goal - start))
    while (hi - lo) * span > 1e-4:
        mid = 0.5 * (lo + hi)
        if ce.out_of_hull_m(design, name, start + mid * (goal - start)) <= 0.0:
            hi = mid
        else:
            lo = mid
    return start + hi * (goal - start)


def _components_inside(before: Design, after: Design) -> tuple[Design, tuple[tuple[str, float], ...]]:
    """Move each internal component that was inside ``before``'s hull and pokes out of ``after``'s in."""
    moved = []
    design = after
    centre = np.asarray(after.hull.centre_m, dtype=float)
    for info in ce.components(after):
        if info.mount != "internal":
            continue
        p = np.asarray(info.position_m, dtype=float)
        if ce.out_of_hull_m(design, info.name, p) <= ce.INSIDE_TOLERANCE_M:
            continue
        if ce.out_of_hull_m(before, info.name, p) > ce.INSIDE_TOLERANCE_M:
            continue  # it poked out already: the placement finding says so, the hull edit leaves it
        axis_point = np.array([p[0], centre[1], centre[2]])
        seat = _inward(design, info.name, p, axis_point)
        if seat is None:
            seat = _inward(design, info.name, axis_point, centre)
        if seat is None:
            raise DesignError(
                f"{info.field}.position_m",
                f"{shown(info.name)} would no longer fit inside the hull, not even at its centre: make the hull "
                "larger or the component smaller first",
            )
        design, _ = ce.move_component(design, info.name, seat)
        moved.append((info.name, float(np.linalg.norm(seat - p))))
    return design, tuple(moved)


def replace_hull(design: Design, hull: Hull, *, surface: HullSurface | None = None) -> tuple[Design, Resized]:
    """Return ``design`` on ``hull`` with the thrusters re-seated and the components kept inside (module
    doc), and what moved: what any change of hull requires, a handle's drag or the Hull panel's Apply.

    ``surface`` is the present hull's surface when the caller has it built (the studio does: building one
    is most of this edit's time); one of another hull is not used. Raises DesignError (naming the field)
    and changes nothing when a component fits nowhere inside the new hull.
    """
    if hull == design.hull:
        return design, Resized(hull, (), ())
    new = dataclasses.replace(design, hull=hull)
    mesh = vehicle_hull(design).mesh
    old_surface = surface if surface is not None and surface.mesh is mesh else HullSurface(mesh)
    new_surface = HullSurface(vehicle_hull(new).mesh)
    new, thrusters = reseat_thrusters(new, old_surface, new_surface)
    new, comps = _components_inside(design, new)
    return new, Resized(hull, thrusters, comps)


def resize_hull(
    design: Design, kind: HandleKind, coordinate_m: float, *, surface: HullSurface | None = None
) -> tuple[Design, Resized]:
    """Return ``design`` with its hull's ``kind`` handle at ``coordinate_m`` (:func:`dragged_hull`), the
    thrusters re-seated and the components kept inside (:func:`replace_hull`), and what moved.

    Raises DesignError (naming the field) and changes nothing when the size is refused.
    """
    return replace_hull(design, dragged_hull(design.hull, kind, coordinate_m), surface=surface)

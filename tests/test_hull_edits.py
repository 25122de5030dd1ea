"""Resizing a hull by its handles (issue 20, item 5): where each shape's handles sit, what a drag makes of
the hull (checked against hand calculations and the Myring profile's closed-form volume), the thrusters
re-seated at their stand-offs and the components kept inside, and the sizes refused with the field named."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from studio.errors import DesignError
from studio.geometry.surface import HullSurface
from studio.io.presets import load_preset
from studio.vehicle import component_edits as ce
from studio.vehicle import hull_edits as he
from studio.vehicle.analysis import vehicle_hull
from studio.vehicle.design import Hull

#: REMUS 100 (Prestero 2001, §3.1), its centroid 1 cm aft of the body origin.
REMUS = Hull(
    shape="myring",
    nose_length_m=0.191,
    mid_length_m=0.654,
    tail_length_m=0.541,
    diameter_m=0.191,
    nose_exponent=2.0,
    tail_half_angle_rad=math.radians(25.0),
    centre_m=(-0.01, 0.0, 0.0),
)


def _handles(hull: Hull) -> dict[str, he.HullHandle]:
    return {h.kind: h for h in he.hull_handles(hull)}


def _myring_volume_m3(hull: Hull) -> float:
    """π∫r² ds of the Myring profile by dense midpoint sums (not the module's Beta-function closed form)."""
    shape = hull.myring
    n = 400_000
    s = (np.arange(n) + 0.5) * shape.length_m / n
    return float(math.pi * np.sum(shape.radius_m(s) ** 2) * shape.length_m / n)


def test_each_shape_has_a_handle_per_size_on_its_surface() -> None:
    oval = Hull(shape="oval", length_m=0.52, width_m=0.25, height_m=0.2, centre_m=(0.01, 0.0, 0.02))
    h = _handles(oval)
    assert set(h) == {"length", "width", "height"}
    assert h["length"].position_m == pytest.approx((0.27, 0.0, 0.02)) and h["length"].axis == 0
    assert h["width"].position_m == pytest.approx((0.01, 0.125, 0.02)) and h["width"].axis == 1
    assert h["height"].position_m == pytest.approx((0.01, 0.0, 0.12)) and h["height"].axis == 2
    assert set(_handles(Hull(shape="cylinder", length_m=0.8, diameter_m=0.16, ends="flat"))) == {
        "length",
        "diameter",
    }
    assert set(_handles(Hull(shape="sphere", diameter_m=0.3))) == {"diameter"}
    assert set(_handles(Hull(shape="saucer", diameter_m=0.4, height_m=0.15))) == {"diameter", "height"}
    mesh = Hull(shape="mesh", file="/nowhere/hull.stl", scale_m_per_unit=1.0)
    assert he.hull_handles(mesh) == ()
    with pytest.raises(DesignError, match=r"hull\.shape: a mesh hull has no length handle"):
        he.dragged_hull(mesh, "length", 0.5)


def test_myring_handles_sit_at_the_tip_and_the_section_joints() -> None:
    h = _handles(REMUS)
    shape = REMUS.myring
    nose = -0.01 + shape.centroid_from_nose_m
    assert set(h) == {"length", "nose", "tail", "diameter"}
    assert h["length"].position_m == pytest.approx((nose, 0.0, 0.0))
    assert h["nose"].position_m == pytest.approx((nose - 0.191, 0.0, -0.0955))  # on top
    assert h["tail"].position_m == pytest.approx((nose - 0.191 - 0.654, 0.0, -0.0955))
    assert h["diameter"].axis == 1 and h["diameter"].position_m[1] == pytest.approx(0.0955)


def test_an_oval_pulled_by_its_nose_keeps_its_tail() -> None:
    oval = Hull(shape="oval", length_m=0.52, width_m=0.25, height_m=0.2)
    new = he.dragged_hull(oval, "length", 0.36)  # the nose 100 mm forward
    assert new.length_m == pytest.approx(0.62)
    assert new.centre_m[0] - 0.31 == pytest.approx(-0.26)  # the tail where it was
    wide = he.dragged_hull(oval, "width", 0.2)
    assert wide.width_m == pytest.approx(0.4) and wide.centre_m == oval.centre_m
    low = he.dragged_hull(oval, "height", 0.06)
    assert low.height_m == pytest.approx(0.12) and low.centre_m == oval.centre_m


def test_the_myring_length_handle_adds_mid_body_and_its_volume_is_a_cylinders() -> None:
    before = _handles(REMUS)
    new = he.dragged_hull(REMUS, "length", before["length"].position_m[0] + 0.1)
    assert (new.nose_length_m, new.tail_length_m) == (0.191, 0.541)
    assert new.mid_length_m == pytest.approx(0.754)
    after = _handles(new)
    assert after["length"].position_m[0] == pytest.approx(before["length"].position_m[0] + 0.1)
    # The tail's joint, and so the tail, stay where they were.
    assert after["tail"].position_m[0] == pytest.approx(before["tail"].position_m[0])
    # 100 mm more of the parallel mid-body is a cylinder of the hull's diameter: ΔV = π·R²·0.1.
    added = math.pi * 0.0955**2 * 0.1
    assert _myring_volume_m3(new) - _myring_volume_m3(REMUS) == pytest.approx(added, rel=1e-4)
    assert new.myring.volume_m3 - REMUS.myring.volume_m3 == pytest.approx(added, rel=1e-9)


def test_the_myring_joint_handles_trade_a_section_for_the_mid_body() -> None:
    h = _handles(REMUS)
    nose = he.dragged_hull(REMUS, "nose", h["nose"].position_m[0] - 0.05)
    assert nose.nose_length_m == pytest.approx(0.241) and nose.mid_length_m == pytest.approx(0.604)
    assert nose.myring.length_m == pytest.approx(REMUS.myring.length_m)
    assert _handles(nose)["length"].position_m[0] == pytest.approx(h["length"].position_m[0])
    tail = he.dragged_hull(REMUS, "tail", h["tail"].position_m[0] + 0.05)
    assert tail.tail_length_m == pytest.approx(0.591) and tail.mid_length_m == pytest.approx(0.604)
    assert _handles(tail)["nose"].position_m[0] == pytest.approx(h["nose"].position_m[0])
    fat = he.dragged_hull(REMUS, "diameter", 0.12)
    assert fat.diameter_m == pytest.approx(0.24)
    assert _handles(fat)["length"].position_m[0] == pytest.approx(h["length"].position_m[0])  # nose kept


@pytest.mark.parametrize(
    ("hull", "kind", "coordinate_m", "field", "words"),
    [
        (
            Hull(shape="oval", length_m=0.52, width_m=0.25, height_m=0.2),
            "length",
            -0.23,
            "hull.length_m",
            "below",
        ),
        (
            Hull(shape="oval", length_m=0.52, width_m=0.25, height_m=0.2),
            "width",
            30.0,
            "hull.width_m",
            "beyond",
        ),
        (
            Hull(shape="oval", length_m=0.52, width_m=0.25, height_m=0.2),
            "height",
            float("nan"),
            "hull.height_m",
            "finite",
        ),
        (REMUS, "length", -0.5, "hull.mid_length_m", "shorter than the nose and tail"),
        (REMUS, "nose", 0.6, "hull.nose_length_m", "below"),
        (REMUS, "tail", 0.5, "hull.tail_length_m", "mid-body is used up"),
        # A thinner Myring keeps its 25° tail only while tan θ ≤ 3R/c: the hull itself refuses it.
        (REMUS, "diameter", 0.03, "hull.tail_half_angle_rad", "steeper tail"),
        (
            Hull(shape="cylinder", length_m=0.5, diameter_m=0.2, ends="rounded"),
            "diameter",
            0.3,
            "hull.length_m",
            "at least its diameter",
        ),
        (
            Hull(shape="saucer", diameter_m=0.4, height_m=0.15),
            "height",
            0.25,
            "hull.height_m",
            "flatter than wide",
        ),
    ],
)
def test_a_refused_size_names_the_field(hull, kind, coordinate_m, field, words) -> None:
    with pytest.raises(DesignError) as err:
        he.dragged_hull(hull, kind, coordinate_m)
    assert err.value.field == field and words in str(err.value)


def test_a_resize_reseats_the_thrusters_at_their_stand_offs() -> None:
    design = load_preset()
    old = HullSurface(vehicle_hull(design).mesh)
    new, resized = he.resize_hull(design, "height", 0.07, surface=old)
    assert new.hull.height_m == pytest.approx(0.14)
    surface = HullSurface(vehicle_hull(new).mesh)
    for before, after in zip(design.thrusters, new.thrusters, strict=True):
        assert surface.offset_of(after.position_m) == pytest.approx(
            old.offset_of(before.position_m), abs=1e-3
        )
        assert after.direction == before.direction
    moved = dict(resized.thrusters)
    assert moved["v-top-front"] == pytest.approx(0.03, abs=0.01)  # the top came down 30 mm
    assert "re-seated" in resized.said


def _boxed(z_m: float):
    design = ce.set_component(load_preset(), "electronics", shape="box", size_m=(0.1, 0.1, 0.06))
    return ce.move_component(design, "electronics", (0.05, 0.0, z_m))[0]


def test_a_resize_keeps_a_component_inside_moving_it_toward_the_axis() -> None:
    design = _boxed(0.04)  # 10–70 mm below the axis, in a hull 100 mm deep
    new, resized = he.resize_hull(design, "height", 0.07)
    info = ce.component(new, "electronics")
    assert dict(resized.components).keys() == {"electronics"}
    assert ce.out_of_hull_m(new, "electronics", info.position_m) <= ce.INSIDE_TOLERANCE_M
    assert info.position_m[0] == pytest.approx(0.05) and info.position_m[1] == pytest.approx(0.0)
    assert info.position_m[2] < 0.04
    # It stopped as soon as it was inside: 0.1 mm further out it would poke out.
    assert ce.out_of_hull_m(new, "electronics", np.add(info.position_m, (0.0, 0.0, 2e-4))) > 0.0


def test_a_resize_that_leaves_no_room_for_a_component_is_refused() -> None:
    design = _boxed(0.0)
    with pytest.raises(DesignError) as err:
        he.resize_hull(design, "height", 0.03)  # 60 mm deep for a 60 mm box: its corners poke out
    assert err.value.field == "mass.components[1].position_m"
    assert "no longer fit" in str(err.value)


def test_resizing_to_the_same_size_changes_nothing() -> None:
    design = load_preset()
    same, resized = he.resize_hull(design, "width", 0.125)
    assert same == design and resized.said == ""


def test_a_surface_of_another_hull_is_not_used() -> None:
    design = load_preset()
    other = dataclasses.replace(design.hull, length_m=0.9)
    wrong = HullSurface(vehicle_hull(dataclasses.replace(design, hull=other)).mesh)
    a, _ = he.resize_hull(design, "height", 0.07, surface=wrong)
    b, _ = he.resize_hull(design, "height", 0.07)
    assert a == b


def test_a_new_hull_that_would_swallow_the_thrusters_has_them_re_seated_on_it() -> None:
    design = load_preset()
    bigger = dataclasses.replace(design.hull, width_m=0.4, height_m=0.3)  # h-* at y ±0.15 end up inside
    new, resized = he.replace_hull(design, bigger)
    old, surface = (HullSurface(vehicle_hull(d).mesh) for d in (design, new))
    assert {n for n, _ in resized.thrusters} == set(design.thruster_names)
    for before, after in zip(design.thrusters, new.thrusters, strict=True):
        assert surface.offset_of(after.position_m) == pytest.approx(
            old.offset_of(before.position_m), abs=1e-3
        )
    assert he.replace_hull(design, design.hull) == (design, he.Resized(design.hull, (), ()))

"""Make neutral and level: the proposal, re-analysed from scratch, is neutral, level within 0.1° and keeps
BG ≥ the margin; foam goes outside the hull, ballast inside; an impossible case says why."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from studio.geometry.mesh_queries import signed_distance
from studio.io.presets import load_preset
from studio.vehicle.analysis import NEUTRAL_TOLERANCE, analyze
from studio.vehicle.balance import DEFAULT_BG_MARGIN_M, make_neutral_and_level
from studio.vehicle.components import outside_depth_m, sample_points_m
from studio.vehicle.design import Design

LEVEL_RAD = math.radians(0.1)


def _default(extra_kg: float = 0.0, battery_dx_m: float = 0.0) -> Design:
    """The default vehicle (paper-oval-hover), ``extra_kg`` heavier in its hull, battery moved along x."""
    d = load_preset("paper-oval-hover")
    battery, *rest = d.mass.components
    assert battery.name == "battery"
    moved = dataclasses.replace(
        battery, position_m=(battery.position_m[0] + battery_dx_m, *battery.position_m[1:])
    )
    return dataclasses.replace(
        d, mass=dataclasses.replace(d.mass, mass_kg=d.mass.mass_kg + extra_kg, components=(moved, *rest))
    )


def _assert_neutral_level(design: Design, margin: float = DEFAULT_BG_MARGIN_M) -> None:
    a = analyze(design)  # from scratch: a new Design, a new analysis
    hs = a.hydrostatics
    assert abs(hs.net_buoyancy_n) <= NEUTRAL_TOLERANCE * hs.weight_n
    assert hs.trim_roll_rad is not None and hs.trim_pitch_rad is not None
    assert abs(hs.trim_pitch_rad) <= LEVEL_RAD and abs(hs.trim_roll_rad) <= LEVEL_RAD
    assert hs.metacentric_height_m >= margin - 1e-9
    assert not [w for w in a.warnings if w.code in ("component-outside-hull", "components-overlap")]


def test_the_issue_case_heavy_with_battery_aft_gets_foam_outside_the_hull_that_levels_it() -> None:
    design = _default(0.4, -0.03)
    before = analyze(design).hydrostatics
    assert before.net_buoyancy_n < -3.0 and before.trim_pitch_rad is not None
    assert math.degrees(before.trim_pitch_rad) > 20.0  # nose up, well beyond level
    p = make_neutral_and_level(design)
    assert p.action == "add-foam" and p.possible and p.design is not None
    _assert_neutral_level(p.design)
    foam = next(c for c in p.design.mass.components if c.name == p.component)
    assert foam.kind == "foam" and foam.mount == "external"
    # Outside the hull: every corner, edge and face point of the block.
    mesh = analyze(design).hull.mesh
    assert float(outside_depth_m(design.hull, mesh, sample_points_m(foam)).min()) >= 0.0
    assert float(signed_distance(mesh, sample_points_m(foam)).max()) <= 0.0  # and outside the mesh
    # Aft of the middle (it lifts the tail the battery sank) and as much net lift as the vehicle lacked.
    assert foam.position_m[0] < 0.0
    rho = design.water.density_kg_m3
    assert (rho * foam.displaced_volume_m3 - foam.mass_kg) == pytest.approx(
        -before.net_buoyancy_n / 9.81, rel=1e-9
    )
    assert "L of foam" in p.text and "level" in p.text


def test_a_vehicle_that_floats_gets_ballast_inside_the_hull() -> None:
    design = _default(-0.3, -0.01)
    p = make_neutral_and_level(design)
    assert p.action == "add-ballast" and p.design is not None
    _assert_neutral_level(p.design)
    ballast = next(c for c in p.design.mass.components if c.name == p.component)
    assert ballast.kind == "ballast" and ballast.mount == "internal"
    assert ballast.mass_kg == pytest.approx(analyze(design).hydrostatics.net_buoyancy_n / 9.81, rel=1e-9)
    mesh = analyze(design).hull.mesh
    assert float(outside_depth_m(design.hull, mesh, sample_points_m(ballast)).max()) <= 0.0
    assert float(signed_distance(mesh, sample_points_m(ballast)).min()) >= -0.002  # the mesh is faceted
    # Low in the hull (below the axis), which is what keeps BG.
    assert ballast.position_m[2] > 0.05


def test_a_neutral_vehicle_out_of_level_gets_a_component_moved_back() -> None:
    design = _default(0.0, -0.03)
    p = make_neutral_and_level(design)
    assert p.action == "move-component" and p.component == "battery" and p.design is not None
    _assert_neutral_level(p.design)
    moved = next(c for c in p.design.mass.components if c.name == "battery")
    # Hand calculation: W·x_G − B·x_B = 0 needs the battery back where it was (x = 0), within float.
    assert moved.position_m[0] == pytest.approx(0.0, abs=1e-9)
    assert "30.0 mm forward" in p.text


def test_a_chosen_component_is_the_one_moved() -> None:
    p = make_neutral_and_level(_default(0.0, -0.03), move="electronics")
    assert p.design is not None and p.component == "electronics"
    _assert_neutral_level(p.design)
    e = next(c for c in p.design.mass.components if c.name == "electronics")
    # 3 kg × 30 mm aft is balanced by 1.2 kg × 75 mm forward.
    assert e.position_m[0] == pytest.approx(3.0 * 0.03 / 1.2, rel=1e-9)


def test_bg_below_the_margin_is_raised_by_moving_a_component_down() -> None:
    design = _default()
    p = make_neutral_and_level(design, bg_margin_m=0.012)
    assert p.design is not None and p.action == "move-component"
    _assert_neutral_level(p.design, 0.012)
    assert p.bg_m == pytest.approx(0.012, rel=1e-9)


def test_impossible_foam_placement_says_why() -> None:
    # 0.2 kg heavy with 90 g·m of nose-up moment: the foam would need to sit 0.45 m aft, off a 0.26 m hull.
    p = make_neutral_and_level(_default(0.2, -0.03))
    assert p.action == "impossible" and p.design is None and not p.possible
    assert "no placement" in p.text and "off the hull" in p.text and "-450" in p.text


def test_impossible_margin_says_why() -> None:
    p = make_neutral_and_level(_default(0.4, -0.03), bg_margin_m=0.2)
    assert p.action == "impossible" and "margin" in p.text


def test_a_balanced_design_needs_nothing() -> None:
    p = make_neutral_and_level(_default())
    assert p.action == "none" and not p.possible and "nothing to do" in p.text


def test_a_given_cg_is_moved_when_the_design_gives_it() -> None:
    d = _default(0.0)
    a = analyze(d)
    cg = tuple(float(v) for v in a.mass.centre_of_gravity_m + np.array([-0.004, 0.002, 0.0]))
    given = dataclasses.replace(d, mass=dataclasses.replace(d.mass, centre_of_gravity_m=cg))
    p = make_neutral_and_level(given)
    assert p.action == "move-cg" and p.design is not None
    _assert_neutral_level(p.design)


def test_bad_arguments_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="bg_margin_m"):
        make_neutral_and_level(_default(), bg_margin_m=-1.0)
    with pytest.raises(ValueError, match="foam_density_kg_m3"):
        make_neutral_and_level(_default(0.4), foam_density_kg_m3=2000.0)

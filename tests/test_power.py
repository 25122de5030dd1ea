"""Power and endurance: station-keeping power by hand, the steady wrench against the simulator's equations of
motion, thrust against advance speed, the battery in the mass and buoyancy budget, the design file, JSON,
compare and the optimiser's power objective."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Literal

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.cli import main
from studio.errors import DesignError
from studio.io.design_yaml import design_from_dict, design_to_dict, dumps, loads, save_design
from studio.io.presets import load_preset
from studio.optimize import LayoutProblem, Objective, SearchSettings, ThrusterGroup, optimize_layout
from studio.physics.propeller import (
    advance_speeds,
    bollard_equivalent,
    bollard_equivalent_kernel,
    delivered_thrust,
    delivered_thrust_kernel,
    thrust_left,
    thrust_left_kernel,
)
from studio.sim.allocator import BoundedAllocator
from studio.sim.compare import CURRENTS_M_S, compare
from studio.sim.dynamics import STATE_BASE, state_derivative
from studio.sim.model import SimModel
from studio.vehicle.analysis import analyze
from studio.vehicle.catalog import ASSUMED_J0, CATALOG, curve
from studio.vehicle.design import Battery, Electrical, Hull, Hydrodynamics, LiftDragTable
from studio.vehicle.performance import power_case, steady_wrench

ROOT = Path(__file__).resolve().parent.parent
T200_D = 0.076


@pytest.fixture(scope="module")
def paper():
    return analyze(load_preset())


def _raw_t200(volts: float) -> np.ndarray:
    path = ROOT / "studio" / "data" / "thrusters" / "t200.csv"
    lines = [line for line in path.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    rows = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return rows[rows[:, 0] == volts]


def test_station_keeping_power_against_0_4_m_s_by_hand(paper) -> None:
    u = 0.4
    design = paper.design
    # Force from the drag model: X_u·u + X_u|u|·u|u| (the preset's calibrated surge damping), at the drag
    # centre, which is the oval's centre; heave and the trim moments from the weight and buoyancy.
    x_u = design.hydrodynamics.linear_damping["X_u"]
    x_uu = design.hydrodynamics.quadratic_damping["X_u|u|"]
    assert (x_u, x_uu) == (-0.87, -2.959)
    hs = paper.hydrostatics
    rg, rb = paper.mass.centre_of_gravity_m, paper.centre_of_buoyancy_m
    tau = np.array(
        [
            -(x_u * u + x_uu * u * u),
            0.0,
            -(hs.weight_n - hs.buoyancy_n),
            -(rg[1] * hs.weight_n - rb[1] * hs.buoyancy_n),
            -(-rg[0] * hs.weight_n + rb[0] * hs.buoyancy_n),
            0.0,
        ]
    )
    np.testing.assert_allclose(steady_wrench(paper, [u, 0, 0, 0, 0, 0]), tau, atol=1e-12)
    # Limits at the inflow: the bilinear model with the measured full-throttle shaft speed at 12 V.
    rows = _raw_t200(12.0)
    fwd, rev = rows[rows[:, 1] >= 1500], rows[rows[:, 1] <= 1500]
    n_fwd = fwd[np.argmax(fwd[:, 5]), 2] / 60.0
    n_rev = rev[np.argmin(rev[:, 5]), 2] / 60.0
    t_fwd, t_rev = fwd[:, 5].max() * 9.80665, -rev[:, 5].min() * 9.80665
    d = np.array([t.direction for t in design.thrusters])
    va = u * d[:, 0]
    keep_f = np.clip(1 - np.maximum(va, 0) / (n_fwd * T200_D * ASSUMED_J0), 0, 1)
    keep_r = np.clip(1 - np.maximum(-va, 0) / (n_rev * T200_D * ASSUMED_J0), 0, 1)
    f_max = paper.thrust_max_n * keep_f
    f_min = paper.thrust_min_n * keep_r
    # Thrust per thruster from the simulator's allocator.
    alloc = BoundedAllocator.from_layout(
        paper.allocation_matrix, f_min, f_max, reference_length_m=paper.reference_length_m
    ).allocate(tau)
    assert alloc.reachable
    f = np.asarray(alloc.thrust_n)
    # Back to the bollard thrust of the same command: undo the jets, then the inflow (bilinear model).
    jet = np.where(f >= 0, paper.jets.forward_ratio, paper.jets.reverse_ratio)
    prop = np.abs(f) / jet
    a = np.where(
        f >= 0,
        np.maximum(va, 0) / (n_fwd * T200_D * ASSUMED_J0),
        np.maximum(-va, 0) / (n_rev * T200_D * ASSUMED_J0),
    )
    t_max = np.where(f >= 0, t_fwd, t_rev)
    n_hat = (a + np.sqrt(a * a + 4 * prop / t_max)) / 2
    bollard = t_max * n_hat**2
    # Current from the measured 12 V curve (well below 1 kgf every branch rises monotonically).
    watts = 0.0
    for b, fi in zip(bollard, f):
        branch = fwd if fi >= 0 else rev[::-1]
        low = branch[np.abs(branch[:, 5]) < 1.0]
        kgf = np.r_[0.0, np.abs(low[:, 5])[low[:, 5] != 0]]
        amps = np.r_[0.0, low[:, 3][low[:, 5] != 0]]
        assert np.all(np.diff(kgf) > 0)
        watts += 12.0 * float(np.interp(b / 9.80665, kgf, amps))
    # The least-norm split is the allocator's; the report's default (least power) draws no more.
    case = power_case(paper, "station keeping", "station-keeping", u, allocation="least-norm")
    assert case.held
    assert case.allocation == "least-norm"
    np.testing.assert_allclose(case.thrust_n, f, rtol=1e-6, atol=1e-9)
    assert case.total_power_w == pytest.approx(watts, rel=0.01)
    least = paper.performance.station_keeping[0]
    assert least.allocation == "least-power"
    assert least.held
    assert least.total_power_w <= case.total_power_w
    assert 1.0 < watts < 10.0  # a few watts to hold 0.8 N against 0.4 m/s


def _level_state(nu, n) -> np.ndarray:
    x = np.zeros(STATE_BASE + n)
    x[3] = 1.0
    x[7:13] = nu
    return x


@pytest.mark.parametrize("speed", [0.0, 0.4, 1.2])
@pytest.mark.parametrize("kind", ["current", "transit"])
def test_the_steady_wrench_is_what_the_equations_of_motion_need(speed, kind) -> None:
    # An off-centre sphere with a lift table whose C_L(0) is not zero: every term of the model is in play.
    base = load_preset("paper-sphere-hover")
    table = LiftDragTable((0.0, 10.0, 30.0), (0.05, 0.12, 0.2), (0.1, 0.12, 0.2))
    design = dataclasses.replace(
        base,
        hull=dataclasses.replace(base.hull, centre_m=(0.02, -0.01, 0.01)),
        hydrodynamics=Hydrodynamics(lift_drag=table),
    )
    a = analyze(design)
    tau = steady_wrench(a, [speed, 0, 0, 0, 0, 0])
    model = SimModel.from_analysis(a)
    n = model.n_thrusters
    if kind == "current":
        model, nu = model.with_current(np.array([-speed, 0.0, 0.0])), np.zeros(6)
    else:
        nu = np.array([speed, 0, 0, 0, 0, 0.0])
    out = np.zeros(STATE_BASE + n)
    state_derivative(_level_state(nu, n), np.zeros(n), tau, model.arrays, out)
    np.testing.assert_allclose(out[7:13], 0.0, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-3.0, 3.0),
    st.floats(5.0, 80.0),
    st.floats(0.05, 0.3),
    st.floats(0.5, 1.2),
    st.floats(0.05, 1.0),
)
def test_the_bilinear_model_against_k_t_linear_in_j(va, n_max, d, j0, n_hat) -> None:
    # Fossen's form: T = ρD⁴K_T(J)n² with K_T(J) = K_T0(1 − J/J₀), J = V_a/(nD).
    rho, k_t0 = 998.0, 0.5
    t_max = rho * d**4 * k_t0 * n_max**2
    n = n_hat * n_max
    j = max(va, 0.0) / (n * d) if n > 0 else 0.0
    thrust = rho * d**4 * k_t0 * (1 - j / j0) * n * n
    j_full = max(va, 0.0) / (n_max * d)
    full = rho * d**4 * k_t0 * (1 - j_full / j0) * n_max**2
    assert thrust_left(va, n_max, d, j0) == pytest.approx(max(full / t_max, 0.0), abs=1e-12)
    if thrust >= 0 and n > 0:
        assert bollard_equivalent(thrust, va, t_max, n_max, d, j0) == pytest.approx(
            t_max * n_hat**2, rel=1e-9
        )
        assert bollard_equivalent_kernel(thrust, va, t_max, n_max, d, j0) == pytest.approx(
            float(bollard_equivalent(thrust, va, t_max, n_max, d, j0)), rel=1e-15
        )
    assert thrust_left_kernel(va, n_max, d, j0) == pytest.approx(
        float(thrust_left(va, n_max, d, j0)), rel=1e-15
    )
    if va <= 0:
        assert thrust_left(va, n_max, d, j0) == 1.0  # no credit for water pushed in from behind


def test_advance_speeds_include_the_rotation() -> None:
    nu = [0.3, -0.1, 0.05, 0.2, -0.4, 0.5]
    r = np.array([[0.1, 0.2, -0.05], [-0.2, 0.0, 0.1]])
    d = np.array([[1.0, 0.0, 0.0], [0.0, 0.6, 0.8]])
    fwd, rev = advance_speeds(nu, r, d)
    for k in range(2):
        v = np.array(nu[:3]) + np.cross(nu[3:], r[k])
        assert fwd[k] == pytest.approx(v @ d[k]) and rev[k] == pytest.approx(-v @ d[k])


def test_thrust_left_at_the_design_speeds(paper) -> None:
    n_fwd = curve("T200").at_voltage(12.0).full_throttle_speed_rps[0]
    lefts = paper.performance.thrust_left
    assert [t.speed_m_s for t in lefts] == list(paper.design.analysis.speeds_m_s)
    for t in lefts:
        # The ±45° horizontals advance at U·cos 45° into forward thrust; the verticals not at all.
        expected = 1 - t.speed_m_s * math.cos(math.pi / 4) / (n_fwd * T200_D * ASSUMED_J0)
        np.testing.assert_allclose(t.forward[:4], expected, rtol=1e-9)
        np.testing.assert_array_equal(t.forward[4:], 1.0)
        assert t.surge_capacity_n < t.bollard_surge_capacity_n
    caps = [t.surge_capacity_n for t in lefts]
    assert caps == sorted(caps, reverse=True)


def test_the_steady_top_speed_is_where_the_thrust_runs_out(paper) -> None:
    top = paper.performance.top_speeds_m_s[0]
    assert 0.5 < top < 10.0
    assert power_case(paper, "below", "transit", 0.99 * top).held
    assert not power_case(paper, "above", "transit", 1.01 * top).held


def test_a_weak_vehicle_cannot_hold_station_and_is_told(paper) -> None:
    weak = tuple(
        dataclasses.replace(t, max_forward_n=0.2, max_reverse_n=0.15) for t in paper.design.thrusters
    )
    a = analyze(dataclasses.replace(paper.design, thrusters=weak))
    held = [c.held for c in a.performance.station_keeping]
    assert held == [False, False, False]
    found = [f for f in a.performance.findings if f.code == "cannot-hold-station"]
    assert [f.numbers["speed_m_s"] for f in found] == [0.4, 0.8, 1.2]


def _battery_design(paper, *, mount: Literal["internal", "external"] = "internal", hotel: float = 0.0):
    d = paper.design
    comps = tuple(c for c in d.mass.components if c.name != "battery")
    old = next(c for c in d.mass.components if c.name == "battery")
    battery = Battery(
        energy_wh=180.0,
        voltage_v=12.0,
        mass_kg=old.mass_kg,
        volume_m3=0.0012,
        position_m=old.position_m,
        mount=mount,
    )
    return dataclasses.replace(
        d,
        mass=dataclasses.replace(d.mass, components=comps),
        electrical=Electrical(battery=battery, hotel_load_w=hotel),
    )


def test_the_battery_enters_the_mass_and_buoyancy_budget(paper) -> None:
    internal = analyze(_battery_design(paper))
    # The preset's 3 kg "battery" component moved into electrical.battery: the same mass at the same place.
    np.testing.assert_allclose(internal.mass.centre_of_gravity_m, paper.mass.centre_of_gravity_m, atol=1e-15)
    np.testing.assert_allclose(internal.mass.inertia_cg_kg_m2, paper.mass.inertia_cg_kg_m2, atol=1e-15)
    assert internal.displaced_volume_m3 == paper.displaced_volume_m3
    external = analyze(_battery_design(paper, mount="external"))
    assert external.displaced_volume_m3 == pytest.approx(paper.displaced_volume_m3 + 0.0012, rel=1e-12)
    cb = (paper.displaced_volume_m3 * paper.centre_of_buoyancy_m + 0.0012 * np.array((0.0, 0.0, 0.05))) / (
        paper.displaced_volume_m3 + 0.0012
    )
    np.testing.assert_allclose(external.centre_of_buoyancy_m, cb, atol=1e-15)
    assert external.hydrostatics.net_buoyancy_n == pytest.approx(
        paper.hydrostatics.net_buoyancy_n + 998.19 * 9.81 * 0.0012, rel=1e-9
    )
    # A battery heavier than the vehicle is refused, naming the field.
    assert internal.design.electrical.battery is not None
    heavy = dataclasses.replace(internal.design.electrical.battery, mass_kg=100.0)
    with pytest.raises(DesignError, match=r"mass\.mass_kg.*battery"):
        dataclasses.replace(internal.design, electrical=Electrical(battery=heavy))


def test_endurance_is_the_battery_over_the_load(paper) -> None:
    a = analyze(_battery_design(paper, hotel=15.0))
    for case in a.performance.cases:
        assert case.total_power_w is not None  # every thruster has a curve
        assert case.endurance_h == pytest.approx(180.0 / (case.total_power_w + 15.0), rel=1e-12)
        assert case.endurance_thrusters_only_h == pytest.approx(180.0 / case.total_power_w, rel=1e-12)
    assert paper.performance.hover.endurance_h is None  # no battery, no endurance


def test_analyze_json_carries_power_per_case_and_endurance_with_a_battery(paper, tmp_path, capsys) -> None:
    path = tmp_path / "with-battery.yaml"
    save_design(_battery_design(paper, hotel=10.0), path)
    assert main(["analyze", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    names = [
        "hover",
        *(f"station keeping {u:g} m/s" for u in (0.4, 0.8, 1.2)),
        *(f"transit {u:g} m/s" for u in (0.4, 0.8, 1.2)),
    ]
    assert list(data["power_w"]) == names
    assert list(data["endurance_h"]) == names
    a = analyze(_battery_design(paper, hotel=10.0))
    assert data["power_w"]["station keeping 0.4 m/s"] == pytest.approx(
        a.performance.station_keeping[0].total_power_w
    )
    assert data["endurance_h"]["hover"] == pytest.approx(a.performance.hover.endurance_h)
    assert data["supply_voltage_v"] == 12.0
    assert main(["analyze", "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert plain["endurance_h"] is None and plain["power_w"]["hover"] is not None


def test_the_electrical_section_round_trips_and_refuses_what_it_does_not_know(paper, tmp_path) -> None:
    design = dataclasses.replace(
        _battery_design(paper, mount="external", hotel=12.5),
        thrusters=(
            dataclasses.replace(paper.design.thrusters[0], propeller_diameter_m=0.08),
            *paper.design.thrusters[1:],
        ),
        analysis=dataclasses.replace(paper.design.analysis, currents_m_s=(0.3, 0.6)),
    )
    text = dumps(design)
    assert loads(text, base_dir=ROOT / "presets") == design
    assert "electrical:" in text and "propeller_diameter_m: 0.08" in text and "currents_m_s" in text
    # A design without them writes none of them, so files from before stay byte for byte the same.
    plain = dumps(paper.design)
    assert "electrical" not in plain and "propeller_diameter_m" not in plain and "currents_m_s" not in plain
    data = design_to_dict(design)
    data["electrical"]["battery"]["capacity_mah"] = 5000
    with pytest.raises(DesignError, match=r"electrical\.battery\.capacity_mah: unknown key"):
        design_from_dict(data)
    data = design_to_dict(design)
    data["electrical"]["supply_voltage_v"] = 16.0
    with pytest.raises(DesignError, match=r"electrical\.supply_voltage_v: 16.0 V conflicts with the battery"):
        design_from_dict(data)
    data = design_to_dict(design)
    data["electrical"]["battery"]["voltage_v"] = 14800.0
    with pytest.raises(DesignError, match=r"electrical\.battery\.voltage_v: must be in volts"):
        design_from_dict(data)


def test_compare_has_power_and_endurance_rows(paper) -> None:
    with_battery = dataclasses.replace(_battery_design(paper, hotel=5.0), name="with-battery")
    c = compare([paper.design, with_battery], simulate_rows=False)
    rows = {r.name: r for r in c.rows if r.group == "power"}
    assert rows["hover power"].values[0] == pytest.approx(paper.performance.hover.total_power_w)
    for u in CURRENTS_M_S:
        expected = power_case(paper, "", "station-keeping", u).total_power_w
        assert expected is not None
        assert rows[f"station-keeping power in {u:g} m/s current"].values[0] == pytest.approx(expected)
        endurance = rows[f"endurance in {u:g} m/s current"].values
        assert endurance[0] is None and endurance[1] == pytest.approx(180.0 / (expected + 5.0), rel=1e-9)
    assert rows["jets meeting the hull or a thruster"].values == (8, 8)
    assert rows["steady top speed ahead (thrust falling with inflow)"].better == "higher"


def test_the_power_objective_prices_station_keeping() -> None:
    sphere = load_preset("paper-sphere-hover")
    problem = LayoutProblem(
        groups=(ThrusterGroup(6, model="T200-16V"),),
        objective=Objective("power", power_current_m_s=0.4),
        offset_m=0.02,
    )
    result = optimize_layout(
        sphere, problem, SearchSettings(seed=0, max_generations=15, population=6, local_max_evaluations=100)
    )
    best = result.best
    assert (
        best is not None
        and best.score.power_w is not None
        and best.score.power_w > 0
        and best.score.value == pytest.approx(-best.score.power_w)
    )
    # The objective's power is the power report's for the result.
    check = power_case(analyze(best.design), "", "station-keeping", 0.4)
    assert check.held and check.total_power_w == pytest.approx(best.score.power_w, rel=1e-9)
    # Without a curve for every thruster there is no power to minimise.
    bare = dataclasses.replace(sphere.thrusters[0], model=None)
    design = dataclasses.replace(sphere, thrusters=(bare, *sphere.thrusters[1:]))
    fixed = dataclasses.replace(problem, fixed=(bare.name,))
    with pytest.raises(DesignError, match="'power' needs every thruster's curve"):
        optimize_layout(design, fixed, SearchSettings(max_generations=1, population=4))
    assert CATALOG["T200-16V"].curve == "t200"


def test_a_hull_choice_that_changes_drag_changes_station_keeping_power(paper) -> None:
    sphere = analyze(load_preset("paper-sphere-hover"))
    oval = power_case(paper, "", "station-keeping", 0.8).total_power_w
    round_ = power_case(sphere, "", "station-keeping", 0.8).total_power_w
    # The sphere's bluff-body drag (Hoerner) is well above the oval's calibrated surge drag.
    assert -sphere.quadratic_damping[0] > -paper.quadratic_damping[0]
    assert round_ is not None and oval is not None and round_ > oval
    assert isinstance(Hull, type)


def test_the_text_report_lists_the_power_cases(paper) -> None:
    from studio.vehicle.report import POWER_RESOLUTION_W, resolved, text_report

    text = text_report(analyze(_battery_design(paper, hotel=10.0)))
    section = text.split("\nPower (12 V; battery 180 Wh, hotel load 10 W)\n", 1)[1]
    for case in analyze(_battery_design(paper, hotel=10.0)).performance.cases:
        assert case.total_power_w is not None
        power = resolved(case.total_power_w, POWER_RESOLUTION_W)
        assert f"  {case.name:<26} {power} W, endurance {case.endurance_h:.2f} h" in section
    assert "  hover                      < 0.01 W" in section  # 5 mW of trim, not "0.00496 W"
    assert "steady top speed (thrust falling with inflow): surge " in section


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 36.0), st.floats(-2.0, 2.0), st.floats(20.0, 70.0), st.floats(0.6, 1.2))
def test_delivered_thrust_undoes_the_bollard_equivalent(thrust, va, n_max, j0) -> None:
    # The simulator's way round (command → thrust at inflow) inverts the analysis' (thrust → command).
    t_max = 36.4
    bollard = float(bollard_equivalent(thrust, va, t_max, n_max, T200_D, j0))
    assert float(delivered_thrust(bollard, va, t_max, n_max, T200_D, j0)) == pytest.approx(
        thrust, rel=1e-9, abs=1e-9
    )
    assert delivered_thrust_kernel(bollard, va, t_max, n_max, T200_D, j0) == pytest.approx(
        float(delivered_thrust(bollard, va, t_max, n_max, T200_D, j0)), rel=1e-14, abs=1e-14
    )
    # At full throttle it is the thrust left.
    assert float(delivered_thrust(t_max, va, t_max, n_max, T200_D, j0)) == pytest.approx(
        t_max * float(thrust_left(va, n_max, T200_D, j0)), rel=1e-12, abs=1e-12
    )

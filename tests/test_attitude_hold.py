"""Honest dynamics: one controller holds what the thrusters can hold, departures say when, how fast and
why, attitude errors are geodesic, and ideal thrust is the paper's 1-DoF model.

Each check has a reference that is not the code under test: the closed-form steady moment of an offset
thrust line and the zonotope's capacity, the Munk and restoring stiffnesses from the added mass and BG,
scipy's own rotation arithmetic for the quaternion errors, the paper's Eq. 11 integrated by
``surge_1dof`` (its own RK4), and the comparison's bisection against a sweep of ``simulate`` runs.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from studio.findings import of_code
from studio.io.design_yaml import dumps
from studio.io.presets import load_preset
from studio.sim.compare import STRAIGHT_RUN_DISTURBANCE_RAD_S, max_surge_speed, steady_speed
from studio.sim.departure import DEPARTURE_THRESHOLD_RAD, geodesic_angle, relative_velocity
from studio.sim.model import SimModel
from studio.sim.simulate import simulate
from studio.sim.surge_1dof import SurgeModel
from studio.vehicle.analysis import analyze

from .cli_in_process import run_cli

DISTURBANCE = STRAIGHT_RUN_DISTURBANCE_RAD_S
SPEEDS_M_S = (0.5, 1.0, 1.5, 2.0)


def _offset_weak(dz: float = 0.05, top_n: float = 1.0):
    """The paper's vehicle with its horizontal thrusters ``dz`` below the drag centre and its top (pitch)
    thrusters weak: surge thrust pitches it nose-up by F·dz, which the top pair must cancel."""
    d = load_preset()
    thrusters = []
    for t in d.thrusters:
        if t.name.startswith("h-"):
            t = dataclasses.replace(t, position_m=(t.position_m[0], t.position_m[1], dz))
        elif t.name.startswith("v-top"):
            t = dataclasses.replace(t, max_forward_n=top_n, max_reverse_n=top_n, model=None)
        thrusters.append(t)
    return dataclasses.replace(d, name="offset-weak", thrusters=tuple(thrusters))


def _hold_at(a, model: SimModel, speed: float, duration_s: float = 20.0):
    """Hold the attitude at ``speed`` (the surge force that balances its drag), disturbed at the start."""
    drag = float(model.d_lin[0] * speed + model.d_quad[0] * speed * speed)
    return simulate(
        a,
        duration_s=duration_s,
        wrench=[drag, 0, 0, 0, 0, 0],
        hold_attitude=True,
        model=model,
        initial_velocity=(speed, 0.0, 0.0, *DISTURBANCE),
    )


@pytest.mark.parametrize("preset", ["paper-oval-hover", "vectored-8-heavy-rov", "offset-weak"])
def test_attitude_hold_holds_where_the_authority_suffices_and_says_why_where_not(preset) -> None:
    design = _offset_weak() if preset == "offset-weak" else load_preset(preset)
    a = analyze(design)
    model = SimModel.from_analysis(a)
    pitch_capacity = min(-a.max_wrench[4, 0], a.max_wrench[4, 1])
    # The steady pitch moment the surge thrust's line of action asks of the other thrusters: its offset
    # from the drag centre (the alignment analysis) times the drag. The authority suffices while that is
    # well within the pitch capacity (the loop needs some in hand to stabilise the Munk moment).
    offset_z = float(np.mean([t.position_m[2] for t in design.thrusters if t.name.startswith("h-")]))
    offset_z -= float(a.hull.drag_centres_m[0][2])
    for speed in SPEEDS_M_S:
        drag = float(model.d_lin[0] * speed + model.d_quad[0] * speed * speed)
        needed = abs(offset_z) * drag
        run = _hold_at(a, model, speed)
        if needed < 0.8 * pitch_capacity:
            assert run.departure is None, (preset, speed, run.warnings)
            assert run.attitude_error_rad.max() < math.radians(3.0), (preset, speed)
            assert run.velocity_body[-1, 0] == pytest.approx(speed, rel=1e-2)  # it really went that fast
        else:
            assert needed > pitch_capacity, "the designed case must leave no doubt"
            over = np.flatnonzero(run.attitude_error_rad > DEPARTURE_THRESHOLD_RAD)
            assert over.size, (preset, speed)
            found = of_code(run.warnings, "departure-authority")
            assert len(found) == 1 and found[0].subject == "pitch"
            assert abs(found[0].numbers["t_s"] - run.t_s[over[0]]) <= 1.0
            assert run.departure is not None
            assert {"v-top-front", "v-top-aft"} <= set(run.departure.saturated_thrusters)
            assert "v-top-front" in found[0].text and "authority" in found[0].text


def test_compares_limit_speed_is_the_speed_where_simulate_departs() -> None:
    a = analyze(_offset_weak())
    model = SimModel.from_analysis(a)
    limit, force = max_surge_speed(a, model)
    assert limit is not None
    assert force < a.max_wrench[0, 1]  # limited by authority, not by the thrust
    # simulate's own limit: bisect on the speed of a held straight run (not on the comparison's thrust).
    lo, hi = 0.5, 2.0
    for _ in range(10):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _hold_at(a, model, mid).departure is None else (lo, mid)
    assert limit == pytest.approx(lo, rel=0.05)
    # And both sit just below the speed at which the offset thrust line's steady moment alone takes the
    # whole pitch capacity (closed form: d_l·u + d_q·u² = capacity / offset).
    capacity = min(-a.max_wrench[4, 0], a.max_wrench[4, 1])
    ceiling = steady_speed(model, 0, capacity / 0.05)
    assert 0.8 * ceiling < limit < ceiling


def test_the_issues_runs_now_hold_their_attitude() -> None:
    # Today's main: the paper's oval tumbles at 15 N and the heavy ROV at 20 N, with holding on.
    for preset, force in (("paper-oval-hover", 15.0), ("vectored-8-heavy-rov", 20.0)):
        run = simulate(
            load_preset(preset), duration_s=20.0, wrench=[force, 0, 0, 0, 0, 0], hold_attitude=True
        )
        assert run.departure is None and run.attitude_error_rad.max() < math.radians(1.0), preset
        # The summary's stability is at the run's peak speed, with where each plane turns unstable.
        st = run.summary["stability"]
        assert st["speed_m_s"] == pytest.approx(run.velocity_body[:, 0].max(), rel=1e-3)
        assert st["pitch_stable_up_to_m_s"] < st["speed_m_s"] and not st["pitch_stable"]


def test_three_designed_departures_are_classified_by_their_physics() -> None:
    paper = load_preset()
    a = analyze(paper)
    model = SimModel.from_analysis(a)
    speed = 1.5
    drag = float(model.d_lin[0] * speed + model.d_quad[0] * speed * speed)
    # 1. Munk: the bare oval at speed, open loop.
    run = simulate(
        a, duration_s=10.0, wrench=[drag, 0, 0, 0, 0, 0], initial_velocity=(speed, 0, 0, *DISTURBANCE)
    )
    dep = run.departure
    assert dep is not None and dep.cause == "hydrodynamic" and of_code(run.warnings, "departure-hydrodynamic")
    # Its numbers against the closed forms: the Munk stiffness (A₃₃ − A₁₁)·u² of the plane it left in,
    # beating the restoring W·BG.
    added = np.diag(a.added_mass)
    u = dep.speed_m_s
    munk = {"pitch": (added[2] - added[0]) * u * u, "yaw": (added[1] - added[0]) * u * u}[dep.plane]
    assert dep.munk_stiffness_nm_per_rad == pytest.approx(munk, rel=0.05)
    hs = a.hydrostatics
    if dep.plane == "pitch":
        assert dep.restoring_stiffness_nm_per_rad == pytest.approx(
            hs.weight_n * hs.metacentric_height_m, rel=0.02
        )
    assert dep.munk_stiffness_nm_per_rad > dep.restoring_stiffness_nm_per_rad
    # 2. Static: the CG 20 mm above the CB, at rest, open loop: it capsizes with no speed at all.
    top_heavy = dataclasses.replace(
        paper, mass=dataclasses.replace(paper.mass, centre_of_gravity_m=(0.0, 0.0, -0.02))
    )
    at = analyze(top_heavy)
    assert at.hydrostatics.metacentric_height_m < 0.0
    run = simulate(at, duration_s=10.0, initial_velocity=(0, 0, 0, *DISTURBANCE))
    dep = run.departure
    assert dep is not None and dep.cause == "static" and of_code(run.warnings, "departure-static")
    assert dep.plane in ("roll", "pitch") and dep.speed_m_s < 0.05
    assert dep.restoring_stiffness_nm_per_rad == pytest.approx(
        at.hydrostatics.weight_n * at.hydrostatics.metacentric_height_m, rel=0.05
    )
    # 3. Authority: one thruster far too weak (0.2 N at the front top) for the pitch moment that a
    # thrust line 10 cm below the drag centre asks for at 2.2 m/s, with the attitude held (at 2.5 m/s the
    # aligned layout below departs too: its top-aft thruster keeps 9 % of its reverse thrust, its jet
    # striking the hull, so pitch authority is short there without any offset, and its surge thrusters,
    # spinning up from rest into a 1.8 m/s inflow, make no thrust until they turn at half speed).
    thrusters = []
    for t in paper.thrusters:
        if t.name.startswith("h-"):
            t = dataclasses.replace(t, position_m=(t.position_m[0], t.position_m[1], 0.1))
        elif t.name == "v-top-front":
            t = dataclasses.replace(t, max_forward_n=0.2, max_reverse_n=0.2, model=None)
        thrusters.append(t)
    aw = analyze(dataclasses.replace(paper, thrusters=tuple(thrusters)))
    mw = SimModel.from_analysis(aw)
    run = _hold_at(aw, mw, 2.2, duration_s=10.0)
    dep = run.departure
    assert dep is not None and dep.cause == "authority" and of_code(run.warnings, "departure-authority")
    assert "v-top-front" in dep.saturated_thrusters and dep.plane == "pitch"
    assert dep.moment_short_nm > 0.0
    # The same layout without the offset holds at that speed: the weak thruster alone is no departure.
    aligned = analyze(
        dataclasses.replace(
            paper,
            thrusters=tuple(
                dataclasses.replace(t, max_forward_n=0.2, max_reverse_n=0.2, model=None)
                if t.name == "v-top-front"
                else t
                for t in paper.thrusters
            ),
        )
    )
    assert _hold_at(aligned, SimModel.from_analysis(aligned), 2.2, duration_s=10.0).departure is None


@pytest.mark.parametrize("pitch_deg", [90.0, 120.0])
def test_large_pitch_targets_settle_and_their_error_is_the_geodesic_angle(pitch_deg) -> None:
    target = (0.0, 0.0, 0.0, 0.0, math.radians(pitch_deg), 0.0)
    run = simulate(load_preset(), duration_s=30.0, target=target)
    assert not of_code(run.warnings, "target-not-settled") and run.departure is None
    # scipy's rotation arithmetic (scalar-last) as the reference for the final error.
    final = Rotation.from_quat(np.roll(run.quaternion[-1], -1))
    wanted = Rotation.from_euler("ZYX", [0.0, math.radians(pitch_deg), 0.0])
    error = (wanted.inv() * final).magnitude()
    assert error < math.radians(0.5)
    assert run.summary["final_attitude_error_rad"] == pytest.approx(error, abs=1e-9)
    assert run.attitude_error_rad[0] == pytest.approx(math.radians(pitch_deg), abs=1e-9)
    m = run.summary["manoeuvre"]["pitch"]
    assert m["settling_time_s"] is not None and abs(m["steady_state_error"]) < math.radians(0.5)
    # Plots get unwrapped Euler angles: no 360° jumps between samples.
    assert np.abs(np.diff(run.attitude_rpy_rad, axis=0)).max() < math.radians(30.0)


def test_geodesic_angle_against_scipy() -> None:
    rng = np.random.default_rng(3)
    # Positional: scipy ≥ 1.15 names it rng, older ones random_state.
    a, b = Rotation.random(50, rng), Rotation.random(50, rng)
    qa, qb = np.roll(a.as_quat(), 1, axis=1), np.roll(b.as_quat(), 1, axis=1)
    np.testing.assert_allclose(geodesic_angle(qa, qb), (b.inv() * a).magnitude(), atol=1e-12)
    np.testing.assert_allclose(geodesic_angle(qa, -qa), 0.0, atol=1e-12)  # q and −q are one attitude


def _neutral_on_axis():
    p = load_preset()
    return dataclasses.replace(p, mass=dataclasses.replace(p.mass, centre_of_gravity_m=(0.0, 0.0, 0.0)))


def test_ideal_thrust_is_the_papers_1dof_model() -> None:
    """Eq. 11: M·u̇ + (d_l + d_q|u_r|)·u_r = τ — for a vehicle that meets its assumptions (CG on the surge
    axis, so surge is not coupled to pitch), the full model with ideal thrust is it, to 1e-6 m/s."""
    for design, tol in ((_neutral_on_axis(), 1e-6), (load_preset(), 1e-5)):
        a = analyze(design)
        _, u, _ = SurgeModel.from_analysis(a).simulate(thrust_n=1.5, current_m_s=-0.4, duration_s=30.0)
        run = simulate(
            a,
            duration_s=30.0,
            wrench=[1.5, 0, 0, 0, 0, 0],
            hold_attitude=True,
            current_ned_m_s=(-0.4, 0.0, 0.0),
            ideal_thrust=True,
        )
        assert run.ideal_thrust and run.summary["ideal_thrust"]
        assert np.abs(run.velocity_body[:, 0] - u).max() < tol
        assert not run.warnings
    # With the thrusters' 0.1 s lag the same run is off by centimetres per second: the lag is what differs.
    lagged = simulate(
        analyze(_neutral_on_axis()),
        duration_s=30.0,
        wrench=[1.5, 0, 0, 0, 0, 0],
        hold_attitude=True,
        current_ned_m_s=(-0.4, 0.0, 0.0),
    )
    assert np.abs(lagged.velocity_body[:, 0] - u).max() > 1e-3


def test_ideal_thrust_makes_the_commanded_wrench_even_beyond_the_limits() -> None:
    a = analyze(load_preset())
    run = simulate(a, duration_s=1.0, wrench=[500.0, 0, 0, 0, 0, 0], hold_attitude=True, ideal_thrust=True)
    assert not of_code(run.warnings, "saturated", "wrench-short")
    np.testing.assert_allclose(run.wrench_residual, 0.0, atol=1e-9)
    # The thrusts it reports make the wrench (B·f = τ) and go beyond the data sheet's limits.
    b = SimModel.from_analysis(a).b
    np.testing.assert_allclose(b @ run.thrust_n[1], run.wrench_command[1], atol=1e-6)
    assert run.summary["max_thrust_fraction"] > 1.0


def test_cli_ideal_thrust_and_the_quaternion_in_json(tmp_path, capsys) -> None:
    path = tmp_path / "on-axis.yaml"
    path.write_text(dumps(_neutral_on_axis()), encoding="utf-8")
    out = run_cli(
        capsys,
        "simulate",
        str(path),
        "--duration",
        "30",
        "--wrench",
        "1.5,0,0,0,0,0",
        "--hold-attitude",
        "--current",
        "-0.4,0,0",
        "--ideal-thrust",
        "--json",
    )
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["summary"]["ideal_thrust"] is True
    q = np.array(d["attitude_quaternion_wxyz"])
    assert q.shape == (3001, 4) and np.allclose(np.linalg.norm(q, axis=1), 1.0)
    assert len(d["attitude_error_rad"]) == 3001 and max(d["attitude_error_rad"]) < 1e-6
    _, u, _ = SurgeModel.from_analysis(analyze(_neutral_on_axis())).simulate(
        thrust_n=1.5, current_m_s=-0.4, duration_s=30.0
    )
    assert abs(np.array(d["velocity_body"])[:, 0] - u).max() < 1e-6
    data = yaml.safe_load(path.read_text())
    assert data["mass"]["centre_of_gravity_m"] == [0.0, 0.0, 0.0]


def test_the_loops_least_norm_shortcut_is_the_bounded_allocators_answer() -> None:
    from studio.sim.allocator import BoundedAllocator

    a = analyze(load_preset())
    m = SimModel.from_analysis(a)
    run = simulate(
        a,
        duration_s=10.0,
        target=(1.0, 0.5, 0.0, 0.0, 0.0, 1.0),
        current_ned_m_s=(0.0, 0.3, 0.0),
        allocation="least-norm",
    )
    # The least-norm loop (the power-aware one is tests/test_power_allocation.py's): each step's bounds are the most each thruster makes at that step's inflow (a full command's thrust).
    current = np.array([0.0, 0.3, 0.0])
    v_r = relative_velocity(np.column_stack([run.position_m, run.quaternion, run.velocity_body]), current)
    nu_r = np.column_stack([v_r, run.velocity_body[:, 3:]])
    for k in range(0, run.wrench_command.shape[0], 37):
        upper = m.thrust_of(m.f_max[None, :], nu_r[k : k + 1])[0]
        lower = m.thrust_of(m.f_min[None, :], nu_r[k : k + 1])[0]
        alloc = BoundedAllocator.from_layout(m.b, lower, upper, reference_length_m=m.reference_length_m)
        want = alloc.allocate(run.wrench_command[k]).thrust_n
        np.testing.assert_allclose(
            run.thrust_command_n[k], want, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(want).max())
        )


def test_slow_thrusters_get_a_slower_loop_not_an_unstable_one() -> None:
    # A 1 s thruster lag (PythonVehicleSimulator's REMUS propeller) cannot carry the 0.8 rad/s
    # translation bandwidth; the loop is placed slower and still reaches its target.
    d = load_preset()
    slow = dataclasses.replace(
        d, thrusters=tuple(dataclasses.replace(t, time_constant_s=1.0) for t in d.thrusters)
    )
    run = simulate(slow, duration_s=60.0, target=(0.5, 0.0, 0.0, 0.0, 0.0, 0.3))
    assert not run.diverged and run.departure is None
    assert not of_code(run.warnings, "target-not-settled")

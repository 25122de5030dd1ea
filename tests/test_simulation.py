"""The 6-DoF simulator: the paper's Fig. 11 case, its 1-DoF model, pose tracking against a current,
warnings (stall, saturation, unachieved wrench, divergence), stability, manoeuvres and the CLI."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from studio.findings import codes_of, of_code
from studio.io.presets import load_preset
from studio.sim.manoeuvres import standard_manoeuvres
from studio.sim.model import SimModel
from studio.sim.simulate import simulate
from studio.sim.stability import plane_stability
from studio.sim.surge_1dof import SurgeModel, steady_surge_speed
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Design, Hull, MassSpec, Thruster

from .cli_in_process import run_cli
from .conftest import ROOT

OPPOSING = (-0.4, 0.0, 0.0)  # the vehicle heads north, the water flows south at 0.4 m/s


@pytest.fixture(scope="module")
def paper():
    return analyze(load_preset())


def test_fig_11_surge_case_settles_at_plus_0_18_m_s(paper) -> None:
    run = simulate(
        paper, duration_s=30.0, wrench=[1.5, 0, 0, 0, 0, 0], hold_attitude=True, current_ned_m_s=OPPOSING
    )
    u_final = np.mean(run.velocity_body[-100:, 0])
    assert u_final == pytest.approx(0.18, abs=0.005)
    assert run.warnings == ()
    assert np.abs(run.attitude_rpy_rad).max() < math.radians(1.0)  # the attitude really was held


def test_fig_11_without_thrust_the_vehicle_drifts_backwards(paper) -> None:
    run = simulate(
        paper, duration_s=10.0, hold_attitude=True, wrench=[0, 0, 0, 0, 0, 0], current_ned_m_s=OPPOSING
    )
    assert run.position_m[-1, 0] < -0.5
    assert np.all(np.diff(run.position_m[1:, 0]) < 0)  # negative displacement all along the first 10 s


def test_the_papers_1dof_model_agrees_with_the_full_model(paper) -> None:
    surge = SurgeModel.from_analysis(paper)
    _, u, x = surge.simulate(thrust_n=1.5, current_m_s=-0.4, duration_s=30.0)
    assert steady_surge_speed(surge, 1.5, -0.4) == pytest.approx(0.18, abs=0.005)
    assert surge.simulate(thrust_n=1.5, current_m_s=-0.4, duration_s=60.0)[1][-1] == pytest.approx(
        steady_surge_speed(surge, 1.5, -0.4), abs=1e-5
    )
    full = simulate(
        paper, duration_s=30.0, wrench=[1.5, 0, 0, 0, 0, 0], hold_attitude=True, current_ned_m_s=OPPOSING
    )
    # Thrust falls with inflow, but the allocator commands what makes 1.5 N at it: the same steady speed.
    assert np.mean(full.velocity_body[-100:, 0]) == pytest.approx(u[-1], abs=5e-4)
    # Without that loss the full model's thrust lags by the thrusters' 0.1 s and nothing else: the two are
    # the same surge motion. (With it the thrust also comes late: from rest in the 0.4 m/s inflow a
    # propeller makes nothing until it turns fast enough, the bilinear model's J₀.)
    lag_only = simulate(
        paper,
        duration_s=30.0,
        wrench=[1.5, 0, 0, 0, 0, 0],
        hold_attitude=True,
        current_ned_m_s=OPPOSING,
        model=SimModel.from_analysis(paper).without(inflow=True),
    )
    assert np.abs(lag_only.velocity_body[:, 0] - u).max() < 0.01
    assert np.abs(lag_only.position_m[:, 0] - x).max() < 0.01 * abs(
        x[-1]
    )  # within 1 % of the 4.6 m travelled
    # The paper's literal Eq. 11 (rigid-body mass only) changes the transient, not the steady state.
    literal = SurgeModel.from_analysis(paper, include_added_mass=False)
    assert literal.simulate(thrust_n=1.5, current_m_s=-0.4, duration_s=60.0)[1][-1] == pytest.approx(
        steady_surge_speed(surge, 1.5, -0.4), abs=1e-5
    )


def _heavy8() -> Design:
    """A BlueROV2-Heavy-like 6-DoF layout (4 vectored horizontal + 4 vertical at the corners)."""
    hull = Hull(shape="cylinder", length_m=0.5, diameter_m=0.2, ends="rounded")
    s = 1 / math.sqrt(2)
    ts = []
    for name, x, y, dx, dy in (
        ("hfs", 0.2, 0.16, s, -s),
        ("hfp", 0.2, -0.16, s, s),
        ("has", -0.2, 0.16, s, s),
        ("hap", -0.2, -0.16, s, -s),
    ):
        ts.append(Thruster(name, (x, y, 0.0), (dx, dy, 0.0), 36.4, 28.6, 0.1, 0.344, 0.000188, "T200-12V"))
    for name, x, y in (
        ("vfs", 0.18, 0.16),
        ("vfp", 0.18, -0.16),
        ("vas", -0.18, 0.16),
        ("vap", -0.18, -0.16),
    ):
        ts.append(
            Thruster(name, (x, y, -0.05), (0.0, 0.0, 1.0), 36.4, 28.6, 0.1, 0.344, 0.000188, "T200-12V")
        )
    volume = math.pi * 0.1**2 * 0.3 + 4 / 3 * math.pi * 0.1**3 + 8 * 0.000188
    mass = MassSpec(mass_kg=998.19 * volume, centre_of_gravity_m=(0.0, 0.0, 0.01))
    return Design(name="heavy8", hull=hull, mass=mass, thrusters=tuple(ts))


@pytest.mark.parametrize("which", ["paper", "heavy8"])
def test_pose_tracking_reaches_and_holds_a_target_against_a_current(which) -> None:
    design = load_preset() if which == "paper" else _heavy8()
    a = analyze(design)
    assert a.allocation.rank == 6
    target = (1.0, 0.0, 0.0, 0.0, 0.0, math.pi / 2)  # 1 m ahead and a 90° turn
    run = simulate(a, duration_s=60.0, target=target, current_ned_m_s=(0.0, 0.4, 0.0))
    last = run.t_s > 45.0
    err_pos = np.linalg.norm(run.position_m[last] - np.array(target[:3]), axis=1)
    err_yaw = np.abs((run.attitude_rpy_rad[last, 2] - target[5] + math.pi) % (2 * math.pi) - math.pi)
    assert err_pos.max() < 0.02 and err_yaw.max() < math.radians(1.0), run.summary["final_pose_error"]
    assert np.abs(run.attitude_rpy_rad[last, :2]).max() < math.radians(1.0)
    assert not run.diverged and not of_code(run.warnings, "target-not-settled")


def test_rank_deficient_layout_says_which_dof_it_cannot_follow(paper) -> None:
    design = load_preset()
    horizontal = tuple(t for t in design.thrusters if t.name.startswith("h-"))
    a = analyze(dataclasses.replace(design, thrusters=horizontal))
    run = simulate(a, duration_s=2.0, wrench=[5.0, 0, 3.0, 0, 0, 0])
    short = of_code(run.warnings, "wrench-short")
    assert len(short) == 1 and short[0].subject == "heave" and "not achieved" in short[0].text
    assert np.abs(run.wrench_residual[:, 2]).min() == pytest.approx(3.0)
    assert np.abs(run.wrench_residual[:, 0]).max() < 1e-9  # surge is delivered


def test_saturation_and_unachieved_wrench_are_reported(paper) -> None:
    run = simulate(paper, duration_s=2.0, wrench=[500.0, 0, 0, 0, 0, 0], hold_attitude=True)
    assert codes_of(run.warnings) >= {"saturated", "wrench-short"}
    fwd = run.thrust_command_n.max(axis=0)
    assert np.all(run.thrust_command_n <= paper.thrust_max_n + 1e-9)
    assert np.all(run.thrust_command_n >= paper.thrust_min_n - 1e-9)
    assert fwd[:4] == pytest.approx(paper.thrust_max_n[:4])


def test_pitch_beyond_the_stall_angle_is_reported(paper) -> None:
    # Holding station nose-up 25° in a horizontal current: the water meets the hull at 25° (the paper's
    # "pitching angle" in its CFD), beyond the 15° stall of its C_L table.
    run = simulate(
        paper, duration_s=20.0, target=(0.0, 0.0, 0.0, 0.0, math.radians(25.0), 0.0), current_ned_m_s=OPPOSING
    )
    assert of_code(run.warnings, "stall")
    level = simulate(paper, duration_s=20.0, target=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0), current_ned_m_s=OPPOSING)
    assert not of_code(level.warnings, "stall")


def test_a_lag_the_step_cannot_integrate_is_refused_up_front_with_the_numbers(paper) -> None:
    from studio.errors import DesignError

    design = load_preset()
    fast = tuple(dataclasses.replace(t, time_constant_s=0.01) for t in design.thrusters)
    a = analyze(dataclasses.replace(design, thrusters=fast))
    # RK4 is unstable for a 10 ms lag at dt = 0.1 s (dt/T = 10 > 2.785): refused before the run, not after.
    with pytest.raises(DesignError, match=r"thrusters\[0\]\.time_constant_s") as err:
        simulate(a, duration_s=20.0, dt=0.1, wrench=[20.0, 0, 0, 0, 0, 0])
    assert "0.01 s" in str(err.value) and "dt = 0.1 s" in str(err.value) and "0.04 s" in str(err.value)
    # The same lag at a step that can integrate it runs; ideal thrust has no lag to integrate.
    assert not simulate(a, duration_s=1.0, dt=0.01, wrench=[20.0, 0, 0, 0, 0, 0]).diverged
    assert not simulate(a, duration_s=1.0, dt=0.1, wrench=[20.0, 0, 0, 0, 0, 0], ideal_thrust=True).diverged


def test_divergence_stops_the_run_and_says_so(paper) -> None:
    # An ideal actuator pushing a billion newtons: the vehicle is past any sane speed within a step or two.
    run = simulate(paper, duration_s=5.0, wrench=[1e9, 0, 0, 0, 0, 0], ideal_thrust=True)
    assert run.diverged and of_code(run.warnings, "run-diverged")
    assert np.isfinite(run.velocity_body).all() and np.isfinite(run.position_m).all()
    assert run.t_s[-1] < 5.0


def test_stability_indicator_finds_the_munk_instability(paper) -> None:
    model = SimModel.from_analysis(paper)
    cruising = plane_stability(model, 1.0)
    assert not cruising.yaw_stable  # a streamlined hull is open-loop unstable in yaw
    assert not cruising.pitch_stable  # and, at 1 m/s, in pitch: the Munk moment beats W·BG
    slow = plane_stability(model, 0.05)
    assert slow.pitch_stable  # at a crawl the metacentric restoring moment wins
    assert any("unstable in yaw" in s for s in cruising.describe())


def test_a_sphere_has_no_munk_moment() -> None:
    hull = Hull(shape="sphere", diameter_m=0.3)
    design = Design(
        name="ball",
        hull=hull,
        mass=MassSpec(mass_kg=998.19 * math.pi / 6 * 0.027, centre_of_gravity_m=(0.0, 0.0, 0.01)),
        thrusters=(Thruster("t", (0.0, 0.16, 0.0), (1.0, 0.0, 0.0), 10.0, 8.0),),
    )
    st = plane_stability(SimModel.from_analysis(analyze(design)), 1.0)
    assert st.pitch_stable and st.yaw_stable


def test_standard_manoeuvres_give_metrics_for_every_dof(paper) -> None:
    results = {m.dof: m for m in standard_manoeuvres(paper)}
    assert set(results) == {"surge", "sway", "heave", "roll", "pitch", "yaw"}
    for dof, m in results.items():
        assert m.skipped_because is None and m.metrics is not None
        assert m.metrics.rise_time_s is not None and m.metrics.rise_time_s > 0.0
        overshoot = m.metrics.overshoot_percent
        assert m.metrics.settling_time_s is not None and overshoot is not None and overshoot < 10.0, dof
        assert abs(m.metrics.steady_state_error) < 0.01 * abs(m.step)


def test_manoeuvres_skip_a_dof_the_layout_cannot_control() -> None:
    design = load_preset()
    horizontal = tuple(t for t in design.thrusters if t.name.startswith("h-"))
    results = {
        m.dof: m
        for m in standard_manoeuvres(dataclasses.replace(design, thrusters=horizontal), duration_s=5.0)
    }
    assert results["pitch"].metrics is None and "cannot be controlled" in str(
        results["pitch"].skipped_because
    )
    assert results["surge"].metrics is not None


def test_bad_arguments_name_the_field(paper) -> None:
    from studio.errors import DesignError

    with pytest.raises(DesignError, match="duration_s"):
        simulate(paper, duration_s=-1.0)
    with pytest.raises(DesignError, match="wrench"):
        simulate(paper, duration_s=1.0, wrench=[1, 2, 3])
    with pytest.raises(DesignError, match="target"):
        simulate(paper, duration_s=1.0, target=(0, 0, 0, 0, 0, 0), wrench=[0] * 6)


def test_state_derivative_does_not_mutate_its_inputs(paper) -> None:
    from studio.sim.dynamics import state_derivative
    from studio.sim.integrator import initial_state

    model = SimModel.from_analysis(paper).with_current(np.array([0.3, 0.1, 0.0]))
    x = initial_state(model.n_thrusters, velocity=(0.2, 0.1, 0.0, 0.1, 0.2, 0.3))
    f = np.linspace(-5, 5, model.n_thrusters)
    tau = np.array([1.0, 0, 0, 0, 0, 0])
    args = [a for a in model.arrays if isinstance(a, np.ndarray)]
    before = [a.copy() for a in (x, f, tau, *args)]
    state_derivative(x, f, tau, model.arrays, np.empty_like(x))
    for a, b in zip((x, f, tau, *args), before):
        assert np.array_equal(a, b)


def test_cli_simulate_json(capsys) -> None:
    preset = ROOT / "presets" / "paper-oval-hover.yaml"
    out = run_cli(
        capsys,
        "simulate",
        str(preset),
        "--duration",
        "30",
        "--wrench",
        "1.5,0,0,0,0,0",
        "--hold-attitude",
        "--current",
        "-0.4,0,0",
        "--json",
    )
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert {
        "t_s",
        "position_m",
        "attitude_rpy_rad",
        "velocity_body",
        "thrust_n",
        "warnings",
        "summary",
    } <= set(d)
    assert d["summary"]["mean_velocity_last_1s"][0] == pytest.approx(0.18, abs=0.005)
    assert len(d["thrust_n"]) == 8 and len(d["t_s"]) == 3001
    done = run_cli(capsys, "simulate", str(preset), "--duration", "20", "--target", "1,0,0,0,0,90")
    assert done.returncode == 0, done.stderr
    text = done.stdout
    assert "pose tracking" in text and "yaw" in text


def test_cli_simulate_rejects_a_bad_vector(capsys) -> None:
    out = run_cli(capsys, "simulate", "--duration", "1", "--wrench", "1,2")
    assert out.returncode == 2 and "--wrench" in out.stderr and "6 comma-separated" in out.stderr


def test_batch_preview_matches_single_runs(paper) -> None:
    from studio.sim.allocator import BoundedAllocator
    from studio.sim.batch import preview_batch
    from studio.sim.integrator import initial_state, run_open_loop

    design = load_preset()
    small = analyze(dataclasses.replace(design, thrusters=design.thrusters[:6]))
    models = [SimModel.from_analysis(paper), SimModel.from_analysis(small)]
    wrench = np.array([3.0, 1.0, 0.0, 0.0, 0.0, 0.2])
    batch = preview_batch(models, wrench, duration_s=5.0)
    assert not batch.diverged.any()
    for i, m in enumerate(models):
        f = (
            BoundedAllocator.from_layout(m.b, m.f_min, m.f_max, reference_length_m=m.reference_length_m)
            .allocate(wrench)
            .thrust_n
        )
        states = np.empty((501, 13 + m.n_thrusters))
        run_open_loop(
            initial_state(m.n_thrusters), f.reshape(1, -1), np.zeros((1, 6)), 0.01, m.arrays, states
        )
        np.testing.assert_allclose(
            batch.final_states[i, : 13 + m.n_thrusters], states[-1], rtol=1e-12, atol=1e-12
        )


def test_a_scheduled_wrench_switches_at_its_times(paper) -> None:
    schedule = [(0.0, [0.0] * 6), (2.0, [10.0, 0, 0, 0, 0, 0]), (4.0, [0.0] * 6)]
    run = simulate(paper, duration_s=6.0, wrench=schedule, hold_attitude=True)
    t = run.t_s[:-1]
    surge = run.wrench_command[:, 0]
    assert np.all(surge[t < 2.0 - 1e-9] == 0.0) and np.all(surge[(t >= 2.0) & (t < 4.0 - 1e-9)] == 10.0)
    assert np.all(surge[t >= 4.0] == 0.0)
    k2, k4 = np.searchsorted(run.t_s, [2.0, 4.0])
    assert abs(run.position_m[k2, 0]) < 1e-3 < run.position_m[k4, 0]


def test_summary_reports_stability_at_the_operating_speed(paper) -> None:
    run = simulate(
        paper, duration_s=30.0, wrench=[1.5, 0, 0, 0, 0, 0], hold_attitude=True, current_ned_m_s=OPPOSING
    )
    st = run.summary["stability"]
    assert st["speed_m_s"] == pytest.approx(0.58, abs=0.01)
    assert st["yaw_stable"] is False  # the held attitude is what keeps this run straight
    json.dumps(run.summary, allow_nan=False)


def _offset_hull(dz: float = 0.05):
    design = load_preset()
    hull = dataclasses.replace(design.hull, centre_m=(0.0, 0.0, dz))
    thrusters = tuple(
        dataclasses.replace(t, position_m=(t.position_m[0], t.position_m[1], t.position_m[2] + dz))
        if t.direction[2] != 0
        else t
        for t in design.thrusters
    )
    return dataclasses.replace(design, hull=hull, thrusters=thrusters)


def test_drag_acts_at_the_drag_centre_as_the_analysis_says() -> None:
    from studio.sim.dynamics import state_derivative
    from studio.sim.integrator import initial_state

    a = analyze(_offset_hull(0.05))
    surge = a.alignment[0]
    assert surge.parasitic_moment_nm_per_n is not None
    assert surge.parasitic_moment_nm_per_n[1] == pytest.approx(-0.05)  # thrust at z = 0, drag at z = 0.05
    model = SimModel.from_analysis(a).without(restoring=True, lift=True)
    u = 0.5
    drag = model.d_lin[0] * u + model.d_quad[0] * u * u
    x = initial_state(model.n_thrusters, velocity=(u, 0, 0, 0, 0, 0))
    out = np.empty_like(x)
    state_derivative(
        x,
        np.zeros(model.n_thrusters),
        np.array([drag, 0, 0, 0, 0, 0]),
        model.arrays,
        out,
    )
    wrench = model.mass_matrix @ out[7:13]
    assert wrench[0] == pytest.approx(0.0, abs=1e-9)
    # The same parasitic moment per newton of drag as the analysis reports.
    assert wrench[4] == pytest.approx(surge.parasitic_moment_nm_per_n[1] * drag, rel=1e-9)


def test_given_added_mass_refers_to_the_hull_centre_and_keeps_m_a_positive_definite() -> None:
    design = _offset_hull(0.05)
    computed = analyze(design)
    lamb = np.diag(computed.hull.added_mass_centre)
    given = dataclasses.replace(
        design,
        hydrodynamics=dataclasses.replace(
            design.hydrodynamics, added_mass={"Y_vdot": -float(lamb[1]), "K_pdot": -float(lamb[3])}
        ),
    )
    a = analyze(given)
    np.testing.assert_allclose(a.added_mass, computed.added_mass, rtol=1e-12, atol=1e-12)
    assert np.linalg.eigvalsh(a.added_mass).min() > 0.0


def test_total_lift_is_the_tables_lift(paper) -> None:
    from studio.sim.dynamics import state_derivative
    from studio.sim.integrator import initial_state

    model = SimModel.from_analysis(paper).without(restoring=True)
    table = paper.lift_drag
    speed, alpha = 0.58, math.radians(10.0)
    u, w = speed * math.cos(alpha), speed * math.sin(alpha)
    x = initial_state(model.n_thrusters, velocity=(u, 0, w, 0, 0, 0))
    out = np.empty_like(x)
    state_derivative(x, np.zeros(model.n_thrusters), np.zeros(6), model.arrays, out)
    force = (model.mass_matrix @ out[7:13])[[0, 2]]
    normal = np.array([math.sin(alpha), -math.cos(alpha)])
    expected = 0.5 * 998.19 * paper.hull.reference_area_m2 * speed**2 * table.lift_coefficient[1]
    assert force @ normal == pytest.approx(expected, rel=1e-9)


def test_station_keeping_in_the_papers_strongest_current(paper) -> None:
    run = simulate(
        paper, duration_s=60.0, target=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0), current_ned_m_s=(-1.2, 0.0, 0.0)
    )
    assert not of_code(run.warnings, "target-not-settled"), run.warnings
    assert np.abs(run.attitude_rpy_rad).max() < math.radians(5.0)
    assert abs(run.summary["final_velocity_body"][0]) < 1e-3  # held in place, not drifting


def test_stalled_counts_oblique_flow_only() -> None:
    from studio.sim.simulate import stalled

    stall = math.radians(15.0)
    alpha = np.radians([10.0, 25.0, -25.0, 80.0, 25.0])
    speed = np.array([0.5, 0.5, 0.5, 0.5, 0.05])
    assert stalled(alpha, speed, stall).tolist() == [False, True, True, False, False]
    assert not stalled(alpha, speed, None).any()  # no table, no stall

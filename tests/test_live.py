"""The live simulation: chunked runs equal one-piece runs, edits apply under a running vehicle."""

from __future__ import annotations

import dataclasses
import math
import threading

import numpy as np
import pytest

from studio.io.presets import load_preset
from studio.sim.simulate import simulate
from studio.ui.live import LiveRunner, LiveSimulation
from studio.vehicle.analysis import analyze


@pytest.fixture(scope="module")
def paper():
    return analyze(load_preset())


def test_chunked_live_run_equals_the_one_piece_simulation(paper) -> None:
    live = LiveSimulation(paper)
    live.current_ned = np.array([-0.4, 0.0, 0.0])
    live.set_current(live.current_ned)
    live.drive_wrench(np.array([1.5, 0, 0, 0, 0, 0]), hold_attitude=True)
    for _ in range(30):
        frame = live.advance(1.0 / 3.0)  # 30 chunks of about 33 steps, 10 s in all
    whole = simulate(
        paper,
        duration_s=frame.t_s,
        wrench=[1.5, 0, 0, 0, 0, 0],
        hold_attitude=True,
        current_ned_m_s=(-0.4, 0.0, 0.0),
    )
    np.testing.assert_allclose(frame.position_m, whole.position_m[-1], atol=1e-9)
    np.testing.assert_allclose(frame.velocity_body, whole.velocity_body[-1], atol=1e-9)


def test_pose_tracking_live_reaches_the_target(paper) -> None:
    live = LiveSimulation(paper)
    live.track(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, math.pi / 2]))
    for _ in range(60):
        frame = live.advance(0.5)
    assert np.linalg.norm(frame.position_m - [1.0, 0.0, 0.0]) < 0.02
    assert frame.attitude_rpy_rad[2] == pytest.approx(math.pi / 2, abs=0.02)
    assert len(live.trail) > 10


def test_editing_the_layout_keeps_the_running_vehicle(paper) -> None:
    live = LiveSimulation(paper)
    live.drive_wrench(np.array([10.0, 0, 0, 0, 0, 0]))
    before = live.advance(2.0)
    design = load_preset()
    moved = dataclasses.replace(design.thrusters[0], position_m=(0.12, 0.15, 0.0))
    live.set_design(analyze(dataclasses.replace(design, thrusters=(moved, *design.thrusters[1:]))))
    np.testing.assert_array_equal(
        live.x[:13], np.concatenate([before.position_m, before.quaternion, before.velocity_body])
    )
    after = live.advance(1.0)
    assert after.t_s > before.t_s and after.position_m[0] > before.position_m[0]
    # Removing a thruster keeps the others' thrust states by name.
    fewer = analyze(dataclasses.replace(design, thrusters=design.thrusters[1:]))
    thrust_before = dict(zip(live.model.thruster_names, live.x[13:]))
    live.set_design(fewer)
    assert dict(zip(live.model.thruster_names, live.x[13:])) == {
        k: v for k, v in thrust_before.items() if k != design.thrusters[0].name
    }


def test_saturation_is_flagged_per_thruster(paper) -> None:
    live = LiveSimulation(paper)
    live.drive_wrench(np.array([500.0, 0, 0, 0, 0, 0]))
    frame = live.advance(0.5)
    assert frame.saturated[:4].all() and np.abs(frame.residual[0]) > 100.0


def test_runner_advances_in_the_background_and_stops(paper) -> None:
    live = LiveSimulation(paper)
    live.drive_wrench(np.array([5.0, 0, 0, 0, 0, 0]))
    got = threading.Event()
    frames = []

    def on_frame(frame) -> None:
        frames.append(frame)
        if len(frames) >= 5:
            got.set()

    runner = LiveRunner(live, on_frame, fps=50.0)
    runner.start()
    runner.play()
    assert got.wait(timeout=10.0)
    runner.stop()
    count = runner.frames
    assert frames[-1].t_s > frames[0].t_s
    assert runner.frames == count  # stopped: no more frames


def test_reset_puts_the_vehicle_back_at_the_design_pose_and_returns_that_frame(paper) -> None:
    live = LiveSimulation(paper)
    live.drive_wrench(np.array([10.0, 0, 5.0, 0, 0, 0]))
    moved = live.advance(2.0)
    assert np.linalg.norm(moved.position_m) > 0.1 and live.trail
    frame = live.reset()  # the runner need not be playing: the frame comes back at once
    assert frame.t_s == 0.0 and np.array_equal(frame.position_m, np.zeros(3))
    assert np.array_equal(frame.quaternion, [1.0, 0.0, 0.0, 0.0]) and np.array_equal(
        frame.velocity_body, np.zeros(6)
    )
    assert np.array_equal(frame.thrust_n, np.zeros(len(frame.thruster_names))) and frame.findings == ()
    assert len(live.trail) == 1 and not live.integral.any()
    # LiveRunner.reset hands the frame to the view even while paused.
    got = []
    runner = LiveRunner(live, got.append, fps=50.0)
    runner.reset()
    assert len(got) == 1 and got[0].t_s == 0.0


def test_frames_carry_per_thruster_thrust_and_saturation(paper) -> None:
    live = LiveSimulation(paper)
    assert live.thrust_limits_n.shape == (8, 2) and (live.thrust_limits_n[:, 0] < 0).all()
    assert live.capacity_si.shape == (6, 2)
    live.drive_wrench(np.array([500.0, 0, 0, 0, 0, 0]))
    frame = live.advance(1.0)
    assert frame.thrust_fraction is not None and frame.thrust_command_n is not None
    assert frame.thruster_names == paper.design.thruster_names
    np.testing.assert_allclose(frame.thrust_fraction[:4], 1.0, atol=1e-3)  # the surge four at their limit
    assert frame.saturated[:4].all() and not frame.saturated[4:].any()
    np.testing.assert_allclose(frame.thrust_command_n[:4], paper.thrust_max_n[:4])


def test_a_live_departure_is_the_one_simulate_reports(paper) -> None:
    # The bare oval in open loop at 1.5 m/s departs; in 1/30 s frames the live run finds the same moment.
    model_drag = 0.87 * 1.5 + 2.959 * 1.5**2
    whole = simulate(
        paper,
        duration_s=3.0,
        wrench=[model_drag, 0, 0, 0, 0, 0],
        initial_velocity=(1.5, 0, 0, 0.02, 0.02, 0.02),
    )
    assert whole.departure is not None
    live = LiveSimulation(paper)
    x = live.x.copy()
    x[7:13] = (1.5, 0, 0, 0.02, 0.02, 0.02)
    live._runner.set_state(x)
    live.drive_wrench(np.array([model_drag, 0, 0, 0, 0, 0]), hold_attitude=False)
    for _ in range(90):
        frame = live.advance(1.0 / 30.0)
    assert frame.departure is not None
    assert frame.departure.t_s == pytest.approx(whole.departure.t_s, abs=1e-9)
    assert frame.departure.cause == whole.departure.cause == "hydrodynamic"
    codes = [f.code for f in frame.findings]
    assert codes.count("departure-hydrodynamic") == 1  # one per kind, however many frames since
    assert "open-loop-unstable" in codes
    # A new command starts a new watch: the departure is cleared.
    live.drive_wrench(np.zeros(6))
    assert live.frame().departure is None


def test_ideal_thrust_can_be_switched_under_the_running_vehicle(paper) -> None:
    live = LiveSimulation(paper)
    live.drive_wrench(np.array([500.0, 0, 0, 0, 0, 0]))
    live.set_ideal_thrust(True)
    frame = live.advance(0.5)
    assert not frame.saturated.any() and np.abs(frame.residual).max() < 1e-9
    assert (
        frame.thrust_fraction is not None and frame.thrust_fraction.max() > 1.0
    )  # beyond the data sheet, as ideal thrust may be


def test_a_plane_no_thruster_turns_is_said_in_the_live_run_as_simulate_says_it() -> None:
    # The torpedo's thrusters make no roll moment: held, its roll runs open loop, in simulate() and here.
    a = analyze(load_preset("torpedo-auv"))
    live = LiveSimulation(a)
    live.drive_wrench(np.array([5.0, 0, 0, 0, 0, 0]), hold_attitude=True)
    frame = live.advance(0.5)
    said = {f.code: f for f in frame.findings}
    assert "plane-not-held" in said and said["plane-not-held"].subject == "roll"
    run = simulate(a, duration_s=0.5, wrench=(5.0, 0, 0, 0, 0, 0), hold_attitude=True)
    assert any(w.code == "plane-not-held" and w.subject == "roll" for w in run.warnings)
    live.drive_wrench(np.array([5.0, 0, 0, 0, 0, 0]), hold_attitude=False)
    assert "plane-not-held" not in {f.code for f in live.advance(0.1).findings}


def test_the_trail_takes_a_point_only_once_the_vehicle_moved_a_trail_step(paper) -> None:
    """Points at least ``TRAIL_STEP_M`` apart, the last within a step of the vehicle; frames that move less
    leave the trail (and its revision, which the view redraws on) as it was."""
    from studio.ui.live import TRAIL_STEP_M

    live = LiveSimulation(paper)
    live.drive_wrench(np.array([0.0, 0, 0, 0, 0, 0]))
    unchanged = 0
    for _ in range(60):  # hovering: at most a slow settle
        revision, points = live.trail_revision, len(live.trail)
        live.advance(1.0 / 30.0)
        if live.trail_revision == revision:
            unchanged += 1
            assert len(live.trail) == points
    assert unchanged > 0, "a hovering vehicle still changed the trail every frame"
    live.drive_wrench(np.array([30.0, 0, 0, 0, 0, 0]))
    for _ in range(90):
        frame = live.advance(1.0 / 30.0)
        trail = np.array(live.trail)
        steps = np.linalg.norm(np.diff(trail, axis=0), axis=1)
        assert (steps >= TRAIL_STEP_M).all()
        assert np.linalg.norm(frame.position_m - trail[-1]) < TRAIL_STEP_M
    assert np.linalg.norm(live.trail[-1]) > 0.1  # it did follow the surge
    before = live.trail_revision
    live.reset()
    assert len(live.trail) == 1 and live.trail_revision != before

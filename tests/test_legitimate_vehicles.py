"""Legitimate vehicles never crash the simulator (issue 21, item 7).

Each case is the shipped paper preset with one thing taken away — a linear damping coefficient, all linear
damping in translation (the paper's Eq. 11 model: quadratic drag only), all rotational damping, the lift
table, all but one thruster, the metacentric height — and each runs open loop, with its attitude held
and (where it makes sense) tracking a pose, to the end, with finite numbers. Where a plane cannot be held
(no thruster makes its moment) the run says so in words and runs that plane open loop; a plane that is
neither damped nor restored is reported as neutral, not as a division by zero.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
import yaml

from studio.findings import codes_of, of_code
from studio.io.design_yaml import design_from_dict, dumps
from studio.io.presets import preset_path
from studio.physics.damping import LINEAR_DAMPING_NAMES, QUADRATIC_DAMPING_NAMES
from studio.physics.open_loop import NEUTRAL_RATE_1_S
from studio.sim.simulate import MAX_STEPS, simulate
from studio.vehicle.analysis import analyze

from .cli_in_process import run_cli

OPPOSING = (-0.4, 0.0, 0.0)  # the vehicle heads north, the water flows south at 0.4 m/s
#: The paper's Fig. 11 surge case: 1.5 N against 0.4 m/s gives 0.58 m/s through the water.
FIG_11_THRUST_N = 1.5
FIG_11_RELATIVE_SPEED_M_S = 0.58


def _linear(**values: float) -> Callable[[dict[str, Any]], None]:
    def edit(d: dict[str, Any]) -> None:
        d["hydrodynamics"].setdefault("linear_damping", {}).update(values)

    return edit


def _no_rotational_damping(d: dict[str, Any]) -> None:
    hd = d.setdefault("hydrodynamics", {})
    hd.setdefault("linear_damping", {}).update(dict.fromkeys(LINEAR_DAMPING_NAMES[3:], 0.0))
    hd.setdefault("quadratic_damping", {}).update(dict.fromkeys(QUADRATIC_DAMPING_NAMES[3:], 0.0))


def _quadratic_only(d: dict[str, Any]) -> None:
    """The paper's Eq. 11 model: no linear damping in translation, the surge drag all quadratic and
    calibrated to Fig. 11 (1.5 N at 0.58 m/s through the water)."""
    d["hydrodynamics"]["linear_damping"] = dict.fromkeys(LINEAR_DAMPING_NAMES[:3], 0.0)
    d["hydrodynamics"]["quadratic_damping"] = {"X_u|u|": -FIG_11_THRUST_N / FIG_11_RELATIVE_SPEED_M_S**2}


def _no_lift(d: dict[str, Any]) -> None:
    del d["hydrodynamics"]["lift_drag"]


def _single_thruster(d: dict[str, Any]) -> None:
    d["thrusters"] = d["thrusters"][:1]


def _neutrally_stable(d: dict[str, Any]) -> None:
    """BG = 0: the CG put on the CB (as the analysis finds it), so nothing restores roll or pitch."""
    cb = analyze(design_from_dict(d)).centre_of_buoyancy_m
    d["mass"]["centre_of_gravity_m"] = [float(c) for c in cb]


def _neutral_and_undamped(d: dict[str, Any]) -> None:
    _neutrally_stable(d)
    _no_rotational_damping(d)


CASES: dict[str, Callable[[dict[str, Any]], None]] = {
    **{f"no {name}": _linear(**{name: 0.0}) for name in LINEAR_DAMPING_NAMES},
    "quadratic drag only in translation (Eq. 11)": _quadratic_only,
    "no rotational damping": _no_rotational_damping,
    "no lift table": _no_lift,
    "a single thruster": _single_thruster,
    "neutrally stable (BG = 0)": _neutrally_stable,
    "neutrally stable and undamped": _neutral_and_undamped,
}


def _sphere_without_rotational_damping() -> dict[str, Any]:
    """The paper's sphere with no rotational damping: no Munk moment and nothing damping yaw, so the yaw
    plane has an eigenvalue of exactly zero (it raised ZeroDivisionError in the stability summary)."""
    d = yaml.safe_load(preset_path("paper-sphere-hover").read_text())
    _no_rotational_damping(d)
    return d


def _finite(run) -> None:
    assert not run.diverged, [str(w) for w in run.warnings]
    for name in ("position_m", "quaternion", "velocity_body", "thrust_n", "attitude_error_rad"):
        assert np.isfinite(getattr(run, name)).all(), name
    assert len(run.t_s) == 301
    for line in run.summary["stability"]["described"]:
        assert "nan" not in line and "inf s" not in line, line


RUNS = {
    "open loop": {"wrench": [FIG_11_THRUST_N, 0, 0, 0, 0, 0]},
    "attitude held": {"wrench": [FIG_11_THRUST_N, 0, 0, 0, 0, 0], "hold_attitude": True},
    "pose tracking": {"target": (0.3, 0.0, 0.1, 0.0, 0.0, math.radians(10.0))},
}


@pytest.mark.parametrize("run_kind", list(RUNS))
@pytest.mark.parametrize("case", list(CASES))
def test_every_legitimate_vehicle_runs_to_the_end(edited, case: str, run_kind: str) -> None:
    design = design_from_dict(edited(CASES[case]))
    run = simulate(design, duration_s=3.0, **RUNS[run_kind])
    _finite(run)


@pytest.mark.parametrize("run_kind", list(RUNS))
def test_the_sphere_without_rotational_damping_is_reported_neutral_in_yaw(run_kind: str) -> None:
    run = simulate(design_from_dict(_sphere_without_rotational_damping()), duration_s=3.0, **RUNS[run_kind])
    _finite(run)
    st = run.summary["stability"]
    # No Munk moment on a sphere and no yaw damping: heading neither returns nor runs away.
    assert st["yaw_neutral"] is True and st["yaw_stable"] is False
    (yaw,) = [s for s in st["described"] if " yaw " in s]
    assert yaw.startswith("neutral in yaw"), yaw
    assert "neither grows nor decays" in yaw
    if run_kind == "open loop":
        # A neutral plane is not an unstable one: no open-loop-unstable finding for yaw.
        assert all(w.subject != "yaw" for w in run.warnings if w.code == "open-loop-unstable")


def test_the_neutral_tolerance_outlasts_every_run() -> None:
    """A mode counts as neutral when it would not double (or halve) within the longest run allowed."""
    longest_run_s = MAX_STEPS * 0.1
    assert math.exp(NEUTRAL_RATE_1_S * longest_run_s) <= 2.0


def test_a_single_thruster_says_which_planes_it_cannot_hold(edited) -> None:
    design = design_from_dict(edited(_single_thruster))
    run = simulate(design, duration_s=3.0, wrench=[FIG_11_THRUST_N, 0, 0, 0, 0, 0], hold_attitude=True)
    _finite(run)
    found = {w.subject: w for w in of_code(run.warnings, "plane-not-held")}
    # The one thruster lies in the plane z = 0, pointing along it: it makes no roll and no pitch moment
    # at all (its yaw moment, made only with a force, is still asked for).
    assert set(found) == {"roll", "pitch"}
    for plane in ("roll", "pitch"):
        assert found[plane].text == (
            f"{plane} is not held: no thruster makes a {plane} moment (0 N·m either way), so {plane} runs "
            "open loop"
        )
        assert found[plane].numbers["moment_capacity_nm"] == 0.0
    assert run.summary["planes_held"] == {"roll": False, "pitch": False, "yaw": True}
    # The vehicle rolls away with nothing to hold it; the diagnosis says so, not that thrust fell short.
    assert run.departure is not None and run.departure.plane in ("roll", "pitch")
    assert not run.departure.closed_loop and run.departure.cause != "authority"
    assert "nothing else holds the attitude open loop" in run.departure.finding().text
    # Open loop in a plane means no moment is asked there: nothing short in roll or pitch.
    assert np.abs(run.wrench_command[:, 3:5]).max() == 0.0


def test_a_held_run_of_the_full_layout_has_no_plane_not_held(edited) -> None:
    run = simulate(
        design_from_dict(edited(lambda d: None)),
        duration_s=1.0,
        wrench=[FIG_11_THRUST_N, 0, 0, 0, 0, 0],
        hold_attitude=True,
    )
    assert "plane-not-held" not in codes_of(run.warnings)


def test_the_quadratic_only_paper_vehicle_still_makes_fig_11(edited) -> None:
    """1.5 N against a 0.4 m/s opposing current, attitude held: +0.18 m/s over ground (Fig. 11), since the
    quadratic-only surge drag is 1.5 N at 0.58 m/s through the water (hand calculation: X_u|u| =
    −1.5 / 0.58² kg/m)."""
    design = design_from_dict(edited(_quadratic_only))
    run = simulate(
        design,
        duration_s=40.0,
        wrench=[FIG_11_THRUST_N, 0, 0, 0, 0, 0],
        hold_attitude=True,
        current_ned_m_s=OPPOSING,
    )
    assert np.mean(run.velocity_body[-100:, 0]) == pytest.approx(0.18, abs=0.003)
    assert np.abs(run.attitude_rpy_rad).max() < math.radians(1.0)
    assert "plane-not-held" not in codes_of(run.warnings)


@pytest.mark.parametrize(
    ("case", "arguments", "words"),
    [
        ("quadratic drag only in translation (Eq. 11)", ["--wrench", "1.5,0,0,0,0,0"], "open-loop"),
        ("a single thruster", ["--wrench", "1.5,0,0,0,0,0", "--hold-attitude"], "is not held"),
    ],
)
def test_the_cli_prints_words_never_a_traceback(edited, tmp_path, capsys, case, arguments, words) -> None:
    path = tmp_path / "vehicle.yaml"
    path.write_text(dumps(design_from_dict(edited(CASES[case]))))
    out = run_cli(capsys, "simulate", str(path), "--duration", "2", *arguments)
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stderr + out.stdout
    assert words in out.stdout


def test_the_sphere_without_rotational_damping_on_the_cli(tmp_path, capsys) -> None:
    path = tmp_path / "sphere.yaml"
    path.write_text(dumps(design_from_dict(_sphere_without_rotational_damping())))
    out = run_cli(capsys, "simulate", str(path), "--duration", "1")
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stderr + out.stdout
    assert "stability: neutral in yaw" in out.stdout


# ---- the LQR where the Riccati equation has no stabilising solution ----------------------------------


def _random_rotation(n: int, seed: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(n, n)))
    return q


def test_fully_reached_planes_get_scipys_lqr_gains() -> None:
    from scipy.linalg import solve_continuous_are

    from studio.sim.control import stabilising_gains

    rng = np.random.default_rng(3)
    a = rng.normal(size=(5, 4, 4))
    b = rng.normal(size=(5, 4))
    q = np.diag([4.0, 1.0, 0.5, 1e-3])
    k, rate = stabilising_gains(a, b, q)
    for i in range(5):
        x = solve_continuous_are(a[i], b[i][:, None], q, np.eye(1))
        np.testing.assert_allclose(k[i], b[i] @ x, rtol=1e-7, atol=1e-9)
    assert np.all(rate == -math.inf)


@pytest.mark.parametrize("unreached_rate", [0.0, -0.2, 0.5])
def test_a_mode_no_moment_reaches_keeps_its_eigenvalue_and_the_rest_gets_scipys_lqr(unreached_rate) -> None:
    """A plane (θ, ω, w, τ) whose through-water velocity w the moment cannot reach (the Eq. 11 vehicle at
    rest: ẇ = −(d/m)·w with d = 0), seen through a random rotation of the state: the Riccati equation has
    no stabilising solution (Laub's method meets a singular U₁) when the mode is marginal; the gains on
    the reachable part equal scipy's LQR of the reduced plane, and the unreached mode keeps its rate."""
    from scipy.linalg import solve_continuous_are

    from studio.sim.control import care, stabilising_gains

    lag_s, inertia = 0.1, 0.3
    reduced = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0 / inertia], [0.0, 0.0, -1.0 / lag_s]])
    b_reduced = np.array([0.0, 0.0, 1.0 / lag_s])
    a = np.zeros((4, 4))
    a[np.ix_([0, 1, 3], [0, 1, 3])] = reduced
    a[2, 2] = unreached_rate
    a[2, 1] = 0.0  # nothing couples the heave into the moment's reach
    b = np.zeros(4)
    b[[0, 1, 3]] = b_reduced
    q_reduced = np.diag([2500.0, 30.0, 1e-6])
    q = np.zeros((4, 4))
    q[np.ix_([0, 1, 3], [0, 1, 3])] = q_reduced
    q[2, 2] = 1e-6
    if unreached_rate == 0.0:
        with pytest.raises(np.linalg.LinAlgError):  # what the simulator raised on the Eq. 11 vehicle
            care(a[None], b[None], q, 1.0)
    t = _random_rotation(4, 11)  # x = T·z: the same plane in other coordinates
    a_t, b_t, q_t = t.T @ a @ t, t.T @ b, t.T @ q @ t
    k, rate = stabilising_gains(a_t[None], b_t[None], q_t)
    assert rate[0] == pytest.approx(unreached_rate, abs=1e-9)
    x_ref = solve_continuous_are(reduced, b_reduced[:, None], q_reduced, np.eye(1))
    closed_ref = np.sort_complex(np.linalg.eigvals(reduced - np.outer(b_reduced, b_reduced @ x_ref)))
    closed = np.sort_complex(np.linalg.eigvals(a_t - np.outer(b_t, k[0])))
    expected = np.sort_complex(np.append(closed_ref, unreached_rate))
    np.testing.assert_allclose(closed, expected, atol=1e-7)
    # The gains on the reached states are scipy's; on the unreached heave there is none.
    k_plane = k[0] @ t.T  # back to (θ, ω, w, τ)
    np.testing.assert_allclose(k_plane[[0, 1, 3]], b_reduced @ x_ref, rtol=1e-7)
    assert abs(k_plane[2]) < 1e-7


def test_the_eq_11_vehicle_designs_its_controller_on_what_the_moment_reaches(edited) -> None:
    from studio.sim.closed_loop import LoopRunner
    from studio.sim.model import SimModel

    analysis = analyze(design_from_dict(edited(_quadratic_only)))
    runner = LoopRunner(SimModel.from_analysis(analysis), analysis.max_wrench, dt=0.01)
    ctrl = runner.controller
    assert ctrl.held.tolist() == [1.0, 1.0, 1.0]
    # At rest nothing damps heave or sway: those modes are out of the moment's reach and neutral.
    assert ctrl.unreached_rate_1_s[1] == pytest.approx(0.0, abs=1e-9)
    assert ctrl.unreached_speed_m_s[1] == 0.0
    for gains in (ctrl.pitch_gains, ctrl.yaw_gains):
        assert np.isfinite(gains).all()

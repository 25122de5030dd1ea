"""The ``fossen`` export: the written PythonVehicleSimulator class imports on its own, holds the design's
matrices, follows the studio's 10 s simulation by RK4 on its ``derivatives``, and runs in PVS's own
``mainLoop.simulate`` (vendored unchanged in tests/vendor/pvs), whose forward-Euler path converges on the
studio's."""

from __future__ import annotations

import functools
import importlib
import importlib.machinery
import importlib.util
import math
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from studio.io.exports import export_files
from studio.io.exports.fossen import class_name
from studio.sim.model import SimModel
from studio.sim.simulate import simulate

from .export_cases import CASES, case_analysis, load_module, write_export
from .test_export_mjcf import DURATION_S, constant_wrench

DT = 0.01


@pytest.fixture(scope="module", params=CASES)
def vehicle(request, tmp_path_factory):
    analysis = case_analysis(request.param)
    files = write_export(analysis, "fossen", tmp_path_factory.mktemp(f"fossen-{request.param}"))
    ((name, path),) = files.items()
    module = load_module(path, name.removesuffix(".py"))
    return analysis, getattr(module, class_name(analysis.design.name))()


def test_the_class_holds_the_designs_model(vehicle) -> None:
    analysis, v = vehicle
    assert v.dimU == len(v.controls) == len(analysis.design.thrusters)
    np.testing.assert_array_equal(v.MRB, analysis.mass.rigid_body_mass_matrix)
    np.testing.assert_array_equal(v.MA, analysis.added_mass)
    np.testing.assert_array_equal(v.T, analysis.allocation_matrix)
    np.testing.assert_array_equal(v.D_lin, -analysis.linear_damping)
    np.testing.assert_array_equal(v.D_quad, -analysis.quadratic_damping)
    np.testing.assert_array_equal(v.u_max, analysis.thrust_max_n)
    np.testing.assert_array_equal(v.u_min, analysis.thrust_min_n)
    assert analysis.hydrostatics.buoyancy_n == v.B and analysis.hydrostatics.weight_n == v.W
    # g(η) level (Fossen 2021, Eq. 4.6): g₃ = −(W − B); rolled by φ, g₄ = −(y_g W − y_b B)cφ + (z_g W − z_b B)sφ.
    hs = analysis.hydrostatics
    assert v.restoring(np.zeros(6))[2] == pytest.approx(-(hs.weight_n - hs.buoyancy_n), abs=1e-9)
    phi = 0.3
    r_g, r_b = analysis.mass.centre_of_gravity_m, analysis.centre_of_buoyancy_m
    g4 = -(r_g[1] * hs.weight_n - r_b[1] * hs.buoyancy_n) * math.cos(phi) + (
        r_g[2] * hs.weight_n - r_b[2] * hs.buoyancy_n
    ) * math.sin(phi)
    assert v.restoring(np.array([0.0, 0.0, 0.0, phi, 0.0, 0.0]))[3] == pytest.approx(g4, abs=1e-12)


def _rk4(v, eta, nu, u, cmd, h):
    def f(state):
        e, n, a = state[0:6], state[6:12], state[12:]
        nu_dot, u_dot = v.derivatives(e, n, a, cmd)
        return np.concatenate([v.eta_dot(e, n), nu_dot, u_dot])

    x = np.concatenate([eta, nu, u])
    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x[0:6], x[6:12], x[12:]


def test_ten_seconds_match_the_studios_simulation(vehicle) -> None:
    analysis, v = vehicle
    # The class's thrust is its (lagged) control, as at rest: the studio's run to match is the one without
    # thrust falling with inflow (docs/exports.md).
    at_rest = SimModel.from_analysis(analysis).without(inflow=True)
    result = simulate(analysis, duration_s=DURATION_S, dt=DT, wrench=constant_wrench(analysis), model=at_rest)
    cmd = result.thrust_command_n[0]
    # The class integrates Euler angles, as PythonVehicleSimulator does, and they are singular at 90° of
    # pitch: compare while the run stays below 85° (a flat saucer tumbles there after ~1 s).
    pitch = np.abs(result.attitude_rpy_rad[:, 1])
    steps = round(DURATION_S / DT)
    if (pitch > np.radians(85.0)).any():
        steps = int(np.argmax(pitch > np.radians(85.0))) - 1
    eta, nu, u = np.zeros(6), np.zeros(6), np.zeros(len(cmd))
    error = 0.0
    for k in range(steps):
        eta, nu, u = _rk4(v, eta, nu, u, cmd, DT)
        error = max(error, float(np.linalg.norm(eta[0:3] - result.position_m[k + 1])))
    travelled = float(np.linalg.norm(result.position_m[: steps + 1] - result.position_m[0], axis=1).max())
    assert steps * DT >= 0.9 and travelled > 0.05
    # The same equations and integrator, with Euler angles instead of a quaternion: millimetres at most
    # (the most, 1.2 mm, on simple-3-rov, which spins up to 6.6 rad/s with three thrusters).
    assert error <= 0.01 * travelled and error < 5e-3, error
    if steps == round(DURATION_S / DT):
        np.testing.assert_allclose(u, result.thrust_n[-1], rtol=1e-6, atol=1e-9)


def test_dynamics_is_one_forward_euler_step_as_in_python_vehicle_simulator(vehicle) -> None:
    analysis, v = vehicle
    rng = np.random.default_rng(3)
    eta, nu = rng.normal(0, 0.3, 6), rng.normal(0, 0.3, 6)
    u = rng.uniform(analysis.thrust_min_n, analysis.thrust_max_n)
    cmd = rng.uniform(1.5 * analysis.thrust_min_n, 1.5 * analysis.thrust_max_n)  # beyond the limits too
    nu_dot, u_dot = v.derivatives(eta, nu, u, cmd)
    nu_next, u_next = v.dynamics(eta, nu, u, cmd, 0.02)
    np.testing.assert_allclose(nu_next, nu + 0.02 * nu_dot, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(u_next, u + 0.02 * u_dot, rtol=1e-14, atol=1e-14)
    saturated = np.clip(cmd, analysis.thrust_min_n, analysis.thrust_max_n)
    np.testing.assert_allclose(
        u_dot, (saturated - u) / [t.time_constant_s for t in analysis.design.thrusters]
    )


@functools.cache
def _pvs_main_loop() -> ModuleType:
    """Import PythonVehicleSimulator's ``lib/mainLoop.py``, vendored unchanged in tests/vendor/pvs (its
    README says from where), as the package ``pvs_lib`` so that its ``from .gnc import attitudeEuler``
    finds the vendored ``gnc.py`` beside it."""
    spec = importlib.machinery.ModuleSpec("pvs_lib", None, is_package=True)
    spec.submodule_search_locations = [str(Path(__file__).resolve().parent / "vendor" / "pvs" / "lib")]
    sys.modules.setdefault("pvs_lib", importlib.util.module_from_spec(spec))
    return importlib.import_module("pvs_lib.mainLoop")


def _exported_class(analysis):
    namespace: dict = {}
    exec(compile(export_files(analysis, "fossen").main, "vehicle.py", "exec"), namespace)
    return namespace[class_name(analysis.design.name)]


PVS_DURATION_S = 3.0
#: PVS's steps tried, halving; its path is compared with the studio's on the coarsest one's samples.
PVS_STEPS_S = (0.005, 0.0025, 0.00125, 0.000625, 0.0003125)
#: The studio's RK4 step for the reference path (its error, fourth order, is far below PVS's first).
STUDIO_DT_S = 0.0003125


def _pvs_against_studio(analysis) -> tuple[np.ndarray, float, Callable[[float], np.ndarray]]:
    """Return (the studio's path on PVS's coarsest step's samples, seconds compared, run): ``run(h)`` is the
    path of PVS's own loop on the exported class at step h, on the same samples."""
    pvs = _pvs_main_loop()
    cls = _exported_class(analysis)
    at_rest = SimModel.from_analysis(analysis).without(inflow=True)
    result = simulate(
        analysis, duration_s=PVS_DURATION_S, dt=STUDIO_DT_S, wrench=constant_wrench(analysis), model=at_rest
    )
    cmd = result.thrust_command_n[0]
    np.testing.assert_array_equal(
        result.thrust_command_n, np.broadcast_to(cmd, result.thrust_command_n.shape)
    )
    # Euler angles are singular at 90° of pitch: compare while the studio's run stays below 85°.
    pitch = np.abs(result.attitude_rpy_rad[:, 1])
    stride = round(PVS_STEPS_S[0] / STUDIO_DT_S)
    samples = round(PVS_DURATION_S / PVS_STEPS_S[0])
    if (pitch > np.radians(85.0)).any():
        samples = (int(np.argmax(pitch > np.radians(85.0))) - 1) // stride
    n = len(cmd)

    def run(h: float) -> np.ndarray:
        every = round(PVS_STEPS_S[0] / h)
        steps = samples * every
        sim_time, sim_data = pvs.simulate(steps, h, cls("stepInput", u_control=cmd))
        assert sim_data.shape == (steps + 1, 12 + 2 * n) and sim_time.shape == (steps + 1, 1)
        np.testing.assert_array_equal(sim_data[:, 12 : 12 + n], np.broadcast_to(cmd, (steps + 1, n)))
        return sim_data[::every, 0:3]

    return result.position_m[: samples * stride + 1 : stride], samples * PVS_STEPS_S[0], run


@pytest.mark.parametrize("case", CASES)
def test_python_vehicle_simulators_own_loop_runs_the_class_and_converges_to_the_studio(case: str) -> None:
    # PVS's mainLoop.simulate, unchanged, on the exported class held at the studio's thrust command. Its
    # loop is forward Euler (nu, then eta with the new nu), first order in the step, where the studio runs
    # RK4 on a quaternion: so its path converges on the studio's, the error halving with the step, and the
    # Richardson extrapolation 2·x(h/2) − x(h) of two PVS runs lands on the studio's path, once the step is
    # in forward Euler's asymptotic range. One halving of the error does not show that: on simple-3-rov,
    # tumbling at up to 12 rad/s in roll, the error falls 0.46 → 0.27 → 0.15 → 0.080 → 0.041 m from 5 ms
    # to 0.31 ms (ratios 0.60, 0.55, 0.53, 0.52), and extrapolating from 5 ms, where one ratio first fell
    # within 0.4-0.6, left 12 cm. So the step is halved until two successive ratios both lie within
    # 0.45-0.55, and the two finest runs are extrapolated.
    analysis = case_analysis(case)
    reference, seconds, run = _pvs_against_studio(analysis)
    travelled = float(np.linalg.norm(reference - reference[0], axis=1).max())
    assert seconds >= 0.9 and travelled > 0.3
    paths: list[np.ndarray] = []
    errors: list[float] = []
    for h in PVS_STEPS_S:
        paths.append(run(h))
        errors.append(float(np.linalg.norm(paths[-1] - reference, axis=1).max()))
        ratios = [b / a for a, b in zip(errors[-3:], errors[-2:])]
        if len(ratios) == 2 and all(0.45 <= r <= 0.55 for r in ratios):
            break
    else:
        pytest.fail(f"PVS's error does not settle to halving with the step: {errors} m")
    extrapolated = float(np.linalg.norm(2 * paths[-1] - paths[-2] - reference, axis=1).max())
    # Measured: 0.0001-0.31 mm (at most 0.013 % of the path) from 2.5 and 1.25 ms on every case but
    # simple-3-rov, 4.3 mm (0.40 %) from 0.63 and 0.31 ms there.
    assert extrapolated <= 0.01 * travelled, (h, errors, extrapolated, travelled)


def test_python_vehicle_simulators_vehicle_report_reads_the_class(capsys) -> None:
    analysis = case_analysis("torpedo-auv")
    vehicle = _exported_class(analysis)("stepInput", u_control=np.full(len(analysis.design.thrusters), 1.5))
    _pvs_main_loop().printVehicleinfo(vehicle, 0.02, 500)
    out = capsys.readouterr().out
    assert analysis.design.name in out and f"Length: {vehicle.L} m" in out
    assert (
        "Step input: thrusters held at u_control = [1.5, 1.5" in out and "Simulation time: 10 seconds" in out
    )
    assert abs(vehicle.L - float(analysis.hull.extents_m[0])) < 1e-12


def test_the_class_refuses_a_control_mode_or_command_it_cannot_hold() -> None:
    cls = _exported_class(case_analysis("torpedo-auv"))
    with pytest.raises(ValueError, match=r"^controlSystem must be 'stepInput'.*got 'DPcontrol'"):
        cls("DPcontrol")
    with pytest.raises(ValueError, match=r"^u_control must be 5 finite thrusts in N"):
        cls("stepInput", u_control=[1.0, 2.0])
    with pytest.raises(ValueError, match=r"^u_control must be 5 finite thrusts in N"):
        cls("stepInput", u_control=[1.0, 2.0, float("nan"), 0.0, 0.0])
    held = cls()
    np.testing.assert_array_equal(held.stepInput(3.0), np.zeros(5))
    assert held.controlMode == "stepInput" and held.dimU == 5

"""The ``fossen`` export: the written PythonVehicleSimulator-style class imports on its own, holds the
design's matrices, and run for 10 s — by RK4 on its ``derivatives``, and by PVS's own forward-Euler loop
(``dynamics`` then the kinematics) — it follows the studio's simulation."""

from __future__ import annotations

import math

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


def test_python_vehicle_simulators_own_loop_follows_the_studio_on_a_stable_run() -> None:
    # PVS steps nu with forward Euler and then eta with the new nu. On the torpedo (no spin-up, no Munk
    # divergence in 10 s) that stays within 1 % of the studio's RK4 path at PVS's dt; on open-loop unstable
    # runs forward Euler's error grows with the instability (PHYSICS_NOTES), so only RK4 is compared there.
    analysis = case_analysis("torpedo-auv")
    namespace: dict = {}
    exec(compile(export_files(analysis, "fossen").main, "torpedo_auv.py", "exec"), namespace)
    v = namespace[class_name(analysis.design.name)]()
    result = simulate(analysis, duration_s=DURATION_S, dt=DT, wrench=constant_wrench(analysis))
    cmd = result.thrust_command_n[0]
    eta, nu, u = np.zeros(6), np.zeros(6), np.zeros(len(cmd))
    for _ in range(round(DURATION_S / DT)):
        nu, u = v.dynamics(eta, nu, u, cmd, DT)
        eta = eta + DT * v.eta_dot(eta, nu)
    travelled = float(np.linalg.norm(result.position_m[-1] - result.position_m[0]))
    assert float(np.linalg.norm(eta[0:3] - result.position_m[-1])) <= 0.01 * travelled
    assert math.isfinite(travelled) and travelled > 1.0

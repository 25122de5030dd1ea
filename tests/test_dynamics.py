"""The equations of motion against closed forms: terminal velocity, steady surge, free rotation,
energy, skew-symmetric Coriolis, and a tight-tolerance solve_ivp oracle."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from studio.io.presets import load_preset
from studio.physics.quaternion import quat_from_euler, quat_multiply, quat_to_euler, rotation_matrix
from studio.sim.dynamics import coriolis_times_velocity, state_derivative
from studio.sim.integrator import initial_state, run_open_loop
from studio.sim.model import SimModel
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Design, Hull, Hydrodynamics, MassSpec, Thruster


def _run(
    model: SimModel, x0: np.ndarray, duration_s: float, *, dt: float = 0.01, f_cmd=None, tau=None
) -> np.ndarray:
    n = model.n_thrusters
    f = np.zeros((1, n)) if f_cmd is None else np.atleast_2d(np.asarray(f_cmd, dtype=float))
    t = np.zeros((1, 6)) if tau is None else np.atleast_2d(np.asarray(tau, dtype=float))
    states = np.empty((int(round(duration_s / dt)) + 1, x0.size))
    done = run_open_loop(x0, f, t, dt, model.arrays, states)
    assert done == states.shape[0] - 1, "the run stopped early"
    return states


def _paper_model(**mass_changes) -> SimModel:
    design = load_preset()
    if mass_changes:
        design = dataclasses.replace(design, mass=dataclasses.replace(design.mass, **mass_changes))
    return SimModel.from_analysis(analyze(design))


def test_heavy_vehicle_sinks_at_its_terminal_velocity() -> None:
    model = _paper_model(mass_kg=15.59)  # 0.5 kg heavier than neutral
    states = _run(model, initial_state(model.n_thrusters), 30.0)
    net = model.weight_n - model.buoyancy_n
    dl, dq = model.d_lin[2], model.d_quad[2]
    w_terminal = (-dl + math.sqrt(dl * dl + 4 * dq * net)) / (2 * dq)  # net = d_l·w + d_q·w²
    assert states[-1, 9] == pytest.approx(w_terminal, rel=1e-4)
    assert states[-1, 2] > 0.0  # it went down (NED z is down)
    assert np.allclose(states[-1, 7:9], 0.0, atol=1e-9) and np.allclose(states[-1, 10:13], 0.0, atol=1e-9)


def test_steady_surge_speed_against_a_current_is_sqrt_tau_over_dq_minus_vc() -> None:
    design = load_preset()
    design = dataclasses.replace(
        design,
        mass=dataclasses.replace(design.mass, centre_of_gravity_m=(0.0, 0.0, 0.0)),
        hydrodynamics=dataclasses.replace(design.hydrodynamics, linear_damping={"X_u": 0.0}),
    )
    # Exactly neutral with CG = CB: nothing seeds the Munk pitch instability of the oval hull (a
    # 2 mN buoyancy excess is enough to tumble it open loop within seconds — physics, see stability).
    model = (
        SimModel.from_analysis(analyze(design))
        .with_current(np.array([-0.4, 0.0, 0.0]))
        .without(restoring=True)
    )
    tau = 1.5
    states = _run(model, initial_state(model.n_thrusters), 60.0, tau=[tau, 0, 0, 0, 0, 0])
    expected = math.sqrt(tau / model.d_quad[0]) - 0.4
    assert states[-1, 7] == pytest.approx(expected, abs=1e-6)


def _sphere_design() -> Design:
    hull = Hull(shape="sphere", diameter_m=0.3)
    volume = math.pi / 6 * 0.3**3
    mass = MassSpec(
        mass_kg=998.19 * volume,
        centre_of_gravity_m=(0.0, 0.0, 0.0),
        inertia_kg_m2=((0.12, 0.0, 0.0), (0.0, 0.12, 0.0), (0.0, 0.0, 0.12)),
    )
    return Design(
        name="sphere",
        hull=hull,
        mass=mass,
        thrusters=(Thruster("t", (0.0, 0.16, 0.0), (1.0, 0.0, 0.0), 10, 8),),
        hydrodynamics=Hydrodynamics(),
    )


def test_constant_body_rates_give_the_exact_quaternion() -> None:
    model = SimModel.from_analysis(analyze(_sphere_design())).without(damping=True, restoring=True, lift=True)
    omega = np.array([0.3, -0.7, 1.1])
    q0 = quat_from_euler(0.2, -0.4, 1.0)
    x0 = initial_state(model.n_thrusters, quaternion=q0, velocity=(0, 0, 0, *omega))
    states = _run(model, x0, 10.0)
    np.testing.assert_allclose(states[-1, 10:13], omega, atol=1e-12)  # isotropic body: rates stay constant
    angle = np.linalg.norm(omega) * 10.0
    axis = omega / np.linalg.norm(omega)
    exact = quat_multiply(q0, np.array([math.cos(angle / 2), *(math.sin(angle / 2) * axis)]))
    assert np.abs(states[-1, 3:7] - exact).max() < 1e-8


def test_the_vehicle_can_pitch_through_90_degrees() -> None:
    model = SimModel.from_analysis(analyze(_sphere_design())).without(damping=True, restoring=True, lift=True)
    x0 = initial_state(model.n_thrusters, velocity=(0, 0, 0, 0, 0.5, 0))
    states = _run(model, x0, 2 * math.pi / 0.5)  # one full turn about y
    pitch = np.array([quat_to_euler(q)[1] for q in states[:, 3:7]])
    # Sampled every 5 mrad of rotation, so the extremes are within 3 mrad of ±90°.
    assert pitch.max() == pytest.approx(math.pi / 2, abs=3e-3) and pitch.min() == pytest.approx(
        -math.pi / 2, abs=3e-3
    )
    t_end = (states.shape[0] - 1) * 0.01  # ≈ one full turn, q ≈ −q₀
    exact = [math.cos(0.25 * t_end), 0.0, math.sin(0.25 * t_end), 0.0]
    assert np.abs(states[-1, 3:7] - exact).max() < 1e-8 and exact[0] < -0.999


def test_kinetic_energy_with_added_mass_is_conserved_without_damping_and_restoring() -> None:
    model = _paper_model().without(damping=True, restoring=True, lift=True)
    m = model.mass_matrix
    nu0 = np.array([0.3, -0.1, 0.2, 0.4, -0.3, 0.6])
    states = _run(model, initial_state(model.n_thrusters, velocity=nu0), 10.0)
    energy = 0.5 * np.einsum("ki,ij,kj->k", states[:, 7:13], m, states[:, 7:13])
    assert np.abs(energy / energy[0] - 1.0).max() < 1e-7
    assert not np.allclose(states[-1, 7:13], nu0)  # the motion is not trivial: the Munk moment couples it


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=6, max_size=6), st.integers(0, 1000))
def test_coriolis_is_skew_symmetric(nu, seed) -> None:
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(6, 6))
    m = a @ a.T + 6 * np.eye(6)
    nu = np.array(nu)
    out = np.empty(6)
    coriolis_times_velocity(m, nu, out, np.empty(9))
    assert abs(nu @ out) < 1e-10 * (1 + np.abs(nu).max() ** 2 * np.abs(m).max())
    assert abs(nu @ out) < 1e-9


def test_rk4_agrees_with_a_dop853_oracle_over_a_10_s_manoeuvre() -> None:
    full = _paper_model().with_current(np.array([0.2, -0.1, 0.05]))
    n = full.n_thrusters
    f_cmd = np.array([8.0, -5.0, 6.0, 3.0, 2.0, -4.0, 1.0, 0.5])
    x0 = initial_state(n, quaternion=quat_from_euler(0.1, -0.2, 0.3), velocity=(0.1, 0, 0, 0, 0.05, 0))
    # Thrust falling with inflow (the bilinear model) has kinks — no credit for inflow from behind, no
    # thrust below zero, √c at a thruster spinning up from rest — so RK4 is not fourth order across them;
    # without it the right-hand side is smooth, and the error must be RK4's own.
    for model, order_ratio in ((full, 1.5), (full.without(inflow=True), 12.0)):
        states = _run(model, x0, 10.0, f_cmd=f_cmd)

        def rhs(_t, x, model=model):
            out = np.empty_like(x)
            state_derivative(x, f_cmd, np.zeros(6), model.arrays, out)
            return out

        ref = solve_ivp(rhs, (0.0, 10.0), x0, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]
        ref[3:7] /= np.linalg.norm(ref[3:7])
        err = np.abs(states[-1] - ref).max()
        assert err < 5e-5  # 25 µm after 1.8 m of travel at dt = 0.01 s
        # And the error is the integrator's: halving the step divides it by ~2⁴ (smooth), or ~2 (kinks).
        finer = np.abs(_run(model, x0, 10.0, dt=0.005, f_cmd=f_cmd)[-1] - ref).max()
        assert err / finer > order_ratio
        assert np.linalg.norm(states[-1, 0:3] - x0[0:3]) > 0.5  # it really moved


def test_thrust_follows_the_command_with_its_time_constant_and_saturates() -> None:
    model = _paper_model()
    n = model.n_thrusters
    f_cmd = np.full(n, 1e3)  # far beyond the limit
    states = _run(model, initial_state(n), 1.0, f_cmd=f_cmd)
    tau_s = model.time_constant_s[0]
    expected = model.f_max * (1 - math.exp(-1.0 / tau_s))
    np.testing.assert_allclose(states[-1, 13:], expected, rtol=1e-6)


def test_rotation_matrix_is_zyx() -> None:
    roll, pitch, yaw = 0.3, -0.5, 2.0
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    np.testing.assert_allclose(rotation_matrix(quat_from_euler(roll, pitch, yaw)), rz @ ry @ rx, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6), st.tuples(*[st.floats(-1.5, 1.5)] * 3))
def test_written_out_terms_match_the_reference_functions(nu, rpy) -> None:
    """The derivative writes Coriolis and restoring out for speed; they must equal the reference forms."""
    from studio.sim.dynamics import restoring

    model = _paper_model().without(damping=True, lift=True)
    q = quat_from_euler(*rpy)
    x = initial_state(model.n_thrusters, quaternion=q, velocity=nu)
    out = np.empty_like(x)
    state_derivative(x, np.zeros(model.n_thrusters), np.zeros(6), model.arrays, out)
    nu = np.array(nu)
    c_rb, c_a, g = np.empty(6), np.empty(6), np.empty(6)
    coriolis_times_velocity(model.m_rb, nu, c_rb, np.empty(9))
    coriolis_times_velocity(model.m_a, nu, c_a, np.empty(9))
    restoring(rotation_matrix(q), model.weight_n, model.buoyancy_n, model.arrays.r_g_m, model.arrays.r_b_m, g)
    expected = model.m_inv @ (-c_rb - c_a - g)
    np.testing.assert_allclose(out[7:13], expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(out[0:3], rotation_matrix(q) @ nu[:3], atol=1e-12)


def test_stale_numba_cache_is_dropped_when_a_compiled_module_changes(tmp_path, monkeypatch) -> None:
    import studio._numba_cache as cache

    (tmp_path / "sim" / "__pycache__").mkdir(parents=True)
    (tmp_path / "physics").mkdir()
    source = tmp_path / "sim" / "dynamics.py"
    source.write_text("x = 1\n")
    (tmp_path / "physics" / "quaternion.py").write_text("y = 2\n")
    kernel = tmp_path / "sim" / "__pycache__" / "closed_loop.run-1.py311.nbi"
    monkeypatch.setattr(cache, "_ROOT", tmp_path)
    monkeypatch.delenv(
        "NUMBA_CACHE_DIR", raising=False
    )  # the in-tree cache (tests/test_numba_cache.py: the override)
    assert cache.drop_stale_numba_cache()  # first sight: no stamp, so nothing cached is trusted
    kernel.write_text("cached")
    assert not cache.drop_stale_numba_cache() and kernel.exists()  # unchanged sources keep the cache
    source.write_text("x = 3\n")
    assert cache.drop_stale_numba_cache() and not kernel.exists()  # an edit drops it


def test_the_compiled_module_list_names_every_module_with_kernels() -> None:
    import studio._numba_cache as cache

    root = cache._ROOT
    listed = {p for pattern in cache._COMPILED for p in root.glob(pattern)}
    with_kernels = {p for p in root.rglob("*.py") if "@njit" in p.read_text(encoding="utf-8")}
    assert with_kernels == listed, sorted(map(str, with_kernels ^ listed))

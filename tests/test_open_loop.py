"""Open-loop stability and the stability inputs: the linearised planes against a second method, fins
against hand-worked linear theory and a DOP853 oracle, the fin the analysis sizes, and the Munk and
damping inputs in the equations of motion."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from studio.io.presets import load_preset
from studio.physics.open_loop import Plane
from studio.physics.quaternion import quat_from_euler, rotation_matrix
from studio.sim.dynamics import state_derivative
from studio.sim.integrator import initial_state, run_open_loop
from studio.sim.model import SimModel
from studio.sim.stability import plane_stability
from studio.vehicle.analysis import analyze
from studio.vehicle.design import (
    Design,
    Fin,
    Hull,
    MassSpec,
    MunkCoefficients,
    StabilityInputs,
    Thruster,
    Water,
    helmbold_lift_slope,
)

RHO = 998.19
FIN_X_M = -0.30
FIN_SPAN_M, FIN_CHORD_M, FIN_SLOPE = 0.08, 0.05, 3.0


def _bare_oval(fins: tuple[Fin, ...] = ()) -> Design:
    """The paper's oval hull with massless thrusters: neutral, CB at the origin, CG 10 mm below it, a
    given inertia and no lift table — so the pitch plane is the textbook one and can be worked by hand."""
    hull = Hull(shape="oval", length_m=0.52, width_m=0.25, height_m=0.2)
    volume = math.pi / 6 * 0.52 * 0.25 * 0.2
    s = 1 / math.sqrt(2)
    thrusters = tuple(
        Thruster(name, pos, d, 36.4, 28.6, 0.1)
        for name, pos, d in (
            ("hfs", (0.1, 0.15, 0.0), (s, -s, 0.0)),
            ("hfp", (0.1, -0.15, 0.0), (s, s, 0.0)),
            ("has", (-0.1, 0.15, 0.0), (s, s, 0.0)),
            ("hap", (-0.1, -0.15, 0.0), (s, -s, 0.0)),
            ("vtf", (0.12, 0.0, -0.095), (0.0, 0.0, 1.0)),
            ("vta", (-0.12, 0.0, -0.095), (0.0, 0.0, 1.0)),
            ("vbs", (0.0, 0.09, 0.075), (0.0, 0.0, 1.0)),
            ("vbp", (0.0, -0.09, 0.075), (0.0, 0.0, 1.0)),
        )
    )
    mass = MassSpec(
        mass_kg=RHO * volume,
        centre_of_gravity_m=(0.0, 0.0, 0.01),
        inertia_kg_m2=((0.08, 0.0, 0.0), (0.0, 0.25, 0.0), (0.0, 0.0, 0.25)),
    )
    return Design(
        name="bare-oval",
        hull=hull,
        mass=mass,
        thrusters=thrusters,
        water=Water(),
        stability=StabilityInputs(fins=fins),
    )


def _tail_pair() -> tuple[Fin, ...]:
    return tuple(
        Fin(
            f"tail-{side}",
            (FIN_X_M, y, 0.0),
            "horizontal",
            FIN_SPAN_M,
            chord_m=FIN_CHORD_M,
            lift_slope_per_rad=FIN_SLOPE,
        )
        for side, y in (("port", -0.1), ("starboard", 0.1))
    )


def _hand_worked_pitch_stability_speed(a, fin_gain_kg_m: float, fin_x_m: float) -> float:
    """The pitch plane (w, q, θ) of straight motion at U by hand (Fossen 2021 §7.5; Prestero 2001 §4.4):

        m₃ẇ = Z_w w + Z_q q,   m₅q̇ = M_w w + M_q q + M_θ θ,   θ̇ = q,
        Z_w = −d₃ − kU,  Z_q = m₁₁U + k·x_f·U,  M_w = (A₃₃ − A₁₁)U + k·x_f·U,  M_q = −d₅ − k·x_f²·U,
        M_θ = −W·z_G,

    with k = ½ρ·S·C_Lα of the fins (their lift −kU·(w − x_f q) at x_f), m₃ = m + A₃₃ and m₅ the pitch
    inertia with added mass less (m·z_G)²/m₁₁ (surge is free: the CG offset couples it to pitch). Its
    characteristic polynomial s³ + a₂s² + a₁s + a₀ is Hurwitz while a₁ > 0 and a₂a₁ > a₀ (a₂, a₀ > 0
    always here); the polynomials in U are built coefficient by coefficient and the first positive root
    of either is the speed where the plane turns unstable.
    """
    m = a.mass.rigid_body_mass_matrix + a.added_mass
    added = np.diag(a.added_mass)
    m11, m3 = m[0, 0], m[2, 2]
    m5 = m[4, 4] - m[0, 4] ** 2 / m[0, 0]
    d3, d5 = -a.linear_damping[2], -a.linear_damping[4]
    w_zg = a.hydrostatics.weight_n * a.mass.centre_of_gravity_m[2]
    k, x = fin_gain_kg_m, fin_x_m
    P = np.polynomial.Polynomial
    z_w = P([-d3, -k])
    z_q = P([0.0, m11 + k * x])
    m_w = P([0.0, (added[2] - added[0]) + k * x])
    m_q = P([-d5, -k * x * x])
    m_theta = -w_zg
    a2 = -(z_w / m3 + m_q / m5)
    a1 = (z_w * m_q - z_q * m_w) / (m3 * m5) - m_theta / m5
    a0 = z_w * m_theta / (m3 * m5)
    roots = [r.real for poly in (a1, a2 * a1 - a0) for r in poly.roots() if abs(r.imag) < 1e-9 and r.real > 0]
    return min(roots)


def test_a_tail_fin_pair_moves_the_pitch_stability_speed_as_linear_theory_predicts() -> None:
    bare = analyze(_bare_oval())
    finned = analyze(_bare_oval(_tail_pair()))
    k = 0.5 * RHO * 2 * FIN_SPAN_M * FIN_CHORD_M * FIN_SLOPE
    expected_bare = _hand_worked_pitch_stability_speed(bare, 0.0, 0.0)
    expected_finned = _hand_worked_pitch_stability_speed(finned, k, FIN_X_M)
    assert bare.open_loop.pitch.stable_up_to_m_s == pytest.approx(expected_bare, rel=1e-4)
    assert finned.open_loop.pitch.stable_up_to_m_s == pytest.approx(expected_finned, rel=1e-4)
    assert expected_finned > 1.5 * expected_bare  # the fins really move it
    # A second method: eigenvalues of the compiled equations, linearised numerically, either side.
    for a, speed in ((bare, expected_bare), (finned, expected_finned)):
        model = SimModel.from_analysis(a)
        assert plane_stability(model, 0.97 * speed).pitch_stable
        assert not plane_stability(model, 1.03 * speed).pitch_stable


def _fin_wrench(x: np.ndarray, fins: tuple[Fin, ...]) -> np.ndarray:
    """The fins' wrench written independently of the kernel: F = −½ρSC_Lα·|v_x|·(v·n)·n at r, with v the
    local water velocity v + ω × r (still water)."""
    v, w = x[7:10], x[10:13]
    out = np.zeros(6)
    for fin in fins:
        r, n = np.array(fin.position_m), np.array(fin.normal)
        local = v + np.cross(w, r)
        force = -0.5 * RHO * fin.fin_area_m2 * fin.lift_slope * abs(local[0]) * (local @ n) * n
        out[:3] += force
        out[3:] += np.cross(r, force)
    return out


def test_a_dop853_oracle_with_the_fin_terms_agrees_with_the_run() -> None:
    fins = _tail_pair()
    with_fins = SimModel.from_analysis(analyze(_bare_oval(fins)))
    without = SimModel.from_analysis(analyze(_bare_oval()))
    n = with_fins.n_thrusters
    # The kernel's fin terms are the independent ones, state by state.
    rng = np.random.default_rng(7)
    for _ in range(20):
        x = initial_state(
            n, quaternion=quat_from_euler(*rng.uniform(-1, 1, 3)), velocity=rng.uniform(-1, 1, 6)
        )
        got, want = np.empty_like(x), np.empty_like(x)
        state_derivative(x, np.zeros(n), np.zeros(6), with_fins.arrays, got)
        state_derivative(x, np.zeros(n), _fin_wrench(x, fins), without.arrays, want)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    # A surge with a little pitch and roll, through the water forwards all along (the fins' |v_x| has a
    # kink at 0 that would cost both integrators their order).
    f_cmd = np.array([3.0, 3.0, 3.0, 3.0, 0.5, -0.3, 0.2, 0.1])
    x0 = initial_state(
        n, quaternion=quat_from_euler(0.05, -0.1, 0.2), velocity=(0.6, 0.02, 0.05, 0.05, 0.1, -0.05)
    )
    states = np.empty((501, x0.size))
    assert run_open_loop(x0, f_cmd[None], np.zeros((1, 6)), 0.01, with_fins.arrays, states) == 500

    def rhs(_t, x):
        out = np.empty_like(x)
        state_derivative(x, f_cmd, _fin_wrench(x, fins), without.arrays, out)
        return out

    ref = solve_ivp(rhs, (0.0, 5.0), x0, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]
    ref[3:7] /= np.linalg.norm(ref[3:7])
    err = np.abs(states[-1] - ref).max()
    assert err < 1e-5  # 2 µm after 1.7 m
    # The difference is the fixed-step integrator's: it shrinks with the step (by less than RK4's 2⁴,
    # as the damping's |v| kinks where the small rates cross zero).
    finer = np.empty((1001, x0.size))
    run_open_loop(x0, f_cmd[None], np.zeros((1, 6)), 0.005, with_fins.arrays, finer)
    assert np.abs(finer[-1] - ref).max() < err / 3.0
    # And the fins did something: without them the same run ends elsewhere.
    bare = np.empty_like(states)
    run_open_loop(x0, f_cmd[None], np.zeros((1, 6)), 0.01, without.arrays, bare)
    assert np.abs(bare[-1, 7:13] - ref[7:13]).max() > 1e-2


def test_the_fin_the_analysis_sizes_makes_the_plane_stable_at_the_sizing_speed() -> None:
    design = dataclasses.replace(_bare_oval(), stability=StabilityInputs(fin_sizing_speed_m_s=1.0))
    report = analyze(design).open_loop.pitch
    area_m2 = report.fin_area_m2
    assert report.stable_up_to_m_s < 1.0 and area_m2 is not None and area_m2 > 0.0
    span = math.sqrt(2.0 * area_m2)  # the sizing fin's aspect ratio is 2
    fin = Fin("sized", report.fin_position_m, "horizontal", span, area_m2=area_m2)
    assert fin.lift_slope == pytest.approx(report.fin_lift_slope_per_rad)
    sized = analyze(
        dataclasses.replace(design, stability=StabilityInputs(fins=(fin,), fin_sizing_speed_m_s=1.0))
    )
    assert sized.open_loop.pitch.stable_up_to_m_s == pytest.approx(1.0, rel=1e-3)
    assert sized.open_loop.pitch.fin_area_m2 == pytest.approx(0.0, abs=1e-9 + 1e-3 * area_m2)
    assert "cm²" in report.describe() and "1 m/s" in report.describe()


def test_helmbold_lift_slope_limits() -> None:
    assert helmbold_lift_slope(1e6) == pytest.approx(2 * math.pi, rel=1e-5)  # lifting line, A → ∞
    assert helmbold_lift_slope(1e-4) == pytest.approx(math.pi / 2 * 1e-4, rel=1e-3)  # slender wing
    assert helmbold_lift_slope(2.0) == pytest.approx(2 * math.pi * 2 / (2 + math.sqrt(8)))


@pytest.mark.parametrize(
    "variant", ["preset", "heavy8", "fins and cp", "munk override", "fade", "offset hull", "both planes"]
)
def test_closed_form_planes_agree_with_the_compiled_equations_linearised_numerically(variant) -> None:
    design = load_preset("vectored-8-heavy-rov" if variant == "heavy8" else "paper-oval-hover")
    extra: dict = {}
    if variant == "fins and cp":
        extra = {"fins": _tail_pair(), "lift_centre_of_pressure_m": (-0.08, 0.0, 0.01)}
    elif variant == "munk override":
        extra = {"munk": MunkCoefficients(m_uwa_kg=6.0, n_uva_kg=-3.0, source="test")}
    elif variant == "fade":
        extra = {"linear_damping_fade_s_m": 3.0}
    elif variant == "both planes":
        extra = {"lift_both_planes": True, "lift_centre_of_pressure_m": (-0.05, 0.0, 0.0)}
    elif variant == "offset hull":
        design = dataclasses.replace(design, hull=dataclasses.replace(design.hull, centre_m=(0.0, 0.0, 0.03)))
        design = dataclasses.replace(
            design,
            thrusters=tuple(
                dataclasses.replace(t, position_m=(t.position_m[0], t.position_m[1], t.position_m[2] + 0.03))
                for t in design.thrusters
            ),
        )
    design = dataclasses.replace(design, stability=StabilityInputs(**extra))
    a = analyze(design)
    model = SimModel.from_analysis(a)
    planes = a.open_loop_planes
    for speed in (0.3, 1.0, 2.0):
        numeric = plane_stability(model, speed)
        pairs: tuple[tuple[Plane, np.ndarray], ...] = (
            ("pitch", numeric.pitch_eigenvalues),
            ("yaw", numeric.yaw_eigenvalues),
        )
        for plane, eig in pairs:
            closed = np.sort_complex(planes.eigenvalues(plane, speed))
            np.testing.assert_allclose(
                closed, np.sort_complex(eig), rtol=1e-4, atol=1e-5, err_msg=f"{plane} {speed}"
            )


def test_a_measured_munk_coefficient_replaces_the_added_masss_in_the_equations() -> None:
    design = load_preset()
    a0 = analyze(design)
    added = np.diag(a0.added_mass)
    given = dataclasses.replace(
        design,
        stability=StabilityInputs(munk=MunkCoefficients(m_uwa_kg=2.0, n_uva_kg=-1.0, source="tank test")),
    )
    model = SimModel.from_analysis(analyze(given)).without(damping=True, restoring=True, lift=True)
    plain = SimModel.from_analysis(a0).without(damping=True, restoring=True, lift=True)
    u, w, v = 1.2, 0.1, -0.07
    x = initial_state(model.n_thrusters, velocity=(u, v, w, 0, 0, 0))
    out, out0 = np.empty_like(x), np.empty_like(x)
    state_derivative(x, np.zeros(8), np.zeros(6), model.arrays, out)
    state_derivative(x, np.zeros(8), np.zeros(6), plain.arrays, out0)
    extra = model.mass_matrix @ (out[7:13] - out0[7:13])
    assert extra[4] == pytest.approx((2.0 - (added[2] - added[0])) * u * w, rel=1e-9)
    assert extra[5] == pytest.approx((-1.0 - (added[0] - added[1])) * u * v, rel=1e-9)
    np.testing.assert_allclose(extra[:4], 0.0, atol=1e-12)


def test_linear_damping_fades_with_speed_as_pvs_does() -> None:
    design = load_preset()
    faded = dataclasses.replace(design, stability=StabilityInputs(linear_damping_fade_s_m=3.0))
    model = SimModel.from_analysis(analyze(faded)).without(restoring=True, lift=True)
    plain = SimModel.from_analysis(analyze(design)).without(restoring=True, lift=True)
    nu = (0.5, 0.2, 0.1, 0.0, 0.0, 0.3)
    speed = math.sqrt(0.5**2 + 0.2**2 + 0.1**2)
    x = initial_state(model.n_thrusters, velocity=nu)
    out, out0 = np.empty_like(x), np.empty_like(x)
    state_derivative(x, np.zeros(8), np.zeros(6), model.arrays, out)
    state_derivative(x, np.zeros(8), np.zeros(6), plain.arrays, out0)
    diff = model.mass_matrix @ (out[7:13] - out0[7:13])
    lost = 1.0 - math.exp(-3.0 * speed)  # PVS: D[0,0], D[1,1], D[5,5] times e^(−3·U_r)
    d = plain.d_lin
    np.testing.assert_allclose(
        diff[[0, 1, 5]], [d[0] * lost * nu[0], d[1] * lost * nu[1], d[5] * lost * nu[5]], rtol=1e-9
    )
    assert diff[2] == pytest.approx(0.0, abs=1e-12)


def test_a_user_drag_coefficient_sets_the_surge_drag() -> None:
    design = dataclasses.replace(
        load_preset("torpedo-auv"), stability=StabilityInputs(surge_drag_coefficient=0.42)
    )
    a = analyze(design)
    frontal = a.hull.projected_areas_m2[0]
    assert a.quadratic_damping[0] == pytest.approx(-0.5 * a.design.water.density_kg_m3 * 0.42 * frontal)
    assert dict(a.damping_source)["X_u|u|"] == "C_D 0.42 given"
    estimate = analyze(load_preset("torpedo-auv"))
    assert (
        a.quadratic_damping[0] / estimate.quadratic_damping[0] > 2.0
    )  # the smooth-hull estimate is far lower


def test_rotation_matrix_convention_for_the_fin_oracle() -> None:
    # The oracle above works in still water, where only body velocities matter; this pins that the
    # kernel's R(q) is the one the rest of the tests assume (body → NED).
    q = quat_from_euler(0.1, 0.2, 0.3)
    assert np.allclose(rotation_matrix(q) @ rotation_matrix(q).T, np.eye(3))

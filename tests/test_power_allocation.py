"""Least-power allocation against a dense search of the same problem, and the simulator drawing what it says.

The reference is independent of the allocator: every thrust vector that makes the wrench is f = f₀ + N z
(f₀ the least-squares solution, N an orthonormal basis of B's null space, from scipy), z is searched on a
dense grid and refined around the best point, each candidate inside the limits is priced on the thrusters'
curves directly (``VoltageCurve.power_for_thrust`` at the bollard thrust f/s of its jet share s and, against
an inflow, through the bilinear model), and the cheapest is the minimum. The issue's case (#21): the
paper's oval, 0.4 kg heavy, T200s on a 14.8 V battery, whose top verticals blow into the hull (9 % of their
reverse thrust gets through): least norm draws 96.8 W to hover, the bottom pair alone about 6 W.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from studio.io.presets import load_preset
from studio.physics.power_allocation import (
    branch_power,
    inflow_tables,
    least_power,
    power_tables,
    start_power,
)
from studio.physics.propeller import bollard_equivalent
from studio.sim.model import SimModel
from studio.sim.simulate import simulate
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Battery, Electrical
from studio.vehicle.performance import PowerLayout, performance, steady_wrench
from tests import report_reference


def _heavy_oval_at_14_8_v():
    d = load_preset("paper-oval-hover")
    comps = tuple(c for c in d.mass.components if c.name != "battery")
    old = next(c for c in d.mass.components if c.name == "battery")
    battery = Battery(
        energy_wh=200.0, voltage_v=14.8, mass_kg=old.mass_kg, volume_m3=0.0, position_m=old.position_m
    )
    return analyze(
        dataclasses.replace(
            d,
            thrusters=tuple(dataclasses.replace(t, model="T200") for t in d.thrusters),
            mass=dataclasses.replace(d.mass, mass_kg=d.mass.mass_kg + 0.4, components=comps),
            electrical=Electrical(battery=battery),
        )
    )


@pytest.fixture(scope="module")
def heavy():
    return _heavy_oval_at_14_8_v()


def _curve_power(lay: PowerLayout, F: np.ndarray, va_f: np.ndarray, va_r: np.ndarray) -> np.ndarray:
    """(K,) summed power of K thrust vectors, straight from the curves (no allocator code)."""
    total = np.zeros(F.shape[0])
    nf, nr, tf, tr = lay.full_speeds()
    for j, c in enumerate(lay.curves):
        assert c is not None
        f = F[:, j]
        fwd = f >= 0.0
        share = np.where(fwd, lay.jet_forward[j], lay.jet_reverse[j])
        bollard = bollard_equivalent(
            np.abs(f) / share,
            np.where(fwd, va_f[j], va_r[j]),
            np.where(fwd, tf[j], tr[j]),
            np.where(fwd, nf[j], nr[j]),
            lay.diameters[j],
            lay.j0[j],
        )
        p = np.asarray(c.power_for_thrust(np.where(fwd, bollard, -bollard)))
        total += np.where(f == 0.0, 0.0, p)
    return total


def _dense_minimum(lay: PowerLayout, tau: np.ndarray, nu: np.ndarray, *, grid: int = 241, rounds: int = 6):
    """The least power over the thrusts that make τ within the limits, by a dense search of B's null space."""
    lo, hi, va_f, va_r = lay.limits_at(nu)
    f0 = np.linalg.lstsq(lay.B, tau, rcond=None)[0]
    null = scipy.linalg.null_space(lay.B)
    k = null.shape[1]
    assert k == 2  # eight thrusters, six DoFs: a plane to search
    half = np.full(k, float(np.linalg.norm(np.maximum(-lo, hi)) + np.linalg.norm(f0)))
    centre = np.zeros(k)
    best = (np.inf, f0)
    # Each thruster may also be off exactly (a dense grid never lands on zero): the points of the plane
    # where one thrust is zero are searched along their lines too.
    for _ in range(rounds):
        axes = [np.linspace(c - h, c + h, grid) for c, h in zip(centre, half)]
        Z = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, k)
        lines = []
        for j in range(null.shape[0]):
            if abs(null[j, 1]) > 1e-12:
                z0 = Z[:, 0]
                lines.append(np.column_stack([z0, -(f0[j] + null[j, 0] * z0) / null[j, 1]]))
        Z = np.vstack([Z, *lines])
        F = f0[None] + Z @ null.T
        F[np.abs(F) < 1e-12] = 0.0
        inside = np.all((lo - 1e-9 <= F) & (hi + 1e-9 >= F), axis=1)
        p = _curve_power(lay, F[inside], va_f, va_r)
        i = int(np.argmin(p))
        if p[i] < best[0]:
            best = (float(p[i]), F[inside][i])
        centre = Z[inside][i]
        half = half * 6.0 / (grid - 1)
    return best


def test_hover_power_is_the_dense_minimum_and_least_norm_is_the_issues_96_8_w(heavy) -> None:
    lay = PowerLayout.of(heavy)
    tau = steady_wrench(heavy, np.zeros(6))
    watts, _ = _dense_minimum(lay, tau, np.zeros(6))
    report = performance(heavy)
    assert report.hover.allocation == "least-power" and report.hover.held
    assert report.hover.total_power_w == pytest.approx(watts, rel=0.02)
    assert 5.0 < watts < 7.0  # the bottom pair, about 2 × 2.96 W
    # The named least-norm option is the old split: a quarter of the lift each, 96.8 W.
    old = performance(heavy, "least-norm").hover
    assert old.allocation == "least-norm"
    assert old.total_power_w == pytest.approx(96.8, abs=0.05)
    # Endurance follows the power: the battery over the thrusters' draw.
    assert report.hover.total_power_w is not None
    assert report.hover.endurance_thrusters_only_h == pytest.approx(200.0 / report.hover.total_power_w)


@pytest.mark.parametrize("name", ["random-109", "random-191"])
def test_hover_on_stair_stepped_curves_is_the_dense_minimum(name: str) -> None:
    # Two of the report-reference's random 8-thruster layouts (presets moved, turned and copied), hovering on
    # T200s at a few watts, where the measured curves' steps at low thrust (current read in 0.05 A) give
    # the power local minima at rest: the cold and least-norm starts alone stopped in one 5.1 % and 12.1 %
    # above the dense search (2.22 against 2.11 W, 4.28 against 3.82 W); the floor and the
    # each-thruster-off starts, which the report takes against a current, find the minimum at rest too.
    design = next(d for d in report_reference.designs() if d.name == name)
    a = analyze(design)
    lay = PowerLayout.of(a)
    assert scipy.linalg.null_space(lay.B).shape[1] == 2
    watts, _ = _dense_minimum(lay, steady_wrench(a, np.zeros(6)), np.zeros(6))
    hover = performance(a).hover
    assert hover.held and hover.allocation == "least-power" and hover.total_power_w is not None
    assert watts * (1.0 - 0.01) <= hover.total_power_w <= watts * 1.02


def test_the_report_says_which_thrusters_carry_hover_and_why(heavy) -> None:
    load = performance(heavy).hover.load
    assert load.startswith("carried by v-bottom-starboard 1.96 N reverse")
    assert "v-top-front idles" in load and "reverse jet keeps 9% of its thrust" in load
    assert "47.1 W" in load  # what the least-norm split would have cost it


def test_the_simulator_hovers_on_the_power_the_report_finds(heavy) -> None:
    lay = PowerLayout.of(heavy)
    watts, _ = _dense_minimum(lay, steady_wrench(heavy, np.zeros(6)), np.zeros(6))
    run = simulate(heavy, duration_s=20.0, target=(0, 0, 0, 0, 0, 0))
    assert run.power_w is not None
    steady = run.t_s >= 15.0
    assert np.ptp(run.power_w[steady]) < 0.01 * watts
    assert float(np.mean(run.power_w[steady])) == pytest.approx(watts, rel=0.02)
    assert float(np.mean(run.power_w[steady])) == pytest.approx(
        performance(heavy).hover.total_power_w, rel=0.02
    )


@pytest.mark.parametrize("preset", ["paper-oval-hover", "vectored-8-heavy-rov"])
def test_station_keeping_against_a_current_is_the_dense_minimum(preset) -> None:
    # Against 0.4 m/s each horizontal thruster needs a command just to hold its propeller against the
    # inflow, so which of them run is a choice: on the oval one pair alone is cheapest; on the re-mounted
    # heavy ROV all four, its front pair in reverse (0.8 W + 1.6 W a side on the curves' 0.8 W stairs, where
    # the aft pair alone takes 2.76 W a side). The report runs the horizontals the dense minimum runs.
    a = analyze(load_preset(preset))
    lay = PowerLayout.of(a)
    nu = np.array([0.4, 0.0, 0.0, 0.0, 0.0, 0.0])
    tau = steady_wrench(a, nu)
    watts, dense = _dense_minimum(lay, tau, nu)
    case = performance(a).station_keeping[0]
    assert case.held
    assert case.total_power_w == pytest.approx(watts, rel=0.02)
    least_norm = performance(a, "least-norm").station_keeping[0].total_power_w
    assert case.total_power_w is not None and least_norm is not None
    assert case.total_power_w < least_norm
    assert int(np.sum(np.abs(case.thrust_n[:4]) > 0.0)) == int(np.sum(np.abs(dense[:4]) > 0.0))
    # One call of the allocator, from cold, on the tables at the inflow, finds it too (the report's
    # several starts are not what finds it): the steps where a branch starts are searched on and off.
    f_min, f_max, va_f, va_r = lay.limits_at(nu)
    f = least_power(
        lay.B, f_min, f_max, tau, *lay.power_tables(va_f, va_r), reference_length_m=lay.reference_length_m
    )
    np.testing.assert_allclose(lay.B @ f, tau, atol=1e-6 * np.abs(tau).max())
    assert float(lay.price(f, va_f, va_r).sum()) == pytest.approx(watts, rel=0.02)


@pytest.mark.parametrize("preset", ["paper-oval-hover", "vectored-8-heavy-rov"])
def test_the_simulators_tables_at_an_inflow_are_the_reports(preset) -> None:
    # The simulator builds each step's tables from its command tables at rest (``inflow_tables``), the
    # report from the curves (``PowerLayout.power_tables``): the same power at every thrust, the start's
    # step included (it stands at 1e-9 of full thrust in one, 1e-6 of the first point in the other).
    a = analyze(load_preset(preset))
    lay = PowerLayout.of(a)
    model = SimModel.from_analysis(a)
    arrays = model.arrays
    nu = np.array([0.4, 0.1, -0.05, 0.0, 0.0, 0.2])
    _, _, va_f, va_r = lay.limits_at(nu)
    tn, tw, full = lay.power_tables(va_f, va_r)
    rest_n, rest_w, rest_full = arrays.power_command_n, arrays.power_w, arrays.power_full_n
    m = rest_n.shape[2] + 1
    n = rest_n.shape[0]
    out_n, out_w, out_full = np.zeros((n, 2, m)), np.zeros((n, 2, m)), np.zeros((n, 2))
    inflow_tables(rest_n, rest_w, rest_full, arrays.inflow_gain, va_f, out_n, out_w, out_full)
    np.testing.assert_allclose(out_full, full, rtol=1e-9)
    for j in range(n):
        for b in range(2):
            assert (start_power(out_n, out_w, out_full, j, b) > 0.0) == (
                start_power(tn, tw, full, j, b) > 0.0
            )
            assert start_power(out_n, out_w, out_full, j, b) == pytest.approx(start_power(tn, tw, full, j, b))
            for t in np.linspace(1e-3, 1.0, 97) * full[j, b]:
                assert branch_power(out_n, out_w, j, b, t) == pytest.approx(
                    branch_power(tn, tw, j, b, t), rel=1e-5, abs=1e-9
                )


def test_the_tables_go_to_the_kernels_as_read_only_views_and_the_callers_stay_writable() -> None:
    # ``allocate_least_power`` takes one ``PowerTables`` layout whatever the caller (read-only, C-contiguous
    # float64): from Python, ``power_tables`` views the caller's arrays without changing their flags or
    # copying them.
    tn, tw = np.arange(24.0).reshape(2, 2, 6), np.arange(24.0).reshape(2, 2, 6) * 0.5
    full = np.array([[5.0, 4.0], [5.0, 4.0]])
    tables = power_tables(tn, tw, full)
    for got, given in zip(tables, (tn, tw, full)):
        assert not got.flags.writeable and got.flags.c_contiguous and got.dtype == np.float64
        assert given.flags.writeable
        assert np.shares_memory(got, given) and np.array_equal(got, given)
    # Arrays to be converted: converted copies.
    strided = power_tables(np.asfortranarray(tn), tw, full.astype(np.float32))
    assert strided.table_n.flags.c_contiguous and strided.full_n.dtype == np.float64
    assert np.array_equal(strided.table_n, tn) and np.array_equal(strided.full_n, full)

"""The power report's shortcuts around the least-power solves give the numbers of the plain computation.

``PowerLayout.price`` reads each curve once per direction for all the thrusters that share it; the plain
reading is one ``np.interp`` per thruster. ``PowerLayout._least_power`` walks the switching-off of traces
once per distinct first answer of its starts; the plain search walks it from every start. Both must give
the same bits on every preset, at rest and against each current.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from studio.io.presets import load_preset, preset_names
from studio.physics.memo import array_key
from studio.physics.propeller import bollard_equivalent
from studio.vehicle import performance as performance_module
from studio.vehicle.analysis import analyze, clear_caches
from studio.vehicle.performance import PowerLayout, bounded_allocation, steady_wrench

FloatArray = np.ndarray


def _plain_price(lay: PowerLayout, f: FloatArray, va_f: FloatArray, va_r: FloatArray) -> FloatArray:
    """Each thruster's power read on its own curve, one interpolation per thruster."""
    nf, nr, tf, tr = lay.full_speeds()
    forward = f >= 0.0
    prop = np.abs(f) / np.maximum(np.where(forward, lay.jet_forward, lay.jet_reverse), 1e-12)
    bollard = bollard_equivalent(
        prop,
        np.where(forward, va_f, va_r),
        np.where(forward, tf, tr),
        np.where(forward, nf, nr),
        lay.diameters,
        lay.j0,
    )
    out = np.zeros(f.size)
    for j, c in enumerate(lay.curves):
        if f[j] != 0.0 and c is not None:
            table = (
                (c.forward_thrust_n, c.forward_power_w)
                if forward[j]
                else (c.reverse_thrust_n, c.reverse_power_w)
            )
            out[j] = np.interp(bollard[j], *table)
    return out


def _plain_least_power(
    lay: PowerLayout,
    tau: FloatArray,
    f_min: FloatArray,
    f_max: FloatArray,
    f_ln: FloatArray,
    held: bool,
    tables: tuple[FloatArray, FloatArray, FloatArray],
    va_f: FloatArray,
    va_r: FloatArray,
) -> FloatArray:
    """The report's multi-start least-power search with the switching-off walked from every start."""
    least_power = performance_module.least_power
    L = lay.reference_length_m
    starts: list[FloatArray | None] = [None, f_ln]
    if np.any(va_f > 0.0) or np.any(va_r > 0.0):
        zero = np.zeros_like(va_f)
        starts.append(
            least_power(lay.B, f_min, f_max, tau, *lay.power_tables(zero, zero), reference_length_m=L)
        )
        starts.append(least_power(lay.B, f_min, f_max, tau, *tables, reference_length_m=L, floor_share=0.1))
        for j in range(f_ln.size):
            lo, hi = f_min.copy(), f_max.copy()
            lo[j] = hi[j] = 0.0
            g, made = bounded_allocation(lay.B, lo, hi, tau, L, _qp=lay.qp)
            if made or not held:
                starts.append(g)
    solved: dict[tuple, tuple[FloatArray, float]] = {}

    def solve(lo: FloatArray, hi: FloatArray, start: FloatArray | None) -> tuple[FloatArray, float]:
        key = array_key(lo, hi, np.zeros(0) if start is None else np.asarray(start, dtype=float))
        if key not in solved:
            c = least_power(lay.B, lo, hi, tau, *tables, reference_length_m=L, warm_start=start)
            made = not held or performance_module._holds(lay.B, c, tau, L)
            solved[key] = c, (float(_plain_price(lay, c, va_f, va_r).sum()) if made else math.inf)
        return solved[key]

    best, best_w = f_ln, float(_plain_price(lay, f_ln, va_f, va_r).sum())
    for g in starts:
        f, watts = solve(f_min, f_max, g)
        off = np.zeros(f.size, dtype=bool)
        changed = True
        while changed:
            changed = False
            top = float(np.max(np.abs(f), initial=0.0))
            for j in np.argsort(np.abs(f)):
                if off[j] or f[j] == 0.0 or abs(f[j]) >= performance_module._IDLE_SHARE * top:
                    continue
                trial = off.copy()
                trial[j] = True
                c, w = solve(
                    np.where(trial, 0.0, f_min), np.where(trial, 0.0, f_max), np.where(trial, 0.0, f)
                )
                if w < watts:
                    f, watts, off, changed = c, w, trial, True
                    break
        if watts < best_w:
            best, best_w = f, watts
    return best


@pytest.mark.parametrize("name", preset_names())
def test_prices_are_read_per_thruster_bit_for_bit(name: str) -> None:
    """At rest and against each current, on the held thrusts and on random ones (either direction, some
    off), ``price`` equals one interpolation per thruster, byte for byte."""
    clear_caches()
    a = analyze(load_preset(name))
    lay = PowerLayout.of(a)
    if not lay.has_power:
        pytest.skip(f"{name} has a thruster without a curve: no price")
    rng = np.random.default_rng(7)
    checked = 0
    for u in (0.0, *a.design.analysis.currents_m_s):
        nu = np.array([u, 0.0, 0.0, 0.0, 0.0, 0.0])
        f_min, f_max, va_f, va_r = lay.limits_at(nu)
        thrusts = [np.asarray(lay.hold(steady_wrench(a, nu), nu).thrust_n)]
        for _ in range(20):
            f = rng.uniform(f_min, f_max)
            f[rng.random(f.size) < 0.3] = 0.0
            thrusts.append(f)
        thrusts.append(np.where(rng.random(f_min.size) < 0.5, -0.0, 0.0))
        for f in thrusts:
            assert lay.price(f, va_f, va_r).tobytes() == _plain_price(lay, f, va_f, va_r).tobytes()
            checked += 1
    assert checked == 22 * (1 + len(a.design.analysis.currents_m_s))


@pytest.mark.parametrize("name", preset_names())
def test_least_power_walks_each_first_answer_once_to_the_plain_searchs_bits(name: str) -> None:
    """The report's least-power thrusts at rest and against each current are the plain search's (every
    start walked), byte for byte."""
    clear_caches()
    a = analyze(load_preset(name))
    lay = PowerLayout.of(a)
    if not lay.has_power:
        pytest.skip(f"{name} has a thruster without a curve: least-norm only")
    for u in (0.0, *a.design.analysis.currents_m_s):
        nu = np.array([u, 0.0, 0.0, 0.0, 0.0, 0.0])
        tau = steady_wrench(a, nu)
        f_min, f_max, va_f, va_r = lay.limits_at(nu)
        f_ln, held = bounded_allocation(lay.B, f_min, f_max, tau, lay.reference_length_m, _qp=lay.qp)
        tables = lay.power_tables(va_f, va_r)
        got = lay._least_power(tau, f_min, f_max, f_ln, held, tables, va_f, va_r)
        want = _plain_least_power(lay, tau, f_min, f_max, f_ln, held, tables, va_f, va_r)
        assert got.tobytes() == want.tobytes(), (name, u)
        assert np.asarray(lay.hold(tau, nu).thrust_n).tobytes() == want.tobytes()

"""The power report keeps its numbers bit for bit while its arithmetic around the least-power kernel is
made cheaper (issue 24, report32), and the compiled pieces it uses give numpy's answers.

``tests/data/report_reference.json`` holds a digest of every number of the report (``report_reference``)
of every preset and 200 seeded random layouts (N = 6..12), least-power and least-norm, recorded on main
before these changes: the report must give the same digests from empty memos and with memos carried from
layout to layout (as a drag does). ``report_kernels.price_thrusts`` must price as ``np.interp`` on each
thruster's curve after ``bollard_equivalent`` and sum as ``np.sum``; ``hold_verdict`` must never contradict
numpy's hold test, and must hand the cases within its rounding bound to numpy.
"""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

from studio.io.presets import load_preset, preset_names
from studio.physics.report_kernels import hold_verdict, price_thrusts
from studio.vehicle import performance as pm
from studio.vehicle.analysis import analyze
from tests import report_reference
from tests.test_power_report_work import _plain_price


@pytest.fixture(scope="module")
def recorded() -> dict[str, str] | None:
    """The recorded digests, or None on a CPU other than the one they were recorded on: the report's
    numbers pass through numpy's BLAS, whose kernels OpenBLAS picks by CPU, so another CPU may round them
    otherwise (``report_reference.MACHINE_PATH``)."""
    want = json.loads(report_reference.PATH.read_text())
    assert len(want) == 2 * (len(preset_names()) + report_reference.LAYOUTS)
    if report_reference.MACHINE_PATH.read_text().strip() != report_reference.machine():
        return None
    return want


@functools.cache
def _digests(fresh: bool) -> dict[str, str]:
    """``report_reference.digests`` once per way of running it in this module (each is a minute on a
    2-core machine; on another CPU both tests compare both ways)."""
    return report_reference.digests(fresh=fresh)


@pytest.mark.parametrize("fresh", [True, False], ids=["memos-emptied", "memos-carried"])
def test_every_report_keeps_the_recorded_digest(fresh: bool, recorded: dict[str, str] | None) -> None:
    got = _digests(fresh)
    if recorded is None:
        # Another CPU: the recording cannot speak for it, but the report must still give one answer
        # whether its memos were emptied or carried from layout to layout.
        other = _digests(not fresh)
        assert [k for k in got if got[k] != other[k]] == []
        return
    assert sorted(got) == sorted(recorded)
    assert [k for k in recorded if got[k] != recorded[k]] == []


def test_the_recording_names_the_machine_it_holds_for() -> None:
    recorded_on = report_reference.MACHINE_PATH.read_text().strip()
    triple, cpu, features = recorded_on.split(" ")
    assert triple and cpu and features.startswith(("+", "-"))


@pytest.mark.parametrize("name", preset_names())
def test_the_compiled_price_is_numpys_per_thruster_and_in_sum(name: str) -> None:
    """On random thrusts (either direction, some off, signed zeros, beyond full throttle) and on thrusts
    whose bollard equivalent falls on a curve point, at rest and against each current."""
    a = analyze(load_preset(name))
    lay = pm.PowerLayout.of(a)
    if not lay.has_power:
        pytest.skip(f"{name} has a thruster without a curve: no price")
    assert all(c is not None for c in lay.curves)  # so the plain price reads every thruster's curve
    rng = np.random.default_rng(32)
    checked = 0
    for u in (0.0, *a.design.analysis.currents_m_s):
        _, _, va_f, va_r = lay.limits_at(np.array([u, 0.0, 0.0, 0.0, 0.0, 0.0]))
        pricer = lay.pricer(va_f, va_r)
        for k in range(60):
            f = rng.uniform(1.3 * lay.f_min, 1.3 * lay.f_max)
            f[rng.random(f.size) < 0.3] = 0.0
            if k % 10 == 0:
                f[rng.random(f.size) < 0.5] = -0.0
            want = _plain_price(lay, f, va_f, va_r)
            got, total = pricer.powers(f)
            assert got.tobytes() == want.tobytes()
            assert np.float64(total).tobytes() == want.sum().tobytes()
            checked += 1
        if u == 0.0:
            # At rest a thrust of a curve point's bollard thrust reads that point (numpy's exact branch).
            c = lay.curves[0]
            assert c is not None
            f = np.full(lay.f_max.size, float(np.asarray(c.forward_thrust_n)[2])) * lay.jet_forward
            assert pricer.powers(f)[0].tobytes() == _plain_price(lay, f, va_f, va_r).tobytes()
    assert checked == 60 * (1 + len(a.design.analysis.currents_m_s))


def test_the_compiled_sum_is_numpys_pairwise_sum() -> None:
    """``price_thrusts``'s total is ``np.sum`` of its powers for 1..40 thrusters (numpy's pairwise sum)."""
    rng = np.random.default_rng(5)
    for n in range(1, 41):
        ones = np.ones((n, 2))
        curve_n = np.tile(np.array([0.0, 1e9]), (n, 2, 1))
        curve_m = np.full((n, 2), 2, dtype=np.int64)
        for _ in range(100):
            f = rng.uniform(-100.0, 100.0, n) * 10.0 ** rng.integers(-8, 3, n)
            out = np.empty(n)
            total = price_thrusts(f, ones, 0.0 * ones, 0.0 * ones, ones, curve_n, curve_n, curve_m, out)
            assert np.float64(total).tobytes() == out.sum().tobytes()
            assert np.all(out > 0.0)


def test_the_hold_verdict_agrees_with_numpy_and_leaves_it_the_close_calls() -> None:
    """Random layouts and thrusts, with τ = B f plus a residual scaled to land just inside, just outside
    and on the tolerance: a sure answer is numpy's, and only the close ones are left to it."""
    rng = np.random.default_rng(24)
    sure = unsure = 0
    for _ in range(3000):
        n = int(rng.integers(3, 13))
        B = rng.normal(0.0, 1.0, (6, n)) * rng.choice([1.0, 0.3], (6, 1))
        f = rng.uniform(-30.0, 30.0, n) * (rng.random(n) < 0.8)
        sw = np.sqrt(np.array([1.0, 1.0, 1.0, *(3 * [1.0 / float(rng.uniform(0.2, 2.0)) ** 2])]))
        tau0 = B @ f
        scale = max(
            float(np.max(np.abs(tau0) * sw)), float((np.abs(B * f).sum(axis=1) * sw).max(initial=0.0))
        )
        tol = pm.HOLD_REL_TOL * max(scale, 1e-12)
        k = int(rng.integers(6))
        share = rng.choice([0.0, 0.5, 1.0 - 1e-12, 1.0, 1.0 + 1e-12, 2.0, 1e3])
        tau = tau0.copy()
        tau[k] += rng.choice([-1.0, 1.0]) * share * tol / sw[k]
        want = pm._holds_numpy(B, f, tau, sw)
        verdict = hold_verdict(B, f, tau, sw)
        if verdict >= 0:
            sure += 1
            assert (verdict == 1) == want, (share, verdict, want)
        else:
            unsure += 1
            assert abs(share - 1.0) < 1e-6, share  # only a call at the tolerance is left to numpy
        length = float(rng.uniform(0.2, 2.0))
        assert pm._holds(B, f, tau, length) == pm._holds_numpy(B, f, tau, pm._root_weights(length))
    assert sure > 1500 and unsure > 0


def test_the_tables_are_assembled_as_filled_branch_by_branch() -> None:
    """``_assemble_tables`` (all rows at once) gives the bits of filling zeros branch by branch: each
    branch, then its last thrust plus 1e-9·k and its last power up to one past the longest."""
    rng = np.random.default_rng(9)
    for _ in range(500):
        n = int(rng.integers(1, 13))
        branches = []
        for _ in range(2 * n):
            size = int(rng.integers(1, 30))
            branches.append((np.sort(rng.uniform(0.0, 50.0, size)), rng.uniform(0.0, 300.0, size)))
        m = max(t.size for t, _ in branches) + 1
        tn, tw, full = np.zeros((n, 2, m)), np.zeros((n, 2, m)), np.zeros((n, 2))
        for i, (t, w) in enumerate(branches):
            j, k = divmod(i, 2)
            tn[j, k, : t.size], tw[j, k, : t.size] = t, w
            tn[j, k, t.size :] = t[-1] + 1e-9 * np.arange(1, m - t.size + 1)
            tw[j, k, t.size :] = w[-1]
            full[j, k] = t[-1]
        got = pm._assemble_tables(branches)
        for a, b in zip(got, (tn, tw, full)):
            assert a.shape == b.shape and a.flags.c_contiguous and not a.flags.writeable
            assert a.tobytes() == b.tobytes()

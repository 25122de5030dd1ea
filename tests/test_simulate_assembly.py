"""simulate()'s result is what it was before its assembly was compiled (issue 24 item 5): every field, bit
for bit, on several presets and manoeuvres, with least-norm and least-power allocation.

The old assembly (``tests/simulate_before.py``: main's ``simulate`` at a38cba9, verbatim) and the new one
read the same compiled loop, so any difference is the assembly's. No tolerance is needed: the new one does
the same arithmetic in the same order — the compiled pass (``departure.track``, ``departure.command_flags``)
only the additions, products, square roots and comparisons numpy did, and every arctan2 still numpy's (its
SIMD arctan2 differs from libm's in the last bit), the steady states numpy's pairwise sums over the same
elements (``metrics.step_metrics_of``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from studio.io.presets import load_preset
from studio.sim.departure import (
    attitude_error,
    command_flags,
    continuous_rpy,
    relative_velocity,
    track,
)
from studio.sim.metrics import step_metrics, step_metrics_of
from studio.sim.simulate import angle_of_attack, simulate
from studio.vehicle.analysis import analyze

from .simulate_before import simulate_before

#: Manoeuvres that between them raise every finding the assembly writes but an allocation failure (the
#: saturation, a short wrench, stall, departures by authority and by the flow, instability, divergence, a
#: target not reached, power beyond full throttle, a plane no thruster turns) and take the short paths (one
#: step, two steps, a fine and a coarse step, a run that stands still).
CASES: dict[str, dict[str, Any]] = {
    "pose-yaw-current": {
        "duration_s": 6.0,
        "target": (1.0, 0.0, 0.0, 0.0, 0.0, 1.57),
        "current_ned_m_s": (0.0, 0.4, 0.0),
    },
    "pose-pitch": {"duration_s": 4.0, "target": (0.0, 0.0, 0.5, 0.0, 0.3, 0.0)},
    "pose-turned-start": {
        "duration_s": 3.0,
        "target": (0.5, 0.5, 0.0, 1.2, 0.0, -2.5),
        "initial_rpy_rad": (0.1, -0.2, 0.3),
    },
    "hold-big": {"duration_s": 4.0, "wrench": (80.0, 20.0, 10.0, 0.0, 0.0, 0.0), "hold_attitude": True},
    "open-schedule-moment": {
        "duration_s": 3.0,
        "wrench": [(0.0, (5, 0, 0, 0, 0, 0)), (1.5, (0, 0, 0, 0, 0, 1.0))],
    },
    "open-force": {
        "duration_s": 6.0,
        "wrench": (40.0, 0.0, 5.0, 0.0, 0.0, 0.0),
        "initial_rpy_rad": (0.05, 0.05, 0.0),
    },
    "ideal-pose": {"duration_s": 2.0, "target": (0.3, 0.0, 0.2, 0.0, 0.0, 0.5), "ideal_thrust": True},
    "diverge": {"duration_s": 2.0, "wrench": (1e7, 0, 0, 0, 0, 1e6), "ideal_thrust": True},
    "fine-dt": {"duration_s": 1.5, "dt": 0.002, "target": (0.2, 0.1, 0.0, 0.0, 0.1, 0.4)},
    "coarse-dt": {"duration_s": 4.0, "dt": 0.05, "target": (0.2, 0.1, 0.0, 0.0, 0.1, 0.4)},
    "two-steps": {"duration_s": 0.02, "target": (0.2, 0.0, 0.0, 0.0, 0.0, 0.3)},
    "one-step": {"duration_s": 0.01, "wrench": (1.0, 0, 0, 0, 0, 0)},
    "hold-still": {"duration_s": 1.0, "hold_attitude": True},
}
PRESETS = ("paper-cylinder-hover", "paper-oval-hover", "simple-3-rov", "torpedo-auv", "vectored-8-heavy-rov")


def _fields(result: Any) -> dict[str, Any]:
    out = {}
    for f in dataclasses.fields(result):
        value = getattr(result, f.name)
        if f.name == "warnings":
            value = [w.to_dict() for w in value]
        elif f.name == "departure":
            value = None if value is None else dataclasses.asdict(value)
        out[f.name] = value
    out["to_dict()"] = result.to_dict()
    out["attitude_track()"] = result.attitude_track()
    return out


def _differences(old: Any, new: Any, path: str = "") -> list[str]:
    """Where ``new`` is not ``old`` bit for bit (arrays by bytes, shape and dtype; floats by bits)."""
    if isinstance(old, np.ndarray) or isinstance(new, np.ndarray):
        same = (
            isinstance(old, np.ndarray)
            and isinstance(new, np.ndarray)
            and old.shape == new.shape
            and old.dtype == new.dtype
            and old.tobytes() == new.tobytes()
        )
        return [] if same else [f"{path}: {old!r} != {new!r}"]
    if type(old) is not type(new):
        return [f"{path}: {type(old).__name__} {old!r} != {type(new).__name__} {new!r}"]
    if isinstance(old, dict):
        if old.keys() != new.keys():
            return [f"{path}: keys {sorted(old)} != {sorted(new)}"]
        return [d for k in old for d in _differences(old[k], new[k], f"{path}.{k}")]
    if isinstance(old, (list, tuple)):
        if len(old) != len(new):
            return [f"{path}: {len(old)} items != {len(new)}"]
        return [d for i, (a, b) in enumerate(zip(old, new)) for d in _differences(a, b, f"{path}[{i}]")]
    if isinstance(old, float):
        same = (old == new and math.copysign(1.0, old) == math.copysign(1.0, new)) or (
            math.isnan(old) and math.isnan(new)
        )
        return [] if same else [f"{path}: {old!r} != {new!r}"]
    return [] if old == new else [f"{path}: {old!r} != {new!r}"]


@pytest.fixture(scope="module")
def analyses() -> dict[str, Any]:
    return {name: analyze(load_preset(name)) for name in PRESETS}


@pytest.mark.parametrize("allocation", ["least-norm", "least-power"])
@pytest.mark.parametrize("preset", PRESETS)
def test_every_field_of_the_result_is_what_the_numpy_assembly_gave(analyses, preset, allocation) -> None:
    codes: set[str] = set()
    for name, kwargs in CASES.items():
        old = simulate_before(analyses[preset], allocation=allocation, **kwargs)
        new = simulate(analyses[preset], allocation=allocation, **kwargs)
        found = _differences(_fields(old), _fields(new), name)
        assert not found, "\n".join(found[:20])
        codes |= {w.code for w in new.warnings}
    # The cases reached the findings the assembly writes (each preset reaches its own few).
    assert {"saturated", "wrench-short", "run-diverged"} <= codes


def test_the_cases_reach_every_finding_the_assembly_writes(analyses) -> None:
    codes = {
        w.code
        for preset in PRESETS
        for name in ("hold-big", "open-force", "pose-pitch", "pose-yaw-current", "ideal-pose", "diverge")
        for w in simulate(analyses[preset], allocation="least-norm", **CASES[name]).warnings
    }
    assert {
        "saturated",
        "wrench-short",
        "stall",
        "departure-authority",
        "departure-hydrodynamic",
        "open-loop-unstable",
        "run-diverged",
        "target-not-settled",
        "power-beyond-full-throttle",
        "plane-not-held",
    } <= codes


def _random_states(rng: np.random.Generator, k: int, n: int) -> np.ndarray:
    states = rng.normal(size=(k, 13 + n))
    q = rng.normal(size=(k, 4))
    states[:, 3:7] = q / np.linalg.norm(q, axis=1)[:, None]
    states[:, 13:] *= 20.0
    return states


def test_track_gives_the_numpy_helpers_numbers_bit_for_bit() -> None:
    rng = np.random.default_rng(7)
    f_min, f_max = -rng.uniform(1.0, 30.0, 6), rng.uniform(1.0, 30.0, 6)
    f_min[2] = 0.0  # a one-way thruster: the 1e-12 floor of its reverse limit
    for k in (1, 2, 5, 300):
        states = _random_states(rng, k, 6)
        states[0, 3:7] = [0.0, 0.0, 0.0, -1.0]  # q_e's scalar part zero: the sign and the -0.0 path
        target = rng.normal(size=4)
        target /= np.linalg.norm(target)
        if k == 5:
            states[1, 3:7] = target  # no error at all: the θ → 0 limit of the rotation vector
            states[2, 3:7] = -target
        current = rng.normal(size=3)
        seen = track(states, target, current, f_min, f_max, with_rpy=True)
        vec, err = attitude_error(states[:, 3:7], target)
        alpha, speed = angle_of_attack(states[:, 3:7], states[:, 7:13], current)
        thrust = states[:, 13:]
        fraction = np.max(
            np.abs(thrust) / np.maximum(np.where(thrust >= 0.0, f_max, -f_min), 1e-12), initial=0.0
        )
        assert seen.error_vector_rad.tobytes() == vec.tobytes()
        assert seen.error_rad.tobytes() == err.tobytes()
        assert seen.angle_of_attack_rad.tobytes() == alpha.tobytes()
        assert seen.speed_xz_m_s.tobytes() == speed.tobytes()
        assert seen.peak_speed_m_s == float(np.linalg.norm(relative_velocity(states, current), axis=1).max())
        assert seen.max_thrust_fraction == float(fraction)
        assert seen.rpy_rad.tobytes() == continuous_rpy(np.ascontiguousarray(states[:, 3:7])).tobytes()
        assert track(states, target, current, f_min, f_max, with_rpy=False).rpy_rad.shape == (0, 3)


def test_command_flags_give_numpys_comparisons() -> None:
    rng = np.random.default_rng(8)
    lo, hi = -rng.uniform(1.0, 10.0, 5), rng.uniform(1.0, 10.0, 5)
    f = rng.uniform(-12.0, 12.0, (400, 5))
    f[rng.random((400, 5)) < 0.2] = 0.0
    f = np.clip(f, lo, hi)  # many at a limit exactly
    f[3, 1] = hi[1] * (1 + 5e-10)  # within the tolerance, not at the limit
    f[4, 2] = np.nan
    tau = rng.normal(size=(400, 6)) * rng.choice([0.1, 10.0], (400, 6))
    residual = rng.normal(size=(400, 6)) * rng.choice([1e-9, 1e-5, 1.0], (400, 6))
    residual[7, 0] = np.nan
    lo_tol, hi_tol = 1e-9 * (1 - lo), 1e-9 * (1 + hi)
    flags = command_flags(f, lo, lo_tol, hi, hi_tol, residual, tau)
    at_bound = (np.abs(f - hi) < hi_tol) | (np.abs(f - lo) < lo_tol)
    saturated = at_bound & (np.abs(f) > 0)
    short = np.abs(residual) > 1e-6 * np.maximum(1.0, np.abs(tau))
    assert np.array_equal(flags.saturated, saturated)
    assert np.array_equal(flags.short, short.any(axis=1))
    assert np.array_equal(flags.saturated_by_thruster, saturated.any(axis=0))
    assert np.array_equal(flags.short_by_dof, short.any(axis=0))
    assert flags.saturated_steps == np.count_nonzero(saturated.any(axis=1))
    assert flags.short_steps == np.count_nonzero(short.any(axis=1))
    assert math.isnan(flags.worst_residual)
    residual[7, 0] = 0.0
    assert command_flags(f, lo, lo_tol, hi, hi_tol, residual, tau).worst_residual == float(
        np.abs(residual).max()
    )


@pytest.mark.parametrize("k", [1, 2, 50, 101, 129, 1001])
def test_step_metrics_of_columns_are_step_metrics_of_each(k: int) -> None:
    rng = np.random.default_rng(k)
    t = np.arange(k) * 0.01
    y = np.cumsum(rng.normal(size=(k, 5)), axis=0) * 0.05 + np.linspace(0.0, 1.0, k)[:, None]
    starts, targets = [0.0, 0.0, 0.3, 1.0, 0.0], [1.0, 0.0, 0.3 + 1e-13, -0.5, 1.0]
    y[:, 4] = 1.0  # reached at once, never outside the band
    for i, got in enumerate(step_metrics_of(t, y, starts=starts, targets=targets)):
        want = step_metrics(t, y[:, i], start=starts[i], target=targets[i])
        assert not _differences(want.to_dict(), got.to_dict()), (i, want, got)

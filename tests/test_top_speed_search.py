"""The report's top-speed search (``edge_top_speed``) ends where the 40-step bisection ends, in fewer tests.

The bisection (``bisect_top_speed``) is the reference: on a held interval of speeds it returns the held grid
point k·hi·2⁻⁴⁰ just below the first failing one. ``edge_top_speed`` steps by secants on how much the
wrench is missed, and must return the same float, bit for bit: on edges of known shape (linear, convex,
concave, kinked, flat past the edge), at rest, past 64 m/s, and on every preset's three axes.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.io.presets import load_preset, preset_names
from studio.vehicle import performance as performance_module
from studio.vehicle.analysis import analyze, clear_caches
from studio.vehicle.performance import PowerLayout, bisect_top_speed, edge_top_speed

#: How the miss grows past the edge (d = u − edge ≥ 0 at a failing speed).
SHAPES: dict[str, Callable[[float], float]] = {
    "linear": lambda d: 3.0 * d,
    "convex": lambda d: d + 40.0 * d * d,
    "concave": lambda d: math.sqrt(d),
    "kinked": lambda d: 0.5 * d if d < 0.01 else 20.0 * d - 0.195,
    "flat": lambda d: 1.0,
    "steep": lambda d: 1e6 * d,
}


def _edge(edge: float, shape: Callable[[float], float]) -> Callable[[float], tuple[bool, float]]:
    def test(u: float) -> tuple[bool, float]:
        if u <= edge:
            return True, -1.0
        return False, max(shape(u - edge), 1e-300)

    return test


@settings(max_examples=300, deadline=None)
@given(
    edge=st.one_of(st.floats(0.0, 80.0), st.sampled_from([0.5, 1.0, 2.0, 4.0, 64.0, 3.0, 1e-12])),
    shape=st.sampled_from(sorted(SHAPES)),
)
def test_the_search_ends_on_the_bisections_bits(edge: float, shape: str) -> None:
    test = _edge(edge, SHAPES[shape])
    got, want = edge_top_speed(test), bisect_top_speed(lambda u: test(u)[0])
    assert got == want or (math.isinf(got) and math.isinf(want))


def test_a_vehicle_that_cannot_hold_at_rest_has_no_top_speed_and_one_past_64_m_s_an_endless_one() -> None:
    assert edge_top_speed(lambda u: (False, 1.0)) == 0.0
    assert edge_top_speed(lambda u: (True, -1.0)) == math.inf
    assert edge_top_speed(_edge(70.0, SHAPES["linear"])) == math.inf


def test_on_a_linear_edge_a_handful_of_tests_do_what_the_bisection_does_in_forty_five() -> None:
    calls: list[float] = []
    base = _edge(3.173, SHAPES["linear"])

    def test(u: float) -> tuple[bool, float]:
        calls.append(u)
        return base(u)

    assert edge_top_speed(test) == bisect_top_speed(lambda u: base(u)[0])
    assert len(calls) <= 12


@pytest.mark.parametrize("name", preset_names())
def test_every_presets_top_speeds_are_the_bisections_in_at_most_18_tests_per_axis(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The report's three top speeds are the bisection's on the same hold test (bit for bit), and each
    takes at most 18 tests (steady wrenches) where the bisection takes 43-45."""
    clear_caches()
    a = analyze(load_preset(name))
    lay = PowerLayout.of(a)

    def holds(axis: int, u: float) -> bool:
        nu = np.zeros(6)
        nu[axis] = u
        f_min, f_max = lay.axis_limits(axis, u)
        tau = performance_module.steady_wrench(a, nu)
        return performance_module.makes_wrench(lay.B, f_min, f_max, tau, lay.reference_length_m, lay.qp)

    want = tuple(bisect_top_speed(lambda u, k=k: holds(k, u)) for k in range(3))
    calls: list[int] = []
    steady = performance_module.steady_wrench

    def counted(analysis, nu):
        calls.append(1)
        return steady(analysis, nu)

    monkeypatch.setattr(performance_module, "steady_wrench", counted)
    clear_caches()
    got = []
    for k in range(3):
        before = len(calls)
        got.append(performance_module._top_speed(a, lay, k))
        assert len(calls) - before <= 18, (name, k, len(calls) - before)
    assert tuple(got) == want

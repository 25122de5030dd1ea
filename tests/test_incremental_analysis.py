"""The analysis of a drag reuses what it kept by content, and gives the numbers of the full analysis.

A drag moves one thruster (or a mirrored pair) over the hull, or one component; each layout is analysed
right after the previous one, so the hull casts of the unmoved thrusters, the SVDs and the thrust block of
a layout seen before come from the content-keyed memos. The reference is the same layout analysed with
every memo emptied first (``clear_caches``): the full computation. Every number of the two analyses —
each field of ``Analysis``, walked recursively, and the drawn force/torque hulls — must agree to 1e-12
relative.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from studio.geometry.surface import DirectionMode, HullSurface, slide
from studio.io.presets import load_preset, preset_names
from studio.physics.memo import ContentMemo, array_key
from studio.vehicle import analysis as analysis_module
from studio.vehicle import edits
from studio.vehicle import performance as performance_module
from studio.vehicle.analysis import Analysis, analyze, clear_caches
from studio.vehicle.performance import (
    PowerLayout,
    bisect_top_speed,
    bounded_allocation,
    makes_wrench,
    power_case,
    steady_wrench,
)

REL = 1e-12
MODES: tuple[DirectionMode, ...] = ("free", "normal", "tangent")
DRAGS_PER_PRESET = 6
#: Drags per preset on which the power report is compared too (it takes a tenth of a second or more).
REPORT_DRAGS = 2


def _differences(a: object, b: object, path: str, out: list[str]) -> None:
    """Append to ``out`` every place where ``a`` and ``b`` differ by more than REL relative."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        x, y = np.asarray(a), np.asarray(b)
        if x.shape != y.shape or x.dtype.kind != y.dtype.kind:
            out.append(f"{path}: shape/dtype {x.shape} {x.dtype} vs {y.shape} {y.dtype}")
        elif x.dtype.kind == "f":
            same_nan = np.isnan(x) == np.isnan(y)
            both = ~np.isnan(x) & ~np.isnan(y)
            close = np.abs(x[both] - y[both]) <= REL * np.maximum(np.abs(x[both]), np.abs(y[both]))
            if not same_nan.all() or not close.all():
                out.append(f"{path}: {x!r} vs {y!r}")
        elif not np.array_equal(x, y):
            out.append(f"{path}: {x!r} vs {y!r}")
        return
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) and math.isnan(b):
            return
        if not (a == b or abs(a - b) <= REL * max(abs(a), abs(b))):
            out.append(f"{path}: {a!r} vs {b!r}")
        return
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            out.append(f"{path}: {type(a).__name__} vs {type(b).__name__}")
            return
        for field in dataclasses.fields(a):
            _differences(getattr(a, field.name), getattr(b, field.name), f"{path}.{field.name}", out)
        return
    if isinstance(a, (tuple, list)):
        if not isinstance(b, (tuple, list)) or len(a) != len(b):
            out.append(f"{path}: {a!r} vs {b!r}")
            return
        for k, (x, y) in enumerate(zip(a, b)):
            _differences(x, y, f"{path}[{k}]", out)
        return
    if isinstance(a, dict):
        if not isinstance(b, dict) or a.keys() != b.keys():
            out.append(f"{path}: keys {a.keys()!r} vs {b!r}")
            return
        for key in a:
            _differences(a[key], b[key], f"{path}[{key!r}]", out)
        return
    if a != b:
        out.append(f"{path}: {a!r} vs {b!r}")


def analysis_differences(a: Analysis, b: Analysis) -> list[str]:
    """Every field of two analyses of the same design where their numbers differ (the hull model, shared
    by both, is compared by its key)."""
    out: list[str] = []
    assert a.design == b.design
    for field in dataclasses.fields(Analysis):
        if field.name in ("design", "hull"):
            continue
        _differences(getattr(a, field.name), getattr(b, field.name), field.name, out)
    return out


def _drags(design, rng: np.random.Generator):
    """Yield designs along random drags: a thruster slid over the hull (mirrored when it has a twin, half
    of the time) or, when the design has components, a component moved."""
    surface = HullSurface(analyze(design).hull.mesh)
    for _ in range(DRAGS_PER_PRESET):
        components = design.mass.components
        if components and rng.random() < 0.25:
            k = int(rng.integers(len(components)))
            c = components[k]
            moved = dataclasses.replace(
                c, position_m=tuple(float(x) for x in c.position_m + rng.normal(0, 0.01, 3))
            )
            spec = dataclasses.replace(design.mass, components=(*components[:k], moved, *components[k + 1 :]))
            design = dataclasses.replace(design, mass=spec)
            yield design
            continue
        t = design.thrusters[int(rng.integers(len(design.thrusters)))]
        target = np.asarray(t.position_m) + rng.normal(0.0, 0.03, 3)
        mode = MODES[int(rng.integers(len(MODES)))]
        position, direction = slide(surface, np.array(t.position_m), np.array(t.direction), target, mode=mode)
        design, _ = edits.move_thruster(design, t.name, position, direction, mirror=bool(rng.random() < 0.5))
        yield design


@pytest.mark.parametrize("name", preset_names())
def test_incremental_analysis_matches_full_on_random_drags(name: str) -> None:
    """Every number of the analysis, and of the power report (``Analysis.performance``: its tables, QP
    matrices and held cases are kept by content too) on the first REPORT_DRAGS drags, agrees with the
    same layout computed with every memo emptied."""
    rng = np.random.default_rng(sum(map(ord, name)))
    design = load_preset(name)
    clear_caches()
    _ = analyze(design).performance  # the drag starts from an analysed layout, as in the studio
    checked = 0
    for k, moved in enumerate(_drags(design, rng)):
        incremental = analyze(moved)  # memos warm from the previous layouts of the drag
        drawn = incremental.force_torque_hulls()
        again = analyze(moved)  # the release: the same layout, everything from the memos
        drawn_again = again.force_torque_hulls()
        assert drawn_again is drawn
        report = k < REPORT_DRAGS
        if report:
            _ = incremental.performance, again.performance
        clear_caches()
        full = analyze(moved)
        assert analysis_differences(incremental, full) == []
        assert analysis_differences(again, full) == []
        hull_differences: list[str] = []
        _differences(drawn, full.force_torque_hulls(), "force_torque_hulls()", hull_differences)
        assert hull_differences == []
        if report:
            power_differences: list[str] = []
            _differences(incremental.performance, full.performance, "performance", power_differences)
            _differences(again.performance, full.performance, "performance", power_differences)
            assert power_differences == []
        checked += 1
    assert checked == DRAGS_PER_PRESET


def test_a_moved_thruster_rebuilds_only_its_own_power_tables() -> None:
    """The hover case after a thruster moved reuses the other thrusters' power-table branches (kept by
    curve, jet share and inflow), and the tables are those built from nothing."""
    clear_caches()
    design = load_preset()
    lay = PowerLayout.of(analyze(design))
    zero = np.zeros(len(design.thrusters))
    lay.power_tables(zero, zero)
    t = design.thrusters[0]
    nudged = dataclasses.replace(t, position_m=(t.position_m[0] + 1e-3, *t.position_m[1:]))
    moved = PowerLayout.of(analyze(dataclasses.replace(design, thrusters=(nudged, *design.thrusters[1:]))))
    misses = performance_module._BRANCH_MEMO.misses
    warm = moved.power_tables(zero, zero)
    changed = np.flatnonzero((moved.jet_forward != lay.jet_forward) | (moved.jet_reverse != lay.jet_reverse))
    # At most the two branches of each thruster whose jets changed are built (equal thrusters share theirs).
    assert performance_module._BRANCH_MEMO.misses - misses <= 2 * changed.size < 2 * len(design.thrusters)
    clear_caches()
    cold = moved.power_tables(zero, zero)
    for a, b in zip(warm, cold):
        assert np.array_equal(a, b)


def test_a_repeated_hover_is_held_once() -> None:
    """The verdict's hover case and the report's are one computation (kept by content)."""
    clear_caches()
    a = analyze(load_preset())
    first = power_case(a, "hover", "hover", 0.0)
    hits = performance_module._HELD_MEMO.hits
    report = a.performance.hover
    assert performance_module._HELD_MEMO.hits > hits
    assert report.thrust_n is first.thrust_n


def test_a_repeated_layout_reuses_the_thrust_block() -> None:
    """The release after a preview (the same layout) computes no allocation, envelope or N−1 again."""
    clear_caches()
    design = load_preset()
    first = analyze(design)
    hits = analysis_module._THRUST_MEMO.hits
    second = analyze(design)
    assert analysis_module._THRUST_MEMO.hits == hits + 1
    assert second.envelope is first.envelope and second.allocation is first.allocation
    assert analysis_differences(first, second) == []


def test_a_moved_thruster_recomputes_the_thrust_block() -> None:
    """A different B is never answered from the memo, however small the move."""
    clear_caches()
    design = load_preset()
    first = analyze(design)
    t = design.thrusters[0]
    nudged = dataclasses.replace(t, position_m=(t.position_m[0] + 1e-9, *t.position_m[1:]))
    moved = analyze(dataclasses.replace(design, thrusters=(nudged, *design.thrusters[1:])))
    assert moved.envelope is not first.envelope
    assert not np.array_equal(moved.allocation_matrix, first.allocation_matrix)


def test_content_memo_keys_on_every_byte() -> None:
    """Arrays equal in value but not in dtype or shape, or differing in one bit, get their own entries."""
    memo: ContentMemo[int] = ContentMemo(maxsize=8)
    calls: list[int] = []

    def value(k: int):
        def compute() -> int:
            calls.append(k)
            return k

        return compute

    x = np.array([1.0, 2.0, 3.0])
    assert memo.get(array_key(x), value(1)) == 1
    assert memo.get(array_key(x.copy()), value(2)) == 1  # same content, another object
    assert memo.get(array_key(x.reshape(3, 1)), value(3)) == 3
    assert memo.get(array_key(x.astype(np.float32)), value(4)) == 4
    assert memo.get(array_key(np.nextafter(x, 4.0)), value(5)) == 5
    assert calls == [1, 3, 4, 5]
    with pytest.raises(ValueError, match="maxsize"):
        ContentMemo(0)


def test_the_comparison_sees_a_difference() -> None:
    """The field walk is not vacuous: two layouts a micrometre apart differ in B, the envelope and N−1."""
    design = load_preset()
    t = design.thrusters[0]
    nudged = dataclasses.replace(t, position_m=(t.position_m[0] + 1e-6, *t.position_m[1:]))
    a = analyze(design)
    b = analyze(dataclasses.replace(design, thrusters=(nudged, *design.thrusters[1:])))
    b = dataclasses.replace(b, design=a.design)  # compare the numbers, not the designs
    found = analysis_differences(a, b)
    assert any(p.startswith("allocation_matrix") for p in found)
    assert any(p.startswith("envelope.normals") for p in found)
    assert any(p.startswith("n_minus_one") for p in found)


def _reference_top_speed(a: Analysis, lay: PowerLayout, axis: int) -> float:
    """The top-speed bisection with every step decided by the full bounded allocation (the report's
    search before ``makes_wrench`` settled most steps from the first QP solve)."""

    def holds(u: float) -> bool:
        nu = np.zeros(6)
        nu[axis] = u
        f_min, f_max, _, _ = lay.limits_at(nu)
        tau = steady_wrench(a, nu)
        return bounded_allocation(lay.B, f_min, f_max, tau, lay.reference_length_m, _qp=lay.qp)[1]

    return bisect_top_speed(holds)  # the report's search; only the decision at each step is the test's


@pytest.mark.parametrize("name", preset_names())
def test_top_speeds_and_their_edges_are_decided_as_the_full_allocation_decides(name: str) -> None:
    """``makes_wrench`` answers as ``bounded_allocation`` does: the report's three top speeds equal, bit for
    bit, the bisection decided by the full allocation at every step, and at wrenches scaled a little inside
    and outside each top speed's (down to 1e-9 from the edge) both say the same."""
    clear_caches()
    a = analyze(load_preset(name))
    lay = PowerLayout.of(a)
    tops = a.performance.top_speeds_m_s
    assert tops == tuple(_reference_top_speed(a, lay, k) for k in range(3))
    decided = 0
    for axis, top in enumerate(tops):
        if not math.isfinite(top) or top == 0.0:
            continue
        nu = np.zeros(6)
        nu[axis] = top
        f_min, f_max, _, _ = lay.limits_at(nu)
        tau = steady_wrench(a, nu)
        for k in range(1, 10):
            for factor in (1.0 - 10.0**-k, 1.0 + 10.0**-k, 1.0 + 10.0 ** (1 - k)):
                scaled = tau * factor
                full = bounded_allocation(lay.B, f_min, f_max, scaled, lay.reference_length_m, _qp=lay.qp)[1]
                assert makes_wrench(lay.B, f_min, f_max, scaled, lay.reference_length_m, lay.qp) == full
                decided += 1
    # Every finite, non-zero top speed had its 27 edges checked (simple-3-rov has none: it cannot heave).
    assert decided == 27 * sum(1 for top in tops if math.isfinite(top) and top > 0.0)


@pytest.mark.parametrize("name", preset_names())
def test_axis_limits_are_limits_at_bit_for_bit(name: str) -> None:
    """The top-speed searches' thrust limits at a pure translation (``PowerLayout.axis_limits``) are the
    general ``limits_at``'s, bit for bit (signed zeros included), on all three axes at rest, at the
    speeds a search steps through and far beyond full throttle's advance speed (thrust clipped to 0)."""
    clear_caches()
    lay = PowerLayout.of(analyze(load_preset(name)))
    rng = np.random.default_rng(sum(map(ord, name)))
    speeds = [0.0, 1e-12, 0.5, 1.0, 2.0, 64.0, 1e3, *rng.uniform(0.0, 8.0, 40)]
    checked = 0
    for axis in range(3):
        for u in speeds:
            nu = np.zeros(6)
            nu[axis] = u
            f_min, f_max, _, _ = lay.limits_at(nu)
            got_min, got_max = lay.axis_limits(axis, float(u))
            for want, got in ((f_min, got_min), (f_max, got_max)):
                assert want.tobytes() == got.tobytes(), (axis, u, want, got)
            checked += 1
    assert checked == 3 * len(speeds)


def _all_passes_allocation(
    lay: PowerLayout, f_min: np.ndarray, f_max: np.ndarray, tau: np.ndarray
) -> tuple[np.ndarray, int]:
    """The bounded least-squares thrusts with every one of the six proximal passes run (the report's
    ``bounded_allocation`` before it stopped at a pass that changes nothing), and the last return code."""
    from studio.physics.box_qp import default_max_iterations, new_workspace, solve_box_qp

    btw, H, eps = lay.qp
    n = lay.B.shape[1]
    c0 = -btw @ tau
    lo = np.ascontiguousarray(np.minimum(f_min, 0.0), dtype=float)
    hi = np.ascontiguousarray(np.maximum(f_max, 0.0), dtype=float)
    f = np.zeros(n)
    state, fwork, iwork = new_workspace(n)
    it = solve_box_qp(H, c0, lo, hi, f, state, fwork, iwork, default_max_iterations(n), False)
    for _ in range(6):
        if it < 0:
            break
        it = solve_box_qp(
            H,
            np.ascontiguousarray(c0 - eps * f),
            lo,
            hi,
            f,
            state,
            fwork,
            iwork,
            default_max_iterations(n),
            True,
        )
    return f, it


@pytest.mark.parametrize("name", preset_names())
def test_bounded_allocation_stopping_at_a_fixed_pass_is_all_six_passes(name: str) -> None:
    """``bounded_allocation`` stops its proximal passes at the first that changes nothing byte for byte; its
    thrusts are those of all six passes, byte for byte, for the report's wrenches (hover, each current and
    speed, each with one thruster off, and scaled through the edge of what the layout makes)."""
    clear_caches()
    a = analyze(load_preset(name))
    lay = PowerLayout.of(a)
    n = lay.B.shape[1]
    checked = 0
    speeds = (0.0, *a.design.analysis.currents_m_s, *a.design.analysis.speeds_m_s)
    for u in speeds:
        nu = np.array([u, 0.0, 0.0, 0.0, 0.0, 0.0])
        f_min, f_max, _, _ = lay.limits_at(nu)
        tau = steady_wrench(a, nu)
        bounds = [(f_min, f_max)]
        for j in range(n):
            lo, hi = f_min.copy(), f_max.copy()
            lo[j] = hi[j] = 0.0
            bounds.append((lo, hi))
        for lo, hi in bounds:
            for scale in (1.0, 0.5, 2.0, 10.0):
                want, code = _all_passes_allocation(lay, lo, hi, tau * scale)
                assert code >= 0
                got, _ = bounded_allocation(lay.B, lo, hi, tau * scale, lay.reference_length_m, _qp=lay.qp)
                assert got.tobytes() == want.tobytes(), (u, scale, got, want)
                checked += 1
    assert checked == len(speeds) * (n + 1) * 4


def test_the_default_lift_drag_table_is_kept_by_its_numbers_bytes() -> None:
    """A drag asks each hull's default lift/drag table again with the same numbers: it is the very table
    computed afresh (``_default_lift_drag``), and a zero of the other sign is another key, so its signed
    zeros are its own."""
    from studio.vehicle.hull_model import _default_lift_drag

    clear_caches()
    a = analyze(load_preset("vectored-8-heavy-rov"))  # no table given: its damping model's is used
    assert not a.lift_drag_given
    hull = a.hull
    d_u, d_w = float(-a.quadratic_damping[0]), float(-a.quadratic_damping[2])
    first = hull.default_lift_drag(d_u, d_w)
    assert hull.default_lift_drag(d_u, d_w) is first
    assert first == _default_lift_drag(float(hull.rho_kg_m3), float(hull.reference_area_m2), d_u, d_w)
    assert a.lift_drag == first
    plus, minus = hull.default_lift_drag(0.0, d_w), hull.default_lift_drag(-0.0, d_w)
    assert minus is not plus
    assert [math.copysign(1.0, x) for x in minus.drag_coefficient] == [
        math.copysign(1.0, x)
        for x in _default_lift_drag(
            float(hull.rho_kg_m3), float(hull.reference_area_m2), -0.0, d_w
        ).drag_coefficient
    ]

"""Tests for studio.physics.allocation: B, rank and controllability, N-1 analysis.

Known answers use layouts whose B is written out by hand; properties use hypothesis.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from studio.physics import envelope as envelope_module
from studio.physics.allocation import (
    DOF_NAMES,
    allocation_matrix,
    analyze_allocation,
    moment_scaling,
    n_minus_one,
)
from studio.physics.envelope import wrench_envelope

from .layouts import (
    FOUR_B,
    FOUR_DIRECTIONS,
    FOUR_POSITIONS_M,
    HEAVY_B,
    HEAVY_DIRECTIONS,
    HEAVY_POSITIONS_M,
    L_REF_M,
    SIX_B,
    SIX_DIRECTIONS,
    SIX_POSITIONS_M,
    layouts,
    random_layout,
)

F_MAX_N = 40.0
F_REV_N = 0.78 * F_MAX_N


def bounds(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.full(n, -F_REV_N), np.full(n, F_MAX_N)


# ----------------------------------------------------------------------------------------------------
# allocation_matrix and moment_scaling


@pytest.mark.parametrize(
    ("positions", "directions", "expected"),
    [
        (FOUR_POSITIONS_M, FOUR_DIRECTIONS, FOUR_B),
        (SIX_POSITIONS_M, SIX_DIRECTIONS, SIX_B),
        (HEAVY_POSITIONS_M, HEAVY_DIRECTIONS, HEAVY_B),
    ],
    ids=["four", "six", "heavy"],
)
def test_allocation_matrix_matches_hand_built(positions, directions, expected):
    B = allocation_matrix(positions, directions)
    assert B.shape == (6, positions.shape[0])
    np.testing.assert_allclose(B, expected, atol=1e-15)


def test_allocation_matrix_matches_numpy_cross():
    rng = np.random.default_rng(7)
    r = rng.normal(size=(9, 3))
    d = rng.normal(size=(9, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    B = allocation_matrix(r, d)
    np.testing.assert_allclose(B[:3], d.T)
    np.testing.assert_allclose(B[3:], np.cross(r, d).T, atol=1e-15)


@pytest.mark.parametrize(
    ("positions", "directions", "field"),
    [
        (np.zeros((3, 2)), np.zeros((3, 2)), "positions_m"),
        (np.zeros((3, 3)), np.zeros((2, 3)), "directions"),
        (np.full((1, 3), np.nan), np.array([[1.0, 0, 0]]), "positions_m"),
        (np.zeros((2, 3)), np.array([[1.0, 0, 0], [0.0, 2.0, 0.0]]), "directions[1]"),
    ],
)
def test_allocation_matrix_rejects_bad_input(positions, directions, field):
    with pytest.raises(ValueError, match="^" + re.escape(field) + ":"):
        allocation_matrix(positions, directions)


def test_moment_scaling_divides_moment_rows():
    np.testing.assert_allclose(moment_scaling(0.25), [1, 1, 1, 4, 4, 4])
    with pytest.raises(ValueError, match="reference_length_m"):
        moment_scaling(0.0)
    with pytest.raises(ValueError, match="reference_length_m"):
        moment_scaling(math.nan)


# ----------------------------------------------------------------------------------------------------
# analyze_allocation: known answers


def test_four_thruster_layout_loses_sway_and_roll():
    report = analyze_allocation(FOUR_B, reference_length_m=L_REF_M)
    assert report.rank == 4
    assert report.controllable_dofs == ("surge", "heave", "pitch", "yaw")
    assert report.uncontrollable_dofs == ("sway", "roll")
    assert report.redundancy == 0
    assert report.condition_number == math.inf
    assert report.singular_values.shape == (4,)
    assert np.all(np.diff(report.singular_values) <= 0)
    # No thruster produces any sway force or roll moment, so the lost space is exactly span(e_Y, e_K).
    np.testing.assert_allclose(np.abs(report.lost_directions), np.eye(6)[[1, 3]], atol=1e-12)
    assert report.describe() == ["sway cannot be controlled", "roll cannot be controlled"]


def test_six_thruster_vectored_layout_cannot_pitch():
    report = analyze_allocation(SIX_B, reference_length_m=L_REF_M)
    assert report.rank == 5
    assert report.uncontrollable_dofs == ("pitch",)
    assert report.controllable_dofs == ("surge", "sway", "heave", "roll", "yaw")
    assert report.redundancy == 1
    assert report.condition_number == math.inf
    np.testing.assert_allclose(report.lost_directions, [[0, 0, 0, 0, 1, 0]], atol=1e-12)
    assert report.describe() == ["pitch cannot be controlled"]


def test_heavy_layout_controls_all_six():
    report = analyze_allocation(HEAVY_B, reference_length_m=L_REF_M)
    assert report.rank == 6
    assert report.controllable_dofs == DOF_NAMES
    assert report.uncontrollable_dofs == ()
    assert report.redundancy == 2
    assert report.lost_directions.shape == (0, 6)
    assert report.describe() == []
    # Golden value: the singular values of diag(1,1,1,1/L,1/L,1/L) B computed independently.
    expected = np.linalg.svd(moment_scaling(L_REF_M)[:, None] * HEAVY_B, compute_uv=False)
    np.testing.assert_allclose(report.singular_values, expected, rtol=1e-12)
    assert math.isfinite(report.condition_number)
    assert report.condition_number == pytest.approx(expected[0] / expected[-1], rel=1e-12)
    assert report.reference_length_m == L_REF_M


def test_coupled_loss_is_described_as_a_combination():
    # Both surge thrusters sit 0.1 m below the origin, so any surge force X brings a pitch moment
    # M = 0.1 X: -0.1 X + M is always zero, and neither surge nor pitch can be commanded alone.
    positions = np.array(
        [[0, 0.15, 0.1], [0, -0.15, 0.1], [0, 0, 0], [0, 0.15, 0], [0, -0.15, 0], [0.3, 0, 0]]
    )
    directions = np.array([[1, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1], [0, 1, 0]], float)
    report = analyze_allocation(allocation_matrix(positions, directions), reference_length_m=L_REF_M)
    assert report.rank == 5
    assert report.uncontrollable_dofs == ("surge", "pitch")
    expected = np.array([-0.1, 0, 0, 0, 1, 0]) / math.hypot(0.1, 1.0)
    np.testing.assert_allclose(report.lost_directions, [expected], atol=1e-12)
    (sentence,) = report.describe()
    assert sentence == "surge and pitch are coupled: −0.10·surge + 1.00·pitch cannot be commanded"


def test_describe_names_a_symmetric_coupling():
    # A single thruster along x at z = 1 m couples surge and pitch 1:1 in unscaled units.
    report = analyze_allocation(allocation_matrix([[0, 0, 1.0]], [[1.0, 0, 0]]), reference_length_m=1.0)
    lines = report.describe()
    assert "sway cannot be controlled" in lines
    assert "sway cannot be controlled" in lines
    coupled = [line for line in lines if "coupled" in line]
    assert coupled in (
        ["surge and pitch are coupled: 0.71·surge − 0.71·pitch cannot be commanded"],
        ["surge and pitch are coupled: −0.71·surge + 0.71·pitch cannot be commanded"],
    )


def test_analyze_handles_zero_thrusters_and_rejects_bad_b():
    report = analyze_allocation(np.zeros((6, 0)), reference_length_m=L_REF_M)
    assert report.rank == 0
    assert report.uncontrollable_dofs == DOF_NAMES
    assert len(report.describe()) == 6
    with pytest.raises(ValueError, match=r"^B:"):
        analyze_allocation(np.zeros((5, 3)), reference_length_m=L_REF_M)
    with pytest.raises(ValueError, match=r"^B:"):
        analyze_allocation(np.full((6, 2), np.inf), reference_length_m=L_REF_M)


# ----------------------------------------------------------------------------------------------------
# n_minus_one


def test_heavy_layout_survives_any_single_failure():
    lo, hi = bounds(8)
    env = wrench_envelope(HEAVY_B, lo, hi, reference_length_m=L_REF_M)
    losses = n_minus_one(HEAVY_B, lo, hi, reference_length_m=L_REF_M, envelope=env)
    assert [loss.thruster_index for loss in losses] == list(range(8))
    for i, loss in enumerate(losses):
        keep = np.arange(8) != i
        direct = wrench_envelope(HEAVY_B[:, keep], lo[keep], hi[keep], reference_length_m=L_REF_M)
        assert loss.rank == 6
        assert loss.lost_dofs == ()
        np.testing.assert_allclose(loss.max_wrench, direct.max_wrench, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(
            loss.capacity_ratio, np.abs(direct.max_wrench) / np.abs(env.max_wrench), rtol=1e-9
        )
        assert 0.0 < loss.worst_capacity_ratio < 1.0
        assert loss.worst_capacity_ratio == pytest.approx(np.min(loss.capacity_ratio))
        expected_sigma = np.linalg.svd(moment_scaling(L_REF_M)[:, None] * HEAVY_B[:, keep], compute_uv=False)[
            -1
        ]
        assert loss.sigma_min == pytest.approx(expected_sigma, rel=1e-12)
    # Losing one of four surge-capable thrusters costs exactly a quarter of the surge force.
    np.testing.assert_allclose(losses[0].capacity_ratio[0, 1], 0.5, rtol=1e-9)


def test_six_thruster_layout_losing_a_vertical_loses_heave_and_roll():
    lo, hi = bounds(6)
    losses = n_minus_one(SIX_B, lo, hi, reference_length_m=L_REF_M)
    vertical = losses[4]
    # The remaining vertical's thrust f gives Z = f and K = -0.15 f together: both are lost.
    assert vertical.rank == 4
    assert vertical.lost_dofs == ("heave", "roll")
    np.testing.assert_array_equal(vertical.capacity_ratio[[2, 3]], 0.0)
    # Pitch had no capacity to begin with, so its ratio is undefined rather than 0 or 1.
    assert np.isnan(vertical.capacity_ratio[4]).all()
    assert vertical.worst_capacity_ratio == 0.0
    assert vertical.sigma_min == 0.0
    horizontal = losses[0]
    assert horizontal.rank == 5
    assert horizontal.lost_dofs == ()
    np.testing.assert_allclose(horizontal.capacity_ratio[[2, 3]], 1.0, rtol=1e-12)


def test_four_thruster_layout_every_failure_loses_a_pair():
    lo, hi = bounds(4)
    losses = n_minus_one(FOUR_B, lo, hi, reference_length_m=L_REF_M)
    assert [loss.lost_dofs for loss in losses] == [
        ("surge", "yaw"),
        ("surge", "yaw"),
        ("heave", "pitch"),
        ("heave", "pitch"),
    ]
    assert all(loss.rank == 3 for loss in losses)
    for i, loss in enumerate(losses):
        keep = np.arange(4) != i
        direct = wrench_envelope(FOUR_B[:, keep], lo[keep], hi[keep], reference_length_m=L_REF_M)
        np.testing.assert_allclose(loss.max_wrench, direct.max_wrench, atol=1e-12)


def test_n_minus_one_with_a_disabled_thruster_matches_direct():
    lo, hi = bounds(8)
    lo[5] = hi[5] = 0.0
    losses = n_minus_one(HEAVY_B, lo, hi, reference_length_m=L_REF_M)
    for i, loss in enumerate(losses):
        keep = np.arange(8) != i
        direct = wrench_envelope(HEAVY_B[:, keep], lo[keep], hi[keep], reference_length_m=L_REF_M)
        np.testing.assert_allclose(loss.max_wrench, direct.max_wrench, rtol=1e-9, atol=1e-12)
    # Removing the disabled thruster changes nothing the envelope can do.
    np.testing.assert_allclose(losses[5].capacity_ratio, 1.0)


def test_n_minus_one_rejects_a_mismatched_envelope():
    lo, hi = bounds(8)
    env = wrench_envelope(HEAVY_B, lo, hi, reference_length_m=1.0)
    with pytest.raises(ValueError, match=r"^envelope:"):
        n_minus_one(HEAVY_B, lo, hi, reference_length_m=L_REF_M, envelope=env)
    env6 = wrench_envelope(SIX_B, *bounds(6), reference_length_m=L_REF_M)
    with pytest.raises(ValueError, match=r"^envelope:"):
        n_minus_one(HEAVY_B, lo, hi, reference_length_m=L_REF_M, envelope=env6)


@pytest.mark.parametrize("seed", range(12))
def test_n_minus_one_matches_direct_recomputation_on_random_layouts(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 13))
    B, lo, hi = random_layout(rng, n, seed % 4)
    full = analyze_allocation(B, reference_length_m=L_REF_M)
    for i, loss in enumerate(n_minus_one(B, lo, hi, reference_length_m=L_REF_M)):
        keep = np.arange(n) != i
        direct = wrench_envelope(B[:, keep], lo[keep], hi[keep], reference_length_m=L_REF_M)
        np.testing.assert_allclose(loss.max_wrench, direct.max_wrench, rtol=1e-9, atol=1e-12)
        reduced = analyze_allocation(B[:, keep], reference_length_m=L_REF_M)
        assert loss.rank == reduced.rank
        assert set(loss.lost_dofs) == set(full.controllable_dofs) - set(reduced.controllable_dofs)


# ----------------------------------------------------------------------------------------------------
# Properties


def clear_rank_gap(B: np.ndarray, length_m: float = L_REF_M) -> bool:
    """Whether rank and controllability are unambiguous: no borderline singular value or axis.

    Numerical rank and "e_k lies in the column space" are thresholds; a thruster 1e-6 m off a
    symmetry plane puts the answer within rounding of them, where any threshold may fall either way.
    """
    u, sv, _ = np.linalg.svd(moment_scaling(length_m)[:, None] * B)
    ratio = sv / sv[0]
    if np.any((ratio > 1e-13) & (ratio < 1e-5)):
        return False
    distance = np.linalg.norm(u[:, np.count_nonzero(ratio > 1e-9) :], axis=1)
    return not np.any((distance > 1e-12) & (distance < 1e-4))


@settings(max_examples=80, deadline=None)
@given(layout=layouts(), shift=st.tuples(*[st.floats(-0.4, 0.4, allow_nan=False)] * 3))
def test_rank_is_invariant_to_moving_the_body_origin(layout, shift):
    positions, directions = layout
    B = allocation_matrix(positions, directions)
    B_shifted = allocation_matrix(positions + np.array(shift), directions)
    # The shift maps B by the invertible [[I, 0], [S(c), I]], so rank cannot change; only a
    # borderline numerical rank could, which is excluded.
    assume(clear_rank_gap(B) and clear_rank_gap(B_shifted))
    report = analyze_allocation(B, reference_length_m=L_REF_M)
    shifted = analyze_allocation(B_shifted, reference_length_m=L_REF_M)
    assert shifted.rank == report.rank
    assert shifted.redundancy == report.redundancy
    if report.rank == 6:
        assert shifted.controllable_dofs == report.controllable_dofs == DOF_NAMES


@settings(max_examples=80, deadline=None)
@given(layout=layouts(), length_m=st.floats(0.05, 2.0))
def test_controllable_set_does_not_depend_on_reference_length(layout, length_m):
    B = allocation_matrix(*layout)
    assume(clear_rank_gap(B) and clear_rank_gap(B, length_m))
    a = analyze_allocation(B, reference_length_m=L_REF_M)
    b = analyze_allocation(B, reference_length_m=length_m)
    assert a.rank == b.rank
    assert a.controllable_dofs == b.controllable_dofs
    # The lost space is a property of B alone (unscaled coordinates).
    pa = a.lost_directions.T @ a.lost_directions
    pb = b.lost_directions.T @ b.lost_directions
    np.testing.assert_allclose(pa, pb, atol=1e-8)


@settings(max_examples=80, deadline=None)
@given(layout=layouts())
def test_report_is_self_consistent(layout):
    B = allocation_matrix(*layout)
    assume(clear_rank_gap(B))
    report = analyze_allocation(B, reference_length_m=L_REF_M)
    n = B.shape[1]
    assert report.redundancy == n - report.rank
    assert report.singular_values.shape == (min(6, n),)
    assert set(report.controllable_dofs) | set(report.uncontrollable_dofs) == set(DOF_NAMES)
    # Lost directions: orthonormal, annihilate every column of B.
    lost = report.lost_directions
    assert lost.shape == (6 - report.rank, 6)
    np.testing.assert_allclose(lost @ lost.T, np.eye(6 - report.rank), atol=1e-10)
    np.testing.assert_allclose(lost @ B, 0.0, atol=1e-9)
    # A controllable DoF's unit wrench is exactly reachable: B x = e_k has a solution.
    for k, name in enumerate(DOF_NAMES):
        x = np.linalg.lstsq(B, np.eye(6)[k], rcond=None)[0]
        reachable = np.linalg.norm(B @ x - np.eye(6)[k]) < 1e-7
        assert reachable == (name in report.controllable_dofs)
    # Every uncontrollable DoF is named in the description.
    text = " ".join(report.describe())
    assert all(name in text for name in report.uncontrollable_dofs)


def _array_capacities_without_each(env, drops, axis_in_span, zero_below):
    """The capacities without each thruster as whole-array numpy (the code the compiled kernel of
    ``studio.physics.capacity_kernels`` replaced): the reference it must match bit for bit."""
    normals_t = env.normals.T
    n_facets, n_thrusters = env.support_terms.shape
    if n_facets == 0:
        return np.zeros((n_thrusters, 6, 2))
    reduced_support = env.offsets - env.support_terms.T
    np.putmask(reduced_support, env.generator_mask.T ^ drops[:, None], np.inf)
    lower = reduced_support.min(axis=0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv = 1.0 / np.abs(normals_t)
        lower_ratio = lower * inv
    full = env.max_wrench
    slack = 1e-9 * np.abs(full) + zero_below
    span = env.axis_in_span[:, None]
    tol = envelope_module.NORMAL_COMPONENT_TOL
    best = np.full((n_thrusters, 6, 2), np.inf)
    for side, sign_ok, bound in (
        (0, normals_t < -tol, (slack[:, 0] - full[:, 0])[:, None]),
        (1, normals_t > tol, (slack[:, 1] + full[:, 1])[:, None]),
    ):
        candidates = sign_ok & (lower_ratio <= bound) & span
        for a in range(6):
            cols = np.flatnonzero(candidates[a])
            if cols.size:
                best[:, a, side] = (reduced_support[:, cols] * inv[a, cols]).min(axis=1)
    best[:, :, 0] *= -1.0
    return envelope_module.finish_capacities(best, axis_in_span, zero_below)


@pytest.mark.parametrize("seed", range(12))
def test_compiled_n_minus_one_capacities_are_the_array_code(seed):
    """The compiled N−1 capacities and ratios are the whole-array computation's, bit for bit: random
    layouts, planar ones (rank drops), one-directional thrusters (facets through the origin)."""
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(2, 13))
    B, lo, hi = random_layout(rng, n, seed % 4)
    env = wrench_envelope(B, lo, hi, reference_length_m=L_REF_M)
    losses = n_minus_one(B, lo, hi, reference_length_m=L_REF_M, envelope=env)
    drops = np.array([loss.rank < env.rank for loss in losses])
    still = np.array(
        [[env.axis_in_span[k] and DOF_NAMES[k] not in loss.lost_dofs for k in range(6)] for loss in losses]
    )
    zero_below = envelope_module.capacity_zero_scale(B, lo, hi)
    expected = _array_capacities_without_each(env, drops, still, zero_below)
    got = np.array([loss.max_wrench for loss in losses])
    assert got.tobytes() == expected.tobytes()
    full = np.abs(env.max_wrench)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = np.where(full > 0.0, np.abs(expected) / full, np.nan)
    np.testing.assert_array_equal(np.array([loss.capacity_ratio for loss in losses]), ratios)
    finite = np.isfinite(ratios)
    worst = np.where(finite.any(axis=(1, 2)), np.where(finite, ratios, np.inf).min(axis=(1, 2)), np.nan)
    np.testing.assert_array_equal(np.array([loss.worst_capacity_ratio for loss in losses]), worst)

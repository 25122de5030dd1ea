"""Tests for studio.sim.allocator: the bounded least-squares thrust allocator and its box-QP kernel.

Known answers use layouts worked out by hand; properties use hypothesis with a numpy seed per example;
scipy.optimize.lsq_linear (BVLS) is the oracle for saturated commands.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit
from scipy.optimize import lsq_linear

from studio.errors import DesignError
from studio.sim.allocator import (
    REACH_REL_TOL,
    AllocationWork,
    BoundedAllocator,
    allocate_prepared,
    allocate_wrench,
    default_max_iterations,
    new_allocation_work,
    new_workspace,
    pseudo_inverse_clip,
    solve_box_qp,
)

C45 = math.sqrt(0.5)
L_REF_M = 0.3
FORWARD_N = 10.0
REVERSE_N = 7.8  # reverse ≈ 0.78 of forward, as for the usual hobby-grade thrusters

PROPERTY = settings(max_examples=40, deadline=None)


def layout_b(positions_m: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Return B with column i = [d_i; r_i × d_i], the cross product written out."""
    r, d = positions_m, directions
    return np.vstack(
        [
            d.T,
            r[:, 1] * d[:, 2] - r[:, 2] * d[:, 1],
            r[:, 2] * d[:, 0] - r[:, 0] * d[:, 2],
            r[:, 0] * d[:, 1] - r[:, 1] * d[:, 0],
        ]
    )


def random_layout(rng: np.random.Generator, n: int) -> np.ndarray:
    """Return a random full-rank B for n ≥ 6 thrusters on a 0.6 m hull, moment-scaled condition ≤ 30."""
    scale = np.array([1.0, 1.0, 1.0, 1 / L_REF_M, 1 / L_REF_M, 1 / L_REF_M])
    while True:
        r = rng.uniform([-0.3, -0.15, -0.1], [0.3, 0.15, 0.1], size=(n, 3))
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        B = layout_b(r, d)
        sv = np.linalg.svd(scale[:, None] * B, compute_uv=False)
        if sv[-1] > sv[0] / 30.0:
            return B


def random_bounds(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Return asymmetric bounds: forward 5…20 N, reverse 0.78 of it."""
    f_max = rng.uniform(5.0, 20.0, n)
    return -0.78 * f_max, f_max


def weighted(alloc: BoundedAllocator) -> np.ndarray:
    """Return √w, the row scaling that turns the weighted problem into an ordinary least-squares one."""
    return np.sqrt(alloc.wrench_weights)


def objective(alloc: BoundedAllocator, f: np.ndarray, tau: np.ndarray) -> float:
    """Return ‖W^½(B f − τ)‖², the unregularised allocation objective."""
    return float(np.sum((weighted(alloc) * (alloc.allocation_matrix @ f - tau)) ** 2))


def unreachable_wrench(
    rng: np.random.Generator, B: np.ndarray, f_min: np.ndarray, f_max: np.ndarray
) -> np.ndarray:
    """Return τ = 2k·h(v)·v for a random unit v and k in [1, 2], h the zonotope's support function.

    h(v) = Σ_i max(f_min_i vᵀb_i, f_max_i vᵀb_i) bounds vᵀBf over the box, so vᵀ(τ − Bf) ≥ (2k − 1) h(v)
    and ‖τ − Bf‖² ≥ ‖τ‖²(2k − 1)²/(4k²) ≥ ‖τ‖²/4 for every feasible f: the command is well outside.
    """
    v = rng.normal(size=6)
    v /= np.linalg.norm(v)
    p = v @ B
    support = float(np.sum(np.maximum(f_min * p, f_max * p)))
    return 2.0 * rng.uniform(1.0, 2.0) * support * v


# ----------------------------------------------------------------------------------------------------
# Reachable wrenches.


@PROPERTY
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(6, 12))
def test_reachable_wrench_is_reproduced_within_bounds(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    B = random_layout(rng, n)
    f_min, f_max = random_bounds(rng, n)
    alloc = BoundedAllocator.from_layout(B, f_min, f_max, reference_length_m=L_REF_M)
    tau = B @ rng.uniform(f_min, f_max)

    result = alloc.allocate(tau)

    sw = weighted(alloc)
    assert np.max(np.abs(sw * result.residual_wrench)) <= 1e-9 * np.max(np.abs(sw * tau))
    np.testing.assert_allclose(result.residual_wrench, tau - B @ result.thrust_n, rtol=0, atol=1e-12)
    assert result.reachable
    assert result.unfollowed_dofs == ()
    assert np.all(result.thrust_n >= f_min) and np.all(result.thrust_n <= f_max)


def test_unsaturated_wrench_gets_the_least_norm_thrusts() -> None:
    rng = np.random.default_rng(7)
    B = random_layout(rng, 8)
    f_min, f_max = random_bounds(rng, 8)
    alloc = BoundedAllocator.from_layout(B, f_min, f_max, reference_length_m=L_REF_M)
    # Small enough that the least-norm solution is well inside every bound.
    tau = 0.05 * (B @ rng.uniform(f_min, f_max))
    least_norm = np.linalg.pinv(B) @ tau
    assert np.all(np.abs(least_norm) < 0.5 * REVERSE_N)

    result = alloc.allocate(tau)

    # With nothing saturated, the refined answer is the minimum-norm exact solution: the regulariser
    # chose among the equals and left no bias behind. In B's null space H has only ε of curvature, so
    # the solves carry κ(H)·2.2e-16 ≈ 1e-9 relative noise there (it changes no wrench).
    np.testing.assert_allclose(result.thrust_n, least_norm, rtol=0, atol=1e-8 * np.abs(least_norm).max())
    assert not result.saturated.any()
    np.testing.assert_allclose(pseudo_inverse_clip(B, f_min, f_max, tau), least_norm, atol=1e-12)


def test_zero_command_gives_zero_thrust() -> None:
    rng = np.random.default_rng(3)
    B = random_layout(rng, 8)
    alloc = BoundedAllocator.from_layout(B, *random_bounds(rng, 8), reference_length_m=L_REF_M)
    result = alloc.allocate(np.zeros(6), warm_start=rng.uniform(-5.0, 5.0, 8))
    np.testing.assert_array_equal(result.thrust_n, np.zeros(8))
    assert result.reachable and result.unfollowed_dofs == ()


# ----------------------------------------------------------------------------------------------------
# Unreachable wrenches.


@PROPERTY
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(6, 12))
def test_saturated_answer_matches_lsq_linear(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    B = random_layout(rng, n)
    f_min, f_max = random_bounds(rng, n)
    alloc = BoundedAllocator.from_layout(B, f_min, f_max, reference_length_m=L_REF_M)
    tau = unreachable_wrench(rng, B, f_min, f_max)
    sw = weighted(alloc)

    result = alloc.allocate(tau)
    ref = lsq_linear(sw[:, None] * B, sw * tau, bounds=(f_min, f_max), method="bvls", tol=1e-14)

    j_ours, j_ref = objective(alloc, result.thrust_n, tau), objective(alloc, ref.x, tau)
    assert j_ref >= 0.2 * np.sum(tau**2)  # see unreachable_wrench (W ≥ 1 for L < 1 m)
    assert j_ours == pytest.approx(j_ref, rel=1e-8)
    assert not result.reachable and result.unfollowed_dofs
    np.testing.assert_allclose(result.residual_wrench, tau - B @ result.thrust_n, atol=1e-12)
    assert np.all(result.thrust_n >= f_min) and np.all(result.thrust_n <= f_max)
    if n == 6:
        # B is square and invertible, so the bounded problem is strictly convex: one answer only.
        np.testing.assert_allclose(result.thrust_n, ref.x, rtol=0, atol=1e-7 * f_max.max())


@PROPERTY
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(6, 12))
def test_literal_regularised_problem_matches_lsq_linear(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    B = random_layout(rng, n)
    f_min, f_max = random_bounds(rng, n)
    alloc = BoundedAllocator.from_layout(B, f_min, f_max, reference_length_m=L_REF_M, max_refinements=0)
    tau = B @ (rng.uniform(0.5, 4.0) * rng.uniform(f_min, f_max))
    sw = weighted(alloc)
    # ‖W^½(Bf − τ)‖² + ε‖f‖² is an ordinary bounded least-squares problem with √ε I stacked under W^½B;
    # it is strictly convex for every n, so the thrusts themselves must agree.
    A = np.vstack([sw[:, None] * B, math.sqrt(alloc.epsilon) * np.eye(n)])
    b = np.concatenate([sw * tau, np.zeros(n)])

    result = alloc.allocate(tau)
    ref = lsq_linear(A, b, bounds=(f_min, f_max), method="bvls", tol=1e-14)

    np.testing.assert_allclose(result.thrust_n, ref.x, rtol=0, atol=1e-8 * f_max.max())


# Two surge thrusters at y = ±0.2 m and one sway thruster at x = +0.3 m, all at z = 0:
# columns [1,0,0,0,0,−0.2], [1,0,0,0,0,0.2], [0,1,0,0,0,0.3].
PLANAR_B = np.array(
    [
        [1.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [-0.2, 0.2, 0.3],
    ]
)


def test_pseudo_inverse_clip_is_worse_when_saturated() -> None:
    # τ = 18 N surge + 1 N·m yaw, L = 0.2 m. B⁺τ = [6.5, 11.5, 0]: the second thruster would need 11.5 N
    # of its 10 N. Clipping gives [6.5, 10, 0], i.e. X = 16.5 N, N = 0.7 N·m, and the weighted objective
    # 1.5² + (0.3/0.2)² = 4.5. With f2 held at 10 N, setting the gradient in (f1, f3) to zero gives
    # 4 f1 − 3 f3 = 26 and 6.5 f3 − 3 f1 = −15, so f1 = 124/17 ≈ 7.294 N, f3 = 18/17 ≈ 1.059 N (the sway
    # thruster helps with yaw at the price of a small sway error), objective 36/17 ≈ 2.118; the
    # multiplier of f2 at its upper bound is −2.82 < 0, so this is the optimum.
    f_min, f_max = np.full(3, -REVERSE_N), np.full(3, FORWARD_N)
    tau = np.array([18.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    alloc = BoundedAllocator.from_layout(PLANAR_B, f_min, f_max, reference_length_m=0.2)

    clipped = pseudo_inverse_clip(PLANAR_B, f_min, f_max, tau)
    result = alloc.allocate(tau)

    np.testing.assert_allclose(clipped, [6.5, 10.0, 0.0], atol=1e-12)
    assert objective(alloc, clipped, tau) == pytest.approx(4.5, rel=1e-12)
    np.testing.assert_allclose(result.thrust_n, [124 / 17, 10.0, 18 / 17], atol=1e-9)
    assert objective(alloc, result.thrust_n, tau) == pytest.approx(36 / 17, rel=1e-9)
    np.testing.assert_array_equal(result.saturated, [False, True, False])
    np.testing.assert_allclose(result.residual_wrench, [12 / 17, -18 / 17, 0, 0, 0, 12 / 85], atol=1e-9)
    assert result.unfollowed_dofs == ("surge", "sway", "yaw")


# ----------------------------------------------------------------------------------------------------
# Rank-deficient layouts.

# 4 vectored horizontal thrusters at (±0.2, ±0.1, z) pushing at 45° in the horizontal plane.
HORIZONTAL_POSITIONS_M = np.array([[0.2, 0.1, 0.0], [0.2, -0.1, 0.0], [-0.2, 0.1, 0.0], [-0.2, -0.1, 0.0]])
HORIZONTAL_DIRECTIONS = np.array([[C45, -C45, 0.0], [C45, C45, 0.0], [C45, C45, 0.0], [C45, -C45, 0.0]])


def test_horizontal_only_layout_cannot_follow_heave_roll_pitch() -> None:
    B = layout_b(HORIZONTAL_POSITIONS_M, HORIZONTAL_DIRECTIONS)
    assert np.all(B[2:5] == 0.0)  # no thruster touches Z, K or M
    alloc = BoundedAllocator.from_layout(
        B, np.full(4, -REVERSE_N), np.full(4, FORWARD_N), reference_length_m=L_REF_M
    )
    tau = np.array([5.0, 2.0, 3.0, 1.0, 0.5, 0.8])

    result = alloc.allocate(tau)

    assert result.unfollowed_dofs == ("heave", "roll", "pitch")
    assert not result.reachable
    np.testing.assert_allclose(result.achieved_wrench[[0, 1, 5]], tau[[0, 1, 5]], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(result.residual_wrench[[2, 3, 4]], tau[[2, 3, 4]])
    assert not result.saturated.any()


def test_offset_surge_thrusters_cannot_avoid_pitch() -> None:
    # The same thrusters 0.05 m below the origin: every newton of surge brings 0.05 N·m of pitch
    # (M = r_z d_x), so M ≡ 0.05 X. Minimising (5 − X)² + (0.05 X / L)² over X gives
    # X = 5 / (1 + (0.05/L)²): neither surge nor the zero pitch command can be followed exactly.
    positions = HORIZONTAL_POSITIONS_M + np.array([0.0, 0.0, 0.05])
    B = layout_b(positions, HORIZONTAL_DIRECTIONS)
    alloc = BoundedAllocator.from_layout(
        B, np.full(4, -REVERSE_N), np.full(4, FORWARD_N), reference_length_m=L_REF_M
    )
    tau = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.0])

    result = alloc.allocate(tau)

    surge = 5.0 / (1.0 + (0.05 / L_REF_M) ** 2)
    np.testing.assert_allclose(result.achieved_wrench, [surge, 0, 0, 0, 0.05 * surge, 0], atol=1e-10)
    assert result.unfollowed_dofs == ("surge", "pitch")


# ----------------------------------------------------------------------------------------------------
# Asymmetric limits.

# Two surge thrusters at y = ±0.15 m.
TWIN_B = np.array([[1.0, 1.0], [0, 0], [0, 0], [0, 0], [0, 0], [-0.15, 0.15]])


@pytest.mark.parametrize(
    ("surge_n", "thrust_n", "residual_n"),
    [(-30.0, -REVERSE_N, -30.0 + 2 * REVERSE_N), (30.0, FORWARD_N, 30.0 - 2 * FORWARD_N)],
)
def test_reverse_limit_is_smaller_than_forward(surge_n: float, thrust_n: float, residual_n: float) -> None:
    alloc = BoundedAllocator.from_layout(
        TWIN_B, np.full(2, -REVERSE_N), np.full(2, FORWARD_N), reference_length_m=L_REF_M
    )
    result = alloc.allocate(np.array([surge_n, 0, 0, 0, 0, 0]))
    np.testing.assert_array_equal(result.thrust_n, [thrust_n, thrust_n])
    assert result.residual_wrench[0] == pytest.approx(residual_n, abs=1e-12)
    assert result.saturated.all()
    assert result.unfollowed_dofs == ("surge",)


@PROPERTY
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(6, 12))
def test_thrusts_respect_asymmetric_bounds(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    B = random_layout(rng, n)
    f_min, f_max = random_bounds(rng, n)
    alloc = BoundedAllocator.from_layout(B, f_min, f_max, reference_length_m=L_REF_M)
    tau = rng.normal(size=6) * 200.0  # far outside the envelope: most thrusters saturate

    result = alloc.allocate(tau)

    f = result.thrust_n
    assert np.all(f >= f_min) and np.all(f <= f_max)
    np.testing.assert_array_equal(result.saturated, (f == f_min) | (f == f_max))
    # A thruster pushed backwards stops at its own reverse limit, never at −f_max.
    assert np.all(f[f < 0] >= -0.78 * f_max[f < 0] - 1e-12)
    assert result.saturated.sum() >= 1


# ----------------------------------------------------------------------------------------------------
# The box-QP kernel.


def random_box_qp(
    rng: np.random.Generator, n: int, log10_shift: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return (H, c, lo, hi): H = AᵀA + δI (rank-deficient A for short A), some lo = 0, some lo = hi."""
    A = rng.normal(size=(int(rng.integers(1, 2 * n + 2)), n))
    H = A.T @ A + 10.0**log10_shift * np.eye(n)
    c = rng.normal(size=n) * 10.0 ** rng.uniform(-1.0, 2.0)
    hi = rng.uniform(0.1, 2.0, n)
    lo = -hi * rng.uniform(0.0, 1.0, n)
    lo[rng.random(n) < 0.1] = 0.0
    fixed = rng.random(n) < 0.05
    lo[fixed] = hi[fixed]
    return H, c, lo, hi


def solve(H, c, lo, hi, x0, max_iter=None):
    """Run solve_box_qp from x0 and return (x, state, iterations)."""
    n = c.shape[0]
    x = np.array(x0, dtype=float)
    state, fwork, iwork = new_workspace(n)
    it = solve_box_qp(
        H,
        c,
        lo,
        hi,
        x,
        state,
        fwork,
        iwork,
        default_max_iterations(n) if max_iter is None else max_iter,
        False,
    )
    return x, state, it


def assert_kkt(H, c, lo, hi, x, state) -> None:
    """Assert the KKT conditions of min ½xᵀHx + cᵀx on the box, to a tolerance relative to the scale."""
    g = H @ x + c
    tol = 1e-9 * (np.abs(c).max() + np.abs(H).max() * np.abs(x).sum())
    assert np.all(x >= lo) and np.all(x <= hi)
    free = state == 0
    np.testing.assert_array_equal(free, (x > lo) & (x < hi))
    assert np.all(np.abs(g[free]) <= tol)
    at_lo = (state < 0) & (lo < hi)
    at_hi = (state > 0) & (lo < hi)
    assert np.all(x[at_lo] == lo[at_lo]) and np.all(x[at_hi] == hi[at_hi])
    assert np.all(g[at_lo] >= -tol)
    assert np.all(g[at_hi] <= tol)


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 24), log10_shift=st.floats(-8.0, 0.0))
def test_box_qp_reaches_kkt_from_any_start(seed: int, n: int, log10_shift: float) -> None:
    rng = np.random.default_rng(seed)
    H, c, lo, hi = random_box_qp(rng, n, log10_shift)

    x, state, it = solve(H, c, lo, hi, np.zeros(n))
    assert 1 <= it <= 4 * n + 4
    assert_kkt(H, c, lo, hi, x, state)

    # Any warm start, inside the box or far outside it, ends at the same (unique) minimiser.
    scale = 1e-7 * (1.0 + np.abs(x).max())
    for x0 in (rng.normal(size=n) * 5.0, rng.uniform(lo, hi), np.full(n, np.nan)):
        x2, state2, it2 = solve(H, c, lo, hi, x0)
        assert 1 <= it2 <= 4 * n + 4
        assert_kkt(H, c, lo, hi, x2, state2)
        np.testing.assert_allclose(x2, x, rtol=0, atol=scale)

    # Started at its own answer, the solver confirms it with a single subspace solve.
    x3, _, it3 = solve(H, c, lo, hi, x)
    assert it3 == 1
    np.testing.assert_allclose(x3, x, rtol=0, atol=1e-12 * (1.0 + np.abs(x).max()))


def test_box_qp_handles_the_largest_layouts() -> None:
    rng = np.random.default_rng(64)
    for _ in range(10):
        H, c, lo, hi = random_box_qp(rng, 64, rng.uniform(-8.0, 0.0))
        x, state, it = solve(H, c, lo, hi, rng.normal(size=64))
        assert 1 <= it <= default_max_iterations(64)
        assert_kkt(H, c, lo, hi, x, state)


def test_box_qp_reports_failures() -> None:
    c = np.array([1.0, -2.0])
    lo, hi = np.full(2, -1.0), np.full(2, 1.0)
    # Not positive definite: the first Cholesky pivot is negative.
    assert solve(-np.eye(2), c, lo, hi, np.zeros(2))[2] == -2
    # The unconstrained minimiser of this SPD problem is outside the box; it takes a step towards it and
    # a second solve with a bound fixed, so a bound of one solve is exceeded.
    x, _, it = solve(np.eye(2), c, lo, hi, np.zeros(2), max_iter=1)
    assert it == -1
    x, state, it = solve(np.eye(2), c, lo, hi, np.zeros(2))
    np.testing.assert_array_equal(x, [-1.0, 1.0])
    np.testing.assert_array_equal(state, [-1, 1])


# ----------------------------------------------------------------------------------------------------
# The numba layer, called from numba code the way the simulator calls it.


@njit(cache=True)
def _allocate_sequence(prepared, f_min, f_max, taus, work, thrusts, iterations):
    n = f_min.shape[0]
    f = np.zeros(n)
    for k in range(taus.shape[0]):
        # Warm start from the previous step and reuse the factor, as the simulation loop does.
        iterations[k] = allocate_prepared(prepared, f_min, f_max, taus[k], f, work, True)
        thrusts[k] = f


@njit(cache=True)
def _allocate_once(B, f_min, f_max, weights, regularization, tau, max_iter):
    n = f_min.shape[0]
    work = AllocationWork(
        np.zeros(n, dtype=np.int64), np.zeros(2 * n * n + 10 * n), np.zeros(2 * n + 1, dtype=np.int64)
    )
    f = np.zeros(n)
    it = allocate_wrench(B, f_min, f_max, weights, regularization, tau, f, work, max_iter, 30)
    return f, it


def test_warm_started_numba_loop_matches_fresh_python_calls() -> None:
    rng = np.random.default_rng(11)
    B = random_layout(rng, 8)
    f_min, f_max = random_bounds(rng, 8)
    alloc = BoundedAllocator.from_layout(B, f_min, f_max, reference_length_m=L_REF_M)
    # A slowly varying command that drifts in and out of saturation, so the active set changes.
    t = np.arange(800) * 0.01
    taus = np.ascontiguousarray(
        np.stack([5.0 * np.sin(0.7 * t + p) for p in np.linspace(0.0, 2.5, 6)], axis=1)
        * [1, 1, 1, 0.3, 0.3, 0.3]
    )
    thrusts = np.empty((len(t), 8))
    iterations = np.empty(len(t), dtype=np.int64)

    work = new_allocation_work(8)
    _allocate_sequence(alloc.prepared, alloc.f_min_n, alloc.f_max_n, taus, work, thrusts, iterations)

    saturated_steps = 0
    for k in range(len(t)):
        fresh = alloc.allocate(taus[k])
        np.testing.assert_allclose(thrusts[k], fresh.thrust_n, rtol=0, atol=1e-9 * FORWARD_N)
        saturated_steps += bool(fresh.saturated.any())
    assert 0 < saturated_steps < len(t)
    assert np.all(iterations >= 1)
    # Warm starts pay off: most steps need no more than stage 0 plus two refinement passes.
    assert np.median(iterations) <= 3


def test_allocate_wrench_sets_up_the_same_problem() -> None:
    rng = np.random.default_rng(5)
    B = random_layout(rng, 10)
    f_min, f_max = random_bounds(rng, 10)
    alloc = BoundedAllocator.from_layout(B, f_min, f_max, reference_length_m=L_REF_M)
    tau = B @ (3.0 * rng.uniform(f_min, f_max))
    # The kernels take C-contiguous arrays only (random_layout builds B in Fortran order).
    B = np.ascontiguousarray(B)
    f, it = _allocate_once(
        B, f_min, f_max, alloc.wrench_weights, alloc.regularization, tau, alloc.max_iterations
    )
    assert it >= 1
    np.testing.assert_allclose(f, alloc.allocate(tau).thrust_n, rtol=0, atol=1e-12 * FORWARD_N)


@PROPERTY
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(6, 12))
def test_python_warm_start_changes_nothing_but_speed(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    B = random_layout(rng, n)
    f_min, f_max = random_bounds(rng, n)
    alloc = BoundedAllocator.from_layout(B, f_min, f_max, reference_length_m=L_REF_M)
    tau = B @ (rng.uniform(0.5, 3.0) * rng.uniform(f_min, f_max))
    cold = alloc.allocate(tau)
    warm = alloc.allocate(tau, warm_start=rng.normal(size=n) * 20.0)
    again = alloc.allocate(tau, warm_start=cold.thrust_n)
    np.testing.assert_allclose(warm.thrust_n, cold.thrust_n, rtol=0, atol=1e-9 * f_max.max())
    np.testing.assert_allclose(again.thrust_n, cold.thrust_n, rtol=0, atol=1e-12 * f_max.max())
    assert again.iterations <= cold.iterations


# ----------------------------------------------------------------------------------------------------
# Validation and results.


def test_result_is_read_only() -> None:
    alloc = BoundedAllocator.from_layout(
        TWIN_B, [-REVERSE_N] * 2, [FORWARD_N] * 2, reference_length_m=L_REF_M
    )
    result = alloc.allocate([1.0, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="read-only"):
        result.thrust_n[0] = 0.0
    with pytest.raises(ValueError, match="read-only"):
        alloc.hessian[0, 0] = 0.0
    assert REACH_REL_TOL == 1e-9


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"B": np.zeros((5, 2))}, r"^B: must have shape \(6, N\), got \(5, 2\)"),
        ({"f_min": [1.0, -1.0]}, r"^f_min\[0\]: must be <= 0 N, got 1\.0"),
        ({"f_max": [1.0]}, r"^f_max: must have shape \(2,\) to match B, got \(1,\)"),
        ({"reference_length_m": 0.0}, r"^reference_length_m: must be finite and > 0, got 0\.0"),
        ({"regularization": -1e-6}, r"^regularization: must be finite and > 0"),
        ({"max_refinements": -1}, r"^max_refinements: must be >= 0, got -1"),
    ],
)
def test_from_layout_names_the_bad_argument(kwargs: dict, message: str) -> None:
    args = {
        "B": TWIN_B,
        "f_min": [-REVERSE_N] * 2,
        "f_max": [FORWARD_N] * 2,
        "reference_length_m": L_REF_M,
    } | kwargs
    B, f_min, f_max = args.pop("B"), args.pop("f_min"), args.pop("f_max")
    with pytest.raises(DesignError, match=message):
        BoundedAllocator.from_layout(B, f_min, f_max, **args)


def test_allocate_names_the_bad_argument() -> None:
    alloc = BoundedAllocator.from_layout(
        TWIN_B, [-REVERSE_N] * 2, [FORWARD_N] * 2, reference_length_m=L_REF_M
    )
    with pytest.raises(DesignError, match=r"^tau: must have shape \(6,\), got \(3,\)"):
        alloc.allocate([1.0, 2.0, 3.0])
    with pytest.raises(DesignError, match=r"^warm_start: must be finite"):
        alloc.allocate(np.zeros(6), warm_start=[np.nan, 0.0])

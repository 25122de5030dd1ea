"""The bounded allocator's kernels take the prepared layout and their work as named tuples (issue 24 item 4)
and answer as the positional kernel did, bit for bit.

``allocate_prepared`` took 13 positional arguments (H, BᵀW, ε, bounds, τ, thrusts, active set, scratch,
solver bounds, factor reuse); it now takes a ``PreparedAllocation``, the bounds, τ, the thrusts, an
``AllocationWork`` and the factor flag. Its arithmetic is unchanged, so every call is compared byte for
byte with the positional kernel as main had it (``tests/frozen_closed_loop.allocate_prepared``, which the
frozen closed loop also calls): warm-started sequences that move in and out of saturation with the factor
reused, as the simulator calls it; the one-off ``allocate_wrench``, which builds its layout in its scratch
(``box_qp.read_only`` marks it read-only for the tuple); ``BoundedAllocator.allocate``; and the batch
preview's allocation of every layout.
"""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from studio.io.presets import load_preset, preset_names
from studio.physics.box_qp import default_max_iterations, fwork_size, new_workspace
from studio.sim.allocator import (
    DEFAULT_MAX_REFINEMENTS,
    BoundedAllocator,
    allocate_prepared,
    allocate_wrench,
    new_allocation_work,
    prepare_allocation,
)
from studio.sim.batch import preview_batch
from studio.sim.model import SimModel
from studio.vehicle.analysis import analyze
from tests import frozen_closed_loop as old
from tests.test_allocator import L_REF_M, random_bounds, random_layout


@njit(cache=False)
def _sequence_new(prepared, f_min, f_max, taus, work, thrusts, states, iterations):
    n = f_min.shape[0]
    f = np.zeros(n)
    for k in range(taus.shape[0]):
        iterations[k] = allocate_prepared(prepared, f_min, f_max, taus[k], f, work, k > 0)
        thrusts[k] = f
        states[k] = work.state


@njit(cache=False)
def _sequence_old(H, BtW, eps, f_min, f_max, taus, max_iter, max_refine, thrusts, states, iterations):
    n = f_min.shape[0]
    state, fwork, iwork = np.zeros(n, dtype=np.int64), np.zeros(2 * n * n + 10 * n), np.full(2 * n + 1, -1)
    f = np.zeros(n)
    for k in range(taus.shape[0]):
        iterations[k] = old.allocate_prepared(
            H, BtW, eps, f_min, f_max, taus[k], f, state, fwork, iwork, max_iter, max_refine, k > 0
        )
        thrusts[k] = f
        states[k] = state


def _commands(rng: np.random.Generator, steps: int, size: float) -> np.ndarray:
    """A slowly turning command growing from a tenth of ``size`` to three times it, so that it goes from
    free thrusters into saturation and the active set changes on the way."""
    t = np.arange(steps) * 0.01
    phases = rng.uniform(0.0, 2.0 * np.pi, 6)
    grow = np.linspace(0.1, 3.0, steps)[:, None]
    return np.ascontiguousarray(
        np.stack([size * np.sin(0.7 * t + p) for p in phases], axis=1) * grow * [1, 1, 1, 0.3, 0.3, 0.3]
    )


@pytest.mark.parametrize("seed", range(6))
def test_warm_started_sequences_give_the_positional_kernels_bits(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 6 + seed
    B = random_layout(rng, n)
    f_min, f_max = random_bounds(rng, n)
    alloc = BoundedAllocator.from_layout(B, f_min, f_max, reference_length_m=L_REF_M)
    taus = _commands(rng, 600, 5.0)
    got = (np.empty((600, n)), np.empty((600, n), dtype=np.int64), np.empty(600, dtype=np.int64))
    want = (np.empty((600, n)), np.empty((600, n), dtype=np.int64), np.empty(600, dtype=np.int64))
    work = new_allocation_work(n)
    _sequence_new(alloc.prepared, alloc.f_min_n, alloc.f_max_n, taus, work, *got)
    H, BtW, eps, lo, hi = alloc.kernel_arrays()
    _sequence_old(H, BtW, eps, lo, hi, taus, alloc.max_iterations, alloc.max_refinements, *want)
    for g, w in zip(got, want):
        assert g.tobytes() == w.tobytes()
    # Both saturated and free steps were met, so the comparison crossed changes of the active set.
    assert 0 < int(np.any(want[1] != 0, axis=1).sum()) < 600


@pytest.mark.parametrize("seed", range(4))
def test_the_one_off_kernel_and_the_python_face_give_the_positional_kernels_bits(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    n = 6 + 2 * seed
    B = np.ascontiguousarray(random_layout(rng, n))
    f_min, f_max = random_bounds(rng, n)
    alloc = BoundedAllocator.from_layout(B, f_min, f_max, reference_length_m=L_REF_M)
    for scale in (0.5, 3.0):
        tau = B @ (scale * rng.uniform(f_min, f_max))
        warm = rng.uniform(f_min, f_max)
        # The positional kernel on the allocator's own prepared arrays, cold and warm.
        want = []
        for start in (np.zeros(n), warm):
            f = start.copy()
            state, fwork, iwork = new_workspace(n)
            H, BtW, eps, lo, hi = alloc.kernel_arrays()
            it = old.allocate_prepared(
                H,
                BtW,
                eps,
                lo,
                hi,
                tau,
                f,
                state,
                fwork,
                iwork,
                alloc.max_iterations,
                alloc.max_refinements,
                False,
            )
            want.append((it, f.tobytes(), state.tobytes()))
        for start, w in zip((None, warm), want):
            r = alloc.allocate(tau, warm_start=start)
            assert (r.iterations, r.thrust_n.tobytes()) == w[:2]
        # The one-off kernel builds the same H and BᵀW in its scratch (``prepare_allocation``).
        f = np.zeros(n)
        work = new_allocation_work(n)
        it = allocate_wrench(
            B,
            f_min,
            f_max,
            alloc.wrench_weights,
            alloc.regularization,
            tau,
            f,
            work,
            alloc.max_iterations,
            30,
        )
        assert (it, f.tobytes(), work.state.tobytes()) == want[0]


def test_the_batch_allocates_every_preset_as_the_positional_kernel_did() -> None:
    models = [SimModel.from_analysis(analyze(load_preset(name))) for name in preset_names()]
    wrench = np.array([2.0, 0.5, -0.3, 0.05, 0.1, -0.08])
    result = preview_batch(models, wrench, duration_s=0.05, energy=False)
    for i, model in enumerate(models):
        n = model.n_thrusters
        inv_l2 = 1.0 / (model.reference_length_m * model.reference_length_m)
        weights = np.array([1.0, 1.0, 1.0, inv_l2, inv_l2, inv_l2])
        H, BtW = np.empty((n, n)), np.empty((n, 6))
        b = np.ascontiguousarray(model.arrays.b_si)
        eps = prepare_allocation(b, weights, 1e-6, H, BtW)
        f = np.zeros(n)
        state, fwork, iwork = np.zeros(n, dtype=np.int64), np.zeros(fwork_size(n)), np.full(2 * n + 1, -1)
        it = old.allocate_prepared(
            H,
            BtW,
            eps,
            np.ascontiguousarray(model.arrays.f_min_n),
            np.ascontiguousarray(model.arrays.f_max_n),
            wrench,
            f,
            state,
            fwork,
            iwork,
            default_max_iterations(n),
            DEFAULT_MAX_REFINEMENTS,
            False,
        )
        assert it >= 1
        assert result.thrust_commands[i, :n].tobytes() == f.tobytes(), model

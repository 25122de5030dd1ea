"""Bounded thrust allocation: the wrench a saturating thruster set can actually make.

Given a commanded body wrench τ = [X Y Z K M N] (N, N·m), find thrusts f (N) that solve

    minimise ‖W^½ (B f − τ)‖² + ε ‖f‖²   subject to   f_min ≤ f ≤ f_max,

with B (6, N) the allocation matrix (column i = [d_i; r_i × d_i], Fossen 2021, *Handbook of Marine
Craft Hydrodynamics and Motion Control*, 2nd ed., §11.2.1, Eq. 11.9), W = diag(1, 1, 1, 1/L², 1/L², 1/L²)
so that a moment of F·L weighs as much as a force F (Fossen 2021, §11.2.3), and each thruster bounded by
its own asymmetric limits f_min_i = −max_reverse_i ≤ 0 ≤ f_max_i. This is weighted least-squares
control allocation with actuator bounds (Johansen & Fossen 2013, "Control allocation — a survey",
*Automatica* 49(5), 1087–1103; Härkegård 2002, "Efficient active set algorithms for solving constrained
least squares problems in aircraft control allocation", *Proc. 41st IEEE CDC*, 1295–1300). Unlike the
pseudo-inverse followed by clipping it stays optimal once thrusters saturate, because the unsaturated
thrusters take over what the saturated ones cannot give.

As a QP in standard form, ½ fᵀH f + cᵀf with H = BᵀWB + εI and c = −BᵀWτ. H depends only on the layout,
so it is built once (``prepare_allocation``); per call only c is formed. The box QP is solved by
``studio.physics.box_qp.solve_box_qp``, an exact primal active-set method in the form Lawson & Hanson gave for NNLS and Stark &
Parker for bounded-variable least squares (Lawson & Hanson 1974, *Solving Least Squares Problems*,
ch. 23; Stark & Parker 1995, *Comput. Stat.* 10, 129–141; Nocedal & Wright 2006, *Numerical
Optimization*, 2nd ed., §16.5). It starts from the previous solution, so when τ changes slowly the
active set is already right and one solve with the kept Cholesky factor plus a multiplier check finishes
the call (Härkegård 2002 makes the same point for aircraft allocation).

The regulariser ε = ``regularization`` · trace(BᵀWB)/N keeps H positive definite whenever B's columns
are dependent (N > rank B: more than six thrusters, or a layout that cannot control some DoF) and
picks the least-effort thrusts among those making the same wrench. Taken literally it also biases the
answer: a reachable wrench would be missed by about ε/σ² of itself (σ a scaled singular value of B),
i.e. 1e-6·κ² relative, far more than rounding.
Proximal-point refinement removes the bias without giving up the SPD H: solve again with ε‖f − f_k‖² in
place of ε‖f‖², i.e. c = −BᵀWτ − ε f_k with the same H, warm-started from f_k (Rockafellar 1976,
*SIAM J. Control Optim.* 14, 877–898). Each pass shrinks the bias by ε/(σ² + ε) and moves nothing in
B's null space, so after a few passes the result minimises ‖W^½(Bf − τ)‖² over the box to rounding, and
among the minimisers it is the one the regularised problem selects (the least-norm one when no thruster
saturates). ``max_refinements = 0`` gives the literal regularised problem instead.

Two layers:

* numba kernels (``solve_box_qp``, ``prepare_allocation``, ``allocate_prepared``, ``allocate_wrench``)
  that take arrays, scalars and the named tuples of the prepared layout (``PreparedAllocation``) and the
  work (``AllocationWork``), allocate nothing and can be called from other ``@njit`` code, e.g.
  the simulator's RK4 loop::

      alloc = BoundedAllocator.from_layout(B, f_min, f_max, reference_length_m=0.3)
      prepared, work = alloc.prepared, new_allocation_work(alloc.n_thrusters)
      # inside @njit code, per control step (f holds the previous thrusts as the warm start):
      it = allocate_prepared(prepared, alloc.f_min_n, alloc.f_max_n, tau, f, work, True)

* a Python API (``BoundedAllocator``, ``AllocationResult``) that validates its inputs once and reports
  the residual wrench and the DoFs that could not be followed.

``pseudo_inverse_clip`` is the naive method, kept as a baseline for tests and benchmarks only.

Conventions: body x forward, y starboard, z down; τ = [X Y Z K M N]; DoFs named as in ``DOF_NAMES``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit, types
from numpy.typing import ArrayLike, NDArray

from studio.errors import DesignError
from studio.physics.allocation import DOF_NAMES
from studio.physics.box_qp import (
    BORROWING,
    F1,
    F1_IN,
    F2,
    F2_IN,
    I1,
    default_max_iterations,
    fwork_size,
    iwork_size,
    new_workspace,
    read_only,
    solve_box_qp,
)

__all__ = [
    "DEFAULT_MAX_REFINEMENTS",
    "PREPARED",
    "REACH_REL_TOL",
    "WORK",
    "AllocationResult",
    "AllocationWork",
    "BoundedAllocator",
    "PreparedAllocation",
    "allocate_prepared",
    "allocate_wrench",
    "default_max_iterations",
    "fwork_size",
    "iwork_size",
    "new_allocation_work",
    "new_workspace",
    "prepare_allocation",
    "pseudo_inverse_clip",
    "solve_box_qp",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: A DoF k counts as followed when √w_k·|τ_k − (Bf)_k| ≤ REACH_REL_TOL · s, with s the larger of the
#: weighted command ‖W^½τ‖∞ and the largest weighted sum of thruster contributions Σ_i √w_k |B_ki f_i|.
#: On random layouts with a moment-scaled condition number ≤ 30, refined solutions of reachable commands
#: miss by 1e-15 of s typically and 1e-11 at worst, so 1e-9 separates rounding from "not achieved".
REACH_REL_TOL = 1e-9

#: Default number of proximal refinement passes (each usually one warm-started solve); the loop stops
#: earlier once the unregularised gradient it removes is below rounding (see ``allocate_prepared``).
DEFAULT_MAX_REFINEMENTS = 30

# Refinement stops when ε‖f_k − f_{k−1}‖∞ (the unregularised gradient still left on the free thrusters)
# falls below this times the gradient's scale ‖c‖∞ + max|H|·‖f‖∞. The solve noise in B's null space is
# about κ(H)·2.2e-16·‖f‖ ≈ 2.2e-16·max|H|·‖f‖/ε per pass, so ε times it stays ~500 times below the
# threshold and noise alone never keeps the loop running.
_REFINE_TOL = 1e-13


@njit(types.float64(F2_IN, F1_IN, types.float64, F2, F2), cache=True, **BORROWING)
def prepare_allocation(
    B: np.ndarray, weights: np.ndarray, regularization: float, H_out: np.ndarray, BtW_out: np.ndarray
) -> float:
    """Write H = BᵀWB + εI into ``H_out`` (N, N) and BᵀW into ``BtW_out`` (N, 6); return ε.

    ε = ``regularization`` · trace(BᵀWB)/N, so the regulariser is the same fraction of the mean
    curvature whatever the units and the number of thrusters; a layout with B = 0 uses ε =
    ``regularization`` so that H stays positive definite.

    Parameters
    ----------
    B : (6, N) float
        Allocation matrix.
    weights : (6,) float
        Diagonal of W, e.g. [1, 1, 1, 1/L², 1/L², 1/L²].
    regularization : float
        Relative regularisation (> 0).
    H_out : (N, N) float
        Out.
    BtW_out : (N, 6) float
        Out.
    """
    n = B.shape[1]
    for i in range(n):
        for k in range(6):
            BtW_out[i, k] = B[k, i] * weights[k]
    trace = 0.0
    for i in range(n):
        for j in range(i + 1):
            s = 0.0
            for k in range(6):
                s += BtW_out[i, k] * B[k, j]
            H_out[i, j] = s
            H_out[j, i] = s
        trace += H_out[i, i]
    eps = regularization * trace / n if trace > 0.0 else regularization
    for i in range(n):
        H_out[i, i] += eps
    return eps


class PreparedAllocation(NamedTuple):
    """A layout prepared for ``allocate_prepared`` (``prepare_allocation``; ``BoundedAllocator.prepared``):
    everything of the problem but the bounds, which a simulator moves with each thruster's inflow, and τ."""

    hessian: np.ndarray
    """(N, N) H = BᵀWB + εI, read-only."""
    gradient_map: np.ndarray
    """(N, 6) BᵀW, read-only."""
    epsilon: float
    """ε, the absolute regulariser."""
    max_iterations: int
    """Bound on subspace solves per box-QP solve."""
    max_refinements: int
    """Bound on proximal refinement passes; 0 solves the literal regularised problem."""


class AllocationWork(NamedTuple):
    """The caller-owned memory of ``allocate_prepared`` (``new_allocation_work``): the active set, carried
    from one call to the next with the thrusts it warm-starts from, and the scratch."""

    state: np.ndarray
    """(N,) int64: −1 at f_min, +1 at f_max, 0 strictly between."""
    fwork: np.ndarray
    """(≥ N² + 4N,) float scratch (``fwork_size(N)`` is always enough)."""
    iwork: np.ndarray
    """(≥ 2N + 1,) int64 scratch, which keeps the Cholesky factor's description between calls."""


#: numba's types of the two tuples, declared as the kernels' parameters (one compiled variant each): a
#: named tuple's fields must match exactly, read-only flags included (``box_qp.read_only``).
PREPARED = types.NamedTuple((F2_IN, F2_IN, types.float64, types.int64, types.int64), PreparedAllocation)
WORK = types.NamedTuple((I1, F1, I1), AllocationWork)


def new_allocation_work(n_thrusters: int) -> AllocationWork:
    """Return fresh work for N thrusters (``box_qp.new_workspace``: no active set, no stored factor)."""
    return AllocationWork(*new_workspace(n_thrusters))


@njit(types.int64(PREPARED, F1_IN, F1_IN, F1_IN, F1, WORK, types.boolean), cache=True, **BORROWING)
def allocate_prepared(
    prepared: PreparedAllocation,
    f_min: np.ndarray,
    f_max: np.ndarray,
    tau: np.ndarray,
    f_out: np.ndarray,
    work: AllocationWork,
    reuse_factor: bool,
) -> int:
    """Allocate τ with a prepared layout (``PreparedAllocation``), warm-started from ``f_out``.

    Stage 0 solves the regularised problem (c = −BᵀWτ, centre 0), whose solution is unique, so the
    answer does not depend on the warm start. Up to ``prepared.max_refinements`` proximal passes follow
    (c = −BᵀWτ − ε f_k, same H; Rockafellar 1976) to remove the regulariser's bias; they stop once
    ε‖f_k − f_{k−1}‖∞, the unregularised gradient still left on the free thrusters, is below rounding.

    Parameters
    ----------
    prepared : PreparedAllocation
        H, BᵀW and ε (``prepare_allocation``) and the bounds on solves and passes.
    f_min, f_max : (N,) float
        Thrust bounds in N.
    tau : (6,) float
        Commanded wrench [X Y Z K M N] in N and N·m.
    f_out : (N,) float
        In: warm start (e.g. the previous step's thrusts; zeros for a cold start). Out: thrusts in N.
    work : AllocationWork
        The active set (out: −1 at f_min, +1 at f_max, 0 strictly between) and the scratch.
    reuse_factor : bool
        True promises that H is the one of the previous call with this work (the usual case in a
        simulation loop), which lets a warm call skip the Cholesky factorisation; see ``solve_box_qp``.
        The refinement passes always reuse the factor within a call.

    Returns
    -------
    int
        Total subspace solves over all passes, or the negative code of ``solve_box_qp`` on failure.
    """
    H, BtW, eps = prepared.hessian, prepared.gradient_map, prepared.epsilon
    max_iter = prepared.max_iterations
    state, fwork, iwork = work.state, work.fwork, work.iwork
    n = f_out.shape[0]
    c0 = fwork[:n]
    c = fwork[n : 2 * n]
    f_prev = fwork[2 * n : 3 * n]
    qp_work = fwork[3 * n :]
    cmax = 0.0
    for i in range(n):
        s = 0.0
        for k in range(6):
            s -= BtW[i, k] * tau[k]
        c0[i] = s
        cmax = max(cmax, abs(s))
    total = solve_box_qp(H, c0, f_min, f_max, f_out, state, qp_work, iwork, max_iter, reuse_factor)
    if total < 0 or eps == 0.0:
        return total
    hmax = 0.0
    for i in range(n):
        for j in range(n):
            hmax = max(hmax, abs(H[i, j]))
    for _ in range(prepared.max_refinements):
        for i in range(n):
            f_prev[i] = f_out[i]
            c[i] = c0[i] - eps * f_out[i]
        it = solve_box_qp(H, c, f_min, f_max, f_out, state, qp_work, iwork, max_iter, True)
        if it < 0:
            return it
        total += it
        dmax = 0.0
        fmax = 0.0
        for i in range(n):
            d = abs(f_out[i] - f_prev[i])
            dmax = max(dmax, d)
            fmax = max(fmax, abs(f_out[i]))
        if eps * dmax <= _REFINE_TOL * (cmax + hmax * fmax):
            break
    return total


@njit(
    types.int64(F2_IN, F1_IN, F1_IN, F1_IN, types.float64, F1_IN, F1, WORK, types.int64, types.int64),
    cache=True,
    **BORROWING,
)
def allocate_wrench(
    B: np.ndarray,
    f_min: np.ndarray,
    f_max: np.ndarray,
    weights: np.ndarray,
    regularization: float,
    tau: np.ndarray,
    f_out: np.ndarray,
    work: AllocationWork,
    max_iter: int,
    max_refine: int,
) -> int:
    """Build H and BᵀW in ``work.fwork`` and allocate τ; for one-off calls (a fixed layout should prepare once).

    Parameters as ``prepare_allocation`` and ``allocate_prepared``; ``work.fwork`` must hold
    ``fwork_size(N)`` = 2N² + 10N floats. H is rebuilt on every call, so no factor is reused across calls.

    Returns
    -------
    int
        As ``allocate_prepared``.
    """
    n = B.shape[1]
    fwork = work.fwork
    H = fwork[: n * n].reshape((n, n))
    BtW = fwork[n * n : n * n + 6 * n].reshape((n, 6))
    eps = prepare_allocation(B, weights, regularization, H, BtW)
    # An intrinsic: compiled code calls it with the array alone (its typing context is numba's).
    ro_h, ro_btw = read_only(H), read_only(BtW)  # pyright: ignore[reportCallIssue]
    prepared = PreparedAllocation(ro_h, ro_btw, eps, max_iter, max_refine)
    rest = AllocationWork(work.state, fwork[n * n + 6 * n :], work.iwork)
    return allocate_prepared(prepared, f_min, f_max, tau, f_out, rest, False)


# ----------------------------------------------------------------------------------------------------
# Python API.


@dataclass(frozen=True, eq=False)
class AllocationResult:
    """Thrusts for one commanded wrench and what of the wrench they achieve.

    Attributes
    ----------
    thrust_n : (N,) float
        Thrust of each thruster in N, within [f_min, f_max].
    achieved_wrench : (6,) float
        B f: the wrench the thrusts make, [X Y Z] in N and [K M N] in N·m.
    residual_wrench : (6,) float
        τ − B f: the part of the command that is not achieved.
    saturated : (N,) bool
        True where a thrust is at one of its bounds (f = f_min or f = f_max). A thruster whose bound is
        0 counts as saturated when it is off.
    reachable : bool
        True when every DoF is followed (``unfollowed_dofs`` is empty): the residual is zero to
        ``REACH_REL_TOL`` relative.
    unfollowed_dofs : tuple of str
        DoFs k with √w_k·|residual_k| > ``REACH_REL_TOL`` · s, where s is the larger of the weighted
        command ‖W^½τ‖∞ and max_k Σ_i √w_k |B_ki f_i|; names from ``DOF_NAMES``. A DoF with a zero
        command is listed too if the thrusts disturb it (e.g. pitch from offset surge thrusters).
    iterations : int
        Subspace solves spent, over all refinement passes.
    """

    thrust_n: FloatArray
    achieved_wrench: FloatArray
    residual_wrench: FloatArray
    saturated: BoolArray
    reachable: bool
    unfollowed_dofs: tuple[str, ...]
    iterations: int


@dataclass(frozen=True, eq=False)
class BoundedAllocator:
    """A thruster layout prepared for bounded least-squares allocation (build with ``from_layout``).

    Attributes
    ----------
    allocation_matrix : (6, N) float
        B, column i = [d_i; r_i × d_i].
    f_min_n, f_max_n : (N,) float
        Thrust bounds in N, f_min ≤ 0 ≤ f_max (reverse limits are usually smaller than forward ones).
    reference_length_m : float
        L in m; moments are weighted by 1/L² so that N and N·m are comparable.
    regularization : float
        Relative regulariser; the absolute one is ``epsilon``.
    wrench_weights : (6,) float
        Diagonal of W: [1, 1, 1, 1/L², 1/L², 1/L²].
    hessian : (N, N) float
        H = BᵀWB + εI.
    gradient_map : (N, 6) float
        BᵀW, so that c = −BᵀWτ.
    epsilon : float
        ε = regularization · trace(BᵀWB)/N.
    max_refinements : int
        Proximal refinement passes allowed per call (0: the literal regularised problem).
    max_iterations : int
        Subspace solves allowed per box-QP solve.
    """

    allocation_matrix: FloatArray
    f_min_n: FloatArray
    f_max_n: FloatArray
    reference_length_m: float
    regularization: float
    wrench_weights: FloatArray
    hessian: FloatArray
    gradient_map: FloatArray
    epsilon: float
    max_refinements: int
    max_iterations: int

    @classmethod
    def from_layout(
        cls,
        B: ArrayLike,
        f_min: ArrayLike,
        f_max: ArrayLike,
        *,
        reference_length_m: float,
        regularization: float = 1e-6,
        max_refinements: int = DEFAULT_MAX_REFINEMENTS,
    ) -> BoundedAllocator:
        """Validate a layout and precompute everything that does not depend on τ.

        Parameters
        ----------
        B : (6, N) float
            Allocation matrix (``studio.physics.allocation.allocation_matrix``).
        f_min, f_max : (N,) float
            Thrust bounds in N with f_min ≤ 0 ≤ f_max (f_min = −max reverse thrust).
        reference_length_m : float
            Reference length L in m (> 0), e.g. the hull half-length.
        regularization : float
            ε relative to trace(BᵀWB)/N, > 0 and < 1. Each refinement pass shrinks the bias by about
            ε/σ_min² (σ_min the smallest moment-scaled singular value of B), so for a poorly conditioned
            layout (scaled condition number above ~300) the default needs many passes and above ~1000
            may stop at ``max_refinements`` short of rounding; 1e-9 converges in one or two passes there.
        max_refinements : int
            Proximal refinement passes allowed per call, ≥ 0.

        Raises
        ------
        DesignError
            (a ValueError) naming the argument for a wrong shape, non-finite entry or bound of the
            wrong sign.
        """
        Bm = np.array(B, dtype=np.float64, order="C")
        if Bm.ndim != 2 or Bm.shape[0] != 6:
            raise DesignError("B", f"must have shape (6, N), got {Bm.shape}")
        if not np.isfinite(Bm).all():
            raise DesignError("B", "must be finite, got NaN or inf entries")
        n = Bm.shape[1]
        lo = np.array(f_min, dtype=np.float64, order="C")
        hi = np.array(f_max, dtype=np.float64, order="C")
        for name, arr in (("f_min", lo), ("f_max", hi)):
            if arr.shape != (n,):
                raise DesignError(name, f"must have shape ({n},) to match B, got {arr.shape}")
            if not np.isfinite(arr).all():
                raise DesignError(name, "must be finite, got NaN or inf entries")
        # Zero thrust (thruster off) must be feasible; the simulator relies on it for a cold start.
        if (lo > 0.0).any():
            i = int(np.argmax(lo > 0.0))
            raise DesignError(f"f_min[{i}]", f"must be <= 0 N, got {float(lo[i])!r}")
        if (hi < 0.0).any():
            i = int(np.argmax(hi < 0.0))
            raise DesignError(f"f_max[{i}]", f"must be >= 0 N, got {float(hi[i])!r}")
        length_m = _positive_float("reference_length_m", reference_length_m)
        reg = _positive_float("regularization", regularization)
        if not reg < 1.0:
            raise DesignError("regularization", f"must be < 1 (it is relative), got {reg!r}")
        if isinstance(max_refinements, bool) or not isinstance(max_refinements, (int, np.integer)):
            raise DesignError("max_refinements", f"must be an int, got {max_refinements!r}")
        if max_refinements < 0:
            raise DesignError("max_refinements", f"must be >= 0, got {max_refinements!r}")

        inv_l2 = 1.0 / (length_m * length_m)
        weights = np.array([1.0, 1.0, 1.0, inv_l2, inv_l2, inv_l2])
        H = np.empty((n, n))
        BtW = np.empty((n, 6))
        eps = float(prepare_allocation(Bm, weights, reg, H, BtW)) if n else reg
        for arr in (Bm, lo, hi, weights, H, BtW):
            arr.setflags(write=False)
        return cls(
            allocation_matrix=Bm,
            f_min_n=lo,
            f_max_n=hi,
            reference_length_m=length_m,
            regularization=reg,
            wrench_weights=weights,
            hessian=H,
            gradient_map=BtW,
            epsilon=eps,
            max_refinements=int(max_refinements),
            max_iterations=default_max_iterations(n),
        )

    @property
    def n_thrusters(self) -> int:
        """Number of thrusters N."""
        return self.allocation_matrix.shape[1]

    def kernel_arrays(self) -> tuple[FloatArray, FloatArray, float, FloatArray, FloatArray]:
        """Return (H, BᵀW, ε, f_min, f_max): the prepared problem's arrays and the bounds."""
        return self.hessian, self.gradient_map, self.epsilon, self.f_min_n, self.f_max_n

    @functools.cached_property
    def prepared(self) -> PreparedAllocation:
        """The layout as ``allocate_prepared`` takes it (its arrays this allocator's, read-only)."""
        return PreparedAllocation(
            self.hessian, self.gradient_map, self.epsilon, self.max_iterations, self.max_refinements
        )

    def allocate(self, tau: ArrayLike, *, warm_start: ArrayLike | None = None) -> AllocationResult:
        """Return the bounded least-squares thrusts for the commanded wrench τ.

        Parameters
        ----------
        tau : (6,) float
            Commanded body wrench [X Y Z K M N] in N and N·m.
        warm_start : (N,) float, optional
            Thrusts to start from (e.g. the previous result's ``thrust_n``); zeros if omitted. Only the
            speed depends on it, not the answer.

        Returns
        -------
        AllocationResult

        Raises
        ------
        DesignError
            For a τ or warm start of the wrong shape or with non-finite entries.
        RuntimeError
            If the solver fails, which means a bug: H is positive definite by construction.
        """
        t = np.array(tau, dtype=np.float64, order="C")
        if t.shape != (6,):
            raise DesignError("tau", f"must have shape (6,), got {t.shape}")
        if not np.isfinite(t).all():
            raise DesignError("tau", "must be finite, got NaN or inf entries")
        n = self.n_thrusters
        if warm_start is None:
            f = np.zeros(n)
        else:
            f = np.array(warm_start, dtype=np.float64, order="C")
            if f.shape != (n,):
                raise DesignError("warm_start", f"must have shape ({n},), got {f.shape}")
            if not np.isfinite(f).all():
                raise DesignError("warm_start", "must be finite, got NaN or inf entries")
        work = new_allocation_work(n)
        iterations = int(allocate_prepared(self.prepared, self.f_min_n, self.f_max_n, t, f, work, False))
        if iterations < 0:
            raise RuntimeError(
                f"box QP failed with code {iterations} for tau={t.tolist()}; H is SPD by construction,"
                " so this is a bug"
            )
        return self._result(t, f, iterations)

    def _result(self, tau: FloatArray, f: FloatArray, iterations: int) -> AllocationResult:
        """Assemble the result: achieved and residual wrench, saturation and the unfollowed DoFs."""
        B = self.allocation_matrix
        achieved = B @ f
        residual = tau - achieved
        sqrt_w = np.sqrt(self.wrench_weights)
        # Scale by what the thrusters put in as well as by the command, so that rounding in a sum of
        # large opposing contributions is never read as a missed DoF.
        contributions = np.abs(B * f[None, :]).sum(axis=1) * sqrt_w
        scale = max(float(np.max(np.abs(tau) * sqrt_w)), float(contributions.max(initial=0.0)))
        missed = np.abs(residual) * sqrt_w > REACH_REL_TOL * scale
        unfollowed = tuple(name for name, m in zip(DOF_NAMES, missed.tolist()) if m)
        saturated = (f <= self.f_min_n) | (f >= self.f_max_n)
        for arr in (f, achieved, residual, saturated):
            arr.setflags(write=False)
        return AllocationResult(
            thrust_n=f,
            achieved_wrench=achieved,
            residual_wrench=residual,
            saturated=saturated,
            reachable=not unfollowed,
            unfollowed_dofs=unfollowed,
            iterations=iterations,
        )


def pseudo_inverse_clip(B: FloatArray, f_min: FloatArray, f_max: FloatArray, tau: FloatArray) -> FloatArray:
    """Return clip(B⁺ τ, f_min, f_max): the naive allocation, for comparison in tests and benchmarks only.

    This is exact while no thruster saturates, and wrong once one does: clipping throws away thrust
    without letting the other thrusters make up for it, so the achieved wrench can miss τ by far more
    than the bounds force (and in directions τ did not ask for). The unconstrained least-norm solution
    is Fossen 2021, ch. 11; why saturation needs the constrained problem: Johansen & Fossen 2013, §2.

    Parameters
    ----------
    B : (6, N) float
        Allocation matrix.
    f_min, f_max : (N,) float
        Thrust bounds in N.
    tau : (6,) float
        Commanded wrench.

    Returns
    -------
    (N,) float
        Clipped thrusts in N.
    """
    return np.clip(np.linalg.pinv(np.asarray(B, dtype=float)) @ np.asarray(tau, dtype=float), f_min, f_max)


def _positive_float(name: str, value: object) -> float:
    """Return ``value`` as a finite float > 0, or raise DesignError naming it."""
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise DesignError(name, f"must be a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise DesignError(name, f"must be finite and > 0, got {v!r}")
    return v

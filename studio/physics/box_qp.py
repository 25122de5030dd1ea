"""A bounded least-squares (box-constrained QP) solver as numba kernels: min ½xᵀHx + cᵀx, lo ≤ x ≤ hi.

``solve_box_qp`` is an exact primal active-set method in the form Lawson & Hanson gave for NNLS and
Stark & Parker for bounded-variable least squares (Lawson & Hanson 1974, *Solving Least Squares
Problems*, ch. 23; Stark & Parker 1995, *Comput. Stat.* 10, 129–141; Nocedal & Wright 2006, *Numerical
Optimization*, 2nd ed., §16.5), warm-started from the previous solution and keeping its Cholesky factor.
The thrust allocator (``studio.sim.allocator``) is built on it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit, types
from numba.core.imputils import impl_ret_borrowed
from numba.extending import intrinsic
from numpy.typing import NDArray

__all__ = [
    "BORROWING",
    "F1",
    "F1_IN",
    "F2",
    "F2_IN",
    "F3",
    "F3_IN",
    "I1",
    "default_max_iterations",
    "fwork_size",
    "iwork_size",
    "new_workspace",
    "read_only",
    "solve_box_qp",
    "solve_box_qp_scaled",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

# A fixed variable is released only if its multiplier has the wrong sign by more than this times the
# gradient's scale ‖c‖∞ + max|H|·‖x‖₁. Rounding in H x + c is about n·2.2e-16 of that scale; a margin
# well above it keeps the solver from releasing a bound on noise and then stepping back (cycling).
_MULTIPLIER_TOL = 1e-11

# ----------------------------------------------------------------------------------------------------
# numba kernels. Plain arrays and scalars only, so they compile in nopython mode and can be called from
# other @njit functions; every work array is supplied by the caller so nothing is allocated per call.
#
# Each kernel is compiled eagerly for one signature: inputs as read-only C-contiguous arrays, outputs
# and work as writable C-contiguous ones. numba converts a writable array to a read-only one of the
# same layout implicitly, so callers may pass either (the Python API passes its frozen arrays, the
# simulator its own), while lazy compilation would build one specialisation per combination of
# read-only flags, literal and slice types (five of solve_box_qp alone, ~2 s each on a cold cache).
# Non-contiguous arrays are rejected with numba's "No matching definition" TypeError.

F1 = types.Array(types.float64, 1, "C")
F2 = types.Array(types.float64, 2, "C")
F3 = types.Array(types.float64, 3, "C")
I1 = types.Array(types.int64, 1, "C")
F1_IN = types.Array(types.float64, 1, "C", readonly=True)
F2_IN = types.Array(types.float64, 2, "C", readonly=True)
F3_IN = types.Array(types.float64, 3, "C", readonly=True)
#: The compile options of a kernel that allocates nothing and returns no array: numba's ``_nrt=False``, no
#: reference counts, its arrays borrowed from the caller, who keeps them alive (docs/development.md,
#: "Reference counts": 30-45 % of the per-step kernels' time was numba's atomic counting of each array
#: argument). numba then refuses to compile an allocation in it; ``tests/test_kernel_refcounts.py`` checks
#: that none returns an array. A plain dict, as numba's type stubs do not list the option.
BORROWING: dict[str, Any] = {"_nrt": False}


@intrinsic
def read_only(typingctx, arr):
    """Return ``arr`` typed as read-only, in compiled code: the same array, for a named tuple's field.

    numba converts a writable array argument to a read-only parameter implicitly, but not a named tuple's
    fields: a tuple whose types differ from a kernel's declared ones in a read-only flag does not match it
    (numba 0.68: "No matching definition"). A kernel that builds an input in its own scratch (the batch's
    one-off allocation, ``allocator.allocate_wrench``) marks it read-only with this to pass it in the tuple
    the simulator and the Python API pass their frozen arrays in. The array is borrowed, not copied (a
    reference counted as an argument returned, where counts are kept).
    """
    if not isinstance(arr, types.Array):
        return None
    sig = arr.copy(readonly=True)(arr)

    def codegen(context, builder, signature, args):
        return impl_ret_borrowed(context, builder, signature.return_type, args[0])

    return sig, codegen


def fwork_size(n_thrusters: int) -> int:
    """Return the float work length that every kernel here accepts for N thrusters: 2N² + 10N."""
    return 2 * n_thrusters * n_thrusters + 10 * n_thrusters


def iwork_size(n_thrusters: int) -> int:
    """Return the integer work length that every kernel here accepts for N thrusters: 2N + 1."""
    return 2 * n_thrusters + 1


def default_max_iterations(n_thrusters: int) -> int:
    """Return the iteration bound used by the Python API for one box-QP solve: 10N + 50.

    Each outer iteration frees one bound and the inner loop fixes at most one bound per solve, so a
    cold start typically needs about N to 2N solves and a warm start one; the bound leaves a wide margin
    while still failing fast if something is badly wrong.
    """
    return 10 * n_thrusters + 50


def new_workspace(n_thrusters: int) -> tuple[IntArray, FloatArray, IntArray]:
    """Allocate (state, fwork, iwork) for the kernels: (N,) int64, (2N² + 10N,) float64, (2N + 1,) int64.

    The integer work starts with no stored factor, so even a first call with ``reuse_factor=True`` is safe.
    """
    return (
        np.zeros(n_thrusters, dtype=np.int64),
        np.zeros(fwork_size(n_thrusters), dtype=np.float64),
        np.full(iwork_size(n_thrusters), -1, dtype=np.int64),
    )


@njit(types.boolean(F2, types.int64), cache=True, **BORROWING)
def _cholesky_factor(L: np.ndarray, m: int) -> bool:
    """Factor the leading m×m lower triangle of L in place as L Lᵀ, storing 1/L_jj on the diagonal.

    Only the lower triangle (j ≤ i) of L is read. The reciprocal diagonal turns the divisions of every
    later triangular solve into multiplications, which matters because the factor is reused across
    solves and divisions are the long-latency operations in these short dependent chains. Returns
    False on a non-positive pivot, i.e. when the leading block is not (numerically) positive definite.
    Golub & Van Loan 2013, *Matrix Computations*, 4th ed., Alg. 4.2.1 (gaxpy Cholesky).
    """
    for j in range(m):
        s = L[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        # "not s > 0" also rejects NaN, which a plain "s <= 0" would let through.
        if not s > 0.0:
            return False
        r = 1.0 / math.sqrt(s)
        L[j, j] = r
        for i in range(j + 1, m):
            t = L[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t * r
    return True


@njit(types.none(F2, F1, types.int64), cache=True, **BORROWING)
def _cholesky_solve(L: np.ndarray, z: np.ndarray, m: int) -> None:
    """Overwrite z[:m] with (L Lᵀ)⁻¹ z[:m], L from ``_cholesky_factor`` (Golub & Van Loan 2013, §3.1)."""
    for i in range(m):
        t = z[i]
        for k in range(i):
            t -= L[i, k] * z[k]
        z[i] = t * L[i, i]
    for i in range(m - 1, -1, -1):
        t = z[i]
        for k in range(i + 1, m):
            t -= L[k, i] * z[k]
        z[i] = t * L[i, i]


@njit(
    types.int64(F2_IN, F1_IN, F1_IN, F1_IN, F1, I1, F1, I1, types.int64, types.boolean, types.float64),
    cache=True,
    **BORROWING,
)
def solve_box_qp_scaled(
    H: np.ndarray,
    c: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    x: np.ndarray,
    state: np.ndarray,
    fwork: np.ndarray,
    iwork: np.ndarray,
    max_iter: int,
    reuse_factor: bool,
    hmax: float,
) -> int:
    """``solve_box_qp`` with H's largest magnitude max|H_ij| given (``hmax``, taken over the rows in
    order, as ``solve_box_qp`` takes it): a caller that solves many problems with one H (the proximal
    passes of ``studio.physics.power_allocation``) finds it once instead of once per solve. The same
    number gives the same bits. Parameters and result as ``solve_box_qp``'s (below)."""
    n = x.shape[0]
    L = fwork[: n * n].reshape((n, n))
    z = fwork[n * n : n * n + n]
    idx = iwork[:n]
    factored = iwork[n : 2 * n]
    if not reuse_factor:
        iwork[2 * n] = -1

    cmax = 0.0
    for i in range(n):
        a = abs(c[i])
        cmax = max(cmax, a)

    # Project the warm start; a previous solution already has its saturated entries exactly on a bound,
    # so its active set is recovered from x alone.
    for i in range(n):
        if not x[i] > lo[i]:
            x[i] = lo[i]
            state[i] = -1
        elif not x[i] < hi[i]:
            x[i] = hi[i]
            state[i] = 1
        else:
            state[i] = 0

    it = 0
    # A freed variable whose first step points outwards has a multiplier that was wrong only by rounding;
    # it is skipped at the next multiplier check instead of being freed and fixed again forever.
    skip = -1
    released = -1
    while True:
        while True:
            it += 1
            if it > max_iter:
                return -1
            nf = 0
            for i in range(n):
                if state[i] == 0:
                    idx[nf] = i
                    nf += 1
            if nf == 0:
                break
            same = iwork[2 * n] == nf
            if same:
                for a in range(nf):
                    if factored[a] != idx[a]:
                        same = False
                        break
            if not same:
                for a in range(nf):
                    i = idx[a]
                    for b in range(a + 1):
                        L[a, b] = H[i, idx[b]]
                    factored[a] = i
                if not _cholesky_factor(L, nf):
                    iwork[2 * n] = -1
                    return -2
                iwork[2 * n] = nf
            for a in range(nf):
                i = idx[a]
                s = -c[i]
                for j in range(n):
                    if state[j] != 0:
                        s -= H[i, j] * x[j]
                z[a] = s
            _cholesky_solve(L, z, nf)

            alpha = 1.0
            block = -1
            block_side = 0
            for a in range(nf):
                i = idx[a]
                if z[a] < lo[i]:
                    t = (x[i] - lo[i]) / (x[i] - z[a])
                    if t < alpha:
                        alpha = t
                        block = a
                        block_side = -1
                elif z[a] > hi[i]:
                    t = (hi[i] - x[i]) / (z[a] - x[i])
                    if t < alpha:
                        alpha = t
                        block = a
                        block_side = 1

            if block < 0:
                # The subspace minimiser is inside the box: take it, and fix anything that landed exactly
                # on a bound so that free variables stay strictly inside (the finiteness argument needs it).
                for a in range(nf):
                    i = idx[a]
                    x[i] = z[a]
                    if not x[i] > lo[i]:
                        x[i] = lo[i]
                        state[i] = -1
                    elif not x[i] < hi[i]:
                        x[i] = hi[i]
                        state[i] = 1
                # A freed variable that came straight back to its bound made no progress either.
                if released >= 0:
                    skip = released if state[released] != 0 else -1
                released = -1
                break

            if idx[block] == released and not alpha > 0.0:
                skip = released
            elif alpha > 0.0:
                skip = -1
            released = -1
            for a in range(nf):
                i = idx[a]
                if a == block:
                    if block_side < 0:
                        x[i] = lo[i]
                        state[i] = -1
                    else:
                        x[i] = hi[i]
                        state[i] = 1
                    continue
                x[i] += alpha * (z[a] - x[i])
                if not x[i] > lo[i]:
                    x[i] = lo[i]
                    state[i] = -1
                elif not x[i] < hi[i]:
                    x[i] = hi[i]
                    state[i] = 1

        xsum = 0.0
        for i in range(n):
            xsum += abs(x[i])
        best = _MULTIPLIER_TOL * (cmax + hmax * xsum)
        jbest = -1
        for i in range(n):
            if state[i] == 0 or i == skip or not lo[i] < hi[i]:
                continue
            g = c[i]
            for j in range(n):
                g += H[i, j] * x[j]
            v = -g if state[i] < 0 else g
            if v > best:
                best = v
                jbest = i
        if jbest < 0:
            return it
        state[jbest] = 0
        released = jbest


@njit(
    types.int64(F2_IN, F1_IN, F1_IN, F1_IN, F1, I1, F1, I1, types.int64, types.boolean),
    cache=True,
    **BORROWING,
)
def solve_box_qp(
    H: np.ndarray,
    c: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    x: np.ndarray,
    state: np.ndarray,
    fwork: np.ndarray,
    iwork: np.ndarray,
    max_iter: int,
    reuse_factor: bool,
) -> int:
    """Solve min ½ xᵀHx + cᵀx subject to lo ≤ x ≤ hi exactly, warm-started from x, in place.

    Primal active-set method for simple bounds in the Lawson–Hanson / Stark–Parker form (Lawson &
    Hanson 1974, ch. 23, Alg. NNLS; Stark & Parker 1995; Nocedal & Wright 2006, Alg. 16.3). The
    variables are split into fixed (at a bound) and free. The inner loop solves for the minimiser over
    the free variables with the fixed ones held (a Cholesky solve of H_FF); if that point leaves the
    box it steps towards it as far as the box allows and fixes every variable that reached a bound.
    Free variables are therefore always strictly inside their bounds when the inner loop ends. The
    outer loop then checks the multipliers of the fixed variables (g = Hx + c must be ≥ 0 at a lower
    bound and ≤ 0 at an upper one) and frees the most violated one. With H positive definite the freed
    variable moves strictly inwards ((H_FF⁻¹)_jj > 0), the first step is not zero, the objective falls
    strictly between outer iterations, no active set repeats, and the method ends at the KKT point in
    finitely many steps.

    Parameters
    ----------
    H : (n, n) float
        Symmetric positive definite; only read.
    c : (n,) float
        Linear term.
    lo, hi : (n,) float
        Bounds with lo ≤ hi; lo_i = hi_i fixes variable i.
    x : (n,) float
        In: the warm start (any values; projected onto the box first, NaN goes to lo). Out: the solution.
    state : (n,) int64
        Out: −1 at the lower bound, +1 at the upper bound, 0 free (strictly inside).
    fwork : (≥ n² + n,) float
        Scratch; its first n² entries keep the last Cholesky factor between calls.
    iwork : (≥ 2n + 1,) int64
        Scratch; entries n … 2n record which free set that factor belongs to.
    max_iter : int
        Bound on the number of subspace solves.
    reuse_factor : bool
        True promises that H is unchanged since the previous call with this fwork and iwork, so a
        factor kept there for the same free set is used again without refactoring (with a warm start and
        an unchanged active set, a call then does no factorisation at all). Pass False whenever H, the
        work arrays or their owner changed.

    Returns
    -------
    int
        The number of subspace solves (≥ 1), −1 if ``max_iter`` was exceeded, −2 if a Cholesky pivot
        was not positive (H not positive definite).
    """
    n = x.shape[0]
    hmax = 0.0
    for i in range(n):
        for j in range(n):
            a = abs(H[i, j])
            hmax = max(hmax, a)
    return solve_box_qp_scaled(H, c, lo, hi, x, state, fwork, iwork, max_iter, reuse_factor, hmax)

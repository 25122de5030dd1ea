"""Attainable wrench set of a thruster layout: the zonotope {B f : f_min <= f <= f_max}.

Each thruster contributes the segment [f_min_i, f_max_i] * b_i, so the attainable set is their Minkowski
sum, a zonotope (Ziegler 1995, *Lectures on Polytopes*, §7.3). Its facets have closed-form normals: in an
r-dimensional span each facet normal is orthogonal to r - 1 linearly independent generators, and the
support value in any direction n is h(n) = sum_i max(f_min_i * n.b_i, f_max_i * n.b_i). Enumerating the
generator subsets directly is exact and fast; Qhull in 6-D is neither (it fails below 6 thrusters and
takes seconds at 12), so it is only used for the 3-D force and torque hulls that are drawn
(``studio.physics.zonotope3``). The capacities with each thruster removed are ``studio.physics.redundancy``.

Conventions: wrench tau = [X Y Z K M N] in the body frame (x forward, y starboard, z down), forces in N,
moments in N*m, B is (6, N) with column i = [d_i; r_i x d_i] (see ``studio.physics.allocation``). Rank
decisions are made on the moment-scaled matrix diag(1, 1, 1, 1/L, 1/L, 1/L) B so that N and N*m do not
mix (``reference_length_m`` is L).
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from studio.errors import DesignError
from studio.physics.capacity_kernels import axis_capacities_kernel
from studio.physics.memo import ContentMemo, array_key

__all__ = [
    "ScaledB",
    "WrenchEnvelope",
    "scaled_b",
    "wrench_envelope",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
BoolArray = NDArray[np.bool_]

# A unit wrench axis counts as lying in the column space of B when its distance from that space (the
# sine of the angle between them) is below this. Exactly degenerate layouts give ~1e-16 here; anything
# between this and the rank tolerance is a layout so close to degenerate that either answer is honest.
AXIS_TOL = 1e-6

# Facet normals are unit vectors; a component below this is treated as zero so that a facet through the
# origin (h = 0, common with one-directional thrusters) does not cap an axis it is merely rounding-close
# to being parallel to.
NORMAL_COMPONENT_TOL = 1e-10

# Capacities below this fraction of the largest conceivable wrench (every thruster at its largest bound,
# all columns aligned) are rounding noise around an exact zero, and are reported as 0.
_ZERO_CAPACITY_FRACTION = 1e-12


@dataclass(frozen=True, eq=False)
class WrenchEnvelope:
    """Facet description of the attainable wrench zonotope and its per-axis capacities.

    Attributes
    ----------
    normals : (K, 6) float
        Unit facet normals in unscaled wrench coordinates, both signs (rows K/2.. are the negated first
        half). For a rank-deficient layout these are the facets of the zonotope inside its r-dimensional
        span, expressed as 6-vectors lying in that span.
    offsets : (K,) float
        Support values h(n) = max over attainable tau of n.tau; the zonotope is
        {tau in span(B) : normals @ tau <= offsets}.
    support_terms : (K, N) float
        Per-thruster contributions max(f_min_i n.b_i, f_max_i n.b_i); ``offsets`` is their row sum. Kept
        so that a thruster's removal is a subtraction (see ``studio.physics.allocation.n_minus_one``).
    generator_mask : (K, N) bool
        True where thruster i is one of the r - 1 generators that define normal k. Without thruster i
        the zonotope's facets are the rows where column i is False if the rank stays r, and the rows
        where it is True (restricted to the smaller span) if the rank drops.
    max_wrench : (6, 2) float
        Per axis k the most negative (column 0, <= 0) and most positive (column 1, >= 0) pure wrench
        t * e_k attainable, in N for rows 0-2 and N*m for rows 3-5. Zero along axes outside span(B).
    axis_in_span : (6,) bool
        Whether the pure unit wrench e_k lies in the column space of the (active) thrusters.
    rank : int
        Dimension of the zonotope (numerical rank of the moment-scaled active columns).
    reference_length_m : float
        Length L used to scale the moment rows for rank decisions.
    rel_tol : float
        Rank tolerance relative to the largest scaled singular value.
    """

    normals: FloatArray
    offsets: FloatArray
    support_terms: FloatArray
    generator_mask: BoolArray
    max_wrench: FloatArray
    axis_in_span: BoolArray
    rank: int
    reference_length_m: float
    rel_tol: float

    @property
    def n_thrusters(self) -> int:
        """Return the number of thrusters (columns of B) the envelope was built from."""
        return int(self.support_terms.shape[1])


def wrench_envelope(
    B: ArrayLike,
    f_min: ArrayLike,
    f_max: ArrayLike,
    *,
    rel_tol: float = 1e-9,
    reference_length_m: float | None = None,
) -> WrenchEnvelope:
    """Enumerate the facets of the attainable wrench zonotope and the per-axis capacities.

    The zonotope Z = {B f : f_min <= f <= f_max} has support function
    h(n) = sum_i max(f_min_i n.b_i, f_max_i n.b_i). In its r-dimensional span every facet normal is
    orthogonal to r - 1 independent generators, and equals their generalised cross product (the Hodge
    dual of their wedge product, i.e. the vector of signed (r-1)x(r-1) cofactors) (Ziegler 1995, §7.3).
    The largest t with t e_k in Z is min over facets with n_k > 0 of h(n) / n_k.

    A rank-deficient B (rank r < 6: four thrusters, or a layout that cannot pitch) is handled in its
    r-dimensional column space, from the SVD, with (r-1)-subsets; an axis e_k outside that space has
    capacity 0 in both directions. Thrusters with f_min = f_max = 0 are left out.

    Parameters
    ----------
    B : (6, N) float
        Allocation matrix, column i = [d_i; r_i x d_i].
    f_min : (N,) float
        Lower thrust bounds in N, each <= 0 (the reverse limit, negated).
    f_max : (N,) float
        Upper thrust bounds in N, each >= 0.
    rel_tol : float
        Rank tolerance relative to the largest singular value of the moment-scaled matrix.
    reference_length_m : float or None
        Length L in m that divides the moment rows before rank decisions; None means 1 m. Pass the same
        value as to ``analyze_allocation`` so both agree on the rank.

    Returns
    -------
    WrenchEnvelope
        Facets, support values and ``max_wrench`` (6, 2).

    Raises
    ------
    DesignError
        (a ValueError) naming the argument when shapes, finiteness or signs of the bounds are wrong.
    """
    B = check_allocation_matrix(B)
    lo, hi = check_thrust_bounds(f_min, f_max, B.shape[1])
    length_m = check_reference_length(1.0 if reference_length_m is None else reference_length_m)
    tol = check_rel_tol(rel_tol)
    return envelope_unchecked(B, lo, hi, tol, length_m)


# ----------------------------------------------------------------------------------------------------
# Validation shared with studio.physics.allocation.


def check_allocation_matrix(B: object) -> FloatArray:
    """Return B as a float (6, N) array, or raise DesignError naming ``B``."""
    arr = np.asarray(B, dtype=float)
    if arr.ndim != 2 or arr.shape[0] != 6:
        raise DesignError("B", f"must have shape (6, N), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise DesignError("B", "must be finite, got NaN or inf entries")
    return arr


def check_thrust_bounds(f_min: object, f_max: object, n_thrusters: int) -> tuple[FloatArray, FloatArray]:
    """Return (f_min, f_max) as float (N,) arrays, or raise DesignError naming the bad argument."""
    lo = np.asarray(f_min, dtype=float)
    hi = np.asarray(f_max, dtype=float)
    for name, arr in (("f_min", lo), ("f_max", hi)):
        if arr.shape != (n_thrusters,):
            raise DesignError(name, f"must have shape ({n_thrusters},) to match B, got {arr.shape}")
        if not np.isfinite(arr).all():
            raise DesignError(name, "must be finite, got NaN or inf entries")
    # Zero must be attainable (thrusters can be switched off); the envelope's capacities rely on it.
    if (lo > 0.0).any():
        i = int(np.argmax(lo > 0.0))
        raise DesignError(f"f_min[{i}]", f"must be <= 0 N, got {lo[i]!r}")
    if (hi < 0.0).any():
        i = int(np.argmax(hi < 0.0))
        raise DesignError(f"f_max[{i}]", f"must be >= 0 N, got {hi[i]!r}")
    return lo, hi


def check_reference_length(reference_length_m: object) -> float:
    """Return the reference length as a float, or raise DesignError if it is not finite and > 0."""
    try:
        value = float(reference_length_m)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise DesignError(
            "reference_length_m", f"must be a number in m, got {reference_length_m!r}"
        ) from None
    if not (math.isfinite(value) and value > 0.0):
        raise DesignError("reference_length_m", f"must be finite and > 0 m, got {value!r}")
    return value


def check_rel_tol(rel_tol: object) -> float:
    """Return the relative rank tolerance as a float, or raise DesignError if not in [0, 1)."""
    try:
        value = float(rel_tol)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise DesignError("rel_tol", f"must be a number, got {rel_tol!r}") from None
    if not (0.0 <= value < 1.0):
        raise DesignError("rel_tol", f"must be in [0, 1), got {value!r}")
    return value


def moment_weights(reference_length_m: float) -> FloatArray:
    """Return the (6,) row weights [1, 1, 1, 1/L, 1/L, 1/L] (no validation)."""
    inv = 1.0 / reference_length_m
    return np.array([1.0, 1.0, 1.0, inv, inv, inv])


#: The full SVDs of the moment-scaled B, by content: the allocation report, the envelope and the N−1 check
#: all need the SVD of the same matrix, and a layout analysed again (a drag's release after its last
#: preview, an undo, a new tab) needs it once more.
_SVD_MEMO: ContentMemo[tuple[FloatArray, FloatArray, FloatArray]] = ContentMemo(maxsize=64)


def scaled_svd(Bs: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Return ``np.linalg.svd(Bs, full_matrices=True)`` as read-only arrays, computed once per content.

    The same call on the same bytes gives the same bits, so the result is the one a fresh call returns.
    """

    def compute() -> tuple[FloatArray, FloatArray, FloatArray]:
        U, sv, Vt = np.linalg.svd(Bs, full_matrices=True)
        for arr in (U, sv, Vt):
            arr.setflags(write=False)
        return U, sv, Vt

    return _SVD_MEMO.get(array_key(Bs), compute)


def clear_svd_memo() -> None:
    """Forget the SVDs kept by :func:`scaled_svd`."""
    _SVD_MEMO.clear()


@dataclass(frozen=True, eq=False)
class ScaledB:
    """The moment-scaled B of one layout with its SVD and what follows from it, worked out once per analysis
    and shared by the allocation report, the envelope and the N−1 check (each used to redo it).

    ``weights`` (6,) [1, 1, 1, 1/L, 1/L, 1/L]; ``Bs`` (6, N) = ``weights[:, None] * B`` (every column);
    ``U`` (6, 6), ``sv`` (min(6, N),) and ``Vt`` (N, N) its full SVD (``scaled_svd``, read-only); ``rank`` its
    numerical rank; ``axis_in_span`` (6,) whether e_k lies in its column space.
    """

    weights: FloatArray
    Bs: FloatArray
    U: FloatArray
    sv: FloatArray
    Vt: FloatArray
    rank: int
    axis_in_span: BoolArray


def scaled_b(B: FloatArray, reference_length_m: float, rel_tol: float) -> ScaledB:
    """Return the ``ScaledB`` of an already validated B (N >= 1), the same arrays and bits each user computed
    on its own before: the scaling, the memoised SVD, the rank and the axes in the span."""
    weights = moment_weights(reference_length_m)
    Bs = weights[:, None] * B
    U, sv, Vt = scaled_svd(Bs)
    rank = numerical_rank(sv, rel_tol)
    null = U[:, rank:]
    in_span = np.sqrt(np.einsum("kc,kc->k", null, null)) <= AXIS_TOL
    in_span.setflags(write=False)
    return ScaledB(weights, Bs, U, sv, Vt, rank, in_span)


def numerical_rank(singular_values: FloatArray, rel_tol: float) -> int:
    """Count singular values above rel_tol times the largest; an all-zero matrix has rank 0."""
    if singular_values.size == 0 or not singular_values[0] > 0.0:
        return 0
    return int(np.count_nonzero(singular_values > rel_tol * singular_values[0]))


# ----------------------------------------------------------------------------------------------------
# Facet enumeration.


@dataclass(frozen=True)
class _WedgeLevel:
    """Index tables that extend every k-subset wedge product by one more generator.

    A (k+1)-subset {c_0 < ... < c_k} is its prefix (a k-subset P) plus c_k. Laplace expansion along the
    last column gives the component of the (k+1)-vector on row set T = {t_0 < ... < t_k} as
    sum_q (-1)^(q+k) C[t_q, c_k] * W_P[T without t_q], which is linear in column c_k: W_{P+j} = L_P c_j
    with L_P[T, t] = (-1)^(q+k) W_P[T without t] when t = t_q is in T, else 0. Stacking all L_P turns a
    whole level into one matrix product, and ``take`` picks the (P, j) pairs with j > max(P).
    """

    gather: IntArray  # (dim, n_row_sets) index into the previous row sets (any valid one where sign is 0)
    signs: FloatArray  # (dim, n_row_sets, 1) (-1)^(q+k) or 0
    take: IntArray  # (n_subsets, n_row_sets) flat index into the (M, n_row_sets, n_prev_subsets) product
    n_row_sets: int


@dataclass(frozen=True)
class _SubsetPlan:
    levels: tuple[_WedgeLevel, ...]
    subsets: IntArray  # (K, dim-1) final generator subsets, lexicographic
    members_t: BoolArray  # (n_cols, K) True where column j is in subset k
    members_both_t: BoolArray  # (n_cols, 2K) ``members_t`` twice: the mask of both signs of every facet
    cofactor_signs: FloatArray  # (dim,) (-1)^(j+dim-1), the sign of row j's cofactor in the last column


@functools.lru_cache(maxsize=256)
def _subset_plan(n_cols: int, dim: int) -> _SubsetPlan:
    """Precompute the index tables for all (dim-1)-subsets of n_cols generators in R^dim."""
    size = dim - 1
    levels: list[_WedgeLevel] = []
    prev_subsets: dict[tuple[int, ...], int] = {(): 0}
    prev_rows: dict[tuple[int, ...], int] = {(): 0}
    subsets: list[tuple[int, ...]] = [()]
    for k in range(size):
        # Only prefixes that can still be completed to a size-(dim-1) subset are needed.
        subsets = [c for c in itertools.combinations(range(n_cols), k + 1) if c[-1] <= n_cols - size + k]
        rows = list(itertools.combinations(range(dim), k + 1))
        n_prev = len(prev_subsets)
        gather = np.zeros((dim, len(rows)), dtype=np.intp)
        signs = np.zeros((dim, len(rows), 1))
        for ti, t in enumerate(rows):
            for q, row in enumerate(t):
                gather[row, ti] = prev_rows[t[:q] + t[q + 1 :]]
                signs[row, ti, 0] = (-1.0) ** (q + k)
        parent = np.array([prev_subsets[c[:-1]] for c in subsets], dtype=np.intp)
        last = np.array([c[-1] for c in subsets], dtype=np.intp)
        row_ids = np.arange(len(rows), dtype=np.intp)
        take = (last[:, None] * len(rows) + row_ids[None, :]) * n_prev + parent[:, None]
        for arr in (gather, signs, take):
            arr.setflags(write=False)
        levels.append(_WedgeLevel(gather=gather, signs=signs, take=take, n_row_sets=len(rows)))
        prev_subsets = {c: i for i, c in enumerate(subsets)}
        prev_rows = {t: i for i, t in enumerate(rows)}
    subset_array = np.array(subsets, dtype=np.intp).reshape(len(subsets), size)
    members_t = np.zeros((n_cols, len(subsets)), dtype=bool)
    members_t[subset_array.ravel(), np.repeat(np.arange(len(subsets)), size)] = True
    # Column-major, as the mask the envelope builds when it drops facets (``members_t[:, keep]`` twice): the
    # compiled N−1 kernel then gets the same contiguous, writable copy of either and keeps one signature.
    members_both_t = np.asfortranarray(np.concatenate([members_t, members_t], axis=1))
    cofactor_signs = np.array([(-1.0) ** (j + dim - 1) for j in range(dim)])
    for arr in (subset_array, members_t, members_both_t, cofactor_signs):
        arr.setflags(write=False)
    return _SubsetPlan(
        levels=tuple(levels),
        subsets=subset_array,
        members_t=members_t,
        members_both_t=members_both_t,
        cofactor_signs=cofactor_signs,
    )


def _generalised_cross_products(C: FloatArray, plan: _SubsetPlan) -> FloatArray:
    """Return the (K, dim) vectors orthogonal to each (dim-1)-subset of the columns of C (dim, M).

    Row s is n with n.x = det([C[:, subset_s], x]) for all x, i.e. the signed cofactors; it is zero
    exactly when the subset is linearly dependent. The wedge products are built one generator at a
    time, sharing prefixes, which is far cheaper than C(M, dim-1) * dim separate determinants.
    """
    dim = C.shape[0]
    Ct = C.T
    W = np.ones((1, 1))
    for level, lv in enumerate(plan.levels):
        # Row sets not containing t have sign 0, so whatever they gather contributes an exact 0. On the
        # first level W is the 1 x 1 one, so what it gathers times the signs is the signs themselves (1.0
        # times a sign is that sign, bit for bit, signed zeros included).
        L = lv.signs if level == 0 else W.T[lv.gather] * lv.signs  # (dim, n_row_sets, n_prev)
        W = np.take(Ct @ L.reshape(dim, -1), lv.take)  # (n_subsets, n_row_sets)
    # W is indexed by the (dim-1)-row subsets in combinations order; subset dim-1-j omits row j, and
    # the cofactor of row j in the last column carries sign (-1)^(j+dim-1).
    return W[:, ::-1] * plan.cofactor_signs


def envelope_unchecked(
    B: FloatArray,
    f_min: FloatArray,
    f_max: FloatArray,
    rel_tol: float,
    reference_length_m: float,
    *,
    scaled: ScaledB | None = None,
    zero_below: float | None = None,
) -> WrenchEnvelope:
    """Build the WrenchEnvelope from already validated inputs (see ``wrench_envelope``).

    ``scaled`` (``scaled_b(B, reference_length_m, rel_tol)``) and ``zero_below``
    (``capacity_zero_scale(B, f_min, f_max)``), when the caller has them, are used instead of working them
    out again: the same arrays, so the same bits.
    """
    n_thrusters = B.shape[1]
    # A thruster with f_min = f_max = 0 contributes nothing; leaving it out keeps the rank honest.
    all_active = bool((f_max > f_min).all())
    if scaled is not None and all_active:
        weights, Bs, U, rank = scaled.weights, scaled.Bs, scaled.U, scaled.rank
        active = None
        # A writable copy, as the array computed here is until the end: the compiled capacities kernel is
        # specialised on its arguments' writability, and one signature keeps one compilation.
        axis_in_span = scaled.axis_in_span.copy()
    else:
        weights = moment_weights(reference_length_m)
        active = np.flatnonzero(f_max > f_min)
        Bs = weights[:, None] * B[:, active]
        if active.size:
            U, sv, _ = scaled_svd(Bs)
            rank = numerical_rank(sv, rel_tol)
        else:
            U, rank = np.eye(6), 0
        # Row norms of the left null basis are the distances of each e_k from the column space; the
        # diagonal scaling maps the column space to itself axis by axis, so the zero pattern is scale free.
        axis_in_span = np.sqrt(np.einsum("kc,kc->k", U[:, rank:], U[:, rank:])) <= AXIS_TOL
    n_active = n_thrusters if active is None else int(active.size)

    # Facet data is built "facets last" ((6, K), (N, K)): numpy reduces far faster along the
    # contiguous axis, and the public (K, 6), (K, N) fields are transposed views of these.
    if rank == 0:
        normals_t = np.zeros((6, 0))
        mask_t = np.zeros((n_thrusters, 0), dtype=bool)
    else:
        Ur = U[:, :rank]
        plan = _subset_plan(n_active, rank)
        cross = _generalised_cross_products(Ur.T @ Bs, plan)  # (K, rank) in span coordinates
        norms = np.sqrt(np.einsum("kr,kr->k", cross, cross))
        # Dependent subsets give (rounding-sized) zero vectors; any direction is a valid supporting
        # half-space, so dropping only the unnormalisable ones keeps the description exact.
        keep = norms > 1e-12 * norms.max()
        # The common case keeps every facet: ``cross`` and the plan's masks are then what the selections
        # would copy (``cross`` is C-contiguous, as its selection is, so the product below is the same call).
        kept_all = bool(keep.all())
        # Back to unscaled wrench coordinates: n_s.(S tau) = (S n_s).tau with S = diag(weights).
        n6 = (weights[:, None] * Ur) @ (cross if kept_all else cross[keep]).T  # (6, K)
        if rank < 6:
            # Project onto the unscaled span so the stored normals lie in it; for tau in the span the
            # inequalities are unchanged.
            Q, _ = np.linalg.qr(Ur / weights[:, None])
            n6 = Q @ (Q.T @ n6)
        n6 /= np.sqrt(np.einsum("ck,ck->k", n6, n6))
        normals_t = np.concatenate([n6, -n6], axis=1)
        if kept_all:
            both_t = plan.members_both_t
        else:
            members_t = plan.members_t[:, keep]
            both_t = np.concatenate([members_t, members_t], axis=1)
        if active is None or active.size == n_thrusters:
            mask_t = both_t  # the plan's when every facet is kept: read-only, as the envelope's fields are
        else:
            mask_t = np.zeros((n_thrusters, normals_t.shape[1]), dtype=bool)
            mask_t[active] = both_t

    # In place: at N = 12 these are ~150 kB each, and a third live temporary of that size costs more
    # (fresh pages from the allocator) than the arithmetic.
    projections_t = B.T @ normals_t  # (N, K)
    terms_t = projections_t * f_min[:, None]
    np.multiply(projections_t, f_max[:, None], out=projections_t)
    np.maximum(terms_t, projections_t, out=terms_t)
    offsets = terms_t.sum(axis=0)
    if zero_below is None:
        zero_below = capacity_zero_scale(B, f_min, f_max)
    max_wrench = axis_capacities(normals_t, offsets, axis_in_span, zero_below)
    normals, terms, mask = normals_t.T, terms_t.T, mask_t.T
    for arr in (normals_t, terms_t, mask_t, normals, offsets, terms, mask, max_wrench, axis_in_span):
        arr.setflags(write=False)
    return WrenchEnvelope(
        normals=normals,
        offsets=offsets,
        support_terms=terms,
        generator_mask=mask,
        max_wrench=max_wrench,
        axis_in_span=axis_in_span,
        rank=rank,
        reference_length_m=reference_length_m,
        rel_tol=rel_tol,
    )


def capacity_zero_scale(B: FloatArray, f_min: FloatArray, f_max: FloatArray) -> float:
    """Return the magnitude below which a capacity is rounding noise around zero."""
    largest = float(np.abs(B).max(initial=0.0) * np.maximum(-f_min, f_max).sum())
    return _ZERO_CAPACITY_FRACTION * largest


def axis_capacities(
    normals_t: FloatArray, offsets: FloatArray, axis_in_span: BoolArray, zero_below: float
) -> FloatArray:
    """Return the signed pure-axis capacities from a facet description.

    The largest t with t e_k in {tau : n . tau <= h(n)} is min over n with n_k > 0 of h(n) / n_k, and
    the most negative is -min over n with n_k < 0 of h(n) / |n_k| (the loop is compiled:
    ``studio.physics.capacity_kernels``).

    Parameters
    ----------
    normals_t : (6, K) float
        Unit facet normals as columns, containing both signs of each.
    offsets : (K,) float
        Support values.
    axis_in_span : (6,) bool
        Axes with any capacity at all.
    zero_below : float
        Capacities below this are reported as exactly 0.

    Returns
    -------
    (6, 2) float
        Column 0 the most negative, column 1 the most positive t with t e_k attainable; cleaned as
        :func:`finish_capacities` says.
    """
    return axis_capacities_kernel(
        np.ascontiguousarray(normals_t, dtype=np.float64),
        np.ascontiguousarray(offsets, dtype=np.float64),
        np.ascontiguousarray(axis_in_span, dtype=np.bool_),
        float(zero_below),
        NORMAL_COMPONENT_TOL,
    )


def finish_capacities(caps: FloatArray, axis_in_span: BoolArray, zero_below: float) -> FloatArray:
    """Clean (..., 6, 2) capacities in place: no capacity off the span, signs enforced, noise zeroed
    (the compiled kernels of ``studio.physics.capacity_kernels`` clean each value the same way).

    Support values of facets through the origin can come out as -1e-17, and an axis that no facet
    bounds (impossible for a bounded zonotope, guarded anyway) would come out infinite.
    """
    caps[~np.isfinite(caps) | ~axis_in_span[..., None]] = 0.0
    np.minimum(caps[..., 0], 0.0, out=caps[..., 0])
    np.maximum(caps[..., 1], 0.0, out=caps[..., 1])
    caps[np.abs(caps) <= zero_below] = 0.0
    return caps

"""Thrust allocation geometry: the allocation matrix B, its rank and conditioning, and N-1 analysis.

A thruster i at r_i (m, body frame) pushing along the unit vector d_i with force f_i (N) applies the
wrench f_i [d_i; r_i x d_i], so the vehicle feels tau = B f with B (6, N): Fossen's thrust
configuration matrix for fixed thrusters (Fossen 2021, *Handbook of Marine Craft Hydrodynamics and
Motion Control*, 2nd ed., chapter on control allocation). Whether a degree of freedom can be commanded
on its own, and how well, is a property of B's column space and singular values.

Forces (N) and moments (N*m) are not commensurable, so the singular values of B itself depend on the
unit of length. Rank, condition number and singular values are therefore taken of
diag(1, 1, 1, 1/L, 1/L, 1/L) B, with L a stated reference length (a vehicle half-length, say): a moment of
F*L then weighs as much as a force F (docs: /work/shared/PHYSICS_NOTES.md, "Conditioning").

Conventions: body x forward, y starboard, z down; tau = [X Y Z K M N]; DoFs named as in ``DOF_NAMES``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from studio.errors import DesignError
from studio.findings import Finding
from studio.physics.capacity_kernels import capacity_ratios_kernel
from studio.physics.envelope import (
    AXIS_TOL,
    ScaledB,
    WrenchEnvelope,
    capacity_zero_scale,
    check_allocation_matrix,
    check_reference_length,
    check_rel_tol,
    check_thrust_bounds,
    envelope_unchecked,
    moment_weights,
    scaled_b,
)
from studio.physics.redundancy import capacities_without_each

__all__ = [
    "DOF_NAMES",
    "AllocationReport",
    "ThrusterLoss",
    "allocation_matrix",
    "analyze_allocation",
    "moment_scaling",
    "n_minus_one",
]

FloatArray = NDArray[np.float64]

DOF_NAMES: tuple[str, ...] = ("surge", "sway", "heave", "roll", "pitch", "yaw")

# Directions within this of unit length are accepted as unit vectors; anything further off is more
# likely a unit or sign mistake upstream than rounding.
_UNIT_TOL = 1e-6

# Coefficients of a lost wrench combination smaller than this are not worth printing.
_PRINT_TOL = 5e-3


def allocation_matrix(positions_m: ArrayLike, directions: ArrayLike) -> FloatArray:
    """Build the thrust allocation matrix B with column i = [d_i; r_i x d_i].

    This is the thrust configuration matrix for fixed (non-rotatable) thrusters, tau = T f (Fossen
    2021, chapter on control allocation), with each column the thruster's unit force and its moment
    about the body origin.

    Parameters
    ----------
    positions_m : (N, 3) float
        Thruster positions r_i in m, body frame (x forward, y starboard, z down).
    directions : (N, 3) float
        Unit thrust directions d_i (the direction the thruster pushes the vehicle at f_i > 0).

    Returns
    -------
    (6, N) float
        Rows X, Y, Z in N per N of thrust; rows K, M, N in N*m per N of thrust.

    Raises
    ------
    DesignError
        (a ValueError) naming the argument for a wrong shape, non-finite entry or non-unit direction.
    """
    r = np.asarray(positions_m, dtype=float)
    d = np.asarray(directions, dtype=float)
    if r.ndim != 2 or r.shape[1] != 3:
        raise DesignError("positions_m", f"must have shape (N, 3), got {r.shape}")
    if d.shape != r.shape:
        raise DesignError("directions", f"must have shape {r.shape} to match positions_m, got {d.shape}")
    if not np.isfinite(r).all():
        raise DesignError("positions_m", "must be finite, got NaN or inf entries")
    if not np.isfinite(d).all():
        raise DesignError("directions", "must be finite, got NaN or inf entries")
    lengths = np.sqrt(np.einsum("nc,nc->n", d, d))
    off_unit = np.abs(lengths - 1.0)
    if off_unit.max(initial=0.0) > _UNIT_TOL:
        i = int(np.flatnonzero(off_unit > _UNIT_TOL)[0])
        raise DesignError(f"directions[{i}]", f"must be a unit vector, got length {lengths[i]!r}")
    B = np.empty((6, r.shape[0]))
    B[:3] = d.T
    # The cross product is written out (np.cross costs tens of microseconds on small arrays in numpy 2),
    # its three rows at once: row 3 + k is r[k+1]·d[k+2] − r[k+2]·d[k+1] (indices mod 3), each element the
    # same two products and one difference as row by row. The rows k+1 and k+2 (mod 3) are slices of the
    # coordinates written twice over.
    r2 = np.concatenate((r.T, r.T))
    d2 = np.concatenate((d.T, d.T))
    np.subtract(r2[1:4] * d2[2:5], r2[2:5] * d2[1:4], out=B[3:])
    return B


def moment_scaling(reference_length_m: float) -> FloatArray:
    """Return the row weights [1, 1, 1, 1/L, 1/L, 1/L] that make B's rows commensurable.

    Multiplying B's moment rows by 1/L expresses moments as equivalent forces at lever arm L, so that
    singular values, rank tolerances and condition numbers do not depend on the unit of length. The
    column space, and so which DoFs are controllable, is unchanged by this (diagonal) scaling.

    Parameters
    ----------
    reference_length_m : float
        Reference length L in m, finite and > 0 (e.g. half the hull length).

    Returns
    -------
    (6,) float
        Diagonal of the scaling matrix S; the scaled matrix is ``S[:, None] * B``.
    """
    return moment_weights(check_reference_length(reference_length_m))


@dataclass(frozen=True, eq=False)
class AllocationReport:
    """Controllability and conditioning of a thruster layout.

    Attributes
    ----------
    rank : int
        Numerical rank of the moment-scaled B (tolerance ``rel_tol`` times the largest singular value).
    singular_values : (min(6, N),) float
        Singular values of the moment-scaled B, descending, in N per N of thrust.
    condition_number : float
        sigma_max / sigma_min over all six wrench dimensions; ``math.inf`` when rank < 6.
    controllable_dofs : tuple of str
        DoFs k whose pure unit wrench e_k lies in B's column space: they can be commanded without
        disturbing the other five.
    uncontrollable_dofs : tuple of str
        The other DoFs.
    lost_directions : (6 - rank, 6) float
        Orthonormal basis of the left null space of B in unscaled wrench coordinates: for every row n,
        n . tau = 0 for every wrench the thrusters can make. Axes that no thruster touches come first,
        each as the vector of the space closest to its e_k (e_k itself when exactly untouched); the
        remaining rows describe coupled losses.
    redundancy : int
        N - rank: how many thrusters' worth of freedom is left over for redundancy or optimisation.
    reference_length_m : float
        Length L used to scale the moment rows.
    """

    rank: int
    singular_values: FloatArray
    condition_number: float
    controllable_dofs: tuple[str, ...]
    uncontrollable_dofs: tuple[str, ...]
    lost_directions: FloatArray
    redundancy: int
    reference_length_m: float

    def describe(self) -> list[str]:
        """Return one plain-language sentence per lost direction; empty when all six DoFs are controllable.

        An axis that no thruster affects reads "pitch cannot be controlled"; a lost combination of
        several axes reads "surge and pitch are coupled: 0.71·surge + 0.71·pitch cannot be commanded"
        (meaning that combination of the wrench is always zero).
        """
        return [f.text for f in self.findings()]

    def findings(self) -> list[Finding]:
        """Return the lost directions as findings: ``dof-lost`` per lost axis, ``dofs-coupled`` per lost
        combination of several (the sentences of :meth:`describe`)."""
        found: list[Finding] = []
        rows = self.lost_directions
        # A row with a single component above the axis tolerance is one DoF that no thruster touches.
        significant = np.abs(rows) > AXIS_TOL
        single = significant.sum(axis=1) == 1
        for row in significant[single]:
            dof = DOF_NAMES[int(np.argmax(row))]
            found.append(Finding("dof-lost", "error", f"{dof} cannot be controlled", subject=dof))
        found.extend(
            Finding(
                "dofs-coupled",
                "error",
                _coupled_sentence(combo),
                {f"{DOF_NAMES[k]}_weight": float(c) for k, c in enumerate(combo) if abs(c) > AXIS_TOL},
            )
            for combo in _readable_basis(rows[~single])
        )
        return found


@dataclass(frozen=True, eq=False)
class ThrusterLoss:
    """What the layout can still do when one thruster fails (N-1 analysis).

    Attributes
    ----------
    thruster_index : int
        Index i of the removed thruster (column of B).
    rank : int
        Rank of the moment-scaled B without thruster i.
    lost_dofs : tuple of str
        DoFs controllable with all thrusters and not any more.
    sigma_min : float
        Smallest of the six scaled singular values without thruster i (0 with fewer than 6 left), N.
    max_wrench : (6, 2) float
        Signed per-axis capacities without thruster i (see ``WrenchEnvelope.max_wrench``).
    capacity_ratio : (6, 2) float
        Capacity without thruster i divided by capacity with all: 0 where lost, nan where the full
        layout already had no capacity there.
    worst_capacity_ratio : float
        Minimum of ``capacity_ratio`` over the entries that had capacity; nan if none did.
    """

    thruster_index: int
    rank: int
    lost_dofs: tuple[str, ...]
    sigma_min: float
    max_wrench: FloatArray
    capacity_ratio: FloatArray
    worst_capacity_ratio: float


def analyze_allocation(
    B: FloatArray, *, reference_length_m: float, rel_tol: float = 1e-9
) -> AllocationReport:
    """Analyse rank, conditioning and controllable DoFs of an allocation matrix.

    The SVD of the moment-scaled matrix S B (S = ``moment_scaling(L)``) gives rank and conditioning
    (Golub & Van Loan 2013, *Matrix Computations*, 4th ed., §2.4 on the SVD and numerical rank). DoF k
    is controllable iff e_k lies in the column space, i.e. iff e_k is orthogonal to the left null
    space; S maps the column space to itself axis by axis, so the answer does not depend on L.

    Parameters
    ----------
    B : (6, N) float
        Allocation matrix (``allocation_matrix``).
    reference_length_m : float
        Reference length L in m for the moment rows.
    rel_tol : float
        Singular values at or below ``rel_tol * sigma_max`` count as zero.

    Returns
    -------
    AllocationReport
    """
    B = check_allocation_matrix(B)
    length_m = check_reference_length(reference_length_m)
    tol = check_rel_tol(rel_tol)
    if B.shape[1] == 0:
        return allocation_unchecked(B, length_m, None)
    return allocation_unchecked(B, length_m, scaled_b(B, length_m, tol))


def allocation_unchecked(
    B: FloatArray, reference_length_m: float, scaled: ScaledB | None
) -> AllocationReport:
    """Build the AllocationReport of an already validated B (see ``analyze_allocation``) from its
    ``scaled_b`` (None for a B without columns)."""
    length_m = reference_length_m
    if scaled is None:
        weights = moment_weights(length_m)
        U, sv, rank = np.eye(6), np.zeros(0), 0
        in_span = _axes_in_span(U, rank)
    else:
        weights, U, sv, rank, in_span = (
            scaled.weights,
            scaled.U,
            scaled.sv.copy(),
            scaled.rank,
            scaled.axis_in_span,
        )
    condition = float(sv[0] / sv[5]) if rank == 6 else math.inf
    lost = _lost_directions(U[:, rank:] * weights[:, None])
    for arr in (sv, lost):
        arr.setflags(write=False)
    return AllocationReport(
        rank=rank,
        singular_values=sv,
        condition_number=condition,
        controllable_dofs=tuple(name for name, ok in zip(DOF_NAMES, in_span) if ok),
        uncontrollable_dofs=tuple(name for name, ok in zip(DOF_NAMES, in_span) if not ok),
        lost_directions=lost,
        redundancy=B.shape[1] - rank,
        reference_length_m=length_m,
    )


def n_minus_one(
    B: FloatArray,
    f_min: FloatArray,
    f_max: FloatArray,
    *,
    reference_length_m: float,
    envelope: WrenchEnvelope | None = None,
    rel_tol: float = 1e-9,
) -> tuple[ThrusterLoss, ...]:
    """Analyse the layout with each thruster removed in turn.

    Removing generator i from the zonotope keeps its span when the rank does not drop, and then the
    reduced zonotope's facet normals are exactly the full zonotope's normals whose defining
    (r-1)-subset does not contain i, with support h(n) - max(f_min_i n.b_i, f_max_i n.b_i) (Ziegler
    1995, *Lectures on Polytopes*, §7.3). When the rank drops (b_i is outside the span V' of the
    others), the reduced facets inside V' are the projections onto V' of the normals whose subset does
    contain i, with unchanged support (n.b_i = 0 there), so again no new enumeration is needed. The
    envelope is rebuilt directly only for thrusters with f_min = f_max = 0 present in the layout.

    Parameters
    ----------
    B : (6, N) float
        Allocation matrix.
    f_min, f_max : (N,) float
        Thrust bounds in N, f_min <= 0 <= f_max.
    reference_length_m : float
        Reference length L in m for the moment rows.
    envelope : WrenchEnvelope, optional
        ``wrench_envelope(B, f_min, f_max, reference_length_m=L, rel_tol=rel_tol)``, if already
        computed; it is built here otherwise.
    rel_tol : float
        Rank tolerance relative to the largest scaled singular value.

    Returns
    -------
    tuple of ThrusterLoss
        One per thruster, in column order.
    """
    B = check_allocation_matrix(B)
    lo, hi = check_thrust_bounds(f_min, f_max, B.shape[1])
    length_m = check_reference_length(reference_length_m)
    tol = check_rel_tol(rel_tol)
    n = B.shape[1]
    if envelope is None:
        envelope = envelope_unchecked(B, lo, hi, tol, length_m)
    elif envelope.n_thrusters != n:
        raise DesignError("envelope", f"was built for {envelope.n_thrusters} thrusters, B has {n}")
    elif envelope.reference_length_m != length_m or envelope.rel_tol != tol:
        raise DesignError(
            "envelope",
            f"was built with reference_length_m={envelope.reference_length_m}, rel_tol={envelope.rel_tol};"
            f" expected {length_m}, {tol}",
        )
    if n == 0:
        return ()
    table = losses_unchecked(B, lo, hi, tol, length_m, envelope, scaled_b(B, length_m, tol))
    return tuple(
        ThrusterLoss(
            thruster_index=i,
            rank=rank_i,
            lost_dofs=lost_i,
            sigma_min=sigma_i,
            max_wrench=table.max_wrench[i],
            capacity_ratio=table.capacity_ratio[i],
            worst_capacity_ratio=worst_i,
        )
        for i, (rank_i, lost_i, sigma_i, worst_i) in enumerate(
            zip(table.ranks, table.lost_dofs, table.sigma_min, table.worst_capacity_ratio)
        )
    )


@dataclass(frozen=True, eq=False)
class LossTable:
    """The N−1 check of every thruster as columns (``n_minus_one`` makes its ``ThrusterLoss`` rows of them;
    the analysis names them without that step). Entry i is the layout without thruster i: ``ranks``,
    ``lost_dofs``, ``sigma_min`` and ``worst_capacity_ratio`` as Python values, ``max_wrench`` (N, 6, 2) and
    ``capacity_ratio`` (N, 6, 2) read-only arrays."""

    ranks: tuple[int, ...]
    lost_dofs: tuple[tuple[str, ...], ...]
    sigma_min: tuple[float, ...]
    max_wrench: FloatArray
    capacity_ratio: FloatArray
    worst_capacity_ratio: tuple[float, ...]


def losses_unchecked(
    B: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    tol: float,
    length_m: float,
    envelope: WrenchEnvelope,
    scaled: ScaledB,
    zero_below: float | None = None,
) -> LossTable:
    """Return the N−1 check (see ``n_minus_one``) of an already validated B with N >= 1 columns, from its
    ``envelope`` and ``scaled_b``; ``zero_below`` is ``capacity_zero_scale(B, lo, hi)`` when given."""
    n = B.shape[1]
    Bs, U, sv_full, Vt = scaled.Bs, scaled.U, scaled.sv, scaled.Vt
    rank_full = scaled.rank
    controllable = scaled.axis_in_span

    # All N reduced matrices at once: zeroing column i leaves the same nonzero singular values as
    # deleting it, and keeps the stack rectangular for one batched SVD.
    stack = np.repeat(Bs[None], n, axis=0)
    columns = np.arange(n)
    stack[columns, :, columns] = 0.0
    sv = np.asarray(np.linalg.svd(stack, compute_uv=False), dtype=float)  # (n, min(6, n))
    ranks = _batched_rank(sv, tol)
    sigma_min = sv[:, 5] if n - 1 >= 6 else np.zeros(n)

    # When column i is outside the span V' of the others, V' = V ∩ w_i^⊥ with w_i row i of the
    # pseudo-inverse (it is orthogonal to every other column); e_k in V stays in V' iff w_ik = 0.
    drops = ranks < rank_full
    still = np.empty((n, 6), dtype=bool)
    still[:] = controllable
    if drops.any():
        r = rank_full
        w = (Vt[:r, drops] / sv_full[:r, None]).T @ U[:, :r].T  # (n_drops, 6)
        # np.linalg.norm(w, axis=1, keepdims=True) is this sum of squares' root, without its dispatch.
        row_norms = np.sqrt(np.add.reduce(w * w, axis=1, keepdims=True))
        off_plane = np.abs(w) > AXIS_TOL * row_norms
        still[drops] &= ~off_plane

    if zero_below is None:
        zero_below = capacity_zero_scale(B, lo, hi)
    active = hi > lo
    if active.all():
        # The envelope's rank and span are the geometric ones, so every removal reuses its facets.
        reduced = capacities_without_each(envelope, drops, still, zero_below)
    else:
        # Disabled thrusters are left out of the envelope, whose rank after a removal can then differ
        # from the geometric one; rebuild each reduced envelope directly rather than track two ranks.
        reduced = np.empty((n, 6, 2))
        for i in range(n):
            keep = np.arange(n) != i
            reduced[i] = envelope_unchecked(B[:, keep], lo[keep], hi[keep], tol, length_m).max_wrench

    # |reduced| / |full| where the full layout has capacity, and per thruster the least finite ratio.
    ratios, worst = capacity_ratios_kernel(
        np.ascontiguousarray(reduced), np.ascontiguousarray(envelope.max_wrench)
    )
    reduced.setflags(write=False)
    ratios.setflags(write=False)

    lost = controllable & ~still
    return LossTable(
        ranks=tuple(ranks.tolist()),
        lost_dofs=tuple(tuple(itertools.compress(DOF_NAMES, lost_i)) for lost_i in lost.tolist()),
        sigma_min=tuple(sigma_min.tolist()),
        max_wrench=reduced,
        capacity_ratio=ratios,
        worst_capacity_ratio=tuple(worst.tolist()),
    )


# ----------------------------------------------------------------------------------------------------


def _batched_rank(sv: FloatArray, rel_tol: float) -> NDArray[np.intp]:
    """Return the numerical rank of each row of singular values (descending)."""
    top = sv[:, :1]
    # A sum of booleans: count_nonzero along an axis converts and sums in Python, twice the time here.
    return ((sv > rel_tol * top) & (top > 0.0)).sum(axis=1)


def _axes_in_span(U: FloatArray, rank: int) -> NDArray[np.bool_]:
    """Return which unit axes e_k lie in the span of U's first ``rank`` columns."""
    null = U[:, rank:]
    return np.sqrt(np.einsum("kc,kc->k", null, null)) <= AXIS_TOL


def _lost_directions(null: FloatArray) -> FloatArray:
    """Return an orthonormal (m, 6) basis of span(null), with near-unit-axis vectors first, signs fixed.

    ``null`` (6, m) spans the left null space in unscaled coordinates but is not orthonormal there.
    The basis is rotated within that space (never out of it) so that a DoF no thruster touches gets
    its own vector, the one in the space closest to e_k; the rest describe coupled losses.
    """
    m = null.shape[1]
    if m == 0:
        return np.zeros((0, 6))
    Q, _ = np.linalg.qr(null)
    # The diagonal of the projector Q Q^T is the squared length of each e_k's shadow on the lost
    # space; (nearly) 1 means e_k lies in it, i.e. no thruster produces any of that DoF.
    shadow = np.einsum("kc,kc->k", Q, Q)
    isolated = np.flatnonzero(shadow >= 1.0 - AXIS_TOL**2)
    rows = []
    if isolated.size:
        closest = Q @ Q[isolated].T  # (6, n_isolated): projections of those e_k onto the space
        Mo, _ = np.linalg.qr(closest)
        Mo *= np.sign(Mo[isolated, np.arange(isolated.size)])
        rows.extend(Mo.T)
        Q = Q - Mo @ (Mo.T @ Q)
    if isolated.size < m:
        u = np.linalg.svd(Q, full_matrices=False)[0]
        rows.extend(col * np.sign(col[np.argmax(np.abs(col))]) for col in u[:, : m - isolated.size].T)
    return np.array(rows)


def _readable_basis(rows: FloatArray) -> FloatArray:
    """Return a basis of span(rows) with as few DoFs per vector as elimination gives, each unit length.

    Gaussian elimination with column pivoting (reduced row echelon form) puts each vector on one
    pivot DoF plus the non-pivot ones it is coupled to, which reads better than an SVD basis.
    """
    m = rows.shape[0]
    if m <= 1:
        return rows
    A = rows.copy()
    pivots: list[int] = []
    for r in range(m):
        free = [c for c in range(6) if c not in pivots]
        sub = np.abs(A[r:, free])
        i, j = np.unravel_index(np.argmax(sub), sub.shape)
        i, c = r + int(i), free[int(j)]
        A[[r, i]] = A[[i, r]]
        A[r] /= A[r, c]
        others = np.arange(m) != r
        A[others] -= np.outer(A[others, c], A[r])
        pivots.append(c)
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    return A * np.sign(A[np.arange(m), np.argmax(np.abs(A), axis=1)])[:, None]


def _coupled_sentence(combo: FloatArray) -> str:
    """Format one lost combination as "a and b are coupled: 0.71·a + 0.71·b cannot be commanded"."""
    terms = [(k, float(c)) for k, c in enumerate(combo) if abs(c) > AXIS_TOL]
    names = [DOF_NAMES[k] for k, _ in terms]
    joined = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
    parts = []
    for position, (k, c) in enumerate(terms):
        magnitude = f"{abs(c):.2f}" if abs(c) >= _PRINT_TOL else f"{abs(c):.1e}"
        sign = ("−" if c < 0 else "") if position == 0 else (" − " if c < 0 else " + ")
        parts.append(f"{sign}{magnitude}·{DOF_NAMES[k]}")
    return f"{joined} are coupled: {''.join(parts)} cannot be commanded"

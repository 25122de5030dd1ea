"""Centre of thrust versus centre of drag: the paper's alignment criterion.

The paper (section "Propulsion system") asks that the thrust of the pure surge, sway and heave
motions act along the line of the drag, so that steady motion produces no roll, pitch or yaw moment.
For each translational axis k:

- the centre of drag is the line along e_k through the centroid of the hull's shadow for flow along
  e_k (computed from the hull, given here);
- the centre of thrust is the line of action of the least-effort thrust (minimum ‖f‖₂) that produces
  the unit force e_k with the moments left free: f = F⁺·e_k with F the force rows of B. Its moment
  M = B_moment·f puts the line through p = e_k × M (for a unit force, the point of the line closest
  to the origin; reported in the plane of the drag centre); the part of M along e_k is a moment about
  the line itself, which no choice of line removes.

The parasitic moment per newton of drag is the moment left when the thrust balances the drag,
M − c_D × e_k, and the extra thrust is what the allocator spends cancelling it: ‖f_bal‖₂ − ‖f‖₂ with
f_bal = B⁺·[e_k; c_D × e_k], the least-effort thrust that acts exactly along the drag line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["AxisAlignment", "thrust_drag_alignment"]

_EYE3 = np.eye(3)
_EYE3.setflags(write=False)


@dataclass(frozen=True)
class AxisAlignment:
    """Thrust and drag lines for one translational axis, per newton of force along it."""

    axis: int
    attainable: bool
    """False when no thrust combination gives a force along this axis (then the rest is None)."""
    centre_of_thrust_m: np.ndarray | None
    """(3,) point of the thrust line, in the plane through the drag centre normal to the axis."""
    centre_of_drag_m: np.ndarray
    """(3,) centroid of the shadow for flow along this axis."""
    offset_m: np.ndarray | None
    """(3,) from the drag line to the thrust line, perpendicular to the axis."""
    offset_distance_m: float | None
    parasitic_moment_nm_per_n: np.ndarray | None
    """(3,) moment left over per newton of drag when thrust balances drag with least effort."""
    thrust_norm_free_n_per_n: float | None
    """‖f‖₂ of the least-effort thrust, moments free."""
    extra_thrust_n_per_n: float | None
    """‖f_bal‖₂ − ‖f‖₂: the cost of acting along the drag line; None if that wrench is unattainable."""


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors, written out (np.cross costs ~25 µs a call in numpy 2)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


#: A matrix whose condition number is known to be below this takes the normal equations without
#: ``eigvalsh`` asking: its Gram matrix's eigenvalue ratio is then above 1e-10, a hundred times the 1e-12
#: ``_right_inverse`` asks for, far beyond the ~1e-15·λ_max error of the eigenvalues it would compute.
WELL_CONDITIONED = 1e5


def _right_inverse(matrix: np.ndarray, rel_tol: float, *, condition_bound: float = math.inf) -> np.ndarray:
    """Return the minimum-norm right inverse M⁺ (so M·M⁺·t = t for every t in M's range).

    A well-conditioned full-row-rank M (the common case) has M⁺ = Mᵀ(M·Mᵀ)⁻¹, a small solve; the
    normal equations square the condition number, so below σ_min/σ_max = 1e-6 (or rank-deficient)
    fall back to the SVD-based pseudo-inverse, singular values below rel_tol·σ_max treated as zero.

    ``condition_bound``, an upper bound on σ_max/σ_min of M that the caller knows, skips the eigenvalues
    when it is below ``WELL_CONDITIONED``: they would choose the solve then (the same solve, so the same
    bits). A 3-row M is tested in closed form too: λ_min/λ_max of its 3 x 3 Gram matrix G is at least
    4·det G/(tr G)³ (λ₁ = det/(λ₂λ₃) ≥ det/(tr/2)² and λ₃ ≤ tr), which, computed to ~1e-13, decides for the
    solve above 1e-9 and leaves the eigenvalues to decide below.
    """
    gram = matrix @ matrix.T
    if condition_bound < WELL_CONDITIONED or (matrix.shape[0] == 3 and _gram3_well_conditioned(gram)):
        return np.linalg.solve(gram, matrix).T
    eig = np.linalg.eigvalsh(gram)
    if eig[-1] > 0.0 and eig[0] > 1e-12 * eig[-1]:
        return np.linalg.solve(gram, matrix).T
    return np.linalg.pinv(matrix, rtol=rel_tol)


def _gram3_well_conditioned(gram: np.ndarray) -> bool:
    """Whether the symmetric positive semi-definite 3 x 3 ``gram`` surely has λ_min/λ_max > 1e-9."""
    (a, b, c), (_, e, f), (_, _, i) = gram.tolist()
    trace = a + e + i
    if not trace > 0.0:
        return False
    det = a * (e * i - f * f) - b * (b * i - f * c) + c * (b * f - e * c)
    return 4.0 * det > 1e-9 * trace * trace * trace


def thrust_drag_alignment(
    allocation: np.ndarray,
    drag_centres_m: np.ndarray,
    *,
    rel_tol: float = 1e-9,
    condition_bound: float = math.inf,
) -> tuple[AxisAlignment, AxisAlignment, AxisAlignment]:
    """Return the alignment of thrust and drag for surge, sway and heave.

    ``allocation`` is the (6, N) matrix B; ``drag_centres_m`` (3, 3) has the drag centre for flow
    along x, y, z in its rows. The three axes are solved together: one right inverse of the force
    rows and one of B serve all three. ``condition_bound``, an upper bound on B's σ_max/σ_min that the
    caller knows (the analysis: the moment-scaled B's condition number times max(L, 1/L)), spares the
    eigenvalues that would only confirm B is well conditioned (``_right_inverse``); the numbers are the same.
    """
    b = np.asarray(allocation, dtype=float)
    c_d = np.asarray(drag_centres_m, dtype=float)
    free = _right_inverse(b[:3], rel_tol)  # (N, 3): column k is the least-effort thrust for e_k
    achieved = b[:3] @ free  # (3, 3), the identity where attainable
    attainable = (np.abs(achieved - _EYE3).max(axis=0) < 1e-7).tolist()
    moments = b[3:] @ free  # column k: moment of the thrust for e_k
    # M = p × e for the line through p, so e × M = p(e·e) − e(e·p) = p for p ⟂ e; column k is p_k. The
    # small matrices are built from Python floats (one ``tolist`` each): indexing numpy scalars one by one
    # cost more than the arithmetic.
    m = moments.tolist()
    c = c_d.tolist()
    points = [
        [0.0, -m[2][0], m[1][0]],
        [m[2][1], 0.0, -m[0][1]],
        [-m[1][2], m[0][2], 0.0],
    ]  # row k is p_k
    # c_D × e_k for k = x, y, z, as columns; the balance wrench [e_k; c_D × e_k] is column k of ``balance``.
    balance = np.array(
        [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, -c[1][2], c[2][1]],
            [c[0][2], 0.0, -c[2][0]],
            [-c[0][1], c[1][0], 0.0],
        ]
    )
    drag_moments = balance[3:]
    # thrust acting exactly along each drag line
    f_bal = _right_inverse(b, rel_tol, condition_bound=condition_bound) @ balance
    balanced = (np.abs(b @ f_bal - balance).max(axis=0) < 1e-7).tolist()
    norm_free = np.sqrt(np.einsum("ik,ik->k", free, free)).tolist()
    norm_bal = np.sqrt(np.einsum("ik,ik->k", f_bal, f_bal)).tolist()
    parasitic = (moments - drag_moments).T  # row k: the moment left per newton of drag along e_k
    out = []
    for k in range(3):
        if not attainable[k]:
            out.append(AxisAlignment(k, False, None, c_d[k], None, None, None, None, None))
            continue
        point = np.array(points[k])
        offset = point - c_d[k]
        offset[k] = 0.0
        point[k] = c[k][k]
        extra = max(norm_bal[k] - norm_free[k], 0.0) if balanced[k] else None
        out.append(
            AxisAlignment(
                k,
                True,
                point,
                c_d[k],
                offset,
                math.sqrt(float(offset @ offset)),
                parasitic[k].copy(),
                norm_free[k],
                extra,
            )
        )
    return out[0], out[1], out[2]

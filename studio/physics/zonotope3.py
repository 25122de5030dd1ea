"""The 3-D force and torque zonotopes of a thruster layout, as triangulated polytopes for drawing.

They are the projections of the wrench zonotope {B f : f_min <= f <= f_max} (``studio.physics.envelope``)
onto the force rows 0-2 and the moment rows 3-5 of B; Qhull orders their closed-form facet corners.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull, QhullError

from studio.physics.envelope import (
    check_allocation_matrix,
    check_rel_tol,
    check_thrust_bounds,
    numerical_rank,
)

__all__ = ["Polytope3", "force_torque_hulls"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


@dataclass(frozen=True, eq=False)
class Polytope3:
    """A convex polytope in 3-D for drawing: vertices and outward-wound triangles.

    Attributes
    ----------
    vertices : (V, 3) float
        Hull vertices (every one an attainable force or torque), in N or N*m.
    faces : (F, 3) int
        Triangles indexing ``vertices``, counter-clockwise seen from outside (right-hand normal points
        outward). For a flat polygon (``dimension == 2``) the fan is wound about the polygon's own
        normal, which has no outside; segments and points have no faces.
    dimension : int
        Affine dimension of the polytope, 0 to 3.
    """

    vertices: FloatArray
    faces: NDArray[np.int64]
    dimension: int


def force_torque_hulls(
    B: ArrayLike,
    f_min: ArrayLike,
    f_max: ArrayLike,
    *,
    rel_tol: float = 1e-9,
) -> tuple[Polytope3, Polytope3]:
    """Build the 3-D zonotopes of attainable forces (moments free) and torques (forces free).

    These are the projections of the wrench zonotope onto rows 0-2 and rows 3-5 of B. Each facet of a
    3-D zonotope is parallel to (at least) two generators g_i, g_j, so its normal is g_i x g_j; the
    facet's corners are B f with every other thruster at the bound that n.g_k picks, and the coplanar
    ones at the bound picked by an in-plane direction (Ziegler 1995, §7.3). Qhull then orders these
    candidates into a triangulated surface. Flat (rank < 3) cases return the polygon, segment or point
    and never raise.

    Parameters
    ----------
    B : (6, N) float
        Allocation matrix.
    f_min, f_max : (N,) float
        Thrust bounds in N, f_min <= 0 <= f_max.
    rel_tol : float
        Rank tolerance relative to the largest singular value of each 3 x N block.

    Returns
    -------
    (Polytope3, Polytope3)
        Force hull in N and torque hull in N*m.
    """
    B = check_allocation_matrix(B)
    lo, hi = check_thrust_bounds(f_min, f_max, B.shape[1])
    tol = check_rel_tol(rel_tol)
    active = hi > lo
    lo, hi = lo[active], hi[active]
    return (
        _zonotope3(B[:3, active], lo, hi, tol),
        _zonotope3(B[3:, active], lo, hi, tol),
    )


# ----------------------------------------------------------------------------------------------------
# 3-D hulls for drawing.


@functools.lru_cache(maxsize=64)
def _pairs(n: int) -> tuple[IntArray, IntArray]:
    i, j = np.triu_indices(n, k=1)
    i.setflags(write=False)
    j.setflags(write=False)
    return i, j


def _zonotope3(G: FloatArray, lo: FloatArray, hi: FloatArray, rel_tol: float) -> Polytope3:
    """Return the zonotope {G f : lo <= f <= hi} for G (3, M) as a Polytope3 (never raises)."""
    if G.shape[1] == 0:
        return _point()
    U, sv, _ = np.linalg.svd(G, full_matrices=True)
    rank = numerical_rank(sv, rel_tol)
    if rank == 3:
        try:
            return _zonotope3_solid(G, lo, hi)
        except (QhullError, ValueError):
            # Numerically flat despite the SVD: draw it as the polygon it nearly is.
            rank = 2
    if rank == 2:
        return _zonotope3_flat(G, lo, hi, U[:, :2])
    if rank == 1:
        p = U[:, 0] @ G
        ends = np.stack([np.where(p > 0, lo, hi), np.where(p > 0, hi, lo)]) @ G.T
        return _polytope(ends, np.zeros((0, 3), dtype=np.int64), 1)
    return _point()


def _point() -> Polytope3:
    return _polytope(np.zeros((1, 3)), np.zeros((0, 3), dtype=np.int64), 0)


def _polytope(vertices: FloatArray, faces: NDArray[np.int64], dimension: int) -> Polytope3:
    vertices = np.ascontiguousarray(vertices, dtype=float)
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    vertices.setflags(write=False)
    faces.setflags(write=False)
    return Polytope3(vertices=vertices, faces=faces, dimension=dimension)


def _zonotope3_solid(G: FloatArray, lo: FloatArray, hi: FloatArray) -> Polytope3:
    """Candidate vertices from all generator pairs, then Qhull."""
    gi_idx, gj_idx = _pairs(G.shape[1])
    gi, gj = G[:, gi_idx], G[:, gj_idx]  # (3, P)
    # Cross products written out: np.cross is slow on small arrays in numpy 2.
    n = np.stack(
        [
            gi[1] * gj[2] - gi[2] * gj[1],
            gi[2] * gj[0] - gi[0] * gj[2],
            gi[0] * gj[1] - gi[1] * gj[0],
        ]
    )
    gnorm = np.sqrt(np.einsum("cm,cm->m", G, G))
    nnorm = np.sqrt(np.einsum("cp,cp->p", n, n))
    keep = nnorm > 1e-9 * gnorm[gi_idx] * gnorm[gj_idx]
    n, gi, gj, nnorm = n[:, keep], gi[:, keep], gj[:, keep], nnorm[keep]
    n /= nnorm
    # Dual basis of (g_i, g_j) in their plane, so that u = s_a a* + s_b b* has u.g_i = s_a, u.g_j = s_b.
    gii = np.einsum("cp,cp->p", gi, gi)
    gjj = np.einsum("cp,cp->p", gj, gj)
    gij = np.einsum("cp,cp->p", gi, gj)
    det = gii * gjj - gij * gij
    a_star = (gjj * gi - gij * gj) / det
    b_star = (gii * gj - gij * gi) / det
    ng = n.T @ G  # (P, M)
    ag = a_star.T @ G
    bg = b_star.T @ G
    coplanar = np.abs(ng) <= 1e-9 * gnorm
    signs = np.array(
        [(sn, sa, sb) for sn in (1.0, -1.0) for sa in (1.0, -1.0) for sb in (1.0, -1.0)]
    )  # (8, 3)
    choice = np.where(
        coplanar[None],
        signs[:, 1, None, None] * ag[None] + signs[:, 2, None, None] * bg[None],
        signs[:, 0, None, None] * ng[None],
    )  # (8, P, M)
    f = np.where(choice > 0.0, hi, lo)
    points = f.reshape(-1, G.shape[1]) @ G.T
    hull = ConvexHull(points)
    return _oriented(hull, 3)


def _zonotope3_flat(G: FloatArray, lo: FloatArray, hi: FloatArray, basis: FloatArray) -> Polytope3:
    """The polygon {G f} inside the plane spanned by ``basis`` (3, 2), fan-triangulated."""
    G2 = basis.T @ G  # (2, M)
    gnorm = np.sqrt(np.einsum("cm,cm->m", G2, G2))
    keep = gnorm > 0.0
    perp = np.stack([-G2[1, keep], G2[0, keep]]) / gnorm[keep]  # (2, P) edge normals
    along = G2[:, keep] / gnorm[keep]
    pg = perp.T @ G2  # (P, M)
    tg = along.T @ G2
    parallel = np.abs(pg) <= 1e-9 * gnorm
    signs = np.array([(sn, st) for sn in (1.0, -1.0) for st in (1.0, -1.0)])
    choice = np.where(parallel[None], signs[:, 1, None, None] * tg[None], signs[:, 0, None, None] * pg[None])
    f = np.where(choice > 0.0, hi, lo)
    points = f.reshape(-1, G.shape[1]) @ G.T
    try:
        hull = ConvexHull(points @ basis)
    except (QhullError, ValueError):
        return _polytope(points[:1], np.zeros((0, 3), dtype=np.int64), 2)
    ring = hull.vertices  # counter-clockwise in the plane's (basis[0], basis[1]) coordinates
    m = ring.size
    faces = np.stack([np.zeros(m - 2, dtype=np.int64), np.arange(1, m - 1), np.arange(2, m)], axis=1)
    return _polytope(points[ring], faces, 2)


def _oriented(hull: ConvexHull, dimension: int) -> Polytope3:
    """Return the hull's vertices and triangles re-indexed and wound so normals point outward."""
    simplices = hull.simplices.astype(np.int64)
    p = hull.points
    v0, v1, v2 = p[simplices[:, 0]], p[simplices[:, 1]], p[simplices[:, 2]]
    e1, e2 = v1 - v0, v2 - v0
    normal = np.stack(
        [
            e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1],
            e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2],
            e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0],
        ],
        axis=1,
    )
    # Qhull's equations carry outward normals but its simplices are not consistently wound.
    flip = np.einsum("fc,fc->f", normal, hull.equations[:, :3]) < 0.0
    simplices[flip] = simplices[flip][:, [0, 2, 1]]
    remap = np.full(p.shape[0], -1, dtype=np.int64)
    remap[hull.vertices] = np.arange(hull.vertices.size)
    return _polytope(p[hull.vertices], remap[simplices], dimension)

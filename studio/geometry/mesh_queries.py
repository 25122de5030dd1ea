"""Spatial queries on hull meshes that are safe to make from many threads at once.

trimesh answers closest-point, signed-distance and ray queries through an R-tree (the ``rtree`` package,
i.e. libspatialindex), cached on the mesh object. That index is not thread-safe: two threads querying one
mesh corrupt its heap ("double free or corruption", segfaults — 16 threads sliding a thruster crashed 5
runs of 5). The studio shares one cached mesh per hull between viser's callback thread pool, the scene
thread and an in-process optimiser, so every spatial query in the package goes through this module, which
serialises them behind one lock. A closest-point query costs ~0.4 ms on a 5k-face hull, so serialising
them costs a single-user studio nothing it could notice; the lock also covers the lazy building of the
index itself.

Nothing else in ``studio`` may call ``trimesh.proximity`` or ``mesh.ray`` directly (a test checks it).

:func:`closest_point` is trimesh's ``proximity.closest_point`` step for step (the same candidate faces,
the same closest points, the same choice between two faces that share the closest point), except that
the KD-tree of the vertices that bounds the search is built once per mesh and kept in the mesh's own
cache (trimesh drops it when the vertices change): trimesh builds it afresh on every call, two thirds of
a drag event's slide (0.7 of 1.1 ms on the 5 120-face oval). ``tests/test_surface.py`` compares the two.
"""

from __future__ import annotations

import threading

import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.spatial import KDTree
from trimesh.constants import tol
from trimesh.triangles import closest_point as closest_on_triangles
from trimesh.util import diagonal_dot

__all__ = ["QUERY_LOCK", "closest_point", "overlapping_face_pairs", "ray_hits", "signed_distance", "warm"]

#: The one lock every R-tree query on a mesh holds (re-entrant: a query may build a cache that queries).
QUERY_LOCK = threading.RLock()


#: The key of the vertex KD-tree in a mesh's trimesh cache (cleared by trimesh when the mesh changes).
_KDTREE_KEY = "studio_vertex_kdtree"


def _vertex_kdtree(mesh: trimesh.Trimesh) -> KDTree:
    """Return the KD-tree of the mesh's referenced vertices, built once per mesh content (call under the lock)."""
    cache = mesh._cache  # pyright: ignore[reportPrivateUsage]  # trimesh's own, content-verified cache
    tree = cache[_KDTREE_KEY]
    if tree is None:
        tree = KDTree(mesh.vertices[mesh.referenced_vertices])
        cache[_KDTREE_KEY] = tree
    return tree


def closest_point(mesh: trimesh.Trimesh, points_m: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
    """Return the closest surface points (n, 3), their unsigned distances (n,) and faces (n,) of ``points_m``.

    trimesh's ``proximity.closest_point`` (and ``nearby_faces``) with the vertex KD-tree kept (module doc):
    the nearest vertex bounds the distance to the surface, the R-tree gives the faces whose boxes reach
    that far, and of the two nearest candidates that are equally near (squared distances within
    ``tol.merge``, a shared edge or vertex) the face whose normal points most towards the query wins.
    """
    points = np.asarray(points_m, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points_m must have shape (n, 3), got shape {points.shape}")
    if len(points) == 0:
        return np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=np.int64)
    with QUERY_LOCK:
        reach = _vertex_kdtree(mesh).query(points)[0].reshape((-1, 1)) + tol.merge
        ids, counts = mesh.triangles_tree.intersection_v(points - reach, points + reach)
    candidates = np.asarray(ids, dtype=np.int64)
    counts = np.asarray(counts, dtype=np.int64)
    starts = np.cumsum(counts)[:-1]
    query_point = np.repeat(points, counts, axis=0)
    query_close = closest_on_triangles(mesh.triangles[candidates], query_point)
    query_vector = query_point - query_close
    query_distance = diagonal_dot(query_vector, query_vector)  # trimesh's own sum, for the same bits
    # The two nearest candidates of each query, as trimesh picks them (``argsort()[:2]`` per query).
    idxs = np.array(
        [qd.argsort()[:2] if len(qd) > 1 else [0, 0] for qd in np.array_split(query_distance, starts)],
        dtype=np.int32,
    )
    idxs[1:] += starts.reshape(-1, 1)
    two_points = query_close[idxs]
    two_dists = query_distance[idxs]
    two_candidates = candidates[idxs]
    result_close = query_close[idxs[:, 0]]
    result_face = two_candidates[:, 0]
    result_distance = two_dists[:, 0]
    tie = (np.ptp(two_dists, axis=1) < tol.merge) & np.all(np.abs(two_dists) > tol.merge, axis=1)
    if tie.any():
        normals = mesh.face_normals[two_candidates[tie]]
        vectors = query_vector[idxs[tie]] / two_dists[tie].reshape(-1, 2, 1) ** 0.5
        pick = (normals * vectors).sum(axis=2).argmax(axis=1)
        result_face[tie] = two_candidates[tie, pick]
        result_distance[tie] = two_dists[tie, pick]
        result_close[tie] = two_points[tie, pick]
    return result_close, result_distance**0.5, result_face


def signed_distance(mesh: trimesh.Trimesh, points_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return trimesh's signed distance of each point to the surface: + inside, − outside (m)."""
    with QUERY_LOCK:
        return np.asarray(trimesh.proximity.signed_distance(mesh, points_m), dtype=np.float64)


def ray_hits(
    mesh: trimesh.Trimesh,
    origins_m: NDArray[np.float64],
    directions: NDArray[np.float64],
    *,
    multiple_hits: bool,
) -> tuple[NDArray, NDArray, NDArray]:
    """Return the hit locations (k, 3), the ray (k,) and the face (k,) of each hit of the rays on the mesh."""
    with QUERY_LOCK:
        locations, index_ray, index_tri = mesh.ray.intersects_location(
            origins_m, directions, multiple_hits=multiple_hits
        )
    return np.asarray(locations, dtype=np.float64), np.asarray(index_ray), np.asarray(index_tri)


def overlapping_face_pairs(mesh: trimesh.Trimesh, *, pad_m: float) -> NDArray[np.int64]:
    """Return the (P, 2) pairs of faces (i < j) whose bounding boxes, grown by ``pad_m``, overlap."""
    tri = np.asarray(mesh.triangles, dtype=np.float64)
    lo, hi = tri.min(axis=1) - pad_m, tri.max(axis=1) + pad_m
    with QUERY_LOCK:
        tree = mesh.triangles_tree
        if hasattr(tree, "intersection_v"):  # rtree >= 1.1: one call for every box
            ids, counts = tree.intersection_v(lo, hi)
            first = np.repeat(np.arange(len(tri)), np.asarray(counts, dtype=np.int64))
            second = np.asarray(ids, dtype=np.int64)
        else:
            found = [np.fromiter(tree.intersection(np.r_[a, b]), dtype=np.int64) for a, b in zip(lo, hi)]
            first = np.repeat(np.arange(len(tri)), [len(f) for f in found])
            second = np.concatenate(found) if found else np.zeros(0, dtype=np.int64)
    keep = first < second
    return np.column_stack((first[keep], second[keep]))


def warm(mesh: trimesh.Trimesh) -> None:
    """Build the mesh's R-tree and ray intersector now, so the first query does not pay for them."""
    with QUERY_LOCK:
        _ = mesh.triangles_tree
        _ = mesh.ray

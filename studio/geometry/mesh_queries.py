"""Spatial queries on hull meshes that are safe to make from many threads at once.

trimesh answers closest-point, signed-distance and ray queries through an R-tree (the ``rtree`` package,
i.e. libspatialindex), cached on the mesh object. That index is not thread-safe: two threads querying one
mesh corrupt its heap ("double free or corruption", segfaults — 16 threads sliding a thruster crashed 5
runs of 5). The studio shares one cached mesh per hull between viser's callback thread pool, the scene
thread and an in-process optimiser, so every spatial query in the package goes through this module, which
serialises them behind one lock. A query costs ~1 ms on a 5k-face hull, so serialising them costs a
single-user studio nothing it could notice; the lock also covers the lazy building of the index itself.

Nothing else in ``studio`` may call ``trimesh.proximity`` or ``mesh.ray`` directly (a test checks it).
"""

from __future__ import annotations

import threading

import numpy as np
import trimesh
from numpy.typing import NDArray

__all__ = ["QUERY_LOCK", "closest_point", "overlapping_face_pairs", "ray_hits", "signed_distance", "warm"]

#: The one lock every R-tree query on a mesh holds (re-entrant: a query may build a cache that queries).
QUERY_LOCK = threading.RLock()


def closest_point(mesh: trimesh.Trimesh, points_m: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
    """Return the closest surface points (n, 3), their unsigned distances (n,) and faces (n,) of ``points_m``."""
    with QUERY_LOCK:
        closest, distance, face = trimesh.proximity.closest_point(mesh, points_m)
    return np.asarray(closest, dtype=np.float64), np.asarray(distance, dtype=np.float64), np.asarray(face)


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

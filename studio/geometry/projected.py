"""Compute the exact projected (shadow) areas of a hull mesh and the centroids of those shadows.

The projected area along a body axis is the reference area A of the quadratic drag along that axis,
F = ½·ρ·C_D·A·|u|·u, and the shadow's centroid is where that drag is taken to act. For a
closed surface, every line parallel to the axis that meets the body enters it through a face whose
normal points back along the line, so the shadow is exactly the union of those faces' projections.
For a convex body the front faces tile the shadow without overlap; for a non-convex one (a notch,
a U-shaped hull) several front faces lie behind one another, and summing their areas would count
the same shadow twice, hence the polygon union.
"""

from __future__ import annotations

import numpy as np
import shapely
import trimesh
from numpy.typing import NDArray

from studio.errors import DesignError

# Projected triangles smaller than this fraction of the mesh scale squared are edge-on slivers: they
# add nothing measurable to the area and only slow the union down.
_DEGENERATE_AREA_FRACTION = 1e-12


def projected_area(mesh: trimesh.Trimesh, axis: int) -> tuple[float, NDArray[np.float64]]:
    """Return the area and centroid of the mesh's shadow on the plane normal to one body axis.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Closed hull with outward normals, vertices in metres (body frame).
    axis : int
        Viewing direction: 0 = x (frontal area), 1 = y (side area), 2 = z (top area).

    Returns
    -------
    area_m2 : float
        Area of the shadow in m².
    centroid_m : (3,) float
        Centroid of the shadow in body coordinates; its coordinate along ``axis`` is the mesh's
        volume centroid coordinate along that axis.
    """
    if axis not in (0, 1, 2):
        raise DesignError("axis", f"must be 0 (x), 1 (y) or 2 (z), got {axis!r}")
    others = [k for k in range(3) if k != axis]
    front = mesh.face_normals[:, axis] > 0.0
    triangles_2d = mesh.triangles[front][:, :, others]
    edge_1 = triangles_2d[:, 1] - triangles_2d[:, 0]
    edge_2 = triangles_2d[:, 2] - triangles_2d[:, 0]
    areas = 0.5 * np.abs(edge_1[:, 0] * edge_2[:, 1] - edge_1[:, 1] * edge_2[:, 0])
    keep = areas > _DEGENERATE_AREA_FRACTION * mesh.scale**2
    shadow = shapely.union_all(shapely.polygons(triangles_2d[keep]))

    centroid_m = np.empty(3)
    centroid_m[axis] = mesh.center_mass[axis]
    if shadow.is_empty:
        centroid_m[others] = mesh.center_mass[others]
        return 0.0, centroid_m
    centre = shadow.centroid
    centroid_m[others] = (centre.x, centre.y)
    return float(shadow.area), centroid_m


def projected_areas(mesh: trimesh.Trimesh) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the shadow areas and shadow centroids of the mesh seen along body x, y and z.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Closed hull with outward normals, vertices in metres (body frame).

    Returns
    -------
    areas_m2 : (3,) float
        Frontal, side and top areas in m².
    centroids_m : (3, 3) float
        Row k is the shadow centroid for flow along body axis k, in body coordinates.
    """
    areas_m2 = np.empty(3)
    centroids_m = np.empty((3, 3))
    for axis in range(3):
        areas_m2[axis], centroids_m[axis] = projected_area(mesh, axis)
    return areas_m2, centroids_m

"""Hull geometry: parametric shapes, mesh import and checks, mass properties and projected areas."""

from __future__ import annotations

from studio.geometry.hulls import (
    CylinderEnds,
    cylinder_mesh,
    cylinder_projected_areas_m2,
    cylinder_volume_m3,
    ellipsoid_mesh,
    ellipsoid_projected_areas_m2,
    ellipsoid_volume_m3,
)
from studio.geometry.mass_properties import MassProperties, distributed_mass_properties, inertia_about_point
from studio.geometry.mesh_io import SUPPORTED_FILE_TYPES, load_hull_mesh, mesh_from_bytes
from studio.geometry.myring import MyringShape, myring_mesh
from studio.geometry.projected import projected_area, projected_areas

__all__ = [
    "SUPPORTED_FILE_TYPES",
    "CylinderEnds",
    "MassProperties",
    "MyringShape",
    "cylinder_mesh",
    "cylinder_projected_areas_m2",
    "cylinder_volume_m3",
    "distributed_mass_properties",
    "ellipsoid_mesh",
    "ellipsoid_projected_areas_m2",
    "ellipsoid_volume_m3",
    "inertia_about_point",
    "load_hull_mesh",
    "mesh_from_bytes",
    "myring_mesh",
    "projected_area",
    "projected_areas",
]

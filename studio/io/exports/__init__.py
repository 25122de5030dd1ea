"""Export a design to other tools' formats: its YAML, its allocation matrix, simulator models, autopilot
and controller configurations, and the assembled vehicle as a mesh — one module per format.

``export_design(analysis, fmt)`` returns a download's bytes for one of ``EXPORT_FORMATS``,
``export_files`` the format's files, ``export_file_name`` the download's name (see ``registry``).
The formats in ``LIMIT_FORMATS`` write the analysis's thrust limits (``export_limits``: jet shares
included), or the catalog's bollard ones with ``bollard_limits=True``.
Every module states its consumer, frame and units; docs/exports.md says more. The studio's body frame is
FRD (x forward, y starboard, z down); ROS, Gazebo and MuJoCo models are written in FLU (``frames``).
"""

from __future__ import annotations

from studio.io.exports.allocation_csv import allocation_csv
from studio.io.exports.ardusub import (
    ARDUSUB_AXES,
    ARDUSUB_MAX_MOTORS,
    SUB_FRAME_VECTORED,
    ArduSubFactors,
    ardusub_factors,
    ardusub_json,
    ardusub_snippet,
)
from studio.io.exports.bundle import ExportFiles, file_stem, zip_bytes
from studio.io.exports.design_file import DERIVED_KEYS, design_yaml
from studio.io.exports.fossen import fossen_module
from studio.io.exports.frames import FRD_TO_FLU, FRD_TO_GLTF, WRENCH_FRD_TO_FLU
from studio.io.exports.limits import ExportLimits, export_limits
from studio.io.exports.meshes import (
    THRUSTER_BODY_DIAMETER_M,
    THRUSTER_BODY_LENGTH_M,
    THRUSTER_NOSE_LENGTH_M,
    mesh_volumes,
    thruster_body_mesh,
    vehicle_glb,
    vehicle_mesh,
    vehicle_scene,
    vehicle_stl,
)
from studio.io.exports.mjcf import mjcf_model
from studio.io.exports.px4 import px4_parameters, px4_params
from studio.io.exports.registry import (
    EXPORT_FORMATS,
    EXPORT_SUFFIXES,
    FORMATS,
    LIMIT_FORMATS,
    ExportFormat,
    export_design,
    export_file_name,
    export_files,
)
from studio.io.exports.ros2 import auv_controllers_yaml
from studio.io.exports.sdf import sdf_model
from studio.io.exports.urdf import urdf_model
from studio.io.exports.uuv import tam_flu, uuv_tam_yaml, uuv_thruster_manager_yaml

__all__ = [
    "ARDUSUB_AXES",
    "ARDUSUB_MAX_MOTORS",
    "DERIVED_KEYS",
    "EXPORT_FORMATS",
    "EXPORT_SUFFIXES",
    "FORMATS",
    "FRD_TO_FLU",
    "FRD_TO_GLTF",
    "LIMIT_FORMATS",
    "SUB_FRAME_VECTORED",
    "THRUSTER_BODY_DIAMETER_M",
    "THRUSTER_BODY_LENGTH_M",
    "THRUSTER_NOSE_LENGTH_M",
    "WRENCH_FRD_TO_FLU",
    "ArduSubFactors",
    "ExportFiles",
    "ExportFormat",
    "ExportLimits",
    "allocation_csv",
    "ardusub_factors",
    "ardusub_json",
    "ardusub_snippet",
    "auv_controllers_yaml",
    "design_yaml",
    "export_design",
    "export_file_name",
    "export_files",
    "export_limits",
    "file_stem",
    "fossen_module",
    "mesh_volumes",
    "mjcf_model",
    "px4_parameters",
    "px4_params",
    "sdf_model",
    "tam_flu",
    "thruster_body_mesh",
    "urdf_model",
    "uuv_tam_yaml",
    "uuv_thruster_manager_yaml",
    "vehicle_glb",
    "vehicle_mesh",
    "vehicle_scene",
    "vehicle_stl",
    "zip_bytes",
]

"""``urdf``: the vehicle for uuv_simulator / DAVE (ROS 1, Gazebo classic): a URDF and its hull mesh.

What uuv_simulator reads (``uuvsimulator/uuv_simulator``):

- ``uuv_gazebo_plugins/.../HydrodynamicModel.cc`` and ``BuoyantObject.cc`` (the underwater-object
  plugin's per-link block, e.g. ``uuv_descriptions/urdf/rexrov.gazebo.xacro``): ``<neutrally_buoyant>``,
  ``<volume>`` (m³), ``<box>`` (``width`` y, ``length`` x, ``height`` z: used only near the surface),
  ``<center_of_buoyancy>`` (link frame, applied with ``AddForceAtRelativePosition``) and
  ``<hydrodynamic_model>`` of ``<type>fossen</type>`` with ``<added_mass>`` (36 numbers, row-major,
  positive: the plugin adds −Mₐ·ν̇), ``<linear_damping>`` and ``<quadratic_damping>`` (6 numbers each,
  Fossen's negative signs: D = −D_lin − D_quad·|ν|). The plugin turns the link's velocity into
  ``ToNED`` (y, z negated: the FRD body frame) before using these, so **added mass and damping are
  written in FRD**, exactly as the studio has them, while the centre of buoyancy is in the link's FLU.
- ``uuv_gazebo_ros_plugins/urdf/thruster_snippets.xacro``: thruster ``i`` is link ``thruster_<i>`` on a
  continuous joint ``thruster_<i>_joint`` with ``<axis xyz="1 0 0"/>`` — the thrust acts along the
  thruster frame's x axis, which the thruster manager also takes from tf (``models/thruster.py``) —
  and a ``libuuv_thruster_ros_plugin.so`` plugin with a ``FirstOrder`` dynamics block
  (``timeConstant``) and a ``LinearInterp`` conversion (``inputValues`` → ``outputValues``).

Frames: ``base_link`` is FLU (REP 103); its origin is the design's body origin. The hull mesh is the
studio's (FRD, about the body origin), placed with rpy = (π, 0, 0): the FRD → FLU rotation.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

from studio.io.exports.bundle import ExportFiles, file_stem
from studio.io.exports.frames import FRD_TO_FLU, flu, frame_x_to, rpy_from_matrix
from studio.io.exports.limits import ExportLimits, export_limits
from studio.io.exports.links import split_mass, thruster_cylinder
from studio.io.exports.uuv import UUV_COMMAND_SAMPLES, thrust_samples
from studio.io.exports.xml_writer import child, num, nums, stl_bytes, to_xml_bytes
from studio.vehicle.analysis import Analysis

__all__ = ["urdf_model"]


def _inertial(link: ET.Element, mass: float, com_flu: np.ndarray, inertia: np.ndarray) -> None:
    inertial = child(link, "inertial")
    child(inertial, "origin", xyz=nums(com_flu), rpy="0 0 0")
    child(inertial, "mass", value=num(mass))
    names = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    index = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
    child(inertial, "inertia", **{n: num(inertia[i, j]) for n, (i, j) in zip(names, index)})


def urdf_model(analysis: Analysis, *, limits: ExportLimits | None = None) -> ExportFiles:
    """Return ``<name>.urdf`` and ``meshes/<name>_hull.stl`` for uuv_simulator; the thruster curves run
    to ``limits`` (default: the analysis's, ``export_limits``)."""
    design = analysis.design
    lim = limits if limits is not None else export_limits(analysis)
    stem = file_stem(design.name)
    split = split_mass(analysis)
    rot = FRD_TO_FLU
    mesh_path = f"meshes/{stem}_hull.stl"

    robot = ET.Element("robot", name=stem)
    base = child(robot, "link", name="base_link")
    _inertial(base, split.base.mass_kg, flu(split.base.com_m), rot @ split.base.inertia_kg_m2 @ rot.T)
    for kind in ("visual", "collision"):
        element = child(base, kind)
        child(element, "origin", xyz="0 0 0", rpy=nums((math.pi, 0.0, 0.0)))  # FRD mesh → FLU link
        child(child(element, "geometry"), "mesh", filename=mesh_path)

    for i, (t, link_mass) in enumerate(zip(design.thrusters, split.thrusters)):
        frame = frame_x_to(flu(t.direction))
        link = child(robot, "link", name=f"thruster_{i}")
        _inertial(
            link, link_mass.mass_kg, np.zeros(3), frame.T @ (rot @ link_mass.inertia_kg_m2 @ rot.T) @ frame
        )
        radius, length = thruster_cylinder(t.volume_m3)
        visual = child(link, "visual")
        child(visual, "origin", xyz="0 0 0", rpy=nums((0.0, math.pi / 2.0, 0.0)))  # cylinder z → link x
        child(child(visual, "geometry"), "cylinder", radius=num(radius), length=num(length))
        # uuv's thruster_snippets.xacro: "gazebo needs a collision volume or it will ignore the pose of
        # the joint that leads to this link"; a vanishing one, as there (buoyancy is in the block below).
        collision = child(link, "collision")
        child(collision, "origin", xyz="0 0 0", rpy="0 0 0")
        child(child(collision, "geometry"), "cylinder", radius="1e-06", length="1e-06")
        joint = child(robot, "joint", name=f"thruster_{i}_joint", type="continuous")
        child(joint, "origin", xyz=nums(flu(t.position_m)), rpy=nums(rpy_from_matrix(frame)))
        child(joint, "axis", xyz="1 0 0")
        child(joint, "parent", link="base_link")
        child(joint, "child", link=f"thruster_{i}")

    # The underwater-object plugin's block for base_link; added mass and damping in FRD (see above).
    gazebo = child(robot, "gazebo")
    plugin = child(gazebo, "plugin", name="uuv_plugin", filename="libuuv_underwater_object_ros_plugin.so")
    child(plugin, "fluid_density", num(design.water.density_kg_m3))
    child(plugin, "flow_velocity_topic", "hydrodynamics/current_velocity")
    child(plugin, "debug", "0")
    hydro_link = child(plugin, "link", name="base_link")
    child(hydro_link, "neutrally_buoyant", "0")
    child(hydro_link, "volume", num(analysis.displaced_volume_m3))
    box = child(hydro_link, "box")
    extents = analysis.hull.extents_m
    child(box, "width", num(extents[1]))
    child(box, "length", num(extents[0]))
    child(box, "height", num(extents[2]))
    child(hydro_link, "center_of_buoyancy", nums(flu(analysis.centre_of_buoyancy_m)))
    model = child(hydro_link, "hydrodynamic_model")
    child(model, "type", "fossen")
    child(model, "added_mass", nums(np.asarray(analysis.added_mass).ravel()))
    child(model, "linear_damping", nums(analysis.linear_damping))
    child(model, "quadratic_damping", nums(analysis.quadratic_damping))

    for i, t in enumerate(design.thrusters):
        block = child(robot, "gazebo")
        thruster = child(
            block, "plugin", name=f"{stem}_{i}_thruster_model", filename="libuuv_thruster_ros_plugin.so"
        )
        child(thruster, "linkName", f"thruster_{i}")
        child(thruster, "jointName", f"thruster_{i}_joint")
        child(thruster, "thrusterID", str(i))
        dynamics = child(thruster, "dynamics")
        child(dynamics, "type", "FirstOrder")
        child(dynamics, "timeConstant", num(t.time_constant_s))
        conversion = child(thruster, "conversion")
        child(conversion, "type", "LinearInterp")
        child(conversion, "inputValues", nums(UUV_COMMAND_SAMPLES))
        child(
            conversion, "outputValues", nums(thrust_samples(float(lim.forward_n[i]), float(lim.reverse_n[i])))
        )

    comment = [
        f"uuv_simulator / DAVE model of {design.name!r}, written by AUV Studio.",
        f"base_link is FLU (REP 103), origin = {design.body_origin}; thruster_<i> x axis = thrust axis.",
        "The hydrodynamic_model's added_mass (positive, 36 numbers) and damping (Fossen signs) are in the",
        "FRD body frame, as uuv_simulator's HMFossen uses them (it converts the link velocity ToNED);",
        "center_of_buoyancy is in the FLU link frame.",
        f"volume = the displaced volume {analysis.displaced_volume_m3:.6g} m3 (hull + thrusters).",
        "Thruster commands are normalised (-1 full reverse .. +1 full forward): see the thruster-manager export.",
        *(f"  thruster_{i}: {t.name}" for i, t in enumerate(design.thrusters)),
        f"Thruster conversion outputValues: {lim.note()}.",
        "Not modelled: the design's lift table; uuv applies the hydrodynamic force at the link's CG.",
    ]
    urdf = to_xml_bytes(robot, comment)
    hull = analysis.hull.mesh
    return ExportFiles(
        ((f"{stem}.urdf", urdf), (mesh_path, stl_bytes(np.asarray(hull.vertices), np.asarray(hull.faces))))
    )

"""``sdf``: a gz-sim (Harmonic) model folder — ``model.sdf``, ``model.config`` and the hull mesh.

What gz-sim reads (``gazebosim/gz-sim`` branch gz-sim8 = Harmonic, and ``gazebosim/sdformat``):

- ``<inertial>``: ``<pose>`` of the centre of mass relative to the link frame, ``<mass>``, ``<inertia>``
  about the centre of mass (products with the −m·x·y convention, i.e. the tensor's own entries), and
  ``<fluid_added_mass>`` — "the link's fluid added mass matrix about the link's origin", 21 entries
  ``xx … rr`` of the symmetric 6×6 in [x y z p q r]; the Hydrodynamics system's docs call them
  "positive physical values" (DART integrates them with the body's inertia).
- Hydrodynamics system (``gz-sim-hydrodynamics-system``): ``<link_name>``; linear ``<xU> <yV> <zW> <kP>
  <mQ> <nR>`` and quadratic ``<xUabsU> …`` damping in Fossen's signs (negative), applied as
  −D(ν_r)·ν_r at the link origin from the link origin's velocity through the water
  (``Link::AddWorldWrench`` applies "at the link's origin"); ``<default_current>`` in the world frame.
- Thruster system (``gz-sim-thruster-system``): ``<joint_name>``; the thrust acts on the joint's child
  link along the joint axis (``jointWorldPose.Rot().RotateVector(jointAxis)``); ``<thrust_coefficient>``,
  ``<fluid_density>``, ``<propeller_diameter>`` set the propeller's spin ω = √(T/(ρ·C·D⁴)) only;
  ``<max_thrust_cmd>`` / ``<min_thrust_cmd>`` clamp the thrust command (N). It has no spin-up lag.
- Buoyancy system (world plugin): each link's volume is the sum of its collisions' volumes (box,
  sphere, cylinder, capsule, ellipsoid, cone, mesh), centred at each collision's pose — so every
  thruster link carries a collision of the thruster's displaced volume, and the mesh hull's mesh is
  written about its own centroid.

Frames: gz uses FLU links (x forward, y left, z up) in a z-up world; everything here is converted from
the studio's FRD with FRD_TO_FLU. ``base_link``'s origin is the design's body origin.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

from studio.io.exports.bundle import ExportFiles, file_stem
from studio.io.exports.frames import FRD_TO_FLU, flu, flu_matrix6, frame_x_to, rpy_from_matrix
from studio.io.exports.limits import ExportLimits, export_limits
from studio.io.exports.links import split_mass, thruster_cylinder
from studio.io.exports.primitives import hull_primitive
from studio.io.exports.xml_writer import child, num, nums, stl_bytes, to_xml_bytes
from studio.vehicle.analysis import Analysis

__all__ = [
    "ADDED_MASS_TAGS",
    "SDF_VERSION",
    "THRUST_COEFFICIENT",
    "hull_collision_shape",
    "sdf_model",
    "thruster_joint_name",
    "thruster_link_name",
]

#: SDFormat 1.9: what Debian's libsdformat12 (the parser the tests run) reads; gz-sim Harmonic's
#: SDFormat 14 converts it up to 1.11 on load. ``<fluid_added_mass>`` is a 1.10 element, which
#: libsdformat12 copies through as an unrecognised child of ``<inertial>``.
SDF_VERSION = "1.9"
#: Nominal propeller thrust coefficient K_T/(4π²) for K_T ≈ 0.4 (a typical small propeller): gz-sim uses
#: it only to turn the commanded thrust into a spin speed for the propeller joint.
THRUST_COEFFICIENT = 0.01
#: The 21 ``<fluid_added_mass>`` entries and their (row, column) in the 6×6 matrix.
ADDED_MASS_TAGS: tuple[tuple[str, int, int], ...] = tuple(
    (a + b, i, j) for i, a in enumerate("xyzpqr") for j, b in enumerate("xyzpqr") if j >= i
)
_LINEAR_TAGS = ("xU", "yV", "zW", "kP", "mQ", "nR")
_QUADRATIC_TAGS = ("xUabsU", "yVabsV", "zWabsW", "kPabsP", "mQabsQ", "nRabsR")


def thruster_link_name(index: int) -> str:
    """``thruster_<i>``: the link whose x axis is thruster i's thrust axis."""
    return f"thruster_{index}"


def thruster_joint_name(index: int) -> str:
    """``thruster_<i>_joint``: the propeller joint the Thruster system drives."""
    return f"thruster_{index}_joint"


def _pose(parent: ET.Element, xyz: np.ndarray, rpy: tuple[float, float, float] = (0.0, 0.0, 0.0), **attrib):
    return child(parent, "pose", nums([*xyz, *rpy]), **attrib)


def hull_collision_shape(analysis: Analysis) -> tuple[str, dict[str, str], tuple[float, float, float]]:
    """Return (geometry tag, its child elements, pose rpy) of the hull's exact SDF primitive in FLU.

    Oval and saucer are ellipsoids, a sphere a sphere; a cylinder with rounded ends is a capsule (SDF's
    length is its straight part, L − d), a flat-ended one a cylinder — both run along SDF's z axis, so
    they are turned a quarter about y onto the body's x axis. A mesh hull returns ("mesh", {}, …): its
    collision is the mesh itself.
    """
    shape = hull_primitive(analysis.design.hull)
    if shape is None:
        return "mesh", {}, (0.0, 0.0, 0.0)
    if shape.kind == "sphere":
        return "sphere", {"radius": num(shape.semi_axes_m[0])}, (0.0, 0.0, 0.0)
    if shape.kind == "ellipsoid":
        return "ellipsoid", {"radii": nums(shape.semi_axes_m)}, (0.0, 0.0, 0.0)
    dims = {"radius": num(shape.radius_m), "length": num(shape.straight_m)}
    return shape.kind, dims, (0.0, math.pi / 2.0, 0.0)


def _inertial(link: ET.Element, mass: float, com_flu: np.ndarray, inertia_flu: np.ndarray) -> ET.Element:
    inertial = child(link, "inertial")
    _pose(inertial, com_flu)
    child(inertial, "mass", num(mass))
    tensor = child(inertial, "inertia")
    for tag, (i, j) in zip(
        ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"), ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
    ):
        child(tensor, tag, num(inertia_flu[i, j]))
    return inertial


def sdf_model(analysis: Analysis, *, limits: ExportLimits | None = None) -> ExportFiles:
    """Return the gz-sim model folder ``<name>/``: ``model.sdf``, ``model.config``, ``meshes/hull.stl``.

    ``max_thrust_cmd`` / ``min_thrust_cmd`` are ``limits`` (default: the analysis's, ``export_limits``).
    """
    design = analysis.design
    lim = limits if limits is not None else export_limits(analysis)
    stem = file_stem(design.name)
    rho = design.water.density_kg_m3
    split = split_mass(analysis)
    rot = FRD_TO_FLU
    hull_centroid = flu(analysis.hull.centroid_m)

    sdf = ET.Element("sdf", version=SDF_VERSION)
    model = child(sdf, "model", name=stem)
    base = child(model, "link", name="base_link")
    inertial = _inertial(
        base, split.base.mass_kg, flu(split.base.com_m), rot @ split.base.inertia_kg_m2 @ rot.T
    )
    added = child(inertial, "fluid_added_mass")
    a_flu = flu_matrix6(analysis.added_mass)
    for tag, i, j in ADDED_MASS_TAGS:
        child(added, tag, num(a_flu[i, j]))

    visual = child(base, "visual", name="hull_visual")
    _pose(visual, hull_centroid)
    child(child(child(visual, "geometry"), "mesh"), "uri", "meshes/hull.stl")
    collision = child(base, "collision", name="hull_collision")
    shape, dims, rpy = hull_collision_shape(analysis)
    if shape == "mesh":
        _pose(collision, hull_centroid)
        child(child(child(collision, "geometry"), "mesh"), "uri", "meshes/hull.stl")
    else:
        _pose(collision, flu(design.hull.centre_m), rpy)
        geometry = child(child(collision, "geometry"), shape)
        for tag, text in dims.items():
            child(geometry, tag, text)

    for i, (t, link_mass) in enumerate(zip(design.thrusters, split.thrusters)):
        frame = frame_x_to(flu(t.direction))  # link x axis = thrust axis, in FLU
        link = child(model, "link", name=thruster_link_name(i))
        _pose(link, flu(t.position_m), rpy_from_matrix(frame), relative_to="base_link")
        # The link inertia is a cylinder on the thrust axis: in the link's own axes it is diagonal.
        _inertial(
            link, link_mass.mass_kg, np.zeros(3), frame.T @ (rot @ link_mass.inertia_kg_m2 @ rot.T) @ frame
        )
        radius, length = thruster_cylinder(t.volume_m3)
        parts = [("visual", f"{thruster_link_name(i)}_visual")]
        if t.volume_m3 > 0.0:  # its buoyancy: gz's Buoyancy takes each link's volume from its collisions
            parts.append(("collision", f"{thruster_link_name(i)}_collision"))
        for kind, name in parts:
            element = child(link, kind, name=name)
            _pose(element, np.zeros(3), (0.0, math.pi / 2.0, 0.0))
            cylinder = child(child(element, "geometry"), "cylinder")
            child(cylinder, "radius", num(radius))
            child(cylinder, "length", num(length))
        joint = child(model, "joint", name=thruster_joint_name(i), type="revolute")
        child(joint, "parent", "base_link")
        child(joint, "child", thruster_link_name(i))
        axis = child(joint, "axis")
        child(axis, "xyz", "1 0 0")
        limit = child(axis, "limit")
        child(limit, "lower", "-1e16")
        child(limit, "upper", "1e16")

    for i, t in enumerate(design.thrusters):
        plugin = child(model, "plugin", filename="gz-sim-thruster-system", name="gz::sim::systems::Thruster")
        child(plugin, "namespace", stem)
        child(plugin, "joint_name", thruster_joint_name(i))
        child(plugin, "thrust_coefficient", num(THRUST_COEFFICIENT))
        child(plugin, "fluid_density", num(rho))
        child(plugin, "propeller_diameter", num(2.0 * thruster_cylinder(t.volume_m3)[0]))
        child(plugin, "max_thrust_cmd", num(float(lim.forward_n[i])))
        child(plugin, "min_thrust_cmd", num(-float(lim.reverse_n[i])))
        child(plugin, "velocity_control", "true")

    hydro = child(
        model, "plugin", filename="gz-sim-hydrodynamics-system", name="gz::sim::systems::Hydrodynamics"
    )
    child(hydro, "link_name", "base_link")
    # Diagonal damping is the same in FLU as in FRD: diag(1, −1, −1, 1, −1, −1) leaves a diagonal alone.
    for tag, value in zip(_LINEAR_TAGS, analysis.linear_damping):
        child(hydro, tag, num(value))
    for tag, value in zip(_QUADRATIC_TAGS, analysis.quadratic_damping):
        child(hydro, tag, num(value))
    n, e, d = design.water.current_ned_m_s
    child(hydro, "default_current", nums((e, n, -d)))  # ENU world: x east, y north, z up

    hs = analysis.hydrostatics
    comment = [
        f"gz-sim (Harmonic) model of {design.name!r}, written by AUV Studio.",
        f"Frames: links FLU (x forward, y left, z up), converted from the studio's FRD; base_link origin = {design.body_origin}.",
        "The Hydrodynamics system applies damping at base_link's origin; fluid_added_mass is about that origin.",
        f"Mass {hs.weight_n / design.water.gravity_m_s2:.6g} kg in {len(design.thrusters) + 1} links "
        f"(base_link {split.base.mass_kg:.6g} kg), CG (FLU) {nums(np.round(flu(analysis.mass.centre_of_gravity_m), 6))} m.",
        f"Displaced volume {analysis.displaced_volume_m3:.6g} m3 (hull {analysis.hull.volume_m3:.6g} m3 + thrusters), "
        "all in collision shapes, so gz's Buoyancy system sees it.",
        "The world needs gravity and the Buoyancy system with this water's density, e.g.",
        f"  <gravity>0 0 -{design.water.gravity_m_s2:g}</gravity>",
        '  <plugin filename="gz-sim-buoyancy-system" name="gz::sim::systems::Buoyancy">',
        f"    <uniform_fluid_density>{rho:g}</uniform_fluid_density></plugin>",
        f"Thrust commands (N) on /model/{stem}/joint/thruster_<i>_joint/cmd_thrust; thruster i is:",
        *(f"  thruster_{i}: {t.name}" for i, t in enumerate(design.thrusters)),
        f"max_thrust_cmd / min_thrust_cmd: {lim.note()}.",
        "Not modelled by gz: thruster spin-up lag, the design's lift table, drag centres away from the origin.",
    ]
    model_sdf = to_xml_bytes(sdf, comment)

    config = ET.Element("model")
    child(config, "name", stem)
    child(config, "version", "1.0")
    child(config, "sdf", "model.sdf", version=SDF_VERSION)
    child(config, "description", design.description or design.name)
    model_config = to_xml_bytes(config)

    # The hull mesh in FLU about its own centroid: gz's Buoyancy puts a collision's centre of volume at
    # the collision's pose, so the pose must be the centroid.
    mesh = analysis.hull.mesh
    vertices = (np.asarray(mesh.vertices) - analysis.hull.centroid_m) @ rot.T
    # FRD → FLU is a proper rotation, so the winding (outward normals) is kept.
    hull_stl = stl_bytes(vertices, np.asarray(mesh.faces))
    return ExportFiles(
        (
            (f"{stem}/model.sdf", model_sdf),
            (f"{stem}/model.config", model_config),
            (f"{stem}/meshes/hull.stl", hull_stl),
        )
    )

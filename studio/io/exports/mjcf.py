"""``mjcf``: a MuJoCo model of the vehicle plus ``auv_studio_hydro.py``, the ``mjcb_passive`` callback
that adds what MuJoCo lacks (buoyancy and restoring, added mass, Fossen damping, the lift table).

What MuJoCo reads (its XML reference): one ``<body name="vehicle">`` with a ``<freejoint/>`` and an
``<inertial pos mass fullinertia>`` (inertia about the CG, ``fullinertia`` = ixx iyy izz ixy ixz iyz);
the hull as a primitive geom (ellipsoid ``size`` = semi-axes; cylinder and capsule ``size`` = radius,
half-length along their z) or a mesh; one ``<site>`` per thruster whose z axis is the thrust axis and a
``<general>`` actuator on it (``gear="0 0 1 0 0 0"``: force along the site's z) with ``ctrlrange`` =
[−reverse, +forward] N and ``dyntype="filter"`` (act_dot = (ctrl − act)/τ: the thruster's first-order
lag); ``<custom><numeric>`` arrays that the callback module reads. Gravity is MuJoCo's (−z world), its
own fluid model is off (density 0) and contacts are disabled: the callback is the water.

Frames: the body is FLU (x forward, y left, z up) in a z-up world, converted from the studio's FRD; the
body origin is the design's body origin. A studio NED position (x, y, z) is (x, −y, −z) here.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from studio.io.exports.bundle import ExportFiles, file_stem
from studio.io.exports.frames import FRD_TO_FLU, flu, flu_matrix6
from studio.io.exports.limits import ExportLimits, export_limits
from studio.io.exports.links import thruster_cylinder
from studio.io.exports.primitives import hull_primitive
from studio.io.exports.xml_writer import child, num, nums, stl_bytes, to_xml_bytes
from studio.vehicle.analysis import Analysis

__all__ = ["HYDRO_MODULE", "MJCF_TIMESTEP_S", "hull_geom", "mjcf_model"]

#: The callback module written beside the MJCF (a file of this package, copied as it is).
HYDRO_MODULE = Path(__file__).with_name("auv_studio_hydro.py")
#: MuJoCo's step, with its RK4 integrator: the studio's own dt and scheme.
MJCF_TIMESTEP_S = 0.01


def hull_geom(analysis: Analysis, mesh_name: str) -> dict[str, str]:
    """Return the hull geom's attributes: an exact primitive for the parametric shapes, else the mesh."""
    hull = analysis.design.hull
    shape = hull_primitive(hull)
    if shape is None:
        return {"type": "mesh", "mesh": mesh_name}
    pos = nums(flu(hull.centre_m))
    if shape.kind == "sphere":
        return {"type": "sphere", "size": num(shape.semi_axes_m[0]), "pos": pos}
    if shape.kind == "ellipsoid":
        return {"type": "ellipsoid", "size": nums(shape.semi_axes_m), "pos": pos}
    # MuJoCo's cylinder and capsule run along their z axis with size (radius, half-length of the straight part).
    size = nums((shape.radius_m, shape.straight_m / 2.0))
    return {"type": shape.kind, "size": size, "pos": pos, "euler": nums((0.0, math.pi / 2.0, 0.0))}


def mjcf_model(analysis: Analysis, *, limits: ExportLimits | None = None) -> ExportFiles:
    """Return ``<name>.xml``, ``auv_studio_hydro.py`` and, for a mesh or Myring hull, ``<name>_hull.stl``;
    each actuator's ``ctrlrange`` is ``limits`` (default: the analysis's, ``export_limits``)."""
    design = analysis.design
    lim = limits if limits is not None else export_limits(analysis)
    stem = file_stem(design.name)
    water = design.water
    rot = FRD_TO_FLU
    mass = analysis.mass
    inertia = rot @ mass.inertia_cg_kg_m2 @ rot.T

    root = ET.Element("mujoco", model=stem)
    child(root, "compiler", angle="radian", autolimits="true")
    option = child(
        root,
        "option",
        timestep=num(MJCF_TIMESTEP_S),
        integrator="RK4",
        gravity=nums((0.0, 0.0, -water.gravity_m_s2)),
        density="0",
        viscosity="0",
    )
    child(option, "flag", contact="disable")

    table = analysis.lift_drag
    ref_area = table.reference_area_m2 or analysis.hull.reference_area_m2
    custom = child(root, "custom")
    numeric = {
        "auv_added_mass": flu_matrix6(analysis.added_mass).ravel(),
        "auv_linear_damping": analysis.linear_damping,
        "auv_quadratic_damping": analysis.quadratic_damping,
        "auv_buoyancy_n": [analysis.hydrostatics.buoyancy_n],
        "auv_centre_of_buoyancy_m": flu(analysis.centre_of_buoyancy_m),
        "auv_drag_centres_m": flu(analysis.hull.drag_centres_m).ravel(),
        # NED current → this z-up world with x north: (n, −e, −d).
        "auv_current_world_m_s": flu(water.current_ned_m_s),
        # Lift from the design's C_L table only when it gives one, as in the studio's simulator.
        "auv_lift_half_rho_area": [0.5 * water.density_kg_m3 * ref_area if analysis.lift_drag_given else 0.0],
        "auv_lift_alpha_rad": np.radians(table.alpha_deg),
        "auv_lift_cl": table.lift_coefficient,
        "auv_displaced_volume_m3": [analysis.displaced_volume_m3],
    }
    for name, values in numeric.items():
        child(custom, "numeric", name=name, data=nums(np.asarray(values, dtype=float).ravel()))

    files: list[tuple[str, bytes]] = []
    mesh_name = f"{stem}_hull"
    if hull_primitive(design.hull) is None:  # a mesh or a Myring hull: MuJoCo takes its mesh
        asset = child(root, "asset")
        child(asset, "mesh", name=mesh_name, file=f"{mesh_name}.stl")
        hull = analysis.hull.mesh
        files.append(
            (f"{mesh_name}.stl", stl_bytes(np.asarray(hull.vertices) @ rot.T, np.asarray(hull.faces)))
        )

    world = child(root, "worldbody")
    body = child(world, "body", name="vehicle", pos="0 0 0")
    child(body, "freejoint", name="vehicle")
    child(
        body,
        "inertial",
        pos=nums(flu(mass.centre_of_gravity_m)),
        mass=num(mass.mass_kg),
        fullinertia=nums(
            (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2])
        ),
    )
    child(
        body,
        "geom",
        name="hull",
        contype="0",
        conaffinity="0",
        rgba="0.67 0.7 0.74 1",
        **hull_geom(analysis, mesh_name),
    )
    actuators = child(root, "actuator")
    for i, t in enumerate(design.thrusters):
        direction = nums(flu(t.direction))
        position = nums(flu(t.position_m))
        child(body, "site", name=f"thruster_{i}", pos=position, zaxis=direction, size="0.005")
        radius, length = thruster_cylinder(t.volume_m3)
        child(
            body,
            "geom",
            name=f"thruster_{i}_body",
            type="cylinder",
            size=nums((radius, length / 2.0)),
            pos=position,
            zaxis=direction,
            contype="0",
            conaffinity="0",
            mass="0",
            rgba="0.92 0.47 0.16 1",
        )
        child(
            actuators,
            "general",
            name=f"thruster_{i}",
            site=f"thruster_{i}",
            gear="0 0 1 0 0 0",
            dyntype="filter",
            dynprm=num(t.time_constant_s),
            gaintype="fixed",
            gainprm="1",
            biastype="none",
            ctrlrange=nums((-float(lim.reverse_n[i]), float(lim.forward_n[i]))),
        )

    comment = [
        f"MuJoCo model of {design.name!r}, written by AUV Studio. Load it with auv_studio_hydro.install(model):",
        "that mjcb_passive callback adds buoyancy, added mass, Fossen damping and lift from <custom> below.",
        f"Body frame FLU (x forward, y left, z up), origin = {design.body_origin}; world z up, x north.",
        "A studio NED position (x, y, z) is (x, -y, -z) here; actuator thruster_<i> is thrust in N:",
        *(f"  thruster_{i}: {t.name}" for i, t in enumerate(design.thrusters)),
        f"Actuator ctrlrange: {lim.note()}.",
        f"Mass {mass.mass_kg:g} kg; displaced volume {analysis.displaced_volume_m3:.6g} m3 (buoyancy in the callback).",
    ]
    xml = to_xml_bytes(root, comment)
    return ExportFiles(((f"{stem}.xml", xml), ("auv_studio_hydro.py", HYDRO_MODULE.read_bytes()), *files))

"""The ``urdf`` export read back by yourdfpy: it loads, validates, and its forward kinematics puts every
thruster where the design has it, pushing the way the design pushes (the thruster frame's x axis, which
uuv_simulator takes as the thrust axis), in ROS's FLU. The links' masses, the hull mesh, and the
underwater-object block (volume, centre of buoyancy, added mass, damping) are the design's."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
import trimesh
import yourdfpy

from studio.io.exports.frames import FRD_TO_FLU, WRENCH_FRD_TO_FLU
from studio.io.exports.uuv import UUV_COMMAND_SAMPLES

from .export_cases import CASES, case_analysis, write_export, xml_child, xml_text


@pytest.fixture(scope="module", params=CASES)
def loaded(request, tmp_path_factory):
    analysis = case_analysis(request.param)
    files = write_export(analysis, "urdf", tmp_path_factory.mktemp(f"urdf-{request.param}"))
    path = next(p for n, p in files.items() if n.endswith(".urdf"))
    robot = yourdfpy.URDF.load(
        str(path),
        build_scene_graph=True,
        build_collision_scene_graph=True,
        load_meshes=True,
        load_collision_meshes=True,
    )
    return analysis, robot, path


def test_yourdfpy_loads_and_validates(loaded) -> None:
    analysis, robot, _ = loaded
    assert robot.validate(), robot.errors
    n = len(analysis.design.thrusters)
    assert robot.base_link == "base_link"
    assert sorted(robot.link_map) == sorted(["base_link", *(f"thruster_{i}" for i in range(n))])
    assert all(robot.joint_map[f"thruster_{i}_joint"].type == "continuous" for i in range(n))


def test_forward_kinematics_puts_every_thruster_where_the_design_has_it(loaded) -> None:
    analysis, robot, _ = loaded
    columns = []
    for i, t in enumerate(analysis.design.thrusters):
        pose = robot.get_transform(f"thruster_{i}", "base_link")
        axis = robot.joint_map[f"thruster_{i}_joint"].axis
        np.testing.assert_allclose(axis, [1.0, 0.0, 0.0])
        thrust_axis = pose[:3, :3] @ axis
        np.testing.assert_allclose(pose[:3, 3], FRD_TO_FLU @ t.position_m, atol=1e-12)
        np.testing.assert_allclose(thrust_axis, FRD_TO_FLU @ np.array(t.direction), atol=1e-12)
        columns.append(np.concatenate([thrust_axis, np.cross(pose[:3, 3], thrust_axis)]))
    # uuv's thruster manager builds its TAM from exactly these frames (models/thruster.py).
    np.testing.assert_allclose(
        WRENCH_FRD_TO_FLU @ np.array(columns).T, analysis.allocation_matrix, atol=1e-12
    )


def test_link_masses_and_the_hull_mesh_are_the_designs(loaded) -> None:
    analysis, robot, _ = loaded
    masses, centres = [], []
    for name, link in robot.link_map.items():
        pose = robot.get_transform(name, "base_link")
        masses.append(link.inertial.mass)
        centres.append(pose[:3, :3] @ link.inertial.origin[:3, 3] + pose[:3, 3])
    total = sum(masses)
    assert total == pytest.approx(analysis.mass.mass_kg, rel=1e-12)
    cg = sum(m * c for m, c in zip(masses, centres)) / total
    np.testing.assert_allclose(FRD_TO_FLU @ cg, analysis.mass.centre_of_gravity_m, atol=1e-12)
    # The hull mesh (base_link's collision), placed by the FRD → FLU origin, encloses the hull's volume;
    # the thruster links' collisions are the vanishing ones uuv's snippets give (Gazebo keeps their poses).
    hull, *thrusters = sorted(robot.collision_scene.dump(concatenate=False), key=lambda m: -m.volume)
    assert len(thrusters) == len(analysis.design.thrusters) and all(m.volume < 1e-15 for m in thrusters)
    # STL stores float32 vertices: 1e-7 relative.
    assert hull.volume == pytest.approx(analysis.hull.mesh.volume, rel=1e-6)
    frd_bounds = np.sort(np.asarray(hull.bounds) @ FRD_TO_FLU.T, axis=0)
    np.testing.assert_allclose(frd_bounds, analysis.hull.mesh.bounds, atol=1e-6)


def _floats(element: ET.Element, tag: str) -> np.ndarray:
    return np.array([float(v) for v in xml_text(element, tag).split()])


def test_underwater_object_block_holds_volume_buoyancy_added_mass_and_damping(loaded) -> None:
    analysis, _, path = loaded
    root = ET.parse(path).getroot()
    plugin = xml_child(root, "gazebo/plugin[@filename='libuuv_underwater_object_ros_plugin.so']")
    assert float(xml_text(plugin, "fluid_density")) == analysis.design.water.density_kg_m3
    link = xml_child(plugin, "link[@name='base_link']")
    assert xml_text(link, "neutrally_buoyant") == "0"
    assert float(xml_text(link, "volume")) == pytest.approx(analysis.displaced_volume_m3, rel=1e-15)
    # uuv's BuoyantObject applies buoyancy at this point of the (FLU) link frame.
    np.testing.assert_allclose(
        _floats(link, "center_of_buoyancy"), FRD_TO_FLU @ analysis.centre_of_buoyancy_m
    )
    box = xml_child(link, "box")
    np.testing.assert_allclose(
        [float(xml_text(box, k)) for k in ("length", "width", "height")], analysis.hull.extents_m
    )
    model = xml_child(link, "hydrodynamic_model")
    assert xml_text(model, "type") == "fossen"
    added = _floats(model, "added_mass")
    assert added.shape == (36,)
    # HMFossen works in FRD (it converts the link velocity ToNED), so the matrix is the studio's own.
    np.testing.assert_array_equal(added.reshape(6, 6), analysis.added_mass)
    np.testing.assert_array_equal(_floats(model, "linear_damping"), analysis.linear_damping)
    np.testing.assert_array_equal(_floats(model, "quadratic_damping"), analysis.quadratic_damping)


def test_thruster_plugins_carry_lag_and_the_asymmetric_curve(loaded) -> None:
    analysis, _, path = loaded
    root = ET.parse(path).getroot()
    plugins = root.findall("gazebo/plugin[@filename='libuuv_thruster_ros_plugin.so']")
    assert [xml_text(p, "jointName") for p in plugins] == [
        f"thruster_{i}_joint" for i in range(len(analysis.design.thrusters))
    ]
    for p, t, f_min, f_max in zip(
        plugins, analysis.design.thrusters, analysis.thrust_min_n, analysis.thrust_max_n
    ):
        assert xml_text(p, "dynamics/type") == "FirstOrder"
        assert float(xml_text(p, "dynamics/timeConstant")) == t.time_constant_s
        assert xml_text(p, "conversion/type") == "LinearInterp"
        np.testing.assert_array_equal(_floats(p, "conversion/inputValues"), UUV_COMMAND_SAMPLES)
        np.testing.assert_array_equal(
            _floats(p, "conversion/outputValues"), [f_min, 0.0, f_max]
        )  # the analysis's limits, jet shares included


def test_hull_mesh_file_is_watertight(loaded) -> None:
    _, _, path = loaded
    (mesh_file,) = (path.parent / "meshes").glob("*_hull.stl")
    assert trimesh.load_mesh(mesh_file).is_watertight

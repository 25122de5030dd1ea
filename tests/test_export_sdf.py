"""The ``sdf`` export read back by libsdformat (gz-sim's own parser): every case loads without errors, and
what the parser resolves — link and joint frames, masses and inertias, collision volumes and their
centres, the fluid added mass, the plugins' parameters — is the design's, converted FRD → FLU."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from studio.io.exports.frames import FRD_TO_FLU, WRENCH_FRD_TO_FLU
from studio.io.exports.sdf import ADDED_MASS_TAGS

from .export_cases import CASES, MESH_CASE, case_analysis, write_export
from .sdf_parser import build_checker, parse_sdf


@pytest.fixture(scope="module")
def checker():
    return build_checker()


def _rotation(quat_wxyz: list[float]) -> np.ndarray:
    w, x, y, z = quat_wxyz
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@pytest.fixture(scope="module", params=CASES)
def parsed(request, checker, tmp_path_factory):
    analysis = case_analysis(request.param)
    folder = tmp_path_factory.mktemp(f"sdf-{request.param}")
    files = write_export(analysis, "sdf", folder)
    model_sdf = next(p for n, p in files.items() if n.endswith("model.sdf"))
    return analysis, parse_sdf(checker, model_sdf), model_sdf


def test_libsdformat_loads_the_model_without_errors(parsed) -> None:
    analysis, doc, _ = parsed
    assert doc["errors"] == []
    model = doc["model"]
    n = len(analysis.design.thrusters)
    assert [link["name"] for link in model["links"]] == ["base_link", *(f"thruster_{i}" for i in range(n))]
    assert [j["name"] for j in model["joints"]] == [f"thruster_{i}_joint" for i in range(n)]


def test_thruster_frames_give_the_designs_allocation_matrix(parsed) -> None:
    analysis, doc, _ = parsed
    links = {link["name"]: link for link in doc["model"]["links"]}
    columns = []
    for i, (joint, t) in enumerate(zip(doc["model"]["joints"], analysis.design.thrusters)):
        assert (joint["parent"], joint["child"]) == ("base_link", f"thruster_{i}")
        position = np.array(links[f"thruster_{i}"]["pose"]["pos"])
        axis = np.array(joint["axis"])  # resolved in the model frame by libsdformat
        # In gz's FLU frame the thruster sits at (x, −y, −z) and pushes along (dx, −dy, −dz).
        np.testing.assert_allclose(position, FRD_TO_FLU @ t.position_m, atol=1e-12)
        np.testing.assert_allclose(axis, FRD_TO_FLU @ np.array(t.direction), atol=1e-12)
        columns.append(np.concatenate([axis, np.cross(position, axis)]))
    b_flu = np.array(columns).T
    np.testing.assert_allclose(WRENCH_FRD_TO_FLU @ b_flu, analysis.allocation_matrix, atol=1e-12)


def test_links_add_up_to_the_designs_mass_cg_and_inertia(parsed) -> None:
    analysis, doc, _ = parsed
    masses, centres, inertias = [], [], []
    for link in doc["model"]["links"]:
        r_link = _rotation(link["pose"]["quat_wxyz"])
        r_inertial = r_link @ _rotation(link["inertial_pose"]["quat_wxyz"])
        masses.append(link["mass"])
        centres.append(np.array(link["pose"]["pos"]) + r_link @ np.array(link["inertial_pose"]["pos"]))
        inertias.append(r_inertial @ np.array(link["inertia"]).reshape(3, 3) @ r_inertial.T)
    total = sum(masses)
    cg = sum(m * c for m, c in zip(masses, centres)) / total
    inertia = sum(
        i + m * (float((c - cg) @ (c - cg)) * np.eye(3) - np.outer(c - cg, c - cg))
        for m, c, i in zip(masses, centres, inertias)
    )
    assert total == pytest.approx(analysis.mass.mass_kg, rel=1e-12)
    np.testing.assert_allclose(FRD_TO_FLU @ cg, analysis.mass.centre_of_gravity_m, atol=1e-12)
    np.testing.assert_allclose(
        FRD_TO_FLU @ inertia @ FRD_TO_FLU.T, analysis.mass.inertia_cg_kg_m2, rtol=1e-9, atol=1e-12
    )


def test_collisions_carry_the_displaced_volume_and_centre_of_buoyancy(parsed) -> None:
    # gz-sim's Buoyancy system sums each link's collision volumes and centres them at the collisions'
    # poses; the thrusters' links carry their volumes, so nothing of the design's buoyancy is lost.
    analysis, doc, model_sdf = parsed
    volume, moment = 0.0, np.zeros(3)
    shapes = []
    for link in doc["model"]["links"]:
        for collision in link["collisions"]:
            shapes.append(collision["shape"])
            v = collision["volume"]
            if collision["shape"].startswith("mesh:"):
                mesh = trimesh.load_mesh(model_sdf.parent / collision["shape"].removeprefix("mesh:"))
                assert mesh.is_watertight
                v = float(mesh.volume)
                # The mesh is written about its own centroid, where gz puts its centre of volume.
                np.testing.assert_allclose(mesh.center_mass, 0.0, atol=1e-7)
            volume += v
            moment += v * np.array(collision["pose"]["pos"])
    # Exact for the primitives; a mesh hull's STL stores float32 vertices (1e-7 relative).
    assert volume == pytest.approx(analysis.displaced_volume_m3, rel=1e-6)
    np.testing.assert_allclose(FRD_TO_FLU @ (moment / volume), analysis.centre_of_buoyancy_m, atol=1e-9)
    with_volume = sum(1 for t in analysis.design.thrusters if t.volume_m3 > 0)
    assert len(shapes) == 1 + with_volume
    expected_hull = {
        "oval": "ellipsoid",
        "saucer": "ellipsoid",
        "sphere": "sphere",
        "mesh": "mesh:meshes/hull.stl",
    }.get(analysis.design.hull.shape)
    if analysis.design.hull.shape == "cylinder":
        expected_hull = "capsule" if analysis.design.hull.ends == "rounded" else "cylinder"
    assert shapes[0] == expected_hull


def test_fluid_added_mass_is_the_designs_about_the_link_origin(parsed) -> None:
    analysis, doc, _ = parsed
    entries = doc["model"]["links"][0]["fluid_added_mass"]
    assert set(entries) == {tag for tag, _, _ in ADDED_MASS_TAGS}
    a_flu = np.zeros((6, 6))
    for tag, i, j in ADDED_MASS_TAGS:
        a_flu[i, j] = a_flu[j, i] = float(entries[tag])
    np.testing.assert_allclose(WRENCH_FRD_TO_FLU @ a_flu @ WRENCH_FRD_TO_FLU, analysis.added_mass, atol=1e-12)
    # gz takes "positive physical values": positive semi-definite (an axisymmetric hull has no roll term).
    assert np.linalg.eigvalsh(a_flu).min() >= -1e-12


def test_plugins_carry_thrust_limits_density_and_damping(parsed) -> None:
    analysis, doc, _ = parsed
    plugins = doc["model"]["plugins"]
    thrusters = [p for p in plugins if p["name"] == "gz::sim::systems::Thruster"]
    assert [p["params"]["joint_name"] for p in thrusters] == [
        f"thruster_{i}_joint" for i in range(len(analysis.design.thrusters))
    ]
    for p, f_min, f_max in zip(thrusters, analysis.thrust_min_n, analysis.thrust_max_n):
        assert p["filename"] == "gz-sim-thruster-system"
        assert float(p["params"]["max_thrust_cmd"]) == f_max  # the analysis's, jet shares included
        assert float(p["params"]["min_thrust_cmd"]) == f_min
        assert float(p["params"]["fluid_density"]) == analysis.design.water.density_kg_m3
        assert float(p["params"]["propeller_diameter"]) > 0 and float(p["params"]["thrust_coefficient"]) > 0
    (hydro,) = [p for p in plugins if p["name"] == "gz::sim::systems::Hydrodynamics"]
    assert hydro["filename"] == "gz-sim-hydrodynamics-system"
    assert hydro["params"]["link_name"] == "base_link"
    linear = [float(hydro["params"][k]) for k in ("xU", "yV", "zW", "kP", "mQ", "nR")]
    quadratic = [
        float(hydro["params"][k]) for k in ("xUabsU", "yVabsV", "zWabsW", "kPabsP", "mQabsQ", "nRabsR")
    ]
    np.testing.assert_array_equal(linear, analysis.linear_damping)
    np.testing.assert_array_equal(quadratic, analysis.quadratic_damping)
    assert all(v <= 0 for v in linear + quadratic)  # Fossen's signs, as the system expects


def test_the_mesh_case_is_a_mesh() -> None:
    assert case_analysis(MESH_CASE).design.hull.shape == "mesh"

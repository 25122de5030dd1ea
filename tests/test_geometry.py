"""Known-answer tests of studio.geometry: hull shapes, mesh import checks, projected areas, inertia."""

from __future__ import annotations

import importlib.util
import math
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from studio.errors import DesignError
from studio.geometry import (
    MassProperties,
    cylinder_mesh,
    cylinder_projected_areas_m2,
    cylinder_volume_m3,
    distributed_mass_properties,
    ellipsoid_mesh,
    ellipsoid_projected_areas_m2,
    ellipsoid_volume_m3,
    inertia_about_point,
    load_hull_mesh,
    mesh_from_bytes,
    projected_area,
    projected_areas,
)

from .export_cases import mesh_bytes

MESHES_DIR = Path(__file__).resolve().parents[1] / "meshes"
FIELD = "hull.file"

# The meshes are inscribed in their analytic surfaces, so they always enclose a little less. A level-4
# icosphere is 0.22 % under, a 64-facet capsule 0.23 % and a 64-facet cylinder 0.16 % (the polygon
# area ratio sin(2π/64)·64/(2π)); 0.5 % leaves margin while still catching a wrong formula or axis.
VOLUME_RTOL = 5e-3
# Shadows lose less than 0.2 % the same way; 1 % is the tolerance the design core can live with.
AREA_RTOL = 1e-2

# (name, mesh builder, analytic volume, analytic projected areas, size for relative tolerances)
ShapeCase = tuple[str, Callable[[], trimesh.Trimesh], float, np.ndarray, float]
SHAPES: list[ShapeCase] = [
    (
        "oval",
        lambda: ellipsoid_mesh((0.26, 0.125, 0.10)),
        ellipsoid_volume_m3((0.26, 0.125, 0.10)),
        ellipsoid_projected_areas_m2((0.26, 0.125, 0.10)),
        0.52,
    ),
    (
        "sphere",
        lambda: ellipsoid_mesh((0.15, 0.15, 0.15)),
        ellipsoid_volume_m3((0.15, 0.15, 0.15)),
        ellipsoid_projected_areas_m2((0.15, 0.15, 0.15)),
        0.30,
    ),
    (
        "saucer",
        lambda: ellipsoid_mesh((0.2, 0.2, 0.08)),
        ellipsoid_volume_m3((0.2, 0.2, 0.08)),
        ellipsoid_projected_areas_m2((0.2, 0.2, 0.08)),
        0.40,
    ),
    (
        "cylinder-rounded",
        lambda: cylinder_mesh(0.5, 0.2, ends="rounded"),
        cylinder_volume_m3(0.5, 0.2, "rounded"),
        cylinder_projected_areas_m2(0.5, 0.2, "rounded"),
        0.50,
    ),
    (
        "cylinder-flat",
        lambda: cylinder_mesh(0.43, 0.2, ends="flat"),
        cylinder_volume_m3(0.43, 0.2, "flat"),
        cylinder_projected_areas_m2(0.43, 0.2, "flat"),
        0.43,
    ),
]
SHAPE_IDS = [case[0] for case in SHAPES]


def _load_make_meshes():
    """Import meshes/make_meshes.py, which is a script and not part of the package."""
    if "make_meshes" in sys.modules:
        return sys.modules["make_meshes"]
    spec = importlib.util.spec_from_file_location("make_meshes", MESHES_DIR / "make_meshes.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    # dataclasses look their module up in sys.modules while the class body is being processed.
    sys.modules["make_meshes"] = module
    spec.loader.exec_module(module)
    return module


def _u_block(height_m: float = 0.5) -> trimesh.Trimesh:
    """Return a U-shaped block, x in [0, 3], y in [0, 2], z in [0, h], notched at x in [1, 2], y in [1, 2]."""
    outline = np.array([(0, 0), (3, 0), (3, 2), (2, 2), (2, 1), (1, 1), (1, 2), (0, 2)], dtype=float)
    # Triangulated by hand because extrude_polygon needs mapbox_earcut or triangle, which are not installed.
    triangles = np.array([(0, 1, 4), (1, 2, 4), (2, 3, 4), (0, 4, 5), (0, 5, 7), (5, 6, 7)])
    return trimesh.creation.extrude_triangulation(outline, triangles, height=height_m)


def _write(tmp_path: Path, name: str, mesh: trimesh.Trimesh) -> Path:
    """Export a mesh to tmp_path, the format taken from the file name."""
    path = tmp_path / name
    path.write_bytes(mesh_bytes(mesh, path.suffix.lstrip(".")))
    return path


# --- parametric hulls ---------------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "build", "volume_m3", "areas_m2", "size_m"), SHAPES, ids=SHAPE_IDS)
def test_hull_volume_matches_analytic(name, build, volume_m3, areas_m2, size_m):
    mesh = build()
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.is_volume
    relative_error = mesh.volume / volume_m3 - 1.0
    # Inscribed facets can only lose volume.
    assert -VOLUME_RTOL < relative_error <= 0.0
    np.testing.assert_allclose(mesh.center_mass, 0.0, atol=1e-9 * size_m)


@pytest.mark.parametrize(("name", "build", "volume_m3", "areas_m2", "size_m"), SHAPES, ids=SHAPE_IDS)
def test_hull_projected_areas_match_analytic(name, build, volume_m3, areas_m2, size_m):
    areas, centroids = projected_areas(build())
    np.testing.assert_allclose(areas, areas_m2, rtol=AREA_RTOL)
    assert (areas <= areas_m2 * (1.0 + 1e-12)).all()
    # Every shape is symmetric about the origin, so every shadow centroid lies on the axes' origin.
    np.testing.assert_allclose(centroids, 0.0, atol=1e-9 * size_m)


def test_hull_extents_and_axis():
    np.testing.assert_allclose(ellipsoid_mesh((0.26, 0.125, 0.10)).extents, [0.52, 0.25, 0.20], atol=1e-6)
    # The cylinder's axis is body x and the overall length includes the hemispheres.
    np.testing.assert_allclose(cylinder_mesh(0.5, 0.2, ends="rounded").extents, [0.5, 0.2, 0.2], atol=1e-9)
    np.testing.assert_allclose(cylinder_mesh(0.5, 0.2, ends="flat").extents, [0.5, 0.2, 0.2], atol=1e-9)


def test_analytic_formulas():
    assert ellipsoid_volume_m3((1.0, 2.0, 3.0)) == pytest.approx(8.0 * math.pi)
    np.testing.assert_allclose(ellipsoid_projected_areas_m2((1.0, 2.0, 3.0)), math.pi * np.array([6, 3, 2]))
    # A capsule as long as it is wide is a sphere.
    assert cylinder_volume_m3(2.0, 2.0, "rounded") == pytest.approx(4.0 / 3.0 * math.pi)
    assert cylinder_volume_m3(3.0, 2.0, "flat") == pytest.approx(3.0 * math.pi)
    np.testing.assert_allclose(cylinder_projected_areas_m2(3.0, 2.0, "flat"), [math.pi, 6.0, 6.0])
    np.testing.assert_allclose(
        cylinder_projected_areas_m2(3.0, 2.0, "rounded"), [math.pi] + [2.0 + math.pi] * 2
    )


@pytest.mark.parametrize(
    ("call", "argument"),
    [
        (lambda: ellipsoid_mesh((0.1, -0.2, 0.1)), "semi_axes_m[1]"),
        (lambda: ellipsoid_mesh((0.1, 0.2)), "semi_axes_m"),  # pyright: ignore[reportArgumentType]
        (lambda: ellipsoid_mesh((0.1, 0.1, 0.1), subdivisions=9), "subdivisions"),
        (lambda: ellipsoid_volume_m3((0.1, 0.1, math.inf)), "semi_axes_m[2]"),
        (lambda: cylinder_mesh(math.nan, 0.2, ends="flat"), "length_m"),
        (lambda: cylinder_mesh(0.5, 0.0, ends="flat"), "diameter_m"),
        (lambda: cylinder_mesh(0.5, 0.2, ends="pointy"), "ends"),  # pyright: ignore[reportArgumentType]
        (lambda: cylinder_mesh(0.1, 0.2, ends="rounded"), "length_m"),
        (lambda: cylinder_mesh(0.5, 0.2, ends="flat", sections=3), "sections"),
        (lambda: cylinder_projected_areas_m2(0.5, -0.2, "flat"), "diameter_m"),
    ],
)
def test_hull_arguments_are_validated(call, argument):
    with pytest.raises(DesignError) as info:
        call()
    assert info.value.field == argument
    assert isinstance(info.value, ValueError)


# --- projected areas -------------------------------------------------------------------------------------


def test_projected_area_of_non_convex_mesh_is_the_union_not_the_sum():
    height_m = 0.5
    mesh = _u_block(height_m)
    assert mesh.is_volume
    # Seen along x, the inner wall of the left prong (x = 1) hides behind the outer wall (x = 3).
    front = mesh.face_normals[:, 0] > 0.0
    front_face_sum_m2 = mesh.area_faces[front] @ np.abs(mesh.face_normals[front, 0])
    assert front_face_sum_m2 == pytest.approx(3.0 * height_m)
    area_m2, centroid_m = projected_area(mesh, 0)
    assert area_m2 == pytest.approx(2.0 * height_m, rel=1e-12)
    np.testing.assert_allclose(centroid_m, [1.5, 1.0, height_m / 2.0], atol=1e-12)

    areas_m2, centroids_m = projected_areas(mesh)
    np.testing.assert_allclose(areas_m2, [2.0 * height_m, 3.0 * height_m, 5.0], rtol=1e-12)
    # Seen from above the shadow is the U itself, whose centroid is pulled towards y = 0 by the base.
    u_centroid_y = (3.0 * 1 * 0.5 + 2 * 1.0 * 1.5) / 5.0
    np.testing.assert_allclose(centroids_m[2], [1.5, u_centroid_y, height_m / 2.0], atol=1e-12)
    np.testing.assert_allclose(centroids_m[1], [1.5, u_centroid_y, height_m / 2.0], atol=1e-12)


def test_projected_area_rejects_bad_axis():
    with pytest.raises(DesignError, match="axis"):
        projected_area(_u_block(), 3)


# --- shipped meshes ----------------------------------------------------------------------------------------


def _twin(shape: str, parameters: dict) -> tuple[float, np.ndarray, np.ndarray]:
    """Return the analytic volume, projected areas and extents of a meshes.yaml entry."""
    if shape == "cylinder":
        length, diameter, ends = parameters["length_m"], parameters["diameter_m"], parameters["ends"]
        extents = np.array([length, diameter, diameter])
        return (
            cylinder_volume_m3(length, diameter, ends),
            cylinder_projected_areas_m2(length, diameter, ends),
            extents,
        )
    extents = {
        "oval": lambda p: [p["length_m"], p["width_m"], p["height_m"]],
        "sphere": lambda p: [p["diameter_m"]] * 3,
        "saucer": lambda p: [p["diameter_m"], p["diameter_m"], p["height_m"]],
    }[shape](parameters)
    semi_axes = tuple(0.5 * np.array(extents))
    return ellipsoid_volume_m3(semi_axes), ellipsoid_projected_areas_m2(semi_axes), np.array(extents)


def test_shipped_meshes_match_their_parameters():
    catalogue = yaml.safe_load((MESHES_DIR / "meshes.yaml").read_text(encoding="utf-8"))
    entries = catalogue["meshes"]
    assert {e["file"] for e in entries} == {
        "paper-oval.stl",
        "sphere.stl",
        "cylinder-rounded.stl",
        "cylinder-flat.stl",
        "saucer.stl",
    }
    target_m3 = math.pi / 6.0 * 0.52 * 0.25 * 0.20
    assert catalogue["target_volume_m3"] == pytest.approx(target_m3, abs=1e-9)
    for entry in entries:
        path = MESHES_DIR / entry["file"]
        assert path.stat().st_size < 1_000_000
        mesh = load_hull_mesh(path, scale_m_per_unit=1.0, field=FIELD)
        volume_m3, areas_m2, extents_m = _twin(entry["shape"], entry["parameters"])
        assert entry["volume_m3"] == pytest.approx(volume_m3, abs=1e-9)
        # Rounding the parameters to 0.1 mm moves the analytic volume by < 0.06 % from the paper's hull.
        assert volume_m3 == pytest.approx(target_m3, rel=6e-4)
        assert mesh.volume == pytest.approx(volume_m3, rel=VOLUME_RTOL), entry["file"]
        np.testing.assert_allclose(mesh.extents, extents_m, atol=1e-3, err_msg=entry["file"])
        np.testing.assert_allclose(projected_areas(mesh)[0], areas_m2, rtol=AREA_RTOL, err_msg=entry["file"])


def test_make_meshes_reproduces_the_shipped_files(tmp_path):
    make_meshes = _load_make_meshes()
    make_meshes.main(["--out-dir", str(tmp_path)])
    for name in [
        "meshes.yaml",
        *(e["file"] for e in make_meshes.catalogue(make_meshes.hull_specs())["meshes"]),
    ]:
        assert (tmp_path / name).read_bytes() == (MESHES_DIR / name).read_bytes(), name


# --- mesh import and checks --------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", ["stl", "obj", "ply", "glb"])
def test_load_each_format(tmp_path, suffix):
    box = trimesh.creation.box(extents=(0.4, 0.2, 0.1))
    mesh = load_hull_mesh(_write(tmp_path, f"box.{suffix}", box), scale_m_per_unit=1.0, field=FIELD)
    assert mesh.is_volume
    # STL, GLB and PLY store float32 vertices, good to about 1e-7 relative.
    assert mesh.volume == pytest.approx(0.008, rel=1e-6)


def test_glb_scene_transforms_are_baked_and_geometries_joined(tmp_path):
    # Two halves of one box, stored as two geometries placed by their scene nodes.
    half = trimesh.creation.box(extents=(0.2, 0.2, 0.1))
    scene = trimesh.Scene()
    scene.add_geometry(
        half, node_name="fore", transform=trimesh.transformations.translation_matrix([0.1, 0, 0])
    )
    scene.add_geometry(
        half, node_name="aft", transform=trimesh.transformations.translation_matrix([0.5, 0, 0])
    )
    path = tmp_path / "scene.glb"
    path.write_bytes(scene.export(file_type="glb"))
    with pytest.raises(DesignError, match="2 separate bodies"):
        load_hull_mesh(path, scale_m_per_unit=1.0, field=FIELD)

    single = trimesh.Scene()
    single.add_geometry(half, transform=trimesh.transformations.translation_matrix([0.3, 0, 0]))
    path.write_bytes(single.export(file_type="glb"))
    mesh = load_hull_mesh(path, scale_m_per_unit=1.0, field=FIELD)
    np.testing.assert_allclose(mesh.center_mass, [0.3, 0.0, 0.0], atol=1e-7)


def test_millimetre_file_gives_metres(tmp_path):
    box_mm = trimesh.creation.box(extents=(400.0, 200.0, 100.0))
    mesh = load_hull_mesh(_write(tmp_path, "box_mm.stl", box_mm), scale_m_per_unit=0.001, field=FIELD)
    np.testing.assert_allclose(mesh.extents, [0.4, 0.2, 0.1], rtol=1e-6)
    assert mesh.volume == pytest.approx(0.008, rel=1e-6)


def test_inverted_and_partly_flipped_winding_is_fixed(tmp_path):
    box = trimesh.creation.box(extents=(0.4, 0.2, 0.1))
    inverted = trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False)
    assert inverted.volume < 0.0
    mesh = load_hull_mesh(_write(tmp_path, "inverted.stl", inverted), scale_m_per_unit=1.0, field=FIELD)
    assert mesh.is_volume and mesh.volume == pytest.approx(0.008, rel=1e-6)

    faces = box.faces.copy()
    faces[:3] = faces[:3, ::-1]
    flipped = trimesh.Trimesh(box.vertices, faces, process=False)
    data = mesh_bytes(flipped, "stl")
    mesh = mesh_from_bytes(data, file_type="STL", scale_m_per_unit=1.0, field=FIELD)
    assert mesh.is_volume and mesh.volume == pytest.approx(0.008, rel=1e-6)


def test_degenerate_faces_are_removed():
    box = trimesh.creation.box()
    with_degenerate = trimesh.Trimesh(box.vertices, np.vstack([box.faces, [[0, 0, 1]]]), process=False)
    data = mesh_bytes(with_degenerate, "stl")
    mesh = mesh_from_bytes(data, file_type="stl", scale_m_per_unit=1.0, field=FIELD)
    assert len(mesh.faces) == 12
    assert mesh.metadata["degenerate_faces_removed"] == 1
    assert mesh.is_volume


def test_open_mesh_is_rejected_with_edge_count(tmp_path):
    box = trimesh.creation.box()
    open_box = trimesh.Trimesh(box.vertices, box.faces[1:], process=False)
    path = _write(tmp_path, "open.stl", open_box)
    for load in (
        lambda: load_hull_mesh(path, scale_m_per_unit=1.0, field=FIELD),
        lambda: mesh_from_bytes(path.read_bytes(), file_type="stl", scale_m_per_unit=1.0, field=FIELD),
    ):
        with pytest.raises(DesignError) as info:
            load()
        message = str(info.value)
        assert message.startswith(f"{FIELD}: ")
        assert info.value.field == FIELD
        assert "not watertight" in message and "3 boundary edges" in message
        assert "meaningless" in message


def test_two_bodies_are_rejected(tmp_path):
    first = trimesh.creation.box()
    second = trimesh.creation.box()
    second.apply_translation([3.0, 0.0, 0.0])
    two = trimesh.util.concatenate([first, second])
    assert isinstance(two, trimesh.Trimesh)
    path = _write(tmp_path, "two.stl", two)
    with pytest.raises(DesignError, match=r"^hull\.file: .*2 separate bodies"):
        load_hull_mesh(path, scale_m_per_unit=1.0, field=FIELD)


@pytest.mark.parametrize(
    ("name", "data", "reason"),
    [
        ("empty.stl", b"", "is empty"),
        ("garbage.stl", b"this is not a mesh\n" * 20, "contains no triangles"),
        ("garbage.ply", b"this is not a mesh\n" * 20, "could not be read as PLY"),
        ("garbage.glb", b"this is not a mesh\n" * 20, "could not be read as GLB"),
        ("hull.iges", b"IGES", "does not read: export the hull from your CAD tool as STEP"),
        ("hull.dwg", b"AC1032", "does not read"),
        ("hull.xyz", b"1 2 3", "not a supported mesh type"),
        ("hull", b"solid", "no extension"),
    ],
)
def test_unusable_files_are_rejected(tmp_path, name, data, reason):
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(DesignError, match=rf"^hull\.file: .*{reason}"):
        load_hull_mesh(path, scale_m_per_unit=1.0, field=FIELD)


def test_missing_file_and_directory_are_rejected(tmp_path):
    with pytest.raises(DesignError, match=r"^hull\.file: .*does not exist"):
        load_hull_mesh(tmp_path / "nowhere.stl", scale_m_per_unit=1.0, field=FIELD)
    (tmp_path / "folder.stl").mkdir()
    with pytest.raises(DesignError, match=r"^hull\.file: .*is not a file"):
        load_hull_mesh(tmp_path / "folder.stl", scale_m_per_unit=1.0, field=FIELD)


@pytest.mark.parametrize("scale", [0.0, -1.0, math.nan, math.inf])
def test_bad_scale_is_rejected(tmp_path, scale):
    path = _write(tmp_path, "box.stl", trimesh.creation.box())
    with pytest.raises(DesignError, match=r"^hull\.file: scale_m_per_unit must be a positive"):
        load_hull_mesh(path, scale_m_per_unit=scale, field=FIELD)
    with pytest.raises(DesignError, match=r"^hull\.file: scale_m_per_unit must be a positive"):
        mesh_from_bytes(path.read_bytes(), file_type="stl", scale_m_per_unit=scale, field=FIELD)


def test_flat_sheet_is_rejected():
    # Two triangles glued back to back: closed and manifold, but enclosing nothing.
    vertices = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    sheet = trimesh.Trimesh(vertices, [[0, 1, 2], [0, 2, 1]], process=False)
    with pytest.raises(DesignError, match=r"^hull\.file: .*encloses no volume"):
        mesh_from_bytes(mesh_bytes(sheet, "stl"), file_type="stl", scale_m_per_unit=1.0, field=FIELD)


# --- mass properties ---------------------------------------------------------------------------------------


def test_solid_sphere_inertia():
    radius_m, mass_kg = 0.15, 12.0
    props = distributed_mass_properties(
        ellipsoid_mesh((radius_m, radius_m, radius_m)), mass_kg, [], np.empty((0, 3))
    )
    assert props.mass_kg == mass_kg
    np.testing.assert_allclose(props.centre_of_gravity_m, 0.0, atol=1e-12)
    # The icosphere's mass sits slightly closer to the centre than a true sphere's: 0.14 % less inertia.
    expected = 0.4 * mass_kg * radius_m**2 * np.eye(3)
    np.testing.assert_allclose(props.inertia_about_cg_kg_m2, expected, rtol=VOLUME_RTOL, atol=1e-9)


def test_box_inertia_is_exact():
    a, b, c, mass_kg = 0.4, 0.2, 0.1, 6.0
    box = trimesh.creation.box(extents=(a, b, c))
    box.apply_translation([0.1, -0.05, 0.02])
    props = distributed_mass_properties(box, mass_kg, np.zeros(0), np.zeros((0, 3)))
    np.testing.assert_allclose(props.centre_of_gravity_m, [0.1, -0.05, 0.02], atol=1e-12)
    expected = mass_kg / 12.0 * np.diag([b**2 + c**2, a**2 + c**2, a**2 + b**2])
    np.testing.assert_allclose(props.inertia_about_cg_kg_m2, expected, rtol=1e-12, atol=1e-15)


def test_point_masses_shift_cg_and_add_parallel_axis_terms_exactly():
    a, b, c, hull_kg = 0.4, 0.2, 0.1, 6.0
    box = trimesh.creation.box(extents=(a, b, c))
    hull_only = distributed_mass_properties(box, hull_kg, [], np.empty((0, 3)))
    masses = np.array([2.0, 1.0])
    positions = np.array([[0.3, 0.0, 0.0], [0.0, -0.1, 0.2]])
    props = distributed_mass_properties(box, hull_kg, masses, positions)

    assert props.mass_kg == pytest.approx(9.0, rel=1e-15)
    np.testing.assert_allclose(props.centre_of_gravity_m, [0.6 / 9.0, -0.1 / 9.0, 0.2 / 9.0], rtol=1e-14)
    # About the box centre, each point mass adds m·(|d|²·1 − d·dᵀ) to the box's own inertia.
    expected_origin = (
        hull_only.inertia_about_cg_kg_m2
        + np.array([[0.0, 0.0, 0.0], [0.0, 2.0 * 0.09, 0.0], [0.0, 0.0, 2.0 * 0.09]])
        + 1.0 * np.array([[0.05, 0.0, 0.0], [0.0, 0.04, 0.02], [0.0, 0.02, 0.01]])
    )
    np.testing.assert_allclose(
        inertia_about_point(props, [0.0, 0.0, 0.0]), expected_origin, rtol=1e-12, atol=1e-15
    )
    # Moving back from the origin to the CG removes M·(|g|²·1 − g·gᵀ) again.
    g = props.centre_of_gravity_m
    np.testing.assert_allclose(
        props.inertia_about_cg_kg_m2,
        expected_origin - 9.0 * (g @ g * np.eye(3) - np.outer(g, g)),
        rtol=1e-12,
        atol=1e-15,
    )
    np.testing.assert_array_equal(props.inertia_about_cg_kg_m2, props.inertia_about_cg_kg_m2.T)
    assert (np.linalg.eigvalsh(props.inertia_about_cg_kg_m2) > 0.0).all()


def test_mass_properties_do_not_alias_inputs():
    box = trimesh.creation.box()
    positions = np.array([[1.0, 0.0, 0.0]])
    props = distributed_mass_properties(box, 2.0, [1.0], positions)
    assert box.density == 1.0
    positions[0, 0] = 5.0
    assert props.centre_of_gravity_m[0] == pytest.approx(1.0 / 3.0)
    assert isinstance(props, MassProperties)
    with pytest.raises(ValueError, match="read-only"):
        props.centre_of_gravity_m[0] = 0.0


@pytest.mark.parametrize(
    ("hull_kg", "masses", "positions", "argument"),
    [
        (-1.0, [], np.empty((0, 3)), "hull_mass_kg"),
        (math.nan, [], np.empty((0, 3)), "hull_mass_kg"),
        (0.0, [], np.empty((0, 3)), "hull_mass_kg"),
        (1.0, [-1.0], [[0.0, 0.0, 0.0]], "point_masses_kg"),
        (1.0, [1.0], [[0.0, 0.0]], "point_positions_m"),
        (1.0, [1.0, 2.0], [[0.0, 0.0, 0.0]], "point_positions_m"),
    ],
)
def test_mass_property_arguments_are_validated(hull_kg, masses, positions, argument):
    with pytest.raises(DesignError) as info:
        distributed_mass_properties(trimesh.creation.box(), hull_kg, masses, positions)
    assert info.value.field == argument


def test_open_hull_is_rejected_for_mass_properties():
    box = trimesh.creation.box()
    open_box = trimesh.Trimesh(box.vertices, box.faces[1:], process=False)
    with pytest.raises(DesignError, match=r"^hull: "):
        distributed_mass_properties(open_box, 1.0, [], np.empty((0, 3)))


def _box_with_thin_fold() -> trimesh.Trimesh:
    """A box with one top corner pushed 5 mm through the bottom face: closed, one body, consistently
    wound, but folded; the overlap (< 0.1 % of the box) is too thin for a winding-number sample."""
    box = trimesh.creation.box((0.4, 0.2, 0.2))
    v = box.vertices.copy()
    corner = int(np.argmax(v[:, 0] * 10 + v[:, 1] + v[:, 2]))
    v[corner, 2] -= 0.205
    return trimesh.Trimesh(v, box.faces, process=False)


def test_a_thinly_folded_mesh_is_refused_naming_the_crossing_faces():
    folded = _box_with_thin_fold()
    assert folded.is_watertight and folded.is_winding_consistent and folded.body_count == 1
    from studio.geometry import mesh_io

    # The winding-number sample the loader already had does not see a fold this thin.
    mesh_io._require_no_overlap(folded, FIELD, source="folded")
    with pytest.raises(DesignError) as info:
        mesh_from_bytes(mesh_bytes(folded, "stl"), file_type="stl", scale_m_per_unit=1.0, field=FIELD)
    message = str(info.value)
    assert message.startswith(f"{FIELD}: ") and "intersects itself" in message and "faces cross" in message


def test_two_solids_touching_at_one_vertex_are_a_refused_bow_tie(tmp_path):
    a = trimesh.creation.box((0.2, 0.2, 0.2))
    a.apply_translation((0.1, 0.1, 0.1))
    b = trimesh.creation.box((0.2, 0.2, 0.2))
    b.apply_translation((-0.1, -0.1, -0.1))
    bow_tie = trimesh.util.concatenate([a, b])
    assert isinstance(bow_tie, trimesh.Trimesh) and bow_tie.is_watertight
    path = _write(tmp_path, "bow-tie.stl", bow_tie)
    with pytest.raises(DesignError) as info:
        load_hull_mesh(path, scale_m_per_unit=1.0, field=FIELD)
    message = str(info.value)
    assert "pinches to a point at 1 vertex(es)" in message and "(0, 0, 0) m" in message
    assert "bow-tie" in message


def test_an_obj_face_naming_vertex_0_is_refused_with_its_line():
    obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 0/1 4/1 3/1\n"
    with pytest.raises(DesignError) as info:
        mesh_from_bytes(obj.encode(), file_type="obj", scale_m_per_unit=1.0, field=FIELD)
    assert "line 8" in str(info.value) and "vertex 0" in str(info.value)
    # OBJ's 1-based and negative (counted from the last) indices both still read.
    for face in ("f 1 4 3", "f -4 -1 -2"):
        mesh = mesh_from_bytes(
            obj.replace("f 0/1 4/1 3/1", face).encode(), file_type="obj", scale_m_per_unit=1.0, field=FIELD
        )
        assert mesh.volume == pytest.approx(1 / 6)


@pytest.mark.parametrize("name", ["paper-oval.stl", "sphere.stl", "saucer.stl", "cylinder-rounded.stl"])
def test_the_shipped_meshes_have_no_crossing_faces_or_pinched_vertices(name):
    mesh = load_hull_mesh(MESHES_DIR / name, scale_m_per_unit=1.0, field=FIELD)
    assert mesh.is_volume

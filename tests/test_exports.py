"""Exports against hand-derived examples: a 4-thruster layout whose B, FLU matrix, ArduSub factors and
mesh bounds are worked out by hand below, ArduSub's own BlueROV2 frame table, and the default preset."""

from __future__ import annotations

import csv
import io
import json
import math
import re
import struct

import numpy as np
import pytest
import trimesh
import yaml

from studio.errors import DesignError
from studio.io.design_yaml import loads
from studio.io.exports import (
    ARDUSUB_AXES,
    EXPORT_FORMATS,
    EXPORT_SUFFIXES,
    FRD_TO_GLTF,
    THRUSTER_BODY_DIAMETER_M,
    THRUSTER_BODY_LENGTH_M,
    THRUSTER_NOSE_LENGTH_M,
    ardusub_factors,
    export_design,
    thruster_body_mesh,
)
from studio.io.presets import load_preset
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Design, Hull, MassSpec, Thruster

C45 = math.sqrt(0.5)
NAMES = ("surge-starboard", "surge-port", "heave-fore", "heave-aft")
# Hull: oval 0.52 × 0.25 × 0.20 m, semi-axes (0.26, 0.125, 0.10).
SEMI_AXES_M = (0.26, 0.125, 0.10)


def _design(thrusters: tuple[Thruster, ...], name: str = "four") -> Design:
    hull = Hull(shape="oval", length_m=0.52, width_m=0.25, height_m=0.2)
    return Design(
        name=name,
        hull=hull,
        mass=MassSpec(mass_kg=13.59, centre_of_gravity_m=(0.0, 0.0, 0.01)),
        thrusters=thrusters,
    )


def _four() -> Design:
    """Two surge thrusters at y = ±0.15 pushing +x, two heave thrusters in tunnels at x = ±0.2 pushing +z."""
    return _design(
        (
            Thruster(NAMES[0], (0.0, 0.15, 0.0), (1.0, 0.0, 0.0), 40.0, 31.0),
            Thruster(NAMES[1], (0.0, -0.15, 0.0), (1.0, 0.0, 0.0), 40.0, 31.0),
            Thruster(NAMES[2], (0.2, 0.0, 0.0), (0.0, 0.0, 1.0), 40.0, 31.0, mount="tunnel"),
            Thruster(NAMES[3], (-0.2, 0.0, 0.0), (0.0, 0.0, 1.0), 40.0, 31.0, mount="tunnel"),
        )
    )


# B by hand, FRD: column i = [d; r × d] with r × d = (ry dz − rz dy, rz dx − rx dz, rx dy − ry dx).
# surge-starboard r = (0, 0.15, 0), d = x̂: N = −ry = −0.15.  surge-port: N = +0.15.
# heave-fore r = (0.2, 0, 0), d = ẑ: M = −rx = −0.2.         heave-aft: M = +0.2.
FOUR_B = np.array(
    [
        [1.0, 1.0, 0.0, 0.0],  # surge X
        [0.0, 0.0, 0.0, 0.0],  # sway Y
        [0.0, 0.0, 1.0, 1.0],  # heave Z
        [0.0, 0.0, 0.0, 0.0],  # roll K
        [0.0, 0.0, -0.2, 0.2],  # pitch M
        [-0.15, 0.15, 0.0, 0.0],  # yaw N
    ]
)
# The same in FLU (REP 103): y, z, pitch and yaw rows negated. Check one by hand in FLU directly:
# surge-starboard sits at y_FLU = −0.15 and pushes +x, so yaw_FLU = x·Fy − y·Fx = +0.15. ✓
FOUR_TAM_FLU = np.array(
    [
        [1.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, -1.0, -1.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.2, -0.2],
        [0.15, -0.15, 0.0, 0.0],
    ]
)
# ArduSub factors (roll, pitch, yaw, throttle, forward, lateral) per motor, each axis divided by its
# largest magnitude: pitch by 0.2 m, yaw by 0.15 m; roll and lateral have no motor and stay 0.
# Throttle: ArduSub's throttle is positive UP (AP_MotorsVectored6DOF.cpp: "Positive values: ... heave up";
# its "Front left pushing down" motor has throttle factor -1.0, as do the down-pushing verticals of the
# SimpleROV frames in AP_Motors6DOF.cpp). The heave thrusters push along +z FRD, i.e. down, so a positive
# command moves the vehicle against the throttle axis: throttle = -Z = -1.
FOUR_ARDUSUB = np.array(
    [
        # roll pitch yaw  thr  fwd  lat
        [0.0, 0.0, -1.0, 0.0, 1.0, 0.0],  # surge-starboard: N < 0 → yaw left
        [0.0, 0.0, 1.0, 0.0, 1.0, 0.0],  # surge-port
        [0.0, -1.0, 0.0, -1.0, 0.0, 0.0],  # heave-fore: pushing down ahead of the origin → nose down
        [0.0, 1.0, 0.0, -1.0, 0.0, 0.0],  # heave-aft
    ]
)


@pytest.fixture(scope="module")
def four():
    return analyze(_four())


@pytest.fixture(scope="module")
def paper():
    return analyze(load_preset())


def test_formats_are_listed_with_suffixes() -> None:
    assert EXPORT_FORMATS == (
        "yaml",
        "csv",
        "tam-yaml",
        "thruster-manager",
        "ardusub",
        "ardusub-json",
        "glb",
        "stl",
        "sdf",
        "urdf",
        "mjcf",
        "ros2",
        "px4",
        "fossen",
    )
    assert set(EXPORT_SUFFIXES) == set(EXPORT_FORMATS)


def test_unknown_format_names_the_known_ones(four) -> None:
    with pytest.raises(DesignError, match=r"unknown export format 'obj'.*tam-yaml"):
        export_design(four, "obj")


def test_the_hand_layout_has_the_hand_b(four) -> None:
    np.testing.assert_allclose(four.allocation_matrix, FOUR_B, atol=1e-15)


# --- yaml ------------------------------------------------------------------------------------------


def test_yaml_round_trips(four) -> None:
    text = export_design(four, "yaml").decode("utf-8")
    assert loads(text) == four.design


# --- csv -------------------------------------------------------------------------------------------


def _parse_csv(data: bytes) -> tuple[list[str], list[str], np.ndarray]:
    rows = list(csv.reader(io.StringIO(data.decode("utf-8"))))
    header, body = rows[0], rows[1:]
    return header, [r[0] for r in body], np.array([[float(v) for v in r[1:]] for r in body])


def test_csv_parses_back_to_the_hand_b(four) -> None:
    data = export_design(four, "csv")
    assert not data.decode().startswith("#") and "\r" not in data.decode()
    header, dofs, b = _parse_csv(data)
    assert header == ["dof", *NAMES]
    assert dofs == ["surge", "sway", "heave", "roll", "pitch", "yaw"]
    np.testing.assert_allclose(b, FOUR_B, atol=1e-15)
    assert "-0.0" not in data.decode()


def test_csv_quotes_a_name_with_a_comma() -> None:
    design = _design((Thruster("aft, low", (-0.3, 0.0, 0.0), (1.0, 0.0, 0.0), 40.0, 31.0),))
    header, _, b = _parse_csv(export_design(analyze(design), "csv"))
    assert header == ["dof", "aft, low"] and b.shape == (6, 1)


# --- uuv_simulator TAM.yaml --------------------------------------------------------------------------


def test_tam_yaml_is_the_hand_flu_matrix_under_the_tam_key(four) -> None:
    text = export_design(four, "tam-yaml").decode("utf-8")
    data = yaml.safe_load(text)
    # uuv_thruster_manager reads exactly this key, a list of 6 rows with one entry per thruster.
    assert list(data) == ["tam"]
    assert len(data["tam"]) == 6 and all(len(row) == 4 for row in data["tam"])
    np.testing.assert_allclose(np.array(data["tam"]), FOUR_TAM_FLU, atol=1e-15)
    for i, name in enumerate(NAMES):
        assert f"#   {i}: {name} " in text


# --- ArduSub -----------------------------------------------------------------------------------------

_MOTOR_LINE = re.compile(
    r"add_motor_raw_6dof\(AP_MOTORS_MOT_(\d+),((?:\s*-?\d+\.\d+f,){6})\s*(\d+)\);\s*// (.+)"
)


def _parse_snippet(text: str) -> tuple[list[int], np.ndarray, list[int], list[str]]:
    motors, factors, orders, names = [], [], [], []
    for m in _MOTOR_LINE.finditer(text):
        motors.append(int(m.group(1)))
        factors.append([float(v.strip().rstrip("f")) for v in m.group(2).split(",") if v.strip()])
        orders.append(int(m.group(3)))
        names.append(m.group(4).strip())
    return motors, np.array(factors), orders, names


def test_ardusub_factors_are_the_hand_normalised_values(four) -> None:
    f = ardusub_factors(four)
    np.testing.assert_allclose(f.factors, FOUR_ARDUSUB, atol=1e-15)
    np.testing.assert_allclose(f.divisors, [1.0, 0.2, 0.15, 1.0, 1.0, 1.0], atol=1e-15)
    assert f.axes_without_authority == ("roll", "lateral")
    assert f.couplings == ()


def test_ardusub_snippet_and_json_carry_the_same_factors(four) -> None:
    text = export_design(four, "ardusub").decode("utf-8")
    motors, factors, orders, names = _parse_snippet(text)
    assert motors == [1, 2, 3, 4] and orders == [1, 2, 3, 4] and names == list(NAMES)
    np.testing.assert_allclose(factors, FOUR_ARDUSUB, atol=1e-12)
    assert "case SUB_FRAME_CUSTOM:" in text and text.rstrip().endswith("break;")
    assert "No authority on: roll, lateral" in text and "WARNING" not in text

    doc = json.loads(export_design(four, "ardusub-json"))
    assert doc["axes"] == list(ARDUSUB_AXES)
    assert [m["motor"] for m in doc["motors"]] == [1, 2, 3, 4]
    assert [m["thruster"] for m in doc["motors"]] == list(NAMES)
    np.testing.assert_allclose(
        [[m[a] for a in ARDUSUB_AXES] for m in doc["motors"]], FOUR_ARDUSUB, atol=1e-15
    )
    assert doc["divisors"]["pitch"] == pytest.approx(0.2) and doc["divisors"]["yaw"] == pytest.approx(0.15)
    assert doc["decoupled"] is True


def test_ardusub_reproduces_its_own_bluerov2_vectored_frame() -> None:
    # ArduSub's SUB_FRAME_VECTORED table (libraries/AP_Motors/AP_Motors6DOF.cpp), motors 1–6:
    #   roll, pitch, yaw, throttle, forward, lateral
    table = np.array(
        [
            [0, 0, 1, 0, -1, 1],
            [0, 0, -1, 0, -1, -1],
            [0, 0, -1, 0, 1, 1],
            [0, 0, 1, 0, 1, -1],
            [1, 0, 0, -1, 0, 0],
            [-1, 0, 0, -1, 0, 0],
        ],
        dtype=float,
    )
    # The BlueROV2 it describes: four 45° horizontal thrusters at the corners, motor 1 front right,
    # 2 front left, 3 rear right, 4 rear left, with positive thrust (the table's forward/lateral
    # columns give each direction) aft-starboard, aft-port, fore-starboard, fore-port; and two
    # verticals, 5 starboard and 6 port, pushing down (throttle −1, roll ±1).
    design = _design(
        (
            Thruster("m1", (0.2, 0.16, 0.0), (-C45, C45, 0.0), 40.0, 31.0),
            Thruster("m2", (0.2, -0.16, 0.0), (-C45, -C45, 0.0), 40.0, 31.0),
            Thruster("m3", (-0.2, 0.16, 0.0), (C45, C45, 0.0), 40.0, 31.0),
            Thruster("m4", (-0.2, -0.16, 0.0), (C45, -C45, 0.0), 40.0, 31.0),
            Thruster("m5", (0.0, 0.15, -0.1), (0.0, 0.0, 1.0), 40.0, 31.0),
            Thruster("m6", (0.0, -0.15, -0.1), (0.0, 0.0, 1.0), 40.0, 31.0),
        )
    )
    np.testing.assert_allclose(ardusub_factors(analyze(design)).factors, table, atol=1e-12)


def test_ardusub_warns_when_the_mixer_is_coupled() -> None:
    # Surge thrusters 5 cm below the origin: a forward demand also pitches the nose up (M = rz·Fx > 0).
    design = _design(
        (
            Thruster("s", (0.0, 0.15, 0.05), (1.0, 0.0, 0.0), 40.0, 31.0),
            Thruster("p", (0.0, -0.15, 0.05), (1.0, 0.0, 0.0), 40.0, 31.0),
            Thruster("f", (0.2, 0.0, 0.0), (0.0, 0.0, 1.0), 40.0, 31.0, mount="tunnel"),
            Thruster("a", (-0.2, 0.0, 0.0), (0.0, 0.0, 1.0), 40.0, 31.0, mount="tunnel"),
        )
    )
    analysis = analyze(design)
    assert ("forward", "pitch") in ardusub_factors(analysis).couplings
    assert "WARNING: this mixer is coupled" in export_design(analysis, "ardusub").decode()
    assert json.loads(export_design(analysis, "ardusub-json"))["decoupled"] is False


def test_ardusub_refuses_more_motors_than_it_has() -> None:
    thrusters = tuple(Thruster(f"t{i}", (-0.3, 0.0, 0.0), (1.0, 0.0, 0.0), 40.0, 31.0) for i in range(13))
    with pytest.raises(DesignError, match=r"^thrusters: has 13 thrusters.*at most 12"):
        export_design(analyze(_design(thrusters)), "ardusub")


# --- meshes --------------------------------------------------------------------------------------------

# Bounds by hand, FRD: the hull reaches ±(0.26, 0.125, 0.10) (the icosphere has vertices on the axes);
# the surge bodies (radius 0.015 about y = ±0.15) reach y = ±0.165; everything else stays inside the hull's
# box (heave bodies span x = 0.2 ± 0.015 and z = −0.025 … 0.045; surge bodies x = −0.025 … 0.045).
R_M = THRUSTER_BODY_DIAMETER_M / 2
FOUR_BOUNDS_FRD = np.array([[-0.26, -0.15 - R_M, -0.10], [0.26, 0.15 + R_M, 0.10]])
# 32 facets round the body: a face can sit r·(1 − cos(π/32)) = 0.07 mm inside the circle.
FACET_TOL_M = 1e-4


def _gltf_json(data: bytes) -> dict:
    magic, version, _ = struct.unpack("<4sII", data[:12])
    assert magic == b"glTF" and version == 2
    length, kind = struct.unpack("<I4s", data[12:20])
    assert kind == b"JSON"
    return json.loads(data[20 : 20 + length])


def test_thruster_body_is_a_closed_bullet_along_z() -> None:
    body = thruster_body_mesh()
    assert body.is_watertight
    np.testing.assert_allclose(
        body.bounds[:, 2], [-THRUSTER_BODY_LENGTH_M / 2, THRUSTER_BODY_LENGTH_M / 2 + THRUSTER_NOSE_LENGTH_M]
    )
    exact = math.pi * R_M**2 * (THRUSTER_BODY_LENGTH_M + THRUSTER_NOSE_LENGTH_M / 3)
    assert body.volume == pytest.approx(exact, rel=0.01)


def test_glb_has_a_hull_node_and_one_node_per_thruster_with_the_right_bounds(four) -> None:
    data = export_design(four, "glb")
    doc = _gltf_json(data)
    root = next(n for n in doc["nodes"] if n.get("name") == "body_frd")
    # glTF stores matrices column-major; the root turns FRD into glTF's y-up frame.
    np.testing.assert_allclose(np.array(root["matrix"]).reshape(4, 4).T, FRD_TO_GLTF)

    scene = trimesh.load_scene(trimesh.util.wrap_as_stream(data), file_type="glb")
    assert isinstance(scene, trimesh.Scene)
    assert set(scene.graph.nodes_geometry) == {"hull", *(f"thruster_{n}" for n in NAMES)}
    assert scene.metadata["auv_studio"]["units"] == "m"

    # The hull's own geometry is in the body frame, unchanged (float32 in the file).
    hull_geom = scene.geometry[scene.graph["hull"][1]]
    np.testing.assert_allclose(hull_geom.bounds, four.hull.mesh.bounds, atol=1e-6)
    # Each thruster node sits at R·r and its local +z points along R·d.
    rot = FRD_TO_GLTF[:3, :3]
    for t in four.design.thrusters:
        world, _ = scene.graph[f"thruster_{t.name}"]
        np.testing.assert_allclose(world[:3, 3], rot @ t.position_m, atol=1e-7)
        np.testing.assert_allclose(world[:3, 2], rot @ t.direction, atol=1e-7)
    # Whole scene in glTF axes: x_g = −y, y_g = −z, z_g = x.
    lo, hi = FOUR_BOUNDS_FRD
    expected = np.array([[-hi[1], -hi[2], lo[0]], [-lo[1], -lo[2], hi[0]]])
    np.testing.assert_allclose(scene.bounds, expected, atol=FACET_TOL_M)


def test_stl_is_one_mesh_of_hull_and_thrusters_in_the_body_frame(four) -> None:
    mesh = trimesh.load_mesh(trimesh.util.wrap_as_stream(export_design(four, "stl")), file_type="stl")
    assert isinstance(mesh, trimesh.Trimesh)
    hull = four.hull.mesh
    assert mesh.volume >= hull.volume
    # The parts share no vertices, so the volume is the sum of the closed parts' volumes.
    assert mesh.volume == pytest.approx(hull.volume + 4 * thruster_body_mesh().volume, rel=1e-5)
    assert len(mesh.split(only_watertight=False)) == 1 + 4
    np.testing.assert_allclose(mesh.bounds, FOUR_BOUNDS_FRD, atol=FACET_TOL_M)


def test_exports_leave_the_cached_hull_mesh_alone(four) -> None:
    before = four.hull.mesh.vertices.copy()
    kind = four.hull.mesh.visual.kind
    for fmt in ("glb", "stl"):
        export_design(four, fmt)
    np.testing.assert_array_equal(four.hull.mesh.vertices, before)
    assert four.hull.mesh.visual.kind == kind


# --- the default preset -----------------------------------------------------------------------------------


def test_every_format_works_for_the_default_preset(paper) -> None:
    n = len(paper.design.thrusters)
    out = {fmt: export_design(paper, fmt) for fmt in EXPORT_FORMATS}
    assert all(out.values())

    assert loads(out["yaml"].decode()) == paper.design
    _, _, b = _parse_csv(out["csv"])
    np.testing.assert_array_equal(b, paper.allocation_matrix)
    tam = np.array(yaml.safe_load(out["tam-yaml"])["tam"])
    np.testing.assert_array_equal(tam, np.diag([1, -1, -1, 1, -1, -1]) @ paper.allocation_matrix)

    motors, factors, _, names = _parse_snippet(out["ardusub"].decode())
    assert motors == list(range(1, n + 1)) and names == list(paper.design.thruster_names)
    doc = json.loads(out["ardusub-json"])
    assert doc["decoupled"] is True and doc["axes_without_authority"] == []
    full = np.array([[m[a] for a in ARDUSUB_AXES] for m in doc["motors"]])
    np.testing.assert_allclose(factors, full, atol=5e-5)
    # Every axis has a motor at full authority, and the four verticals all give throttle −1 (they push down).
    np.testing.assert_allclose(np.abs(full).max(axis=0), 1.0)
    vertical = [i for i, t in enumerate(paper.design.thrusters) if t.direction == (0.0, 0.0, 1.0)]
    assert len(vertical) == 4 and np.all(full[vertical, 3] == -1.0)

    scene = trimesh.load_scene(trimesh.util.wrap_as_stream(out["glb"]), file_type="glb")
    assert len(scene.graph.nodes_geometry) == 1 + n
    mesh = trimesh.load_mesh(trimesh.util.wrap_as_stream(out["stl"]), file_type="stl")
    assert mesh.volume >= paper.hull.mesh.volume


def test_cli_export_writes_each_format(tmp_path, capsys) -> None:
    # The command line's own entry point, in this process: `python -m studio` in a process of its own is
    # run by many other tests (tests/test_packaging.py: every format from the installed package).
    from studio.cli import EXPORT_FORMATS as CLI_FORMATS
    from studio.cli import main
    from studio.io.exports import EXPORT_FORMATS, EXPORT_SUFFIXES

    assert CLI_FORMATS == EXPORT_FORMATS
    for fmt in ("csv", "tam-yaml", "stl", "sdf", "px4"):
        out = tmp_path / f"v{EXPORT_SUFFIXES[fmt]}"
        assert main(["export", "--to", fmt, "-o", str(out)]) == 0
        assert out.stat().st_size > 100
    capsys.readouterr()
    with pytest.raises(SystemExit) as bad:
        main(["export", "--to", "dxf"])
    assert bad.value.code == 2 and "invalid choice" in capsys.readouterr().err


def test_downloaded_yaml_carries_the_derived_analysis_as_a_comment() -> None:
    from studio.io.design_yaml import loads
    from studio.io.presets import PRESETS_DIR

    a = analyze(load_preset())
    text = export_design(a, "yaml").decode()
    assert "# --- derived" in text and "# rank: 6" in text
    assert loads(text, base_dir=PRESETS_DIR) == a.design  # the derived block is informational only


# --- download names, bundles and what a mesh's volume includes ------------------------------------------------


def test_download_names_are_distinct_per_format_and_follow_the_design_name(paper) -> None:
    import dataclasses
    import zipfile

    from studio.io.exports import export_file_name, export_files
    from studio.ui.panels.export import export_file

    names = {fmt: export_file_name(paper.design.name, fmt) for fmt in EXPORT_FORMATS}
    assert len(set(names.values())) == len(EXPORT_FORMATS)
    assert names["yaml"] == "paper-oval-hover.yaml" and names["tam-yaml"] == "paper-oval-hover.TAM.yaml"
    assert names["sdf"] == "paper-oval-hover.sdf.zip" and names["fossen"] == "paper_oval_hover.py"
    renamed = analyze(dataclasses.replace(paper.design, name="My ROV/2"))
    for fmt in EXPORT_FORMATS:
        name, data = export_file(renamed, fmt)
        assert name == export_file_name("My ROV/2", fmt) and "/" not in name and " " not in name
        assert name.startswith(("My_ROV_2", "my_rov_2"))
        files = export_files(renamed, fmt)
        if name.endswith(".zip"):  # several files: the download is their archive, paths kept
            with zipfile.ZipFile(io.BytesIO(data)) as archive:
                assert archive.namelist() == [n for n, _ in files.files]
                assert all(archive.read(n) == d for n, d in files.files)
        else:
            assert len(files.files) == 1 and data == files.main


def test_meshes_carry_thruster_volumes_and_say_so(paper, four) -> None:
    from studio.io.exports import mesh_volumes

    stl = export_design(paper, "stl")
    assert stl[:80].decode("ascii").startswith("AUV Studio paper-oval-hover: FRD m; thruster vols incl;")
    mesh = trimesh.load_mesh(trimesh.util.wrap_as_stream(stl), file_type="stl")
    # Each thruster body has its design volume, so the mesh's volume is the analysis' displaced volume,
    # short only by the hull mesh's faceting (its facets lie inside the true ellipsoid).
    exact_parts = paper.hull.mesh.volume + sum(t.volume_m3 for t in paper.design.thrusters)
    assert mesh.volume == pytest.approx(exact_parts, rel=1e-5)
    assert mesh.volume == pytest.approx(paper.displaced_volume_m3, rel=3e-3)
    scene = trimesh.load_scene(trimesh.util.wrap_as_stream(export_design(paper, "glb")), file_type="glb")
    meta = scene.metadata["auv_studio"]
    assert meta["thruster_volumes_included"] is True
    assert meta["analysis_displaced_volume_m3"] == pytest.approx(paper.displaced_volume_m3)
    # The hand layout's thrusters have no volume: drawn at nominal size, and the files say they are not included.
    assert not mesh_volumes(four).thruster_volumes_included
    assert b"NOT incl" in export_design(four, "stl")[:80]


def test_cli_export_unpacks_a_several_file_format_into_a_folder(tmp_path, capsys) -> None:
    from studio.cli import main

    out = tmp_path / "gz"
    out.mkdir()
    assert main(["export", "--preset", "torpedo-auv", "--to", "sdf", "-o", str(out)]) == 0
    assert "wrote 3 file(s)" in capsys.readouterr().out
    for name in ("model.sdf", "model.config", "meshes/hull.stl"):
        assert (out / "torpedo-auv" / name).stat().st_size > 100

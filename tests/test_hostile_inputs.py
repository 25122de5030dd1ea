"""Hostile and extreme inputs end in a clear DesignError, never a crash, a stall or a wrong number.

The probe inputs of issue 16 as fixtures: a YAML alias bomb, deep nesting, duplicate keys, numbers beyond
float range, NUL in a path, absurd sizes and distances, a GLB instancing one mesh 20 000 times, an
oversized and a self-intersecting mesh, an uploaded design naming a mesh outside the studio's folder.
"""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
import trimesh
import yaml

from studio.errors import DesignError, shown
from studio.geometry.mesh_io import (
    MAX_MESH_BYTES,
    MAX_MESH_FACES,
    MAX_MESH_INSTANCES,
    mesh_from_bytes,
    winding_numbers,
)
from studio.io.design_yaml import design_from_dict, dumps, loads
from studio.io.presets import load_preset, preset_path
from studio.io.yaml_text import read_yaml
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Thruster

from .export_cases import mesh_bytes

PRESETS = preset_path("paper-oval-hover").parent


def _text(data) -> str:
    class NoAliases(yaml.SafeDumper):
        def ignore_aliases(self, _data) -> bool:
            return True

    return yaml.dump(data, Dumper=NoAliases, sort_keys=False)


def _refused(data, field: str | None = None, words: str = "") -> DesignError:
    with pytest.raises(DesignError) as info:
        loads(_text(data), base_dir=PRESETS)
    if field is not None:
        assert info.value.field == field, str(info.value)
    assert words in str(info.value)
    return info.value


# ---- YAML itself --------------------------------------------------------------------------------------


def test_an_alias_bomb_is_refused_before_it_expands() -> None:
    bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 10)}]\n" for i in range(8)
    )
    assert len(bomb) < 2600  # 10⁹ leaves if expanded
    with pytest.raises(DesignError, match="anchors and aliases"):
        read_yaml(bomb)


def test_deep_nesting_and_duplicate_keys_are_refused() -> None:
    with pytest.raises(DesignError, match="nested deeper"):
        read_yaml("[" * 3000 + "]" * 3000)
    with pytest.raises(DesignError, match="nested deeper"):
        read_yaml("a:\n" + "".join("  " * i + f"k{i}:\n" for i in range(1, 60)) + "  " * 60 + "x: 1\n")
    with pytest.raises(DesignError, match="given twice") as info:
        read_yaml("name: a\nmass: 1\nname: b\n")
    assert "line 3" in str(info.value) and "first at line 1" in str(info.value)


def test_oversized_text_and_nul_are_refused() -> None:
    with pytest.raises(DesignError, match="MiB"):
        read_yaml("x: " + "1" * (2 << 20))
    with pytest.raises(DesignError, match="NUL"):
        read_yaml("name: a\x00b\n")


def test_exponent_numbers_read_as_numbers(paper_data) -> None:
    data = copy.deepcopy(paper_data)
    text = _text(data).replace("max_depth_m: 50.0", "max_depth_m: 5e1")
    assert "5e1" in text
    assert loads(text, base_dir=PRESETS).water.max_depth_m == 50.0
    assert read_yaml("a: 1e3\nb: -2.5E-4\nc: 1_000\n") == {"a": 1000.0, "b": -2.5e-4, "c": 1000}


def test_a_5000_digit_integer_is_one_clear_error_naming_its_key_and_line(paper_data) -> None:
    # Python's int() refuses more than 4,300 digits with a ValueError, which PyYAML let escape.
    text = _text(copy.deepcopy(paper_data)).replace("mass_kg: ", "mass_kg: " + "7" * 5000 + "  # ", 1)
    assert 5000 < len(text) < 10_000
    with pytest.raises(DesignError) as info:
        loads(text, base_dir=PRESETS)
    message = str(info.value)
    assert "'mass_kg'" in message and "5000 characters" in message and "at most 1000" in message
    line = next(i for i, t in enumerate(text.splitlines(), 1) if t.lstrip().startswith("mass_kg:"))
    assert f"line {line}," in message and "\n" not in message and len(message) < 200
    with pytest.raises(DesignError, match="5000 characters"):
        read_yaml("- " + "1" * 5000)


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1:30", "1:30"),  # YAML 1.1: the sexagesimal 90
        ("-1:30:00", "-1:30:00"),
        ("017", 17),  # YAML 1.1: octal 15
        ("0o17", 15),
        ("0x1F", 31),
        ("0b101", "0b101"),  # YAML 1.1: 5
        ("yes", "yes"),  # YAML 1.1: True
        ("off", "off"),
        ("true", True),
        ("False", False),
        ("2024-01-02", "2024-01-02"),  # YAML 1.1: a date
        ("1_000", 1000),
        ("1e3", 1000.0),
        (".5", 0.5),
        ("-.inf", float("-inf")),
        ("~", None),
        ("null", None),
    ],
)
def test_plain_numbers_are_read_as_yaml_1_2_reads_them(text, value) -> None:
    got = read_yaml(f"x: {text}\n")["x"]
    assert got == value and type(got) is type(value)


def test_a_sexagesimal_angle_in_a_design_is_refused_as_text(paper_data) -> None:
    text = _text(copy.deepcopy(paper_data)).replace("max_depth_m: 50.0", "max_depth_m: 1:30")
    assert "1:30" in text
    with pytest.raises(DesignError) as info:
        loads(text, base_dir=PRESETS)
    assert "max_depth_m" in info.value.field and "'1:30'" in str(info.value)


def test_explicit_non_core_tags_and_merge_keys_are_not_read() -> None:
    with pytest.raises(DesignError, match="tag"):
        read_yaml("x: !!binary aGk=\n")
    with pytest.raises(DesignError, match="not an integer"):
        read_yaml("x: !!int abc\n")
    assert read_yaml("<<: {a: 1}\n") == {"<<": {"a": 1}}


def test_errors_never_show_a_huge_value_whole() -> None:
    assert len(shown(list(range(10**6)))) < 200
    assert len(shown("x" * 100_000)) < 200
    err = _refused_value(["z"] * 100_000)
    assert len(str(err)) < 400


def _refused_value(value) -> DesignError:
    data = yaml.safe_load(preset_path("paper-oval-hover").read_text())
    data["thrusters"][0]["position_m"] = value
    with pytest.raises(DesignError) as info:
        design_from_dict(data, base_dir=PRESETS)
    return info.value


# ---- extreme values -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("edit", "field", "words"),
    [
        (lambda d: d["mass"].update(mass_kg=10**400), "mass.mass_kg", "too large"),
        (lambda d: d["hull"].update(length_m=1e300), "hull.length_m", "at most"),
        (
            lambda d: d["mass"]["components"][0].update(position_m=[1e12, 0.0, 0.0]),
            "mass.components[0].position_m[0]",
            "at most",
        ),
        (
            lambda d: d.update(analysis={"reference_length_m": 1e-300}),
            "analysis.reference_length_m",
            "at least",
        ),
        (lambda d: d["water"].update(gravity_m_s2=1e-9), "water.gravity_m_s2", "at least"),
        (lambda d: d["water"].update(current_ned_m_s=[1e6, 0.0, 0.0]), "water.current_ned_m_s[0]", "at most"),
        (lambda d: d["thrusters"][0].update(max_forward_n=1e12), "thrusters[0].max_forward_n", "at most"),
        (
            lambda d: d["thrusters"][0].update(time_constant_s=1e-9),
            "thrusters[0].time_constant_s",
            "at least",
        ),
        (lambda d: d["thrusters"][0].update(name="a/b"), "thrusters[0].name", "'/'"),
        (lambda d: d["thrusters"][0].update(name="x" * 10_000), "thrusters[0].name", "at most 64"),
        (lambda d: d.update(name="two\nlines"), "name", "one line"),
        (
            lambda d: d["hull"].update(
                shape="mesh",
                file="a\x00b.stl",
                scale_m_per_unit=1.0,
                length_m=None,
                width_m=None,
                height_m=None,
            ),
            "hull.file",
            "NUL",
        ),
    ],
)
def test_extreme_values_are_design_errors(paper_data, edit, field, words) -> None:
    data = copy.deepcopy(paper_data)
    edit(data)
    for key in [k for k, v in data["hull"].items() if v is None]:
        del data["hull"][key]
    _refused(data, field, words)


def test_a_tiny_cylinder_is_refused(paper_data) -> None:
    data = copy.deepcopy(paper_data)
    data["hull"] = {"shape": "cylinder", "length_m": 1e-30, "diameter_m": 1e-30, "ends": "flat"}
    _refused(data, "hull.length_m", "at least 0.01 m")


def test_huge_direction_components_are_normalised_not_misreported() -> None:
    t = Thruster("t", (0.0, 0.0, 0.0), (1e200, 1e200, 0.0), 10.0, 5.0)
    assert t.direction == pytest.approx((math.sqrt(0.5), math.sqrt(0.5), 0.0))


# ---- meshes -------------------------------------------------------------------------------------------


#: Scene nodes placing one box in the instancing test: far more than the MAX_MESH_INSTANCES (256) a hull may
#: place, and 24 000 faces if built, under MAX_MESH_FACES, so only the instance count can refuse it. (20 000
#: showed the same and took ten times as long to write and read back.)
INSTANCES = 2_000


def test_a_glb_instancing_one_mesh_thousands_of_times_is_refused_before_it_is_built() -> None:
    assert INSTANCES > 4 * MAX_MESH_INSTANCES
    # One box, placed by INSTANCES scene nodes that all name it. (Scene.add_geometry per copy would store
    # renamed copies of the box, in time quadratic in their number: 80 s to build the file at 20 000.)
    scene = trimesh.Scene()
    scene.add_geometry(trimesh.creation.box(extents=(0.01, 0.01, 0.01)), geom_name="box", node_name="n0")
    for i in range(1, INSTANCES):
        scene.graph.update(
            frame_to=f"n{i}",
            frame_from=scene.graph.base_frame,
            matrix=trimesh.transformations.translation_matrix([0.02 * i, 0.0, 0.0]),
            geometry="box",
        )
    assert len(scene.geometry) == 1 and len(scene.graph.nodes_geometry) == INSTANCES
    assert INSTANCES * len(scene.geometry["box"].faces) < MAX_MESH_FACES
    data = mesh_bytes(scene, "glb")
    assert len(data) < 6 * 2**20  # small on disk; INSTANCES placed copies if built
    with pytest.raises(DesignError, match=f"{INSTANCES} mesh instances"):
        mesh_from_bytes(data, file_type="glb", scale_m_per_unit=1.0, field="hull.file")


def test_an_oversized_mesh_file_is_refused_unread() -> None:
    with pytest.raises(DesignError, match="MiB"):
        mesh_from_bytes(
            b"\0" * (MAX_MESH_BYTES + 1), file_type="stl", scale_m_per_unit=1.0, field="hull.file"
        )


def test_a_self_intersecting_mesh_is_refused() -> None:
    sphere = trimesh.creation.icosphere(3, radius=0.2)
    v = sphere.vertices.copy()
    v[v[:, 0] > 0.1, 0] -= 0.35  # fold the front cap through the body: closed, one body, wrong volume
    folded = trimesh.Trimesh(v, sphere.faces, process=False)
    assert folded.is_watertight and folded.body_count == 1
    with pytest.raises(DesignError, match="intersects itself"):
        mesh_from_bytes(mesh_bytes(folded, "stl"), file_type="stl", scale_m_per_unit=1.0, field="hull.file")


def test_winding_numbers_are_one_inside_and_zero_outside() -> None:
    sphere = trimesh.creation.icosphere(4, radius=1.0)
    w = winding_numbers(
        sphere, np.array([[0.0, 0.0, 0.0], [0.5, 0.2, -0.3], [2.0, 0.0, 0.0], [0.0, -3.0, 1.0]])
    )
    np.testing.assert_allclose(w, [1.0, 1.0, 0.0, 0.0], atol=1e-9)


def test_a_mesh_changed_on_disk_is_read_again(tmp_path, paper_data) -> None:
    path = tmp_path / "hull.stl"
    path.write_bytes(trimesh.creation.icosphere(3, radius=0.3).export(file_type="stl"))
    data = copy.deepcopy(paper_data)
    data["hull"] = {"shape": "mesh", "file": str(path), "scale_m_per_unit": 1.0}
    first = analyze(design_from_dict(data, base_dir=tmp_path)).hull.volume_m3
    path.write_bytes(trimesh.creation.icosphere(3, radius=0.32).export(file_type="stl"))
    second = analyze(design_from_dict(data, base_dir=tmp_path)).hull.volume_m3
    assert second == pytest.approx(first * (0.32 / 0.3) ** 3, rel=1e-5)  # STL stores float32


def test_an_uploaded_design_may_only_name_meshes_in_the_studio_folder(tmp_path, paper_data) -> None:
    inside = tmp_path / "meshes"
    inside.mkdir()
    real = tmp_path / "secret.stl"
    real.write_bytes(trimesh.creation.icosphere(2, radius=0.3).export(file_type="stl"))
    messages = []
    for name in (str(real), "../secret.stl", "/no/such/file.stl", "meshes/../secret.stl"):
        data = copy.deepcopy(paper_data)
        data["hull"] = {"shape": "mesh", "file": name, "scale_m_per_unit": 1.0}
        with pytest.raises(DesignError) as info:
            loads(_text(data), base_dir=tmp_path, mesh_root=inside)
        assert info.value.field == "hull.file"
        messages.append(info.value.problem)
    assert len(set(messages)) == 1  # existing or not, the same words: no probing of the disk


# ---- JSON ---------------------------------------------------------------------------------------------


def test_analysis_json_is_strict_json() -> None:
    from studio.cli import _json_safe

    a = analyze(load_preset("vectored-6-rov"))  # rank 5: an infinite condition number
    assert not math.isfinite(a.allocation.condition_number)
    json.dumps(_json_safe(a.to_dict()), allow_nan=False)


def test_written_designs_read_back_exactly_and_carry_no_aliases() -> None:
    for name in ("paper-oval-hover", "vectored-8-heavy-rov", "torpedo-auv"):
        design = load_preset(name)
        text = dumps(design, base_dir=PRESETS)
        assert "&" not in text.split("# --- derived")[0].replace("— ", "")  # no anchors
        assert loads(text, base_dir=PRESETS) == design
        assert "position_m: [" in text  # vectors inline, as the presets write them

"""Hulls from CAD: a STEP file opens as a mesh hull through trimesh's STEP reader (cascadio, OpenCASCADE),
with the same checks and bounds as any mesh; other CAD formats get a clear refusal."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from studio.errors import DesignError
from studio.geometry import load_hull_mesh, mesh_from_bytes, mesh_io
from studio.io.design_yaml import loads
from studio.vehicle.analysis import analyze

from .step_files import faceted_step_bytes

MESHES = Path(__file__).resolve().parents[1] / "meshes"
needs_cascadio = pytest.mark.skipif(
    importlib.util.find_spec("cascadio") is None, reason='needs the cad extra (pip install "auv-studio[cad]")'
)


def _oval_mm() -> trimesh.Trimesh:
    """The shipped paper oval, in millimetres as a CAD tool would write it."""
    mesh = trimesh.load_mesh(MESHES / "paper-oval.stl")
    mesh.apply_scale(1000.0)
    return mesh


@needs_cascadio
def test_a_step_hull_in_millimetres_is_the_same_solid_in_metres() -> None:
    oval = _oval_mm()
    hull = mesh_from_bytes(
        faceted_step_bytes(oval), file_type=".STEP", scale_m_per_unit=1.0, field="hull.file"
    )
    assert hull.is_watertight and hull.is_winding_consistent
    assert hull.volume == pytest.approx(oval.volume * 1e-9, rel=1e-9)
    np.testing.assert_allclose(hull.center_mass, np.asarray(oval.center_mass) * 1e-3, atol=1e-9)
    np.testing.assert_allclose(hull.extents, np.asarray(oval.extents) * 1e-3, rtol=1e-9)


@needs_cascadio
def test_a_design_with_a_step_hull_analyses_like_the_same_stl(paper_data, tmp_path) -> None:
    (tmp_path / "hull.stp").write_bytes(faceted_step_bytes(_oval_mm()))
    stl = trimesh.load_mesh(MESHES / "paper-oval.stl")

    def design(file_name: str):
        data = dict(paper_data)
        data["hull"] = {
            "shape": "mesh",
            "file": file_name,
            "scale_m_per_unit": 1.0,
            "centre_m": [0.0, 0.0, 0.0],
        }
        return loads(yaml.safe_dump(data), base_dir=tmp_path, check=False)

    stl.export(tmp_path / "hull.stl")
    from_step, from_stl = analyze(design("hull.stp")), analyze(design("hull.stl"))
    assert from_step.hull.volume_m3 == pytest.approx(from_stl.hull.volume_m3, rel=1e-9)
    np.testing.assert_allclose(from_step.centre_of_buoyancy_m, from_stl.centre_of_buoyancy_m, atol=1e-9)


@needs_cascadio
def test_a_step_file_keeps_the_mesh_checks_and_names_its_unit() -> None:
    box = trimesh.creation.box(extents=(300.0, 200.0, 100.0))
    open_box = box.copy()
    open_box.update_faces(np.arange(len(box.faces)) != 0)
    with pytest.raises(DesignError, match="not watertight"):
        mesh_from_bytes(
            faceted_step_bytes(open_box), file_type="step", scale_m_per_unit=1.0, field="hull.file"
        )
    with pytest.raises(DesignError, match="states its own length unit") as err:
        mesh_from_bytes(faceted_step_bytes(box), file_type="stp", scale_m_per_unit=0.001, field="hull.file")
    assert err.value.field == "hull.file"
    with pytest.raises(DesignError, match="could not be read as STEP"):
        mesh_from_bytes(
            b"ISO-10303-21;\nnot a step file\n", file_type="step", scale_m_per_unit=1.0, field="hull.file"
        )


@needs_cascadio
def test_a_step_file_beyond_its_bound_is_refused_before_it_is_tessellated(monkeypatch) -> None:
    monkeypatch.setattr(mesh_io, "MAX_STEP_BYTES", 1024)
    data = faceted_step_bytes(trimesh.creation.box(extents=(300.0, 200.0, 100.0)))
    with pytest.raises(DesignError, match="a STEP hull may be at most"):
        mesh_from_bytes(data, file_type="step", scale_m_per_unit=1.0, field="hull.file")


@pytest.mark.parametrize("suffix", ["iges", ".IGS", "sldprt", "x_t", "3dm"])
def test_other_cad_formats_are_refused_with_what_to_export(suffix: str, tmp_path) -> None:
    with pytest.raises(DesignError, match="export the hull from your CAD tool as STEP") as err:
        mesh_from_bytes(b"anything", file_type=suffix, scale_m_per_unit=1.0, field="hull.file")
    assert err.value.field == "hull.file"
    path = tmp_path / f"hull.{suffix.lstrip('.')}"
    path.write_bytes(b"anything")
    with pytest.raises(DesignError, match="does not read"):
        load_hull_mesh(path, scale_m_per_unit=1.0, field="hull.file")


def test_without_the_cad_extra_a_step_file_says_how_to_get_it(monkeypatch) -> None:
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "cascadio" else real(name, *a)
    )
    with pytest.raises(DesignError, match=r'pip install "auv-studio\[cad\]"'):
        mesh_from_bytes(b"ISO-10303-21;", file_type="step", scale_m_per_unit=1.0, field="hull.file")


@needs_cascadio
def test_a_hand_written_b_rep_cylinder_opens_with_its_closed_form_volume_and_centre() -> None:
    """tests/data/cylinder-hull.step is a true B-rep (a cylindrical face and two planes, not facets), so
    OpenCASCADE tessellates its curved side: volume π r² L and centre at the origin within that tessellation."""
    data = (Path(__file__).resolve().parent / "data" / "cylinder-hull.step").read_bytes()
    hull = mesh_from_bytes(data, file_type="step", scale_m_per_unit=1.0, field="hull.file")
    radius_m, length_m = 0.1, 0.5
    assert hull.is_watertight and hull.is_winding_consistent
    assert hull.volume == pytest.approx(np.pi * radius_m**2 * length_m, rel=1e-3)
    # Its axis is the body x axis (the file's x), the STEP placement applied, not a glTF y-up turn.
    np.testing.assert_allclose(hull.bounds, [[-0.25, -0.1, -0.1], [0.25, 0.1, 0.1]], atol=1e-4)
    np.testing.assert_allclose(hull.center_mass, 0.0, atol=1e-6)

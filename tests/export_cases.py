"""The designs every export is checked on: each shipped preset, and a mesh hull (the paper's oval as an
STL, moved off the body origin) for the paths that only a mesh takes (mesh collisions, re-centring) —
plus ``JET_CASE``, a design whose jets are obstructed on purpose, for the exports' thrust limits."""

from __future__ import annotations

import dataclasses
import functools
import importlib.util
import xml.etree.ElementTree as ET
from pathlib import Path
from types import ModuleType

import trimesh

from studio.io.exports import export_files
from studio.io.presets import load_preset, preset_names
from studio.vehicle.analysis import Analysis, analyze
from studio.vehicle.design import Hull

ROOT = Path(__file__).resolve().parent.parent
MESH_CASE = "mesh-hull-oval"
#: Every case: the shipped presets, then the mesh hull.
CASES = (*preset_names(), MESH_CASE)
#: The paper's oval with its two top verticals turned to push up from just above the hull, so that their
#: forward jets strike it: the analysis cuts limits there whatever the shipped presets do.
JET_CASE = "obstructed-jets-oval"


def _obstructed_jets() -> Analysis:
    design = load_preset("paper-oval-hover")
    semi_axes = design.hull.semi_axes_m
    assert semi_axes is not None
    top = -(semi_axes[2] + 0.03)  # 30 mm above the hull's crown (z down)
    thrusters = list(design.thrusters)
    for k, x in ((4, 0.12), (5, -0.12)):
        thrusters[k] = dataclasses.replace(thrusters[k], position_m=(x, 0.0, top), direction=(0.0, 0.0, -1.0))
    return analyze(dataclasses.replace(design, name=JET_CASE, thrusters=tuple(thrusters)))


@functools.cache
def case_analysis(name: str) -> Analysis:
    """Return the analysis of case ``name`` (a shipped preset, ``MESH_CASE`` or ``JET_CASE``)."""
    if name == JET_CASE:
        return _obstructed_jets()
    if name != MESH_CASE:
        return analyze(load_preset(name))
    design = load_preset("paper-oval-hover")
    hull = Hull(
        shape="mesh",
        file=str(ROOT / "meshes" / "paper-oval.stl"),
        scale_m_per_unit=1.0,
        centre_m=(0.01, 0.0, 0.004),
    )
    return analyze(dataclasses.replace(design, name=MESH_CASE, hull=hull))


def write_export(analysis: Analysis, fmt: str, folder: Path) -> dict[str, Path]:
    """Write the format's files under ``folder``; return relative name → path."""
    out = {}
    for name, data in export_files(analysis, fmt).files:
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
        out[name] = path
    return out


def load_module(path: Path, name: str) -> ModuleType:
    """Import the Python file ``path`` (an export's companion module) as module ``name``."""
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"{path} is not an importable Python file")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def xml_child(element: ET.Element, path: str) -> ET.Element:
    """Return the element at ``path`` under ``element``; a missing one fails the test, naming it."""
    found = element.find(path)
    if found is None:
        raise AssertionError(f"<{element.tag}> has no {path}")
    return found


def xml_text(element: ET.Element, path: str) -> str:
    """Return the text at ``path`` under ``element``; a missing one fails the test, naming it."""
    text = element.findtext(path)
    if text is None:
        raise AssertionError(f"<{element.tag}> has no {path} text")
    return text


def mesh_bytes(mesh: trimesh.Trimesh | trimesh.Scene, file_type: str) -> bytes:
    """Return trimesh's export of ``mesh`` as bytes (it returns text for the text formats)."""
    data = mesh.export(file_type=file_type)
    if isinstance(data, str):
        return data.encode("utf-8")
    if not isinstance(data, bytes):
        raise TypeError(f"trimesh exported {file_type} as {type(data).__name__}")
    return data

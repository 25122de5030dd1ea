"""Every export format by name: what it is for, the file a download writes, and its writer.

``export_files(analysis, fmt)`` returns the format's files (``ExportFiles``); ``export_design`` returns
the bytes a download or ``auv-studio export -o FILE`` writes — the file itself for a one-file format, a
zip archive of the files (their relative paths kept) for a format its consumer reads as several.
Every format that carries thrust limits writes the analysis's (jet shares included, ``limits``);
``bollard_limits=True`` writes the catalog's bollard limits instead.
``export_file_name(design_name, fmt)`` is that download's name: distinct for every format, from the
design's name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from studio.errors import DesignError
from studio.io.exports.allocation_csv import allocation_csv
from studio.io.exports.ardusub import ardusub_json, ardusub_snippet
from studio.io.exports.bundle import ExportFiles, file_stem, zip_bytes
from studio.io.exports.design_file import design_yaml
from studio.io.exports.fossen import fossen_module, module_name
from studio.io.exports.limits import ExportLimits, export_limits
from studio.io.exports.meshes import vehicle_glb, vehicle_stl
from studio.io.exports.mjcf import mjcf_model
from studio.io.exports.px4 import px4_params
from studio.io.exports.ros2 import auv_controllers_yaml
from studio.io.exports.sdf import sdf_model
from studio.io.exports.urdf import urdf_model
from studio.io.exports.uuv import uuv_tam_yaml, uuv_thruster_manager_yaml
from studio.vehicle.analysis import Analysis

__all__ = [
    "EXPORT_FORMATS",
    "EXPORT_SUFFIXES",
    "FORMATS",
    "LIMIT_FORMATS",
    "ExportFormat",
    "ExportOptions",
    "export_design",
    "export_file_name",
    "export_files",
]


@dataclass(frozen=True)
class ExportOptions:
    """What a writer is told besides the analysis: the output's folder and the limits to write."""

    base_dir: Path | None
    """The output file's folder; matters for ``yaml`` only (a mesh hull's path is written relative to it)."""
    limits: ExportLimits


@dataclass(frozen=True)
class ExportFormat:
    """One format: its name, a line saying what it is for, the download's name tail, and its writer."""

    name: str
    help: str
    suffix: str
    """What follows the design's file stem in the download's name (``.TAM.yaml``, ``.sdf.zip``)."""
    write: Callable[[Analysis, ExportOptions], ExportFiles]
    """(analysis, options) → files."""
    limits: bool = False
    """Whether the format carries thrust limits (docs/exports.md says which, per format)."""


Writer = Callable[[Analysis, ExportOptions], ExportFiles]


def _one(name_tail: str, writer: Callable[[Analysis], bytes]) -> Writer:
    def write(analysis: Analysis, _options: ExportOptions) -> ExportFiles:
        return ExportFiles(((file_stem(analysis.design.name) + name_tail, writer(analysis)),))

    return write


def _one_limited(name_tail: str, writer: Callable[..., bytes]) -> Writer:
    def write(analysis: Analysis, options: ExportOptions) -> ExportFiles:
        data = writer(analysis, limits=options.limits)
        return ExportFiles(((file_stem(analysis.design.name) + name_tail, data),))

    return write


def _yaml(analysis: Analysis, options: ExportOptions) -> ExportFiles:
    return ExportFiles(
        ((file_stem(analysis.design.name) + ".yaml", design_yaml(analysis, base_dir=options.base_dir)),)
    )


def _fossen(analysis: Analysis, options: ExportOptions) -> ExportFiles:
    data = fossen_module(analysis, limits=options.limits)
    return ExportFiles(((module_name(analysis.design.name) + ".py", data),))


def _many_limited(writer: Callable[..., ExportFiles]) -> Writer:
    return lambda analysis, options: writer(analysis, limits=options.limits)


#: Every format, in the order the CLI and the studio list them.
FORMATS: tuple[ExportFormat, ...] = (
    ExportFormat("yaml", "the design file (loads back into the studio)", ".yaml", _yaml),
    ExportFormat(
        "csv",
        "allocation matrix B, body frame FRD",
        ".allocation.csv",
        _one(".allocation.csv", allocation_csv),
    ),
    ExportFormat(
        "tam-yaml",
        "uuv_simulator thruster manager TAM.yaml (FLU frame)",
        ".TAM.yaml",
        _one_limited(".TAM.yaml", uuv_tam_yaml),
    ),
    ExportFormat(
        "thruster-manager",
        "uuv_simulator thruster_manager.yaml: limits and thrust curves (beside TAM.yaml)",
        ".thruster_manager.yaml",
        _one_limited(".thruster_manager.yaml", uuv_thruster_manager_yaml),
        limits=True,
    ),
    ExportFormat(
        "ardusub",
        "ArduSub add_motor_raw_6dof factors (C++ snippet)",
        ".ardusub.cpp",
        _one_limited(".ardusub.cpp", ardusub_snippet),
    ),
    ExportFormat(
        "ardusub-json",
        "ArduSub motor factors, couplings and leakage as JSON",
        ".ardusub.json",
        _one_limited(".ardusub.json", ardusub_json),
        limits=True,
    ),
    ExportFormat("glb", "vehicle mesh, hull + thrusters (glTF binary)", ".glb", _one(".glb", vehicle_glb)),
    ExportFormat("stl", "vehicle mesh as one STL, metres", ".stl", _one(".stl", vehicle_stl)),
    ExportFormat(
        "sdf",
        "gz-sim (Harmonic) model folder: SDF, model.config, hull mesh (zip)",
        ".sdf.zip",
        _many_limited(sdf_model),
        limits=True,
    ),
    ExportFormat(
        "urdf",
        "uuv_simulator / DAVE URDF with its hull mesh (zip)",
        ".urdf.zip",
        _many_limited(urdf_model),
        limits=True,
    ),
    ExportFormat(
        "mjcf",
        "MuJoCo model + auv_studio_hydro.py passive callback (zip)",
        ".mjcf.zip",
        _many_limited(mjcf_model),
        limits=True,
    ),
    ExportFormat(
        "ros2",
        "auv_controllers (ROS 2) parameters: TAM (FLU), chained thrust-curve controllers and limits",
        ".auv_controllers.yaml",
        _one_limited(".auv_controllers.yaml", auv_controllers_yaml),
        limits=True,
    ),
    ExportFormat(
        "px4",
        "PX4 control allocation CA_ROTOR* parameters (QGC .params)",
        ".px4.params",
        _one_limited(".px4.params", px4_params),
        limits=True,
    ),
    ExportFormat(
        "fossen",
        "PythonVehicleSimulator vehicle class (Python, runs in its mainLoop)",
        ".py",
        _fossen,
        limits=True,
    ),
)
_BY_NAME = {f.name: f for f in FORMATS}
#: The format names, in order.
EXPORT_FORMATS: tuple[str, ...] = tuple(f.name for f in FORMATS)
#: What each format's download name ends with, after the design's file stem.
EXPORT_SUFFIXES: dict[str, str] = {f.name: f.suffix for f in FORMATS}
#: The formats that write thrust limits (the analysis's by default, the bollard ones on request).
LIMIT_FORMATS: tuple[str, ...] = tuple(f.name for f in FORMATS if f.limits)


def _format(fmt: str) -> ExportFormat:
    try:
        return _BY_NAME[fmt]
    except KeyError:
        raise DesignError(
            "format", f"unknown export format {fmt!r}; known: {', '.join(EXPORT_FORMATS)}"
        ) from None


def export_files(
    analysis: Analysis, fmt: str, *, base_dir: str | Path | None = None, bollard_limits: bool = False
) -> ExportFiles:
    """Return the files of ``analysis``'s design in format ``fmt``; DesignError for an unknown format or
    a design the target cannot take. Limits are the analysis's unless ``bollard_limits``."""
    options = ExportOptions(
        base_dir=None if base_dir is None else Path(base_dir),
        limits=export_limits(analysis, bollard=bollard_limits),
    )
    return _format(fmt).write(analysis, options)


def export_design(
    analysis: Analysis, fmt: str, *, base_dir: str | Path | None = None, bollard_limits: bool = False
) -> bytes:
    """Return what a download of ``fmt`` holds: the one file, or a zip of several.

    ``base_dir`` only matters for ``yaml``: a mesh hull's file is then written relative to it (pass the
    output file's folder). ``bollard_limits`` writes the catalog's bollard limits instead of the
    analysis's (jet shares included).
    """
    files = export_files(analysis, fmt, base_dir=base_dir, bollard_limits=bollard_limits)
    return (
        files.main if len(files.files) == 1 and not _format(fmt).suffix.endswith(".zip") else zip_bytes(files)
    )


def export_file_name(design_name: str, fmt: str) -> str:
    """Return the download's file name for ``fmt``: the design's file stem and the format's tail."""
    if fmt == "fossen":
        return module_name(design_name) + ".py"
    return file_stem(design_name) + _format(fmt).suffix

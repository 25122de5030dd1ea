"""Every export that carries thrust limits carries the analysis's (jet shares included) by default and the
catalog's bollard limits with ``bollard_limits``: each file is read back the way its consumer reads it and
its limits compared with ``Analysis.thrust_max_n`` / ``thrust_min_n`` (or ``bollard_thrust_*``), for every
case and for a design whose jets are obstructed on purpose (``JET_CASE``)."""

from __future__ import annotations

import io
import json
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml

from studio.cli import main
from studio.io.exports import export_design, export_files
from studio.io.exports.fossen import class_name
from studio.io.exports.registry import LIMIT_FORMATS
from studio.vehicle.analysis import Analysis

from .export_cases import CASES, JET_CASE, case_analysis

Limits = tuple[np.ndarray, np.ndarray | None]
"""(forward (N,), reverse magnitudes (N,) — None where the format carries only whether a motor reverses)."""


def _xml(files: dict[str, bytes], suffix: str) -> ET.Element:
    (data,) = [d for name, d in files.items() if name.endswith(suffix)]
    return ET.fromstring(data)


def _sdf(files: dict[str, bytes], _analysis: Analysis) -> Limits:
    model = _xml(files, "model.sdf").find("model")
    assert model is not None
    plugins = [p for p in model.findall("plugin") if p.get("name") == "gz::sim::systems::Thruster"]
    fwd = [float(p.findtext("max_thrust_cmd") or "nan") for p in plugins]
    rev = [-float(p.findtext("min_thrust_cmd") or "nan") for p in plugins]
    return np.array(fwd), np.array(rev)


def _urdf(files: dict[str, bytes], _analysis: Analysis) -> Limits:
    # uuv's LinearInterp: thrust = interp(command, inputValues, outputValues); full reverse and forward.
    curves = []
    for conversion in _xml(files, ".urdf").iter("conversion"):
        x = [float(v) for v in (conversion.findtext("inputValues") or "").split()]
        y = [float(v) for v in (conversion.findtext("outputValues") or "").split()]
        curves.append((np.interp(1.0, x, y), -np.interp(-1.0, x, y)))
    return np.array([c[0] for c in curves]), np.array([c[1] for c in curves])


def _mjcf(files: dict[str, bytes], _analysis: Analysis) -> Limits:
    root = _xml(files, ".xml")
    ranges = [[float(v) for v in (g.get("ctrlrange") or "").split()] for g in root.iter("general")]
    return np.array([r[1] for r in ranges]), np.array([-r[0] for r in ranges])


def _ros2(files: dict[str, bytes], analysis: Analysis) -> Limits:
    doc = yaml.safe_load(next(iter(files.values())))
    params = [
        doc[f"thruster_{i}_controller"]["ros__parameters"] for i in range(len(analysis.design.thrusters))
    ]
    return np.array([p["max_thrust"] for p in params]), np.array([-p["min_thrust"] for p in params])


def _px4(files: dict[str, bytes], analysis: Analysis) -> Limits:
    values = {}
    for line in next(iter(files.values())).decode().splitlines():
        if line and not line.startswith("#"):
            _, _, name, value, _ = line.split("\t")
            values[name] = float(value)
    n = len(analysis.design.thrusters)
    reversible = int(values["CA_R_REV"])
    fwd = np.array([values[f"CA_ROTOR{i}_CT"] for i in range(n)])
    assert [bool(reversible >> i & 1) for i in range(n)] == list(-analysis.thrust_min_n > 0.0)
    return fwd, None


def _thruster_manager(files: dict[str, bytes], _analysis: Analysis) -> Limits:
    config = yaml.safe_load(next(iter(files.values())))["thruster_manager"]
    # thruster_custom.py: command = numpy.interp(thrust, output, input); the thrust at ±1 is the limit.
    curves = [
        (np.interp(1.0, p["input"], p["output"]), -np.interp(-1.0, p["input"], p["output"]))
        for p in config["conversion_fcn_params"]
    ]
    fwd = np.array([c[0] for c in curves])
    np.testing.assert_array_equal(config["max_thrust"], fwd)
    return fwd, np.array([c[1] for c in curves])


def _ardusub_json(files: dict[str, bytes], _analysis: Analysis) -> Limits:
    limits = json.loads(next(iter(files.values())))["thrust_limits_n"]
    return np.array(limits["forward"]), np.array(limits["reverse"])


def _fossen(files: dict[str, bytes], analysis: Analysis) -> Limits:
    namespace: dict = {}
    exec(compile(next(iter(files.values())), "vehicle.py", "exec"), namespace)
    vehicle = namespace[class_name(analysis.design.name)]()
    return np.asarray(vehicle.u_max), -np.asarray(vehicle.u_min)


READERS: dict[str, Callable[[dict[str, bytes], Analysis], Limits]] = {
    "sdf": _sdf,
    "urdf": _urdf,
    "mjcf": _mjcf,
    "ros2": _ros2,
    "px4": _px4,
    "thruster-manager": _thruster_manager,
    "ardusub-json": _ardusub_json,
    "fossen": _fossen,
}


def test_every_format_that_carries_limits_has_a_reader_here() -> None:
    assert set(READERS) == set(LIMIT_FORMATS)


def test_the_jet_case_has_limits_the_jets_cut() -> None:
    # Without a cut the test below could not tell the analysis's limits from the bollard ones.
    a = case_analysis(JET_CASE)
    assert (a.thrust_max_n < a.bollard_thrust_max_n - 1.0).sum() >= 2


def _check(analysis: Analysis, fmt: str, *, bollard: bool) -> None:
    files = dict(export_files(analysis, fmt, bollard_limits=bollard).files)
    fwd, rev = READERS[fmt](files, analysis)
    want_fwd = analysis.bollard_thrust_max_n if bollard else analysis.thrust_max_n
    want_rev = -(analysis.bollard_thrust_min_n if bollard else analysis.thrust_min_n)
    rtol = 1e-8 if fmt == "px4" else 0.0  # QGC's REAL32 with 9 digits; every other format is exact
    np.testing.assert_allclose(fwd, want_fwd, rtol=rtol, atol=0.0, err_msg=f"{fmt} forward")
    if rev is not None:
        np.testing.assert_allclose(rev, want_rev, rtol=rtol, atol=0.0, err_msg=f"{fmt} reverse")


@pytest.mark.parametrize("fmt", LIMIT_FORMATS)
@pytest.mark.parametrize("case", [*CASES, JET_CASE])
def test_exported_limits_are_the_analysis_limits(case: str, fmt: str) -> None:
    _check(case_analysis(case), fmt, bollard=False)


@pytest.mark.parametrize("fmt", LIMIT_FORMATS)
def test_bollard_limits_on_request(fmt: str) -> None:
    analysis = case_analysis(JET_CASE)
    _check(analysis, fmt, bollard=True)
    assert export_design(analysis, fmt) != export_design(analysis, fmt, bollard_limits=True)


def test_the_cli_writes_the_bollard_limits_with_its_flag(tmp_path: Path) -> None:
    analysis = case_analysis(JET_CASE)
    design_file = tmp_path / "jets.yaml"
    design_file.write_bytes(export_design(analysis, "yaml"))
    forward = {}
    for flag in ((), ("--bollard-limits",)):
        out = tmp_path / f"out{len(flag)}.sdf.zip"
        assert main(["export", str(design_file), "--to", "sdf", "-o", str(out), *flag]) == 0
        with zipfile.ZipFile(io.BytesIO(out.read_bytes())) as z:
            forward[flag] = _sdf({name: z.read(name) for name in z.namelist()}, analysis)[0]
    np.testing.assert_array_equal(forward[()], analysis.thrust_max_n)
    np.testing.assert_array_equal(forward[("--bollard-limits",)], analysis.bollard_thrust_max_n)

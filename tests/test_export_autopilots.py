"""Autopilot and controller configurations read back the way their consumers read them: PX4's parameter
file as QGroundControl parses it, auv_controllers' and uuv_simulator's YAML as ROS loads it, ArduSub's
factors as the firmware's table — for every case — plus ArduSub's own BlueROV2 table from the shipped
preset and the leakage asymmetric thrust causes in ArduSub's mixer."""

from __future__ import annotations

import dataclasses
import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

from studio.errors import DesignError
from studio.io.exports import SUB_FRAME_VECTORED, ardusub_factors, export_design, export_files
from studio.io.exports.frames import WRENCH_FRD_TO_FLU
from studio.io.exports.limits import export_limits
from studio.io.exports.px4 import PX4_MAX_ROTORS
from studio.io.presets import load_preset, preset_names
from studio.vehicle.analysis import Analysis, analyze
from studio.vehicle.catalog import CATALOG, KGF_N
from studio.vehicle.design import Thruster

from .export_cases import CASES, JET_CASE, ROOT, case_analysis

# --- PX4 ---------------------------------------------------------------------------------------------------


def _qgc_params(text: str) -> dict[str, tuple[float, int]]:
    """Parse a .params file as QGroundControl does: skip '#' lines, 5 tab-separated fields per line."""
    out = {}
    for line in text.splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        vehicle, component, name, value, kind = line.split("\t")
        assert (vehicle, component) == ("1", "1")
        out[name] = (float(value), int(kind))
    return out


@pytest.mark.parametrize("case", CASES)
def test_px4_rotor_geometry_is_relative_to_the_cg(case: str) -> None:
    analysis = case_analysis(case)
    params = _qgc_params(export_design(analysis, "px4").decode())
    thrusters = analysis.design.thrusters
    assert params["CA_ROTOR_COUNT"] == (len(thrusters), 6)
    assert params["CA_AIRFRAME"] == (7, 6)  # "Motors (6DOF)"
    cg = analysis.mass.centre_of_gravity_m
    columns = []
    for i, t in enumerate(thrusters):
        position = np.array([params[f"CA_ROTOR{i}_P{a}"][0] for a in "XYZ"])
        axis = np.array([params[f"CA_ROTOR{i}_A{a}"][0] for a in "XYZ"])
        assert all(params[f"CA_ROTOR{i}_{k}"][1] == 9 for k in ("PX", "AX", "CT", "KM"))  # REAL32
        np.testing.assert_allclose(position, np.array(t.position_m) - cg, atol=1e-8)
        np.testing.assert_allclose(axis, t.direction, atol=1e-8)
        assert params[f"CA_ROTOR{i}_CT"][0] == pytest.approx(analysis.thrust_max_n[i], rel=1e-8)
        assert params[f"CA_ROTOR{i}_KM"][0] == 0.0
        columns.append(np.concatenate([axis, np.cross(position, axis)]))
    # PX4's effectiveness about the CG is the design's B moved from the origin to the CG.
    b = analysis.allocation_matrix
    moved = b.copy()
    moved[3:] = b[3:] - np.cross(cg, b[:3].T).T
    np.testing.assert_allclose(np.array(columns).T, moved, atol=1e-8)
    reversible = int(params["CA_R_REV"][0])
    assert reversible == sum(1 << i for i in range(len(thrusters)) if analysis.thrust_min_n[i] < 0)


def test_px4_refuses_more_rotors_than_its_allocator_takes() -> None:
    design = load_preset("paper-oval-hover")
    extra = tuple(
        Thruster(f"x{i}", (0.0, 0.0, 0.2), (1.0, 0.0, 0.0), 10.0, 8.0)
        for i in range(PX4_MAX_ROTORS + 1 - len(design.thrusters))
    )
    big = dataclasses.replace(design, thrusters=design.thrusters + extra)
    with pytest.raises(DesignError, match=r"^thrusters: has 13 thrusters; PX4"):
        export_design(analyze(big), "px4")


# --- auv_controllers (ROS 2) and uuv_simulator's thruster manager --------------------------------------------------


#: auv_controllers' own parameter definitions and plugin files (tests/vendor/auv_controllers/README.md).
AUV_CONTROLLERS = Path(__file__).resolve().parent / "vendor" / "auv_controllers"
#: generate_parameter_library's parameter types and the YAML values each accepts.
_GPL_TYPES = {
    "string": lambda v: isinstance(v, str),
    "string_array": lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v),
    "double": lambda v: isinstance(v, float),
    "double_array": lambda v: isinstance(v, list) and all(isinstance(x, float) for x in v),
    "int": lambda v: isinstance(v, int) and not isinstance(v, bool),
}


def _schema(name: str) -> dict:
    """Return the flattened definitions {dotted.name: definition} of one vendored *_parameters.yaml."""
    (root,) = yaml.safe_load(
        (AUV_CONTROLLERS / f"{name}_parameters.yaml").read_text(encoding="utf-8")
    ).values()
    out = {}

    def walk(prefix: str, node: dict) -> None:
        for key, value in node.items():
            if isinstance(value, dict) and "type" in value:
                out[prefix + key] = value
            else:
                walk(f"{prefix}{key}.", value)

    walk("", root)
    return out


def _flat(params: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in params.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[prefix + key] = value
    return out


def _check_against_schema(params: dict, schema: dict) -> None:
    """Check parameters as generate_parameter_library's listener would: names, types, validations, and
    every parameter whose default the controller cannot run with given."""
    flat = _flat(params)
    assert set(flat) <= set(schema), f"unknown parameters {set(flat) - set(schema)}"
    for name, definition in schema.items():
        validation = definition.get("validation") or {}
        if name not in flat:
            assert "not_empty<>" not in validation, f"{name} is required (not_empty) and missing"
            continue
        value = flat[name]
        assert _GPL_TYPES[definition["type"]](value), f"{name}: {value!r} is not a {definition['type']}"
        if "not_empty<>" in validation:
            assert len(value) > 0, f"{name} must not be empty"
        if "fixed_size<>" in validation:
            assert len(value) == validation["fixed_size<>"], name


def _plugin_classes() -> set[str]:
    return {
        c.get("name", "")
        for xml in AUV_CONTROLLERS.glob("*.xml")
        for c in ET.parse(xml).getroot().iter("class")
    }


def _ros2(case: str) -> tuple[Analysis, dict]:
    analysis = case_analysis(case)
    return analysis, yaml.safe_load(export_design(analysis, "ros2"))


@pytest.mark.parametrize("case", [*CASES, JET_CASE])
def test_ros2_parameters_satisfy_auv_controllers_own_schema(case: str) -> None:
    analysis, doc = _ros2(case)
    n = len(analysis.design.thrusters)
    tam_schema = _schema("thruster_allocation_matrix_controller")
    curve_schema = _schema("polynomial_thrust_curve_controller")
    _check_against_schema(doc["thruster_allocation_matrix_controller"]["ros__parameters"], tam_schema)
    # The rows the controller's configure_parameters() insists on: one entry per thruster in each.
    tam_params = doc["thruster_allocation_matrix_controller"]["ros__parameters"]
    assert all(len(tam_params["tam"][row]) == n for row in ("x", "y", "z", "rx", "ry", "rz"))
    classes = _plugin_classes()
    manager = doc["controller_manager"]["ros__parameters"]
    for name, entry in manager.items():
        if isinstance(entry, dict):
            assert entry["type"] in classes, f"{name}: no plugin {entry['type']!r}"
    for i in range(n):
        params = doc[f"thruster_{i}_controller"]["ros__parameters"]
        _check_against_schema(params, curve_schema)
        # neutral_pwm is what the controller writes with no reference: its default 0 would be no pulse.
        assert 1000 < params["neutral_pwm"] < 2000


@pytest.mark.parametrize("case", CASES)
def test_ros2_chains_the_thrust_curve_controllers_to_the_allocator(case: str) -> None:
    analysis, doc = _ros2(case)
    n = len(analysis.design.thrusters)
    tam_params = doc["thruster_allocation_matrix_controller"]["ros__parameters"]
    assert tam_params["thrusters"] == [f"thruster_{i}_joint" for i in range(n)]
    tam = np.array([tam_params["tam"][row] for row in ("x", "y", "z", "rx", "ry", "rz")])
    np.testing.assert_array_equal(WRENCH_FRD_TO_FLU @ tam, analysis.allocation_matrix + 0.0)
    manager = doc["controller_manager"]["ros__parameters"]
    # The allocator claims "<reference_controllers[i]>/<thrusters[i]>/effort"; a thrust-curve controller
    # exports the reference interface "<its node name>/<its thruster>/effort" (its
    # on_export_reference_interfaces): the two must name the same interface for every thruster.
    claimed = [
        f"{c}/{j}/effort" for c, j in zip(tam_params["reference_controllers"], tam_params["thrusters"])
    ]
    exported = []
    for controller in tam_params["reference_controllers"]:
        assert manager[controller]["type"] == "thruster_controllers/PolynomialThrustCurveController"
        exported.append(f"{controller}/{doc[controller]['ros__parameters']['thruster']}/effort")
    assert claimed == exported and len(claimed) == n


def _raw_curve(model: str, voltage_v: float) -> tuple[np.ndarray, np.ndarray]:
    """Return (command µs, thrust N) of the catalog's data file at ``voltage_v``, read here from the CSV."""
    stem = CATALOG[model].curve
    assert stem is not None
    rows = [
        line.split(",")
        for line in (ROOT / "studio" / "data" / "thrusters" / f"{stem}.csv").read_text().splitlines()
        if line and not line.startswith(("#", "voltage_v"))
    ]
    table = np.array([[float(r[0]), float(r[1]), float(r[5])] for r in rows])
    at = table[table[:, 0] == voltage_v]
    assert at.size, f"{stem}.csv has no rows at {voltage_v} V"
    return at[:, 1], at[:, 2] * KGF_N


def _pwm(params: dict, thrust_n: np.ndarray) -> np.ndarray:
    """PolynomialThrustCurveController::update_and_write_commands: clamp, Σ c_i F^i, round, dead band."""
    f = np.clip(thrust_n, params["min_thrust"], params["max_thrust"])
    pwm = np.round(sum(c * f**i for i, c in enumerate(params["thrust_curve_coefficients"])))
    inside = (pwm > params["min_deadband_pwm"]) & (pwm < params["max_deadband_pwm"])
    return np.where(inside, params["neutral_pwm"], pwm)


_FIT_LINE = re.compile(r"#   thruster_(\d+): at most (\d+\.\d+) N .*; the studio's curve at ([\d.]+) V")


@pytest.mark.parametrize("case", [*CASES, JET_CASE])
def test_ros2_thrust_curves_follow_the_catalog_data_within_the_stated_error(case: str) -> None:
    # The controller's own arithmetic on the exported coefficients, against the manufacturer's table read
    # straight from the CSV (not the studio's curve object), scaled by the share of thrust each jet keeps.
    analysis = case_analysis(case)
    text = export_design(analysis, "ros2").decode()
    doc = yaml.safe_load(text)
    stated = {int(m[1]): (float(m[2]), float(m[3])) for m in _FIT_LINE.finditer(text)}
    assert len(stated) == len(analysis.design.thrusters)
    for i, t in enumerate(analysis.design.thrusters):
        params = doc[f"thruster_{i}_controller"]["ros__parameters"]
        error_n, voltage = stated[i]
        assert t.model is not None
        cmd, thrust = _raw_curve(t.model, voltage)
        fwd_share = analysis.thrust_max_n[i] / analysis.bollard_thrust_max_n[i]
        rev_share = analysis.thrust_min_n[i] / analysis.bollard_thrust_min_n[i]
        on_vehicle = np.where(thrust >= 0.0, thrust * fwd_share, thrust * rev_share)
        # Full throttle either way is the limit the file gives.
        assert params["max_thrust"] == pytest.approx(on_vehicle.max(), rel=1e-9)
        assert params["min_thrust"] == pytest.approx(on_vehicle.min(), rel=1e-9)
        # Over the whole range, densely: what the thruster gives at the controller's PWM.
        wanted = np.linspace(params["min_thrust"], params["max_thrust"], 2001)
        got = np.interp(_pwm(params, wanted), cmd, on_vehicle)
        steady = np.abs(wanted) >= 0.05 * max(params["max_thrust"], -params["min_thrust"])
        worst = float(np.abs(got - wanted)[steady].max())
        # The stated error is over the table's points; between them the dense grid finds a little more.
        assert worst <= 1.15 * error_n + 0.05, (i, worst, error_n)
        assert error_n <= 0.065 * max(params["max_thrust"], -params["min_thrust"])
        # Zero thrust is neutral, and the PWM rises with the thrust asked for (one-to-one, no fold back).
        assert _pwm(params, np.array([0.0]))[0] == params["neutral_pwm"] == 1500
        assert np.all(np.diff(_pwm(params, wanted)) >= 0.0)


@pytest.mark.parametrize("case", CASES)
def test_uuv_thruster_manager_config_matches_its_tam_and_curves(case: str) -> None:
    analysis = case_analysis(case)
    config = yaml.safe_load(export_design(analysis, "thruster-manager"))["thruster_manager"]
    thrusters = analysis.design.thrusters
    assert config["base_link"] == "base_link" and config["thruster_frame_base"] == "thruster_"
    assert config["max_thrust"] == list(analysis.thrust_max_n)  # the analysis's, jet shares included
    assert config["conversion_fcn"] == ["custom"] * len(thrusters)
    for params, f_min, f_max in zip(
        config["conversion_fcn_params"], analysis.thrust_min_n, analysis.thrust_max_n
    ):
        # thruster_custom.py: command = numpy.interp(thrust, output, input).
        command = np.interp([f_max, 0.0, f_min, 2 * f_min], params["output"], params["input"])
        np.testing.assert_allclose(command, [1.0, 0.0, -1.0, -1.0])
    tam = np.array(yaml.safe_load(export_design(analysis, "tam-yaml"))["tam"])
    assert tam.shape == (6, len(thrusters))


# --- ArduSub -------------------------------------------------------------------------------------------------

_MOTOR_LINE = re.compile(r"add_motor_raw_6dof\(AP_MOTORS_MOT_(\d+),((?:\s*-?\d+\.\d+f,){6})\s*(\d+)\);")


# ArduSub's built-in frame tables, transcribed from ArduPilot/ardupilot libraries/AP_Motors/AP_Motors6DOF.cpp,
# AP_Motors6DOF::setup_motors(), at commit adc9ca3c9606fe901017f1195ca159c8655f8141: per motor (1, 2, …)
# the factors roll, pitch, yaw, throttle, forward, lateral of its add_motor_raw_6dof line.
ARDUSUB_FRAMES: dict[str, tuple[tuple[float, ...], ...]] = {
    "SUB_FRAME_VECTORED": (
        (0, 0, 1, 0, -1, 1),
        (0, 0, -1, 0, -1, -1),
        (0, 0, -1, 0, 1, 1),
        (0, 0, 1, 0, 1, -1),
        (1, 0, 0, -1, 0, 0),
        (-1, 0, 0, -1, 0, 0),
    ),
    "SUB_FRAME_VECTORED_6DOF": (
        (0, 0, 1, 0, -1, 1),
        (0, 0, -1, 0, -1, -1),
        (0, 0, -1, 0, 1, 1),
        (0, 0, 1, 0, 1, -1),
        (1, -1, 0, -1, 0, 0),
        (-1, -1, 0, -1, 0, 0),
        (1, 1, 0, -1, 0, 0),
        (-1, 1, 0, -1, 0, 0),
    ),
    # SUB_FRAME_SIMPLEROV_3/4/5 (and SUB_FRAME_CUSTOM, which falls through) share the default table of five
    # motors; a SimpleROV-3 wires the first three.
    "SUB_FRAME_SIMPLEROV": (
        (0, 0, -1, 0, 1, 0),
        (0, 0, 1, 0, 1, 0),
        (0, 0, 0, -1, 0, 0),
        (0, 0, 0, -1, 0, 0),
        (0, 0, 0, 0, 0, 1),
    ),
}
#: Each shipped ROV preset (name ending in -rov) and the ArduSub frame whose table it is meant to be.
ROV_FRAMES = {
    "simple-3-rov": "SUB_FRAME_SIMPLEROV",
    "vectored-6-rov": "SUB_FRAME_VECTORED",
    "vectored-8-heavy-rov": "SUB_FRAME_VECTORED_6DOF",
}


def _snippet_rows(text: str) -> dict[int, list[float]]:
    return {
        int(m[1]): [float(v.strip().rstrip("f")) for v in m[2].split(",") if v.strip()]
        for m in _MOTOR_LINE.finditer(text)
    }


def test_every_rov_preset_names_its_ardusub_frame() -> None:
    assert sorted(ROV_FRAMES) == sorted(p for p in preset_names() if p.endswith("-rov"))
    # The studio's own copy of the BlueROV2 table is the one transcribed here.
    assert (
        np.array(SUB_FRAME_VECTORED).tolist()
        == np.array(ARDUSUB_FRAMES["SUB_FRAME_VECTORED"], float).tolist()
    )


@pytest.mark.parametrize("preset", list(ROV_FRAMES))
def test_each_rov_preset_is_its_ardusub_frame_exactly(preset: str) -> None:
    # Export the preset file as shipped, parse the C++ as the firmware's table, compare digit for digit.
    text = export_design(analyze(load_preset(preset)), "ardusub").decode()
    rows = _snippet_rows(text)
    table = ARDUSUB_FRAMES[ROV_FRAMES[preset]]
    assert sorted(rows) == list(range(1, len(rows) + 1)) and len(rows) <= len(table)
    np.testing.assert_array_equal([rows[k] for k in sorted(rows)], np.array(table[: len(rows)], dtype=float))
    assert "Mixer decoupled for symmetric thrust: yes" in text


def test_ardusub_reports_the_leakage_of_asymmetric_thrust_next_to_decoupled() -> None:
    # The paper vehicle's roll comes from the two bottom verticals at y = ±0.09 m, both pushing down (+z):
    # a full roll demand commands +1 on starboard, −1 on port, which give +36.38 N and −28.64 N (T200 at
    # 12 V: 3.71 and 2.92 kgf). The heave forces no longer cancel: 7.75 N downwards, i.e. −7.75 N of
    # ArduSub's up-positive throttle (3.87 N at a half demand). Yaw and lateral leak into forward likewise.
    # The hand calculation is on the thrusters' own (bollard) limits; the export's default deducts what
    # the jets lose, which the JSON's thrust_limits_n states.
    analysis = analyze(load_preset("paper-oval-hover"))
    bollard = export_limits(analysis, bollard=True)
    f = ardusub_factors(analysis, limits=bollard)
    assert f.couplings == ()  # decoupled for symmetric thrust
    leak = {(d, a): v for d, a, v in f.leakage}
    bottom = next(t for t in analysis.design.thrusters if t.name == "v-bottom-starboard")
    expected = -(bottom.max_forward_n - bottom.max_reverse_n)  # ≈ −(3.71 − 2.92) kgf
    assert expected == pytest.approx(-(3.71 - 2.92) * KGF_N, rel=0.02)
    assert leak[("roll", "throttle")] == pytest.approx(expected, rel=1e-12)
    assert leak[("pitch", "throttle")] == pytest.approx(expected, rel=1e-12)
    # Yaw on the four 45° horizontals, all pushing forward-ish: two at +1 give F·cos 45° of surge each, two
    # at −1 take back only R·cos 45° each.
    assert leak[("yaw", "forward")] == pytest.approx(-2 * expected * np.sqrt(0.5), rel=1e-12)
    doc = json.loads(export_design(analysis, "ardusub-json", bollard_limits=True))
    assert doc["decoupled"] is True
    assert doc["thrust_limits_n"]["source"] == "bollard"
    by_pair = {(e["demand"], e["axis"]): e["amount"] for e in doc["leakage"]}
    assert by_pair[("roll", "throttle")] == pytest.approx(expected, rel=1e-12)
    assert doc["wrench_at_full_demand"]["roll"]["roll"] > 0
    text = export_design(analysis, "ardusub", bollard_limits=True).decode()
    assert "Leakage from forward/reverse asymmetry" in text and f"roll -> {expected:.3f} throttle" in text


def test_symmetric_thrusters_do_not_leak() -> None:
    design = load_preset("paper-oval-hover")
    symmetric = dataclasses.replace(
        design,
        thrusters=tuple(
            dataclasses.replace(t, max_reverse_n=t.max_forward_n, model=None) for t in design.thrusters
        ),
    )
    analysis = analyze(symmetric)
    assert ardusub_factors(analysis, limits=export_limits(analysis, bollard=True)).leakage == ()


@pytest.mark.parametrize("case", CASES)
def test_every_case_exports_to_every_format(case: str) -> None:
    from studio.io.exports import EXPORT_FORMATS

    analysis = case_analysis(case)
    for fmt in EXPORT_FORMATS:
        files = export_files(analysis, fmt)
        assert files.files and all(data for _, data in files.files)


def test_ros2_thrusters_without_a_curve_get_a_linear_esc_saying_so() -> None:
    # A design whose thrusters name no catalog model has no curve: a linear ESC, 1500 µs ± 400 µs at the
    # stronger direction's full thrust, the same µs per N both ways; it still meets the schema.
    design = load_preset("vectored-6-rov")
    bare = dataclasses.replace(
        design,
        thrusters=tuple(dataclasses.replace(t, model=None, max_reverse_n=20.0) for t in design.thrusters),
    )
    analysis = analyze(bare)
    text = export_design(analysis, "ros2").decode()
    doc = yaml.safe_load(text)
    assert text.count("no curve in the design: a linear ESC assumed, 1500 us +/- 400 us at") == len(
        bare.thrusters
    )
    schema = _schema("polynomial_thrust_curve_controller")
    for i in range(len(bare.thrusters)):
        params = doc[f"thruster_{i}_controller"]["ros__parameters"]
        _check_against_schema(params, schema)
        full = max(params["max_thrust"], -params["min_thrust"])
        wanted = np.linspace(params["min_thrust"], params["max_thrust"], 1001)
        np.testing.assert_array_equal(_pwm(params, wanted), np.round(1500.0 + 400.0 * wanted / full))
        assert _pwm(params, np.array([0.0]))[0] == 1500.0

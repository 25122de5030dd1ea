"""Thruster curves: the catalog against Blue Robotics' published T200 table, interpolation over voltage, the
dead band, power from thrust, the modelled T100, the data files shipped in the package, and the design's
supply voltage setting the limits."""

from __future__ import annotations

import importlib
import importlib.resources
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from studio.errors import DesignError
from studio.io.design_yaml import design_from_dict, design_to_dict, dumps, loads
from studio.io.presets import load_preset
from studio.physics.thruster_curve import KGF_N
from studio.vehicle import catalog
from studio.vehicle.analysis import analyze
from studio.vehicle.catalog import CATALOG, curve

ROOT = Path(__file__).resolve().parent.parent

#: The data sheet's full-throttle forward / reverse thrust (kgf), "T200 Public Performance Data 10-20 V".
T200_FULL_THROTTLE_KGF = {
    10.0: (2.93, 2.31),
    12.0: (3.71, 2.92),
    14.0: (4.53, 3.52),
    16.0: (5.25, 4.07),
    18.0: (6.02, 4.59),
    20.0: (6.72, 5.04),
}


def _raw(stem: str) -> np.ndarray:
    """The data file's rows (voltage, command, rpm, current, power, kgf), read here without the catalog."""
    path = ROOT / "studio" / "data" / "thrusters" / f"{stem}.csv"
    lines = [line for line in path.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    return np.array([[float(v) for v in line.split(",")] for line in lines[1:]])


def test_t200_full_throttle_is_the_data_sheets_at_every_voltage() -> None:
    t200 = curve("T200")
    assert t200.voltages_v.tolist() == sorted(T200_FULL_THROTTLE_KGF)
    for volts, (forward, reverse) in T200_FULL_THROTTLE_KGF.items():
        at = t200.at_voltage(volts)
        assert round(at.max_forward_n / KGF_N, 2) == forward
        assert round(at.max_reverse_n / KGF_N, 2) == reverse


def test_t200_table_is_the_manufacturers_published_chart() -> None:
    # Spot values of bluerobotics.github.io thrusters/t200_force_plot.js and t200_current_plot.js (the
    # same measurements, rounded to 0.01): thrust magnitude (kgf) and current (A) by voltage and command.
    raw = _raw("t200")
    published = {
        (12.0, 1100): (2.90, 17.03),
        (12.0, 1104): (2.92, 17.08),
        (14.0, 1896): (4.53, 20.29),
        (14.0, 1900): (4.52, 20.36),
        (16.0, 1100): (4.07, 24.30),
        (16.0, 1700): (1.82, 4.58),
        (18.0, 1900): (6.02, 27.57),
        (20.0, 1300): (1.58, 5.16),
        (10.0, 1556): (0.08, 0.10),
    }
    for (volts, command), (kgf, amps) in published.items():
        row = raw[(raw[:, 0] == volts) & (raw[:, 1] == command)][0]
        assert round(abs(row[5]), 2) == kgf
        assert round(row[3], 2) == amps
    # The dead band is exactly zero in the source: no thrust, current or speed between its edges.
    zero = raw[(raw[:, 1] > 1476) & (raw[:, 1] < 1528)]
    assert np.all(zero[:, 2:] == 0.0)


def test_an_intermediate_voltage_lies_between_its_neighbours() -> None:
    t200 = curve("T200")
    lo, mid, hi = t200.at_voltage(14.0), t200.at_voltage(14.8), t200.at_voltage(16.0)
    for name in ("max_forward_n", "max_reverse_n", "max_power_w"):
        assert getattr(lo, name) < getattr(mid, name) < getattr(hi, name)
    # Linear in voltage at each command: 14.8 V is 0.6 of the 14 V row and 0.4 of the 16 V row.
    raw = _raw("t200")
    for command in (1100, 1300, 1700, 1900):
        rows = {v: raw[(raw[:, 0] == v) & (raw[:, 1] == command)][0] for v in (14.0, 16.0)}
        expected = 0.6 * rows[14.0][5] + 0.4 * rows[16.0][5]
        k = int(np.searchsorted(t200.command_us, command))
        assert mid.thrust_n[k] == pytest.approx(expected * KGF_N, rel=1e-12)


def test_voltages_outside_the_table_are_refused() -> None:
    for volts in (9.0, 20.5):
        with pytest.raises(DesignError, match=r"supply_voltage_v.*outside the T200 table"):
            curve("T200").at_voltage(volts)


def test_dead_band_and_smallest_thrust_follow_from_the_table() -> None:
    raw = _raw("t200")
    at12 = raw[raw[:, 0] == 12.0]
    zero = at12[at12[:, 5] == 0.0][:, 1]
    c = curve("T200").at_voltage(12.0)
    assert c.dead_band_us == (zero.min(), zero.max()) == (1464.0, 1536.0)
    assert c.min_forward_n == pytest.approx(at12[at12[:, 1] == 1540.0][0, 5] * KGF_N)
    assert c.min_reverse_n == pytest.approx(-at12[at12[:, 1] == 1460.0][0, 5] * KGF_N)


def test_power_and_command_of_measured_thrusts_are_the_tables() -> None:
    raw = _raw("t200")
    at16 = raw[raw[:, 0] == 16.0]
    c = curve("T200").at_voltage(16.0)
    # The forward rows on the rising envelope: their power and command come back exactly.
    rows = at16[(at16[:, 1] >= 1500.0) & (at16[:, 5] > 0.0)]
    best = np.maximum.accumulate(rows[:, 5])
    rising = rows[np.r_[True, best[1:] > best[:-1]]]
    thrust = rising[:, 5] * KGF_N
    np.testing.assert_allclose(c.power_for_thrust(thrust), rising[:, 4], rtol=1e-12)
    np.testing.assert_allclose(c.current_for_thrust(thrust), rising[:, 4] / 16.0, rtol=1e-12)
    np.testing.assert_allclose(c.command_for_thrust(thrust), rising[:, 1], rtol=0, atol=1e-9)
    # Reverse thrust is negative and maps to commands below neutral; beyond full throttle, full power.
    assert c.command_for_thrust(-c.max_reverse_n) < 1500.0 < c.command_for_thrust(c.max_forward_n)
    assert c.power_for_thrust(2 * c.max_forward_n) == pytest.approx(c.forward_power_w[-1])
    assert c.command_for_thrust(0.0) == 1500.0 and c.power_for_thrust(0.0) == 0.0


def test_the_t200s_power_grows_like_thrust_to_the_three_halves() -> None:
    # Momentum theory (the actuator disc, Rankine–Froude): P ∝ T^1.5 at bollard. The measured table follows
    # it within 15 % above a quarter of full thrust, which is what the T100 model leans on.
    c = curve("T200").at_voltage(12.0)
    t = c.forward_thrust_n[c.forward_thrust_n > 0.25 * c.max_forward_n]
    ideal = c.forward_power_w[-1] * (t / c.max_forward_n) ** 1.5
    assert np.all(np.abs(c.power_for_thrust(t) / ideal - 1.0) < 0.15)


def test_the_t100_file_is_what_its_generator_makes_and_holds_the_data_sheets_figures() -> None:
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        make_t100_curve = importlib.import_module("make_t100_curve")
    finally:
        sys.path.pop(0)
    path = ROOT / "studio" / "data" / "thrusters" / "t100.csv"
    assert make_t100_curve.build() == path.read_text(encoding="utf-8")
    c = curve("T100").at_voltage(12.0)
    assert c.max_forward_n / KGF_N == pytest.approx(2.36, rel=1e-5)
    assert c.max_reverse_n / KGF_N == pytest.approx(1.85, rel=1e-5)
    assert c.forward_power_w[-1] == pytest.approx(135.0, rel=1e-5)
    assert (
        c.full_throttle_speed_rps[0] * 60.0
        < 4200.0
        <= curve("T100").at_voltage(16.0).full_throttle_speed_rps[0] * 60 + 1
    )
    assert "MODELLED" in curve("T100").source and "Measured" in curve("T100").source


def test_data_files_ship_with_the_package() -> None:
    config = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    section = config.split("[tool.setuptools.package-data]", 1)[1].split("\n[", 1)[0]
    assert 'studio = ["data/thrusters/*.csv"]' in section
    folder = importlib.resources.files("studio") / "data" / "thrusters"
    assert {"t200.csv", "t100.csv"} <= {p.name for p in folder.iterdir()}
    for stem in ("t200", "t100"):
        header = curve(stem).source
        assert "Source" in header or "Measured" in header


def test_catalog_limits_are_the_curves() -> None:
    for name, volts in (
        ("T200-12V", 12.0),
        ("T200-16V", 16.0),
        ("T100-12V", 12.0),
        ("T200", 16.0),
        ("T100", 12.0),
    ):
        entry = CATALOG[name]
        at = curve(name).at_voltage(volts)
        assert (entry.max_forward_n, entry.max_reverse_n) == (at.max_forward_n, at.max_reverse_n)
        assert entry.voltage_v == volts
        assert entry.pinned_voltage == ("-" in name)
    assert catalog.model_voltage(CATALOG["T200"], 14.8) == 14.8
    assert catalog.model_voltage(CATALOG["T200-12V"], 14.8) == 12.0
    assert catalog.model_voltage(CATALOG["T200"], None) == 16.0


def _with_electrical(electrical: dict, model: str = "T200") -> dict:
    from studio.io.design_yaml import design_to_dict as to_dict

    data = to_dict(load_preset())
    for t in data["thrusters"]:
        t["model"] = model
        for key in ("max_forward_n", "max_reverse_n"):
            del t[key]
    data["electrical"] = electrical
    if "battery" in electrical:
        # The preset counts its battery as a mass component; with electrical.battery it is counted there.
        data["mass"]["components"] = [c for c in data["mass"]["components"] if c["name"] != "battery"]
    return data


def test_the_supply_voltage_sets_the_limits_of_thrusters_that_follow_it() -> None:
    design = design_from_dict(_with_electrical({"supply_voltage_v": 14.8}))
    at = curve("T200").at_voltage(14.8)
    for t in design.thrusters:
        assert (t.max_forward_n, t.max_reverse_n) == (at.max_forward_n, at.max_reverse_n)
    # A battery's voltage does the same.
    battery = {"energy_wh": 200.0, "voltage_v": 14.8, "mass_kg": 1.0, "volume_m3": 0.0005}
    design = design_from_dict(_with_electrical({"battery": battery}))
    assert design.thrusters[0].max_forward_n == at.max_forward_n
    # Saved, the limits are written out; loaded again, the design is the same.
    assert loads(dumps(design), base_dir=ROOT / "presets") == design
    # Outside the table, the thruster's model field is named.
    with pytest.raises(DesignError, match=r"thrusters\[0\]\.model.*22 V is outside the T200 table"):
        design_from_dict(_with_electrical({"supply_voltage_v": 22.0}))


def test_a_pinned_model_off_the_supply_voltage_is_flagged() -> None:
    design = design_from_dict(_with_electrical({"supply_voltage_v": 16.0}, model="T200-12V"))
    assert design.thrusters[0].max_forward_n == CATALOG["T200-12V"].max_forward_n
    found = [w for w in analyze(design).warnings if w.code == "thruster-off-its-voltage"]
    assert {w.subject for w in found} == set(design.thruster_names)
    assert all(w.severity == "warning" and "'T200' follows the supply" in w.text for w in found)
    # A catalog thruster whose limits were edited away from its curve gets an info note.
    data = design_to_dict(load_preset())
    data["thrusters"][0]["max_forward_n"] = 20.0
    notes = [w for w in analyze(design_from_dict(data)).warnings if w.code == "thruster-off-its-voltage"]
    assert [(w.subject, w.severity) for w in notes] == [("h-front-starboard", "info")]
    assert math.isclose(notes[0].numbers["curve_max_forward_n"], CATALOG["T200-12V"].max_forward_n)

"""A designer's own thruster curve (issue 20, item 4): a CSV in the catalog's format, read strictly, kept in the
design (so its file is whole) and used by the analysis, the power report and the exports through the same
curve object the catalog models make.

The known answer: the catalog's own T200 file, uploaded as a designer's curve, must give exactly the T200's
figures — limits, every power case, endurance, the ROS 2 export's thrust curve — since both are one table.
"""

from __future__ import annotations

import dataclasses
import importlib.resources

import numpy as np
import pytest

from studio.errors import DesignError
from studio.io.design_yaml import dumps, loads
from studio.io.exports.ros2 import auv_controllers_yaml
from studio.io.presets import load_preset
from studio.vehicle import catalog
from studio.vehicle.analysis import analyze
from studio.vehicle.curve_table import MAX_CURVE_ROWS, CurveTable, parse_curve_csv
from studio.vehicle.design import Battery, Design
from studio.vehicle.performance import thruster_curves
from studio.vehicle.power_edits import add_thruster_curve, set_battery, set_thruster_model


def _shipped(stem: str) -> str:
    return (
        importlib.resources.files("studio")
        .joinpath("data")
        .joinpath("thrusters")
        .joinpath(f"{stem}.csv")
        .read_text(encoding="utf-8")
    )


HEADER = "voltage_v,command_us,rpm,current_a,power_w,thrust_kgf"


def _small_csv(*, forward_kgf: float = 2.0) -> str:
    """A three-voltage, five-command table: enough for a curve, small enough to read in a test."""
    lines = ["# a test thruster: made up for the test", HEADER]
    for v in (12, 14, 16):
        k = v / 12
        for c, rpm, p, f in (
            (1100, 3000, 120, -1.5),
            (1300, 1500, 40, -0.6),
            (1500, 0, 0, 0),
            (1700, 1600, 45, forward_kgf * 0.4),
            (1900, 3100, 130, forward_kgf),
        ):
            lines.append(f"{v},{c},{rpm * k:g},{p * k / v:g},{p * k:g},{f * k:g}")
    return "\n".join(lines) + "\n"


@pytest.fixture
def at_14v() -> Design:
    """The default vehicle on a 14.8 V battery, every thruster a T200 that follows it."""
    d = set_battery(
        load_preset(), Battery(energy_wh=200.0, voltage_v=14.8, mass_kg=1.0, volume_m3=0.0, name="pack")
    )
    for name in d.thruster_names:
        d = set_thruster_model(d, name, "T200")
    return d


def test_the_t200_file_as_a_designers_curve_gives_exactly_the_t200_figures(at_14v: Design) -> None:
    table = parse_curve_csv(_shipped("t200"), name="my-t200", file_name="t200.csv")
    mine = add_thruster_curve(at_14v, table, at_14v.thruster_names)
    assert {t.model for t in mine.thrusters} == {"my-t200"}
    for theirs, ours in zip(at_14v.thrusters, mine.thrusters):
        assert (ours.max_forward_n, ours.max_reverse_n) == (theirs.max_forward_n, theirs.max_reverse_n)
    a, b = analyze(at_14v), analyze(mine)
    ca, _ = thruster_curves(a)
    cb, vb = thruster_curves(b)
    assert vb == (14.8,) * len(mine.thrusters)
    for x, y in zip(ca, cb):
        assert x is not None and y is not None
        np.testing.assert_array_equal(x.forward_power_w, y.forward_power_w)
        np.testing.assert_array_equal(x.reverse_thrust_n, y.reverse_thrust_n)
    assert [c.total_power_w for c in b.performance.cases] == [c.total_power_w for c in a.performance.cases]
    assert [c.endurance_h for c in b.performance.cases] == [c.endurance_h for c in a.performance.cases]
    assert all(c.total_power_w is not None for c in b.performance.cases)
    # The ROS 2 export's thrust-to-PWM polynomials are fitted to the same curves: the same file.
    assert auv_controllers_yaml(b) == auv_controllers_yaml(a)


def test_a_designers_curve_changes_the_figures_it_should(at_14v: Design) -> None:
    strong = parse_curve_csv(_small_csv(forward_kgf=3.0), name="strong", file_name="strong.csv")
    d = add_thruster_curve(at_14v, strong, ("h-front-starboard",))
    t = d.thrusters[0]
    at = strong.curve.at_voltage(14.8)
    # Its limits are its table's at 14.8 V: 3 kgf × 14/12 at 14 V and × 16/12 at 16 V, linear between.
    expected_kgf = 3.0 * (14 / 12 + (16 / 12 - 14 / 12) * 0.4)
    assert t.max_forward_n == pytest.approx(expected_kgf * catalog.KGF_N, rel=1e-12)
    assert t.max_forward_n == at.max_forward_n
    # It keeps its body: a curve gives no mass, volume or spin-up.
    assert (t.mass_kg, t.volume_m3, t.time_constant_s) == (
        at_14v.thrusters[0].mass_kg,
        at_14v.thrusters[0].volume_m3,
        at_14v.thrusters[0].time_constant_s,
    )
    curves, _ = thruster_curves(analyze(d))
    assert curves[0] is catalog.curve_at(catalog.user_model(strong), 14.8)


def test_a_design_with_a_designers_curve_round_trips_exactly_and_is_whole(at_14v: Design, tmp_path) -> None:
    table = parse_curve_csv(_shipped("t200"), name="my-t200", file_name="t200.csv")
    d = add_thruster_curve(at_14v, table, ("h-front-starboard", "v-top-aft"))
    text = dumps(d)
    assert (
        "thruster_curves:" in text
        and "columns: [voltage_v, command_us, rpm, current_a, power_w, thrust_kgf]" in text
    )
    back = loads(text, base_dir=tmp_path)
    assert back == d
    assert back.thruster_curves[0].rows == table.rows
    assert dumps(back) == text
    # Written without the curve's own limits, the thruster takes them from the curve in the file.
    stripped = text.replace(f"max_forward_n: {d.thrusters[0].max_forward_n}", "max_forward_n: null", 1)
    assert loads(stripped, base_dir=tmp_path).thrusters[0].max_forward_n == d.thrusters[0].max_forward_n


def test_a_curve_no_thruster_uses_leaves_the_design(at_14v: Design) -> None:
    table = parse_curve_csv(_small_csv(), name="mine", file_name="mine.csv")
    d = add_thruster_curve(at_14v, table, ("h-front-starboard",))
    assert [c.name for c in d.thruster_curves] == ["mine"]
    back = set_thruster_model(d, "h-front-starboard", "T200")
    assert back.thruster_curves == ()
    # A second upload of the same name replaces the first.
    again = add_thruster_curve(
        d, parse_curve_csv(_small_csv(forward_kgf=2.5), name="mine", file_name="m.csv"), ()
    )
    assert len(again.thruster_curves) == 1 and again.thruster_curves[0].source.startswith("m.csv")


def _broken(line_no: int, new: str) -> str:
    lines = _small_csv().splitlines()
    lines[line_no - 1] = new
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    ("text", "field", "problem"),
    [
        ("voltage,command,rpm\n1,2,3\n", "t.csv line 1", "the header must be exactly"),
        ("# only notes\n", "t.csv", "has no header line"),
        (_broken(4, "12,1300,1500,3.3,40,abc"), "t.csv line 4, column thrust_kgf", "must be a number"),
        (_broken(4, "12,1300,1500,3.3,40"), "t.csv line 4", "has 5 values"),
        (
            _broken(4, "12,1050,1500,3.3,40,-0.6"),
            "t.csv line 4, column command_us",
            "not above the row before",
        ),
        (_broken(4, "12,1300,1500,3.3,-40,-0.6"), "t.csv line 4, column power_w", "must be 0 to 100000 W"),
        (_broken(4, "12,1300,1500,3.3,40,0.6"), "t.csv line 4, column thrust_kgf", "wrong sign"),
        (_broken(4, "12,1300,1500,3.3,nan,-0.6"), "t.csv line 4, column power_w", "must be 0 to 100000 W"),
        (
            _broken(10, "16,1100,4000,10,160,-2"),
            "t.csv line 10, column voltage_v",
            "14 V stops after 2 commands",
        ),
        (_broken(13, "12,1100,3000,10,120,-1.5"), "t.csv line 13, column voltage_v", "comes after 14 V"),
        (
            _broken(9, "14,1200,1750,3.3,46.7,-0.7"),
            "t.csv line 9, column command_us",
            "every voltage must give",
        ),
        (_broken(5, "# a note"), "t.csv line 5", "comment must come before the header"),
        (_broken(6, "12,1700,0,0,0,0"), "rows", ""),
    ],
)
def test_a_bad_curve_file_is_refused_naming_the_line_and_column(text: str, field: str, problem: str) -> None:
    if field == "rows":
        # Forward thrust only at 1900 µs is still a forward branch: this one is valid (a sanity case).
        assert parse_curve_csv(text, name="t", file_name="t.csv").curve is not None
        return
    with pytest.raises(DesignError) as err:
        parse_curve_csv(text, name="t", file_name="t.csv")
    assert err.value.field == field, str(err.value)
    assert problem in err.value.problem, str(err.value)


def test_a_curve_without_forward_thrust_or_spanning_neutral_is_refused() -> None:
    text = _small_csv(forward_kgf=0.0)
    with pytest.raises(DesignError, match="the table at 12 V has no forward thrust"):
        parse_curve_csv(text, name="t", file_name="t.csv")
    only_forward = "\n".join(
        [HEADER, *(f"12,{c},1000,1,10,{(c - 1500) / 400:g}" for c in (1500, 1600, 1700))]
    )
    with pytest.raises(DesignError, match="must span the 1500 µs neutral"):
        parse_curve_csv(only_forward, name="t", file_name="t.csv")


def test_a_curve_file_beyond_its_bounds_is_refused() -> None:
    rows = [HEADER] + [f"12,{1000 + k * 0.1:.1f},0,0,0,0" for k in range(MAX_CURVE_ROWS + 1)]
    with pytest.raises(DesignError, match=f"more than {MAX_CURVE_ROWS} rows"):
        parse_curve_csv("\n".join(rows), name="t", file_name="t.csv")
    with pytest.raises(DesignError, match="a curve file may be at most 256 KiB"):
        parse_curve_csv("#" + "x" * 300_000 + "\n" + HEADER, name="t", file_name="t.csv")


def test_the_design_refuses_a_curve_named_like_a_catalog_model_or_given_twice(at_14v: Design) -> None:
    table = parse_curve_csv(_small_csv(), name="T200", file_name="t.csv")
    with pytest.raises(DesignError, match="is a catalog model's name") as err:
        add_thruster_curve(at_14v, table, ("h-front-starboard",))
    assert (
        err.value.field == "thruster_curves.thruster_curves[0].name" or "thruster_curves" in err.value.field
    )
    mine = CurveTable(name="mine", rows=table.rows)
    with pytest.raises(DesignError, match="duplicate name 'mine'"):
        dataclasses.replace(at_14v, thruster_curves=(mine, mine))
    assert at_14v.thruster_curves == ()


def test_a_design_file_with_a_bad_curve_says_where(at_14v: Design, tmp_path) -> None:
    d = add_thruster_curve(
        at_14v, parse_curve_csv(_small_csv(), name="mine", file_name="m.csv"), ("v-top-aft",)
    )
    text = dumps(d)
    with pytest.raises(DesignError) as err:
        loads(text.replace("columns: [voltage_v,", "columns: [volts,"), base_dir=tmp_path)
    assert err.value.field == "thruster_curves[0].columns"
    with pytest.raises(DesignError) as err:
        loads(text.replace("- [12.0, 1300.0,", "- [12.0, 1000.0,", 1), base_dir=tmp_path)
    assert err.value.field == "thruster_curves[0].rows[1], column command_us", str(err.value)
    with pytest.raises(DesignError) as err:
        loads(text.replace("model: mine", "model: yours"), base_dir=tmp_path)
    assert (
        "unknown thruster model 'yours'" in err.value.problem
        and "mine (this design's curve)" in err.value.problem
    )
    with pytest.raises(DesignError) as err:
        loads(text.replace("  source:", "  sauce:", 1), base_dir=tmp_path)
    assert err.value.field.startswith("thruster_curves[0]") and "sauce" in str(err.value), str(err.value)


def test_a_designers_curve_follows_the_supply_and_refuses_one_outside_its_table(at_14v: Design) -> None:
    from studio.vehicle.power_edits import set_supply

    table = parse_curve_csv(_small_csv(), name="mine", file_name="m.csv")
    d = add_thruster_curve(at_14v, table, ("h-front-starboard",))
    d = dataclasses.replace(d, electrical=dataclasses.replace(d.electrical, battery=None))
    assert d.electrical.voltage_v is None
    # No voltage named: the table's highest (16 V), where its forward full throttle is 2 kgf × 16/12.
    none_named = set_supply(d, supply_voltage_v=None, hotel_load_w=0.0)
    # (The table's values are written to 6 significant digits, hence the tolerance.)
    assert none_named.thrusters[0].max_forward_n == pytest.approx(2.0 * 16 / 12 * catalog.KGF_N, rel=1e-5)
    at_13 = set_supply(d, supply_voltage_v=13.0, hotel_load_w=0.0)
    assert at_13.thrusters[0].max_forward_n == pytest.approx(2.0 * 13 / 12 * catalog.KGF_N, rel=1e-5)
    with pytest.raises(DesignError, match="outside the mine table") as err:
        set_supply(d, supply_voltage_v=20.0, hotel_load_w=0.0)
    assert err.value.field == "electrical.supply_voltage_v"

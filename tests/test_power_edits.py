"""Power edits (``studio.vehicle.power_edits``) and the Compare rows that say what a missing figure needs.

References: the catalog's own curve at the voltage (``catalog.voltage_curve``) and the design loader
(``studio.io.design_yaml``), which fills a model's limits by another path; a hand sum of the point masses
for the CG; the battery's energy over the load for the endurance.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from studio.errors import DesignError
from studio.io.design_yaml import design_from_dict, design_to_dict
from studio.io.presets import load_preset
from studio.sim.compare import compare, endurance_needs, markdown_table, power_needs
from studio.vehicle import catalog
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Battery
from studio.vehicle.power_edits import remove_battery, set_battery, set_supply, set_thruster_model


@pytest.fixture(scope="module")
def oval():
    return load_preset("paper-oval-hover")


def _battery(voltage_v: float = 14.8, **changes) -> Battery:
    base = {
        "energy_wh": 100.0,
        "voltage_v": voltage_v,
        "mass_kg": 3.0,
        "volume_m3": 0.0,
        "position_m": (0.0, 0.0, 0.05),
    }
    return Battery(**(base | changes))


def test_a_model_fills_the_thruster_from_the_catalog_at_the_design_voltage(oval) -> None:
    design = set_battery(oval, _battery(14.8))
    new = set_thruster_model(design, "h-front-port", "T100")
    t = new.thrusters[new.thruster_names.index("h-front-port")]
    at = catalog.voltage_curve("T100", 14.8)
    assert (t.model, t.max_forward_n, t.max_reverse_n) == ("T100", at.max_forward_n, at.max_reverse_n)
    assert (t.mass_kg, t.volume_m3, t.time_constant_s) == (0.295, 0.000160, 0.08)
    # The loader fills a model's limits by its own path: the saved file, its limits dropped, loads the same.
    data = design_to_dict(new)
    for item in data["thrusters"]:
        for key in ("max_forward_n", "max_reverse_n", "time_constant_s", "mass_kg", "volume_m3"):
            item.pop(key, None) if item.get("model") else None
    again = design_from_dict(data)
    assert again.thrusters == new.thrusters
    # Only that thruster changed; the total mass is kept.
    assert [x for x in new.thrusters if x.name != "h-front-port"] == [
        x for x in design.thrusters if x.name != "h-front-port"
    ]
    assert new.mass.mass_kg == oval.mass.mass_kg


def test_the_battery_voltage_refills_supply_following_thrusters_only(oval) -> None:
    t100 = set_thruster_model(oval, "v-top-aft", "T100")
    nominal = t100.thrusters[t100.thruster_names.index("v-top-aft")]
    assert nominal.max_forward_n == catalog.CATALOG["T100"].max_forward_n  # 12 V nominal, no supply named
    fitted = set_battery(t100, _battery(16.0))
    t = fitted.thrusters[fitted.thruster_names.index("v-top-aft")]
    assert t.max_forward_n == catalog.voltage_curve("T100", 16.0).max_forward_n > nominal.max_forward_n
    # T200-12V is pinned to 12 V: a battery of another voltage leaves it as it was.
    pinned = [x for x in fitted.thrusters if x.model == "T200-12V"]
    assert pinned and pinned == [x for x in t100.thrusters if x.model == "T200-12V"]
    assert remove_battery(fitted).thrusters == t100.thrusters


def test_the_battery_takes_the_place_of_the_component_of_its_name(oval) -> None:
    fitted = set_battery(oval, _battery())
    assert "battery" not in [c.name for c in fitted.mass.components]
    # Same mass at the same point: the CG by hand is unchanged (the hull's share is the same too).
    assert np.allclose(analyze(fitted).mass.centre_of_gravity_m, analyze(oval).mass.centre_of_gravity_m)
    moved = set_battery(oval, _battery(position_m=(-0.03, 0.0, 0.05)))
    shift = 3.0 * -0.03 / oval.mass.mass_kg  # x_CG moves by m·Δx / M
    assert analyze(moved).mass.centre_of_gravity_m[0] == pytest.approx(
        analyze(oval).mass.centre_of_gravity_m[0] + shift, abs=1e-12
    )


def test_bad_power_edits_name_the_field_and_change_nothing(oval) -> None:
    with pytest.raises(DesignError, match=r"thrusters\[1\]\.model: unknown thruster model 'T9000'"):
        set_thruster_model(oval, oval.thruster_names[1], "T9000")
    with pytest.raises(DesignError, match=r"^thruster: no thruster named"):
        set_thruster_model(oval, "nobody", "T100")
    fitted = set_battery(oval, _battery(14.8))
    with pytest.raises(
        DesignError, match=r"electrical\.supply_voltage_v: 12 V conflicts with the battery's 14\.8 V"
    ):
        set_supply(fitted, supply_voltage_v=12.0, hotel_load_w=0.0)
    with pytest.raises(DesignError, match=r"electrical\.hotel_load_w: must be"):
        set_supply(oval, supply_voltage_v=None, hotel_load_w=-1.0)
    t200 = set_thruster_model(oval, oval.thruster_names[0], "T200")
    with pytest.raises(DesignError, match=r"electrical\.supply_voltage_v: T200 at 30 V"):
        set_supply(t200, supply_voltage_v=30.0, hotel_load_w=0.0)
    with pytest.raises(DesignError, match=r"electrical\.battery: there is no battery to remove"):
        remove_battery(oval)


def test_compare_says_what_each_missing_figure_needs(oval) -> None:
    bare = dataclasses.replace(oval, name="bare")
    no_model = dataclasses.replace(
        set_thruster_model(set_battery(oval, _battery()), oval.thruster_names[2], None), name="no-model"
    )
    idle = dataclasses.replace(set_battery(oval, _battery()), name="idle")
    fitted = dataclasses.replace(
        set_supply(set_battery(oval, _battery()), supply_voltage_v=None, hotel_load_w=10.0), name="fitted"
    )
    a = analyze(idle)
    assert power_needs(analyze(bare)) is None
    assert power_needs(analyze(no_model)) == "needs thrusters[2].model: a catalog model with a curve"
    assert endurance_needs(analyze(bare), None) == "needs electrical.battery"
    # An endless figure (a battery no load drains) says the hotel load is what it lacks.
    assert endurance_needs(a, math.inf) == "no load drains the battery: needs electrical.hotel_load_w"
    assert endurance_needs(a, 5.0) is None
    c = compare([bare, no_model, fitted], simulate_rows=False)
    rows = {r.name: r for r in c.rows}
    hover = rows["endurance hovering"]
    f = analyze(fitted).performance.hover
    assert f.total_power_w is not None
    assert hover.values[2] == pytest.approx(100.0 / (f.total_power_w + 10.0), rel=1e-12)
    table = markdown_table(c)
    line = next(x for x in table.splitlines() if x.startswith("| endurance hovering"))
    cells = [x.strip() for x in line.strip("|").split("|")]
    assert cells[1] == "— (needs electrical.battery)"
    assert cells[2] == "— (needs thrusters[2].model: a catalog model with a curve)"
    assert cells[3].startswith(f"{hover.values[2]:.4g}")
    assert rows["hover power"].missing[1] == "needs thrusters[2].model: a catalog model with a curve"

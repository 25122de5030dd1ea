"""The Analysis report says, per power case, which thrusters carry the load and why the others idle (issue
21, item 1) — the same words as the power report's ``PowerCase.load``, one truth for the report, the
studio's Analysis tab (which shows this report) and the JSON."""

from __future__ import annotations

import dataclasses

from studio.io.presets import load_preset
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Battery, Electrical
from studio.vehicle.report import text_report


def test_each_power_case_says_which_thrusters_carry_it_and_why_the_others_idle() -> None:
    # The paper's oval 0.4 kg heavy on a 14.8 V battery: its top verticals blow into the hull (9 % of
    # their reverse thrust gets through), so the least-power hover rides on the bottom pair.
    d = load_preset("paper-oval-hover")
    d = dataclasses.replace(
        d,
        mass=dataclasses.replace(d.mass, mass_kg=d.mass.mass_kg + 0.4),
        electrical=Electrical(
            battery=Battery(energy_wh=100.0, voltage_v=14.8, mass_kg=0.0, volume_m3=0.0, name="pack")
        ),
    )
    a = analyze(d)
    report = text_report(a)
    hover = a.performance.hover
    assert hover.load.startswith("carried by ")
    assert "v-bottom-starboard" in hover.load and "v-bottom-port" in hover.load
    assert "v-top-front idles" in hover.load and "jet keeps 9%" in hover.load
    lines = report.splitlines()
    at = next(i for i, line in enumerate(lines) if line.strip().startswith("hover "))
    assert lines[at + 1].strip() == hover.load
    for case in a.performance.cases:
        assert case.load and case.load in report

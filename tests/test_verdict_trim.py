"""The verdict's trim and endurance lines: static trim and BG against a hand calculation and a brute-force
search for a displaced battery, red beyond 5°, and the same figures in the Analysis report (one truth)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from studio.io.presets import load_preset
from studio.vehicle.analysis import analyze
from studio.vehicle.design import Battery, Design, Electrical, PointMass
from studio.vehicle.endurance import endurance_figure
from studio.vehicle.report import text_report
from studio.vehicle.trim import static_trim
from studio.vehicle.verdict import trim_text, verdict


def _battery_moved(name: str, dx_m: float) -> Design:
    d = load_preset(name)
    comps = tuple(
        dataclasses.replace(c, position_m=(c.position_m[0] + dx_m, *c.position_m[1:]))
        if c.name == "battery"
        else c
        for c in d.mass.components
    )
    return dataclasses.replace(d, mass=dataclasses.replace(d.mass, components=comps))


def _hand(design: Design) -> tuple[np.ndarray, np.ndarray, float, float]:
    """CG, CB, W and B of an oval-hull design from its numbers alone: the hull's share of the mass and its
    volume 4/3·π·abc at the hull centre, every thruster and component a point."""
    h = design.hull
    assert h.shape == "oval" and h.centre_m == (0.0, 0.0, 0.0)
    assert h.length_m is not None and h.width_m is not None and h.height_m is not None
    pts = [(t.mass_kg, t.position_m) for t in design.thrusters] + [
        (c.mass_kg, c.position_m) for c in design.mass.components
    ]
    m = design.mass.mass_kg
    cg = sum((mi * np.array(r) for mi, r in pts), np.zeros(3)) / m  # the hull's share sits at 0
    v_hull = 4.0 / 3.0 * math.pi * h.length_m * h.width_m * h.height_m / 8.0
    vols = [(t.volume_m3, t.position_m) for t in design.thrusters]
    v = v_hull + sum(vi for vi, _ in vols)
    cb = sum((vi * np.array(r) for vi, r in vols), np.zeros(3)) / v
    rho, g = design.water.density_kg_m3, design.water.gravity_m_s2
    return cg, cb, m * g, rho * g * v


def test_trim_and_bg_of_the_default_vehicle_with_its_battery_30_mm_aft_match_the_hand_calculation() -> None:
    design = _battery_moved("paper-oval-hover", -0.03)
    t = static_trim(analyze(design))
    cg, cb, w, b = _hand(design)
    bg = cg[2] - cb[2]
    assert t.bg_m == pytest.approx(bg, rel=1e-9)
    # Held level, the pitch moment is M = −(W·x_G − B·x_B): the battery's 3 kg × 30 mm × g, nose up.
    assert t.pitch_moment_nm == pytest.approx(-(w * cg[0] - b * cb[0]), rel=1e-9)
    assert t.pitch_moment_nm == pytest.approx(3.0 * 0.03 * 9.81, rel=0.01)
    assert t.roll_moment_nm == pytest.approx(0.0, abs=1e-12)
    # Neutral (W ≈ B): tan θ = m_b·δ/(m·BG), the closed form of the module docstring.
    closed = math.atan(3.0 * 0.03 / (design.mass.mass_kg * bg))
    assert t.pitch_rad is not None and t.pitch_rad == pytest.approx(closed, rel=2e-3)
    assert math.degrees(t.pitch_rad) == pytest.approx(32.05, abs=0.05)
    assert t.roll_rad == pytest.approx(0.0, abs=1e-12)


def test_the_static_pitch_is_where_a_brute_force_scan_finds_the_restoring_moment_vanish_and_restore() -> None:
    design = _battery_moved("paper-oval-hover", -0.03)
    t = static_trim(analyze(design))
    cg, cb, w, b = _hand(design)
    d = w * cg - b * cb
    thetas = np.linspace(-math.pi / 2, math.pi / 2, 2_000_001)
    # Gravity in the body frame at pitch θ is (−sin θ, 0, cos θ) (Fossen 2021, Eq. 4.6); the moment of
    # weight and buoyancy about y is (d × g_b)_y = d_z·(−sin θ) − d_x·cos θ.
    m_y = d[2] * -np.sin(thetas) - d[0] * np.cos(thetas)
    k = int(np.argmin(np.abs(m_y)))
    assert m_y[k - 1] > 0.0 > m_y[k + 1]  # nose-up moment below it, nose-down above: a stable rest
    assert t.pitch_rad == pytest.approx(float(thetas[k]), abs=2e-6)


def test_the_verdict_says_the_trim_the_moment_and_what_levels_it() -> None:
    a = analyze(_battery_moved("paper-oval-hover", -0.03))
    line = next(v for v in verdict(a) if v.key == "trim")
    assert line.level == "error"  # 32° is beyond 5°
    assert "pitch +32.1° nose up" in line.text
    assert "0.883 N·m nose up" in line.text
    assert "BG +9.5 mm" in line.text
    assert "move battery 30.0 mm forward" in line.text
    t = static_trim(a)
    assert t.leveller.name == "battery" and t.leveller.shift_m is not None
    assert t.leveller.shift_m[0] == pytest.approx(0.03, rel=1e-6)


def test_a_level_vehicle_has_a_green_trim_line() -> None:
    line = next(v for v in verdict(analyze(load_preset("paper-oval-hover"))) if v.key == "trim")
    assert line.level == "ok" and line.text.startswith("level") and "BG +9.5 mm" in line.text


def test_a_torpedo_hanging_nose_up_gets_a_red_trim_line() -> None:
    shipped = next(v for v in verdict(analyze(load_preset("torpedo-auv"))) if v.key == "trim")
    assert shipped.level == "ok"  # the preset as shipped trims 0.2° nose up
    # Its 6 kg battery 70 mm further aft: tan θ = 6·0.07/(39.694·BG 6.8 mm) — the issue's ≈ 57° nose up.
    a = analyze(_battery_moved("torpedo-auv", -0.07))
    t = static_trim(a)
    assert t.pitch_rad is not None and 55.0 < math.degrees(t.pitch_rad) < 59.0
    line = next(v for v in verdict(a) if v.key == "trim")
    assert line.level == "error"
    assert "nose up" in line.text and "N·m nose up" in line.text and "move battery" in line.text


def test_the_report_shows_the_verdicts_trim_figures() -> None:
    a = analyze(_battery_moved("paper-oval-hover", -0.03))
    text, _ = trim_text(static_trim(a))
    report = text_report(a)
    assert report.count(text) == 2  # the verdict's line and the report's Trim line, one function
    assert "pitch M = +0.8829 N·m" in report


def _with_battery(design: Design, **changes) -> Design:
    """Replace the design's 'battery' component by an electrical battery of the same mass and place."""
    comp = next(c for c in design.mass.components if c.name == "battery")
    battery = Battery(
        energy_wh=300.0, voltage_v=12.0, mass_kg=comp.mass_kg, volume_m3=0.002, position_m=comp.position_m
    )
    rest = tuple(c for c in design.mass.components if c.name != "battery")
    return dataclasses.replace(
        design,
        mass=dataclasses.replace(design.mass, components=rest),
        electrical=Electrical(battery=battery, hotel_load_w=5.0),
        **changes,
    )


def test_without_a_battery_the_verdict_has_no_endurance_line_and_the_report_names_the_field() -> None:
    a = analyze(load_preset("paper-oval-hover"))
    assert a.design.electrical.battery is None
    assert [v for v in verdict(a) if v.key == "endurance"] == []
    assert "electrical.battery" in endurance_figure(a).text()


def test_the_endurance_line_names_a_thruster_without_a_power_curve() -> None:
    d = _with_battery(load_preset("torpedo-auv"))
    bare = dataclasses.replace(d.thrusters[0], model=None)
    d = dataclasses.replace(d, thrusters=(bare, *d.thrusters[1:]))
    line = next(v for v in verdict(analyze(d)) if v.key == "endurance")
    assert "thrusters[].model" in line.text and "stern" in line.text


def test_the_endurance_figure_is_the_power_reports_hover_case_in_verdict_and_report() -> None:
    d = _with_battery(load_preset("torpedo-auv"))
    a = analyze(d)
    line = next(v for v in verdict(a) if v.key == "endurance")
    fresh = analyze(d)
    hover = fresh.performance.hover  # the power report, computed on its own
    assert hover.endurance_h is not None and math.isfinite(hover.endurance_h)
    assert hover.total_power_w is not None
    figure = endurance_figure(a)
    assert figure.hours == pytest.approx(hover.endurance_h, rel=1e-12)
    # E / (P + hotel): the definition, by hand from the case's power.
    assert figure.hours == pytest.approx(300.0 / (hover.total_power_w + 5.0), rel=1e-12)
    assert f"{hover.endurance_h:.2f} h hovering" in line.text
    assert endurance_figure(fresh).text() in text_report(fresh)
    assert line.text == endurance_figure(fresh).text()


def test_when_no_component_can_move_far_enough_the_mass_to_add_levels_it() -> None:
    d = load_preset("paper-oval-hover")
    # Heavy aft thrusters (4 kg each, the total unchanged): the battery would have to move 0.24 m forward,
    # out of the hull there (50 mm below the axis of a 0.26 m half-length ellipsoid).
    thrusters = tuple(
        dataclasses.replace(t, mass_kg=4.0) if t.name.startswith("h-aft") else t for t in d.thrusters
    )
    heavy = dataclasses.replace(d, thrusters=thrusters)
    a = analyze(heavy)
    t = static_trim(a)
    assert t.leveller.kind == "none"
    assert "battery would need" in t.leveller.text and "forward" in t.leveller.text
    x = 0.8 * 0.26
    mass = t.pitch_moment_nm / (9.81 * x)  # m·g·x balances the nose-up moment M = −d_x
    assert f"add {mass * 1e3:.0f} g at x = {x * 1e3:.0f} mm (forward)" in t.leveller.text
    pod = PointMass("added", mass, (x, 0.0, 0.0))
    spec = heavy.mass
    levelled = dataclasses.replace(
        heavy, mass=dataclasses.replace(spec, mass_kg=spec.mass_kg + mass, components=(*spec.components, pod))
    )
    pitch = analyze(levelled).hydrostatics.trim_pitch_rad
    assert pitch is not None and abs(pitch) < 1e-9

"""The power report says when a steady case holds the vehicle at a level attitude it cannot keep.

Every steady case of the report (``studio.vehicle.performance``) is the vehicle level in a flow from
ahead. A vehicle whose thrusters make no pure pitch (or yaw) moment is held level only by its own
stability, and above the speed where straight motion turns open-loop unstable in that plane (the Munk
moment outgrowing the restoring moment and the fins: ``Analysis.open_loop``) nothing holds it: its
station-keeping watts there are for an attitude it does not keep. The BlueROV2-like preset is such a
vehicle (4 vectored horizontal and 2 vertical thrusters: pitch is not controlled, and it is open-loop
stable up to 0.622 m/s); before this, its report said "station keeping 0.8 m/s 32.7 W" while the simulator,
holding station in that current, pitched away to 59° and drew 73 W.

The independent reference is the simulator: the 6-DoF nonlinear integration with its departure watch
(``studio.sim.departure``), which knows nothing of the linearised open-loop analysis the report uses.
"""

from __future__ import annotations

import numpy as np
import pytest

from studio.io.presets import load_preset, preset_names
from studio.sim.compare import compare
from studio.sim.simulate import simulate
from studio.vehicle.analysis import analyze
from studio.vehicle.performance import level_limit, power_case
from studio.vehicle.report import text_report

ROV = "vectored-6-rov"


@pytest.fixture(scope="module")
def rov():
    return analyze(load_preset(ROV))


def test_the_rov_cannot_stay_level_above_its_open_loop_pitch_limit(rov):
    limit = level_limit(rov)
    assert limit is not None and limit.plane == "pitch"
    assert limit.stable_up_to_m_s == rov.open_loop.pitch.stable_up_to_m_s
    assert 0.55 < limit.stable_up_to_m_s < 0.7  # 0.622 m/s
    p = rov.performance
    assert p.level_limit == limit
    assert not p.hover.level
    for case in (*p.station_keeping, *p.transit):
        if case.speed_m_s > limit.stable_up_to_m_s:
            assert case.level.startswith(f"cannot stay level at {case.speed_m_s:g} m/s: pitch")
            assert f"{limit.stable_up_to_m_s:.3g} m/s" in case.level
        else:
            assert case.level == ""
    assert {c.speed_m_s for c in p.cases if c.level} == {0.8, 1.2}
    (found,) = [f for f in p.findings if f.code == "cannot-stay-level"]
    assert found.severity == "warning" and found.subject == "pitch"
    assert found.numbers["stable_up_to_m_s"] == limit.stable_up_to_m_s
    assert "the cases at 0.8, 1.2 m/s" in found.text
    assert f"the surge top speed {p.top_speeds_m_s[0]:.3g} m/s" in found.text
    data = p.to_dict()
    assert data["level_limit"] == {"plane": "pitch", "stable_up_to_m_s": limit.stable_up_to_m_s}
    assert [c["level"] is not None for c in data["cases"]] == [bool(c.level) for c in p.cases]


@pytest.mark.parametrize(("speed", "departs"), [(0.4, False), (0.8, True)])
def test_the_simulator_holding_station_agrees(rov, speed, departs):
    """Holding station heading into a current, pose tracked level: below the limit the vehicle stays
    level; above it the departure watch finds a pitch departure and the attitude goes."""
    run = simulate(rov, duration_s=20.0, target=(0.0,) * 6, current_ned_m_s=(-speed, 0.0, 0.0))
    assert not run.diverged
    pitch = np.abs(run.attitude_rpy_rad[:, 1])
    if departs:
        assert run.departure is not None and run.departure.plane == "pitch"
        limit = level_limit(rov)
        assert limit is not None and run.departure.speed_m_s > limit.stable_up_to_m_s - 0.05
        assert np.degrees(pitch[-1]) > 20.0
    else:
        assert run.departure is None
        assert np.degrees(pitch.max()) < 5.0


def test_the_report_and_compare_say_it(rov):
    text = text_report(rov)
    assert "! cannot stay level at 0.8 m/s: pitch is open-loop unstable above 0.622 m/s" in text
    assert "keeps only up to 0.622 m/s: pitch is open-loop unstable above it and not controllable" in text
    cmp = compare([load_preset(ROV), load_preset("vectored-8-heavy-rov")], simulate_rows=False)
    rows = {r.name: r.values for r in cmp.rows}
    assert rows["station-keeping power in 0.8 m/s current"][0] == "cannot stay level"
    assert rows["endurance in 1.2 m/s current"][0] == "cannot stay level"  # as "cannot hold" is said
    assert isinstance(rows["station-keeping power in 0.4 m/s current"][0], float)
    assert isinstance(rows["station-keeping power in 0.8 m/s current"][1], float)


@pytest.mark.parametrize("name", preset_names())
def test_a_vehicle_that_controls_pitch_and_yaw_has_no_limit(name):
    a = analyze(load_preset(name))
    lost = {"pitch", "yaw"} & set(a.allocation.uncontrollable_dofs)
    case = power_case(a, "s", "station-keeping", 1.2)
    if lost:
        assert level_limit(a) is not None
        return
    assert level_limit(a) is None and case.level == ""
    assert "open_loop" not in vars(a)  # the report never asked for the open-loop analysis

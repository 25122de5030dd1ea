"""``SimModel.with_current`` carries what does not depend on the current, and what it carries is what a
fresh computation on the moved model gives (issue 24: the closed loop's set-up hashed the model again for
every run in a current)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from studio.io.presets import load_preset, preset_names
from studio.sim.model import SimModel
from studio.vehicle.analysis import analyze


@pytest.mark.parametrize("name", preset_names())
def test_with_current_carries_what_the_current_leaves_alone(name):
    model = SimModel.from_analysis(analyze(load_preset(name)))
    key, planes = model.still_water_key, model.linear_planes()
    moved = model.with_current(np.array([0.1, -0.4, 0.05]))
    assert moved.still_water_key is key and moved.linear_planes() is planes
    np.testing.assert_array_equal(moved.arrays.current_ned_m_s, [0.1, -0.4, 0.05])
    # A copy of the moved model without its cache computes both afresh: the same digest, the same planes.
    fresh = dataclasses.replace(moved)
    assert "still_water_key" not in fresh.__dict__
    assert fresh.still_water_key == key
    for speed in (0.0, 0.7, 2.0):
        for plane in ("pitch", "yaw"):
            np.testing.assert_array_equal(
                fresh.linear_planes().eigenvalues(plane, speed), planes.eigenvalues(plane, speed)
            )


def test_runs_in_many_currents_share_one_digest():
    model = SimModel.from_analysis(analyze(load_preset()))
    first = model.with_current(np.array([0.0, 0.3, 0.0]))
    second = first.with_current(np.array([0.2, 0.0, 0.0]))
    assert first.still_water_key is model.still_water_key is second.still_water_key
    assert first.linear_planes() is model.linear_planes() is second.linear_planes()
    assert dataclasses.replace(second).still_water_key == model.still_water_key

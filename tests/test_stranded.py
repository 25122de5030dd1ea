"""Thrusters a new hull leaves hanging off it (issue 22 item 5), against hand calculations."""

from __future__ import annotations

import numpy as np
import pytest

from studio.geometry.surface import HullSurface
from studio.io.presets import load_preset
from studio.vehicle.analysis import vehicle_hull
from studio.vehicle.checks import off_hull_limit_m, stranded


def test_the_limit_is_the_ducts_reach_and_a_bracket_or_the_stand_off_it_had() -> None:
    # A T200 (D = 76 mm): its duct reaches 38 mm, a bracket 19 mm more.
    assert off_hull_limit_m(0.076) == pytest.approx(0.057)
    assert off_hull_limit_m(0.076, 0.03) == pytest.approx(0.057)  # a closer mount changes nothing
    assert off_hull_limit_m(0.076, 0.08) == pytest.approx(0.099)  # a thruster on an 80 mm pylon keeps it


def _capsule_standoff(points_m: np.ndarray, half_length_m: float, radius_m: float) -> np.ndarray:
    """Distance from each point to a capsule along x (closed form: to its axis segment, less the radius)."""
    on_axis = np.clip(points_m[:, 0], -half_length_m, half_length_m)
    axis = np.stack([on_axis, np.zeros(len(points_m)), np.zeros(len(points_m))], axis=1)
    return np.linalg.norm(points_m - axis, axis=1) - radius_m


def test_a_slimmer_torpedo_strands_the_horizontal_thrusters_of_the_oval() -> None:
    design = load_preset()  # the oval, 520 × 250 × 200 mm
    old = HullSurface(vehicle_hull(design).mesh)
    points = np.array([t.position_m for t in design.thrusters], dtype=float)
    old_off = np.array([old.offset_of(p) for p in points])
    # A 0.8 m torpedo, 160 mm across: the horizontals at y = ±0.15 m stand 150 − 80 = 70 mm off it.
    new_off = _capsule_standoff(points, 0.32, 0.08)
    hanging = dict(stranded(design, old_off, new_off))
    assert set(hanging) == {"h-front-starboard", "h-front-port", "h-aft-starboard", "h-aft-port"}
    assert hanging["h-front-starboard"] == pytest.approx(0.07)
    # The oval itself strands none.
    assert stranded(design, old_off, old_off) == ()

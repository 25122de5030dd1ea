"""Centre of thrust vs centre of drag: the thrust line really carries the least-effort thrust's moment."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from studio.physics.alignment import thrust_drag_alignment
from studio.physics.allocation import allocation_matrix


def _random_layout(seed: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-0.3, 0.3, (n, 3))
    d = rng.normal(size=(n, 3))
    return allocation_matrix(pos, d / np.linalg.norm(d, axis=1, keepdims=True))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10_000), st.integers(3, 12), st.tuples(*[st.floats(-0.05, 0.05)] * 3))
def test_thrust_line_reproduces_the_moment(seed, n, centre) -> None:
    b = _random_layout(seed, n)
    c_d = np.tile(centre, (3, 1))
    for k, al in enumerate(thrust_drag_alignment(b, c_d)):
        if not al.attainable:
            continue
        # An attainable axis has its thrust line, offset and parasitic moment.
        assert al.centre_of_thrust_m is not None and al.offset_m is not None
        assert al.parasitic_moment_nm_per_n is not None
        e = np.eye(3)[k]
        f = np.linalg.pinv(b[:3]) @ e  # least-norm thrust for a unit force along e_k
        moment = b[3:] @ f
        # The reported point lies on the line of action: what remains of M is a moment about e_k itself.
        rest = moment - np.cross(al.centre_of_thrust_m, e)
        # Rounding is relative to the moment, which a near-singular layout makes large (115 N·m per N seen).
        scale = max(1.0, float(np.linalg.norm(moment)))
        assert np.linalg.norm(np.cross(rest, e)) < 1e-9 * scale
        np.testing.assert_allclose(al.parasitic_moment_nm_per_n, moment - np.cross(c_d[k], e), atol=1e-9)
        assert al.centre_of_thrust_m[k] == pytest.approx(c_d[k, k])
        assert al.offset_m[k] == 0.0
        perpendicular = (al.centre_of_thrust_m - c_d[k]) - (al.centre_of_thrust_m - c_d[k]) @ e * e
        assert al.offset_distance_m == pytest.approx(np.linalg.norm(perpendicular), abs=1e-12)
        assert al.extra_thrust_n_per_n is None or al.extra_thrust_n_per_n >= 0.0


def test_each_axis_finds_its_own_offset() -> None:
    # Sway thrusters 5 cm forward of the drag centre, heave thrusters' line 3 cm to starboard.
    pos = np.array(
        [
            [0.05, 0.0, 0.1],
            [0.05, 0.0, -0.1],
            [0.2, 0.03, 0.0],
            [-0.2, 0.03, 0.0],
            [0.0, 0.2, 0.0],
            [0.0, -0.2, 0.0],
        ]
    )
    d = np.array([[0, 1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1], [1, 0, 0], [1, 0, 0]], dtype=float)
    surge, sway, heave = thrust_drag_alignment(allocation_matrix(pos, d), np.zeros((3, 3)))
    assert surge.offset_distance_m == pytest.approx(0.0, abs=1e-12)
    assert sway.centre_of_thrust_m == pytest.approx([0.05, 0.0, 0.0])
    assert heave.centre_of_thrust_m == pytest.approx([0.0, 0.03, 0.0])
    # A unit sway force 5 cm ahead of the drag line yaws the vehicle: N = x·Y = +0.05 N·m per N.
    assert sway.parasitic_moment_nm_per_n == pytest.approx([0.0, 0.0, 0.05])
    # Unit heave force (down, +z) 3 cm to starboard rolls it: K = y·Z = +0.03 N·m per N.
    assert heave.parasitic_moment_nm_per_n == pytest.approx([0.03, 0.0, 0.0])


def test_no_force_along_an_axis_is_reported_unattainable() -> None:
    b = allocation_matrix(np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]]), np.array([[1.0, 0, 0], [1.0, 0, 0]]))
    surge, sway, heave = thrust_drag_alignment(b, np.zeros((3, 3)))
    assert surge.attainable and not sway.attainable and not heave.attainable
    assert sway.centre_of_thrust_m is None and sway.extra_thrust_n_per_n is None

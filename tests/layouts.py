"""Hand-built thruster layouts shared by the allocation and envelope tests (B written out by hand)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

from studio.physics.allocation import allocation_matrix

C45 = math.sqrt(0.5)
L_REF_M = 0.3

# ----------------------------------------------------------------------------------------------------
# Hand-built layouts. Column i of B is [d_i; r_i x d_i] with r x d = (ry dz - rz dy, rz dx - rx dz,
# rx dy - ry dx); each B below is that product worked out by hand.

# 4 thrusters: surge at y = ±0.15 pointing +x, heave at x = ±0.2 pointing +z (down).
FOUR_POSITIONS_M = np.array([[0.0, 0.15, 0.0], [0.0, -0.15, 0.0], [0.2, 0.0, 0.0], [-0.2, 0.0, 0.0]])
FOUR_DIRECTIONS = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
FOUR_B = np.array(
    [
        [1.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 1.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, -0.2, 0.2],
        [-0.15, 0.15, 0.0, 0.0],
    ]
)

# 4 vectored horizontal thrusters at the corners (±0.2, ±0.1, 0) of a rectangle, at 45 degrees.
HORIZONTAL_POSITIONS_M = np.array([[0.2, 0.1, 0.0], [0.2, -0.1, 0.0], [-0.2, 0.1, 0.0], [-0.2, -0.1, 0.0]])
HORIZONTAL_DIRECTIONS = np.array([[C45, -C45, 0.0], [C45, C45, 0.0], [C45, C45, 0.0], [C45, -C45, 0.0]])
# For these, N = rx dy - ry dx = ±0.3 c and K = M = 0 (they lie in z = 0 and push in it).
HORIZONTAL_B = np.array(
    [
        [C45, C45, C45, C45],
        [-C45, C45, C45, -C45],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [-0.3 * C45, 0.3 * C45, -0.3 * C45, 0.3 * C45],
    ]
)

# 6 thrusters (BlueROV2 standard): the 4 vectored + 2 vertical at (0, ±0.15, 0): K = ry, M = -rx = 0.
SIX_POSITIONS_M = np.vstack([HORIZONTAL_POSITIONS_M, [[0.0, 0.15, 0.0], [0.0, -0.15, 0.0]]])
SIX_DIRECTIONS = np.vstack([HORIZONTAL_DIRECTIONS, [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]])
SIX_B = np.hstack(
    [
        HORIZONTAL_B,
        np.array([[0, 0], [0, 0], [1.0, 1.0], [0.15, -0.15], [0.0, 0.0], [0, 0]]),
    ]
)

# 8 thrusters (BlueROV2 heavy): the 4 vectored + 4 vertical at (±0.1, ±0.2, 0): K = ry, M = -rx.
HEAVY_POSITIONS_M = np.vstack(
    [HORIZONTAL_POSITIONS_M, [[0.1, 0.2, 0.0], [0.1, -0.2, 0.0], [-0.1, 0.2, 0.0], [-0.1, -0.2, 0.0]]]
)
HEAVY_DIRECTIONS = np.vstack([HORIZONTAL_DIRECTIONS, np.tile([0.0, 0.0, 1.0], (4, 1))])
HEAVY_B = np.hstack(
    [
        HORIZONTAL_B,
        np.array(
            [
                [0, 0, 0, 0],
                [0, 0, 0, 0],
                [1.0, 1.0, 1.0, 1.0],
                [0.2, -0.2, 0.2, -0.2],
                [-0.1, -0.1, 0.1, 0.1],
                [0, 0, 0, 0],
            ]
        ),
    ]
)


@st.composite
def layouts(draw: st.DrawFn, max_n: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Thruster positions (N, 3) in m and unit directions (N, 3), optionally planar.

    Coordinates and direction components below 1 mm (1e-3) are snapped to exactly 0: exact
    symmetries (a thruster on the centre line) are kept, while "almost symmetric" layouts, where rank
    and reachability sit within rounding of any threshold and the LP oracle's own 1e-7 tolerance,
    are left out.
    """
    n = draw(st.integers(1, max_n))
    coord = st.floats(-0.5, 0.5, allow_nan=False)
    positions = np.array(draw(st.lists(st.tuples(coord, coord, coord), min_size=n, max_size=n)))
    positions[np.abs(positions) < 1e-3] = 0.0
    angle = st.floats(-math.pi, math.pi, allow_nan=False)
    angles = np.array(draw(st.lists(st.tuples(angle, angle), min_size=n, max_size=n)))
    polar, azimuth = angles[:, 0], angles[:, 1]
    directions = np.stack(
        [np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)], axis=1
    )
    if draw(st.booleans()):
        # Everything in the z = 0 plane: a structurally rank-deficient layout.
        positions[:, 2] = 0.0
        directions[:, 2] = 0.0
    directions[np.abs(directions) < 1e-3] = 0.0
    directions[np.linalg.norm(directions, axis=1) < 1e-3] = [1.0, 0.0, 0.0]
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return positions, directions


def random_layout(rng: np.random.Generator, n: int, kind: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    positions = rng.uniform(-0.5, 0.5, (n, 3))
    directions = rng.normal(size=(n, 3))
    if kind == 1:  # planar: no roll, pitch or heave
        positions[:, 2] = 0.0
        directions[:, 2] = 0.0
    elif kind == 2:  # half the thrusters vertical
        directions[: n // 2] = [0.0, 0.0, 1.0]
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    hi = rng.uniform(0.5, 5.0, n)
    lo = -0.78 * hi
    if kind == 3:  # some unidirectional thrusters
        lo[: n // 2] = 0.0
    return allocation_matrix(positions, directions), lo, hi

"""The grid under the vehicle, drawn as line segments (``studio.ui.grid.grid_segments``): every cell line of
the square once, the section lines apart from them, each from one edge of the square to the other."""

from __future__ import annotations

import numpy as np
import pytest

from studio.ui.grid import GRID_CELL_M, GRID_SECTION_M, GRID_SIZE_M, grid_segments


def _offsets(segments: np.ndarray) -> tuple[list[float], list[float]]:
    """The y of the lines along x and the x of the lines along y, each checked to span the square."""
    half = 0.5 * GRID_SIZE_M
    along_x = segments[np.isclose(segments[:, 0, 1], segments[:, 1, 1])]
    along_y = segments[np.isclose(segments[:, 0, 0], segments[:, 1, 0])]
    assert len(along_x) + len(along_y) == len(segments) and len(along_x) == len(along_y)
    np.testing.assert_allclose(along_x[:, :, 0], [[-half, half]] * len(along_x), atol=1e-6)
    np.testing.assert_allclose(along_y[:, :, 1], [[-half, half]] * len(along_y), atol=1e-6)
    assert np.all(segments[:, :, 2] == 0.0)
    return sorted(along_x[:, 0, 1].tolist()), sorted(along_y[:, 0, 0].tolist())


def test_the_grid_has_every_cell_and_section_line_once() -> None:
    cells, sections = grid_segments(GRID_SIZE_M, GRID_CELL_M, GRID_SECTION_M)
    (cy, cx), (sy, sx) = _offsets(cells), _offsets(sections)
    assert cy == cx and sy == sx
    # 4 m at 0.1 m: 41 lines each way, 9 of them sections (every 0.5 m, the edges and the centre included).
    every = np.linspace(-2.0, 2.0, 41)
    np.testing.assert_allclose(sorted(cy + sy), every, atol=1e-6)
    np.testing.assert_allclose(sy, np.linspace(-2.0, 2.0, 9), atol=1e-6)
    assert len(cy) == 32  # no section line drawn again as a cell line


def test_a_section_must_be_whole_cells() -> None:
    with pytest.raises(ValueError, match="section_m"):
        grid_segments(4.0, 0.1, 0.25)

"""The grid under the vehicle, drawn as line segments: its cells and, darker, its sections.

viser's own grid (``add_grid``) is a plane whose shader works out the lines at every pixel it covers. On a
software renderer (SwiftShader, llvmpipe: a machine without a GPU, and the tests' chromium) that cost
10-20 ms of browser CPU in each 1280x800 frame of the studio's page, a quarter of the frame (the two
alternated in one page, drawn back to back: 48.5-59.2 against 34.2-44.2 ms; ``benchmarks/ui_latency.py``
prints a frame's cost). Line segments shade only the pixels of the lines, so they cost next to nothing,
and the vehicle's pose reaches the page more often while it animates. They are drawn in viser's grid
colours, a pixel wide (the sections one and a half), over the same square; with a GPU nothing changes.
"""

from __future__ import annotations

import math

import numpy as np
import viser

__all__ = ["GRID_CELL_M", "GRID_SECTION_M", "GRID_SIZE_M", "add_grid_lines", "grid_segments"]

#: The grid: a square of this side (m) in the body's x-y plane, a line every cell and a darker one every
#: section, in the colours of viser's ``add_grid`` defaults.
GRID_SIZE_M = 4.0
GRID_CELL_M = 0.1
GRID_SECTION_M = 0.5
GRID_CELL_RGB = (200, 200, 200)
GRID_SECTION_RGB = (140, 140, 140)


def grid_segments(size_m: float, cell_m: float, section_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Return the lines of a square grid of side ``size_m`` centred on the origin in the x-y plane (z = 0): the
    cells' (every ``cell_m``) and the sections' (every ``section_m``, a whole number of cells), each (K, 2, 3)
    segments from one edge to the other, a line parallel to x and one to y at each offset. A section line is
    not drawn again as a cell line."""
    per_section = round(section_m / cell_m)
    if per_section < 1 or not math.isclose(per_section * cell_m, section_m):
        raise ValueError(f"section_m must be a whole number of cells, got {section_m} with cells of {cell_m}")
    half = 0.5 * size_m
    last = math.floor(half / cell_m + 1e-9)  # the cells from the centre to an edge (rounding kept off)
    k = np.arange(-last, last + 1)
    offsets = k * cell_m
    on_section = k % per_section == 0

    def lines(at: np.ndarray) -> np.ndarray:
        along_x = np.zeros((at.size, 2, 3))
        along_x[:, 0, 0], along_x[:, 1, 0] = -half, half
        along_x[:, :, 1] = at[:, None]
        return np.concatenate([along_x, along_x[:, :, [1, 0, 2]]]).astype(np.float32)

    return lines(offsets[~on_section]), lines(offsets[on_section])


def add_grid_lines(
    scene: viser.SceneApi, name: str, *, position: tuple[float, float, float]
) -> viser.FrameHandle:
    """Add the grid to ``scene`` as a frame ``name`` at ``position`` (its plane z = 0 in the frame) holding its
    cells and sections (``name``/cells, ``name``/sections); return the frame, which moves the grid."""
    frame = scene.add_frame(name, show_axes=False, position=position)
    cells, sections = grid_segments(GRID_SIZE_M, GRID_CELL_M, GRID_SECTION_M)
    scene.add_line_segments(f"{name}/cells", cells, GRID_CELL_RGB, thickness=1.0, thickness_units="screen")
    scene.add_line_segments(
        f"{name}/sections", sections, GRID_SECTION_RGB, thickness=1.5, thickness_units="screen"
    )
    return frame

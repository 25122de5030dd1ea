"""One browser tab's camera and the floating verdict window that must not hide the selection.

``TabCamera`` frames the vehicle (and the envelopes when drawn) from a named view or the present direction,
follows the running vehicle, and floats the verdict window in a corner of the canvas where the selected
object is not (``verdict_corner``, a pure function of where the selection is on screen).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import viser

from studio.physics.quaternion import rotation_matrix
from studio.ui.host import StudioHost
from studio.ui.scene import bounding_sphere, envelope_points_m, frame_camera, vehicle_points_m

__all__ = [
    "ASPECT_TOLERANCE",
    "COVER_MARGIN_PX",
    "DEFAULT_ASPECT",
    "DEFAULT_FOV_RAD",
    "FRAME_MARGIN",
    "VERDICT_COLLAPSED_PX",
    "VERDICT_GAP_PX",
    "VERDICT_SIZE_PX",
    "TabCamera",
    "verdict_corner",
]

#: viser's default vertical field of view, and the canvas shape assumed before a tab reports its own
#: (the narrowest window the studio is laid out for, 1024 × 700 less the 440 px panel, is 0.83 wide).
DEFAULT_FOV_RAD = math.radians(75.0)
DEFAULT_ASPECT = 0.8
#: The view frames the vehicle's bounding sphere this much larger: room for the few frames a followed
#: vehicle moves before the camera catches up.
FRAME_MARGIN = 1.1
#: The floating verdict window (CSS px): its size and its gap from the canvas's edges.
VERDICT_SIZE_PX = (400, 250)
#: Its size collapsed to one line (the line and the button that expands it).
VERDICT_COLLAPSED_PX = (400, 110)
VERDICT_GAP_PX = 12
#: The selected object counts as under the verdict window within this many px of it (a duct's size).
COVER_MARGIN_PX = 30
#: A canvas whose shape (width / height) differs from the one its view was framed for by more than this
#: share is framed again. Its pixel size alone changes with the pixel ratio the page draws at (viser lowers it
#: while frames are slow, a HiDPI screen raises it) and its shape then only by the rounding to whole pixels:
#: under 1 % on a canvas 300 px across drawn at 0.75.
ASPECT_TOLERANCE = 0.02
#: The corners the verdict window tries, in order: bottom left first (x: +1 left, y: -1 bottom).
CORNERS = ((1, -1), (-1, -1), (-1, 1), (1, 1))


def verdict_corner(
    at_px: tuple[float, float] | None, canvas_px: tuple[int, int], size_px: tuple[int, int] = VERDICT_SIZE_PX
) -> tuple[int, int]:
    """Return the first corner of ``CORNERS`` where a window of ``size_px`` does not cover the point
    ``at_px`` (px from the canvas's top left; None: nothing to keep clear) on a canvas of ``canvas_px``."""
    if at_px is None:
        return CORNERS[0]
    (u, v), (width, height) = at_px, canvas_px
    w, h = size_px
    m = COVER_MARGIN_PX
    for cx, cy in CORNERS:
        x0 = VERDICT_GAP_PX if cx > 0 else width - VERDICT_GAP_PX - w
        y0 = VERDICT_GAP_PX if cy > 0 else height - VERDICT_GAP_PX - h
        if not (x0 - m <= u <= x0 + w + m and y0 - m <= v <= y0 + h + m):
            return (cx, cy)
    return CORNERS[0]


class TabCamera:
    """One tab's camera and verdict-window placement (see module doc).

    ``selected_point`` gives the selected object's body-frame position (m), or None when nothing is
    selected; ``following`` says whether the camera follows the running vehicle."""

    def __init__(
        self,
        studio: StudioHost,
        client: viser.ClientHandle,
        verdict_window: viser.PanelHandle,
        *,
        selected_point: Callable[[], np.ndarray | None],
        following: Callable[[], bool],
    ) -> None:
        self.studio = studio
        self.client = client
        self.verdict_window = verdict_window
        self._selected_point = selected_point
        self._following = following
        self._verdict_corner: tuple[int, int] | None = None
        #: The canvas shape (width / height) the view was last framed for on a camera report (None: none yet).
        self._framed_aspect: float | None = None
        #: The verdict window's size (px): shrunk to one line when collapsed.
        self.verdict_size_px = VERDICT_SIZE_PX
        self.dock_verdict(CORNERS[0])

    def start(self) -> None:
        """Listen to the browser's camera (once every panel exists)."""
        self.client.camera.on_update(self._camera_moved)

    def framed(self, *, envelopes: bool | None = None) -> tuple[np.ndarray, float]:
        """The sphere (centre, radius, m) this tab's camera frames: the vehicle where the run has it, and the
        envelopes beside it when they are drawn (``envelopes`` None: as the scene shows them)."""
        a = self.studio.session.analysis
        x = np.asarray(self.studio.live.x, dtype=float)
        points = vehicle_points_m(a) @ rotation_matrix(x[3:7]).T + x[0:3]
        if self.studio.scene_options["envelopes"] if envelopes is None else envelopes:
            points = np.vstack([points, envelope_points_m(a)])
        return bounding_sphere(points)

    def _lens(self) -> tuple[float, float]:
        """This tab's vertical field of view (rad) and canvas aspect (width / height)."""
        cam = self.client.camera
        try:
            return float(cam.fov) or DEFAULT_FOV_RAD, float(cam.aspect)
        except (AssertionError, ZeroDivisionError):  # viser asserts until the browser reports its camera
            return DEFAULT_FOV_RAD, DEFAULT_ASPECT

    def view(self, which: str) -> None:
        """Frame the vehicle (and the envelopes when shown) from ``which``: a named view, or "Fit view",
        which keeps the present direction (iso before the browser has reported its camera)."""
        centre, radius = self.framed()
        cam = self.client.camera
        fov, aspect = self._lens()
        direction: str | np.ndarray = "iso" if which == "Fit view" else which
        if which == "Fit view":
            try:
                present = np.asarray(cam.position, dtype=float) - np.asarray(cam.look_at, dtype=float)
            except AssertionError:
                present = None
            if present is not None and np.linalg.norm(present) > 1e-6:
                direction = present
        position, up = frame_camera(centre, FRAME_MARGIN * radius, direction, fov, aspect=aspect)
        with self.client.atomic():
            if isinstance(direction, str):
                cam.up_direction = tuple(up)
            # viser's position setter carries look_at along with it: set look_at after it.
            cam.position = tuple(position)
            cam.look_at = tuple(centre)

    def _camera_moved(self, camera: viser.CameraHandle) -> None:
        width, height = int(camera.image_width), int(camera.image_height)
        aspect = width / height if width > 0 and height > 0 else None
        framed = self._framed_aspect
        if aspect is not None and (framed is None or abs(aspect / framed - 1.0) > ASPECT_TOLERANCE):
            # A canvas of a new shape (the first report, a resized window, the panel docked after the first
            # report: the browser may report the full window first): frame for it (the initial camera
            # assumed DEFAULT_ASPECT). Not a new pixel size of the same shape (a new pixel ratio): framing
            # then took back whatever view the designer had made (the CI run whose zoom-out was framed).
            self._framed_aspect = aspect
            self.view("Fit view")
        self.keep_selection_clear()

    def keep_selection_clear(self) -> None:
        """Float the verdict window in a corner of the canvas where the selected object is not."""
        at = self._selected_on_screen()
        corner = verdict_corner(at[0], at[1], self.verdict_size_px) if at is not None else CORNERS[0]
        self.dock_verdict(corner)

    def size_verdict(self, collapsed: bool) -> None:
        """Size the verdict window to its lines, or (``collapsed``) to one line; it stays in its corner, which
        is then chosen again for the new size."""
        self.verdict_size_px = VERDICT_COLLAPSED_PX if collapsed else VERDICT_SIZE_PX
        self.dock_verdict(self._verdict_corner or CORNERS[0], force=True)
        self.keep_selection_clear()

    def dock_verdict(self, corner: tuple[int, int], *, force: bool = False) -> None:
        """Float the verdict window in ``corner`` at its present size (``force``: even if it is there)."""
        if corner == self._verdict_corner and not force:
            return
        self._verdict_corner = corner
        w, h = self.verdict_size_px
        self.verdict_window.float(
            x=corner[0] * VERDICT_GAP_PX, y=corner[1] * VERDICT_GAP_PX, width=w, height=h
        )

    def _selected_on_screen(self) -> tuple[tuple[float, float], tuple[int, int]] | None:
        """Where the selected object is on this tab's canvas (px from its top left) and the canvas size,
        or None (nothing selected, behind the camera, or the camera not reported yet)."""
        body = self._selected_point()
        if body is None:
            return None
        cam = self.client.camera
        try:
            position, wxyz, fov = np.asarray(cam.position), np.asarray(cam.wxyz), float(cam.fov)
            width, height = int(cam.image_width), int(cam.image_height)
        except AssertionError:
            return None
        x = np.asarray(self.studio.live.x, dtype=float)
        world = rotation_matrix(x[3:7]) @ np.asarray(body, dtype=float) + x[0:3]
        # viser's camera pose: R_world_camera from wxyz, OpenCV axes (x right, y down, z ahead).
        p = rotation_matrix(wxyz).T @ (world - position)
        if p[2] <= 1e-6 or height <= 0:
            return None
        focal = 0.5 * height / math.tan(0.5 * fov)
        return (0.5 * width + focal * p[0] / p[2], 0.5 * height + focal * p[1] / p[2]), (width, height)

    def follow(self) -> None:
        """Keep the running vehicle in view: move the camera with it, keeping this tab's view offset (and so
        the size the vehicle was framed at)."""
        if not self._following():
            return
        target, _ = self.framed(envelopes=False)
        cam = self.client.camera
        try:
            look = np.asarray(cam.look_at, dtype=float)
            offset = np.asarray(cam.position, dtype=float) - look
        except AssertionError:
            return
        if np.linalg.norm(target - look) < 0.01:
            return
        with self.client.atomic():
            # viser's position setter moves look_at by as much as the position: setting look_at first (as
            # this did) moved the look-at point twice over, and the camera drifted off the vehicle.
            cam.position = tuple(target + offset)
            cam.look_at = tuple(target)
        self.keep_selection_clear()

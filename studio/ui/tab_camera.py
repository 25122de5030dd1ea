"""One browser tab's camera and the floating verdict window that must not hide the selection.

``TabCamera`` frames the vehicle (and the envelopes when drawn) from a named view or the present direction,
follows the running vehicle, and floats the verdict window in a corner of the canvas where the selected
object is not (``verdict_corner``, a pure function of where the selection is on screen).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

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
    "CameraReport",
    "TabCamera",
    "camera_report",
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


@dataclass(frozen=True)
class CameraReport:
    """One of the page's camera reports: where the camera is and looks (m, world), its orientation (wxyz,
    OpenCV axes), its vertical field of view (rad) and its canvas (px)."""

    position: np.ndarray
    look_at: np.ndarray
    wxyz: np.ndarray
    fov_rad: float
    width_px: int
    height_px: int


#: Reads of a camera that a report keeps interrupting before ``camera_report`` gives up.
REPORT_READS = 100
#: How many of the follow's own camera moves (and the designer's views it took up) it recognises in a report.
FOLLOW_KNOWN = 32
#: Two camera points this close (m) are the same point come back through the page.
SAME_POINT_M = 1e-5
#: How near (m) a reported camera is to a view to be that view.
SAME_VIEW_M = 1e-4


def camera_report(cam: viser.CameraHandle) -> CameraReport | None:
    """The camera as one report of the page left it (None before the page's first).

    viser replaces a camera's state whole on each of the page's reports, on its own thread: properties read
    one after another can come from two reports (the position of one and the look-at point of the next). A
    read counts when the report's time stamp is the same before and after it."""
    for _ in range(REPORT_READS):
        try:
            stamp = cam.update_timestamp
            report = CameraReport(
                position=np.array(cam.position, dtype=float),
                look_at=np.array(cam.look_at, dtype=float),
                wxyz=np.array(cam.wxyz, dtype=float),
                fov_rad=float(cam.fov),
                width_px=int(cam.image_width),
                height_px=int(cam.image_height),
            )
        except AssertionError:  # viser asserts until the browser reports its camera
            return None
        if cam.update_timestamp == stamp:
            return report
    return None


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
        #: The camera's offset from the vehicle the follow keeps (m, world; None: take it from the next
        #: report), the look-at point it last sent, and the camera points it sent or took up (``_known``).
        self._follow_offset: np.ndarray | None = None
        self._followed_to: np.ndarray | None = None
        self._known_positions: deque[np.ndarray] = deque(maxlen=FOLLOW_KNOWN)
        self._known_looks: deque[np.ndarray] = deque(maxlen=FOLLOW_KNOWN)
        #: The verdict window's size (px): shrunk to one line when collapsed.
        self.verdict_size_px = VERDICT_SIZE_PX
        self.dock_verdict(CORNERS[0])

    def start(self) -> None:
        """Listen to the browser's camera (once every panel exists), and frame for the report it may have
        sent before (it reports again only when its camera moves: a tab built after its first report kept
        the initial view, framed for a canvas of DEFAULT_ASPECT)."""
        self.client.camera.on_update(self._camera_moved)
        if camera_report(self.client.camera) is not None:
            self._camera_moved(self.client.camera)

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
        report = camera_report(self.client.camera)
        if report is None or report.width_px <= 0 or report.height_px <= 0:
            return DEFAULT_FOV_RAD, DEFAULT_ASPECT
        return report.fov_rad or DEFAULT_FOV_RAD, report.width_px / report.height_px

    def view(self, which: str) -> None:
        """Frame the vehicle (and the envelopes when shown) from ``which``: a named view, or "Fit view",
        which keeps the present direction (iso before the browser has reported its camera)."""
        centre, radius = self.framed()
        cam = self.client.camera
        fov, aspect = self._lens()
        direction: str | np.ndarray = "iso" if which == "Fit view" else which
        if which == "Fit view":
            report = camera_report(cam)
            present = None if report is None else report.position - report.look_at
            if present is not None and np.linalg.norm(present) > 1e-6:
                direction = present
        position, up = frame_camera(centre, FRAME_MARGIN * radius, direction, fov, aspect=aspect)
        with self.client.atomic():
            if isinstance(direction, str):
                cam.up_direction = tuple(up)
            # viser's position setter carries look_at along with it: set look_at after it.
            cam.position = tuple(position)
            cam.look_at = tuple(centre)
        self._took_up(np.asarray(position, dtype=float), np.asarray(centre, dtype=float))

    def _camera_moved(self, camera: viser.CameraHandle) -> None:
        report = camera_report(camera)
        width, height = (report.width_px, report.height_px) if report is not None else (0, 0)
        aspect = width / height if width > 0 and height > 0 else None
        framed = self._framed_aspect
        untouched = report is not None and self._untouched(report)
        if aspect is not None and (
            untouched or framed is None or abs(aspect / framed - 1.0) > ASPECT_TOLERANCE
        ):
            # A canvas of a new shape (the first report, a resized window, the panel docked after the first
            # report: the browser may report the full window first): frame for it (the initial camera
            # assumed DEFAULT_ASPECT). Not a new pixel size of the same shape (a new pixel ratio): framing
            # then took back whatever view the designer had made (the CI run whose zoom-out was framed).
            # The first framing, and the page's camera on the studio's initial view, are from the studio's own
            # view, not the present direction: a page's first report can come before it has the initial view,
            # with viser's default camera, (3, 3, 3) looking at the origin, below the vehicle in the studio's
            # NED world (one new tab in five looked up at the hull).
            self._framed_aspect = aspect
            self.view("iso" if untouched or framed is None else "Fit view")
        self.keep_selection_clear()

    def _untouched(self, report: CameraReport) -> bool:
        """Whether the page's camera is the studio's initial view, framed for a canvas of DEFAULT_ASPECT:
        the page takes it up by itself once it has it, which can be after the view this tab framed for its
        own canvas (and the designer's is then lost to nobody)."""
        initial = self.studio.server.initial_camera
        return bool(
            np.linalg.norm(report.position - np.asarray(initial.position, dtype=float)) < SAME_VIEW_M
            and np.linalg.norm(report.look_at - np.asarray(initial.look_at, dtype=float)) < SAME_VIEW_M
        )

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
        report = camera_report(self.client.camera)
        if report is None:
            return None
        position, wxyz, fov = report.position, report.wxyz, report.fov_rad
        width, height = report.width_px, report.height_px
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
        report = camera_report(cam)
        if report is None:
            return
        if self._follow_offset is None or not self._known(report):
            # The designer's view (an orbit, a zoom, a pan): its offset is the one to keep from now on.
            self._took_up(report.position, report.look_at)
        offset, look = self._follow_offset, self._followed_to
        assert offset is not None and look is not None
        if np.linalg.norm(target - look) < 0.01:
            return
        position = target + offset
        with self.client.atomic():
            # viser's position setter moves look_at by as much as the position: setting look_at first (as
            # this did) moved the look-at point twice over, and the camera drifted off the vehicle.
            cam.position = tuple(position)
            cam.look_at = tuple(target)
        self._sent(position, np.asarray(target, dtype=float))
        self.keep_selection_clear()

    def _took_up(self, position: np.ndarray, look_at: np.ndarray) -> None:
        """Keep the view ``position`` looking at ``look_at`` as the follow's offset from the vehicle."""
        self._follow_offset = position - look_at
        self._sent(position, look_at)

    def _sent(self, position: np.ndarray, look_at: np.ndarray) -> None:
        """Remember that the camera was put at ``position`` looking at ``look_at`` (``_known``)."""
        self._followed_to = look_at
        self._known_positions.append(position)
        self._known_looks.append(look_at)

    def _known(self, report: CameraReport) -> bool:
        """Whether ``report`` is made of camera points the follow sent or took up.

        The page reports the look-at point it was just sent with the camera where an earlier move left it
        (viser's client reads the controls' target at once and the camera as last drawn): taking such a
        report's offset made the followed camera a few centimetres nearer or farther at each one, until the
        vehicle filled the canvas and ran off its edge (a CI run). A report with a point not among these is
        the designer's."""

        def among(point: np.ndarray, known: deque[np.ndarray]) -> bool:
            points = list(known)  # a copy: the follow's thread and the tab's callbacks both add to these
            return bool(points) and bool(
                (np.linalg.norm(np.array(points) - point, axis=1) < SAME_POINT_M).any()
            )

        return among(report.position, self._known_positions) and among(report.look_at, self._known_looks)

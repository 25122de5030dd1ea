"""The shared 3-D scene: the vehicle as the analysis sees it, drawn so a designer can read it.

Every tab sees this one scene (``server.scene``); what belongs to one tab — its selected thruster's
gizmo, highlight and label, its camera — is drawn by that tab in ``client.scene``. NED coordinates go in
unchanged: the scene's up is −z.

- the hull (see-through by default, so what lies inside it shows; solid on request), a grid under the
  vehicle as a reference plane, and the body axes with their names at the tips;
- each thruster as a thruster: a duct at its mount (one batched mesh, coloured by state: normal,
  saturated while running), an arrow from the duct in the direction it pushes (longer with thrust), and
  its jet drawn behind it — light where it runs free, red where it strikes the hull or a thruster;
- CG, CB, the centres of thrust and drag with the lines between them, each with a label drawn on top of
  the hull so it reads through it;
- on demand, the force and torque envelopes beside the vehicle (not around it), with labelled axes and
  their extreme values in N and N·m.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import trimesh
import viser

from studio.geometry.hulls import ellipsoid_mesh
from studio.physics.allocation import DOF_NAMES
from studio.ui.grid import add_grid_lines
from studio.vehicle.analysis import Analysis
from studio.vehicle.design import Design

__all__ = [
    "DUCT_COLOURS",
    "HULL_OPACITY",
    "HULL_RGB",
    "VIEW_DIRECTIONS",
    "SceneView",
    "bounding_sphere",
    "duct_rotation",
    "envelope_points_m",
    "frame_camera",
    "hull_drawn_mesh",
    "vehicle_points_m",
]

HULL_RGB = (80, 130, 210)
#: The see-through hull's opacity (the "opaque hull" option draws it solid). Until stop 31 the hull went to
#: the page as a GLB whose vertex colours carried an alpha of 150 that three.js's glTF material ignores: it
#: was drawn solid either way. Blending it costs the page no more per frame than drawing it solid (measured
#: alternately at 1280x800 on software GL; benchmarks/ui_latency.py prints a frame's cost).
HULL_OPACITY = 150 / 255
#: Duct colours by state.
DUCT_COLOURS = {"normal": (235, 125, 35), "saturated": (215, 30, 30)}
THRUST_RGB = np.array([235, 125, 35])
SATURATED_RGB = np.array([215, 30, 30])
JET_FREE_RGB = (90, 170, 230)
JET_BLOCKED_RGB = (215, 30, 30)
ARROW_LENGTH_M = 0.07
ARROW_PER_N_M = 0.004
#: A duct of the T200's size: 50 mm long, 45/52 mm radii; its axis is the thrust line.
DUCT_RADII_M = (0.045, 0.052)
DUCT_LENGTH_M = 0.05
#: A free jet is drawn this long (m), a blocked one to where it hits.
JET_DRAWN_M = 0.2
#: Envelope drawing scales (m per N, m per N·m) and where beside the vehicle they sit.
ENVELOPE_M_PER_N = 0.002
ENVELOPE_M_PER_NM = 0.02

#: How finely an ellipsoidal hull is drawn (``hull_drawn_mesh``): 20·4³ = 1 280 triangles.
HULL_DRAWN_SUBDIVISIONS = 3

#: Screen scale of the CG/CB/CT/CD labels (1: viser's ~12 px text; 0.6 gave ~7 px).
LABEL_SCALE = 1.0

_Z = np.array([0.0, 0.0, 1.0])


def duct_rotation(direction: np.ndarray) -> np.ndarray:
    """Return the unit quaternion (w, x, y, z) turning the duct's own axis (+z) onto ``direction``.

    The shortest-arc rotation: q = (1 + z·d, z × d) normalised; for d = −z, a half turn about x.
    """
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    w = 1.0 + float(_Z @ d)
    if w < 1e-9:
        return np.array([0.0, 1.0, 0.0, 0.0])
    q = np.array([w, -d[1], d[0], 0.0])  # z × d = (−d_y, d_x, 0)
    return q / np.linalg.norm(q)


#: Named view directions (from the framed centre toward the camera, NED body frame).
VIEW_DIRECTIONS = {
    "iso": (1.0, 0.9, -0.7),
    "front": (1.0, 0.0, 0.0),
    "side": (0.0, 1.0, 0.0),
    "top": (0.0, 0.0, -1.0),
}


def frame_camera(
    centre: np.ndarray,
    radius: float,
    view: str | np.ndarray,
    fov_rad: float,
    *,
    aspect: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Return (camera position, up) that frames a sphere of ``radius`` at ``centre`` from ``view``.

    Views (NED body frame, up is −z): ``iso`` ahead, to starboard and above; ``front`` from ahead;
    ``side`` from starboard; ``top`` from above (x up the screen); or a vector from the centre toward
    the camera (the present view direction). The sphere just fits the narrower of the vertical field
    of view ``fov_rad`` and the horizontal one, 2·atan(aspect·tan(fov/2)) for a canvas ``aspect``
    (width / height) wide: its silhouette's half-angle asin(r/d) equals that half-angle.
    """
    if isinstance(view, str):
        if view not in VIEW_DIRECTIONS:
            raise ValueError(f"view must be one of {', '.join(VIEW_DIRECTIONS)}, got {view!r}")
        raw = np.array(VIEW_DIRECTIONS[view])
    else:
        raw = np.asarray(view, dtype=float)
        if raw.shape != (3,) or not np.isfinite(raw).all() or np.linalg.norm(raw) < 1e-9:
            raise ValueError(f"view must be a named view or a nonzero 3-vector, got {raw!r}")
    d = raw / np.linalg.norm(raw)
    half = 0.5 * fov_rad
    if aspect > 0.0 and math.isfinite(aspect):
        half = min(half, math.atan(aspect * math.tan(half)))
    distance = radius / math.sin(half)
    up = np.array([1.0, 0.0, 0.0]) if isinstance(view, str) and view == "top" else np.array([0.0, 0.0, -1.0])
    return np.asarray(centre, dtype=float) + distance * d, up


def vehicle_points_m(a: Analysis) -> np.ndarray:
    """Points (k, 3) in the body frame that bound what is drawn of the vehicle: the hull's box corners and
    each duct's reach around its mount."""
    lo, hi = np.asarray(a.hull.mesh.bounds, dtype=float)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    starts, _ = _mounts(a.design)
    reach = DUCT_RADII_M[1] * np.vstack([np.eye(3), -np.eye(3)])
    ducts = (starts[:, None, :] + reach[None]).reshape(-1, 3)
    return np.vstack([corners, ducts])


def bounding_sphere(points_m: np.ndarray) -> tuple[np.ndarray, float]:
    """Return (centre, radius) of a sphere holding every point: centred on their box, out to the farthest."""
    pts = np.asarray(points_m, dtype=float).reshape(-1, 3)
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    return centre, float(np.linalg.norm(pts - centre, axis=1).max())


def _mounts(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """Each thruster's mount point and unit thrust direction, (N, 3) each."""
    starts = np.array([t.position_m for t in design.thrusters], dtype=float).reshape(-1, 3)
    dirs = np.array([t.direction for t in design.thrusters], dtype=float).reshape(-1, 3)
    return starts, dirs


def _arrow_points(starts: np.ndarray, dirs: np.ndarray, thrust_n: np.ndarray) -> np.ndarray:
    """Thrust arrows (N, 2, 3) float32: from each mount, growing with the thrust, the way it pushes."""
    length = ARROW_LENGTH_M + ARROW_PER_N_M * np.abs(thrust_n)
    sign = np.sign(np.where(thrust_n == 0, 1.0, thrust_n))[:, None]
    return np.stack([starts, starts + sign * length[:, None] * dirs], axis=1).astype(np.float32)


def _envelope_origin(a: Analysis, k: int) -> np.ndarray:
    """Where envelope ``k`` (0 force, 1 torque) is drawn: beside the vehicle, to port and to starboard."""
    beside = 1.2 * float(a.hull.extents_m.max())
    return np.array([0.0, (-1.0 if k == 0 else 1.0) * beside * 1.6, 0.0])


def envelope_points_m(a: Analysis) -> np.ndarray:
    """Points (k, 3) in the scene that bound the drawn envelopes: their hulls and their titles."""
    force, torque = a.force_torque_hulls()
    beside = 1.2 * float(a.hull.extents_m.max())
    out = []
    for k, (poly, scale) in enumerate(((force, ENVELOPE_M_PER_N), (torque, ENVELOPE_M_PER_NM))):
        origin = _envelope_origin(a, k)
        out.append(origin + np.asarray(poly.vertices, dtype=float).reshape(-1, 3) * scale)
        out.append((origin + [0.0, 0.0, -0.7 * beside])[None])
    return np.vstack(out)


def hull_drawn_mesh(a: Analysis) -> trimesh.Trimesh | None:
    """Return the mesh the scene draws of an ellipsoidal hull (oval, sphere, saucer), placed as the analysed
    one; None for another shape, which is drawn as analysed.

    The analysis's ellipsoid has 5 120 triangles (``ellipsoid_mesh``'s subdivisions 4); the drawing has
    1 280 (subdivisions 3), smooth-shaded, in the same colours, with the same box and at most 0.35 % of
    the largest semi-axis inside it (0.9 mm on the paper oval's 0.26 m). On a software renderer the hull's
    triangles are the largest share of a frame's cost: with 1 280 the page's frame, drawn back to back at 1280x800, took
    55 ms of browser CPU instead of 67 (median of four alternating rounds at load 5-7; least wall time 93
    ms instead of 119). ``benchmarks/ui_latency.py`` prints a frame's cost.
    """
    hull = a.design.hull
    axes = hull.semi_axes_m
    if axes is None:
        return None
    mesh = ellipsoid_mesh(axes, subdivisions=HULL_DRAWN_SUBDIVISIONS)
    mesh.apply_translation(np.asarray(hull.centre_m, dtype=float))
    return mesh


def _duct_mesh() -> trimesh.Trimesh:
    inner, outer = DUCT_RADII_M
    return trimesh.creation.annulus(r_min=inner, r_max=outer, height=DUCT_LENGTH_M, sections=24)


class SceneView:
    """Draw an analysis into ``scene`` (the server's, shared by every tab); see module doc."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self.scene = scene
        scene.set_up_direction("-z")
        scene.configure_default_lights(cast_shadow=False)
        # No image-based lighting: viser's default environment map makes every lit pixel sample it, which
        # on a software renderer (no GPU: most laptops' browsers in a VM, every CI) cut the frame rate from
        # ~40 to 2-3 frames a second at 1280x800 (benchmarks/ui_latency.py); the default lights stay.
        scene.configure_environment_map(hdri=None)
        self.vehicle = scene.add_frame("/vehicle", show_axes=False)
        self.axes = scene.add_frame("/vehicle/axes", axes_length=0.15, axes_radius=0.004)
        self._axis_labels = [
            scene.add_label(
                f"/vehicle/axes/{name}", text, position=tuple(0.17 * np.eye(3)[k]), font_screen_scale=0.6
            )
            for k, (name, text) in enumerate((("x", "x fwd"), ("y", "y stbd"), ("z", "z down")))
        ]
        self.grid = add_grid_lines(scene, "/grid", position=(0.0, 0.0, 0.4))  # studio.ui.grid says why lines
        self._duct = _duct_mesh()
        self.ducts: viser.BatchedMeshHandle | None = None
        self.thrust_arrows = scene.add_arrows(
            "/vehicle/thrust",
            np.zeros((1, 2, 3)),
            THRUST_RGB,
            shaft_radius=0.005,
            head_radius=0.013,
            head_length=0.022,
        )
        self.jets = scene.add_line_segments(
            "/vehicle/jets", np.zeros((1, 2, 3)), JET_FREE_RGB, thickness=3.0, thickness_units="screen"
        )
        self.cg = scene.add_icosphere("/vehicle/cg", radius=0.012, color=(220, 40, 40), cast_shadow=False)
        self.cb = scene.add_icosphere("/vehicle/cb", radius=0.012, color=(40, 90, 220), cast_shadow=False)
        # The four centres often lie within millimetres of one another: each label takes its own quadrant
        # around its point (CG below right, CB above right, CT above left, CD below left), so they never
        # stack, at a size that reads (LABEL_SCALE).
        self.cg_label = scene.add_label(
            "/vehicle/cg/label", "CG", font_screen_scale=LABEL_SCALE, anchor="top-left"
        )
        self.cb_label = scene.add_label(
            "/vehicle/cb/label", "CB", font_screen_scale=LABEL_SCALE, anchor="bottom-left"
        )
        self.offsets = scene.add_line_segments(
            "/vehicle/thrust-drag",
            np.zeros((3, 2, 3)),
            (200, 0, 160),
            thickness=3.0,
            thickness_units="screen",
        )
        self.thrust_centres = [
            scene.add_icosphere(
                f"/vehicle/centre-of-thrust/{d}", radius=0.007, color=(200, 0, 160), cast_shadow=False
            )
            for d in DOF_NAMES[:3]
        ]
        self.drag_centres = [
            scene.add_icosphere(
                f"/vehicle/centre-of-drag/{d}", radius=0.007, color=(110, 110, 110), cast_shadow=False
            )
            for d in DOF_NAMES[:3]
        ]
        self.ct_label = scene.add_label(
            "/vehicle/centre-of-thrust/label", "CT", font_screen_scale=LABEL_SCALE, anchor="bottom-right"
        )
        self.cd_label = scene.add_label(
            "/vehicle/centre-of-drag/label", "CD", font_screen_scale=LABEL_SCALE, anchor="top-right"
        )
        self._hull_key: object = None
        self._hull_opaque = False
        self._envelopes: list = []
        self._envelope_roots: list = []
        self._names: tuple[str, ...] = ()
        #: Set by the studio: called with the clicking tab's client and the thruster's name.
        self.on_thruster_click: Callable[[viser.ClientHandle, str], None] | None = None

    # ------------------------------------------------------------------ drawing

    def draw(self, a: Analysis, *, envelopes: bool, opaque_hull: bool) -> None:
        """Redraw everything that depends on the design (call inside ``server.atomic()``)."""
        design = a.design
        key = (design.hull, design.water.density_kg_m3, opaque_hull)
        if key != self._hull_key:
            drawn = hull_drawn_mesh(a)
            mesh = a.hull.mesh if drawn is None else drawn
            # A mesh of one colour, see-through unless asked opaque (``HULL_OPACITY``). A drawn ellipsoid is
            # smooth (its vertices are shared: the page computes their normals); the analysed mesh keeps
            # its flat facets.
            self.scene.add_mesh_simple(
                "/vehicle/hull",
                np.asarray(mesh.vertices, dtype=np.float32),
                np.asarray(mesh.faces, dtype=np.uint32),
                color=HULL_RGB,
                opacity=None if opaque_hull else HULL_OPACITY,
                flat_shading=drawn is None,
                cast_shadow=False,
                receive_shadow=False,
            )
            size = float(a.hull.extents_m.max())
            self.grid.position = (
                0.0,
                0.0,
                float(a.hull.centroid_m[2] + 0.5 * a.hull.extents_m[2] + 0.25 * size),
            )
            self._hull_key = key
        self._draw_thrusters(a, np.zeros(len(design.thrusters)), np.zeros(len(design.thrusters), bool))
        self._draw_jets(a)
        self.cg.position = tuple(a.mass.centre_of_gravity_m)
        self.cb.position = tuple(a.centre_of_buoyancy_m)
        segments = [
            [
                al.centre_of_drag_m,
                al.centre_of_thrust_m if al.centre_of_thrust_m is not None else al.centre_of_drag_m,
            ]
            for al in a.alignment
        ]
        self.offsets.points = np.array(segments, dtype=float)
        for k, al in enumerate(a.alignment):
            self.drag_centres[k].position = tuple(al.centre_of_drag_m)
            self.thrust_centres[k].visible = al.centre_of_thrust_m is not None
            if al.centre_of_thrust_m is not None:
                self.thrust_centres[k].position = tuple(al.centre_of_thrust_m)
        self.cd_label.position = tuple(a.alignment[0].centre_of_drag_m)
        ct = a.alignment[0].centre_of_thrust_m
        self.ct_label.visible = ct is not None
        if ct is not None:
            self.ct_label.position = tuple(ct)
        self._draw_envelopes(a, envelopes)

    def _draw_thrusters(self, a: Analysis, thrust_n: np.ndarray, saturated: np.ndarray) -> None:
        d = a.design
        starts, dirs = _mounts(d)
        colours = np.array([DUCT_COLOURS["saturated" if s else "normal"] for s in saturated], dtype=np.uint8)
        names = d.thruster_names
        wxyz = np.array([duct_rotation(v) for v in dirs])
        if self.ducts is None or names != self._names:
            if self.ducts is not None:
                self.ducts.remove()
            self.ducts = self.scene.add_batched_meshes_simple(
                "/vehicle/ducts",
                np.asarray(self._duct.vertices),
                np.asarray(self._duct.faces),
                wxyz,
                starts,
                batched_colors=colours,
                cast_shadow=False,
                receive_shadow=False,
                lod="off",
            )
            self._names = names
            handle = self.ducts

            @handle.on_click
            def _(event) -> None:
                index = getattr(event, "instance_index", None)
                if self.on_thruster_click is not None and index is not None and index < len(self._names):
                    self.on_thruster_click(event.client, self._names[index])
        else:
            self.ducts.batched_positions = starts
            self.ducts.batched_wxyzs = wxyz
            self.ducts.batched_colors = colours
        self.update_thrust(a, thrust_n, saturated)

    def preview_layout(self, a: Analysis) -> None:
        """While a thruster is dragged: move the ducts and the (resting) thrust arrows to the layout under
        the pointer — positions (and turns, when a duct turned) only: small messages, not a redraw. Call
        inside ``server.atomic()``, so the page gets them in one window."""
        d = a.design
        if self.ducts is None or d.thruster_names != self._names:
            return
        starts, dirs = _mounts(d)
        self.ducts.batched_positions = starts
        self.ducts.batched_wxyzs = np.array([duct_rotation(v) for v in dirs])  # sent only if one turned
        self.thrust_arrows.points = _arrow_points(starts, dirs, np.zeros(len(starts)))

    def update_thrust(self, a: Analysis, thrust_n: np.ndarray, saturated: np.ndarray) -> None:
        """Grow each thrust arrow with its thrust (pointing the way it pushes) and colour saturated ones."""
        starts, dirs = _mounts(a.design)
        self.thrust_arrows.points = _arrow_points(starts, dirs, thrust_n)
        self.thrust_arrows.colors = np.where(saturated[:, None], SATURATED_RGB, THRUST_RGB).astype(np.uint8)
        if self.ducts is not None and len(saturated) == len(self._names):
            self.ducts.batched_colors = np.array(
                [DUCT_COLOURS["saturated" if s else "normal"] for s in saturated], dtype=np.uint8
            )

    def _draw_jets(self, a: Analysis) -> None:
        """Each forward-thrust jet behind its thruster; a jet (either way) that strikes something in red."""
        d = a.design
        blocked = {}
        if a.jets is not None:
            for h in a.jets.hits:
                blocked.setdefault((h.thruster, h.side), h.distance_m)
        segments, colours = [], []
        for t in d.thrusters:
            p, v = np.array(t.position_m), np.array(t.direction)
            for side, sense in (("forward", -1.0), ("reverse", 1.0)):
                hit = blocked.get((t.name, side))
                if hit is None and side == "reverse":
                    continue  # the intake side is drawn only when its jet (in reverse) strikes something
                # A blocked jet is drawn at least 5 cm long, so one that strikes the hull a few millimetres
                # away still shows (in red) beside its duct.
                length = JET_DRAWN_M if hit is None else max(hit, 0.05)
                segments.append([p, p + sense * length * v])
                colours.append(JET_FREE_RGB if hit is None else JET_BLOCKED_RGB)
        self.jets.points = np.array(segments, dtype=float).reshape(-1, 2, 3)
        self.jets.colors = np.repeat(np.array(colours, dtype=np.uint8)[:, None, :], 2, axis=1)

    def _draw_envelopes(self, a: Analysis, show: bool) -> None:
        for root in self._envelope_roots:
            root.remove()  # its children (hull, axes, labels) go with it
        self._envelopes = []
        self._envelope_roots = []
        if not show:
            return
        force, torque = a.force_torque_hulls()
        size = float(a.hull.extents_m.max())
        beside = 1.2 * size
        for k, (name, poly, scale, colour, unit) in enumerate(
            (
                ("force", force, ENVELOPE_M_PER_N, (240, 140, 40), "N"),
                ("torque", torque, ENVELOPE_M_PER_NM, (150, 80, 200), "N·m"),
            )
        ):
            root = f"/envelopes/{name}"
            origin = _envelope_origin(a, k)
            frame = self.scene.add_frame(root, show_axes=False, position=tuple(origin))
            self._envelope_roots.append(frame)
            self._envelopes.append(frame)
            if len(poly.faces):
                self._envelopes.append(
                    self.scene.add_mesh_simple(
                        f"{root}/hull",
                        np.asarray(poly.vertices) * scale,
                        np.asarray(poly.faces),
                        color=colour,
                        opacity=0.3,
                        side="double",
                        cast_shadow=False,
                        receive_shadow=False,
                    )
                )
            self._envelopes.append(
                self.scene.add_label(
                    f"{root}/title",
                    f"{name} envelope ({unit})",
                    position=(0.0, 0.0, -0.7 * beside),
                    font_screen_scale=0.7,
                )
            )
            offset = 0 if k == 0 else 3
            for axis, axis_name in enumerate(("x", "y", "z")):
                low, high = a.max_wrench[offset + axis]
                ends = np.zeros((1, 2, 3))
                ends[0, 0, axis], ends[0, 1, axis] = low * scale, high * scale
                self._envelopes.append(
                    self.scene.add_line_segments(
                        f"{root}/axis-{axis_name}",
                        ends,
                        (60, 60, 60),
                        thickness=2.0,
                        thickness_units="screen",
                    )
                )
                label = DOF_NAMES[offset + axis]
                for value in (low, high):
                    if abs(value) < 1e-9:
                        continue
                    tip = np.zeros(3)
                    tip[axis] = value * scale
                    self._envelopes.append(
                        self.scene.add_label(
                            f"{root}/tick-{axis_name}-{'pos' if value > 0 else 'neg'}",
                            f"{label} {value:+.1f} {unit}",
                            position=np.asarray(tip, dtype=float),
                            font_screen_scale=0.55,
                        )
                    )

    @property
    def envelope_handles(self) -> list:
        """The scene nodes of the drawn envelopes (empty when hidden)."""
        return self._envelopes

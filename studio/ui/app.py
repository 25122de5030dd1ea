"""The studio's viewer: the design in a viser scene with its analysis beside it.

This version shows a design and its analysis: the hull, body axes, thrusters with their thrust axes
and names, CG and CB; an Analysis tab with the full report; a Compare tab that compares the open
design with any presets and saves it as a preset; and an Export tab (the download menu). Dragging thrusters, the live simulation and file
upload/download belong to the studio issue (#4) and are not here yet.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import viser

from studio.analysis import Analysis, analyze
from studio.design import Design
from studio.presets import PRESETS_DIR, USER_PRESETS_DIR
from studio.report import text_report
from studio.ui.compare_panel import ComparePanel, build_compare_panel
from studio.ui.export_panel import ExportPanel, build_export_panel

__all__ = ["SceneHandles", "build_scene", "serve"]

HULL_RGBA = (80, 130, 210, 170)
THRUST_RGB = (230, 120, 30)
ARROW_LENGTH_M = 0.08


@dataclass(frozen=True)
class SceneHandles:
    """Handles of what ``build_scene`` put in the scene and the GUI."""

    hull: viser.GlbHandle
    thrusters: viser.ArrowsHandle
    report: viser.GuiMarkdownHandle
    compare: ComparePanel
    export: ExportPanel


def _thrust_segments(design: Design) -> np.ndarray:
    starts = np.array([t.position_m for t in design.thrusters])
    ends = starts + ARROW_LENGTH_M * np.array([t.direction for t in design.thrusters])
    return np.stack([starts, ends], axis=1)


def build_scene(server: viser.ViserServer, analysis: Analysis, *, presets_dir: Path = PRESETS_DIR,
                user_presets_dir: Path = USER_PRESETS_DIR) -> SceneHandles:
    """Draw ``analysis.design`` into ``server`` and return the handles (shipped presets in
    ``presets_dir``, the designer's saved ones in ``user_presets_dir``)."""
    design = analysis.design
    scene = server.scene
    scene.set_up_direction("-z")  # NED: z down, so the scene's up is −z and body coordinates go in as they are
    scene.configure_default_lights(cast_shadow=False)
    # Look at the vehicle from ahead, to starboard and above (NED: above is −z), about 3 hull lengths off.
    size = float(analysis.hull.extents_m.max())
    centre = analysis.hull.centroid_m
    server.initial_camera.look_at = tuple(centre)
    server.initial_camera.position = tuple(centre + size * np.array([1.1, 1.0, -0.75]))
    server.initial_camera.up = (0.0, 0.0, -1.0)
    mesh = analysis.hull.mesh.copy()
    mesh.visual.face_colors = np.tile(HULL_RGBA, (len(mesh.faces), 1))
    hull = scene.add_mesh_trimesh("/vehicle/hull", mesh, cast_shadow=False, receive_shadow=False)
    scene.add_frame("/vehicle/axes", axes_length=0.15, axes_radius=0.004)
    arrows = scene.add_arrows("/vehicle/thrusters", _thrust_segments(design), THRUST_RGB, shaft_radius=0.005,
                              head_radius=0.012, head_length=0.02)
    for t in design.thrusters:
        scene.add_label(f"/vehicle/labels/{t.name}", t.name, position=t.position_m, font_screen_scale=0.7)
    scene.add_icosphere("/vehicle/cg", radius=0.012, color=(220, 40, 40), position=analysis.mass.centre_of_gravity_m,
                        cast_shadow=False)
    scene.add_icosphere("/vehicle/cb", radius=0.012, color=(40, 90, 220), position=analysis.centre_of_buoyancy_m,
                        cast_shadow=False)
    scene.add_label("/vehicle/labels/cg", "CG", position=analysis.mass.centre_of_gravity_m)
    scene.add_label("/vehicle/labels/cb", "CB", position=analysis.centre_of_buoyancy_m)
    tabs = server.gui.add_tab_group()
    with tabs.add_tab("Analysis"):
        report = server.gui.add_markdown("```\n" + text_report(analysis) + "```")
    with tabs.add_tab("Compare"):
        compare = build_compare_panel(server.gui, lambda: design, presets_dir=presets_dir,
                                      user_dir=user_presets_dir)
    with tabs.add_tab("Export"):
        export = build_export_panel(server.gui, lambda: analysis)
    return SceneHandles(hull=hull, thrusters=arrows, report=report, compare=compare, export=export)


def serve(design: Design, *, host: str = "127.0.0.1", port: int = 8080, design_path: str | None = None,
          stop: threading.Event | None = None) -> viser.ViserServer:
    """Start the studio on ``design`` and block until ``stop`` is set (or Ctrl-C)."""
    server = viser.ViserServer(host=host, port=port, label="AUV Studio", verbose=False)
    build_scene(server, analyze(design))
    print(f"AUV Studio: {design.name} at http://{host}:{server.get_port()}  (Ctrl-C to stop)", flush=True)
    stop = stop or threading.Event()
    try:
        while not stop.wait(0.5):
            pass
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
    return server

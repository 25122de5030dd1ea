"""What a browser tab needs of the studio it belongs to: the narrow interface ``TabView`` is written against.

``studio.ui.studio.Studio`` satisfies it structurally (basedpyright checks that where the studio builds a
tab), so the tab module never imports the studio module: the studio builds tabs, a tab only calls back.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any, Protocol

import viser

from studio.geometry.surface import HullSurface
from studio.ui.drag_queue import DragQueue
from studio.ui.live import LiveSimulation
from studio.ui.scene import SceneView
from studio.ui.session import DesignSession
from studio.vehicle.design import Design

__all__ = ["StudioHost"]


class StudioHost(Protocol):
    """The shared studio as one tab sees it: the design session, the shared scene and run, and the edits
    and file operations every tab may ask for."""

    server: viser.ViserServer
    session: DesignSession
    surface: HullSurface | None
    drags: DragQueue
    scene: SceneView
    _lock: threading.RLock
    """The studio's commit lock: a drag preview checks it is not stale, and shows, under it."""
    live: LiveSimulation
    scene_options: dict[str, bool]
    sim_settings: dict[str, Any]
    presets_dir: Path
    user_presets_dir: Path

    def edit(self, fn, label: str) -> tuple[bool, str, str]:
        """Apply ``fn(design)`` as one undoable step: (done, Markdown for the status line, plain words)."""
        ...

    def describe(self, err: Exception) -> str:
        """Say ``err`` in the designer's words."""
        ...

    def history_note(self) -> str:
        """Say where the undo history starts (empty unless resumed)."""
        ...

    def opened(self) -> None:
        """A design was opened."""
        ...

    def preset_saved(self, _path: Path) -> None:
        """A preset was saved."""
        ...

    def stranded_by(self, content: bytes, file_name: str) -> tuple[tuple[str, float], ...]:
        """The thrusters an uploaded hull would leave hanging."""
        ...

    def reseat_offer(
        self, content: bytes, file_name: str
    ) -> tuple[tuple[tuple[str, float], ...], Design] | None:
        """The thrusters an uploaded hull would re-seat, and the design with them re-seated."""
        ...

    def set_scene_options(self, **options: bool) -> None:
        """Change the shared scene options."""
        ...

    def sim_play(self) -> None:
        """Run the live simulation."""
        ...

    def sim_pause(self) -> None:
        """Pause it."""
        ...

    def sim_reset(self) -> None:
        """Reset it to the design pose."""
        ...

    def sim_step(self, dof: str) -> None:
        """Start a step manoeuvre in ``dof``."""
        ...

    def sim_set(self, **changes) -> None:
        """Change the run's settings."""
        ...

"""The studio's edits and their fan-out: one change from any tab, told to every tab, the scene and the run.

``StudioEdits`` is a part of ``studio.ui.studio.Studio`` (a mixin: its methods are the studio's); it
names below what it uses of the rest of the studio.
"""

from __future__ import annotations

import logging
import re
import threading
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from studio.errors import DesignError
from studio.geometry.surface import HullSurface
from studio.ui.added_mass_watch import AddedMassWatch
from studio.ui.live import LiveSimulation
from studio.ui.session import DesignSession
from studio.ui.tab import TabView
from studio.ui.text import md_text
from studio.vehicle.analysis import Analysis

__all__ = ["StudioEdits"]

log = logging.getLogger("studio.ui.studio")  # the studio's one logger, as before it was split

_THRUSTER_FIELD = re.compile(r"thrusters\[(\d+)\]")


class StudioEdits:
    """Edits through the shared session, and the refresh of every tab, the scene and the run after each."""

    session: DesignSession
    resumed_from: Path | None
    tabs: dict[int, TabView]
    surface: HullSurface | None
    _surface_key: object
    _lock: threading.RLock
    sim_ready: threading.Event
    live: LiveSimulation
    added_mass: AddedMassWatch
    _report_wanted: threading.Event
    _scene_wanted: threading.Event
    _scene_pending: Analysis
    _save_error_shown: str | None

    # Methods of the other parts, named for the type checker only (at run time they are the studio's own).
    if TYPE_CHECKING:

        def sim_reset(self) -> None: ...

        def frame_initial_camera(self, a: Analysis) -> None: ...

        def _each_tab(self, what: str, show: Callable[[TabView], object]) -> None: ...

    # ------------------------------------------------------------------ edits

    def describe(self, err: Exception) -> str:
        """Say what was wrong in words: a thruster by its name, not ``thrusters[2]``."""
        text = str(err)
        names = self.session.design.thruster_names

        def named(match: re.Match) -> str:
            i = int(match.group(1))
            return f"thruster {names[i]!r}" if i < len(names) else match.group(0)

        return _THRUSTER_FIELD.sub(named, text)

    def edit(self, fn, label: str, *, deliver: bool = True) -> tuple[bool, str, str]:
        """Apply ``fn(design)`` as one undoable step; return (done, what to tell the tab as Markdown, the
        same in plain words — the refusal itself, for a note that shows it whole). ``deliver`` False: the
        tabs are refreshed at the session's next delivery (``DesignSession.edit``)."""
        try:
            self.session.edit(fn, label=label, deliver=deliver)
        except DesignError as err:
            described = self.describe(err)
            return False, f"**Not applied:** {md_text(described)}", described
        return True, md_text(label), label

    def history_note(self) -> str:
        """Say where the undo history starts when it is empty after a restart."""
        if self.resumed_from is not None:
            return (
                " (the history starts at this start of the studio; earlier edits are in the saved file only)"
            )
        return ""

    def opened(self) -> None:
        """A design was opened: the run starts again at its pose."""
        self.sim_reset()

    def preset_saved(self, _path: Path) -> None:
        """A preset was saved: every tab's Files list shows it at once."""
        self._each_tab("the saved preset", lambda tab: tab.files.refresh_presets())

    def _on_change(self, label: str) -> None:
        a = self.session.analysis
        new_hull = (a.design.hull, a.design.water.density_kg_m3) != self._surface_key
        self._ensure_surface(a)
        # The report follows from its own thread.
        self._each_tab("the changed design", lambda tab: tab.refresh(a, label, report=False))
        self._report_wanted.set()
        with self._lock:
            if self.sim_ready.is_set():  # until then the warm-up installs the latest design itself
                self.live.set_design(a)
        self._scene_pending = a
        self._scene_wanted.set()
        self.added_mass.check(a)
        self._each_tab("the added mass", lambda tab: tab.hull.show_added_mass(self.added_mass.status))
        if new_hull:
            # A new hull (an upload, a preset, an undo) may be of another size: frame it, every tab keeping
            # its direction of view.
            self.frame_initial_camera(a)
            self._each_tab("the new hull's framing", lambda tab: tab.view("Fit view"))
        self._show_save_error()

    def _save_note(self) -> str:
        """What every tab says while the design cannot be saved."""
        return (
            f"**Not saved:** {md_text(self.session.save_error)}. Your design is kept in memory (do not close the "
            "studio); it is saved at the next change once the folder can be written; Files → Download keeps a copy."
        )

    def _show_save_error(self) -> None:
        """Tell every tab when saves start failing, and when they work again."""
        error = self.session.save_error
        if error == self._save_error_shown:
            return
        self._save_error_shown = error

        def show(tab: TabView) -> None:
            if error is not None:
                tab.say(self._save_note())
                tab.notify("save", "Not saved", f"{error}; the design is kept in memory", "red")
            else:
                tab.notify(
                    "save", "Saved again", f"the design is saved to {self.session.working_file}", "green"
                )

        self._each_tab("the save's state", show)

    def _show_added_mass(self, text: str) -> None:
        """The boundary-element solve's progress, in every tab's Hull panel and status line."""

        def show(tab: TabView) -> None:
            tab.hull.show_added_mass(text)
            tab.say(text)

        self._each_tab("the added mass's progress", show)

    def _ensure_surface(self, a: Analysis) -> None:
        key = (a.design.hull, a.design.water.density_kg_m3)
        if key != self._surface_key:
            self.surface = HullSurface(a.hull.mesh)
            self._surface_key = key

"""One browser tab's file operations: open a preset or the default vehicle, upload a design or a hull mesh,
and the offer to re-seat thrusters that an uploaded hull would swallow or leave hanging.

``FileActions`` is what the Files panel's buttons call (``studio.ui.panels.files.FilesHost``); it says what
happened in the panel's status, the tab's status line and a notification, and changes the design only
through the studio's session.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import viser

from studio.errors import DesignError, shown
from studio.io.presets import DEFAULT_PRESET, preset_files, preset_path
from studio.ui.host import StudioHost
from studio.ui.panels.files import FilesPanel
from studio.ui.text import md_text
from studio.vehicle.analysis import Analysis
from studio.vehicle.design import Design

__all__ = ["FileActions", "plain_name"]


class FileActions:
    """The file operations of one tab (see module doc); ``attach`` gives it the Files panel it reports in."""

    def __init__(self, studio: StudioHost, client: viser.ClientHandle, say: Callable[[str], None]) -> None:
        self.studio = studio
        self.client = client
        self._say = say
        self._panel: FilesPanel | None = None
        self._pending_hull: tuple[str, bytes, Design] | None = None

    def attach(self, panel: FilesPanel) -> None:
        """Report in ``panel`` (built after this, with this as its host)."""
        self._panel = panel

    @property
    def files(self) -> FilesPanel:
        """The Files panel this reports in."""
        assert self._panel is not None, "FileActions.attach was not called"
        return self._panel

    # ------------------------------------------------------------------ what the panel reads

    @property
    def presets_dir(self) -> Path:
        """The shipped presets' folder."""
        return self.studio.presets_dir

    @property
    def user_presets_dir(self) -> Path:
        """The designer's presets' folder."""
        return self.studio.user_presets_dir

    @property
    def message_guard(self) -> Any:
        """The server's upload guard (``studio.ui.message_guard``), or None when it has none."""
        return getattr(self.studio.server, "message_guard", None)

    @property
    def analysis(self) -> Analysis:
        """The open design's analysis."""
        return self.studio.session.analysis

    # ------------------------------------------------------------------ opening

    def open_preset(self, label: str) -> None:
        path = preset_files(self.studio.presets_dir, self.studio.user_presets_dir).get(label)
        if path is None:
            self.files.status.content = f"**Not opened:** no preset {md_text(shown(label))}"
            return
        self._open_file(path, f"opened preset {label}")

    def open_default(self) -> None:
        self._open_file(preset_path(DEFAULT_PRESET), f"opened the default vehicle ({DEFAULT_PRESET})")

    def _open_file(self, path, said: str) -> None:
        try:
            data = path.read_bytes()
            self.studio.session.load_text(data, base_dir=path.parent)
        except (DesignError, OSError) as err:
            self._refused("Not opened", err)
            return
        self.studio.opened()
        self.files.status.content = md_text(said)
        self._say(md_text(said))

    def upload_design(self, file_name: str, content: bytes) -> None:
        try:
            self.studio.session.load_text(
                content, base_dir=self.studio.session.working_file.parent, uploaded=True
            )
        except (DesignError, OSError) as err:
            self._refused("Not opened", err, file_name)
            return
        self.studio.opened()
        self._accepted(f"opened {plain_name(file_name)}")

    # ------------------------------------------------------------------ hull meshes

    def upload_mesh(self, file_name: str, content: bytes) -> None:
        self.files.offer_reseat(None)
        # A hull that leaves thrusters hanging off it is accepted by the design's checks (they stand outside
        # it): offer the re-seat before using it, as for one that swallows them.
        hanging = self.studio.stranded_by(content, file_name)
        if hanging and self._offer_reseat(file_name, content, hanging):
            return
        try:
            self.studio.session.replace_hull_mesh(content, file_name=file_name, scale_m_per_unit=1.0)
        except DesignError as err:
            if not (err.field.startswith("thrusters[") and self._offer_reseat(file_name, content, ())):
                self._refused("Mesh not used", err, file_name)
            return
        except OSError as err:
            self._refused("Mesh not used", err, file_name)
            return
        self._accepted(f"hull replaced by {plain_name(file_name)}")

    def _offer_reseat(self, file_name: str, content: bytes, hanging: tuple[tuple[str, float], ...]) -> bool:
        """Offer to re-seat the thrusters on an uploaded hull; False when there is nothing to offer."""
        offer = self.studio.reseat_offer(content, file_name)
        if offer is None:
            return False
        moved, design = offer
        self._pending_hull = (file_name, content, design)
        listed = ", ".join(f"{n} ({d * 1e3:.0f} mm)" for n, d in moved)
        off = (
            " It would leave "
            + md_text(", ".join(f"{n} {d * 1e3:.0f} mm off it" for n, d in hanging))
            + " (more than its duct and a bracket reach)."
            if hanging
            else ""
        )
        self.files.offer_reseat(
            f"**{md_text(plain_name(file_name))} would swallow or strand thrusters.**{off} Re-seat {len(moved)} "
            f"of them on its surface, stand-off and direction kept: {md_text(listed)}."
        )
        self.files.status.content = "the new hull waits for your choice below"
        return True

    def accept_reseat(self) -> None:
        if self._pending_hull is None:
            return
        file_name, content, _ = self._pending_hull
        self._pending_hull = None
        self.files.offer_reseat(None)
        before = {t.name: t.position_m for t in self.studio.session.design.thrusters}
        try:
            after = self.studio.session.replace_hull_mesh(
                content, file_name=file_name, scale_m_per_unit=1.0, reseat=True
            )
        except (DesignError, OSError) as err:
            self._refused("Mesh not used", err, file_name)
            return
        moved = [t.name for t in after.thrusters if t.position_m != before.get(t.name)]
        self._accepted(
            f"hull replaced by {shown(file_name)}; re-seated {', '.join(moved) or 'none'} (one undo step)"
        )

    def cancel_reseat(self) -> None:
        self._pending_hull = None
        self.files.offer_reseat(None)
        self.files.status.content = "kept the old hull"

    # ------------------------------------------------------------------ saying so

    def _accepted(self, text: str) -> None:
        self.files.status.content = md_text(text)
        self._say(md_text(text))
        self.client.add_notification("Done", text, color="green", auto_close_seconds=5.0)

    def _refused(self, what: str, err: Exception, file_name: str | None = None) -> None:
        described = self.studio.describe(err)
        text = f"**{what}:** {md_text(described)} — the open design is unchanged."
        self.files.status.content = text
        self._say(text)
        title = f"{what}: {plain_name(file_name)}" if file_name else what
        self.client.add_notification(title, described, color="red", auto_close_seconds=10.0)


def plain_name(name: str) -> str:
    """A file name as the designer typed it, when it is plain printable text of reasonable length."""
    return name if name.isprintable() and len(name) <= 80 else shown(name)

"""The Files tab: open a preset (the list follows presets saved from Compare at once), upload a design or a
hull mesh — with the offer to re-seat thrusters that the new hull would swallow or leave hanging — and
download the open design in every export format."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol

import viser

from studio.geometry.mesh_io import MAX_MESH_BYTES
from studio.io.presets import preset_files
from studio.io.yaml_text import MAX_YAML_BYTES
from studio.ui.panels.export import build_export_panel
from studio.ui.widgets import set_if_changed
from studio.vehicle.analysis import Analysis

__all__ = ["FilesHost", "FilesPanel"]


class FilesHost(Protocol):
    """What the Files panel needs: where presets are, the upload guard, the open design's analysis, and
    the file operations its buttons ask for (``studio.ui.file_actions.FileActions``)."""

    @property
    def presets_dir(self) -> Path: ...
    @property
    def user_presets_dir(self) -> Path: ...
    @property
    def message_guard(self) -> Any: ...
    @property
    def analysis(self) -> Analysis: ...
    def open_preset(self, label: str) -> None: ...
    def open_default(self) -> None: ...
    def upload_design(self, file_name: str, content: bytes) -> None: ...
    def upload_mesh(self, file_name: str, content: bytes) -> None: ...
    def accept_reseat(self) -> None: ...
    def cancel_reseat(self) -> None: ...


class FilesPanel:
    """Handles of the Files tab in one browser tab."""

    def __init__(self, gui: viser.GuiApi, tab: FilesHost) -> None:
        self.tab = tab
        labels = self.preset_labels()
        self.preset = gui.add_dropdown(
            "preset",
            labels,
            initial_value=self._label_of(tab.analysis.design.name, labels) or labels[0],
            hint="shipped presets, and yours as user/NAME",
        )
        #: The open design's name as the list last followed it: a preset chosen in the list and not yet
        #: opened stays chosen through a refresh (another tab's edit, the report) unless the name changed.
        self._shown_open = tab.analysis.design.name
        self.open = gui.add_button("Open preset")
        self.default = gui.add_button("Open the default vehicle", hint="the paper's oval hovering AUV")
        self.upload_design = gui.add_upload_button(
            "Upload design YAML",
            mime_type="*/*",
            hint=f"a design file, at most {MAX_YAML_BYTES // 2**20} MiB",
        )
        self.upload_mesh = gui.add_upload_button(
            "Upload hull mesh (STL/OBJ/GLB/PLY in metres, or STEP)",
            mime_type="*/*",
            hint=f"one closed solid in metres, at most {MAX_MESH_BYTES // 2**20} MiB",
        )
        guard = tab.message_guard
        if guard is not None:
            guard.limit_upload(self.upload_design, MAX_YAML_BYTES)
            guard.limit_upload(self.upload_mesh, MAX_MESH_BYTES)
        self.status = gui.add_markdown("")
        self.reseat_note = gui.add_markdown("", visible=False)
        self.reseat = gui.add_button("Re-seat them and use this hull", visible=False)
        self.reseat_cancel = gui.add_button("Keep the old hull", visible=False)
        self.export = build_export_panel(gui, lambda: tab.analysis)
        self.open.on_click(lambda _e: tab.open_preset(self.preset.value))
        self.default.on_click(lambda _e: tab.open_default())
        self.upload_design.on_upload(lambda e: tab.upload_design(e.target.value.name, e.target.value.content))
        self.upload_mesh.on_upload(lambda e: tab.upload_mesh(e.target.value.name, e.target.value.content))
        self.reseat.on_click(lambda _e: tab.accept_reseat())
        self.reseat_cancel.on_click(lambda _e: tab.cancel_reseat())

    def preset_labels(self) -> tuple[str, ...]:
        """Return the presets' labels as the Files list shows them."""
        return tuple(preset_files(self.tab.presets_dir, self.tab.user_presets_dir))

    @staticmethod
    def _label_of(design_name: str, labels: tuple[str, ...]) -> str | None:
        """The list's label of the preset called ``design_name`` (shipped first, then the designer's)."""
        return next((label for label in (design_name, f"user/{design_name}") if label in labels), None)

    def show_open(self, design_name: str) -> None:
        """Select the open design's preset in the list, when it is one, once the open design's name changed
        (a preset the designer chose and has not opened yet stays chosen until then); the download line
        names the file after it too."""
        self.export.follow(design_name)
        if design_name == self._shown_open:
            return
        self._shown_open = design_name
        label = self._label_of(design_name, tuple(self.preset.options))
        if label is not None:
            set_if_changed(self.preset, "value", label)

    def refresh_presets(self) -> None:
        """Update the preset list (after a preset was saved)."""
        labels = self.preset_labels()
        set_if_changed(self.preset, "options", labels)

    def offer_reseat(self, text: str | None) -> None:
        """Show (``text``) or hide (None) the offer to re-seat thrusters on an uploaded hull."""
        shown = text is not None
        set_if_changed(self.reseat_note, "content", text or "")
        for handle in (self.reseat_note, self.reseat, self.reseat_cancel):
            set_if_changed(handle, "visible", shown)

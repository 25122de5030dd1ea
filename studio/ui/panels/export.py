"""The studio's download menu: the open design in every export format (``studio.io.exports``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import viser

from studio.errors import DesignError, shown
from studio.io.exports import EXPORT_FORMATS, FORMATS, export_design, export_file_name
from studio.ui.text import md_code, md_text
from studio.ui.widgets import set_if_changed
from studio.vehicle.analysis import Analysis

__all__ = ["FORMAT_HELP", "ExportPanel", "build_export_panel", "export_file"]

#: What each format is for, shown beside the menu (the registry's own line for each).
FORMAT_HELP = {f.name: f.help for f in FORMATS}


@dataclass
class ExportPanel:
    """Handles of the export controls, and the design name its line names the file after."""

    fmt: viser.GuiDropdownHandle
    download: viser.GuiButtonHandle
    status: viser.GuiMarkdownHandle
    named: str

    def follow(self, design_name: str) -> None:
        """Name the file after ``design_name`` once the open design's name changed (a preset or a file
        opened, a rename, an undo): the line said the old design's file name until the format changed."""
        if design_name == self.named:
            return
        self.named = design_name
        set_if_changed(self.status, "content", _help(design_name, self.fmt.value))


def export_file(analysis: Analysis, fmt: str) -> tuple[str, bytes]:
    """Return (file name, content) of the open design in ``fmt``: the name follows the design's current
    name and differs for every format (``NAME.TAM.yaml``, ``NAME.sdf.zip``, …)."""
    if fmt not in EXPORT_FORMATS:
        raise DesignError("format", f"must be one of {', '.join(EXPORT_FORMATS)}, got {shown(fmt)}")
    return export_file_name(analysis.design.name, fmt), export_design(analysis, fmt)


def _help(design_name: str, fmt: str) -> str:
    return f"{FORMAT_HELP[fmt]} → {md_code(export_file_name(design_name, fmt))}"


def build_export_panel(gui: viser.GuiApi, current: Callable[[], Analysis]) -> ExportPanel:
    """Add the download menu to ``gui``; each click sends the file to the tab that clicked."""
    fmt = gui.add_dropdown("format", EXPORT_FORMATS, initial_value="yaml")
    download = gui.add_button("Download")
    named = current().design.name
    status = gui.add_markdown(_help(named, "yaml"))
    panel = ExportPanel(fmt, download, status, named)

    @fmt.on_update
    def _(_event) -> None:
        panel.named = current().design.name
        status.content = _help(panel.named, fmt.value)

    @download.on_click
    def _(event) -> None:
        try:
            name, data = export_file(current(), fmt.value)
        except DesignError as err:
            status.content = f"**Not exported:** {md_text(err)}"
            return
        if event.client is not None:
            event.client.send_file_download(name, data, save_immediately=True)
        status.content = f"Sent {md_code(name)} ({len(data)} bytes): {FORMAT_HELP[fmt.value]}."

    return panel

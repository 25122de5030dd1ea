"""The verdict strip: always in view, above the tabs — the five verdict lines in colour, undo/redo, the
camera's views and what the studio last did.

Colour is styled text (HTML spans), not emoji: 🟢/🟠/🔴 draw as empty boxes where no colour-emoji font
exists, which is most Linux desktops and every headless browser.
"""

from __future__ import annotations

import viser

from studio.ui.page_script import page_script_html
from studio.ui.text import html_text
from studio.vehicle.analysis import Analysis
from studio.vehicle.verdict import verdict

__all__ = ["LEVEL_COLOURS", "VerdictPanel", "verdict_html"]

#: Text colour and mark of each level (readable on white; the mark says it without colour too).
LEVEL_COLOURS = {"ok": ("#1b7f37", "✔"), "warning": ("#b35c00", "!"), "error": ("#c0141c", "✘")}


def verdict_html(a: Analysis) -> str:
    """Return the verdict of ``a`` as HTML lines coloured by level (names escaped)."""
    rows = []
    for line in verdict(a):
        colour, mark = LEVEL_COLOURS[line.level]
        rows.append(
            f'<div class="auv-verdict auv-{line.level}" style="color:{colour};margin:1px 0;line-height:1.25">'
            f"<b>{mark} {html_text(line.label)}</b> {html_text(line.text)}</div>"
        )
    title = f'<div style="font-weight:600;margin-bottom:2px">{html_text(a.design.name)}</div>'
    return f'<div style="font-size:0.85em;overflow-wrap:anywhere">{title}{"".join(rows)}</div>'


class VerdictPanel:
    """The strip's handles in one tab's GUI; ``update`` shows a new analysis."""

    def __init__(self, gui: viser.GuiApi, a: Analysis) -> None:
        self.script = gui.add_html(page_script_html())
        self.text = gui.add_html(verdict_html(a))
        self.edit = gui.add_button_group(
            "edit",
            ("Undo", "Redo", "Fit view", "Deselect"),
            hint="Ctrl+Z undo, Ctrl+Shift+Z or Ctrl+Y redo, F frames the vehicle, Esc: no thruster selected",
        )
        self.views = gui.add_button_group("view from", ("iso", "front", "side", "top"))
        self.status = gui.add_markdown("")
        self._shown = ""

    def update(self, a: Analysis) -> None:
        """Show the verdict of ``a`` (only when it changed: every message re-renders the panel)."""
        content = verdict_html(a)
        if content != self._shown:
            self.text.content = content
            self._shown = content

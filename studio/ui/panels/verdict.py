"""The verdict strip: always in view, above the tabs — the five verdict lines in colour, undo/redo, the
camera's views and what the studio last did; or, collapsed on demand, one line (the worst level, how many
lines are at each, and the first that is not fine) with the button that expands it again.

Colour is styled text (HTML spans), not emoji: 🟢/🟠/🔴 draw as empty boxes where no colour-emoji font
exists, which is most Linux desktops and every headless browser.
"""

from __future__ import annotations

import viser

from studio.ui.page_script import page_script_html
from studio.ui.text import html_text
from studio.vehicle.analysis import Analysis
from studio.vehicle.verdict import verdict

__all__ = ["COLLAPSE", "EXPAND", "LEVEL_COLOURS", "VerdictPanel", "verdict_html", "verdict_line_html"]

#: Text colour and mark of each level (readable on white; the mark says it without colour too).
LEVEL_COLOURS = {"ok": ("#1b7f37", "✔"), "warning": ("#b35c00", "!"), "error": ("#c0141c", "✘")}
#: The strip's collapse and expand buttons.
COLLAPSE = "Collapse verdict to one line"
EXPAND = "Expand verdict"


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


def verdict_line_html(a: Analysis) -> str:
    """Return the verdict of ``a`` as one line: the worst level's mark and colour, the count of lines at
    each level, and the label of the first line that is not fine (from the same ``verdict`` lines)."""
    lines = verdict(a)
    counts = {level: sum(line.level == level for line in lines) for level in LEVEL_COLOURS}
    worst = "error" if counts["error"] else "warning" if counts["warning"] else "ok"
    colour, mark = LEVEL_COLOURS[worst]
    first = next((line for line in lines if line.level == worst), None) if worst != "ok" else None
    said = f"{counts['ok']} fine, {counts['warning']} to watch, {counts['error']} wrong"
    if first is not None:
        said += f" — {first.label}"
    return (
        f'<div class="auv-verdict-line" style="font-size:0.85em;color:{colour};white-space:nowrap;'
        f'overflow:hidden;text-overflow:ellipsis"><b>{mark} {html_text(a.design.name)}</b>: {html_text(said)}</div>'
    )


class VerdictPanel:
    """The strip's handles in one tab's GUI; ``update`` shows a new analysis."""

    def __init__(self, gui: viser.GuiApi, a: Analysis) -> None:
        self.script = gui.add_html(page_script_html())
        self.line = gui.add_html(verdict_line_html(a), visible=False)
        self.text = gui.add_html(verdict_html(a))
        self.edit = gui.add_button_group(
            "edit",
            ("Undo", "Redo", "Fit view", "Deselect"),
            hint="Ctrl+Z undo, Ctrl+Shift+Z or Ctrl+Y redo, F frames the vehicle, Esc: no thruster selected",
        )
        self.views = gui.add_button_group("view from", ("iso", "front", "side", "top"))
        self.status = gui.add_markdown("")
        self.collapse = gui.add_button(COLLAPSE, hint="keep the verdict to one line, out of the scene's way")
        self.collapsed = False
        self._shown = ""
        self._analysis = a

    def set_collapsed(self, collapsed: bool) -> None:
        """Show the whole strip, or (``collapsed``) only its one line and the button that expands it."""
        self.collapsed = collapsed
        self.line.content = verdict_line_html(self._analysis)
        self.line.visible = collapsed
        for handle in (self.text, self.edit, self.views, self.status):
            handle.visible = not collapsed
        self.collapse.label = EXPAND if collapsed else COLLAPSE

    def update(self, a: Analysis) -> None:
        """Show the verdict of ``a`` (only when it changed: every message re-renders the panel). The one
        line is written only while it is shown (``set_collapsed`` writes it when it comes into view): each
        drag preview sent it to a page that did not show it, and computed the verdict a second time."""
        self._analysis = a
        content = verdict_html(a)
        if content != self._shown:
            self.text.content = content
            if self.collapsed:
                self.line.content = verdict_line_html(a)
            self._shown = content

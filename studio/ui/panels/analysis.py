"""The Analysis tab: what the scene's marks mean, the problems in words, the capacities and the full report
(wrapped to the panel: no sideways scroll)."""

from __future__ import annotations

import viser

from studio.physics.allocation import DOF_NAMES
from studio.ui.panels.verdict import LEVEL_COLOURS
from studio.ui.text import html_text
from studio.ui.widgets import set_if_changed
from studio.vehicle.analysis import Analysis
from studio.vehicle.report import text_report

__all__ = ["LEGEND_HTML", "REPORT_FOLLOWS_HTML", "AnalysisPanel", "problems_html"]

REPORT_FOLLOWS_HTML = (
    '<div style="font-size:0.85em">The full report follows: its power part is being computed…</div>'
)

LEGEND_HTML = (
    '<div style="font-size:0.8em;line-height:1.35">'
    "<b>In the scene</b>: orange duct + arrow = a thruster and the way it pushes (red: saturated); "
    '<span style="color:#5aaae6">blue line</span> = its jet, free; '
    '<span style="color:#d71e1e">red line</span> = a jet striking the hull or a thruster; '
    '<span style="color:#dc2828">● CG</span> centre of gravity, <span style="color:#285adc">● CB</span> centre '
    'of buoyancy, <span style="color:#c800a0">● CT</span> centre of thrust and '
    '<span style="color:#6e6e6e">● CD</span> centre of drag (surge, sway, heave), joined by their offset; '
    "x fwd / y stbd / z down are the body axes; the grid lies under the vehicle.</div>"
)

_SEVERITY_LEVEL = {"error": "error", "warning": "warning", "info": "ok"}


def findings_html(findings) -> str:
    """Return findings as coloured lines (red breaks it, orange costs it, green is information)."""
    rows = []
    for w in findings:
        colour, mark = LEVEL_COLOURS[_SEVERITY_LEVEL[w.severity]]
        rows.append(f'<div style="color:{colour};margin:2px 0">{mark} {html_text(w.text)}</div>')
    return '<div style="font-size:0.85em;overflow-wrap:anywhere">' + "".join(rows) + "</div>"


def problems_html(a: Analysis) -> str:
    """Return every finding of the analysis as coloured lines (red breaks the layout, orange costs it)."""
    if not a.warnings:
        colour, mark = LEVEL_COLOURS["ok"]
        return f'<div style="color:{colour}">{mark} no problems: all six DoF controlled, neutral, thrust through the drag centre</div>'
    return findings_html(a.warnings)


def capacities_markdown(a: Analysis) -> str:
    """Return the largest pure force/torque per axis and direction as a small table."""
    rows = ["| DoF | − | + | unit |", "|---|---:|---:|---|"]
    for k, dof in enumerate(DOF_NAMES):
        lo, hi = a.max_wrench[k]
        rows.append(f"| {dof} | {lo:.1f} | {hi:.1f} | {'N' if k < 3 else 'N·m'} |")
    return "\n".join(rows)


class AnalysisPanel:
    """Handles of the Analysis tab in one browser tab."""

    def __init__(self, gui: viser.GuiApi, a: Analysis) -> None:
        self.legend = gui.add_html(LEGEND_HTML)
        self.problems = gui.add_html(problems_html(a))
        self.capacities = gui.add_markdown(capacities_markdown(a))
        # The report's performance part takes seconds on a cold cache (and another thread may hold its
        # cached_property lock): a new tab shows it computed already, or says it follows — the studio's
        # report thread fills it in. Computing it here blocked the tab's build (CI's lost Undo click).
        self.report = gui.add_html(_report_html(a) if "performance" in vars(a) else REPORT_FOLLOWS_HTML)

    def show(self, a: Analysis) -> None:
        """Show the analysis ``a``."""
        set_if_changed(self.problems, "content", problems_html(a))
        set_if_changed(self.capacities, "content", capacities_markdown(a))
        set_if_changed(self.report, "content", _report_html(a))


def _report_html(a: Analysis) -> str:
    return (
        '<pre style="white-space:pre-wrap;overflow-wrap:anywhere;font-size:0.72em;margin:0">'
        + html_text(text_report(a), keep_line_breaks=True)
        + "</pre>"
    )

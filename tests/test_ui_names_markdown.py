"""The studio's Markdown tables with hostile names, read back by an independent CommonMark parser
(markdown-it-py): each name is one cell's text, as typed, and no element comes of it. The browser's view
of the same is tests/browser/test_names_escaped.py."""

from __future__ import annotations

import re
import time
from html import unescape

from markdown_it import MarkdownIt

from studio.io.presets import load_preset, preset_path
from studio.ui.panels.compare import compare_markdown
from studio.vehicle.edits import rename_thruster

_MD = MarkdownIt("commonmark", {"html": True}).enable(["table", "strikethrough"])

DESIGN_NAME = (
    '<img src="http://203.0.113.9/d.png"> | *bold* `code` [link](http://203.0.113.9/) www.example.org'
)
THRUSTER_NAME = "T<img src=203.0.113.9>|*b* `c` [l](x:203.0.113.9) www.x.org"


def _cells(markdown: str, tag: str) -> list[list[str]]:
    """The rows of the first table in ``markdown``: each cell's HTML (without the link-splitting comments)."""
    page = _MD.render(markdown)
    table = re.search(r"<table>.*?</table>", page, flags=re.S)
    assert table is not None, page
    rows = []
    for row in re.findall(r"<tr>(.*?)</tr>", table.group(0), flags=re.S):
        cells = [
            c.replace("<!-- -->", "") for c in re.findall(rf"<{tag}[^>]*>(.*?)</{tag}>", row, flags=re.S)
        ]
        rows.append(cells)
    return [r for r in rows if r]


def _text(cell: str) -> str:
    """A cell's text, which must hold no element."""
    assert "<" not in cell, cell
    return unescape(cell)


def test_compare_header_cells_are_the_names_as_typed() -> None:
    import dataclasses

    design = dataclasses.replace(load_preset(), name=DESIGN_NAME)
    md = compare_markdown(design, [preset_path("paper-sphere-hover")], simulate_rows=False)
    header = [[_text(c) for c in r] for r in _cells(md, "th")]
    assert header == [["", f"{DESIGN_NAME} (open)", "paper-sphere-hover"]]
    assert {len(r) for r in _cells(md, "td")} == {3}


def test_optimise_table_names_the_kept_thruster_as_typed(studio, tab) -> None:
    studio.session.edit(lambda d: rename_thruster(d, "h-aft-port", THRUSTER_NAME), label="rename")
    panel = tab.optimise
    settings = {"generations": 5, "population": 6, "refinement": 0, "evaluate": "this process", "count": 2}
    for name, value in {**settings, "fixed": THRUSTER_NAME}.items():
        getattr(panel.controls, name).value = value
    assert panel.run(), panel.controls.status.content
    deadline = time.monotonic() + 120.0
    while panel.running and time.monotonic() < deadline:
        time.sleep(0.05)
    out = panel.outcome
    assert out is not None, panel.controls.status.content
    names = out.candidate.design.thruster_names
    assert THRUSTER_NAME in names
    rows = {r[0]: r[1:] for r in _cells(panel.controls.table.content, "td")}
    assert _text(rows["thrusters"][1]) == f"{len(names)}: {', '.join(names)}"
    assert panel.accept()
    status = _MD.render(panel.controls.status.content)
    assert "<img" not in status and f"({', '.join(names)})" in unescape(status.replace("<!-- -->", ""))

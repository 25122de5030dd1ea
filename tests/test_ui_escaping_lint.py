"""A lint over studio/ui: an f-string that goes straight into a Markdown or HTML element must pass each
name-like value through studio.ui.text (md_text, md_cell, md_code, html_text).

A heuristic, not a proof: it reads the f-strings written at the sink (``handle.content = f"…"``,
``add_markdown(f"…")``, ``add_html(f"…")``, ``say(f"…")`` …) and flags a value whose expression mentions a
name, label, error, file or path without one of the helpers around it. A text built first and handed on
in a variable is not followed; the real-browser test (tests/browser/test_names_escaped.py) is the check of
what the page shows.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

UI = Path(__file__).resolve().parents[1] / "studio" / "ui"

#: Calls whose argument lands in a Markdown or HTML element.
SINK_CALLS = frozenset({"add_markdown", "add_html", "say", "_say", "offer_reseat", "show_added_mass"})
#: The escaping helpers: anything inside one of them is escaped.
ESCAPERS = frozenset({"md_text", "md_cell", "md_code", "html_text"})
#: Calls whose result is a number, whatever they are given.
COUNTS = frozenset({"len"})
#: What a value that comes from a design, a file or an error is called in studio/ui.
NAME_LIKE = re.compile(
    r"name|label|err|file|path|description|twin|said|listed|moved|made|wanted|evaluator|saturated|stem|title"
)


def _called(node: ast.AST) -> str:
    if isinstance(node, ast.Call):
        f = node.func
        return f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
    return ""


def _sink_values(tree: ast.AST):
    """Expressions that become the content of a Markdown or HTML element."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign):
            for target in node.targets:
                if isinstance(target, ast.Attribute) and target.attr == "content":
                    yield node.value
        elif isinstance(node, ast.Call):
            name = _called(node)
            if name in SINK_CALLS and node.args:
                yield node.args[0]
            elif (
                name == "set_if_changed"
                and len(node.args) == 3
                and isinstance(node.args[1], ast.Constant)
                and node.args[1].value == "content"
            ):
                yield node.args[2]


def _unescaped(expr: ast.AST):
    """Formatted values in ``expr`` (outside any escaping call) that mention a name-like identifier."""
    if _called(expr) in ESCAPERS:
        return
    if isinstance(expr, ast.FormattedValue):
        escaped = _called(expr.value) in ESCAPERS | COUNTS
        if not escaped and expr.format_spec is None and NAME_LIKE.search(ast.unparse(expr.value)):
            yield expr
        return
    for child in ast.iter_child_nodes(expr):
        yield from _unescaped(child)


def _findings(source: str, path: str) -> list[str]:
    tree = ast.parse(source)
    return [
        f"{path}:{v.lineno}: {{{ast.unparse(v.value)}}} goes into Markdown/HTML unescaped"
        for value in _sink_values(tree)
        for v in _unescaped(value)
    ]


def test_names_in_markdown_and_html_sinks_are_escaped() -> None:
    found = [
        finding
        for path in sorted(UI.rglob("*.py"))
        for finding in _findings(path.read_text(encoding="utf-8"), str(path.relative_to(UI)))
    ]
    assert found == []


def test_the_lint_flags_a_bare_name_and_passes_an_escaped_one() -> None:
    bad = 'h.content = f"**{t.name} is off**"\ntab.say(f"deleted {name}")\nset_if_changed(h, "content", f"{err}")\n'
    assert len(_findings(bad, "x.py")) == 3
    good = (
        'h.content = f"**{md_text(t.name)} is {d:.0f} mm off**"\n'
        'tab.say(md_text(f"deleted {name}"))\n'
        'set_if_changed(h, "content", f"{html_text(err)} {count}")\n'
    )
    assert _findings(good, "x.py") == []

"""The UI code keeps its rooms (issue 20, item 7): an AST walk over ``studio/ui``.

A panel talks to its tab through a narrow interface of its own (a Protocol in its module, or the callbacks
it is given), so no panel imports the tab or the studio module — not even under ``TYPE_CHECKING`` — and the
tab talks to the studio through ``studio.ui.host.StudioHost``, so ``tab.py`` never imports ``studio.py``:
nothing in the UI imports in a circle. And no UI file grows past ``MAX_LINES``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
UI = ROOT / "studio" / "ui"
PANELS = UI / "panels"
MAX_LINES = 500


def _imported(path: Path) -> set[str]:
    """Every module ``path`` imports, anywhere in it (a ``TYPE_CHECKING`` block or a function included),
    with ``from x import y`` giving both ``x`` and ``x.y``."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module is not None:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


#: The studio module and the modules of its parts (``studio_edits.py``, ``studio_drags.py`` …: mixins of
#: ``Studio``, which import the tab).
_STUDIO_PARTS = {"studio.ui.studio"} | {f"studio.ui.{p.stem}" for p in UI.glob("studio_*.py")}


def _panel_files() -> list[Path]:
    return sorted(PANELS.glob("*.py"))


@pytest.mark.parametrize("path", _panel_files(), ids=lambda p: p.name)
def test_no_panel_imports_the_tab_or_the_studio(path: Path) -> None:
    imported = _imported(path)
    banned = {"studio.ui.tab", "studio.ui.file_actions", "studio.ui.tab_camera"} | _STUDIO_PARTS
    assert not imported & banned, f"{path.name} imports {sorted(imported & banned)}"


def test_the_tab_does_not_import_the_studio() -> None:
    for name in ("tab.py", "tab_camera.py", "file_actions.py", "host.py"):
        assert not _imported(UI / name) & _STUDIO_PARTS, name


def test_the_check_sees_an_import_under_type_checking(tmp_path: Path) -> None:
    sneaky = tmp_path / "sneaky.py"
    sneaky.write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from studio.ui.tab import TabView\n"
    )
    assert "studio.ui.tab" in _imported(sneaky)


@pytest.mark.parametrize("path", sorted(UI.rglob("*.py")), ids=lambda p: str(p.relative_to(UI)))
def test_no_ui_file_is_over_the_limit(path: Path) -> None:
    lines = len(path.read_text(encoding="utf-8").splitlines())
    name = str(path.relative_to(UI))
    assert lines <= MAX_LINES, f"{name} is {lines} lines, over {MAX_LINES}: split a concern out"

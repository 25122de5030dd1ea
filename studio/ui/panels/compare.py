"""The studio's compare view: the comparison table for any presets plus the open design, and
"save current as preset". Holds handles; the numbers come from ``studio.sim.compare``."""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, replace
from datetime import date
from pathlib import Path

import viser

from studio.errors import DesignError, shown
from studio.io.design_yaml import dumps, load_design
from studio.io.presets import PRESETS_DIR, USER_PRESETS_DIR, preset_files
from studio.sim.compare import compare, markdown_table
from studio.ui.page_script import WIDE_CLASS
from studio.ui.text import md_cell, md_code, md_text
from studio.vehicle.design import Design

__all__ = ["ComparePanel", "build_compare_panel", "compare_markdown", "save_as_preset"]

PRESET_NAME = re.compile(r"^[a-z0-9][a-z0-9-]{0,62}$")


@dataclass(frozen=True)
class ComparePanel:
    """Handles of the compare tab."""

    choices: dict[str, viser.GuiCheckboxHandle]
    simulate: viser.GuiCheckboxHandle
    run: viser.GuiButtonHandle
    table: viser.GuiMarkdownHandle
    save_name: viser.GuiTextHandle
    save: viser.GuiButtonHandle
    status: viser.GuiMarkdownHandle


def compare_markdown(current: Design, files: list[Path], *, simulate_rows: bool) -> str:
    """Return the markdown comparison of the open design with the preset ``files`` (every name escaped)."""
    others = [load_design(path) for path in files]
    designs = [replace(current, name=f"{current.name} (open)")] + others
    return markdown_table(compare(designs, simulate_rows=simulate_rows), cell=md_cell)


def save_as_preset(
    design: Design, name: str, *, user_dir: Path = USER_PRESETS_DIR, shipped_dir: Path = PRESETS_DIR
) -> Path:
    """Write ``design`` (renamed ``name``) to ``user_dir/name.yaml`` with a header saying where it came
    from; refuse bad names and names taken by a shipped or a saved preset."""
    if not PRESET_NAME.match(name):
        raise DesignError(
            "preset name", f"{shown(name)} must be lower-case letters, digits and dashes (e.g. my-rov-2)"
        )
    path = user_dir / f"{name}.yaml"
    if path.exists() or (shipped_dir / f"{name}.yaml").exists():
        raise DesignError("preset name", f"a preset called {shown(name)} already exists; choose another name")
    described = (design.description or "a layout saved from AUV Studio").splitlines() or [""]
    header = "\n".join(
        [
            f"{name} — {described[0]}",
            *described[1:],
            f"Sources: saved from AUV Studio on {date.today().isoformat()} from the open design "
            f"{shown(design.name)}; its numbers are the designer's.",
        ]
    )
    # dumps comments every header line, so a newline in the description cannot inject YAML.
    body = dumps(replace(design, name=name), base_dir=user_dir, header=header)
    tmp = path.with_name(path.name + ".tmp")
    try:
        user_dir.mkdir(parents=True, exist_ok=True)
        tmp.write_text(body, encoding="utf-8")
        tmp.replace(path)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise DesignError("preset name", f"cannot write {path.name} in {user_dir}: {err.strerror}") from None
    return path


def _shown_path(path: Path) -> str:
    """``path`` relative to the designer's home folder (``~/…``) when it lies there, as a person reads it."""
    try:
        return "~/" + str(path.resolve().relative_to(Path.home().resolve()))
    except ValueError:
        return path.name


def build_compare_panel(
    gui: viser.GuiApi,
    current: Callable[[], Design],
    *,
    presets_dir: Path = PRESETS_DIR,
    user_dir: Path = USER_PRESETS_DIR,
    on_saved: Callable[[Path], None] | None = None,
) -> ComparePanel:
    """Add the compare controls to ``gui`` (inside a tab) and wire them to ``current()``.

    The table opens in a wide window too (a tab is too narrow for several designs); ``on_saved`` is told
    of each saved preset, so the Files list shows it at once.
    """
    files = preset_files(presets_dir, user_dir)
    choices = {label: gui.add_checkbox(label, False) for label in files}
    simulate = gui.add_checkbox(
        "include simulated rows", True, hint="max speed, step responses, station keeping (slower)"
    )
    run = gui.add_button("Compare")
    wide = gui.add_button("Open the table in a wide window", disabled=True)
    table = gui.add_markdown("Tick presets and press Compare: the open design is the first column.")
    save_name = gui.add_text("preset name", "", hint="lower-case letters, digits and dashes, e.g. my-rov-2")
    save = gui.add_button("Save current as preset")
    status = gui.add_markdown("")
    shown_table: list[str] = []

    @run.on_click
    def _(_event) -> None:
        picked = [files[label] for label, box in choices.items() if box.value]
        table.content = "Comparing…"
        try:
            text = compare_markdown(current(), picked, simulate_rows=simulate.value)
        except (DesignError, OSError) as err:
            table.content = f"**Not compared:** {md_text(err)}"
            return
        table.content = text
        shown_table[:] = [text]
        wide.disabled = False

    @wide.on_click
    def _(event) -> None:
        if not shown_table or event.client is None:
            return
        with event.client.gui.add_modal("Comparison") as modal:
            # The marker widens this modal (studio.ui.page_script.STYLE): viser's modals are ~440 px wide.
            event.client.gui.add_html(f'<span class="{WIDE_CLASS}"></span>')
            event.client.gui.add_markdown(shown_table[0])
            event.client.gui.add_button("Close").on_click(lambda _e: modal.close())

    @save.on_click
    def _(_event) -> None:
        try:
            path = save_as_preset(
                current(), save_name.value.strip(), user_dir=user_dir, shipped_dir=presets_dir
            )
        except DesignError as err:
            status.content = f"**Not saved:** {md_text(err)}"
            return
        status.content = (
            f"Saved as preset {md_code(f'user/{path.stem}')} ({md_text(_shown_path(path))}); "
            "it is in Files → preset."
        )
        if on_saved is not None:
            on_saved(path)

    return ComparePanel(choices, simulate, run, table, save_name, save, status)

"""The download menu in a real browser: each format arrives as a file with the right content."""

from __future__ import annotations

from pathlib import Path

import trimesh

from studio.io.design_yaml import loads
from studio.io.presets import PRESETS_DIR, load_preset

from .conftest import open_preset, open_studio
from .page_js import SHOWS


def _download(page, fmt: str) -> bytes:
    page.get_by_role("tab", name="Files").click()
    if fmt != "yaml":
        page.get_by_role("combobox", name="format").click()  # viser's dropdown: a Mantine select
        page.get_by_role("option", name=fmt, exact=True).click()
    with page.expect_download(timeout=30_000) as info:
        page.get_by_role("button", name="Download").click()
    return Path(info.value.path()).read_bytes()


def test_download_yaml_loads_back_and_a_mesh_format_is_a_mesh(page, studio, tmp_path) -> None:
    open_studio(page, studio)
    text = _download(page, "yaml").decode()
    assert loads(text, base_dir=PRESETS_DIR) == load_preset()
    stl = tmp_path / "v.stl"
    stl.write_bytes(_download(page, "stl"))
    mesh = trimesh.load_mesh(stl)
    assert mesh.volume > 0.013  # the 13.6 L hull plus thruster bodies


def test_the_file_name_shown_follows_the_open_design(page, fresh) -> None:
    # The menu's line names the file a download will save; opening another design must not leave it naming
    # the old one (it did: opening a preset kept "→ paper-oval-hover.yaml" while the file came as the
    # preset's), and a download's own line still says what was sent.
    open_studio(page, fresh)
    page.get_by_role("tab", name="Files").click()
    page.wait_for_function(SHOWS, arg="→ paper-oval-hover.yaml", timeout=60_000)
    open_preset(page, "vectored-8-heavy-rov")
    page.wait_for_function(SHOWS, arg="→ vectored-8-heavy-rov.yaml", timeout=60_000)
    assert "→ paper-oval-hover.yaml" not in page.locator("body").inner_text()
    with page.expect_download(timeout=30_000) as info:
        page.get_by_role("button", name="Download").click()
    assert info.value.suggested_filename == "vectored-8-heavy-rov.yaml"
    page.wait_for_function(SHOWS, arg="Sent vectored-8-heavy-rov.yaml", timeout=60_000)
    page.keyboard.press("Control+z")  # undo the open: the old design, and its name, are back
    page.wait_for_function(SHOWS, arg="→ paper-oval-hover.yaml", timeout=60_000)

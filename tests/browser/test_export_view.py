"""The download menu in a real browser: each format arrives as a file with the right content."""

from __future__ import annotations

from pathlib import Path

import trimesh

from studio.io.design_yaml import loads
from studio.io.presets import PRESETS_DIR, load_preset

from .conftest import open_studio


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

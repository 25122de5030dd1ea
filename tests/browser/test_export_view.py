"""The download menu in a real browser: each format arrives as a file with the right content."""

from __future__ import annotations

import pytest
import trimesh
import viser

from studio.analysis import analyze
from studio.io.design_yaml import loads
from studio.presets import PRESETS_DIR, load_preset
from studio.ui.app import build_scene


@pytest.fixture(scope="module")
def studio_url():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    build_scene(server, analyze(load_preset()))
    yield f"http://127.0.0.1:{server.get_port()}"
    server.stop()


def _download(page, fmt: str) -> bytes:
    page.get_by_role("tab", name="Export").click()
    if fmt != "yaml":
        page.get_by_role("combobox").click()  # viser's dropdown: a Mantine select
        page.get_by_role("option", name=fmt, exact=True).click()
    with page.expect_download(timeout=30_000) as info:
        page.get_by_role("button", name="Download").click()
    return open(info.value.path(), "rb").read()


def test_download_yaml_loads_back_and_a_mesh_format_is_a_mesh(page, studio_url, tmp_path) -> None:
    page.goto(studio_url)
    page.wait_for_function("() => !document.body.innerText.includes('Connecting')", timeout=60_000)
    text = _download(page, "yaml").decode()
    assert loads(text, base_dir=PRESETS_DIR) == load_preset()
    stl = tmp_path / "v.stl"
    stl.write_bytes(_download(page, "stl"))
    mesh = trimesh.load(stl)
    assert mesh.volume > 0.013  # the 13.6 L hull plus thruster bodies

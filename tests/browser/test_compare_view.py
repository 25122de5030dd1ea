"""The compare tab in a real browser: compare with a preset, save the open design as a preset."""

from __future__ import annotations

import shutil

import pytest
import viser

from studio.analysis import analyze
from studio.io.design_yaml import load_design
from studio.presets import PRESETS_DIR, load_preset
from studio.ui.app import build_scene


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    presets = tmp_path_factory.mktemp("presets")
    for p in PRESETS_DIR.glob("*.yaml"):
        shutil.copy(p, presets / p.name)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    build_scene(server, analyze(load_preset()), presets_dir=presets, user_presets_dir=presets / "user")
    yield f"http://127.0.0.1:{server.get_port()}", presets
    server.stop()


def test_compare_and_save_as_preset(page, studio) -> None:
    url, presets = studio
    page.goto(url)
    page.wait_for_function("() => !document.body.innerText.includes('Connecting')", timeout=60_000)
    page.get_by_role("tab", name="Compare").click()
    page.get_by_role("checkbox", name="include simulated rows").uncheck()  # the static rows are enough here
    page.get_by_role("checkbox", name="paper-oval-hover").check()
    page.get_by_role("button", name="Compare").click()
    # innerText holds only what is shown: the Analysis tab's report is hidden behind the Compare tab.
    page.wait_for_function("() => document.body.innerText.includes('paper-oval-hover (open)')", timeout=60_000)
    shown = page.inner_text("body")
    assert "condition number" in shown and "★" in shown

    # The compare tab's only text box (viser's <label for> does not point at the input element).
    page.get_by_role("textbox").fill("my-layout")
    page.get_by_role("button", name="Save current as preset").click()
    page.wait_for_function("() => document.body.innerText.includes('Saved as preset')", timeout=30_000)
    saved = presets / "user" / "my-layout.yaml"
    assert load_design(saved).name == "my-layout"
    # A second save under the same name is refused and says why; the file is left as it was.
    before = saved.read_text()
    page.get_by_role("button", name="Save current as preset").click()
    page.wait_for_function("() => document.body.innerText.includes('already exists')", timeout=30_000)
    assert saved.read_text() == before

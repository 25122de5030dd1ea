"""The compare tab in a real browser: compare with a preset, save the open design as a preset."""

from __future__ import annotations

from studio.io.design_yaml import load_design

from .conftest import open_studio


def test_compare_and_save_as_preset(page, studio) -> None:
    presets = studio.presets_dir
    open_studio(page, studio)
    page.get_by_role("tab", name="Compare").click()
    page.get_by_role("checkbox", name="include simulated rows").uncheck()  # the static rows are enough here
    page.get_by_role("checkbox", name="paper-oval-hover").check()
    page.get_by_role("button", name="Compare").click()
    # innerText holds only what is shown: the Analysis tab's report is hidden behind the Compare tab.
    page.wait_for_function(
        "() => document.body.innerText.includes('paper-oval-hover (open)')", timeout=60_000
    )
    shown = page.inner_text("body")
    assert "condition number" in shown and "★" in shown

    # The compare tab's only text box (viser's <label for> does not point at the input element).
    # The Compare tab's one visible text box (viser's <label for> does not point at the input).
    page.locator("input[type=text]:visible, input:not([type]):visible").last.fill("my-layout")
    page.get_by_role("button", name="Save current as preset").click()
    page.wait_for_function("() => document.body.innerText.includes('Saved as preset')", timeout=30_000)
    saved = presets / "user" / "my-layout.yaml"
    assert load_design(saved).name == "my-layout"
    shown = page.inner_text("body")
    assert "user/my-layout" in shown and str(presets) not in shown  # said relative, not as an absolute path
    # It is in Files at once, without a restart.
    page.get_by_role("tab", name="Files").click()
    page.get_by_role("combobox", name="preset").click()
    page.get_by_role("option", name="user/my-layout", exact=True).wait_for(timeout=30_000)
    page.keyboard.press("Escape")
    page.get_by_role("tab", name="Compare").click()
    # A second save under the same name is refused and says why; the file is left as it was.
    before = saved.read_text()
    page.get_by_role("button", name="Save current as preset").click()
    page.wait_for_function("() => document.body.innerText.includes('already exists')", timeout=30_000)
    assert saved.read_text() == before

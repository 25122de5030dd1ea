"""Choices not yet applied are kept through refreshes, in a real browser.

Every refresh (an edit in another tab, the report) wrote the design's shape back into the Hull tab's shape
dropdown and hid the chosen shape's boxes: a designer who chose "myring" and typed its boxes applied the
design's old shape instead (likewise the cylinder's ends and "CG given", and in the Power tab the battery's
mount and a thruster's catalog model, and in the Files tab a preset chosen in the list before Open preset).
Each test here failed so on the unmodified Hull, Power and Files panels.

Not here: boxes filled one after another faster than viser 1.1.1's page sends (its one 50 ms throttled
sender keeps only the latest message, so a box's text can be replaced in flight by the next box's). A page
script that held such keystrokes was tried and left out: the studio then received every box in most runs
but not all (the first box's text was still lost now and then), and a held box could show its old text.
The same sender loses a box's text put in with one input event (a paste, an autofill) when the form's
changed-mark follows it within 50 ms; typed key by key, the last keystroke's text arrives.
"""

from __future__ import annotations

import math

import pytest

from .conftest import newest_tab, open_studio
from .page_js import SHOWS

#: The Myring boxes → (what is typed, the design's field, the number it means there). No typed number
#: equals what the box showed before (0.2), so a box whose text never arrived shows in the hull.
MYRING = {
    "diameter (m)": ("0.17", "diameter_m", 0.17),
    "nose length a (m)": ("0.11", "nose_length_m", 0.11),
    "mid-body length b (m)": ("0.31", "mid_length_m", 0.31),
    "tail length c (m)": ("0.23", "tail_length_m", 0.23),
    "nose exponent n": ("2.0", "nose_exponent", 2.0),
    "tail half-angle θ (°)": ("20", "tail_half_angle_rad", math.radians(20.0)),
}
APPLY_HULL = "Apply hull and mass"


def _box(page, label: str):
    """The input box labelled ``label`` (viser's label is a sibling, not tied to the input)."""
    return page.locator(f"xpath=//label[normalize-space(.)='{label}']/ancestor::*[.//input][1]//input").first


def _choose(page, dropdown: str, option: str) -> None:
    """Choose ``option`` in the dropdown labelled ``dropdown``, as a designer does."""
    page.get_by_role("combobox", name=dropdown).click()
    page.get_by_role("option", name=option, exact=True).click()


def _wait_done(tab, panel, done) -> None:
    """Wait until ``done()`` holds or ``panel`` says under its Apply why it refused; fail on a refusal."""
    from tests.viser_client import wait_for

    assert wait_for(lambda: done() or panel.note.visible, timeout_s=60.0), tab.verdict.status.content
    assert not panel.note.visible, f"refused: {panel.note.content}"


def _hull_as_typed(hull) -> None:
    for label, (text, field, value) in MYRING.items():
        assert getattr(hull, field) == pytest.approx(value, rel=1e-12), (label, text, getattr(hull, field))


def _rename_in_another_tab(page, fresh, tab_a, old: str, new: str) -> None:
    """Rename thruster ``old`` to ``new`` from a second tab speaking viser's protocol (two software-rendered
    pages in one browser starve each other on this machine); return once tab A has been refreshed and its
    page shows it (its status line says the other tab's edit)."""
    from viser import _messages as messages

    from tests.viser_client import ViserClient, wait_for

    other = ViserClient(f"ws://127.0.0.1:{fresh.server.get_port()}", decode=True)
    try:
        tab_b = newest_tab(fresh, (tab_a,))
        other.select_thruster(old)
        assert wait_for(lambda: tab_b.selected == old)
        name_box = other.gui_uuid("GuiTextMessage", "name")
        rename = other.gui_uuid("GuiButtonMessage", "Rename")
        assert name_box is not None and rename is not None
        other.send(messages.GuiUpdateMessage(uuid=name_box, updates={"value": new}))
        assert wait_for(lambda: tab_b.thrusters.name.value == new)
        other.send(messages.GuiUpdateMessage(uuid=rename, updates={"value": True}))
        assert wait_for(lambda: new in fresh.session.design.thruster_names, timeout_s=30.0)
        # Both tabs have been refreshed to the renamed design (the design each last showed): closed
        # sooner, the other tab's refresh wrote to a closed connection (logged by the studio).
        for tab in (tab_a, tab_b):
            assert wait_for(lambda t=tab: new in t._shown_design.thruster_names, timeout_s=30.0)
    finally:
        other.close()
    page.wait_for_function(SHOWS, arg=f"rename {old} → {new}", timeout=30_000)


def _fill_and_wait(page, tab, boxes: dict[str, str]) -> None:
    """Type each box key by key, as a designer does, and wait until the studio holds its text.

    Key by key, not with one ``fill``: a box's first keystroke in a form also marks the form changed, and
    viser's page sends that mark through the same throttled sender, so a box's whole text put in with one
    input event can be replaced in flight by the mark (the limit the module doc states); its later
    keystrokes each send the box's text again, the last one after the mark."""
    from tests.viser_client import wait_for

    by_label = {b.label: b for b in (*tab.hull.dims.values(), tab.hull.mass, *tab.hull.cg.boxes)}
    for label, text in boxes.items():
        box = _box(page, label)
        box.click()
        box.press("Control+a")
        box.press_sequentially(text)
        assert wait_for(lambda b=by_label[label], t=text: b.text == t, timeout_s=30.0), label


def test_a_chosen_shape_and_its_typed_boxes_survive_another_tabs_edit(page, fresh) -> None:
    open_studio(page, fresh)
    tab = newest_tab(fresh)
    page.get_by_role("tab", name="Hull").click()
    _choose(page, "shape", "myring")
    _box(page, "nose exponent n").wait_for(state="visible", timeout=30_000)
    _fill_and_wait(page, tab, {label: text for label, (text, _f, _v) in MYRING.items()})
    _rename_in_another_tab(page, fresh, tab, "v-top-aft", "v-top-rear")
    assert tab.hull.shape.value == "myring"
    assert page.get_by_role("combobox", name="shape").input_value() == "myring"
    assert _box(page, "nose exponent n").is_visible()
    page.get_by_role("button", name=APPLY_HULL).click()
    _wait_done(tab, tab.hull, lambda: fresh.session.design.hull.shape == "myring")
    _hull_as_typed(fresh.session.design.hull)
    assert "v-top-rear" in fresh.session.design.thruster_names  # the other tab's edit is kept


def test_chosen_ends_and_cg_given_survive_another_tabs_edit(page, fresh) -> None:
    open_studio(page, fresh)
    tab = newest_tab(fresh)
    page.get_by_role("tab", name="Hull").click()
    _choose(page, "shape", "cylinder")
    _box(page, "diameter (m)").wait_for(state="visible", timeout=30_000)
    _choose(page, "cylinder ends", "flat")
    page.get_by_role("checkbox", name="CG given (else computed)").check()
    from tests.viser_client import wait_for

    assert wait_for(lambda: tab.hull.ends.value == "flat" and tab.hull.cg_given.value, timeout_s=30.0)
    _fill_and_wait(page, tab, {"length (m)": "0.5", "diameter (m)": "0.19", "CG z (m)": "0.01"})
    _rename_in_another_tab(page, fresh, tab, "v-top-aft", "v-top-rear")
    assert (tab.hull.shape.value, tab.hull.ends.value, tab.hull.cg_given.value) == ("cylinder", "flat", True)
    assert page.get_by_role("combobox", name="cylinder ends").input_value() == "flat"
    assert page.get_by_role("checkbox", name="CG given (else computed)").is_checked()
    page.get_by_role("button", name=APPLY_HULL).click()
    _wait_done(tab, tab.hull, lambda: fresh.session.design.hull.shape == "cylinder")
    design = fresh.session.design
    assert (design.hull.length_m, design.hull.diameter_m, design.hull.ends) == (0.5, 0.19, "flat")
    cg = design.mass.centre_of_gravity_m
    assert cg is not None and cg[2] == 0.01


def test_a_chosen_battery_mount_survives_another_tabs_edit(page, fresh) -> None:
    from tests.viser_client import wait_for

    open_studio(page, fresh)
    tab = newest_tab(fresh)
    page.get_by_role("tab", name="Power").click()
    _choose(page, "battery mount", "external")
    assert wait_for(lambda: tab.power.mount.value == "external", timeout_s=30.0)
    _rename_in_another_tab(page, fresh, tab, "v-top-aft", "v-top-rear")
    assert tab.power.mount.value == "external"
    assert page.get_by_role("combobox", name="battery mount").input_value() == "external"
    page.get_by_role("button", name="Apply battery").click()
    _wait_done(tab, tab.power, lambda: fresh.session.design.electrical.battery is not None)
    battery = fresh.session.design.electrical.battery
    assert battery is not None and battery.mount == "external"


def test_a_chosen_thruster_model_survives_another_tabs_edit(page, fresh) -> None:
    from tests.viser_client import wait_for

    open_studio(page, fresh)
    tab = newest_tab(fresh)
    page.get_by_role("tab", name="Power").click()
    _choose(page, "set the model of", "h-front-port")
    _choose(page, "catalog model", "T100")
    assert wait_for(lambda: tab.power.model.value == "T100", timeout_s=30.0)
    _rename_in_another_tab(page, fresh, tab, "v-top-aft", "v-top-rear")
    assert tab.power.model.value == "T100"
    assert page.get_by_role("combobox", name="catalog model").input_value() == "T100"
    design = fresh.session.design
    page.get_by_role("button", name="Set thruster model").click()
    _wait_done(tab, tab.power, lambda: fresh.session.design is not design)
    changed = fresh.session.design
    assert changed.thrusters[changed.thruster_names.index("h-front-port")].model == "T100"


def test_a_preset_chosen_in_the_list_survives_another_tabs_edit(page, fresh) -> None:
    from tests.viser_client import wait_for

    open_studio(page, fresh)
    tab = newest_tab(fresh)
    page.get_by_role("tab", name="Files").click()
    _choose(page, "preset", "paper-cylinder-hover")
    assert wait_for(lambda: tab.files.preset.value == "paper-cylinder-hover", timeout_s=30.0)
    _rename_in_another_tab(page, fresh, tab, "v-top-aft", "v-top-rear")
    assert tab.files.preset.value == "paper-cylinder-hover"
    assert page.get_by_role("combobox", name="preset").input_value() == "paper-cylinder-hover"
    page.get_by_role("button", name="Open preset").click()
    assert wait_for(lambda: fresh.session.design.name == "paper-cylinder-hover", timeout_s=60.0), (
        tab.verdict.status.content
    )

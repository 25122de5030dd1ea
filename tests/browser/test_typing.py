"""Typed numbers reach the studio exactly as typed, box after box, in a real browser.

The house rule is that a number is kept as typed, keystroke by keystroke. Two things broke it:

- viser 1.1.1's page sends every GUI message of a panel through one sender throttled to 50 ms that keeps
  only the latest message of each window: filled box after box at machine speed, one box's text was
  replaced in flight by the next box's and never reached the studio (the page showed the Myring nose
  exponent's "2", the studio's box still held its initial 0.2). The first two tests failed so on the
  unmodified page script, for the Hull tab's Myring boxes and for the Thrusters tab's position and
  direction boxes. They fill the boxes in one go from the page (as a form filler does): filled by
  Playwright one call a box, the boxes come 50 ms apart or more on a loaded machine and the test passed
  on the old page script by luck of timing.
- every refresh (an edit in another tab, the report) wrote the design's shape back into the Hull tab's
  shape dropdown and hid the chosen shape's boxes: a designer who chose "myring" and typed its boxes
  applied the design's old shape instead (likewise the cylinder's ends and "CG given", and in the Power
  tab the battery's mount and a thruster's catalog model, and in the Files tab a preset chosen in the
  list before Open preset). The last five tests failed so on the unmodified Hull, Power and Files panels.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from .conftest import newest_tab, open_studio
from .page_js import SHOWS, pick_thruster

#: The Myring boxes → (what is typed, the design's field, the number it means there). No typed number
#: equals what the box showed before (0.2), so a box whose text never arrived shows in the hull.
MYRING = {
    "diameter (m)": ("0.17", "diameter_m", 0.17),
    "nose length a (m)": ("0.11", "nose_length_m", 0.11),
    "mid-body length b (m)": ("0.31", "mid_length_m", 0.31),
    "tail length c (m)": ("0.23", "tail_length_m", 0.23),
    "nose exponent n": ("2", "nose_exponent", 2.0),
    "tail half-angle θ (°)": ("20", "tail_half_angle_rad", math.radians(20.0)),
}
#: The Thrusters tab's boxes of v-top-front (at (0.12, 0, −0.095) m, pointing (0, 0, 1)) → what is typed.
#: Every one differs from what the box showed; the direction is a unit vector as typed (0.48² + 0.6² +
#: 0.64² = 1).
MOVE = {
    "position x (m)": "0.125",
    "position y (m)": "0.005",
    "position z (m)": "-0.11",
    "direction x": "0.48",
    "direction y": "0.6",
    "direction z": "0.64",
}
APPLY_HULL = "Apply hull and mass"


def _box(page, label: str):
    """The input box labelled ``label`` (viser's label is a sibling, not tied to the input)."""
    return page.locator(f"xpath=//label[normalize-space(.)='{label}']/ancestor::*[.//input][1]//input").first


#: Type each ``[label, text]`` into its box, one box after another in one go, as a form filler or the
#: browser's autofill does: focus the box, select its text and insert the new text through the browser's
#: editing path (what Playwright's ``fill`` does, without a round trip to the test between two boxes, so
#: the boxes come faster than viser's 50 ms throttle however loaded the machine is).
FILL_AT_ONCE = """(pairs) => {
  for (const [label, text] of pairs) {
    const box = document.evaluate(`//label[normalize-space(.)='${label}']/ancestor::*[.//input][1]//input`,
      document, null, XPathResult.FIRST_ORDERED_NODE_TYPE, null).singleNodeValue;
    if (!box) throw new Error('no box ' + label);
    box.focus();
    box.select();
    if (!document.execCommand('insertText', false, text)) throw new Error('could not type into ' + label);
  }
}"""


def _fill_at_once(page, boxes: dict[str, str]) -> None:
    page.evaluate(FILL_AT_ONCE, [[label, text] for label, text in boxes.items()])
    for label, text in boxes.items():
        assert _box(page, label).input_value() == text  # the page shows each box as typed at once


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


def test_myring_boxes_filled_one_after_another_reach_the_studio_as_typed(page, fresh) -> None:
    open_studio(page, fresh)
    tab = newest_tab(fresh)
    page.get_by_role("tab", name="Hull").click()
    _choose(page, "shape", "myring")
    _box(page, "nose exponent n").wait_for(state="visible", timeout=30_000)
    _fill_at_once(page, {label: text for label, (text, _f, _v) in MYRING.items()})
    page.get_by_role("button", name=APPLY_HULL).click()
    _wait_done(tab, tab.hull, lambda: fresh.session.design.hull.shape == "myring")
    _hull_as_typed(fresh.session.design.hull)
    for label, (text, _field, _value) in MYRING.items():
        assert _box(page, label).input_value() == text  # the page shows the numbers as typed, too


def test_thruster_boxes_filled_one_after_another_reach_the_studio_as_typed(page, fresh) -> None:
    open_studio(page, fresh)
    tab = newest_tab(fresh)
    pick_thruster(page, "v-top-front")
    page.wait_for_function(
        "() => [...document.querySelectorAll('input')].some(i => i.value === '-0.095')", timeout=30_000
    )
    before = fresh.session.design
    _fill_at_once(page, MOVE)
    page.get_by_role("button", name="Apply position and direction").click()
    _wait_done(tab, tab.thrusters, lambda: fresh.session.design is not before)
    t = fresh.session.design.thrusters[fresh.session.design.thruster_names.index("v-top-front")]
    assert t.position_m == (0.125, 0.005, -0.11)
    assert np.allclose(t.direction, (0.48, 0.6, 0.64), rtol=0.0, atol=1e-12), t.direction


def _rename_in_another_tab(fresh, tab_a, old: str, new: str) -> None:
    """Rename thruster ``old`` to ``new`` from a second tab speaking viser's protocol (two software-rendered
    pages in one browser starve each other on this machine); return once tab A has been refreshed."""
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


def _fill_and_wait(page, tab, boxes: dict[str, str]) -> None:
    """Fill each box and wait until the studio holds its text (a designer's pace: nothing in flight)."""
    from tests.viser_client import wait_for

    by_label = {b.label: b for b in (*tab.hull.dims.values(), tab.hull.mass, *tab.hull.cg.boxes)}
    for label, text in boxes.items():
        _box(page, label).fill(text)
        assert wait_for(lambda b=by_label[label], t=text: b.text == t, timeout_s=30.0), label


def test_a_chosen_shape_and_its_typed_boxes_survive_another_tabs_edit(page, fresh) -> None:
    open_studio(page, fresh)
    tab = newest_tab(fresh)
    page.get_by_role("tab", name="Hull").click()
    _choose(page, "shape", "myring")
    _box(page, "nose exponent n").wait_for(state="visible", timeout=30_000)
    _fill_and_wait(page, tab, {label: text for label, (text, _f, _v) in MYRING.items()})
    _rename_in_another_tab(fresh, tab, "v-top-aft", "v-top-rear")
    # The refresh has reached the page too (the status line says the other tab's edit).
    page.wait_for_function(SHOWS, arg="rename v-top-aft → v-top-rear", timeout=30_000)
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
    _rename_in_another_tab(fresh, tab, "v-top-aft", "v-top-rear")
    page.wait_for_function(SHOWS, arg="rename v-top-aft → v-top-rear", timeout=30_000)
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
    _rename_in_another_tab(fresh, tab, "v-top-aft", "v-top-rear")
    page.wait_for_function(SHOWS, arg="rename v-top-aft → v-top-rear", timeout=30_000)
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
    _rename_in_another_tab(fresh, tab, "v-top-aft", "v-top-rear")
    page.wait_for_function(SHOWS, arg="rename v-top-aft → v-top-rear", timeout=30_000)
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
    _rename_in_another_tab(fresh, tab, "v-top-aft", "v-top-rear")
    page.wait_for_function(SHOWS, arg="rename v-top-aft → v-top-rear", timeout=30_000)
    assert tab.files.preset.value == "paper-cylinder-hover"
    assert page.get_by_role("combobox", name="preset").input_value() == "paper-cylinder-hover"
    page.get_by_role("button", name="Open preset").click()
    assert wait_for(lambda: fresh.session.design.name == "paper-cylinder-hover", timeout_s=60.0), (
        tab.verdict.status.content
    )

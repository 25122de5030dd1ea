"""The studio at its edges, in a real browser (issue 22, items 1, 2, 6, 7 and 8).

Each test failed on the studio before its number boxes became text boxes: a typed ``-0.12`` became
``0.12`` (viser's number box re-parsed ``-0`` to ``0`` mid-typing), ``0`` on the way to ``0.6`` popped a red
"outside this input's range" toast, Duplicate put ``h-aft-port``'s copy exactly on ``h-aft-starboard``, the
inside-hull refusal carried raw floats and was cut off below the verdict window, and after Esc the Thrusters
panel still showed the old thruster while a rename in another tab dropped this tab's selection.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from studio.vehicle.catalog import CATALOG

from .conftest import newest_tab, open_studio
from .page_js import SHOWS, pick_thruster

#: Every shape of number a designer types, and the number it means (a decimal comma where the keyboard
#: has one: the studio takes ",5" as 0.5 whatever the browser's locale).
SHAPES = (("-0.12", -0.12), ("-.5", -0.5), ("1e-3", 0.001), ("-0", 0.0), ("0.", 0.0), (",5", 0.5))
#: How a box shows a number after Apply: at its precision, trailing zeros dropped, never "-0".
SHOWN = {-0.12: "-0.12", -0.5: "-0.5", 0.001: "0.001", 0.0: "0", 0.5: "0.5"}
#: The toast viser's number box raised for each intermediate keystroke outside its range.
RANGE_TOAST = "outside this input's range"


def _box(page, label: str):
    """The input box labelled ``label`` (viser's label is a sibling, not tied to the input)."""
    return page.locator(f"xpath=//label[normalize-space(.)='{label}']/ancestor::*[.//input][1]//input").first


def _type(page, label: str, text: str) -> list[str]:
    """Select all in box ``label`` and type ``text`` key by key; return what the box read after each key."""
    box = _box(page, label)
    box.click()
    box.press("Control+a")
    seen = []
    for key in text:
        page.keyboard.type(key)
        seen.append(box.input_value())
    return seen


def _wait(page, text: str, timeout: int = 30_000) -> None:
    page.wait_for_function(SHOWS, arg=text, timeout=timeout)


def _wait_box(page, label: str, text: str) -> None:
    page.wait_for_function(
        "([l, t]) => { const x = document.evaluate(`//label[normalize-space(.)='${l}']/ancestor::*[.//input][1]//input`,"
        " document, null, XPathResult.FIRST_ORDERED_NODE_TYPE, null).singleNodeValue; return x && x.value === t; }",
        arg=[label, text],
        timeout=30_000,
    )


#: How the studio's last word on a commit starts, once it has said all it will (an edit first shows its
#: label, then what it did).
FINAL = ("moved ", "duplicated ", "hull ", "pose target (", "**Not applied:**", "**Not set:**")


def _said(tab, press) -> str:
    """Clear the tab's status line, ``press()`` a button, and return what the studio said about it."""
    from tests.viser_client import wait_for

    tab.say("")
    press()
    assert wait_for(lambda: tab.verdict.status.content.startswith(FINAL), timeout_s=30.0), (
        f"the studio said {tab.verdict.status.content!r}"
    )
    return tab.verdict.status.content


def _toasts(page) -> list[str]:
    return page.locator(".mantine-Notification-root").all_inner_texts()


def _thruster(studio, name: str):
    design = studio.session.design
    return design.thrusters[design.thruster_names.index(name)]


def test_a_typed_minus_sign_is_kept_key_by_key_and_applied(page, fresh) -> None:
    open_studio(page, fresh)
    tab = newest_tab(fresh)
    pick_thruster(page, "v-top-front")
    _wait_box(page, "position z (m)", "-0.095")
    seen = _type(page, "position z (m)", "-0.12")
    assert seen == ["-", "-0", "-0.", "-0.1", "-0.12"]  # nothing typed is lost or rewritten
    page.keyboard.press("Tab")
    assert _box(page, "position z (m)").input_value() == "-0.12"
    said = _said(tab, lambda: page.get_by_role("button", name="Apply position and direction").click())
    assert said == "moved v-top-front by numbers"
    assert _thruster(fresh, "v-top-front").position_m == (0.12, 0.0, -0.12)  # above the hull, as typed
    _wait_box(page, "position z (m)", "-0.12")


def test_enter_in_a_box_applies_it(page, fresh) -> None:
    open_studio(page, fresh)
    tab = newest_tab(fresh)
    pick_thruster(page, "v-top-aft")
    _wait_box(page, "position z (m)", "-0.095")
    _type(page, "position z (m)", "-0.11")
    said = _said(tab, lambda: page.keyboard.press("Enter"))
    assert said == "moved v-top-aft by numbers"
    assert _thruster(fresh, "v-top-aft").position_m == (-0.12, 0.0, -0.11)


def test_a_duplicate_never_lands_on_another_thruster_and_says_where_it_went(page, fresh) -> None:
    open_studio(page, fresh)
    tab = newest_tab(fresh)
    pick_thruster(page, "h-aft-port")
    before = set(fresh.session.design.thruster_names)
    said = _said(tab, lambda: page.get_by_role("button", name="Duplicate").click())
    (copy_name,) = set(fresh.session.design.thruster_names) - before
    copy = _thruster(fresh, copy_name)
    for other in fresh.session.design.thrusters:
        if other.name != copy_name:
            gap = float(np.linalg.norm(np.subtract(copy.position_m, other.position_m)))
            assert gap >= CATALOG[str(copy.model)].nozzle_diameter_m - 1e-9, (other.name, gap)  # ducts clear
    where = "(" + ", ".join(f"{v * 1e3:.1f}".replace("-", "\u2212") for v in copy.position_m) + ") mm"
    assert said.startswith(f"duplicated h-aft-port as {copy_name} at {where}")
    assert "h-aft-starboard" in said  # why not the mirror image: its twin is there
    _wait(page, f"as {copy_name} at {where}")  # and the panel says it too, in full


def test_typing_into_a_ranged_box_raises_no_toast_and_a_bad_number_is_refused_in_words(page, fresh) -> None:
    open_studio(page, fresh)
    tab = newest_tab(fresh)
    page.get_by_role("tab", name="Hull").click()
    _wait_box(page, "length (m)", "0.52")
    _type(page, "length (m)", "0.6")
    said = _said(tab, lambda: page.get_by_role("button", name="Apply hull and mass").click())
    assert said.startswith("hull oval")
    assert fresh.session.design.hull.length_m == 0.6
    _type(page, "length (m)", "0.005")
    said = _said(tab, lambda: page.get_by_role("button", name="Apply hull and mass").click())
    assert said.startswith("**Not applied:** length (m): 0.005 m is out of range")
    assert fresh.session.design.hull.length_m == 0.6
    _wait(page, "it must be between 0.01 and 100 m")  # under the box, in words
    assert not [t for t in _toasts(page) if RANGE_TOAST in t]  # no toast, mid-typing or after


def test_the_inside_hull_refusal_is_in_words_and_shown_whole(page, fresh) -> None:
    page.set_viewport_size({"width": 1280, "height": 800})
    open_studio(page, fresh)
    tab = newest_tab(fresh)
    pick_thruster(page, "v-top-front")
    _wait_box(page, "position z (m)", "-0.095")
    _type(page, "position x (m)", "-0.0005328577438445363")
    _type(page, "position z (m)", "0.01")
    before = fresh.session.design
    said = _said(tab, lambda: page.get_by_role("button", name="Apply position and direction").click())
    assert fresh.session.design == before
    assert "at (\u22120.5, 0.0, 10.0) mm is inside the hull" in said
    note = page.locator(".auv-note").filter(has_text="is inside the hull")
    note.wait_for(state="visible", timeout=30_000)
    text = note.inner_text()
    assert "(\u22120.5, 0.0, 10.0) mm" in text and text.rstrip().endswith(
        "(a thruster in a tunnel through the hull takes mount: tunnel)"
    )
    assert not re.search(r"\d\.\d{5,}", text) and "-0.0" not in text  # no raw floats
    fits = note.evaluate(
        "e => { const r = e.getBoundingClientRect(); return e.scrollWidth <= e.clientWidth + 1 && r.bottom <= innerHeight && r.right <= innerWidth; }"
    )
    assert fits  # wrapped and whole, nothing cut off
    _wait(page, "mount: tunnel)")


def test_after_esc_the_panel_shows_no_thruster_and_says_why_rename_is_off(page, fresh) -> None:
    open_studio(page, fresh)
    tab = newest_tab(fresh)
    pick_thruster(page, "v-top-aft")
    _wait_box(page, "position z (m)", "-0.095")
    page.mouse.click(300, 700)  # the page, not a field
    page.keyboard.press("Escape")
    _wait(page, "no thruster is selected")
    assert tab.selected is None
    assert page.get_by_role("combobox", name="thruster").input_value() == "(none selected)"
    assert _box(page, "position z (m)").input_value() == ""
    assert _box(page, "position z (m)").is_disabled()
    for button in ("Rename", "Apply position and direction", "Duplicate", "Delete thruster"):
        assert page.get_by_role("button", name=button).is_disabled(), button
    pick_thruster(page, "v-top-front")  # picking again brings it all back
    _wait_box(page, "position x (m)", "0.12")
    assert not page.get_by_role("button", name="Rename").is_disabled()


def test_a_rename_in_another_tab_keeps_this_tabs_selection_on_the_renamed_thruster(page, fresh) -> None:
    from viser import _messages as messages

    from tests.viser_client import ViserClient, wait_for

    open_studio(page, fresh)
    tab_a = newest_tab(fresh)
    pick_thruster(page, "v-top-aft")
    _wait_box(page, "name", "v-top-aft")
    # The other tab: a second page speaking viser's protocol (two software-rendered pages in one
    # browser starve each other on this machine), renaming the same thruster as a designer would.
    other = ViserClient(f"ws://127.0.0.1:{fresh.server.get_port()}", decode=True)
    try:
        tab_b = newest_tab(fresh, (tab_a,))
        other.select_thruster("v-top-aft")
        assert wait_for(lambda: tab_b.selected == "v-top-aft")
        name_box, rename = (
            other.gui_uuid("GuiTextMessage", "name"),
            other.gui_uuid("GuiButtonMessage", "Rename"),
        )
        assert name_box is not None and rename is not None
        other.send(messages.GuiUpdateMessage(uuid=name_box, updates={"value": "v-top-rear"}))
        assert wait_for(lambda: tab_b.thrusters.name.value == "v-top-rear")
        other.send(messages.GuiUpdateMessage(uuid=rename, updates={"value": True}))
        assert wait_for(lambda: "v-top-rear" in fresh.session.design.thruster_names)
    finally:
        other.close()
    page.wait_for_function(
        "() => [...document.querySelectorAll('input')].some(i => i.value === 'v-top-rear')", timeout=30_000
    )
    assert tab_a.selected == "v-top-rear"
    # The name box and the thruster picker are two messages: the picker's may land after the box's.
    picker = page.get_by_role("combobox", name="thruster")
    page.wait_for_function("(el) => el.value === 'v-top-rear'", arg=picker.element_handle(), timeout=30_000)
    _wait_box(page, "name", "v-top-rear")


# ---------------------------------------------------------------- every shape into every kind of box


def _apply_each_shape(page, tab, label: str, press, read, check) -> None:
    """Type each shape into box ``label``, check it key by key, commit with ``press`` and check the box
    and the studio (``read()`` → the number applied, ``check(said, value)`` → whether it was taken)."""
    for text, value in SHAPES:
        seen = _type(page, label, text)
        assert seen == [text[: k + 1] for k in range(len(text))], (label, text, seen)
        said = _said(tab, press)
        if check(said, value):
            assert read() == pytest.approx(value, abs=1e-12), (label, text, said)
            _wait_box(page, label, SHOWN[value])
        else:
            assert _box(page, label).input_value() == text  # a refused number stays as typed
    assert not [t for t in _toasts(page) if RANGE_TOAST in t]


def test_every_shape_of_number_in_every_kind_of_box(page, fresh) -> None:
    from studio.errors import number_text

    page.set_viewport_size({"width": 1280, "height": 900})
    open_studio(page, fresh)
    tab = newest_tab(fresh)

    # Position: a top thruster's height; below the top of the hull it is refused (inside the hull).
    pick_thruster(page, "v-top-front")
    _wait_box(page, "position z (m)", "-0.095")
    apply = page.get_by_role("button", name="Apply position and direction")

    def placed(said: str, value: float) -> bool:
        if -0.0887 < value < 0.0887:  # the oval's surface under x = 0.12 m is at z = ±88.7 mm
            assert "is inside the hull" in said and "mm" in said, said
            return False
        assert said == "moved v-top-front by numbers", said
        return True

    _apply_each_shape(
        page,
        tab,
        "position z (m)",
        apply.click,
        lambda: _thruster(fresh, "v-top-front").position_m[2],
        placed,
    )

    # Direction: the x part of a vertical thruster's push; the studio keeps it a unit vector.
    _type(page, "position z (m)", "-0.095")
    _said(tab, apply.click)
    for text, value in SHAPES:
        _type(page, "direction z", "1")
        _type(page, "direction x", text)
        said = _said(tab, apply.click)
        assert said == "moved v-top-front by numbers", said
        d = _thruster(fresh, "v-top-front").direction
        assert d == pytest.approx(np.array([value, 0.0, 1.0]) / math.hypot(value, 1.0), abs=1e-12), text
        _wait_box(page, "direction x", number_text(d[0], 4))

    # Hull: the length (at least 10 mm): the negative, tiny and zero ones are refused in words.
    page.get_by_role("tab", name="Hull").click()
    hull_apply = page.get_by_role("button", name="Apply hull and mass")

    def sized(said: str, value: float) -> bool:
        if value < 0.01:
            assert said.startswith("**Not applied:** length (m):") and "out of range" in said, said
            return False
        assert said.startswith("hull oval"), said
        return True

    _apply_each_shape(
        page, tab, "length (m)", hull_apply.click, lambda: fresh.session.design.hull.length_m, sized
    )

    # Simulate: the current and the pose target take any number.
    page.get_by_role("tab", name="Simulate").click()
    water = page.get_by_role("button", name="Set target and current")

    def taken(said: str, _value: float) -> bool:
        assert said.startswith("pose target ("), said
        return True

    current, target = (
        (lambda: fresh.sim_settings["current"][0]),
        (lambda: fresh.sim_settings["target_pos"][2]),
    )
    _apply_each_shape(page, tab, "current north (m/s)", water.click, current, taken)
    _apply_each_shape(page, tab, "target down (m)", water.click, target, taken)

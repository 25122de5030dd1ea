"""The Power tab in a real browser (issue 20, item 4): set a thruster to T100 and the battery to 14.8 V and
see Compare's endurance rows filled — where before they read "—" in every column and nothing said why."""

from __future__ import annotations

import re

import pytest

from studio.vehicle import catalog

from .conftest import open_studio
from .page_js import SHOWS

ENDURANCE_ROWS = (
    "endurance hovering (h)",
    "endurance in 0.4 m/s current (h)",
    "endurance in 0.8 m/s current (h)",
    "endurance in 1.2 m/s current (h)",
)


def _box(page, label: str):
    """The input box labelled ``label`` (viser's label is a sibling, not tied to the input)."""
    return page.locator(f"xpath=//label[normalize-space(.)='{label}']/ancestor::*[.//input][1]//input").first


def _choose(page, label: str, option: str) -> None:
    page.get_by_role("combobox", name=label).click()
    page.get_by_role("option", name=option, exact=True).click()


def _compare_rows(page, unlike: str | None = None) -> dict[str, str]:
    """Compare's table as shown: row label → the open design's cell (once its endurance cell is no longer
    ``unlike``: the table of an earlier Compare stays on the page until the new one arrives)."""
    page.get_by_role("tab", name="Compare").click()
    page.get_by_role("checkbox", name="include simulated rows").uncheck()
    page.get_by_role("button", name="Compare").click()
    page.wait_for_function(
        "(unlike) => [...document.querySelectorAll('tr')].some(tr => { const td = [...tr.querySelectorAll('td')];"
        " return td.length >= 2 && td[0].innerText.startsWith('endurance hovering')"
        " && td[1].innerText.trim() !== unlike; })",
        arg=unlike,
        timeout=60_000,
    )
    cells = page.evaluate(
        "() => [...document.querySelectorAll('tr')].map(tr => [...tr.querySelectorAll('td')].map(td => td.innerText.trim()))"
    )
    return {row[0]: row[1] for row in cells if len(row) >= 2}


def test_a_t100_and_a_14_8_v_battery_fill_compares_endurance_rows(page, fresh) -> None:
    open_studio(page, fresh)
    before = _compare_rows(page)
    for row in ENDURANCE_ROWS:
        assert before[row] == "— (needs electrical.battery)"  # the row says what it needs

    page.get_by_role("tab", name="Power").click()
    _choose(page, "set the model of", "h-front-port")
    _choose(page, "catalog model", "T100")
    page.get_by_role("button", name="Set thruster model").click()
    page.wait_for_function(SHOWS, arg="h-front-port model T100", timeout=30_000)
    _box(page, "battery voltage (V)").fill("14.8")
    _box(page, "battery voltage (V)").press("Tab")
    page.get_by_role("button", name="Apply battery").click()
    page.wait_for_function(SHOWS, arg="Battery battery: 100.0 Wh at 14.80 V", timeout=30_000)

    design = fresh.session.design
    t = design.thrusters[design.thruster_names.index("h-front-port")]
    assert t.model == "T100" and t.max_forward_n == catalog.voltage_curve("T100", 14.8).max_forward_n
    battery = design.electrical.battery
    assert battery is not None and battery.voltage_v == 14.8 and battery.energy_wh == 100.0

    after = _compare_rows(page, unlike=before["endurance hovering (h)"])
    hover = fresh.session.analysis.performance.hover
    assert hover.endurance_h is not None
    for row in ENDURANCE_ROWS:
        assert re.fullmatch(r"[0-9][0-9.,]*", after[row]), f"{row}: {after[row]!r}"
    assert float(after["endurance hovering (h)"]) == pytest.approx(hover.endurance_h, rel=1e-3)

"""Make neutral and level, in a real browser (issue 20, item 2): on the default vehicle made 0.4 kg heavy
with its battery 30 mm aft, the Components tab proposes one edit in words, applies it on request, and the
vehicle is then neutral and level (re-analysed from scratch) — one step that one Undo takes back.

It failed before the button existed: there was nothing to propose or apply.
"""

from __future__ import annotations

import dataclasses
import math

from studio.vehicle import component_edits as ce
from studio.vehicle.analysis import NEUTRAL_TOLERANCE, analyze
from studio.vehicle.design import Design
from tests.viser_client import wait_for

from .conftest import open_studio
from .page_js import SHOWS

PROPOSAL = "() => { const e = document.querySelector('.auv-balance-proposal'); return e ? e.innerText : ''; }"


def _heavy_and_tail_down(d: Design) -> Design:
    d = ce.move_component(d, "battery", (-0.03, 0.0, 0.05))[0]
    return dataclasses.replace(d, mass=dataclasses.replace(d.mass, mass_kg=d.mass.mass_kg + 0.4))


def test_make_neutral_and_level_is_one_proposed_undoable_edit(page, fresh) -> None:
    fresh.session.edit(_heavy_and_tail_down, label="0.4 kg heavy, battery 30 mm aft")
    before = fresh.session.design
    hs0 = analyze(before).hydrostatics
    assert hs0.net_buoyancy_n < -3.0 and hs0.trim_pitch_rad is not None and abs(hs0.trim_pitch_rad) > 0.1
    open_studio(page, fresh)
    page.wait_for_function(SHOWS, arg="thrust–drag", timeout=60_000)
    page.get_by_role("tab", name="Components").click()
    page.get_by_role("button", name="Propose neutral and level").click()
    page.wait_for_function(f"() => ({PROPOSAL})().includes('Proposal:')", timeout=60_000)
    text = page.evaluate(PROPOSAL)
    assert "foam" in text and "neutral" in text and "level" in text, text
    assert fresh.session.design == before  # shown, not applied
    page.get_by_role("button", name="Apply proposal").click()
    page.wait_for_function(f"() => ({PROPOSAL})().includes('applied')", timeout=60_000)
    after = fresh.session.design
    assert after != before and fresh.session.undo_label() == "make neutral and level"
    hs = analyze(after).hydrostatics  # re-analysed from scratch, not the proposal's own figures
    assert abs(hs.net_buoyancy_n) <= NEUTRAL_TOLERANCE * hs.weight_n
    assert hs.trim_pitch_rad is not None and hs.trim_roll_rad is not None
    assert max(abs(hs.trim_pitch_rad), abs(hs.trim_roll_rad)) <= math.radians(0.1)
    assert hs.metacentric_height_m >= 0.005
    # The Components tab shows the level vehicle; one Undo takes the whole edit back.
    page.wait_for_function(
        "() => document.querySelector('.auv-balance-trim').innerText.includes('pitch 0.00°')", timeout=30_000
    )
    page.get_by_role("button", name="Undo").click()
    # The studio first, then the page: a CI run timed out waiting for the page alone, which could not say
    # whether the click never reached the studio or the page was not shown the undone design.
    assert wait_for(lambda: fresh.session.design == before, timeout_s=30.0), (
        f"the Undo click did not undo: the studio's next undo is {fresh.session.undo_label()!r}"
    )
    page.wait_for_function(
        "() => document.querySelector('.auv-balance-trim').innerText.includes('pitch +')", timeout=30_000
    )

"""What one drag preview sends to the page (issue 24 item 2: fewer messages per preview).

Every message a viser buffer takes (the dragging tab's and the shared scene's) is recorded while one
preview is shown; the counts are exact, so a message added to the drag's path shows here.
"""

from __future__ import annotations

import numpy as np
import pytest
from viser import _messages as messages
from viser.infra._async_message_buffer import AsyncMessageBuffer

from studio.ui.panels.verdict import verdict_line_html

NAME = "v-top-front"


@pytest.fixture
def sent(monkeypatch):
    """The messages pushed to any of viser's buffers while ``sent.on`` is True, in order."""
    push = AsyncMessageBuffer.push

    class Record(list):
        on = False

    record = Record()

    def recording(self, message) -> None:
        if record.on:
            record.append(message)
        push(self, message)

    monkeypatch.setattr(AsyncMessageBuffer, "push", recording)
    return record


def _preview(studio, tab, sent, dx_m: float):
    design = studio.session.design
    start = np.array(design.thrusters[design.thruster_names.index(NAME)].position_m)
    sent.clear()
    sent.on = True
    a = studio.preview_drag(NAME, start + [dx_m, 0.0, 0.0], owner=tab)
    sent.on = False
    assert a is not None, "the preview was not shown"
    return a


def test_a_preview_moves_the_selection_with_one_pose_and_leaves_the_hidden_line_alone(studio, tab, sent):
    tab.select(NAME)
    a = _preview(studio, tab, sent, 0.01)
    poses = [m for m in sent if isinstance(m, messages.SetPositionMessage)]
    assert [m.name for m in poses] == ["/vehicle/selected"], "the highlight alone moves; its name rides on it"
    line_uuid = tab.verdict.line._impl.uuid
    assert not [m for m in sent if isinstance(m, messages.GuiUpdateMessage) and m.uuid == line_uuid], (
        "the collapsed line was sent while it is hidden"
    )
    text_uuid = tab.verdict.text._impl.uuid
    assert [m for m in sent if isinstance(m, messages.GuiUpdateMessage) and m.uuid == text_uuid], (
        "the verdict of the layout under the pointer was not sent"
    )
    assert tab.highlight.position == pytest.approx(
        a.design.thrusters[a.design.thruster_names.index(NAME)].position_m, abs=1e-6
    )
    assert tab.label.name.startswith("/vehicle/selected/"), "the name is a child of the highlight"
    assert tab.label.position[2] < 0.0, "the name sits above its highlight (−z is up)"


def test_a_slide_along_the_top_sends_the_ducts_positions_but_no_turn(studio, tab, sent):
    """viser sends a batched pose only when it changed: the ducts' turns stay home on a flat slide."""
    tab.select(NAME)
    _preview(studio, tab, sent, 0.01)  # the first turns nothing either, but measure from a settled drag
    _preview(studio, tab, sent, 0.02)
    updates = [
        m for m in sent if isinstance(m, messages.SceneNodeUpdateMessage) and m.name == "/vehicle/ducts"
    ]
    changed = sorted(k for m in updates for k in m.updates)
    assert changed == ["batched_positions"]


def test_the_line_shows_the_latest_preview_once_collapsed(studio, tab, sent):
    tab.select(NAME)
    a = _preview(studio, tab, sent, 0.015)
    tab.collapse_verdict(True)
    assert tab.verdict.line.content == verdict_line_html(a)
    b = _preview(studio, tab, sent, -0.015)
    assert tab.verdict.line.content == verdict_line_html(b), "a collapsed line follows the drag"
    tab.collapse_verdict(False)

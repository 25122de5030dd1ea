"""Crafted websocket messages cannot break the studio for anyone: each is refused before viser acts on it,
the design and the other tabs are untouched, and the studio's threads keep running. Sent over a real
websocket, as a hostile page or program would."""

from __future__ import annotations

import dataclasses
import threading

import numpy as np
import pytest
from viser import _messages as messages

from .viser_client import wait_for

# viser warns as it decodes the deliberately malformed messages these tests send; that is the point.
pytestmark = pytest.mark.filterwarnings("ignore:\\[viser\\].*does not match annotation:UserWarning")


def _update(handle, **updates) -> messages.GuiUpdateMessage:
    return messages.GuiUpdateMessage(uuid=handle._impl.uuid, updates=updates)


def _refused(studio, count: int) -> bool:
    return wait_for(lambda: len(studio.server.message_guard.refused) >= count)


def test_a_client_cannot_replace_the_undo_buttons_callbacks(studio, tab) -> None:
    undo = tab.verdict.edit
    callbacks = list(undo._impl.update_cb)
    tab.ws.send(_update(undo, update_cb=[]))
    assert _refused(studio, 1)
    assert undo._impl.update_cb == callbacks
    # Undo still works for everyone: edit, then press Undo from the tab.
    before = studio.session.design
    studio.session.edit(lambda d: dataclasses.replace(d, name="edited"), label="rename")
    tab.ws.send(_update(undo, value="Undo"))
    assert wait_for(lambda: studio.session.design == before)


def test_a_nan_speed_is_refused_and_the_live_loop_keeps_running(studio, tab) -> None:
    tab.ws.send(_update(tab.simulate.speed, value=float("nan")))
    tab.ws.send(_update(tab.simulate.speed, value=1e9))  # outside the slider's range
    assert _refused(studio, 2)
    assert studio.runner.speed == 1.0
    frames = threading.Event()
    studio.runner.play()
    studio.live.drive_wrench(np.array([5.0, 0, 0, 0, 0, 0]), hold_attitude=True)
    t0 = studio.live.t
    assert wait_for(lambda: studio.live.t > t0 + 0.2, timeout_s=30)
    frames.set()


def test_a_malformed_gizmo_pose_is_refused_and_the_scene_keeps_updating(studio, tab) -> None:
    name = "v-top-front"
    tab.select(name)
    owner = str(tab.client.client_id)  # the gizmo lives in this tab's own scene
    for position in ([0.1], [float("nan"), 0.0, 0.0]):
        tab.ws.send_raw(
            {
                "type": "TransformControlsUpdateMessage",
                "name": f"/vehicle/drag/{name}",
                "wxyz": [1.0, 0, 0, 0],
                "position": position,
                "owner": owner,
            }
        )
    assert _refused(studio, 2)
    assert np.asarray(tab.gizmo.position).shape == (3,)
    direction = tab.design.thrusters[tab.design.thruster_names.index(name)].direction
    tab.apply_numbers((0.11, 0.0, -0.095), direction)
    assert tab.gizmo.position == pytest.approx((0.11, 0.0, -0.095))


def test_out_of_list_choices_and_huge_text_are_refused(studio, tab) -> None:
    selected = tab.thrusters.pick.value
    tab.ws.send(_update(tab.thrusters.pick, value="no-such-thruster"))
    tab.ws.send(_update(tab.thrusters.name, value="x" * 10_000))
    box = tab.thrusters.position.boxes[0].handle  # a number box is text: a list is not text
    tab.ws.send(_update(box, value=[0.1, 0.2]))
    assert _refused(studio, 3)
    assert tab.thrusters.pick.value == selected
    assert len(tab.thrusters.name.value) < 100
    assert isinstance(box.value, str)


def test_an_upload_larger_than_its_limit_or_than_announced_is_refused(studio, tab) -> None:
    tab.ws.send(
        messages.FileTransferStartUpload(
            source_component_uuid=tab.files.upload_design._impl.uuid,
            transfer_uuid="t1",
            filename="huge.yaml",
            mime_type="text/yaml",
            part_count=1,
            size_bytes=50 * 2**20,
        )
    )
    assert _refused(studio, 1)
    assert "MiB" in studio.server.message_guard.refused[-1]
    tab.ws.send(
        messages.FileTransferStartUpload(
            source_component_uuid=tab.files.upload_design._impl.uuid,
            transfer_uuid="t2",
            filename="small.yaml",
            mime_type="text/yaml",
            part_count=2,
            size_bytes=10,
        )
    )
    tab.ws.send(
        messages.FileTransferPart(
            source_component_uuid=tab.files.upload_design._impl.uuid,
            transfer_uuid="t2",
            part_index=0,
            content=b"x" * 8,
        )
    )
    tab.ws.send(
        messages.FileTransferPart(
            source_component_uuid=tab.files.upload_design._impl.uuid,
            transfer_uuid="t2",
            part_index=1,
            content=b"x" * 8000,
        )
    )
    assert _refused(studio, 2)
    assert "more bytes than it announced" in studio.server.message_guard.refused[-1]
    name = "n\x00.yaml"
    tab.ws.send(
        messages.FileTransferStartUpload(
            source_component_uuid=tab.files.upload_design._impl.uuid,
            transfer_uuid="t3",
            filename=name,
            mime_type="text/yaml",
            part_count=1,
            size_bytes=3,
        )
    )
    assert _refused(studio, 3)


def test_honest_values_still_get_through(studio, tab) -> None:
    tab.ws.send(_update(tab.simulate.speed, value=2.0))
    assert wait_for(lambda: studio.runner.speed == 2.0)
    options = tab.thrusters.pick.options
    tab.ws.send(_update(tab.thrusters.pick, value=options[2]))
    assert wait_for(lambda: tab.selected == options[2])


def test_a_tabs_first_message_is_checked_too(studio) -> None:
    """viser reads a tab's first camera message before its connect callbacks run: a non-finite camera as
    the very first message is refused, and no view is built for that tab."""
    from .viser_client import ViserClient

    port = studio.server.get_port()
    bad = ViserClient(f"ws://127.0.0.1:{port}", camera=False)
    bad.send_raw(
        {
            "type": "ViewerCameraMessage",
            "wxyz": [1.0, 0.0, 0.0, 0.0],
            "position": [float("nan"), 1.0, -1.0],
            "fov": 1.0,
            "near": 0.01,
            "far": 100.0,
            "image_height": 600,
            "image_width": 960,
            "look_at": [0.0, 0.0, 0.0],
            "up_direction": [0.0, 0.0, -1.0],
        }
    )
    assert _refused(studio, 1)
    assert "ViewerCameraMessage" in studio.server.message_guard.refused[-1]
    good = ViserClient(f"ws://127.0.0.1:{port}")  # an honest tab after it is served as usual
    assert wait_for(lambda: len(studio.tabs) == 1, timeout_s=60.0)
    # Refused before viser's own handler read it: the bad connection never became a tab.
    assert len(studio.server.get_clients()) == 1
    assert all(np.all(np.isfinite(t.client.camera.position)) for t in studio.tabs.values())
    bad.close()
    good.close()


def _start_upload(ws, button, transfer: str, size_bytes: int, *, part: bytes = b"") -> None:
    ws.send(
        messages.FileTransferStartUpload(
            source_component_uuid=button._impl.uuid,
            transfer_uuid=transfer,
            filename=f"{transfer}.stl",
            mime_type="model/stl",
            part_count=4,
            size_bytes=size_bytes,
        )
    )
    if part:
        ws.send(
            messages.FileTransferPart(
                source_component_uuid=button._impl.uuid, transfer_uuid=transfer, part_index=0, content=part
            )
        )


def _held_by_viser(studio) -> int:
    """How many unfinished uploads viser holds parts of, over the shared GUI and every tab's own."""
    states = [studio.server.gui._current_file_upload_states]
    states += [c.gui._current_file_upload_states for c in studio.server.get_clients().values()]
    return sum(len(s) for s in states)


def test_unfinished_uploads_are_capped_per_tab_and_overall_and_freed(studio) -> None:
    from studio.ui.message_guard import (
        MAX_PENDING_UPLOAD_BYTES,
        MAX_PENDING_UPLOAD_BYTES_PER_TAB,
    )

    from .viser_client import ViserClient

    port = studio.server.get_port()
    guard = studio.server.message_guard
    clients = [ViserClient(f"ws://127.0.0.1:{port}") for _ in range(4)]
    assert wait_for(lambda: len(studio.tabs) == 4, timeout_s=120.0)
    views = {v.client.client_id: v for v in studio.tabs.values()}
    tabs = [views[cid] for cid in sorted(views)]
    mib = 2**20
    size = 60 * mib  # under a mesh upload's own 64 MiB limit
    assert size <= MAX_PENDING_UPLOAD_BYTES_PER_TAB < 2 * size
    assert 3 * size <= MAX_PENDING_UPLOAD_BYTES < 4 * size
    # The views were built for these clients in connection order.
    for ws, view in zip(clients, tabs):
        view.ws = ws
    part = b"s" * mib
    _start_upload(tabs[0].ws, tabs[0].files.upload_mesh, "a1", size, part=part)
    _start_upload(tabs[0].ws, tabs[0].files.upload_mesh, "a2", size, part=part)  # the same tab again
    assert _refused(studio, 1)
    assert "a tab may upload at once" in guard.refused[-1]
    for k, view in enumerate(tabs[1:3], start=1):
        _start_upload(view.ws, view.files.upload_mesh, f"b{k}", size, part=part)
    assert wait_for(lambda: guard.pending_upload_bytes == 3 * size)
    _start_upload(tabs[3].ws, tabs[3].files.upload_mesh, "c", size, part=part)  # a fourth: over the total
    assert _refused(studio, 2)
    assert "it takes at once" in guard.refused[-1]
    assert wait_for(lambda: _held_by_viser(studio) == 3)
    # A tab that leaves mid-upload frees its part; a stalled upload is dropped after the idle time.
    tabs[1].ws.close()
    assert wait_for(lambda: guard.pending_upload_bytes == 2 * size and _held_by_viser(studio) == 2)
    guard.upload_idle_s = 0.5
    assert wait_for(lambda: guard.pending_upload_bytes == 0 and _held_by_viser(studio) == 0, timeout_s=30)
    # Both stalled uploads (a1 and b2) are told, each before its bytes are freed.
    assert sum("stalled" in text for text in guard.refused) == 2
    # Room again: the same tab may upload once more.
    count = len(guard.refused)
    _start_upload(tabs[0].ws, tabs[0].files.upload_mesh, "a3", size, part=part)
    assert wait_for(lambda: guard.pending_upload_bytes == size)
    assert len(guard.refused) == count
    for ws in clients:
        ws.close()

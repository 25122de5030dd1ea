"""A new tab's build (issue 24 item 3): the verdict goes out on its own first, the panels as one batch.

Every message pushed to the new tab's buffer is recorded with whether the buffer was holding its
messages back (``client.atomic()``) when it came; the order and the batch are exact, not timed.
"""

from __future__ import annotations

from viser import _messages as messages
from viser.infra._async_message_buffer import AsyncMessageBuffer

from tests.viser_client import ViserClient, wait_for


def test_the_verdict_goes_first_and_the_panels_in_one_batch(studio, monkeypatch) -> None:
    push = AsyncMessageBuffer.push
    pushed: list[tuple[object, messages.Message, bool]] = []

    def recording(self, message) -> None:
        pushed.append((self, message, self.atomic_counter > 0))
        push(self, message)

    monkeypatch.setattr(AsyncMessageBuffer, "push", recording)
    client = ViserClient(f"ws://127.0.0.1:{studio.server.get_port()}")
    try:
        assert wait_for(lambda: len(studio.tabs) == 1, timeout_s=60.0), "the tab's view was not built"
        view = next(iter(studio.tabs.values()))
        verdict_uuid = view.verdict.text._impl.uuid
        tabs_uuid = view.tabs._impl.uuid
        mine = [
            (m, held)
            for buffer, m, held in pushed
            if buffer is view.client._websock_connection.get_message_buffer()
        ]
        verdict_at = next(k for k, (m, _) in enumerate(mine) if getattr(m, "uuid", None) == verdict_uuid)
        tabs_at = next(k for k, (m, _) in enumerate(mine) if getattr(m, "uuid", None) == tabs_uuid)
        assert verdict_at < tabs_at
        assert not mine[verdict_at][1], "the verdict was held back with the panels"
        held = [m for m, h in mine[tabs_at:] if h]
        assert mine[tabs_at][1], "the panels were sent one window at a time"
        assert len(held) > 100, f"only {len(held)} of the panels' messages went as one batch"
    finally:
        client.close()


def test_the_verdict_reaches_the_page_in_a_window_of_its_own_of_gui_messages_only(studio) -> None:
    # The page applies a window of GUI messages at once, but one with a scene node or the theme in it at
    # its next 3-D frame; and a window that also carries the panels is applied with all ~350 of them.
    client = ViserClient(f"ws://127.0.0.1:{studio.server.get_port()}", decode=True, camera=False)
    windows: dict[int, list[dict]] = {}
    client.on_message = lambda m: windows.setdefault(client.received, []).append(m)
    client.send_camera()
    try:
        assert wait_for(lambda: len(studio.tabs) == 1, timeout_s=60.0), "the tab's view was not built"
        view = next(iter(studio.tabs.values()))
        verdict_uuid, tabs_uuid = view.verdict.text._impl.uuid, view.tabs._impl.uuid

        def window_of(uuid: str) -> int | None:
            return next((k for k, ms in windows.items() for m in ms if m.get("uuid") == uuid), None)

        assert wait_for(lambda: window_of(tabs_uuid) is not None, timeout_s=60.0), "no panels came"
        verdict_window, panels_window = window_of(verdict_uuid), window_of(tabs_uuid)
        assert verdict_window is not None and verdict_window < panels_window  # type: ignore[operator]
        kinds = {m["type"] for m in windows[verdict_window]}
        assert all(k.startswith("Gui") and k != "Gui3DMessage" for k in kinds), sorted(kinds)
    finally:
        client.close()

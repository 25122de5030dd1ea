"""``send_alone`` on a viser that keeps its message buffer otherwise: the tab still builds, its messages sent."""

from __future__ import annotations

from typing import Any, cast

from studio.ui.first_window import send_alone


class _OtherViserClient:
    """A client of a viser whose connection has no ``_state.message_buffer`` (only ``flush`` is public API)."""

    def __init__(self) -> None:
        self.flushes = 0
        self.client_id = 0
        self._websock_connection = object()

    def flush(self) -> None:
        self.flushes += 1


def test_without_viser_1_1_1s_buffer_the_messages_are_flushed_and_no_wait_is_claimed() -> None:
    client = _OtherViserClient()
    assert send_alone(cast(Any, client)) is False
    assert client.flushes == 1

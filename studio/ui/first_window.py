"""Send what a browser tab was given so far on its own window, before a batch that follows.

A new tab shows its verdict first, then builds its ~350 panel messages in one ``client.atomic()`` block.
``client.flush()`` only asks viser's event loop to send: the loop takes the messages on its next turn, and
the builder entered the atomic block first (viser's window loop takes no message while a block is open), so
the verdict went out in the same windows as every panel, and the page applied them all in one long task
before the verdict showed (``benchmarks/fresh_tab.py``: 341 messages in the windows before the verdict).
"""

from __future__ import annotations

import time

import viser

__all__ = ["send_alone"]

#: How long a tab's build waits for its first window to be taken (s): a loop busy for longer (a loaded
#: machine) costs the verdict its own window, never the tab.
SEND_WAIT_S = 0.25


def send_alone(client: viser.ClientHandle, *, timeout_s: float = SEND_WAIT_S) -> bool:
    """Flush ``client``'s messages and wait until viser's window loop has taken every one queued so far (True),
    so that an atomic block opened next cannot hold them back; False if the tab left or ``timeout_s`` passed."""
    # viser 1.1.1's message buffer, which has no public view: another viser (the project asks for >= 1.1.1)
    # may keep it otherwise, and then the verdict goes out as flush() sends it, with the panels.
    try:
        buffer = client._websock_connection._state.message_buffer  # pyright: ignore[reportAttributeAccessIssue]
        last = buffer.message_counter - 1
        cursors, _ = buffer.generator_cursors, buffer.done
    except AttributeError:
        client.flush()
        return False
    client.flush()
    end = time.monotonic() + timeout_s
    while cursors.get(client.client_id, -1) < last:
        if buffer.done or time.monotonic() > end:
            return False
        time.sleep(0.001)  # the builder's own thread; viser's loop runs meanwhile
    return True

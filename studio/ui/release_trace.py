"""An opt-in trace of when each gizmo release reaches the studio, for ``benchmarks/stress.py``.

A stall the benchmark measures (release sent → the tab has handled the answer) is three shares: the way
to the studio, the studio's own work, and the way back to the tab until the tab has decoded it. The
benchmark times the first and last ends itself; the window that carries the answer says when the studio
handed it to the websocket (viser stamps every window with the server's ``time.perf_counter()``, just
before it is sent). What only the studio can say is when the release arrived: with the environment
variable ``AUV_STUDIO_RELEASE_TRACE`` naming a file, each ``TransformControlsDragEndMessage`` the
studio's event loop reads is appended to it as one line,

    ``<perf_counter s> <client id> <owner> <gizmo name>``

written before any handler of the release runs, and each answer the studio gives a dragging tab (its status
line set once the release is committed and every tab refreshed) as

    ``answered <perf_counter s> <client id> <1 if the release changed the design, else 0>``

— an answer that changed nothing the tab can see (the gizmo back where it was, the same status text,
which viser does not resend) is then still on record. ``time.perf_counter()`` is ``CLOCK_MONOTONIC`` on
Linux, one clock for every process on the machine, so the benchmark compares it with its own.
Without the variable nothing is installed (no cost).
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path
from typing import Any, TextIO

import viser
from viser import _messages as messages

__all__ = ["TRACE_ENV", "ReleaseTrace", "install_from_env", "read_answers", "read_trace"]

#: The environment variable naming the trace file.
TRACE_ENV = "AUV_STUDIO_RELEASE_TRACE"


class ReleaseTrace:
    """Appends one line per release the event loop reads to ``path`` (see module doc)."""

    def __init__(self, server: viser.ViserServer, path: Path) -> None:
        self.path = path
        self._file: TextIO = path.open("a", encoding="utf-8")
        self._lock = threading.Lock()
        self.count = 0
        # viser has no public hook for incoming messages; the release's handlers (the scene API's) come
        # after this one, so the time is taken before any of the studio's work on it.
        handlers: dict[Any, list] = server._websock_server._incoming_handlers
        handlers.setdefault(messages.TransformControlsDragEndMessage, []).insert(0, self._arrived)

    def _arrived(self, client_id: int, message: messages.TransformControlsDragEndMessage) -> None:
        at_s = time.perf_counter()
        owner = message.owner or "-"
        line = f"{at_s:.6f} {int(client_id)} {owner.replace(' ', '_')} {message.name}\n"
        with self._lock:
            self._file.write(line)
            self._file.flush()
            self.count += 1

    def answered(self, client_id: int, changed: bool) -> None:
        """The studio has answered a release of tab ``client_id`` (``changed``: the design changed)."""
        line = f"answered {time.perf_counter():.6f} {int(client_id)} {int(bool(changed))}\n"
        with self._lock:
            self._file.write(line)
            self._file.flush()

    def close(self) -> None:
        with self._lock:
            self._file.close()


def install_from_env(server: viser.ViserServer) -> ReleaseTrace | None:
    """Install the trace when ``AUV_STUDIO_RELEASE_TRACE`` names a file; otherwise do nothing."""
    where = os.environ.get(TRACE_ENV)
    return ReleaseTrace(server, Path(where)) if where else None


def read_trace(path: Path) -> list[tuple[float, int, str, str]]:
    """The trace's lines as (perf_counter s, client id, owner, gizmo name), in the order written; a line
    cut short by a running writer is skipped."""
    rows: list[tuple[float, int, str, str]] = []
    for line in _lines(path):
        if line.startswith("answered "):
            continue
        parts = line.split(" ", 3)
        if len(parts) != 4:
            continue
        try:
            rows.append((float(parts[0]), int(parts[1]), "" if parts[2] == "-" else parts[2], parts[3]))
        except ValueError:
            continue
    return rows


def read_answers(path: Path) -> list[tuple[float, int, bool]]:
    """The trace's answers as (perf_counter s, client id, changed), in the order written."""
    rows: list[tuple[float, int, bool]] = []
    for line in _lines(path):
        parts = line.split(" ")
        if len(parts) != 4 or parts[0] != "answered":
            continue
        try:
            rows.append((float(parts[1]), int(parts[2]), parts[3] == "1"))
        except ValueError:
            continue
    return rows


def _lines(path: Path) -> list[str]:
    """The trace's complete lines (the last one, not yet ended by a newline, left out)."""
    if not path.exists():
        return []
    return path.read_text(encoding="utf-8").split("\n")[:-1]

"""Check every message a browser tab sends before viser acts on it; refuse what no honest page sends.

viser 1.1.1 trusts its clients. A ``GuiUpdateMessage`` may set *any* attribute of a GUI handle's state, so
one crafted message could replace the Undo button's callbacks (``update_cb``) and disable Undo for every
tab; a gizmo update with a 1-element position stopped all scene updates; a NaN speed killed the live
simulation for good; a dropdown value outside its options, a 10,000-character name or an upload larger
than memory reached the studio's handlers. The page itself only ever sends ``{"value": ...}`` of the
right type, finite poses, and uploads of the size it announced, so that is all this guard lets through:

- ``GuiUpdateMessage``: only the ``value`` key, of the handle's own type (bool, finite number within the
  input's min/max, text up to ``MAX_TEXT_CHARS`` without NUL and within a dropdown's options, a tuple of
  the same length and element type);
- scene interaction messages (gizmo updates, node drags, clicks, the camera): finite numbers of the
  right length;
- uploads: a name up to ``MAX_UPLOAD_NAME_CHARS`` without NUL, a declared size up to the upload button's
  limit (``max_upload_bytes``), and parts that never exceed it. viser holds the parts of an unfinished
  upload in memory, so the bytes announced by unfinished uploads are also capped per tab
  (``MAX_PENDING_UPLOAD_BYTES_PER_TAB``) and over all tabs (``MAX_PENDING_UPLOAD_BYTES``); an upload that
  sends nothing for ``UPLOAD_IDLE_S`` is dropped and its parts freed, as are a departed tab's.

Every message is checked, a tab's first included: the guard wraps each connection as the websocket
opens, before viser reads the camera message that makes it a tab.

A refused message is dropped before any handler runs (the tab is told why, once per kind), so the
design, the other tabs and the studio's threads are untouched.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import functools
import logging
import math
import time
import types
import typing
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import viser
from viser import _messages as messages

__all__ = [
    "DEFAULT_MAX_UPLOAD_BYTES",
    "MAX_PENDING_UPLOAD_BYTES",
    "MAX_PENDING_UPLOAD_BYTES_PER_TAB",
    "MAX_TEXT_CHARS",
    "MAX_UPLOAD_NAME_CHARS",
    "UPLOAD_IDLE_S",
    "MessageGuard",
]

log = logging.getLogger(__name__)

#: Longest text a text input may carry (a thruster name, a description line).
MAX_TEXT_CHARS = 200
#: Longest upload file name.
MAX_UPLOAD_NAME_CHARS = 120
#: Upload size allowed when the button sets no limit of its own (bytes).
DEFAULT_MAX_UPLOAD_BYTES = 1 << 20
#: Bytes that one tab's unfinished uploads may announce together: one hull mesh (64 MiB) and a design.
MAX_PENDING_UPLOAD_BYTES_PER_TAB = 80 * 2**20
#: Bytes that all tabs' unfinished uploads may announce together.
MAX_PENDING_UPLOAD_BYTES = 192 * 2**20
#: An unfinished upload that sends nothing for this long is dropped (s).
UPLOAD_IDLE_S = 30.0
#: How often stalled uploads are looked for (s).
_SWEEP_EVERY_S = 2.0

_REJECTED = "_studio_rejected"


def _finite_numbers(values: Any, n: int) -> bool:
    if not isinstance(values, (list, tuple)) or len(values) != n:
        return False
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values)


class MessageGuard:
    """Install the checks on a viser server (see module doc) and report refusals to the sending tab.

    Parameters
    ----------
    server : viser.ViserServer
        The server whose incoming messages are checked (all tabs, server- and client-level handlers).
    upload_limits : mapping of upload-button uuid to bytes, optional
        Filled by :meth:`limit_upload`; buttons not named get ``DEFAULT_MAX_UPLOAD_BYTES``.
    """

    def __init__(self, server: viser.ViserServer) -> None:
        self.server = server
        #: The latest refusals, newest last (bounded: a hostile tab cannot grow it).
        self.refused: deque[str] = deque(maxlen=100)
        self._told: set[tuple[int, str]] = set()
        self._upload_limits: dict[str, int] = {}
        #: Unfinished uploads this guard admitted, by transfer uuid.
        self._transfers: dict[str, _Transfer] = {}
        self.upload_idle_s = UPLOAD_IDLE_S
        infra = server._websock_server  # viser gives no public hook for incoming messages
        self._wrap(infra)
        # Each connection as it opens, before its first message is read (viser reads the tab's first
        # camera message before its own connect callbacks run).
        infra.on_client_connect(self._wrap)

        @server.on_client_connect
        def _(client: viser.ClientHandle) -> None:
            self._wrap(client._websock_connection)  # a connection opened before the guard was installed

        @server.on_client_disconnect
        def _(client: viser.ClientHandle) -> None:
            for uuid in [u for u, t in self._transfers.items() if t.client_id == client.client_id]:
                self._transfers.pop(uuid, None)  # viser drops the departed tab's parts itself
            _release_memory()

        server._event_loop.call_soon_threadsafe(self._sweep_later)

    @property
    def pending_upload_bytes(self) -> int:
        """The bytes announced by the unfinished uploads of every tab."""
        return sum(t.declared for t in list(self._transfers.values()))

    def limit_upload(self, button: viser.GuiUploadButtonHandle, max_bytes: int) -> None:
        """Refuse uploads through ``button`` larger than ``max_bytes``."""
        self._upload_limits[button._impl.uuid] = int(max_bytes)

    # -------------------------------------------------------------------------------------------

    def _wrap(self, interface: Any) -> None:
        original: Callable = interface._handle_incoming_message
        if getattr(original, "_studio_guarded", False):
            return

        async def guarded(client_id: int, message: messages.Message) -> None:
            # The server-level and the tab-level dispatch see the same message object: decide once.
            verdict = getattr(message, _REJECTED, None)
            if verdict is None:
                reason = self._refusal(client_id, message)
                setattr(message, _REJECTED, reason or "")
                if reason:
                    self._report(client_id, type(message).__name__, reason)
                verdict = reason or ""
            if verdict:
                return
            await original(client_id, message)

        guarded._studio_guarded = True  # type: ignore[attr-defined]
        interface._handle_incoming_message = guarded

    def _report(self, client_id: int, kind: str, reason: str) -> None:
        text = f"{kind}: {reason}"
        self.refused.append(text)
        log.warning("refused a message from tab %s: %s", client_id, text)
        client = self.server.get_clients().get(client_id)
        if client is not None and (client_id, kind) not in self._told:
            self._told.add((client_id, kind))  # once per kind and tab: a flood of bad messages is one note
            with contextlib.suppress(Exception):  # the tab may be gone; the refusal stands either way
                client.add_notification("Input refused", reason, color="red", auto_close_seconds=8.0)

    def _refusal(self, client_id: int, message: messages.Message) -> str | None:
        """Return why ``message`` must be dropped, or None."""
        if isinstance(message, messages.GuiUpdateMessage):
            return self._gui_update_refusal(client_id, message)
        if isinstance(message, messages.FileTransferStartUpload | messages.FileTransferPart):
            return self._upload_refusal(client_id, message)
        return _shape_refusal(message)

    def _upload_refusal(self, client_id: int, message: messages.Message) -> str | None:
        if isinstance(message, messages.FileTransferStartUpload):
            return self._upload_start_refusal(client_id, message)
        if isinstance(message, messages.FileTransferPart):
            transfer = self._transfers.get(message.transfer_uuid)
            if transfer is None:
                return None  # not an upload this guard admitted: viser ignores unknown transfers
            transfer.received += len(message.content)
            transfer.last_s = time.monotonic()
            if transfer.received > transfer.declared:
                self._drop(message.transfer_uuid)
                return "the upload sent more bytes than it announced"
            if transfer.received == transfer.declared:
                self._transfers.pop(message.transfer_uuid, None)  # complete: forget it
            return None
        return None

    # -------------------------------------------------------------------- unfinished uploads

    def _drop(self, transfer_uuid: str) -> _Transfer | None:
        """Forget an unfinished upload and free the parts viser holds of it (on viser's event loop)."""
        transfer = self._transfers.pop(transfer_uuid, None)
        states = [self.server.gui._current_file_upload_states]
        states += [c.gui._current_file_upload_states for c in self.server.get_clients().values()]
        for held in states:
            held.pop(transfer_uuid, None)
        _release_memory()
        return transfer

    def _sweep_later(self) -> None:
        with contextlib.suppress(RuntimeError):  # the loop is closing
            self.server._event_loop.call_later(_SWEEP_EVERY_S, self._sweep)

    def _sweep(self) -> None:
        """Drop the uploads that sent nothing for ``upload_idle_s`` and tell their tabs."""
        now = time.monotonic()
        for uuid, transfer in list(self._transfers.items()):
            if now - transfer.last_s > self.upload_idle_s:
                # Told before its bytes are freed: whoever sees the room come back (a tab, a test) finds
                # the refusal that made it already in ``refused``.
                self._report(
                    transfer.client_id,
                    "FileTransferPart",
                    f"the upload of {transfer.name} stalled for {self.upload_idle_s:.0f} s and was dropped",
                )
                self._drop(uuid)
        self._sweep_later()

    def _gui_update_refusal(self, client_id: int, message: messages.GuiUpdateMessage) -> str | None:
        updates = message.updates
        if not isinstance(updates, dict) or set(updates) != {"value"}:
            return "a page may only change an input's value"
        handle = self._gui_handle(client_id, message.uuid)
        if handle is None:
            return None  # unknown input: viser drops it
        state = handle._impl
        if state.is_button:
            options = getattr(state.props, "options", None)
            if options is not None:  # a button group: the value is the option pressed
                return None if updates["value"] in options else "that button is not in the group"
            return None if updates["value"] is True else "a button press carries no value"
        return _value_refusal(state.value, updates["value"], state.props)

    def _gui_handle(self, client_id: int, uuid: str) -> Any:
        handle = self.server.gui._gui_input_handle_from_uuid.get(uuid)
        if handle is None:
            client = self.server.get_clients().get(client_id)
            if client is not None:
                handle = client.gui._gui_input_handle_from_uuid.get(uuid)
        return handle

    def _upload_start_refusal(self, client_id: int, message: messages.FileTransferStartUpload) -> str | None:
        name = message.filename
        if not isinstance(name, str) or not name or "\x00" in name or len(name) > MAX_UPLOAD_NAME_CHARS:
            return f"an uploaded file needs a name of 1 to {MAX_UPLOAD_NAME_CHARS} characters without NUL"
        limit = self._upload_limits.get(message.source_component_uuid, DEFAULT_MAX_UPLOAD_BYTES)
        if not isinstance(message.size_bytes, int) or message.size_bytes < 0:
            return "an upload must announce its size"
        if message.size_bytes > limit:
            return (
                f"{name} is {message.size_bytes / 2**20:.1f} MiB, more than the {limit / 2**20:.0f} MiB "
                "this upload takes; nothing was changed"
            )
        pending = list(self._transfers.values())
        tab_bytes = sum(t.declared for t in pending if t.client_id == client_id)
        if tab_bytes + message.size_bytes > MAX_PENDING_UPLOAD_BYTES_PER_TAB:
            return (
                f"this tab's unfinished uploads already hold {tab_bytes / 2**20:.1f} MiB; {name} "
                f"({message.size_bytes / 2**20:.1f} MiB) would pass the "
                f"{MAX_PENDING_UPLOAD_BYTES_PER_TAB / 2**20:.0f} MiB a tab may upload at once; wait for "
                "them to finish"
            )
        all_bytes = sum(t.declared for t in pending)
        if all_bytes + message.size_bytes > MAX_PENDING_UPLOAD_BYTES:
            return (
                f"the studio is receiving {all_bytes / 2**20:.1f} MiB of uploads already; {name} "
                f"({message.size_bytes / 2**20:.1f} MiB) would pass the {MAX_PENDING_UPLOAD_BYTES / 2**20:.0f} "
                "MiB it takes at once; try again in a moment"
            )
        self._transfers[message.transfer_uuid] = _Transfer(
            client_id, name, message.size_bytes, 0, time.monotonic()
        )
        return None


@dataclass
class _Transfer:
    """An unfinished upload: whose, what, how many bytes announced and received, when last heard of."""

    client_id: int
    name: str
    declared: int
    received: int
    last_s: float


def _release_memory() -> None:
    """Give freed upload buffers back to the system (glibc keeps large freed blocks for reuse otherwise)."""
    libc = _libc()
    if libc is not None:
        libc.malloc_trim(0)


@functools.cache
def _libc() -> Any:
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        libc.malloc_trim.argtypes = [ctypes.c_size_t]
        return libc
    except (OSError, AttributeError):
        return None


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _fits(value: Any, hint: Any) -> bool:
    """Whether ``value`` (as decoded from the wire) fits the message field annotation ``hint``."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is float or hint is int:
        return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if origin in (typing.Union, types.UnionType):
        return any(_fits(value, a) for a in args)
    if hint is type(None):
        return value is None
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            return False
        if len(args) == 2 and args[1] is Ellipsis:
            return all(_fits(v, args[0]) for v in value)
        return len(value) == len(args) and all(_fits(v, a) for v, a in zip(value, args))
    return True  # str, bytes, literals, nested messages: viser's own decoding copes


def _shape_refusal(message: messages.Message) -> str | None:
    """Refuse a message whose numbers are not finite or whose fixed-length tuples have the wrong length."""
    for name, hint in _hints(type(message)).items():
        if hasattr(message, name) and not _fits(getattr(message, name), hint):
            return f"field {name} of {type(message).__name__} is not {len(typing.get_args(hint)) or 'a'} finite numbers"
    return None


def _value_refusal(current: Any, new: Any, props: Any) -> str | None:
    """Return why ``new`` cannot replace ``current`` for an input with these props, or None."""
    if isinstance(current, bool):
        return None if isinstance(new, bool) else "a checkbox takes true or false"
    if isinstance(current, (int, float)):
        if isinstance(new, bool) or not isinstance(new, (int, float)) or not math.isfinite(new):
            return "a number input takes a finite number"
        lo, hi = getattr(props, "min", None), getattr(props, "max", None)
        if (lo is not None and new < lo) or (hi is not None and new > hi):
            return f"{new:g} is outside this input's range [{lo}, {hi}]"
        return None
    if isinstance(current, str):
        if not isinstance(new, str) or "\x00" in new or len(new) > MAX_TEXT_CHARS:
            return f"a text input takes up to {MAX_TEXT_CHARS} characters without NUL"
        options = getattr(props, "options", None)
        if options is not None and new not in options:
            return "that choice is not in the list"
        return None
    if isinstance(current, tuple):
        if not isinstance(new, (list, tuple)) or len(new) != len(current):
            return f"this input takes {len(current)} values"
        if current and isinstance(current[0], (int, float)) and not isinstance(current[0], bool):
            if not _finite_numbers(new, len(current)):
                return "this input takes finite numbers"
            lo, hi = getattr(props, "min", None), getattr(props, "max", None)
            for k, v in enumerate(new):
                lo_k = lo[k] if isinstance(lo, (list, tuple)) else lo
                hi_k = hi[k] if isinstance(hi, (list, tuple)) else hi
                if (lo_k is not None and v < lo_k) or (hi_k is not None and v > hi_k):
                    return f"{v:g} is outside this input's range"
        return None
    return None

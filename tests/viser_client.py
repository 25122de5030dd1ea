"""A raw websocket client that speaks viser's wire protocol, as a browser tab (or a hostile program) would.

Used to send what a real page sends — gizmo drags, GUI updates, crafted values — faster and in more
combinations than a browser can, and to check what the server refuses. It drains the server's messages
on a thread so the server never blocks on a slow reader.
"""

from __future__ import annotations

import struct
import threading
import time
from collections.abc import Callable

import msgspec.msgpack
import viser
import zstandard
from viser import _messages as messages
from websockets.sync.client import ClientConnection, connect
from websockets.typing import Origin, Subprotocol

__all__ = ["ViserClient", "subprotocol", "wait_for"]


def subprotocol() -> str:
    """The subprotocol a viser page of the installed version asks for."""
    return f"viser-v{viser.__version__}"


def wait_for(predicate, timeout_s: float = 20.0, every_s: float = 0.02) -> bool:
    """Poll ``predicate()`` until it holds (True) or ``timeout_s`` passes (False)."""
    end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > end:
            return False
        time.sleep(every_s)
    return True


class ViserClient:
    """One websocket connection to a viser server at ``url`` (ws://host:port)."""

    def __init__(
        self,
        url: str,
        *,
        origin: str | None = None,
        open_timeout_s: float = 10.0,
        decode: bool = False,
        camera: bool = True,
    ) -> None:
        self.connection: ClientConnection = connect(
            url,
            origin=Origin(origin) if origin is not None else None,
            subprotocols=[Subprotocol(subprotocol())],
            open_timeout=open_timeout_s,
            max_size=None,
        )
        self.received = 0
        self.received_bytes = 0
        #: With ``decode``: the latest message of each (type, name or uuid) the server sent, and a hook
        #: called with every decoded message (type dict) as it arrives.
        self.latest: dict[tuple[str, str], dict] = {}
        self.on_message: Callable[[dict], None] | None = None
        #: With ``decode``, while ``on_message`` runs: when this client's reader got the window carrying the
        #: message (``time.perf_counter()``, s) and the server's stamp on it (viser's ``timestampSec``: its
        #: ``perf_counter()`` as it handed the window to the websocket; one clock for the machine on Linux).
        self.window_got_s = 0.0
        self.window_server_s: float | None = None
        self._decode = decode
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._drain = threading.Thread(target=self._run, daemon=True)
        self._drain.start()
        # viser counts a tab as connected (and dispatches its events) once it has reported its camera;
        # ``camera=False`` leaves the first message to the test.
        if camera:
            self.send_camera()

    def send_camera(self) -> None:
        """Report a camera, as a page does once it has drawn: viser then counts the tab as connected."""
        self.send(
            messages.ViewerCameraMessage(
                wxyz=(1.0, 0.0, 0.0, 0.0),
                position=(1.0, 1.0, -1.0),
                fov=1.0,
                near=0.01,
                far=100.0,
                image_height=600,
                image_width=960,
                look_at=(0.0, 0.0, 0.0),
                up_direction=(0.0, 0.0, -1.0),
            )
        )

    def _run(self) -> None:
        try:
            for frame in self.connection:
                self.window_got_s = time.perf_counter()
                self.received += 1
                self.received_bytes += len(frame)
                if self._decode and isinstance(frame, bytes):
                    self._take(frame)
        except Exception:  # noqa: BLE001 - the connection ended; the test reads .closed
            pass
        self._closed.set()

    def _take(self, frame: bytes) -> None:
        """Decode one window of viser's wire format: [u64 size][u64 zsize][zstd msgpack][binary buffers]."""
        size, zsize = struct.unpack_from("<QQ", frame, 0)
        inner = msgspec.msgpack.decode(
            zstandard.ZstdDecompressor().decompress(frame[16 : 16 + zsize], max_output_size=size)
        )
        stamp = inner.get("timestampSec")
        self.window_server_s = float(stamp) if isinstance(stamp, (int, float)) else None
        for message in inner.get("messages", ()):
            key = (message.get("type", ""), str(message.get("name", message.get("uuid", ""))))
            with self._lock:
                if key[0] == "RemoveSceneNodeMessage":  # a removed node is no longer there to act on
                    for stale in [k for k in self.latest if k[1] == key[1]]:
                        del self.latest[stale]
                self.latest[key] = message
            if self.on_message is not None:
                self.on_message(message)

    def find(self, type_name: str, predicate=lambda m: True) -> list[dict]:
        """Return the latest decoded messages of ``type_name`` that satisfy ``predicate``."""
        with self._lock:
            return [m for (t, _), m in self.latest.items() if t == type_name and predicate(m)]

    @property
    def closed(self) -> bool:
        """Whether the server has ended the connection."""
        return self._closed.is_set()

    def send(self, message: messages.Message) -> None:
        """Send one viser message as the page would (msgpack of its serialisable dict)."""
        self.send_raw(message.as_serializable_dict())

    def send_raw(self, mapping: dict) -> None:
        """Send an arbitrary mapping, for messages no honest page would send."""
        self.connection.send(msgspec.msgpack.encode(mapping))

    def gui_uuid(self, type_name: str, label: str) -> str | None:
        """The uuid of the GUI element of ``type_name`` (``GuiDropdownMessage``) labelled ``label``."""
        for m in self.find(type_name):
            if (m.get("props") or {}).get("label") == label:
                return m["uuid"]
        return None

    def select_thruster(self, name: str, timeout_s: float = 30.0) -> str:
        """Pick thruster ``name`` in the studio's dropdown, as a designer would; return the owner id of
        the gizmo the studio then puts on it (this tab's own scene).

        Raises ``TimeoutError`` (saying what did not come) when the dropdown or the gizmo is not there
        within ``timeout_s``.
        """
        if not wait_for(lambda: self.gui_uuid("GuiDropdownMessage", "thruster") is not None, timeout_s):
            raise TimeoutError(f"no thruster dropdown within {timeout_s:g} s")
        uuid = self.gui_uuid("GuiDropdownMessage", "thruster")
        assert uuid is not None
        self.send(messages.GuiUpdateMessage(uuid=uuid, updates={"value": name}))
        gizmo = f"/vehicle/drag/{name}"
        if not wait_for(lambda: self.latest.get(("TransformControlsMessage", gizmo)) is not None, timeout_s):
            shown = sorted(m["name"] for m in self.find("TransformControlsMessage"))
            raise TimeoutError(
                f"picked {name!r} but no gizmo {gizmo!r} came within {timeout_s:g} s (gizmos shown: {shown})"
            )
        return str(self.latest[("TransformControlsMessage", gizmo)].get("owner", ""))

    def drag(self, gizmo: str, positions, *, owner: str = "") -> None:
        """Drag the gizmo named ``gizmo`` (in the scope ``owner``) through ``positions``; release at the end."""
        self.send(messages.TransformControlsDragStartMessage(name=gizmo, owner=owner))
        for p in positions:
            self.send(
                messages.TransformControlsUpdateMessage(
                    name=gizmo,
                    wxyz=(1.0, 0.0, 0.0, 0.0),
                    position=(float(p[0]), float(p[1]), float(p[2])),
                    owner=owner,
                )
            )
        self.send(messages.TransformControlsDragEndMessage(name=gizmo, owner=owner))

    def close(self) -> None:
        """Close the connection."""
        self.connection.close()
        self._drain.join(timeout=5.0)

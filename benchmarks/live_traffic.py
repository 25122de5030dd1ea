"""What the live run (Play) sends one browser tab each second: messages and bytes by what they carry.

Usage: python benchmarks/live_traffic.py [--seconds 20] [--tabs 1]

Starts ``auv-studio serve`` on a copy of the default vehicle, connects ``--tabs`` raw websocket tabs,
presses Play in the first, waits until the run moves, then counts for ``--seconds`` what the first tab
receives, grouped by what a message updates (the history plots, the vehicle's pose, the Simulate
status, the trail, the thrust arrows, …). A message's bytes are its msgpack (as decoded and encoded
again, uncompressed) plus the binary arrays it carries; the windows' own bytes on the wire (zstd
compressed msgpack + arrays) are printed as the total. The machine's load is printed with the figures.
"""

from __future__ import annotations

import argparse
import shutil
import struct
import sys
import tempfile
import threading
import time
from collections import defaultdict
from pathlib import Path

import msgspec.msgpack
import zstandard

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from viser import _messages as messages

from benchmarks._common import load_average
from studio.io.presets import preset_path
from tests.served import ServedStudio
from tests.viser_client import ViserClient, wait_for


def _binary_bytes(value, lengths: list[int]) -> int:
    """The bytes of the binary arrays ``value`` (a decoded message) refers to."""
    if isinstance(value, dict):
        if "__binary_index" in value:
            return lengths[int(value["__binary_index"])]
        return sum(_binary_bytes(v, lengths) for v in value.values())
    if isinstance(value, (list, tuple)):
        return sum(_binary_bytes(v, lengths) for v in value)
    return 0


class CountingClient(ViserClient):
    """A decoding tab that also counts, while ``counting`` is set, each message's bytes by ``kind``."""

    def __init__(self, url: str) -> None:
        self.counting = threading.Event()
        self.labels: dict[str, str] = {}
        self.count: dict[str, int] = defaultdict(int)
        self.bytes: dict[str, int] = defaultdict(int)
        self.wire_bytes = 0
        self.windows = 0
        super().__init__(url, decode=True)

    def kind(self, m: dict) -> str:
        """What message ``m`` updates, in words."""
        t = m.get("type", "")
        if t == "GuiUpdateMessage":
            updates = m.get("updates") or {}
            label = self.labels.get(str(m.get("uuid")), "?")
            return f"GUI update of {label!r} ({', '.join(sorted(updates))})"
        name = m.get("name")
        return f"{t} {name}" if name is not None else t

    def _take(self, frame: bytes) -> None:
        size, zsize = struct.unpack_from("<QQ", frame, 0)
        inner = msgspec.msgpack.decode(
            zstandard.ZstdDecompressor().decompress(frame[16 : 16 + zsize], max_output_size=size)
        )
        lengths = list(inner.get("binaryBufferLengths", ()))
        for m in inner.get("messages", ()):
            props = m.get("props") or {}
            if "uuid" in m and isinstance(props, dict):
                label = props.get("label") or props.get("title")
                if isinstance(label, str):
                    self.labels[str(m["uuid"])] = label
            if self.counting.is_set():
                k = self.kind(m)
                self.count[k] += 1
                self.bytes[k] += len(msgspec.msgpack.encode(m)) + _binary_bytes(m, lengths)
        if self.counting.is_set():
            self.wire_bytes += len(frame)
            self.windows += 1
        super()._take(frame)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--tabs", type=int, default=1)
    args = parser.parse_args()
    print(f"start: {load_average()}", flush=True)
    root = Path(tempfile.mkdtemp(prefix="auv-traffic-"))
    design_file = root / "design.yaml"
    shutil.copy(preset_path("paper-oval-hover"), design_file)
    served = ServedStudio(design_file, root / "home", timeout_s=600.0)
    try:
        tab = CountingClient(served.ws_url)
        others = [ViserClient(served.ws_url) for _ in range(args.tabs - 1)]
        wait_for(lambda: tab.gui_uuid("GuiButtonGroupMessage", "run") is not None, timeout_s=300)
        run = tab.gui_uuid("GuiButtonGroupMessage", "run")
        assert run is not None
        tab.send(messages.GuiUpdateMessage(uuid=run, updates={"value": "Play"}))
        moving = wait_for(
            lambda: any(
                str((m.get("updates") or {}).get("_markdown", "")).startswith("t ")
                for m in tab.find("GuiUpdateMessage")
            ),
            timeout_s=600,
        )
        if not moving:
            print("the live run did not move within 600 s")
            return
        time.sleep(2.0)  # past the first frames
        tab.counting.set()
        t0 = time.perf_counter()
        time.sleep(args.seconds)
        tab.counting.clear()
        elapsed = time.perf_counter() - t0
        print(
            f"one tab of {args.tabs} over {elapsed:.0f} s of Play: {tab.windows / elapsed:.1f} windows/s, "
            f"{tab.wire_bytes / elapsed / 1e3:.1f} kB/s on the wire (compressed msgpack + arrays)"
        )
        total = sum(tab.bytes.values())
        print(f"  by what they update (uncompressed: {total / elapsed / 1e3:.1f} kB/s):")
        for k in sorted(tab.bytes, key=lambda k: -tab.bytes[k])[:20]:
            print(
                f"  {tab.count[k] / elapsed:6.1f} msg/s {tab.bytes[k] / elapsed / 1e3:8.1f} kB/s "
                f"({tab.bytes[k] / max(1, tab.count[k]) / 1e3:.1f} kB each)  {k[:110]}"
            )
        tab.close()
        for other in others:
            other.close()
    finally:
        served.stop()
        shutil.rmtree(root, ignore_errors=True)
        print(f"end: {load_average()}")


if __name__ == "__main__":
    main()

"""Stress the studio: N websocket tabs dragging thrusters and pressing Undo/Redo for a fixed time.

Usage: python benchmarks/stress.py [--clients 10] [--seconds 30] [--pace-hz 20]

Starts ``auv-studio serve`` in its own process on a copy of the default vehicle (its own home folder),
connects N raw websocket tabs that speak viser's protocol, and has each drag a random thruster along a
short path (gizmo updates at ``--pace-hz``, 0 = back to back), release it, and now and then press Undo
or Redo. Then it waits for quiet and prints:

- crashes: whether the server process is still alive and a fresh tab still gets the scene (must be 0);
- consistency: whether every tab's gizmo (on its own selected thruster) sits where the saved design has it;
- edit latency: release sent → the tab receives the committed gizmo position (p50, p99, max);
- server memory (RSS) before and after.
"""

from __future__ import annotations

import argparse
import random
import shutil
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from viser import _messages as messages

from studio.io.design_yaml import load_design
from studio.io.presets import preset_path
from tests.served import ServedStudio
from tests.viser_client import ViserClient, wait_for


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def button_uuid(tab: ViserClient, label: str) -> str | None:
    for m in tab.find("GuiButtonMessage"):
        if (m.get("props") or {}).get("label") == label:
            return m["uuid"]
    return None


def tab_loop(
    tab: ViserClient,
    names: list[str],
    start: dict,
    stop: threading.Event,
    pace_s: float,
    latencies: list[float],
    seed: int,
) -> None:
    rng = random.Random(seed)
    undo, redo = button_uuid(tab, "Undo"), button_uuid(tab, "Redo")
    while not stop.is_set():
        if undo and rng.random() < 0.15:
            uuid = undo if rng.random() < 0.6 else redo
            tab.send(messages.GuiUpdateMessage(uuid=uuid, updates={"value": True}))
            time.sleep(pace_s or 0.01)
            continue
        name = rng.choice(names)
        owner = tab.select_thruster(name)  # the gizmo is on the tab's selected thruster only
        gizmo = f"/vehicle/drag/{name}"
        p0 = np.array(start[name])
        end = p0 + np.array([rng.uniform(-0.04, 0.04), rng.uniform(-0.04, 0.04), rng.uniform(-0.03, 0.03)])
        tab.send(messages.TransformControlsDragStartMessage(name=gizmo, owner=owner))
        for k in range(12):
            p = p0 + (end - p0) * (k + 1) / 12
            tab.send(
                messages.TransformControlsUpdateMessage(
                    name=gizmo, wxyz=(1.0, 0, 0, 0), position=tuple(p), owner=owner
                )
            )
            if pace_s:
                time.sleep(pace_s)
        seen = threading.Event()
        before = (tab.latest.get(("SetPositionMessage", gizmo)) or {}).get("position")

        def hook(m, gizmo=gizmo, before=before, seen=seen):
            if (
                m.get("type") == "SetPositionMessage"
                and m.get("name") == gizmo
                and m.get("position") != before
            ):
                seen.set()

        tab.on_message = hook
        t0 = time.perf_counter()
        tab.send(messages.TransformControlsDragEndMessage(name=gizmo, owner=owner))
        if seen.wait(5.0):
            latencies.append(time.perf_counter() - t0)
        tab.on_message = None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clients", type=int, default=10)
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument(
        "--pace-hz", type=float, default=20.0, help="gizmo updates per second (0 = back to back)"
    )
    args = parser.parse_args()

    root = Path(tempfile.mkdtemp(prefix="auv-stress-"))
    design_file = root / "design.yaml"
    shutil.copy(preset_path("paper-oval-hover"), design_file)
    served = ServedStudio(design_file, root / "home")
    try:
        base = load_design(design_file)
        names = list(base.thruster_names)
        start = {t.name: t.position_m for t in base.thrusters}
        tabs = [ViserClient(served.ws_url, decode=True) for _ in range(args.clients)]
        for tab in tabs:
            wait_for(lambda tab=tab: button_uuid(tab, "Undo") is not None, timeout_s=60)
        rss0 = rss_mb(served.process.pid)
        stop = threading.Event()
        latencies: list[float] = []
        pace = 1.0 / args.pace_hz if args.pace_hz > 0 else 0.0
        workers = [
            threading.Thread(target=tab_loop, args=(tab, names, start, stop, pace, latencies, i), daemon=True)
            for i, tab in enumerate(tabs)
        ]
        t0 = time.perf_counter()
        for w in workers:
            w.start()
        time.sleep(args.seconds)
        stop.set()
        for w in workers:
            w.join(timeout=30)
        elapsed = time.perf_counter() - t0

        def consistent() -> bool:
            try:
                saved = {t.name: np.array(t.position_m) for t in load_design(design_file).thrusters}
            except Exception:  # noqa: BLE001 - being replaced
                return False
            for tab in tabs:  # each tab's gizmo sits on its selected thruster, where the saved design has it
                gizmos = [
                    m for m in tab.find("TransformControlsMessage") if m["name"].startswith("/vehicle/drag/")
                ]
                for g in gizmos:
                    name = g["name"].rsplit("/", 1)[-1]
                    m = tab.latest.get(("SetPositionMessage", g["name"]))
                    where = (m or {}).get("position") or (g.get("props") or {}).get("position")
                    if name in saved and (where is None or not np.allclose(where, saved[name], atol=1e-5)):
                        return False
            return True

        ok = wait_for(consistent, timeout_s=30)
        alive = served.alive()
        fresh = ViserClient(served.ws_url) if alive else None
        answered = fresh is not None and wait_for(lambda: fresh.received_bytes > 20_000, timeout_s=30)
        rss1 = rss_mb(served.process.pid) if alive else float("nan")
        lat = sorted(1e3 * x for x in latencies)
        print(
            f"{args.clients} tabs × {elapsed:.0f} s at {args.pace_hz:g} Hz gizmo updates: {len(lat)} drags committed"
        )
        print(
            f"crashes: {0 if alive and answered else 1}  (server alive: {alive}, a fresh tab got the scene: {answered})"
        )
        print(
            f"consistency: {'every tab ends on the saved design' if ok else 'TABS DISAGREE WITH THE SAVED DESIGN'}"
        )
        if lat:
            p99 = lat[min(len(lat) - 1, int(0.99 * len(lat)))]
            print(
                f"edit latency (release → committed pose at the tab): p50 {statistics.median(lat):.0f} ms, "
                f"p99 {p99:.0f} ms, max {lat[-1]:.0f} ms"
            )
        print(f"server memory: {rss0:.0f} MB → {rss1:.0f} MB")
        print(f"refusals and errors in the server log: {served.log().count('Traceback')} tracebacks")
        for tab in tabs:
            tab.close()
        if fresh is not None:
            fresh.close()
    finally:
        served.stop()
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()

"""Stress the studio: N websocket tabs dragging thrusters and pressing Undo/Redo for a fixed time.

Usage: python benchmarks/stress.py [--clients 10] [--seconds 30] [--pace-hz 20] [--cold] [--play]
       python benchmarks/stress.py --cold --play --seconds 600   (the 10-minute soak on a cold cache)

Starts ``auv-studio serve`` in its own process on a copy of the default vehicle (its own home folder),
connects N raw websocket tabs that speak viser's protocol, and has each drag a random thruster along a
short path (gizmo updates at ``--pace-hz``, 0 = back to back), release it, and now and then press Undo
or Redo. Then it waits for quiet and prints:

- crashes: whether the server process is still alive and a fresh tab still gets the scene (must be 0);
- consistency: whether every tab's gizmo (on its own selected thruster) sits where the saved design has it;
- edit latency: release sent → the tab receives the committed gizmo position (p50, p99, max);
- stalls: releases answered later than ``STALL_S`` (2 s) or not at all (within 5 s);
- server memory (RSS) before and after, and sampled every ``RSS_EVERY_S`` during the run.

``--cold`` gives the server a fresh, empty numba cache (``NUMBA_CACHE_DIR``), as on a fresh install: the
simulator then compiles while the tabs work; ``--play`` presses Play as the tabs start.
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

#: An edit answered later than this is a stall (s).
STALL_S = 2.0
#: How often the server's memory is sampled during the run (s).
RSS_EVERY_S = 10.0


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def tab_loop(
    tab: ViserClient,
    names: list[str],
    start: dict,
    stop: threading.Event,
    pace_s: float,
    latencies: list[float],
    seed: int,
    unanswered: list[float],
) -> None:
    rng = random.Random(seed)
    edit = tab.gui_uuid("GuiButtonGroupMessage", "edit")  # Undo / Redo / Fit view / Deselect
    while not stop.is_set():
        if edit is not None and rng.random() < 0.15:
            press = "Undo" if rng.random() < 0.6 else "Redo"
            tab.send(messages.GuiUpdateMessage(uuid=edit, updates={"value": press}))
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
        else:
            unanswered.append(time.perf_counter() - t0)
        tab.on_message = None


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--clients", type=int, default=10)
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument(
        "--pace-hz", type=float, default=20.0, help="gizmo updates per second (0 = back to back)"
    )
    parser.add_argument("--cold", action="store_true", help="start the server on a fresh, empty numba cache")
    parser.add_argument("--play", action="store_true", help="press Play as the tabs start")
    args = parser.parse_args()

    root = Path(tempfile.mkdtemp(prefix="auv-stress-"))
    design_file = root / "design.yaml"
    shutil.copy(preset_path("paper-oval-hover"), design_file)
    env = {"NUMBA_CACHE_DIR": str(root / "numba-cache")} if args.cold else None
    served = ServedStudio(design_file, root / "home", timeout_s=600.0, env=env)
    try:
        base = load_design(design_file)
        names = list(base.thruster_names)
        start = {t.name: t.position_m for t in base.thrusters}
        tabs = [ViserClient(served.ws_url, decode=True) for _ in range(args.clients)]
        for tab in tabs:
            wait_for(lambda tab=tab: tab.gui_uuid("GuiButtonGroupMessage", "edit") is not None, timeout_s=300)
        rss0 = rss_mb(served.process.pid)
        stop = threading.Event()
        latencies: list[float] = []
        unanswered: list[float] = []
        pace = 1.0 / args.pace_hz if args.pace_hz > 0 else 0.0
        workers = [
            threading.Thread(
                target=tab_loop, args=(tab, names, start, stop, pace, latencies, i, unanswered), daemon=True
            )
            for i, tab in enumerate(tabs)
        ]
        if args.play:
            run = tabs[0].gui_uuid("GuiButtonGroupMessage", "run")
            if run is not None:
                tabs[0].send(messages.GuiUpdateMessage(uuid=run, updates={"value": "Play"}))
        t0 = time.perf_counter()
        for w in workers:
            w.start()
        samples: list[tuple[float, float]] = []
        while (elapsed_s := time.perf_counter() - t0) < args.seconds:
            samples.append((elapsed_s, rss_mb(served.process.pid)))
            time.sleep(min(RSS_EVERY_S, max(0.0, args.seconds - elapsed_s)))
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
        stalls = sum(x > 1e3 * STALL_S for x in lat) + len(unanswered)
        print(
            f"stalls over {STALL_S:g} s: {stalls}  ({len(unanswered)} releases unanswered within 5 s)"
            + (" on a cold numba cache" if args.cold else "")
        )
        if samples:
            rss = [mb for _, mb in samples]
            print(
                f"server memory during the run: min {min(rss):.0f} MB, max {max(rss):.0f} MB, "
                f"first {rss[0]:.0f} MB, last {rss[-1]:.0f} MB ({len(rss)} samples every {RSS_EVERY_S:g} s)"
            )
            print(
                "  "
                + ", ".join(
                    f"{t / 60:.1f} min {mb:.0f} MB" for t, mb in samples[:: max(1, len(samples) // 12)]
                )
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

"""Stress the studio: N websocket tabs dragging thrusters and pressing Undo/Redo for a fixed time.

Usage: python benchmarks/stress.py [--clients 10] [--seconds 30] [--pace-hz 20] [--cold] [--play]
                                  [--dump-stalls FOLDER]
       python benchmarks/stress.py --clients 4 --cold --play --seconds 600   (the 10-minute soak, cold cache)

Starts ``auv-studio serve`` in its own process on a copy of the default vehicle (its own home folder),
connects N raw websocket tabs that speak viser's protocol, and has each drag a random thruster along a
short path (gizmo updates at ``--pace-hz``, 0 = back to back), release it, and now and then press Undo
or Redo. Then it waits for quiet and prints:

- crashes: whether the server process is still alive and a fresh tab still gets the scene (must be 0);
- consistency: whether every tab's gizmo (on its own selected thruster) sits where the saved design has it;
- edit latency: release sent → the tab receives the committed gizmo position (p50, p99, max);
- stalls: releases answered later than ``STALL_S`` (2 s) or not at all (within 5 s), and when they came;
- benchmark client errors (a pick the studio did not answer within 5 s, a client thread that died): these
  are reported, and the tab carries on; they are not counted as stalls;
- server memory (RSS) before and after, and sampled every ``RSS_EVERY_S`` during the run; the server's CPU;
- the load average at start and end (figures taken on a loaded machine say so).

``--dump-stalls FOLDER`` writes a ``py-spy dump`` of the server's threads whenever a release has waited 2 s
(needs ``py-spy`` on PATH): what the server was doing during each stall.

``--cold`` gives the server a fresh, empty numba cache (``NUMBA_CACHE_DIR``), as on a fresh install: the
simulator then compiles while the tabs work; ``--play`` presses Play as the tabs start.
"""

from __future__ import annotations

import argparse
import os
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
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
#: A release not answered within this long is counted unanswered (s).
ANSWER_S = 5.0
#: How often the server's memory is sampled during the run (s).
RSS_EVERY_S = 10.0
#: At most one py-spy dump of the server this often (s).
DUMP_EVERY_S = 3.0


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


@dataclass(frozen=True)
class Release:
    """One drag release: when it was sent (s into the run), which tab, and how long until the tab saw the
    committed gizmo pose (s; None: not within ``ANSWER_S``)."""

    at_s: float
    tab: int
    latency_s: float | None
    refused: bool = False
    """The studio answered with a refusal in the status line (the gizmo stays where it was)."""


class StallDumper:
    """With ``--dump-stalls``: a py-spy dump of the server's threads whenever a release has waited
    ``STALL_S`` (at most one dump every ``DUMP_EVERY_S``), so a stall shows what the server was doing."""

    def __init__(self, pid: int, folder: Path | None) -> None:
        self.pid = pid
        self.folder = folder
        self.count = 0
        self._lock = threading.Lock()
        self._last = -1e9

    def stalled(self, label: str) -> None:
        if self.folder is None or shutil.which("py-spy") is None:
            return
        with self._lock:
            now = time.monotonic()
            if now - self._last < DUMP_EVERY_S:
                return
            self._last = now
            self.count += 1
            out = self.folder / f"stall-{self.count:03d}.txt"
        dump = subprocess.run(
            ["py-spy", "dump", "--pid", str(self.pid)], capture_output=True, text=True, check=False
        )
        out.write_text(f"{label}\n{dump.stdout}{dump.stderr}")


def tab_loop(
    index: int,
    tab: ViserClient,
    names: list[str],
    start: dict,
    stop: threading.Event,
    pace_s: float,
    t0: float,
    releases: list[Release],
    client_errors: list[str],
    dumper: StallDumper,
) -> None:
    """Drag, release and undo/redo in one tab until ``stop``; a failure of this client is recorded in
    ``client_errors`` (and the tab carries on) rather than ending the run."""
    rng = random.Random(index)
    edit = tab.gui_uuid("GuiButtonGroupMessage", "edit")  # Undo / Redo / Fit view / Deselect
    while not stop.is_set():
        if tab.closed:
            client_errors.append(f"tab {index}: the server closed its connection")
            return
        if edit is not None and rng.random() < 0.15:
            press = "Undo" if rng.random() < 0.6 else "Redo"
            tab.send(messages.GuiUpdateMessage(uuid=edit, updates={"value": press}))
            time.sleep(pace_s or 0.01)
            continue
        name = rng.choice(names)
        try:
            owner = tab.select_thruster(
                name, timeout_s=ANSWER_S
            )  # the gizmo is on the selected thruster only
        except TimeoutError as err:
            client_errors.append(f"tab {index} at {time.perf_counter() - t0:.0f} s: {err}")
            dumper.stalled(f"tab {index}: selection of {name} unanswered")
            continue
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

        said: list[str] = []

        def hook(m, gizmo=gizmo, before=before, seen=seen, name=name, said=said):
            # The studio answers a release by putting the gizmo where the committed design has the
            # thruster (the page's own drag is not echoed back to it). A release it refused (the thruster
            # would overlap another, say), or one that slid back where it was, leaves the gizmo where the
            # tab last had it: no new position comes, and the status line's "Not applied: …" / "dragged …"
            # is the answer (counted apart).
            if (
                m.get("type") == "SetPositionMessage"
                and m.get("name") == gizmo
                and m.get("position") != before
            ):
                seen.set()
            elif m.get("type") == "GuiUpdateMessage":
                updates = m.get("updates") or {}
                for key in ("content", "_markdown", "_html"):
                    text = updates.get(key)
                    if isinstance(text, str) and (
                        text.startswith("**Not applied:**") or (text.startswith("dragged") and name in text)
                    ):
                        said.append(text)
                        seen.set()

        tab.on_message = hook
        sent = time.perf_counter()
        tab.send(messages.TransformControlsDragEndMessage(name=gizmo, owner=owner))
        answered = seen.wait(STALL_S)
        if not answered:
            dumper.stalled(f"tab {index}: release of {name} waiting {STALL_S:g} s")
            answered = seen.wait(ANSWER_S - STALL_S)
        releases.append(
            Release(
                sent - t0,
                index,
                time.perf_counter() - sent if answered else None,
                refused=bool(said) and said[0].startswith("**Not applied:**"),
            )
        )
        tab.on_message = None


def cpu_s(pid: int) -> float:
    """CPU time (user + system, s) process ``pid`` has used so far (/proc/PID/stat)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def children_cpu_s(pid: int) -> float:
    """CPU time (s) of process ``pid``'s children: those still running (their /proc stat) and those it
    has waited for (its cutime + cstime) — the warm-up's compile process."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    total = int(fields[13]) + int(fields[14])
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            child = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(child[1]) == pid:
            total += int(child[11]) + int(child[12])
    return total / os.sysconf("SC_CLK_TCK")


def load_average() -> str:
    """The machine's 1, 5 and 15 minute load averages and its core count, as ``uptime`` says them."""
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f}, {five:.2f}, {fifteen:.2f} on {os.cpu_count()} cores"


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--clients", type=int, default=10)
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument(
        "--pace-hz", type=float, default=20.0, help="gizmo updates per second (0 = back to back)"
    )
    parser.add_argument("--cold", action="store_true", help="start the server on a fresh, empty numba cache")
    parser.add_argument("--play", action="store_true", help="press Play as the tabs start")
    parser.add_argument(
        "--dump-stalls",
        type=Path,
        default=None,
        metavar="FOLDER",
        help="write a py-spy dump of the server's threads into FOLDER whenever a release waits 2 s",
    )
    args = parser.parse_args()

    print(f"start: {load_average()}", flush=True)
    root = Path(tempfile.mkdtemp(prefix="auv-stress-"))
    design_file = root / "design.yaml"
    shutil.copy(preset_path("paper-oval-hover"), design_file)
    env = {"NUMBA_CACHE_DIR": str(root / "numba-cache")} if args.cold else None
    served = ServedStudio(design_file, root / "home", timeout_s=600.0, env=env)
    try:
        if args.dump_stalls is not None:
            args.dump_stalls.mkdir(parents=True, exist_ok=True)
        dumper = StallDumper(served.process.pid, args.dump_stalls)
        base = load_design(design_file)
        names = list(base.thruster_names)
        start = {t.name: t.position_m for t in base.thrusters}
        tabs = [ViserClient(served.ws_url, decode=True) for _ in range(args.clients)]
        for tab in tabs:
            wait_for(lambda tab=tab: tab.gui_uuid("GuiButtonGroupMessage", "edit") is not None, timeout_s=300)
        rss0 = rss_mb(served.process.pid)
        cpu0 = cpu_s(served.process.pid)
        own0 = time.process_time()
        stop = threading.Event()
        releases: list[Release] = []
        client_errors: list[str] = []
        pace = 1.0 / args.pace_hz if args.pace_hz > 0 else 0.0
        if args.play:
            run = tabs[0].gui_uuid("GuiButtonGroupMessage", "run")
            if run is not None:
                tabs[0].send(messages.GuiUpdateMessage(uuid=run, updates={"value": "Play"}))
        t0 = time.perf_counter()
        workers = [
            threading.Thread(
                target=_reported,
                args=(
                    client_errors,
                    i,
                    tab_loop,
                    i,
                    tab,
                    names,
                    start,
                    stop,
                    pace,
                    t0,
                    releases,
                    client_errors,
                    dumper,
                ),
                daemon=True,
            )
            for i, tab in enumerate(tabs)
        ]
        for w in workers:
            w.start()
        samples: list[tuple[float, float]] = []
        live_from_s: float | None = None
        next_sample_s = 0.0
        while (elapsed_s := time.perf_counter() - t0) < args.seconds:
            if elapsed_s >= next_sample_s:
                samples.append((elapsed_s, rss_mb(served.process.pid)))
                next_sample_s += RSS_EVERY_S
            if live_from_s is None and args.play and _running(tabs[0]):
                live_from_s = elapsed_s
            time.sleep(min(0.5, max(0.0, args.seconds - elapsed_s)))
        stop.set()
        for w in workers:
            w.join(timeout=30)
        elapsed = time.perf_counter() - t0
        cpu_run = cpu_s(served.process.pid) - cpu0
        own_run = time.process_time() - own0
        compile_cpu = children_cpu_s(served.process.pid)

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
        report(args, elapsed, releases, client_errors, samples, alive, answered, ok, rss0, rss1, dumper)
        print(
            f"server CPU during the run: {cpu_run:.0f} s ({100 * cpu_run / elapsed:.0f} % of one core), "
            f"{1e3 * cpu_run / max(1, len(releases)):.0f} ms per release (previews, commits, refreshes, "
            "reports, the live run and the websocket together; the warm-up's compile process not counted)"
        )
        print(
            f"benchmark clients' CPU: {own_run:.0f} s ({100 * own_run / elapsed:.0f} % of one core); "
            f"the warm-up's compile process: {compile_cpu:.0f} s of CPU since the server started"
        )
        if args.play:
            print(
                "live run (Play): "
                + (
                    f"moving from {live_from_s:.0f} s"
                    if live_from_s is not None
                    else "never started in the run"
                )
                + " (before that the simulator was being prepared)"
            )
        log_text = served.log()
        for line in log_text.splitlines():  # what the warm-up said: when the compile ended, when it was ready
            if "simulator" in line and any(
                w in line for w in ("compiled", "ready", "compile process", "failed")
            ):
                print(f"  server log: {line.strip()[:300]}")
        print(f"refusals and errors in the server log: {log_text.count('Traceback')} tracebacks")
        if "Traceback" in log_text:
            lines = log_text[log_text.index("Traceback") :].splitlines()
            end = next(
                (k for k, line in enumerate(lines) if k and not line.startswith((" ", "Traceback"))), 0
            )
            print("  the first: " + " | ".join(line.strip() for line in lines[: end + 1][-12:]))
        for tab in tabs:
            tab.close()
        if fresh is not None:
            fresh.close()
    finally:
        served.stop()
        shutil.rmtree(root, ignore_errors=True)
        print(f"end: {load_average()}")


def _running(tab: ViserClient) -> bool:
    """Whether the tab's Simulate status shows a moving run ("t 1.2 s · position …")."""
    for m in tab.find("GuiUpdateMessage"):
        updates = m.get("updates") or {}
        # viser 1.1.1 sends a markdown's new text as ``_markdown`` (``content`` is the Python-side name).
        for key in ("_markdown", "content"):
            text = updates.get(key)
            if isinstance(text, str) and text.startswith("t ") and " s · position" in text:
                return True
    return False


def _reported(errors: list[str], index: int, target, *args) -> None:
    """Run ``target(*args)``; an exception in this benchmark client is recorded, not a dead run."""
    try:
        target(*args)
    except Exception as err:  # noqa: BLE001 - a client fault is reported with the figures
        errors.append(f"tab {index}: its client thread died: {type(err).__name__}: {err}")


def report(args, elapsed, releases, client_errors, samples, alive, answered, ok, rss0, rss1, dumper) -> None:
    """Print the figures: crashes, consistency, stalls (with when they happened), latency, memory."""
    lat = sorted(1e3 * r.latency_s for r in releases if r.latency_s is not None)
    unanswered = [r for r in releases if r.latency_s is None]
    late = [r for r in releases if r.latency_s is not None and r.latency_s > STALL_S]
    print(
        f"{args.clients} tabs × {elapsed:.0f} s at {args.pace_hz:g} Hz gizmo updates"
        + (" on a cold numba cache" if args.cold else "")
        + (", Play pressed" if args.play else "")
        + f": {len(releases)} releases, {len(lat)} answered"
    )
    print(
        f"crashes: {0 if alive and answered else 1}  (server alive: {alive}, a fresh tab got the scene: {answered})"
    )
    print(
        f"consistency: {'every tab ends on the saved design' if ok else 'TABS DISAGREE WITH THE SAVED DESIGN'}"
    )
    stalls = sorted(late + unanswered, key=lambda r: r.at_s)
    print(
        f"stalls over {STALL_S:g} s: {len(stalls)}  ({len(late)} answered late, {len(unanswered)} unanswered "
        f"within {ANSWER_S:g} s)"
    )
    if stalls:
        minutes = sorted({int(r.at_s // 60) for r in stalls})
        print(
            "  at "
            + ", ".join(f"{r.at_s:.0f} s" for r in stalls[:20])
            + (" …" if len(stalls) > 20 else "")
            + f"  (in minute{'s' if len(minutes) > 1 else ''} {', '.join(str(m + 1) for m in minutes)})"
        )
    if dumper.count:
        print(f"  {dumper.count} py-spy dumps of the server's threads in {dumper.folder}")
    refused = sum(r.refused for r in releases)
    print(f"releases the studio refused (answered by the status line; counted as answered): {refused}")
    print(f"benchmark client errors (not counted as stalls): {len(client_errors)}")
    for text in client_errors[:10]:
        print(f"  {text}")
    if lat:
        p99 = lat[min(len(lat) - 1, int(0.99 * len(lat)))]
        print(
            f"edit latency (release → committed pose at the tab): p50 {statistics.median(lat):.0f} ms, "
            f"p99 {p99:.0f} ms, max {lat[-1]:.0f} ms"
        )
    if samples:
        rss = [mb for _, mb in samples]
        print(
            f"server memory during the run: min {min(rss):.0f} MB, max {max(rss):.0f} MB, "
            f"first {rss[0]:.0f} MB, last {rss[-1]:.0f} MB ({len(rss)} samples every {RSS_EVERY_S:g} s)"
        )
        print(
            "  "
            + ", ".join(f"{t / 60:.1f} min {mb:.0f} MB" for t, mb in samples[:: max(1, len(samples) // 12)])
        )
    print(f"server memory: {rss0:.0f} MB → {rss1:.0f} MB")


if __name__ == "__main__":
    main()

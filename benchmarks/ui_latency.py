"""Measure the studio in a real browser: mouse drag → verdict text, frames per second, animation, memory.

Usage: python benchmarks/ui_latency.py [--moves 40] [--minutes 10]

Starts a studio on the default preset, opens it in headless Debian chromium (software GL) at 1280×800,
picks ``v-top-front`` and drags its gizmo with the mouse, as a designer does, and prints
- mouse move → verdict text change: the time from a pointer move on the gizmo until the floating verdict
  (always in view) shows the figures of the layout under the pointer (median and p90), at a designer's
  pace (0.3 s between moves) and back to back (the next move as soon as the text changed), measured in
  the page (from the pointer event the page received to the text's change, both on the page's clock) and
  end to end (from Playwright sending the input to seeing the text, which adds the driver's round trip
  and the wait for the page to take the input between software-rendered frames). Targets on this 2-core
  software-GL machine: ≤ 60 ms median at a designer's pace, ≤ 100 ms back to back;
- frames per second the page draws while dragging (target ≥ 20 FPS with the default vehicle);
- the animation update rate: how often the vehicle node's pose changes in the page while the live
  simulation runs and a thruster is edited 4 times a second (target ≥ 20 Hz);
- server memory (RSS) before and after ``--minutes`` of animation with two tabs open (target: within
  50 MB of the start).
"""

from __future__ import annotations

import argparse
import resource
import shutil
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from playwright.sync_api import sync_playwright

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from studio.io.presets import load_preset
from studio.ui.origin_guard import guarded_server
from studio.ui.session import DesignSession
from studio.ui.studio import Studio
from tests.browser.conftest import CHROMIUM_ARGS as ARGS
from tests.browser.page_js import FRAMES, PROJECT, close_toast, pick_thruster

VERDICT = "() => [...document.querySelectorAll('.auv-verdict')].map((e) => e.textContent).join('\\n')"
# Timestamps (page clock) of every pointer move and of every change inside the floating verdict.
WATCH = """() => { window.__moves = []; window.__changes = [];
  window.addEventListener('pointermove', () => window.__moves.push(performance.now()), true);
  const box = document.querySelector('.auv-verdict').parentElement.parentElement;
  new MutationObserver(() => window.__changes.push(performance.now())).observe(
    box, {subtree: true, childList: true, characterData: true}); }"""
COUNT_FRAMES = "() => { window.__frames = 0; const f = () => { window.__frames += 1; requestAnimationFrame(f); }; requestAnimationFrame(f); }"


def rss_mb() -> float:
    """Resident memory of this process now, from /proc (MB)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=40)
    parser.add_argument("--minutes", type=float, default=10.0)
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp())
    server = guarded_server("127.0.0.1", 0)
    studio = Studio(
        server, DesignSession(load_preset(), working_file=work / "w.yaml"), user_presets_dir=work / "u"
    )
    url = f"http://127.0.0.1:{server.get_port()}"
    name = "v-top-front"
    with sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=shutil.which("chromium") or "/usr/bin/chromium", args=ARGS
        )
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        page.goto(url)
        page.wait_for_function("() => !document.body.innerText.includes('Connecting')", timeout=60_000)
        close_toast(page)
        gizmo = pick_thruster(page, name, wait_for_gizmo=True)

        def drag(pause_s: float) -> tuple[list[float], list[float], float, int]:
            """One mouse drag of the gizmo's x arrow, aft then forward; per move the time until the verdict
            text changed, the page's frame rate over the drag, and how many moves changed nothing."""
            start = page.evaluate(PROJECT, [gizmo, [0.06, 0.0, 0.0]])
            aft = page.evaluate(PROJECT, [gizmo, [-0.05, 0.0, 0.0]])
            step = (np.array(aft) - np.array(start)) / (args.moves / 2)
            page.mouse.move(*start)
            page.evaluate(FRAMES, 2)
            page.mouse.down()
            page.evaluate(WATCH)
            page.evaluate(COUNT_FRAMES)
            t_begin = time.perf_counter()
            latencies, unchanged = [], 0
            at = np.array(start, dtype=float)
            for k in range(args.moves):
                at = at + (step if k < args.moves // 2 else -step)
                before = page.evaluate(VERDICT)
                t0 = time.perf_counter()
                page.mouse.move(float(at[0]), float(at[1]))
                try:
                    # Poll every 5 ms (requestAnimationFrame polling is throttled by the software renderer).
                    page.wait_for_function(
                        "(b) => (" + VERDICT + ")() !== b", arg=before, polling=5, timeout=2_000
                    )
                    latencies.append((time.perf_counter() - t0) * 1e3)
                except Exception:  # noqa: BLE001 - this move left the figures as they were
                    unchanged += 1
                if pause_s:
                    page.wait_for_timeout(pause_s * 1e3)  # a designer's pace, not a wait for state
            fps = page.evaluate("() => window.__frames") / (time.perf_counter() - t_begin)
            page.mouse.up()
            # In the page: from each pointer event the page received to the next change of the verdict.
            moves, changes = page.evaluate("() => [window.__moves, window.__changes]")
            in_page = []
            for t in moves[-args.moves :]:
                later = [c for c in changes if c > t]
                if later:
                    in_page.append(later[0] - t)
            return sorted(latencies), sorted(in_page), fps, unchanged

        for label, pause in (("at a designer's pace (0.3 s apart)", 0.3), ("back to back", 0.0)):
            studio.drags.wait_idle()
            lat, in_page, fps, unchanged = drag(pause)
            if lat and in_page:

                def p90(values: list[float]) -> float:
                    return values[max(int(0.9 * len(values)) - 1, 0)]

                print(
                    f"mouse move → verdict text, {label}: in the page (pointer event → text) median "
                    f"{statistics.median(in_page):.0f} ms, p90 {p90(in_page):.0f} ms; end to end (input sent by "
                    f"the driver → text seen) median {statistics.median(lat):.0f} ms, p90 {p90(lat):.0f} ms; "
                    f"over {len(lat)} moves ({unchanged} changed no figure); the page drew {fps:.1f} FPS while "
                    "dragging"
                )
            else:
                print(f"mouse move → verdict text, {label}: NO MOVE CHANGED THE VERDICT ({unchanged} moves)")

        studio.sim_set(wrench=[5.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        studio.sim_play()
        editing = threading.Event()

        def keep_editing() -> None:  # edits while it animates, as a designer dragging thrusters would
            k = 0
            while not editing.is_set():
                studio.drag_release("h-front-port", np.array([0.10 + 0.01 * (k % 2), -0.2, 0.0]))
                k += 1
                editing.wait(0.25)

        editor = threading.Thread(target=keep_editing, daemon=True)
        editor.start()
        page.wait_for_function("() => !!window.__viserMutable.nodeRefFromName['/vehicle']", timeout=30_000)
        changes = page.evaluate("""async () => {
            const obj = window.__viserMutable.nodeRefFromName['/vehicle'];
            let last = obj.position.x, n = 0; const t0 = performance.now();
            while (performance.now() - t0 < 5000) {
                await new Promise(r => requestAnimationFrame(r));
                if (obj.position.x !== last) { n += 1; last = obj.position.x; }
            }
            return n / 5.0; }""")
        editing.set()
        editor.join()
        print(
            f"vehicle pose updates in the page while animating and editing (4 edits/s): {changes:.1f} Hz "
            f"(server frames {studio.runner.fps:g} Hz)"
        )

        second = browser.new_page(viewport={"width": 1280, "height": 800})
        second.goto(url)
        second.wait_for_function("() => !document.body.innerText.includes('Connecting')", timeout=60_000)
        start_mb = rss_mb()
        t_end = time.time() + args.minutes * 60.0
        peak = start_mb
        while time.time() < t_end:
            page.wait_for_timeout(5000)  # the benchmark idles while the animation runs
            if studio.live.t > 1e4:
                studio.sim_reset()
            peak = max(peak, rss_mb())
        end_mb = rss_mb()
        print(
            f"server RSS over {args.minutes:g} min of animation with two tabs: start {start_mb:.0f} MB, "
            f"end {end_mb:.0f} MB (Δ {end_mb - start_mb:+.1f} MB), peak {peak:.0f} MB"
        )
        browser.close()
    studio.close()
    server.stop()


if __name__ == "__main__":
    main()

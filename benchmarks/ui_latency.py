"""Measure the studio in a real browser: mouse drag → verdict text, frames per second, animation, memory.

Usage: python benchmarks/ui_latency.py [--moves 40] [--minutes 10]

Starts a studio on the default preset, opens it in headless Debian chromium (software GL) at 1280×800,
picks ``v-top-front`` and drags its gizmo with the mouse, as a designer does, and prints
- mouse move → verdict text change: the time from a pointer move on the gizmo until the floating verdict
  (always in view) shows the figures of the layout under the pointer (median and p90), at a designer's
  pace (0.3 s between moves) and back to back (the next move as soon as the text changed), measured in
  the page (from the pointer event the page received to the text's change, both on the page's clock) and
  end to end (from Playwright sending the input to seeing the text, which adds the driver's round trip
  and the wait for the page to take the input between software-rendered frames). Issue 24's target, on
  this 2-core software-GL machine: ≤ 40 ms median in the page at a designer's pace (68 median, 86 p90
  when it was filed); back to back has no target of its own;
- frames per second the page draws while dragging (issue 24: ≥ 30 FPS; 27 FPS at filing);
- the animation update rate: how often the vehicle node's pose changes in the page while the live
  simulation runs and a thruster is edited 4 times a second (issue 24: ≥ 25 Hz; 13 Hz at filing);
- server memory (RSS) before and after ``--minutes`` of animation with two tabs open (target: within
  50 MB of the start);
- the server's share and the page's of a drag's latency, separately (issue 24 item 2): per move, on one
  clock (the page's ``performance.timeOrigin + now`` and the server's ``time.time``, one machine), the page
  and the wire up to the gizmo update's arrival at the studio (viser's page sends gizmo moves through a
  50 ms throttle), the studio from arrival to the verdict sent (waiting for the drag worker, then
  slide + analysis + verdict), and from the verdict sent to the page's text changing — split at the moment
  the batch that carried it reached the page's main thread (viser's websocket worker decodes and paces the
  windows; the main thread takes a batch only between its tasks, and a software-GL frame is one long task:
  its ``ReadPixels`` waits for the GPU process to draw the canvas, so the compositor can show it) and the
  time from there to the text's change;
- what one frame costs the page, drawn back to back (wall and browser CPU ms: the CPU figure is the one the
  machine's load moves least): the studio's page, the same page with its scene off the camera's layer, and
  an empty viser scene of the same size — the floor chromium's software GL sets;
- a fresh browser tab until its verdict shows, with the live run paused (issue 24: ≤ 1 s quiet; 1.9–2.4 s
  at filing), over ``--tabs`` fresh pages, and where the time went: the page's HTML and scripts, its
  websocket, the studio's build of the tab (verdict window, panels, first refresh), the windows of
  messages that came before the verdict showed.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import sys
import threading
import time
from pathlib import Path

import numpy as np
from playwright.sync_api import Error as PlaywrightError
from playwright.sync_api import sync_playwright

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks._common import load_average, median_measured, serve_default_studio
from studio.ui.origin_guard import guarded_server
from studio.ui.studio import Studio
from tests.browser.conftest import CHROMIUM_ARGS as ARGS
from tests.browser.page_js import FRAMES, PROJECT, pick_thruster

# Issue 24's targets (its table), printed beside each figure.
TARGET_IN_PAGE_MEDIAN_MS = 40.0
TARGET_FPS = 30.0
TARGET_POSE_HZ = 25.0
TARGET_FRESH_TAB_MS = 1000.0

VERDICT = "() => [...document.querySelectorAll('.auv-verdict')].map((e) => e.textContent).join('\\n')"
# Timestamps (page clock) of every pointer move and of every change inside the floating verdict.
WATCH = """() => { window.__moves = []; window.__changes = [];
  window.addEventListener('pointermove', () => window.__moves.push(performance.now()), true);
  const box = document.querySelector('.auv-verdict').parentElement.parentElement;
  new MutationObserver(() => window.__changes.push(performance.now())).observe(
    box, {subtree: true, childList: true, characterData: true}); }"""
COUNT_FRAMES = "() => { window.__frames = 0; const f = () => { window.__frames += 1; requestAnimationFrame(f); }; requestAnimationFrame(f); }"
# Before the page's own scripts: when each batch of messages from viser's websocket worker (which decodes
# and paces the server's windows) reaches the page's main thread, on the page's clock — the main thread
# takes it only between two of its tasks, and a software-rendered frame is one task.
BATCHES_PROBE = """(() => { const Original = window.Worker; window.__batches = [];
  window.Worker = function (...args) { const w = new Original(...args);
    w.addEventListener('message', (e) => { if (e.data && e.data.type === 'message_batch')
      window.__batches.push(performance.now()); });
    return w; };
  window.Worker.prototype = Original.prototype; })()"""


def _close_toast_if_shown(page) -> None:
    """Close viser's "Software WebGL rendering detected" toast if it is still shown: it closes itself after
    a while, and under load the close button's click waited for a toast that had gone (the run timed out).
    A toast absent or already closed is fine: it only covers a corner of the scene."""
    button = page.locator("#webgl-software-rendering button")
    try:
        if button.count():
            button.first.click(timeout=2_000)
    except PlaywrightError:
        pass  # gone between the count and the click


def rss_mb() -> float:
    """Resident memory of this process now, from /proc (MB)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--moves", type=int, default=40)
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--tabs", type=int, default=5, help="fresh tabs timed until their verdict shows")
    args = parser.parse_args()
    print(f"machine: {load_average()}")
    studio, server, url = serve_default_studio()
    name = "v-top-front"
    shown = _time_the_studio(studio)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=shutil.which("chromium") or "/usr/bin/chromium", args=ARGS
        )
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        page.add_init_script(BATCHES_PROBE)
        page.goto(url)
        page.wait_for_function("() => !document.body.innerText.includes('Connecting')", timeout=60_000)
        _close_toast_if_shown(page)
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
            moves, changes, origin, batches = page.evaluate(
                "() => [window.__moves, window.__changes, performance.timeOrigin, window.__batches]"
            )
            in_page = []
            for t in moves[-args.moves :]:
                later = [c for c in changes if c > t]
                if later:
                    in_page.append(later[0] - t)
            shares.append(_shares(moves[-args.moves :], changes, origin, shown.previews, batches))
            return sorted(latencies), sorted(in_page), fps, unchanged

        shares: list[tuple[list[float], ...]] = []

        for label, pause in (("at a designer's pace (0.3 s apart)", 0.3), ("back to back", 0.0)):
            studio.drags.wait_idle()
            lat, in_page, fps, unchanged = drag(pause)
            if lat and in_page:

                def p90(values: list[float]) -> float:
                    return values[max(int(0.9 * len(values)) - 1, 0)]

                paced = pause > 0.0
                beside = (
                    f" (issue 24: ≤ {TARGET_IN_PAGE_MEDIAN_MS:.0f} ms median; {_met(statistics.median(in_page) <= TARGET_IN_PAGE_MEDIAN_MS)})"
                    if paced
                    else " (issue 24 sets no target back to back)"
                )
                fps_beside = (
                    f" (issue 24: ≥ {TARGET_FPS:.0f} FPS; {_met(fps >= TARGET_FPS)})" if paced else ""
                )
                print(
                    f"mouse move → verdict text, {label}: in the page (pointer event → text) median "
                    f"{statistics.median(in_page):.0f} ms, p90 {p90(in_page):.0f} ms{beside}; end to end (input "
                    f"sent by the driver → text seen) median {statistics.median(lat):.0f} ms, p90 {p90(lat):.0f} ms; "
                    f"over {len(lat)} moves ({unchanged} changed no figure); the page drew {fps:.1f} FPS while "
                    f"dragging{fps_beside}; {load_average()}"
                )
            else:
                print(f"mouse move → verdict text, {label}: NO MOVE CHANGED THE VERDICT ({unchanged} moves)")
            to_server, waiting, computing, to_text, to_main, on_main = shares[-1]
            if to_text:
                print(
                    f"  where it went, {label} (median over {len(to_text)} moves): the page and the wire to the "
                    f"studio {median_measured(to_server):.0f} ms, the studio {median_measured(waiting) + median_measured(computing):.0f} ms "
                    f"(waiting for the drag worker {median_measured(waiting):.0f} ms, slide + analysis + verdict "
                    f"{median_measured(computing):.0f} ms), the verdict sent → the page's text {median_measured(to_text):.0f} ms "
                    f"(to the page's main thread {median_measured(to_main):.0f} ms: the wire, viser's worker and the wait for "
                    f"the frame being drawn; then applied to the text {median_measured(on_main):.0f} ms)"
                )

        frame_cost(browser, page)

        # The run starts once the simulator's kernels are compiled (a fresh cache: a minute or more): the
        # rate is measured from then, not while the page waits for a run that has not begun.
        t_ready = time.perf_counter()
        if not studio.sim_ready.wait(timeout=900.0):
            print("vehicle pose updates: THE SIMULATOR WAS NOT READY within 15 min")
        ready_s = time.perf_counter() - t_ready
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
        page.wait_for_function(
            "() => window.__viserMutable.nodeRefFromName['/vehicle'].position.x !== 0", timeout=120_000
        )  # the run has begun moving the vehicle in the page
        frames_before, t_frames = studio.runner.frames, time.perf_counter()
        changes, drawn = page.evaluate("""async () => {
            const obj = window.__viserMutable.nodeRefFromName['/vehicle'];
            let last = obj.position.x, n = 0, frames = 0; const t0 = performance.now();
            while (performance.now() - t0 < 5000) {
                await new Promise(r => requestAnimationFrame(r));
                frames += 1;
                if (obj.position.x !== last) { n += 1; last = obj.position.x; }
            }
            const s = (performance.now() - t0) / 1000; return [n / s, frames / s]; }""")
        served = (studio.runner.frames - frames_before) / (time.perf_counter() - t_frames)
        editing.set()
        editor.join()
        # The page sees at most one pose per frame it draws, and at most one per frame the run makes.
        print(
            f"vehicle pose updates in the page while animating and editing (4 edits/s): {changes:.1f} Hz "
            f"(issue 24: ≥ {TARGET_POSE_HZ:.0f} Hz; {_met(changes >= TARGET_POSE_HZ)}); the run made {served:.1f} "
            f"frames a second (of {studio.runner.fps:g}) and the page drew {drawn:.1f}; waited {ready_s:.0f} s for "
            f"the simulator to be ready; {load_average()}"
        )

        # A fresh tab is timed with the run paused, as at the filing: a running vehicle sends every
        # tab its pose, trail and thrusts each frame, and a loaded page's first seconds went to those (8 MB
        # in 690 windows before the verdict showed).
        studio.sim_pause()
        fresh_tab(browser, url, shown, args.tabs)
        studio.sim_play()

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


class _Timings:
    """What the studio did when, on ``time.time`` (s since the epoch, the page's clock too): each preview
    shown (arrival of its gizmo update, start of its computation, verdict sent) and each tab's build."""

    def __init__(self) -> None:
        self.arrived: dict[int, float] = {}
        self.previews: list[tuple[float, float, float]] = []
        self.builds: list[tuple[float, float, float, float]] = []  # start, verdict window, panels, refreshed
        self.local = threading.local()


def _time_the_studio(studio: Studio) -> _Timings:
    """Wrap the studio's drag queue and its tab class so that they record ``_Timings`` (measurement only:
    every wrapped call does what it did)."""
    import studio.ui.tab as tab_module

    timings = _Timings()
    queue = studio.drags
    submit, preview = queue.submit, queue._preview

    def timed_submit(name, point_m, *, release, owner=None):
        seq = submit(name, point_m, release=release, owner=owner)
        timings.arrived[seq] = time.time()  # just after: the seq is known only then (µs later)
        return seq

    def timed_preview(name, point_m, seq, owner):
        timings.local.preview = (seq, time.time())
        try:
            return preview(name, point_m, seq, owner)
        finally:
            timings.local.preview = None

    queue.submit, queue._preview = timed_submit, timed_preview
    view = tab_module.TabView
    show_preview, build_panels, init = view.show_preview, view._build_panels, view.__init__

    def timed_show_preview(self, a, name, *rest, **named):
        show_preview(self, a, name, *rest, **named)  # (the revision the preview was made on, since 5864239)
        started = getattr(timings.local, "preview", None)
        if started is not None and started[0] in timings.arrived:
            timings.previews.append((timings.arrived[started[0]], started[1], time.time()))

    def timed_build_panels(self, gui, *rest, **named):
        timings.local.window_s = time.time()
        build_panels(self, gui, *rest, **named)
        timings.local.panels_s = time.time()

    def timed_init(self, *a, **k):
        t0 = time.time()
        init(self, *a, **k)
        timings.builds.append((t0, timings.local.window_s, timings.local.panels_s, time.time()))

    view.show_preview, view._build_panels, view.__init__ = timed_show_preview, timed_build_panels, timed_init  # type: ignore[method-assign]
    return timings


def _shares(moves: list[float], changes: list[float], origin_ms: float, previews, batches: list[float]):
    """Per pointer move that changed the verdict: (page → studio, waiting in the studio, computing in the
    studio, verdict sent → text changed, verdict sent → its batch on the page's main thread, that batch →
    text changed), in ms, from the preview whose verdict the change showed."""
    to_server, waiting, computing, to_text, to_main, on_main = [], [], [], [], [], []
    for t in moves:
        later = [c for c in changes if c > t]
        if not later:
            continue
        move_s, change_s = (origin_ms + t) / 1e3, (origin_ms + later[0]) / 1e3
        sent = [p for p in previews if move_s < p[0] and p[2] <= change_s]
        if not sent:
            continue
        arrived_s, started_s, sent_s = sent[-1]
        to_server.append(1e3 * (arrived_s - move_s))
        waiting.append(1e3 * (started_s - arrived_s))
        computing.append(1e3 * (sent_s - started_s))
        to_text.append(1e3 * (change_s - sent_s))
        # The last batch that reached the main thread before the text changed carried the verdict.
        got = [b for b in batches if sent_s * 1e3 - origin_ms <= b <= later[0]]
        if got:
            to_main.append(got[-1] + origin_ms - 1e3 * sent_s)
            on_main.append(later[0] - got[-1])
    return to_server, waiting, computing, to_text, to_main, on_main


# In a fresh page, before its own scripts: when the verdict first showed (page clock).
FRESH_TAB_PROBE = """(() => {
  const t = (window.__tab = {verdict: null});
  new MutationObserver((_, obs) => {
    if ([...document.querySelectorAll('.auv-verdict')].some((e) => e.textContent.trim())) {
      t.verdict = performance.now(); obs.disconnect(); }
  }).observe(document, {subtree: true, childList: true, characterData: true});
})()"""
FRESH_TAB_READ = """() => { const n = performance.getEntriesByType('navigation')[0];
  return {t: window.__tab, html: n.responseEnd, dom: n.domContentLoadedEventEnd, origin: performance.timeOrigin}; }"""


def fresh_tab(browser, url: str, timings: _Timings, tabs: int) -> None:
    """Open ``tabs`` fresh pages one after another and print how long each took until its verdict showed,
    and where the time went, on the page's clock from the navigation's start: the page's HTML fetched,
    its scripts loaded and run (DOMContentLoaded), the websocket made (seen by the driver), the studio's build of
    the tab (verdict window, panels, first refresh; on ``time.time``, the same clock), the first window
    of messages, and how many windows and bytes had come when the verdict showed."""
    totals, builds, windows, panels, refreshes = [], [], [], [], []
    stages: dict[str, list[float]] = {
        k: [] for k in ("html", "dom", "ws made", "build start", "build end", "first", "verdict")
    }
    before_verdict, bytes_before, all_windows, all_bytes = [], [], [], []
    for _ in range(tabs):
        context = browser.new_context(viewport={"width": 1280, "height": 800})
        context.add_init_script(FRESH_TAB_PROBE)
        fresh = context.new_page()
        heard: dict[str, object] = {"windows": []}

        def on_websocket(ws, heard=heard) -> None:
            heard["made"] = time.time()
            ws.on("framereceived", lambda payload: heard["windows"].append((time.time(), len(payload))))  # type: ignore[union-attr]

        fresh.on("websocket", on_websocket)
        before = len(timings.builds)
        t0 = time.time()
        fresh.goto(url)
        fresh.wait_for_function(
            "() => window.__tab && window.__tab.verdict !== null", polling=10, timeout=120_000
        )
        totals.append(1e3 * (time.time() - t0))
        fresh.wait_for_timeout(
            1500
        )  # the rest of the first burst of messages, to count it (not a wait for state)
        seen = fresh.evaluate(FRESH_TAB_READ)
        tab = seen["t"]
        stages["html"].append(seen["html"])
        stages["dom"].append(seen["dom"])
        origin_s = seen["origin"] / 1e3
        got: list[tuple[float, int]] = [(1e3 * (w - origin_s), n) for w, n in heard["windows"]]  # type: ignore[union-attr]
        stages["ws made"].append(1e3 * (float(heard.get("made", float("nan"))) - origin_s))  # type: ignore[arg-type]
        stages["first"].append(got[0][0] if got else float("nan"))
        stages["verdict"].append(tab["verdict"])
        early = [w for w in got if w[0] <= tab["verdict"]]
        before_verdict.append(len(early))
        bytes_before.append(sum(w[1] for w in early))
        all_windows.append(len(got))
        all_bytes.append(sum(w[1] for w in got))
        if len(timings.builds) > before:
            start, window, panel, done = timings.builds[before]
            builds.append(1e3 * (done - start))
            windows.append(1e3 * (window - start))
            panels.append(1e3 * (panel - window))
            refreshes.append(1e3 * (done - panel))
            stages["build start"].append(1e3 * start - seen["origin"])
            stages["build end"].append(1e3 * done - seen["origin"])
        context.close()
    print(
        f"a fresh tab until its verdict shows: median {median_measured(totals):.0f} ms, max {max(totals):.0f} ms "
        f"over {tabs} tabs (issue 24: ≤ {TARGET_FRESH_TAB_MS:.0f} ms quiet; {_met(median_measured(totals) <= TARGET_FRESH_TAB_MS)}"
        f" at {load_average()}); the studio's build of a tab median "
        f"{median_measured(builds):.0f} ms (verdict window {median_measured(windows):.0f} ms, panels {median_measured(panels):.0f} ms, "
        f"camera and first refresh {median_measured(refreshes):.0f} ms)"
    )
    print(
        "  where it went (median ms from the navigation's start, page clock): "
        + ", ".join(f"{k} {median_measured(v):.0f}" for k, v in stages.items())
        + f"; before the verdict showed the page had {median_measured(before_verdict):.0f} websocket windows "
        f"({median_measured(bytes_before) / 1e3:.0f} kB) of {median_measured(all_windows):.0f} ({median_measured(all_bytes) / 1e3:.0f} kB) "
        "in its first 1.5 s after it"
    )


# Draws frames back to back for ``ms`` (each frame asks viser's page for the next): ms per frame.
DRAW_BACK_TO_BACK = """async (ms) => { const m = window.__viserMutable; let n = 0; const t0 = performance.now();
  while (performance.now() - t0 < ms) { m.requestRender(); await new Promise((r) => requestAnimationFrame(r)); n++; }
  return [(performance.now() - t0) / n, n]; }"""
# Takes every scene node off (or back onto) the camera's layer: the page then draws an empty scene.
SCENE_LAYER = """(layer) => { for (const o of Object.values(window.__viserMutable.nodeRefFromName))
  if (o && o.traverse) o.traverse((c) => c.layers.set(layer)); }"""


def _browser_cpu_s() -> float:
    """CPU time (s) used so far by this process's descendants that are alive: the browser's processes."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    total, todo = 0, list(children.get(os.getpid(), []))
    while todo:
        pid = todo.pop()
        todo += children.get(pid, [])
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            total += int(fields[11]) + int(fields[12])  # utime, stime
        except (OSError, IndexError, ValueError):
            pass
    return total / os.sysconf("SC_CLK_TCK")


def _frame_ms(page, repeats: int = 3) -> tuple[float, float]:
    """(wall, browser CPU) ms per frame drawn back to back, the least of ``repeats`` 2-s runs: CPU time per
    frame is the figure that load on the machine's other processes changes least."""
    runs = []
    for _ in range(repeats):
        cpu0 = _browser_cpu_s()
        wall_ms, frames = page.evaluate(DRAW_BACK_TO_BACK, 2000)
        runs.append((wall_ms, 1e3 * (_browser_cpu_s() - cpu0) / frames))
    return min(r[0] for r in runs), min(r[1] for r in runs)


def frame_cost(browser, page) -> None:
    """Print what one software-GL frame costs the page, drawn back to back: the studio's page as it is, the
    same page with its scene taken off the camera's layer (its panels, canvas and compositing only), and an
    empty viser scene (no GUI) in a page of the same size, served as the studio's is — the floor that
    chromium's software GL sets. The canvas's samples a pixel: 0 where the boot script turned viser's
    multisampling off (a software renderer, ``studio.ui.page_script``), 4 otherwise."""
    studio_ms = _frame_ms(page)
    page.evaluate(SCENE_LAYER, 31)
    bare_ms = _frame_ms(page)
    page.evaluate(SCENE_LAYER, 0)
    # Served as the studio is (guarded_server: the same boot script, so the same canvas — no multisampling
    # on a software renderer), so the two pages differ only in what they hold.
    empty = guarded_server("127.0.0.1", 0)
    empty.scene.configure_default_lights(cast_shadow=False)
    empty.scene.configure_environment_map(hdri=None)
    other = browser.new_page(viewport=page.viewport_size)
    other.goto(f"http://127.0.0.1:{empty.get_port()}")
    other.wait_for_function("() => !document.body.innerText.includes('Connecting')", timeout=60_000)
    _close_toast_if_shown(other)
    empty_ms = _frame_ms(other)
    other.close()
    empty.stop()
    canvas = page.evaluate(
        "() => { const c = window.__viserMutable.canvas; const gl = c.getContext('webgl2') || c.getContext('webgl');"
        " return [c.width, c.height, gl.getParameter(gl.SAMPLES)]; }"
    )
    print(
        f"a frame drawn back to back (wall / browser CPU, ms): the studio's page {studio_ms[0]:.1f} / "
        f"{studio_ms[1]:.1f} (canvas {canvas[0]}×{canvas[1]}, {canvas[2]} samples a pixel); without its scene {bare_ms[0]:.1f} / "
        f"{bare_ms[1]:.1f}; an empty viser scene, full width {empty_ms[0]:.1f} / {empty_ms[1]:.1f}; "
        f"{load_average()}"
    )


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


if __name__ == "__main__":
    main()

"""Where a fresh browser tab's time goes, from its navigation to its verdict shown, on both sides of the wire.

Usage: python benchmarks/fresh_tab.py [--tabs 6] [--parts]

Starts a studio on the default preset (the live run paused, its simulator compiled first so that its
warm-up is not in the figures), keeps one page open as a designer would, then opens ``--tabs`` fresh pages
one after another in headless Debian chromium at 1280×800 and prints, per stage, the median on one clock
(ms from the navigation's start; the page's ``performance.timeOrigin + now`` and the server's
``time.time`` are one machine's clock):

- the page: HTML fetched, its scripts run (DOMContentLoaded), its websocket open (viser's worker says
  "connected"), each batch of messages reaching the page's main thread (count, and which kinds), the first
  frame drawn with the hull in the scene, the verdict's text in the DOM;
- the studio: viser's connect callback (after the page's first camera message), the tab's build (its
  verdict window, panels, first refresh) and the messages it queued, per part with ``--parts``; the
  windows sent to the page (per buffer: the tab's own and the shared scene's, with their bytes and kinds).

Measurement only: every wrapped call does what it did.
"""

from __future__ import annotations

import argparse
import collections
import functools
import itertools
import shutil
import sys
import time
from pathlib import Path
from typing import Any, cast

from playwright.sync_api import sync_playwright

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks._common import load_average, median_measured, serve_default_studio
from benchmarks.ui_latency import FRESH_TAB_READ
from studio.ui.studio import Studio
from tests.browser.conftest import CHROMIUM_ARGS

# Before the page's own scripts: when the worker says connected, when each batch reaches the main thread
# (with its message kinds), the first animation frame with the hull in the scene, and when the verdict
# first showed — all on the page's clock.
PROBE = """(() => {
  const t = (window.__tab = {connected: null, batches: [], hull: null, verdict: null, painted: null, frames: [], long: []});
  try { new PerformanceObserver((l) => { for (const e of l.getEntries()) t.long.push([e.startTime, e.duration]); })
    .observe({type: 'longtask', buffered: true}); } catch (e) {}
  const tick = (now) => { t.frames.push(now); if (t.frames.length < 2000) requestAnimationFrame(tick); };
  requestAnimationFrame(tick);
  const Original = window.Worker;
  window.Worker = function (...args) { const w = new Original(...args);
    w.addEventListener('message', (e) => {
      const d = e.data; if (!d) return;
      if (d.type === 'connected' && t.connected === null) t.connected = performance.now();
      if (d.type === 'message_batch') {
        const kinds = {}; for (const m of d.messages) kinds[m.type] = (kinds[m.type] || 0) + 1;
        t.batches.push([performance.now(), d.messages.length, kinds]); } });
    return w; };
  window.Worker.prototype = Original.prototype;
  const frame = () => { const m = window.__viserMutable;
    if (m && m.nodeRefFromName && m.nodeRefFromName['/vehicle/hull']) { t.hull = performance.now(); return; }
    requestAnimationFrame(frame); };
  requestAnimationFrame(frame);
  new MutationObserver((_, obs) => {
    if ([...document.querySelectorAll('.auv-verdict')].some((e) => e.textContent.trim())) {
      t.verdict = performance.now(); obs.disconnect();
      // Painted: the first task after the next frame (its paint) — a long task after the change delays it.
      requestAnimationFrame(() => setTimeout(() => { t.painted = performance.now(); }, 0)); }
  }).observe(document, {subtree: true, childList: true, characterData: true});
})()"""


class _Stamps:
    """What the studio did when (``time.time``), per viser client id."""

    def __init__(self) -> None:
        self.connect: dict[int, float] = {}
        self.build: dict[int, list[tuple[str, float, int]]] = collections.defaultdict(list)
        self.sent: dict[int, list[tuple[str, float, int, int, collections.Counter]]] = (
            collections.defaultdict(list)
        )


def _queued(client) -> int:
    """How many messages the studio has queued for ``client``'s own buffer so far."""
    return client._websock_connection._state.message_buffer.message_counter


def _instrument(studio: Studio, stamps: _Stamps, *, parts: bool) -> None:
    """Record the connect callback, the tab's build (and, with ``parts``, each panel's) and every window
    the server sends."""
    import viser.infra._infra as infra

    import studio.ui.tab as tab_module

    connect = studio._connect

    def timed_connect(client):
        stamps.connect[client.client_id] = time.time()
        connect(client)

    studio.server._client_connect_cb[studio.server._client_connect_cb.index(connect)] = timed_connect  # type: ignore[attr-defined]

    view = tab_module.TabView
    init, build_panels, refresh = view.__init__, view._build_panels, view.refresh

    def mark(self, what: str) -> None:
        stamps.build[self.client.client_id].append((what, time.time(), _queued(self.client)))

    def timed_init(self, studio_, client, *a, **k):
        stamps.build[client.client_id].append(("start", time.time(), _queued(client)))
        init(self, studio_, client, *a, **k)
        stamps.build[client.client_id].append(("end", time.time(), _queued(client)))

    def timed_build_panels(self, gui, *a, **k):
        mark(self, "verdict window")
        build_panels(self, gui, *a, **k)
        mark(self, "panels")

    def timed_refresh(self, *a, **k):
        refresh(self, *a, **k)
        if not getattr(self, "_refreshed_once", False):
            self._refreshed_once = True
            mark(self, "first refresh")

    view.__init__, view._build_panels, view.refresh = timed_init, timed_build_panels, timed_refresh  # type: ignore[method-assign]

    def _queued_of(client_id: int) -> int:
        client = studio.server.get_clients().get(client_id)
        return _queued(client) if client is not None else -1

    if parts:  # each panel's end, stamped on the build in progress (the tabs are opened one at a time)
        for name in (
            "ThrustersPanel",
            "HullPanel",
            "HullHandlesView",
            "ComponentsView",
            "PowerPanel",
            "AnalysisPanel",
            "SimulatePanel",
            "build_compare_panel",
            "OptimizePanel",
            "build_optimize_panel",
            "FilesPanel",
        ):
            original = getattr(tab_module, name, None)
            if original is None:
                continue

            def timed(*a, _original=original, _name=name, **k):
                made = _original(*a, **k)
                for tab_id, marks in stamps.build.items():
                    if marks and marks[-1][0] != "end" and marks[0][0] == "start":
                        marks.append((_name, time.time(), _queued_of(tab_id)))
                return made

            setattr(tab_module, name, timed)

    producer = infra._message_producer

    class _Timed:
        """A websocket whose sends are stamped, and a buffer whose windows are counted by kind."""

        def __init__(self, inner, kind: str, client_id: int) -> None:
            self.inner, self.kind, self.client_id, self.kinds = inner, kind, client_id, collections.Counter()

        async def send(self, data) -> None:
            await self.inner.send(data)
            stamps.sent[self.client_id].append(
                (self.kind, time.time(), len(data), sum(self.kinds.values()), self.kinds)
            )
            self.kinds = collections.Counter()

    async def timed_producer(websocket, buffer, client_id, backlog_done_message=None):
        kind = "scene" if buffer is studio.server._websock_server._broadcast_buffer else "tab"  # type: ignore[attr-defined]
        timed = _Timed(websocket, kind, client_id)
        window_generator = buffer.window_generator

        def counted(*a, **k):
            inner = window_generator(*a, **k)

            class _Gen:
                def __aiter__(self):
                    return self

                async def __anext__(self):
                    window = await inner.__anext__()
                    timed.kinds.update(type(m).__name__ for m in window)
                    return window

                async def aclose(self):
                    await inner.aclose()

            return _Gen()

        class _Buffer:
            def __getattr__(self, name):
                return counted if name == "window_generator" else getattr(buffer, name)

        await producer(
            cast(Any, timed), cast(Any, _Buffer()), client_id, backlog_done_message=backlog_done_message
        )

    infra._message_producer = functools.wraps(producer)(timed_producer)


def _print_profile(profile: dict) -> None:
    """Print where the page's main thread spent its samples (self time by function), heaviest first."""
    nodes = {n["id"]: n for n in profile["nodes"]}
    deltas = profile.get("timeDeltas", [])
    self_ms: collections.Counter = collections.Counter()
    for sample, delta in zip(profile.get("samples", []), deltas[1:] + [0]):
        frame = nodes[sample]["callFrame"]
        self_ms[f"{frame['functionName'] or '(anonymous)'} {frame['url'][-30:]}:{frame['lineNumber']}"] += (
            delta / 1e3
        )
    total = sum(self_ms.values())
    print(f"  the page's main thread until the verdict: {total:.0f} ms sampled; heaviest self times:")
    for what, ms in self_ms.most_common(25):
        print(f"    {ms:8.1f} ms  {what}")


def _timeline(tab, stamps: _Stamps, cid: int | None, at) -> None:
    """Print the page's and the studio's events for one tab in time order (ms from its navigation)."""
    events: list[tuple[float, str]] = []
    if cid is not None:
        events.append((at(stamps.connect[cid]), "studio: connect callback"))
        events += [(at(w), f"studio: {what} ({q} queued)") for what, w, q in stamps.build.get(cid, [])]
        for kind, when, size, n, kinds in stamps.sent.get(cid, []):
            top = ", ".join(f"{m} {c}" for m, c in kinds.most_common(4))
            events.append(
                (at(when), f"studio: {kind} window sent, {n} messages, {size / 1e3:.1f} kB ({top})")
            )
    for when, n, kinds in tab["batches"]:
        top = ", ".join(f"{m} {c}" for m, c in sorted(kinds.items(), key=lambda kv: -kv[1])[:4])
        events.append((when, f"page: batch of {n} on the main thread ({top})"))
    events += [(start, f"page: long task {dur:.0f} ms") for start, dur in tab["long"]]
    frames = tab["frames"]
    events += [
        (b, f"page: frame after a {b - a:.0f} ms gap") for a, b in itertools.pairwise(frames) if b - a > 50
    ]
    if frames:
        events.append((frames[0], "page: first animation frame"))
    events += [(tab["connected"] or float("nan"), "page: websocket connected")]
    events += [(tab["hull"], "page: hull in the scene"), (tab["verdict"], "page: verdict in the DOM")]
    events += [(tab["painted"], "page: verdict painted")]
    for when, what in sorted(
        e for e in events if e[0] == e[0] and e[0] <= max(tab["verdict"], tab["painted"]) + 300
    ):
        print(f"    {when:8.1f}  {what}")


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--tabs", type=int, default=6, help="fresh tabs, opened one after another")
    parser.add_argument("--parts", action="store_true", help="time each panel of the build too")
    parser.add_argument("--timeline", action="store_true", help="print the last tab's events in order")
    parser.add_argument("--profile", action="store_true", help="the last tab's CPU profile until its verdict")
    args = parser.parse_args()
    print(f"machine: {load_average()}")
    studio, server, url = serve_default_studio()
    stamps = _Stamps()
    _instrument(studio, stamps, parts=args.parts)
    if not studio.sim_ready.wait(timeout=900.0):
        print("the simulator was not ready within 15 min")
    studio.sim_pause()
    rows: dict[str, list[float]] = collections.defaultdict(list)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=shutil.which("chromium") or "/usr/bin/chromium", args=CHROMIUM_ARGS
        )
        first = browser.new_page(viewport={"width": 1280, "height": 800})
        first.goto(url)
        first.wait_for_function("() => !document.body.innerText.includes('Connecting')", timeout=120_000)
        first.wait_for_function(
            "() => [...document.querySelectorAll('.auv-verdict')].some((e) => e.textContent.trim())",
            timeout=120_000,
        )
        for k in range(args.tabs):
            context = browser.new_context(viewport={"width": 1280, "height": 800})
            context.add_init_script(PROBE)
            page = context.new_page()
            known = set(stamps.connect)
            cdp = None
            if args.profile and k == args.tabs - 1:
                cdp = context.new_cdp_session(page)
                cdp.send("Profiler.enable")
                cdp.send("Profiler.setSamplingInterval", {"interval": 500})
                cdp.send("Profiler.start")
            t0 = time.time()
            page.goto(url)
            page.wait_for_function(
                "() => window.__tab && window.__tab.verdict !== null", polling=10, timeout=120_000
            )
            total = 1e3 * (time.time() - t0)  # as benchmarks/ui_latency.py times it: the driver sees the text
            if cdp is not None:
                _print_profile(cdp.send("Profiler.stop")["profile"])
            page.wait_for_function("() => window.__tab.hull !== null", polling=10, timeout=120_000)
            page.wait_for_function("() => window.__tab.painted !== null", polling=10, timeout=120_000)
            # The build's end and its windows: wait on the studio's own stamps, not on a sleep.
            new = [c for c in stamps.connect if c not in known]
            deadline = time.time() + 60
            while (
                new
                and not any(m[0] == "end" for m in stamps.build.get(new[0], []))
                and time.time() < deadline
            ):
                page.wait_for_timeout(20)
            seen = page.evaluate(FRESH_TAB_READ)
            origin = seen["origin"]
            tab = seen["t"]

            def at(s: float, origin=origin) -> float:
                return 1e3 * s - origin

            rows["until verdict (driver)"].append(total)
            rows["page: html"].append(seen["html"])
            rows["page: scripts (DOMContentLoaded)"].append(seen["dom"])
            rows["page: websocket connected"].append(tab["connected"] or float("nan"))
            if new:
                cid = new[0]
                rows["studio: connect callback"].append(at(stamps.connect[cid]))
                rows["(span) connect callback → verdict in the DOM"].append(
                    tab["verdict"] - at(stamps.connect[cid])
                )
                marks = stamps.build.get(cid, [])
                start = marks[0][2] if marks else 0
                for what, when, queued in marks:
                    rows[f"studio: {what}"].append(at(when))
                    rows[f"studio: {what} (messages queued)"].append(queued - start)
                sent = stamps.sent.get(cid, [])
                for kind in ("tab", "scene"):
                    mine = [s for s in sent if s[0] == kind]
                    if mine:
                        rows[f"studio: first {kind} window sent"].append(at(mine[0][1]))
                        before = [s for s in mine if at(s[1]) <= tab["verdict"]]
                        rows[f"studio: {kind} windows sent before the verdict showed"].append(len(before))
                        rows[f"studio: {kind} kB sent before the verdict showed"].append(
                            sum(s[2] for s in before) / 1e3
                        )
                        rows[f"studio: {kind} messages sent before the verdict showed"].append(
                            sum(s[3] for s in before)
                        )
                        rows[f"studio: last {kind} window sent (by the verdict)"].append(
                            at(before[-1][1]) if before else float("nan")
                        )
                if k == args.tabs - 1:
                    kinds: collections.Counter = collections.Counter()
                    for s in sent:
                        if at(s[1]) <= tab["verdict"]:
                            kinds.update({f"{s[0]}:{n}": c for n, c in s[4].items()})
                    print("  messages sent before the last tab's verdict showed, by buffer and kind:")
                    print("   ", ", ".join(f"{n} {c}" for n, c in kinds.most_common()))
            batches = tab["batches"]
            if batches:
                rows["page: first batch on the main thread"].append(batches[0][0])
                before = [b for b in batches if b[0] <= tab["verdict"]]
                rows["page: batches before the verdict"].append(len(before))
                rows["page: messages before the verdict"].append(sum(b[1] for b in before))
                rows["page: last batch before the verdict"].append(before[-1][0] if before else float("nan"))
            rows["page: first frame with the hull"].append(tab["hull"])
            if args.timeline and k == args.tabs - 1:
                _timeline(tab, stamps, new[0] if new else None, at)
            rows["page: verdict in the DOM"].append(tab["verdict"])
            rows["page: verdict painted (first task after its frame)"].append(tab["painted"])
            context.close()
        browser.close()
    print(
        f"{args.tabs} fresh tabs (median; ms from the navigation's start unless a count), {load_average()}:"
    )
    for what, values in sorted(
        rows.items(),
        key=lambda kv: median_measured(kv[1]) if "(" not in kv[0] and "before" not in kv[0] else 1e9,
    ):
        print(f"  {what:60s} {median_measured(values):8.1f}   (min {min(values):.1f}, max {max(values):.1f})")
    studio.close()
    server.stop()


if __name__ == "__main__":
    main()

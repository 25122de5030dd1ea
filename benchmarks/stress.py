"""Stress the studio: N websocket tabs dragging thrusters and pressing Undo/Redo for a fixed time.

Usage: python benchmarks/stress.py [--clients 10] [--seconds 30] [--pace-hz 20] [--cold] [--play]
                                  [--in-process] [--dump-stalls FOLDER]
       python benchmarks/stress.py --clients 4 --cold --play --seconds 600   (the 10-minute soak, cold cache)

Starts ``auv-studio serve`` in its own process on a copy of the default vehicle (its own home folder),
connects N raw websocket tabs that speak viser's protocol, and has each drag a random thruster along a
short path (gizmo updates at ``--pace-hz``, 0 = back to back), release it, and now and then press Undo
or Redo. Then it waits for quiet and prints:

- crashes: whether the server process is still alive and a fresh tab still gets the scene (must be 0);
- consistency: whether every tab's gizmo (on its own selected thruster) sits where the saved design has it;
- edit latency: release sent → the tab sees its answer: the gizmo put elsewhere than where it let go, or
  the status line's answer (``release_answer``; p50, p99, max);
- stalls: releases answered later than ``STALL_S`` (2 s) or not at all (within 5 s), and when they came;
- benchmark client errors (a pick the studio did not answer within 5 s, a client thread that died): these
  are reported, and the tab carries on; they are not counted as stalls;
- server memory (RSS) before and after, and sampled every ``RSS_EVERY_S`` during the run; the server's CPU;
- the load average at start and end (figures taken on a loaded machine say so).

``--dump-stalls FOLDER`` writes a ``py-spy dump`` of the server's threads whenever a release has waited 2 s
(needs ``py-spy`` on PATH): what the server was doing during each stall.

Each tab runs in its own process (a raw client decodes every message the studio sends it, the live
run's plots included; with all tabs in one process, as ``--in-process`` still does, a tab whose decoding
fell behind counted its own backlog as the studio's latency). Each release's latency is split into whose
time it was (printed as medians, and for each stall): to the studio (sent → the studio's event loop read
it, from the studio's opt-in release trace, ``studio.ui.release_trace``), in the studio (→ the answer
handed to the websocket: viser's stamp on the window carrying it), and back to the tab: on the wire (→
this client's socket reader had it), queued in the client (→ its drain thread got it) and decoding (→
handled). All are ``time.perf_counter()``, one clock for every process on Linux.

``--cold`` gives the server a fresh, empty numba cache (``NUMBA_CACHE_DIR``), as on a fresh install: the
simulator then compiles while the tabs work; ``--play`` presses Play as the tabs start.
"""

from __future__ import annotations

import argparse
import dataclasses
import multiprocessing as mp
import os
import queue
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from viser import _messages as messages

from benchmarks._common import load_average
from studio.io.design_yaml import load_design
from studio.io.presets import preset_path
from studio.ui.release_trace import TRACE_ENV, read_answers, read_trace
from studio.ui.text import md_text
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
    """One drag release: when it was sent (s into the run), which tab, and how long until the tab saw its
    answer (``release_answer``; s; None: not within ``ANSWER_S``)."""

    at_s: float
    tab: int
    latency_s: float | None
    refused: bool = False
    """The studio answered with a refusal in the status line (the gizmo stays where it was)."""
    gizmo: str = ""
    owner: str = ""
    sent_s: float = 0.0
    """``time.perf_counter()`` as the release was sent (one clock for every process on Linux)."""
    answer: AnswerTimes | None = None
    """When the answer went out and came in (None: unanswered)."""
    echo_s: float | None = None
    """Release → the first position the studio sent for the gizmo, moved or not (s; None: none came)."""
    echo_unmoved: bool = False
    """That first position was where the tab let the gizmo go (so it could not tell an answer by it)."""


@dataclass(frozen=True)
class AnswerTimes:
    """The way back of one release's answer, in ``time.perf_counter()`` s: the server's stamp on the window
    carrying it (as viser handed it to the websocket), when websockets' reader thread in this client took
    the window off the socket, when the tab's drain thread got it, and when the tab had decoded it and
    its hook saw the answer."""

    server_s: float | None
    socket_s: float | None
    got_s: float
    handled_s: float


@dataclass(frozen=True)
class Shares:
    """A release's latency split (s): to the studio (sent → its event loop read it), in the studio (→ the
    answer handed to the websocket), on the wire (→ this client's socket reader had it), queued in this
    client (→ its drain thread got it) and decoding (→ handled). None where a time is missing."""

    to_studio_s: float | None
    studio_s: float | None
    wire_s: float | None
    queued_s: float | None
    decode_s: float | None

    @property
    def back_s(self) -> float | None:
        """Answer handed to the websocket → handled by the tab (wire + queued + decoding)."""
        parts = (self.wire_s, self.queued_s, self.decode_s)
        return None if any(p is None for p in parts) else sum(p for p in parts if p is not None)


def shares(release: Release, arrived_s: float | None) -> Shares:
    """Split ``release``'s latency at the studio's arrival time (``arrived_s``, from the release trace)
    and its answer's times."""
    a = release.answer
    to_studio = None if arrived_s is None else arrived_s - release.sent_s
    if a is None:
        return Shares(to_studio, None, None, None, None)
    studio = None if arrived_s is None or a.server_s is None else a.server_s - arrived_s
    wire = None if a.server_s is None or a.socket_s is None else a.socket_s - a.server_s
    queued = None if a.socket_s is None else a.got_s - a.socket_s
    return Shares(to_studio, studio, wire, queued, a.handled_s - a.got_s)


def arrivals(
    releases: list[Release], trace: list[tuple[float, int, str, str]]
) -> list[tuple[float, int] | None]:
    """For each release, when the studio's event loop read it and from which of its clients (the first
    trace line for its gizmo and owner at or after it was sent, each line used once); None when the
    trace has no such line."""
    lines: dict[tuple[str, str], list[tuple[float, int]]] = {}
    for at_s, client, owner, name in trace:
        lines.setdefault((owner, name), []).append((at_s, client))
    used: dict[tuple[str, str], int] = {}
    found: dict[int, tuple[float, int] | None] = {}
    for k in sorted(range(len(releases)), key=lambda k: releases[k].sent_s):
        r = releases[k]
        key = (r.owner.replace(" ", "_"), r.gizmo)
        rows = lines.get(key, [])
        i = used.get(key, 0)
        while i < len(rows) and rows[i][0] < r.sent_s:
            i += 1
        found[k] = rows[i] if i < len(rows) else None
        used[key] = i + 1 if i < len(rows) else i
    return [found[k] for k in range(len(releases))]


def studio_answers(
    releases: list[Release],
    arrived: list[tuple[float, int] | None],
    answers: list[tuple[float, int, bool]],
) -> list[tuple[float, bool] | None]:
    """For each release, when the studio answered it (the first answer to its client at or after the
    release arrived, each used once; s after it was sent) and whether that changed the design; None when
    the trace has none."""
    by_client: dict[int, list[tuple[float, bool]]] = {}
    for at_s, client, changed in answers:
        by_client.setdefault(client, []).append((at_s, changed))
    used: dict[int, int] = {}
    found: dict[int, tuple[float, bool] | None] = {}
    for k in sorted(range(len(releases)), key=lambda k: releases[k].sent_s):
        row = arrived[k]
        if row is None:
            found[k] = None
            continue
        at_s, client = row
        rows = by_client.get(client, [])
        i = used.get(client, 0)
        while i < len(rows) and rows[i][0] < at_s:
            i += 1
        found[k] = (rows[i][0] - releases[k].sent_s, rows[i][1]) if i < len(rows) else None
        used[client] = i + 1 if i < len(rows) else i
    return [found[k] for k in range(len(releases))]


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


class _StampedFrames:
    """Stands in for the queue of received frames in websockets' sync client (``Assembler.frames``),
    noting when its socket reader thread put each frame; ``last_put_s`` is the stamp of the frame got
    last (only the client's drain thread gets frames)."""

    def __init__(self, pending: list) -> None:
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        for frame in pending:  # frames already read before the stamps began
            self._queue.put((None, frame))
        self.last_put_s: float | None = None

    def put(self, frame) -> None:
        self._queue.put((time.perf_counter(), frame))

    def get(self, block: bool = True, timeout: float | None = None):
        at_s, frame = self._queue.get(block, timeout)
        self.last_put_s = at_s
        return frame

    def qsize(self) -> int:
        return self._queue.qsize()


class TimedClient(ViserClient):
    """A decoding ``ViserClient`` that also knows when each window left the socket (``_StampedFrames``)."""

    frames: _StampedFrames | None = None

    def _run(self) -> None:
        # In the drain thread, before its first get: the frames queue is swapped while nothing waits on it.
        assembler = self.connection.recv_messages
        with assembler.mutex:
            pending = []
            try:
                while True:
                    pending.append(assembler.frames.get(block=False))
            except queue.Empty:
                pass
            self.frames = _StampedFrames(pending)
            assembler.frames = self.frames  # pyright: ignore[reportAttributeAccessIssue]
        super()._run()

    def answer_times(self) -> AnswerTimes:
        """The times of the window being handled now (call from ``on_message``)."""
        return AnswerTimes(
            self.window_server_s,
            self.frames.last_put_s if self.frames is not None else None,
            self.window_got_s,
            time.perf_counter(),
        )


def tab_loop(
    index: int,
    tab: TimedClient,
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
        times: list[AnswerTimes] = []
        let_go = tuple(float(v) for v in end)  # where the tab's gizmo stands once it lets go
        said: list[str] = []
        echoes: list[tuple[float, bool]] = []

        def hook(m, gizmo=gizmo, let_go=let_go, seen=seen, name=name, said=said, times=times, echoes=echoes):
            if m.get("type") == "SetPositionMessage" and m.get("name") == gizmo and not echoes:
                # The first position for this gizmo, whether or not it moved it from where the tab let go.
                echoes.append((time.perf_counter(), _near(m.get("position"), let_go)))
            answer = release_answer(m, gizmo, name, let_go)
            if answer is None:
                return
            if answer != "gizmo":
                said.append(answer)
            if not seen.is_set():
                times.append(tab.answer_times())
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
                gizmo=gizmo,
                owner=owner,
                sent_s=sent,
                answer=times[0] if answered and times else None,
                echo_s=echoes[0][0] - sent if echoes else None,
                echo_unmoved=bool(echoes) and echoes[0][1],
            )
        )
        tab.on_message = None


def _near(position, point, atol_m: float = 1e-6) -> bool:
    """Whether ``position`` (a decoded message's) is ``point`` (m), to ``atol_m``."""
    return position is not None and len(position) == 3 and np.allclose(position, point, atol=atol_m)


def release_answer(message: dict, gizmo: str, name: str, let_go_m) -> str | None:
    """What in ``message`` (decoded) answers the release of thruster ``name``'s ``gizmo``, as the tab sees
    it: ``"gizmo"`` when it puts the gizmo elsewhere than where the tab let it go (``let_go_m``), the status
    text when it sets the status line to a release's answer — ``dragged NAME to …``, ``dragged NAME:
    nothing changed …`` or ``**Not applied:** …`` — and None otherwise.

    The status line is a Markdown element, whose text viser 1.1.1 sends as ``_markdown`` and only when it
    changed: the answer must be a text the line did not show. Before the answer said where the drag landed
    (``studio.ui.drag_said``) two releases of one thruster in a row both said ``dragged NAME``: the second
    sent nothing, and with the gizmo already where the tab let go it counted as a stall the studio had
    answered in 107 ms."""
    if message.get("type") == "SetPositionMessage":
        if message.get("name") == gizmo and not _near(message.get("position"), let_go_m):
            return "gizmo"
        return None
    if message.get("type") != "GuiUpdateMessage":
        return None
    text = (message.get("updates") or {}).get("_markdown")
    if not isinstance(text, str):
        return None
    named = f"dragged {md_text(name)}"
    if text.startswith(("**Not applied:**", f"{named} to ", f"{named}: ")):
        return text
    return None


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


def tabs_consistent(tabs: Sequence[ViserClient], design_file: Path) -> bool:
    """Whether each tab's gizmo (on its selected thruster) sits where the saved design has the thruster."""
    try:
        saved = {t.name: np.array(t.position_m) for t in load_design(design_file).thrusters}
    except Exception:  # noqa: BLE001 - being replaced
        return False
    for tab in tabs:
        gizmos = [m for m in tab.find("TransformControlsMessage") if m["name"].startswith("/vehicle/drag/")]
        for g in gizmos:
            name = g["name"].rsplit("/", 1)[-1]
            m = tab.latest.get(("SetPositionMessage", g["name"]))
            where = (m or {}).get("position") or (g.get("props") or {}).get("position")
            if name in saved and (where is None or not np.allclose(where, saved[name], atol=1e-5)):
                return False
    return True


class _DumpRequests:
    """A client process's stand-in for the ``StallDumper``: asks the benchmark's process to dump."""

    def __init__(self, requests) -> None:
        self.requests = requests

    def stalled(self, label: str) -> None:
        self.requests.put(label)


@dataclass(frozen=True)
class ClientJob:
    """What one client process needs: its tab's index, the studio, the drag, and the shared signals."""

    index: int
    ws_url: str
    design_file: Path
    names: list[str]
    start: dict
    pace_s: float
    play: bool


def client_process(job: ClientJob, ready, go, stop, t0, live_from, dumps, results) -> None:
    """One tab in its own process (``--processes``): connect, report ready, wait for ``go``, drag until
    ``stop``, then put (index, releases, errors, consistent, CPU s) on ``results``. Its decoding, its
    waits and its GIL are its own, so a tab that falls behind delays only itself."""
    errors: list[str] = []
    releases: list[Release] = []
    tab = TimedClient(job.ws_url, decode=True)
    try:
        if not wait_for(lambda: tab.gui_uuid("GuiButtonGroupMessage", "edit") is not None, timeout_s=300):
            errors.append(f"tab {job.index}: no GUI within 300 s")
        ready.put(job.index)
        go.wait()
        own0 = time.process_time()
        if job.index == 0 and job.play:
            press_play(tab)

            def watch() -> None:
                while not stop.is_set():
                    if _running(tab):
                        live_from.value = time.perf_counter() - t0.value
                        return
                    stop.wait(0.5)

            threading.Thread(target=watch, daemon=True).start()
        _reported(
            errors,
            job.index,
            tab_loop,
            job.index,
            tab,
            job.names,
            job.start,
            stop,
            job.pace_s,
            t0.value,
            releases,
            errors,
            _DumpRequests(dumps),
        )
        own = time.process_time() - own0
        ok = wait_for(lambda: tabs_consistent([tab], job.design_file), timeout_s=30)
        results.put((job.index, [dataclasses.asdict(r) for r in releases], errors, ok, own))
    finally:
        tab.close()


def _release_from(d: dict) -> Release:
    answer = d.pop("answer")
    return Release(**d, answer=AnswerTimes(**answer) if answer is not None else None)


def run_in_processes(args, served: ServedStudio, design_file: Path, names, start, pace, dumper):
    """The tabs, one process each; returns (t0, releases, errors, consistent, clients' CPU s, live_from_s,
    samples of the server's memory)."""
    ctx = mp.get_context("spawn")
    ready, dumps, results = ctx.Queue(), ctx.Queue(), ctx.Queue()
    go, stop = ctx.Event(), ctx.Event()
    t0 = ctx.Value("d", 0.0)
    live_from = ctx.Value("d", -1.0)
    procs = [
        ctx.Process(
            target=client_process,
            args=(
                ClientJob(i, served.ws_url, design_file, names, start, pace, args.play),
                ready,
                go,
                stop,
                t0,
                live_from,
                dumps,
                results,
            ),
            daemon=True,
        )
        for i in range(args.clients)
    ]
    for proc in procs:
        proc.start()
    for _ in procs:
        ready.get(timeout=600)

    def serve_dumps() -> None:
        while True:
            label = dumps.get()
            if label is None:
                return
            threading.Thread(target=dumper.stalled, args=(label,), daemon=True).start()

    threading.Thread(target=serve_dumps, daemon=True).start()
    t0.value = time.perf_counter()
    go.set()
    samples = sample_memory(served.process.pid, t0.value, args.seconds)
    stop.set()
    got = [results.get(timeout=120) for _ in procs]
    dumps.put(None)
    for proc in procs:
        proc.join(timeout=30)
    releases = [_release_from(d) for _, rs, _, _, _ in sorted(got, key=lambda g: g[0]) for d in rs]
    errors = [e for _, _, es, _, _ in got for e in es]
    ok = all(g[3] for g in got)
    own = sum(g[4] for g in got)
    return t0.value, releases, errors, ok, own, (live_from.value if live_from.value >= 0 else None), samples


def sample_memory(pid: int, t0: float, seconds: float, tab: ViserClient | None = None, live=None):
    """Sample the server's RSS every ``RSS_EVERY_S`` until ``seconds`` after ``t0``; with ``tab``, note in
    ``live`` (a one-element list) when its Simulate status first shows a moving run."""
    samples: list[tuple[float, float]] = []
    next_sample_s = 0.0
    while (elapsed_s := time.perf_counter() - t0) < seconds:
        if elapsed_s >= next_sample_s:
            samples.append((elapsed_s, rss_mb(pid)))
            next_sample_s += RSS_EVERY_S
        if tab is not None and live is not None and live[0] is None and _running(tab):
            live[0] = elapsed_s
        time.sleep(min(0.5, max(0.0, seconds - elapsed_s)))
    return samples


def run_in_process(args, served: ServedStudio, design_file: Path, names, start, pace, dumper):
    """The tabs as threads of this one process (``--in-process``: how the benchmark measured before;
    every tab's decoding shares this process's GIL); returns what ``run_in_processes`` does."""
    tabs = [TimedClient(served.ws_url, decode=True) for _ in range(args.clients)]
    for tab in tabs:
        wait_for(lambda tab=tab: tab.gui_uuid("GuiButtonGroupMessage", "edit") is not None, timeout_s=300)
    own0 = time.process_time()
    stop = threading.Event()
    releases: list[Release] = []
    client_errors: list[str] = []
    if args.play:
        press_play(tabs[0])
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
    live: list[float | None] = [None]
    samples = sample_memory(served.process.pid, t0, args.seconds, tabs[0] if args.play else None, live)
    stop.set()
    for w in workers:
        w.join(timeout=30)
    own = time.process_time() - own0
    ok = wait_for(lambda: tabs_consistent(tabs, design_file), timeout_s=30)
    for tab in tabs:
        tab.close()
    return t0, releases, client_errors, ok, own, live[0], samples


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
        "--in-process",
        action="store_true",
        help="run every tab as a thread of this one process (as before; a tab's backlog then counts as "
        "the studio's latency) instead of one process per tab",
    )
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
    trace_file = root / "releases.trace"
    env = {TRACE_ENV: str(trace_file)}
    if args.cold:
        env["NUMBA_CACHE_DIR"] = str(root / "numba-cache")
    served = ServedStudio(design_file, root / "home", timeout_s=600.0, env=env)
    try:
        if args.dump_stalls is not None:
            args.dump_stalls.mkdir(parents=True, exist_ok=True)
        dumper = StallDumper(served.process.pid, args.dump_stalls)
        base = load_design(design_file)
        names = list(base.thruster_names)
        start = {t.name: t.position_m for t in base.thrusters}
        pace = 1.0 / args.pace_hz if args.pace_hz > 0 else 0.0
        rss0 = rss_mb(served.process.pid)
        cpu0 = cpu_s(served.process.pid)
        run = run_in_process if args.in_process else run_in_processes
        t0, releases, client_errors, ok, own_run, live_from_s, samples = run(
            args, served, design_file, names, start, pace, dumper
        )
        elapsed = time.perf_counter() - t0
        cpu_run = cpu_s(served.process.pid) - cpu0
        compile_cpu = children_cpu_s(served.process.pid)
        alive = served.alive()
        fresh = ViserClient(served.ws_url) if alive else None
        answered = fresh is not None and wait_for(lambda: fresh.received_bytes > 20_000, timeout_s=30)
        rss1 = rss_mb(served.process.pid) if alive else float("nan")
        report(args, elapsed, releases, client_errors, samples, alive, answered, ok, rss0, rss1, dumper)
        report_shares(releases, read_trace(trace_file), read_answers(trace_file))
        print(
            f"server CPU during the run: {cpu_run:.0f} s ({100 * cpu_run / elapsed:.0f} % of one core), "
            f"{1e3 * cpu_run / max(1, len(releases)):.0f} ms per release (previews, commits, refreshes, "
            "reports, the live run and the websocket together; the warm-up's compile process not counted)"
        )
        print(
            f"benchmark clients' CPU: {own_run:.0f} s ({100 * own_run / elapsed:.0f} % of one core; "
            + ("all tabs in this one process" if args.in_process else "one process per tab")
            + f"); the warm-up's compile process: {compile_cpu:.0f} s of CPU since the server started"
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
        if fresh is not None:
            fresh.close()
    finally:
        served.stop()
        shutil.rmtree(root, ignore_errors=True)
        print(f"end: {load_average()}")


def press_play(tab: ViserClient) -> None:
    """Press Play in ``tab`` once its Simulate panel is there (the tab's panels come after its Undo button:
    pressed at once, Play could find no button and the run never started)."""
    if not wait_for(lambda: tab.gui_uuid("GuiButtonGroupMessage", "run") is not None, timeout_s=300):
        raise TimeoutError("no Play button within 300 s")
    run = tab.gui_uuid("GuiButtonGroupMessage", "run")
    assert run is not None
    tab.send(messages.GuiUpdateMessage(uuid=run, updates={"value": "Play"}))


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


def _ms(value: float | None) -> str:
    return "?" if value is None else f"{1e3 * value:.0f}"


def report_shares(
    releases: list[Release], trace: list[tuple[float, int, str, str]], answers: list[tuple[float, int, bool]]
) -> None:
    """Print whose time each release's latency was: the medians over all releases, and each stall's own
    split (to the studio, in the studio, back to the tab: wire, queued in the client, decoding), and the
    stalls by the studio's own account (its answer later than ``STALL_S``)."""
    arrived = arrivals(releases, trace)
    split = [shares(r, a[0] if a is not None else None) for r, a in zip(releases, arrived)]
    answered = studio_answers(releases, arrived, answers)
    print(
        f"release trace: {len(trace)} releases read by the studio, {sum(a is not None for a in arrived)} of "
        f"{len(releases)} sent matched; {sum(a is not None for a in answered)} answers matched"
    )
    stalled_at = sorted(
        (r for r, a in zip(releases, answered) if a is None or a[0] > STALL_S), key=lambda r: r.at_s
    )
    unseen = [
        r
        for r, a in zip(releases, answered)
        if a is not None and a[0] <= STALL_S and (r.latency_s is None or r.latency_s > STALL_S)
    ]
    print(
        f"  releases whose status line the studio set later than {STALL_S:g} s after they were sent, or never "
        f"(its own trace; the status line is the last of its answer, after every tab is refreshed, so the "
        f"gizmo's new position may have come before): {len(stalled_at)}"
        + (f"  (at {', '.join(f'{r.at_s:.0f} s' for r in stalled_at[:20])})" if stalled_at else "")
    )
    print(
        f"  releases the studio answered within {STALL_S:g} s that the tab could not tell for {STALL_S:g} s "
        f"(nothing it sees changed: the gizmo back where it was, the same status text): {len(unseen)}"
    )

    def median(values: list[float | None]) -> str:
        got = [v for v in values if v is not None]
        return _ms(statistics.median(got)) if got else "?"

    print(
        "  median shares (ms): to the studio "
        + median([s.to_studio_s for s in split])
        + ", in the studio "
        + median([s.studio_s for s in split])
        + ", back to the tab "
        + median([s.back_s for s in split])
        + " (wire "
        + median([s.wire_s for s in split])
        + ", queued in the client "
        + median([s.queued_s for s in split])
        + ", decoding "
        + median([s.decode_s for s in split])
        + ")"
    )
    stalled = [(r, s) for r, s in zip(releases, split) if r.latency_s is None or r.latency_s > STALL_S]
    answer_of = {id(r): a for r, a in zip(releases, answered)}
    for r, s in sorted(stalled, key=lambda rs: rs[0].at_s)[:20]:
        total = "unanswered" if r.latency_s is None else f"{_ms(r.latency_s)} ms"
        a = answer_of[id(r)]
        studio = (
            "the studio's answer not in its trace"
            if a is None
            else f"the studio set its status line after {_ms(a[0])} ms"
            + ("" if a[1] else ", changing nothing")
        )
        print(
            f"  stall at {r.at_s:.0f} s, tab {r.tab}: {total} = to the studio {_ms(s.to_studio_s)} + in the "
            f"studio {_ms(s.studio_s)} + back to the tab {_ms(s.back_s)} (wire {_ms(s.wire_s)}, queued in "
            f"the client {_ms(s.queued_s)}, decoding {_ms(s.decode_s)}) ms; the first position for its gizmo "
            + (
                "never came"
                if r.echo_s is None
                else f"came after {_ms(r.echo_s)} ms"
                + (" (where the gizmo already was)" if r.echo_unmoved else "")
            )
            + f"; {studio}"
        )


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
            f"edit latency (release → its answer at the tab): p50 {statistics.median(lat):.0f} ms, "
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

"""Have the live simulator compiled before anyone presses Play, without stalling the studio meanwhile.

On a cold numba cache (a fresh install, or after an edit of a compiled module) the closed-loop kernels
take 30–60 s of CPU to compile the first time they run. Compiled inside the studio that time is spent
holding the GIL and, worse, inside whatever lock the caller holds. So the studio starts a
``SimulatorWarmup`` at once: it runs ``python -m studio.ui.warmup`` in a child process, which runs a
``LiveSimulation`` through every drive mode (``exercise``) and so writes every kernel to numba's on-disk
cache (``cache=True``), while the studio's own process keeps answering its tabs; then it runs the same
exercise in the studio's process, on a background thread and a simulation of its own (no lock anyone
else waits on), which now only loads the cached kernels (~0.1 s). Only then is it ``ready``. A cache
already warm for these sources (``studio._numba_cache.warm_stamp``) skips the child. If the child fails
(no writable cache), the in-process exercise compiles instead — slower, still off every lock.

The child reports each part it finished on stdout (``part K of N``), which ``progress`` turns into the
words the page shows, and at the end the CPU time it took, which the studio logs.

The compile is big (97 s of CPU on this machine, quiet, for the closed loop, its allocators and the
integrators; ~86 s under load since every kernel compiles in one type variant, ``benchmarks/compile.py``)
and, in a busy studio, gets only what the studio and its tabs leave of the CPU. So ``auv-studio serve`` starts
it first of all (``prestart``, before the studio imports and analyses anything: the studio's own start-up
compile of the analysis kernels runs beside it, on the other core), the studio's drag previews take at
most half a core (``studio.ui.drag_queue.PREVIEW_SHARE``), and a child that hangs is killed after
``CHILD_HANG_S`` without using any CPU (the in-process exercise then compiles, off every lock). Its error output goes to the
studio's log when it fails.
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from typing import IO, TYPE_CHECKING

import numpy as np

from studio._numba_cache import is_warm, mark_warm

if TYPE_CHECKING:  # imported lazily: ``prestart`` runs before the studio imports its physics
    from studio.vehicle.analysis import Analysis

__all__ = ["CHILD_COMMAND", "PARTS", "SimulatorWarmup", "exercise", "prestart"]

log = logging.getLogger(__name__)

#: What the exercise runs, in order (each a drive the studio can ask for).
PARTS = ("hold attitude", "open loop", "pose target", "ideal thrust", "water current")
#: A compile process that used no CPU for this long is hung: the studio stops it and compiles in-process
#: (s). Not a bound on its time: on a busy machine a compile that gets 5 % of a core takes half an hour.
CHILD_HANG_S = 120.0
#: The compile process: this module run as a script (``main``).
CHILD_COMMAND = (sys.executable, "-m", "studio.ui.warmup")
#: The last lines of a failed child's error output that go to the studio's log.
ERROR_LINES = 20


class _Child:
    """A running compile process and the file its error output goes to."""

    def __init__(self, command: tuple[str, ...]) -> None:
        self.started_s = time.monotonic()
        # Closed by the warm-up once the child has ended (its tail is logged first, on a failure).
        self.errors: IO[bytes] = tempfile.TemporaryFile()  # noqa: SIM115
        self.process = subprocess.Popen(
            list(command),
            stdout=subprocess.PIPE,
            stderr=self.errors,
            stdin=subprocess.DEVNULL,
            text=True,
            env=dict(os.environ, PYTHONUNBUFFERED="1"),
        )

    def error_tail(self) -> str:
        """The last ``ERROR_LINES`` lines the child wrote to its error output."""
        self.errors.seek(0)
        lines = self.errors.read().decode(errors="replace").splitlines()
        return "\n".join(lines[-ERROR_LINES:])


_prestarted: _Child | None = None
_prestart_lock = threading.Lock()


def prestart() -> bool:
    """Start the compile process now, if the cache is not warm for these sources, for the next
    ``SimulatorWarmup`` to adopt; return whether one was started. ``auv-studio serve`` calls it first of all
    (module doc)."""
    global _prestarted
    with _prestart_lock:
        if _prestarted is not None or is_warm():
            return False
        _prestarted = _Child(CHILD_COMMAND)
        return True


def _adopt_prestarted() -> _Child | None:
    """The compile process ``prestart`` started, handed to one warm-up only."""
    global _prestarted
    with _prestart_lock:
        child, _prestarted = _prestarted, None
        return child


def exercise(analysis: Analysis, on_part: Callable[[int], None] | None = None) -> None:
    """Run a ``LiveSimulation`` of ``analysis`` through every drive the studio uses (``PARTS``), so that
    every kernel the live run calls is compiled (or loaded from the cache); call ``on_part(k)`` after
    part k (1-based)."""
    from studio.ui.live import LiveSimulation

    sim = LiveSimulation(analysis)
    push = np.array([5.0, 0.0, 0.0, 0.0, 0.0, 0.5])
    steps: tuple[Callable[[], None], ...] = (
        lambda: sim.drive_wrench(push, hold_attitude=True),
        lambda: sim.drive_wrench(push, hold_attitude=False),
        lambda: sim.track(np.array([0.2, 0.0, 0.1]), np.array([0.0, 0.0, 0.3])),
        lambda: sim.set_ideal_thrust(True),
        lambda: sim.set_current(np.array([0.1, 0.05, 0.0])),
    )
    for k, step in enumerate(steps, start=1):
        step()
        sim.advance(0.05)
        sim.frame()
        if on_part is not None:
            on_part(k)
    sim.reset()


class SimulatorWarmup:
    """Compile the simulator's kernels in the background (see module doc); ``ready`` once done.

    ``on_progress(text)`` is called (from the warm-up thread) with what to show while it works, and
    ``on_ready()`` once, when the kernels are loaded in this process.
    """

    def __init__(
        self,
        analysis: Analysis,
        *,
        on_progress: Callable[[str], None] | None = None,
        on_ready: Callable[[], None] | None = None,
    ) -> None:
        self.analysis = analysis
        self.ready = threading.Event()
        self.parts_done = 0
        self.started_s = time.monotonic()
        self._on_progress = on_progress
        self._on_ready = on_ready
        self._child: _Child | None = None
        #: How the last compile process went: None (none ran), else its exit code and CPU time (s).
        self.child_exit: int | None = None
        self.child_cpu_s: float | None = None
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._run, name="simulator-warmup", daemon=True)

    def start(self) -> None:
        """Start the warm-up thread."""
        self._thread.start()

    @property
    def progress(self) -> str:
        """What the page says while the simulator is being prepared."""
        if self.ready.is_set():
            return "the simulator is ready"
        elapsed = time.monotonic() - self.started_s
        return (
            f"preparing the simulator (first run only, up to a minute on this machine)… "
            f"{self.parts_done} of {len(PARTS)} parts ready, {elapsed:.0f} s so far"
        )

    def wait(self, timeout_s: float | None = None) -> bool:
        """Wait until the simulator is ready; return whether it is."""
        return self.ready.wait(timeout_s)

    def close(self) -> None:
        """Stop the child process, if one still runs (the studio is shutting down)."""
        self._closing.set()
        child = self._child or _adopt_prestarted()
        if child is not None and child.process.poll() is None:
            child.process.kill()

    # -------------------------------------------------------------------------------------------

    def _say(self) -> None:
        if self._on_progress is not None and not self._closing.is_set():
            try:
                self._on_progress(self.progress)
            except Exception:
                log.exception("showing the simulator's progress failed")

    def _run(self) -> None:
        try:
            prestarted = _adopt_prestarted()
            if prestarted is not None or not is_warm():
                self._compile_in_child(prestarted)
            if self._closing.is_set():
                return
            loading_s = time.monotonic()
            exercise(self.analysis)  # loads what the child cached (or compiles, if it could not)
            log.info(
                "the simulator is ready, %.0f s after start (%.1f s loading its kernels in the studio)",
                time.monotonic() - self.started_s,
                time.monotonic() - loading_s,
            )
            mark_warm()
        except Exception:
            log.exception("preparing the simulator failed; the first Play compiles it")
        self.parts_done = len(PARTS)
        self.ready.set()
        if self._on_ready is not None and not self._closing.is_set():
            try:
                self._on_ready()
            except Exception:
                log.exception("the simulator-ready callback failed")

    def _compile_in_child(self, child: _Child | None = None) -> None:
        """Run the compile process (``child``, when ``prestart`` started it) to its end, showing its parts."""
        self._say()
        child = child or _Child(CHILD_COMMAND)
        self._child = child
        ticker = threading.Thread(target=self._tick, args=(child,), daemon=True)
        ticker.start()
        try:
            process = child.process
            assert process.stdout is not None
            for line in process.stdout:
                words = line.split()
                if len(words) == 4 and words[0] == "part" and words[1].isdigit():
                    self.parts_done = int(words[1])
                    self._say()
                elif len(words) == 3 and words[0] == "cpu":
                    self.child_cpu_s = float(words[1])
            code = process.wait()
            process.stdout.close()
            self.child_exit = code
            if self._closing.is_set():
                return
            if code != 0:
                log.warning(
                    "the simulator's compile process exited with %s after %.0f s; compiling in the studio "
                    "instead. Its last words:\n%s",
                    code,
                    time.monotonic() - child.started_s,
                    child.error_tail(),
                )
            else:
                log.info(
                    "the simulator's kernels compiled in %.0f s (%s s of CPU in the compile process)",
                    time.monotonic() - child.started_s,
                    "?" if self.child_cpu_s is None else f"{self.child_cpu_s:.0f}",
                )
        finally:
            child.errors.close()  # also when the studio closes mid-compile (it leaked then)

    def _tick(self, child: _Child) -> None:
        """Refresh the elapsed time on the page every two seconds while the child compiles; kill a child
        that used no CPU for ``CHILD_HANG_S`` (its output then ends, and the in-process exercise
        compiles). Where its CPU time cannot be read (no /proc), it is never killed."""
        last_cpu_s, moved_s = None, time.monotonic()
        while child.process.poll() is None and not self._closing.wait(2.0):
            cpu_s = _cpu_s(child.process.pid)
            if cpu_s is not None and cpu_s != last_cpu_s:
                last_cpu_s, moved_s = cpu_s, time.monotonic()
            elif cpu_s is not None and time.monotonic() - moved_s > CHILD_HANG_S:
                log.warning("the simulator's compile process used no CPU for %.0f s: stopped", CHILD_HANG_S)
                child.process.kill()
                return
            self._say()


def _cpu_s(pid: int) -> float | None:
    """The CPU time process ``pid`` used so far (s; user + system, from /proc), or None where unknown."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def main() -> None:
    """Compile the live simulator's kernels into numba's on-disk cache, reporting each part."""
    from studio.io.presets import load_preset
    from studio.vehicle.analysis import analyze

    parent = os.getppid()

    def orphaned() -> None:  # the studio stopped (even by kill -9): do not compile on for nobody
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=orphaned, daemon=True).start()
    exercise(analyze(load_preset()), lambda k: print(f"part {k} of {len(PARTS)}", flush=True))
    print(f"cpu {time.process_time():.1f} s", flush=True)


if __name__ == "__main__":
    main()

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
words the page shows.
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable

import numpy as np

from studio._numba_cache import is_warm, mark_warm
from studio.vehicle.analysis import Analysis

__all__ = ["PARTS", "SimulatorWarmup", "exercise"]

log = logging.getLogger(__name__)

#: What the exercise runs, in order (each a drive the studio can ask for).
PARTS = ("hold attitude", "open loop", "pose target", "ideal thrust", "water current")
#: How long the child may take before the studio gives up on it and compiles in-process (s).
CHILD_TIMEOUT_S = 600.0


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
        self._child: subprocess.Popen[str] | None = None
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
        child = self._child
        if child is not None and child.poll() is None:
            child.kill()

    # -------------------------------------------------------------------------------------------

    def _say(self) -> None:
        if self._on_progress is not None and not self._closing.is_set():
            try:
                self._on_progress(self.progress)
            except Exception:
                log.exception("showing the simulator's progress failed")

    def _run(self) -> None:
        try:
            if not is_warm():
                self._compile_in_child()
            if self._closing.is_set():
                return
            exercise(self.analysis)  # loads what the child cached (or compiles, if it could not)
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

    def _compile_in_child(self) -> None:
        self._say()
        child = subprocess.Popen(
            [sys.executable, "-m", "studio.ui.warmup"],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
            env=dict(os.environ, PYTHONUNBUFFERED="1"),
        )
        self._child = child
        ticker = threading.Thread(target=self._tick, args=(child,), daemon=True)
        ticker.start()
        assert child.stdout is not None
        for line in child.stdout:
            words = line.split()
            if len(words) == 4 and words[0] == "part" and words[1].isdigit():
                self.parts_done = int(words[1])
                self._say()
        try:
            code = child.wait(timeout=CHILD_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            child.kill()
            code = child.wait()
        child.stdout.close()
        if code != 0 and not self._closing.is_set():
            log.warning(
                "the simulator's compile process exited with %s; compiling in the studio instead", code
            )

    def _tick(self, child: subprocess.Popen[str]) -> None:
        """Refresh the elapsed time on the page every two seconds while the child compiles."""
        while child.poll() is None and not self._closing.wait(2.0):
            self._say()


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


if __name__ == "__main__":
    main()

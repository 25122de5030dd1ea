"""The simulator's compile process (``studio.ui.warmup``): ``prestart`` starts one before the studio is
built and the warm-up adopts it (no second compile); a process that fails has its last words logged; one
that hangs (uses no CPU for ``CHILD_HANG_S``) is stopped; in every case the warm-up ends ready. The
compile process is replaced by a small script here (the real one is ``tests/test_cold_start.py``'s)."""

from __future__ import annotations

import logging
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from studio.io.presets import load_preset
from studio.ui import warmup
from studio.vehicle.analysis import analyze


@pytest.fixture
def cold(tmp_path, monkeypatch) -> Iterator[Path]:
    """A cold cache for ``is_warm`` (a fresh NUMBA_CACHE_DIR) and no compile process left over."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    assert warmup._adopt_prestarted() is None
    yield tmp_path
    left = warmup._adopt_prestarted()
    if left is not None:
        left.process.kill()
        left.process.wait()


def _script(monkeypatch, code: str) -> None:
    monkeypatch.setattr(warmup, "CHILD_COMMAND", (sys.executable, "-c", code))


def test_prestart_starts_one_compile_process_and_the_warmup_adopts_it(cold, monkeypatch) -> None:
    runs = cold / "runs.txt"
    _script(
        monkeypatch,
        f"import os; open({str(runs)!r}, 'a').write(f'{{os.getpid()}}\\n'); "
        "print('part 1 of 5'); print('part 5 of 5'); print('cpu 12.5 s')",
    )
    assert warmup.prestart()
    assert not warmup.prestart()  # one compile process, however often it is asked for
    w = warmup.SimulatorWarmup(analyze(load_preset()))
    w.start()
    assert w.wait(600.0)
    pids = runs.read_text().split()
    assert len(pids) == 1  # the warm-up ran no compile process of its own
    assert w._child is not None and str(w._child.process.pid) == pids[0]
    assert (w.child_exit, w.child_cpu_s) == (0, 12.5)
    assert w.parts_done == len(warmup.PARTS)


def test_a_failed_compile_process_is_logged_with_its_last_words(cold, monkeypatch, caplog) -> None:
    _script(
        monkeypatch, "import sys; print('part 1 of 5'); sys.stderr.write('numba says no\\n'); sys.exit(3)"
    )
    caplog.set_level(logging.WARNING, logger="studio.ui.warmup")
    w = warmup.SimulatorWarmup(analyze(load_preset()))
    w.start()
    assert w.wait(600.0)  # compiled in the studio instead
    assert w.child_exit == 3
    said = caplog.text
    assert "exited with 3" in said and "numba says no" in said


def test_a_hung_compile_process_is_stopped(cold, monkeypatch) -> None:
    # Asleep, it uses no CPU: hung (a slow compile on a busy machine uses some, and is left to finish).
    _script(monkeypatch, "import time; print('part 1 of 5', flush=True); time.sleep(600)")
    monkeypatch.setattr(warmup, "CHILD_HANG_S", 0.0)
    w = warmup.SimulatorWarmup(analyze(load_preset()))
    w.start()
    assert w.wait(600.0)
    assert w.child_exit is not None and w.child_exit < 0  # killed, not finished

"""Run ``auv-studio serve`` in its own process, as a designer does, so a crash is seen as a dead process
rather than taking the test run down with it."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path
from unittest import mock

import studio._numba_cache as numba_cache

__all__ = ["ServedStudio", "analysis_cached"]

_URL = re.compile(r"at http://([^:\s]+):(\d+)")


class ServedStudio:
    """``python -m studio serve --design DESIGN --port 0`` with its own home folder; ``.port`` once up."""

    def __init__(
        self,
        design: Path,
        home: Path,
        *extra: str,
        timeout_s: float = 120.0,
        env: dict[str, str] | None = None,
    ) -> None:
        env = dict(os.environ, AUV_STUDIO_HOME=str(home), PYTHONUNBUFFERED="1", **(env or {}))
        self.design = design
        self.process = subprocess.Popen(
            [sys.executable, "-m", "studio", "serve", "--design", str(design), "--port", "0", *extra],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=env,
        )
        self.output: list[str] = []
        self._up = threading.Event()
        self.port = 0
        threading.Thread(target=self._read, daemon=True).start()
        if not self._up.wait(timeout_s):
            self.stop()
            raise RuntimeError("the studio did not start:\n" + "".join(self.output))

    def _read(self) -> None:
        assert self.process.stdout is not None
        for line in self.process.stdout:
            self.output.append(line)
            match = _URL.search(line)
            if match and not self._up.is_set():
                self.port = int(match.group(2))
                self._up.set()

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    @property
    def ws_url(self) -> str:
        return f"ws://127.0.0.1:{self.port}"

    def alive(self) -> bool:
        return self.process.poll() is None

    def log(self) -> str:
        return "".join(self.output)

    def stop(self) -> int | None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout=10)
        if self.process.stdout is not None:
            self.process.stdout.close()
        return self.process.returncode

    def wait_until(self, predicate, timeout_s: float = 30.0) -> bool:
        """Poll ``predicate()`` until it holds (True) or the process dies / time runs out (False)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if predicate():
                return True
            if not self.alive():
                return False
            time.sleep(0.05)
        return bool(predicate())


#: The compiled modules only the live simulator runs: every ``studio/sim`` module but the allocator, which
#: the analysis uses too (its allocated wrench) and the studio compiles at start.
SIMULATOR_MODULES = tuple(
    Path(p).stem for p in numba_cache._COMPILED if p.startswith("sim/") and p != "sim/allocator.py"
)


def analysis_cached(cache_dir: Path) -> Path:
    """Fill ``cache_dir`` as a ``NUMBA_CACHE_DIR`` holding the analysis kernels but none of the simulator's
    (``SIMULATOR_MODULES``): the cache of a designer who ran ``auv-studio analyze`` before their first ``serve``.

    The kernels are this test process's own (its numba cache, ``studio._numba_cache._cache_folders``),
    after an analysis of the default preset has compiled or loaded them; numba checks each one against its
    source file's stamp, which a copy keeps. The stale-kernel guard's stamp is written for the present
    sources, so the studio keeps them; the simulator's warm stamp is not, so it compiles the simulator in
    its child process from scratch, as on a fresh install. Return ``cache_dir``.
    """
    from studio.io.presets import load_preset
    from studio.vehicle.analysis import analyze

    analyze(load_preset())
    here = numba_cache._cache_folders()
    with mock.patch.dict(os.environ, {"NUMBA_CACHE_DIR": str(cache_dir)}):
        there = numba_cache._cache_folders()
        assert numba_cache.drop_stale_numba_cache()  # a fresh folder: only the stamp is written
        assert not numba_cache.is_warm()
    # ``_cache_folders`` lists one folder per source folder, in the order of ``_COMPILED``.
    for src, dst in zip(here, there, strict=True):
        if not src.is_dir():
            continue
        dst.mkdir(parents=True, exist_ok=True)
        for kernel in list(src.glob("*.nbi")) + list(src.glob("*.nbc")):
            # numba names a kernel's files after its module first (``closed_loop.run-12.py311.nbi``).
            if kernel.name.split(".", 1)[0] not in SIMULATOR_MODULES:
                shutil.copy2(kernel, dst / kernel.name)
    return cache_dir

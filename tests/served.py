"""Run ``auv-studio serve`` in its own process, as a designer does, so a crash is seen as a dead process
rather than taking the test run down with it."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

__all__ = ["ServedStudio"]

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

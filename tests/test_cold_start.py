"""A cold numba cache (a fresh install, an edited kernel) no longer freezes the studio: the simulator is
compiled in the background at start, edits made right after Play reach the verdict at once, and SIGTERM
stops the server while it compiles. ``auv-studio serve`` in its own process with a fresh, empty
NUMBA_CACHE_DIR, as issue 23 asks (the browser test of the same start, tests/browser/test_cold_start_page.py,
starts on a cache holding the analysis kernels only, to spend the suite's time once)."""

from __future__ import annotations

import shutil
import signal
import subprocess
import threading
import time

import numpy as np

from studio.io.design_yaml import load_design
from studio.io.presets import preset_path

from .served import ServedStudio
from .viser_client import ViserClient, wait_for

#: A freeze, not a speed: an edit's verdict later than this after Play means it waited on the compile.
EDIT_BOUND_S = 2.0
#: SIGTERM is honoured within 0.8 s by design; this bound only leaves room for a loaded machine.
STOP_BOUND_S = 5.0


def _contents(tab: ViserClient) -> list[str]:
    """Every markdown/html text the server has sent the tab (creations and updates), newest last."""
    seen: list[str] = []
    lock = threading.Lock()

    def hook(m: dict) -> None:
        for fields in (m.get("updates") or {}, m.get("props") or {}):
            for key in ("_markdown", "_html", "content"):
                if isinstance(fields.get(key), str):
                    with lock:
                        seen.append(fields[key])

    tab.on_message = hook
    return seen


def test_edits_right_after_play_on_a_cold_cache_reach_the_verdict_and_sigterm_stops_it(tmp_path) -> None:
    design = tmp_path / "design.yaml"
    shutil.copy(preset_path("paper-oval-hover"), design)
    cache = tmp_path / "numba-cache"
    served = ServedStudio(design, tmp_path / "home", timeout_s=600.0, env={"NUMBA_CACHE_DIR": str(cache)})
    try:
        tab = ViserClient(served.ws_url, decode=True)
        texts = _contents(tab)
        assert wait_for(lambda: tab.gui_uuid("GuiButtonGroupMessage", "run") is not None, timeout_s=300)
        assert wait_for(lambda: any("preparing the simulator" in t for t in texts), timeout_s=60)
        run = tab.gui_uuid("GuiButtonGroupMessage", "run")
        assert run is not None
        from viser import _messages as messages

        tab.send(messages.GuiUpdateMessage(uuid=run, updates={"value": "Play"}))
        assert wait_for(lambda: any("starts as soon as it is ready" in t for t in texts), timeout_s=60)
        start = load_design(design)
        thrusters = {t.name: np.array(t.position_m) for t in start.thrusters}
        delays = []
        for k, name in enumerate(("v-top-front", "h-front-starboard", "v-top-aft")):
            owner = tab.select_thruster(name)
            end = thrusters[name] + np.array([0.01, 0.0, 0.0]) * (k + 1)
            path = [thrusters[name] + (end - thrusters[name]) * i / 8 for i in range(1, 9)]
            count = len(texts)
            t0 = time.monotonic()
            tab.drag(f"/vehicle/drag/{name}", path, owner=owner)
            said = wait_for(
                lambda n=name, c=count: any(f"dragged {n}" in t for t in texts[c:]), timeout_s=120
            )
            delays.append(time.monotonic() - t0)
            assert said, served.log()[-2000:]
        assert max(delays) < EDIT_BOUND_S, f"edits after Play took {[round(d, 2) for d in delays]} s"
        # Still compiling (the simulator's kernels take tens of seconds): SIGTERM ends the server and its
        # compile process, which is the server's own child and still running now.
        own = subprocess.run(
            ["pgrep", "-P", str(served.process.pid), "-f", "studio.ui.warmup"], capture_output=True, text=True
        ).stdout.split()
        assert own, "the simulator's compile process had already ended: nothing left to stop"
        compiling = subprocess.run(
            ["pgrep", "-f", "studio.ui.warmup"], capture_output=True, text=True
        ).stdout.split()
        t0 = time.monotonic()
        served.process.send_signal(signal.SIGTERM)
        served.process.wait(timeout=60)
        stopped_s = time.monotonic() - t0
        assert stopped_s < STOP_BOUND_S, f"SIGTERM took {stopped_s:.1f} s"
        for pid in compiling:  # the compile process of this server (and any other) does not outlive it
            assert wait_for(lambda pid=pid: not _alive(int(pid)) or _parent(int(pid)) != 1, timeout_s=10)
        tab.close()
    finally:
        served.stop()


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except OSError:
        return False


def _parent(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return int(f.read().rsplit(")", 1)[1].split()[1])
    except (OSError, ValueError, IndexError):
        return 0

"""Shared fixtures: the default preset's text and a helper that edits it as YAML data."""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from studio.io.presets import preset_path

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def paper_data() -> dict[str, Any]:
    """The paper-oval-hover preset as parsed YAML data (copy before editing)."""
    return yaml.safe_load(preset_path("paper-oval-hover").read_text())


@pytest.fixture
def edited(paper_data: dict[str, Any]) -> Callable[..., dict[str, Any]]:
    """Return a function that applies ``fn`` to a deep copy of the paper preset's data."""

    def make(fn: Callable[[dict[str, Any]], Any]) -> dict[str, Any]:
        data = copy.deepcopy(paper_data)
        fn(data)
        return data

    return make


@pytest.fixture(scope="session")
def simulator_compiled() -> None:
    """The live simulator's kernels compiled into the numba cache once for the session, before a studio
    starts (requested by every fixture that builds one).

    A studio on a cache not yet warm for these sources (``studio._numba_cache.is_warm``) starts a compile
    process at once (``studio.ui.warmup``), and kills it when it closes. On a cold cache (a fresh clone, CI)
    every test's studio did that, each child killed after 2-13 s of CPU spent beside the test, until a test
    waited for a whole warm-up (the run-plots browser test, 52 s): 30 such children, ~150 CPU-s, in the
    browser tests of one cold run. Here the compile runs once, in this process, as the warm-up itself does
    when its child fails (``exercise``, then ``mark_warm``), and every later studio finds the cache warm.
    The cold start is the subject of tests/test_cold_start.py, tests/browser/test_cold_start_page.py and
    tests/test_warmup_child.py, each on a NUMBA_CACHE_DIR of its own."""
    from studio._numba_cache import is_warm, mark_warm

    if is_warm():
        return
    from studio.io.presets import load_preset
    from studio.ui.warmup import exercise
    from studio.vehicle.analysis import analyze

    exercise(analyze(load_preset()))
    mark_warm()


def studio_in(folder: Path):
    """A Studio on the default preset with a real viser server on a free loopback port (no browser), its
    working design and user presets in ``folder``; the caller closes it (``close_studio``)."""
    from studio.io.presets import PRESETS_DIR, load_preset
    from studio.ui.origin_guard import guarded_server
    from studio.ui.session import DesignSession
    from studio.ui.studio import Studio

    server = guarded_server("127.0.0.1", 0)
    session = DesignSession(load_preset(), working_file=folder / "work.yaml")
    return Studio(server, session, presets_dir=PRESETS_DIR, user_presets_dir=folder / "user", fps=50.0)


def close_studio(st) -> None:
    """Close a studio from ``studio_in`` and stop its server."""
    st.close()
    st.server.stop()


@pytest.fixture
def studio(tmp_path, simulator_compiled):
    """A Studio on the default preset with a real viser server on a free loopback port (no browser)."""
    st = studio_in(tmp_path)
    yield st
    close_studio(st)


@pytest.fixture
def tab(studio):
    """One browser tab on the studio: a real websocket client, and the studio's view of it."""
    from tests.viser_client import ViserClient, wait_for

    client = ViserClient(f"ws://127.0.0.1:{studio.server.get_port()}")
    assert wait_for(lambda: len(studio.tabs) >= 1, timeout_s=60.0), "the tab's view was not built"
    view = next(iter(studio.tabs.values()))
    view.ws = client
    yield view
    client.close()

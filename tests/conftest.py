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


@pytest.fixture
def studio(tmp_path):
    """A Studio on the default preset with a real viser server on a free loopback port (no browser)."""
    from studio.io.presets import PRESETS_DIR, load_preset
    from studio.ui.origin_guard import guarded_server
    from studio.ui.session import DesignSession
    from studio.ui.studio import Studio

    server = guarded_server("127.0.0.1", 0)
    session = DesignSession(load_preset(), working_file=tmp_path / "work.yaml")
    st = Studio(server, session, presets_dir=PRESETS_DIR, user_presets_dir=tmp_path / "user", fps=50.0)
    yield st
    st.close()
    server.stop()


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

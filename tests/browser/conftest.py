"""One headless Debian chromium per test session, driven by Playwright (never `playwright install`),
and one studio server per test module."""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest

from studio.io.presets import PRESETS_DIR, load_preset
from studio.ui.origin_guard import guarded_server

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
    "--disable-background-timer-throttling",
    "--disable-renderer-backgrounding",
    "--disable-backgrounding-occluded-windows",
]


BROWSER_DIR = Path(__file__).resolve().parent


def pytest_collection_modifyitems(config, items) -> None:
    """Mark every test in this folder ``browser`` (``-m "not browser"`` leaves them out)."""
    for item in items:
        if BROWSER_DIR in Path(str(item.fspath)).resolve().parents:
            item.add_marker(pytest.mark.browser)


def _chromium_path() -> str:
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        reason = (
            "Debian chromium is not installed, so the real-browser tests cannot run: apt-get install chromium "
            "(.ci/run installs it and sets AUV_STUDIO_REQUIRE_BROWSER=1, which makes this a failure)"
        )
        if os.environ.get("AUV_STUDIO_REQUIRE_BROWSER") == "1":
            pytest.fail(reason)
        pytest.skip(reason)
    return path


@pytest.fixture(scope="session")
def browser() -> Iterator[object]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=_chromium_path(), args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser) -> Iterator[object]:
    context = browser.new_context(viewport={"width": 960, "height": 600})
    p = context.new_page()
    yield p
    context.close()


def _own_studio(root: Path):
    """A studio on the default preset, with its own copy of the presets and its own working file."""
    from studio.ui.session import DesignSession
    from studio.ui.studio import Studio

    presets = root / "presets"
    presets.mkdir()
    for p in PRESETS_DIR.glob("*.yaml"):
        shutil.copy(p, presets / p.name)
    server = guarded_server("127.0.0.1", 0)
    session = DesignSession(load_preset(), working_file=root / "work.yaml")
    st = Studio(server, session, presets_dir=presets, user_presets_dir=presets / "user")
    yield st
    st.close()
    server.stop()


@pytest.fixture(scope="module")
def studio(tmp_path_factory, simulator_compiled):
    """A studio on the default preset shared by a test module (its own presets and working file)."""
    yield from _own_studio(tmp_path_factory.mktemp("studio"))


@pytest.fixture
def fresh(tmp_path, simulator_compiled):
    """A studio of its own for one test, which may run, reset and reshape it."""
    yield from _own_studio(tmp_path)


def open_studio(page, studio) -> None:
    """Load the studio page and wait until it is connected."""
    page.goto(studio.url)
    page.wait_for_function("() => !document.body.innerText.includes('Connecting')", timeout=60_000)


def open_preset(page, name: str) -> None:
    """Open the shipped preset ``name`` as a designer does (Files tab, the preset list, Open preset) and wait
    until the studio says it opened it."""
    page.get_by_role("tab", name="Files").click()
    page.get_by_role("combobox", name="preset").click()
    page.get_by_role("option", name=name, exact=True).click()
    page.get_by_role("button", name="Open preset").click()
    page.wait_for_function(
        "(text) => document.body.innerText.includes(text)", arg=f"opened preset {name}", timeout=60_000
    )


def newest_tab(studio, known: tuple = ()):
    """The studio's view of the browser tab that connected last (not one of ``known``), once it is built."""
    from tests.viser_client import wait_for

    def fresh():
        return [t for t in studio.tabs.values() if t not in known]

    assert wait_for(lambda: bool(fresh()), timeout_s=60.0), "no browser tab reached the studio"
    return fresh()[-1]

"""Regenerate the README's screenshot (docs/studio.png): the studio on the default vehicle in Debian chromium.

Usage: python tools/make_screenshot.py [--out docs/studio.png]

Opens the studio at 1280×800 in headless chromium (software GL), selects ``h-front-starboard`` so its gizmo
and name show, closes the software-rendering toast, waits until the scene has been drawn, and saves the page.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from studio.io.presets import load_preset  # noqa: E402
from studio.ui.origin_guard import guarded_server  # noqa: E402
from studio.ui.session import DesignSession  # noqa: E402
from studio.ui.studio import Studio  # noqa: E402
from tests.browser.conftest import CHROMIUM_ARGS  # noqa: E402
from tests.browser.page_js import FRAMES, close_toast, pick_thruster  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "studio.png")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp())
    server = guarded_server("127.0.0.1", 0)
    studio = Studio(
        server, DesignSession(load_preset(), working_file=work / "w.yaml"), user_presets_dir=work / "u"
    )
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(
                executable_path=shutil.which("chromium") or "/usr/bin/chromium", args=CHROMIUM_ARGS
            )
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(f"http://127.0.0.1:{server.get_port()}")
            page.wait_for_function("() => !document.body.innerText.includes('Connecting')", timeout=60_000)
            page.wait_for_function("() => document.body.innerText.includes('thrust–drag')", timeout=60_000)
            close_toast(page)
            pick_thruster(page, "h-front-starboard", wait_for_gizmo=True)
            page.evaluate(FRAMES, 2)
            page.screenshot(path=str(args.out))
            browser.close()
    finally:
        studio.close()
        server.stop()
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

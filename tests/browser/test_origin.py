"""A web page served from another origin cannot open the studio's websocket (real chromium)."""

from __future__ import annotations

import http.server
import threading

import pytest

from .conftest import open_studio

PROBE = """<!doctype html><html><body><script>
window.result = "pending";
const ws = new WebSocket("ws://127.0.0.1:%d", ["%s"]);
ws.binaryType = "arraybuffer";
let got = 0;
ws.onopen = () => { window.result = "open"; };
ws.onmessage = () => { got += 1; window.result = "received " + got; };
ws.onerror = () => { if (window.result === "pending") window.result = "refused"; };
ws.onclose = () => { if (window.result === "pending") window.result = "refused"; };
</script></body></html>"""


@pytest.fixture
def foreign_site(studio):
    from tests.viser_client import subprotocol

    page = (PROBE % (studio.server.get_port(), subprotocol())).encode()

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(page)))
            self.end_headers()
            self.wfile.write(page)

        def log_message(self, *args):
            pass

    site = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=site.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{site.server_address[1]}/"
    site.shutdown()
    site.server_close()


def test_a_page_of_another_origin_gets_nothing(page, foreign_site) -> None:
    page.goto(foreign_site)
    page.wait_for_function("() => window.result !== 'pending'", timeout=20_000)
    assert page.evaluate("window.result") == "refused"


def test_the_studios_own_page_still_connects(page, studio) -> None:
    open_studio(page, studio)  # waits until the page is connected
    page.wait_for_function("() => document.body.innerText.includes('Thrusters')", timeout=30_000)

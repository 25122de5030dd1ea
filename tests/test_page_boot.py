"""The studio's server puts its boot script (``page_script.BOOT_SCRIPT``) first in the page's HTML, gzipped
or not, before viser's own script, and leaves every other response alone."""

from __future__ import annotations

import gzip
import urllib.error
import urllib.request

import pytest

from studio.ui.origin_guard import guarded_server
from studio.ui.page_script import BOOT_SCRIPT


@pytest.fixture(scope="module")
def url():
    server = guarded_server("127.0.0.1", 0)
    yield f"http://127.0.0.1:{server.get_port()}"
    server.stop()


def _get(url: str, encoding: str) -> tuple[int, dict[str, str], bytes]:
    request = urllib.request.Request(url, headers={"Accept-Encoding": encoding})
    with urllib.request.urlopen(request) as r:
        raw = r.read()
        headers = dict(r.headers.items())
        assert int(headers["Content-Length"]) == len(raw)
        return r.status, headers, gzip.decompress(raw) if headers.get("Content-Encoding") == "gzip" else raw


@pytest.mark.parametrize("encoding", ["identity", "gzip"])
def test_the_page_begins_with_the_boot_script_before_visers_own(url, encoding) -> None:
    for _ in range(2):  # the second page is served from the rewritten cache
        status, headers, body = _get(url + "/", encoding)
        assert status == 200 and headers["Content-Type"].startswith("text/html")
        tag = b"<script>" + BOOT_SCRIPT.encode() + b"</script>"
        assert body.count(tag) == 1
        head, script = body.find(b"<head>"), body.find(tag)
        assert 0 <= head < script
        assert body.find(b"<script", script + len(tag)) > script  # viser's script comes after it
        assert b"antialias: false" in tag


def test_a_missing_file_is_answered_as_before(url) -> None:
    with pytest.raises(urllib.error.HTTPError) as refused:
        _get(url + "/no-such-file.js", "identity")
    refused.value.close()
    assert refused.value.code == 404


def test_a_page_sent_without_content_length_gets_one() -> None:
    import websockets.datastructures
    from websockets.http11 import Response

    from studio.ui.page_script import BOOT_SCRIPT, with_boot_script

    page = b"<html><head><title>t</title></head><body></body></html>"
    headers = websockets.datastructures.Headers({"Content-Type": "text/html"})
    answer = with_boot_script(Response(200, "OK", headers, page))
    assert isinstance(answer, Response)
    assert BOOT_SCRIPT.encode() in answer.body
    assert answer.headers["Content-Length"] == str(len(answer.body))

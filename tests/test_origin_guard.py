"""A page of another origin cannot drive the studio: real websocket and HTTP clients against a real server."""

from __future__ import annotations

import http.client

import pytest
from websockets.exceptions import InvalidStatus

from studio.ui.origin_guard import OriginPolicy, guarded_server

from .viser_client import ViserClient, subprotocol, wait_for


def _port(studio) -> int:
    return studio.server.get_port()


def test_a_foreign_origin_is_refused_the_upgrade(studio) -> None:
    with pytest.raises(InvalidStatus) as refused:
        ViserClient(f"ws://127.0.0.1:{_port(studio)}", origin="http://evil.example")
    assert refused.value.response.status_code == 403
    assert b"may not drive this studio" in refused.value.response.body


def test_another_port_on_this_machine_is_another_origin(studio) -> None:
    with pytest.raises(InvalidStatus) as refused:
        ViserClient(f"ws://127.0.0.1:{_port(studio)}", origin=f"http://127.0.0.1:{_port(studio) + 1}")
    assert refused.value.response.status_code == 403


@pytest.mark.parametrize("name", ["127.0.0.1", "localhost"])
def test_the_studios_own_page_connects_and_gets_the_scene(studio, name) -> None:
    client = ViserClient(f"ws://{name}:{_port(studio)}", origin=f"http://{name}:{_port(studio)}")
    try:
        assert not client.closed
        # The whole scene is replayed to a new tab (~47 kB for the default vehicle).
        assert wait_for(lambda: client.received_bytes > 20_000)
    finally:
        client.close()


def test_a_program_without_origin_is_let_through(studio) -> None:
    client = ViserClient(f"ws://127.0.0.1:{_port(studio)}")
    assert not client.closed
    client.close()


def _raw(port: int, headers: dict[str, str]) -> tuple[int, bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    conn.putrequest("GET", "/", skip_host=True)
    for k, v in headers.items():
        conn.putheader(k, v)
    conn.endheaders()
    response = conn.getresponse()
    body = response.read()
    conn.close()
    return response.status, body


def test_dns_rebinding_is_refused_for_the_page_and_the_socket(studio) -> None:
    port = _port(studio)
    status, body = _raw(port, {"Host": f"rebound.example:{port}"})
    assert status == 403 and b"not this studio's address" in body
    upgrade = {
        "Host": f"rebound.example:{port}",
        "Origin": f"http://rebound.example:{port}",
        "Upgrade": "websocket",
        "Connection": "Upgrade",
        "Sec-WebSocket-Version": "13",
        "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ==",
        "Sec-WebSocket-Protocol": subprotocol(),
    }
    status, _ = _raw(port, upgrade)
    assert status == 403
    status, body = _raw(port, {"Host": f"127.0.0.1:{port}"})
    assert status == 200 and b"<html" in body.lower()


def test_a_deliberate_remote_origin_can_be_allowed() -> None:
    server = guarded_server("127.0.0.1", 0, allowed_origins=("http://studio.lab:8443",))
    try:
        port = server.get_port()
        assert _raw(port, {"Host": "studio.lab:8443"})[0] == 200
        assert _raw(port, {"Host": "elsewhere.lab:8443"})[0] == 403
    finally:
        server.stop()


def test_the_policy_in_words() -> None:
    loopback = OriginPolicy("127.0.0.1")
    assert (
        loopback.refusal({"Host": "127.0.0.1:8080", "Origin": "http://localhost:8080"}, 8080, upgrade=True)
        is None
    )
    assert loopback.refusal({"Host": "[::1]:8080", "Origin": "http://[::1]:8080"}, 8080, upgrade=True) is None
    assert "origin 'https://evil.example'" in str(
        loopback.refusal({"Host": "127.0.0.1:8080", "Origin": "https://evil.example"}, 8080, upgrade=True)
    )
    assert "names no Host" in str(loopback.refusal({}, 8080, upgrade=False))
    # Bound to one LAN address: that address is the studio's own, other names are not.
    lan = OriginPolicy("192.168.1.5")
    assert (
        lan.refusal({"Host": "192.168.1.5:8080", "Origin": "http://192.168.1.5:8080"}, 8080, upgrade=True)
        is None
    )
    assert lan.refusal({"Host": "127.0.0.1:8080"}, 8080, upgrade=False) is not None
    with pytest.raises(ValueError, match="http://host:port"):
        OriginPolicy("127.0.0.1", ("studio.lab:8080",))

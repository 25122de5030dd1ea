"""Refuse requests from web pages of other origins: a viser server that only its own page can drive.

viser 1.1.1 accepts a websocket upgrade from any page: a page on any site a designer visits could open
``ws://127.0.0.1:8080``, receive the whole scene and send edits. Browsers always send ``Origin`` on a
websocket handshake and cannot forge it, so the server refuses (HTTP 403) an upgrade whose ``Origin`` is
not the studio's own address. It also refuses any request whose ``Host`` is not one of the studio's names,
which defeats DNS rebinding (a hostile name re-pointed at 127.0.0.1 makes Origin and Host agree with each
other, but not with these names). Clients that are not browsers send no ``Origin`` and are let through:
a local program can reach the studio anyway, and a page cannot pose as one.

viser gives no hook for the handshake, so :func:`guarded_server` wraps the ``process_request`` that
viser hands to ``websockets.asyncio.server.serve`` while the server starts, and checks afterwards that
the guard is in place (a viser that starts its server differently makes it fail loudly, not open).
"""

from __future__ import annotations

import contextlib
import http
import ipaddress
import threading
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from urllib.parse import urlsplit

import viser
import websockets.asyncio.server

from studio.ui.message_guard import MessageGuard
from studio.ui.page_script import with_boot_script

__all__ = ["OriginPolicy", "guarded_server"]

#: Names by which a browser on this machine reaches a server bound to a loopback address.
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")

_INSTALL_LOCK = threading.Lock()


def _host_port(netloc: str, default_port: int | None) -> tuple[str, int | None]:
    """Split ``host[:port]`` (IPv6 in brackets) into a lower-case host and a port."""
    netloc = netloc.strip().lower()
    if netloc.startswith("["):
        host, _, rest = netloc.partition("]")
        host += "]"
        port = rest[1:] if rest.startswith(":") else ""
    else:
        host, _, port = netloc.partition(":")
    try:
        return host, int(port) if port else default_port
    except ValueError:
        return host, None


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True)
class OriginPolicy:
    """Which ``Host`` and ``Origin`` values the studio answers.

    Parameters
    ----------
    bind_host : str
        The address the server binds, admitted on the server's port. Loopback and all-interfaces
        (0.0.0.0) binds also admit the loopback names (127.0.0.1, localhost, [::1]).
    allowed_origins : tuple of str
        Further origins, as a browser writes them (``http://studio.lab:8080``), for a deliberate remote
        setup; their host and port are also accepted as ``Host``.
    """

    bind_host: str
    allowed_origins: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for origin in self.allowed_origins:
            parts = urlsplit(origin)
            if parts.scheme not in ("http", "https") or not parts.netloc or parts.path not in ("", "/"):
                raise ValueError(f"allowed origin must look like http://host:port, got {origin!r}")

    def _allowed(self, port: int) -> set[tuple[str, str, int | None]]:
        """The allowed (scheme, host, port) triples for a server listening on ``port``."""
        names = set()
        bind = self.bind_host.strip().lower()
        if _is_loopback(bind.strip("[]")) or bind in ("", "0.0.0.0", "::", "[::]"):
            names |= set(LOOPBACK_NAMES)  # every interface includes loopback
        if bind not in ("", "0.0.0.0", "::", "[::]", "localhost"):
            names.add(f"[{bind.strip('[]')}]" if ":" in bind else bind)  # the address it was told to bind
        allowed: set[tuple[str, str, int | None]] = set()
        for name in names:
            allowed |= {("http", name, port), ("https", name, port)}
        for origin in self.allowed_origins:
            parts = urlsplit(origin.lower())
            host, p = _host_port(parts.netloc, 443 if parts.scheme == "https" else 80)
            allowed.add((parts.scheme, host, p))
        return allowed

    def refusal(self, headers: Mapping[str, str], port: int, *, upgrade: bool) -> str | None:
        """Return why a request with these ``headers`` to a server on ``port`` must be refused, or None."""
        get = headers.get
        allowed = self._allowed(port)
        host_header = get("Host")
        if host_header is None:
            return "the request names no Host"
        host = _host_port(host_header, 80)
        if host not in {(h, p) for _, h, p in allowed}:
            return (
                f"Host {host_header!r} is not this studio's address (start it with --allow-origin "
                f"http://{host_header} to serve it under that name)"
            )
        origin = get("Origin")
        if upgrade and origin is not None:
            parts = urlsplit(origin.lower())
            scheme_default = 443 if parts.scheme == "https" else 80
            if (parts.scheme, *_host_port(parts.netloc, scheme_default)) not in allowed:
                return f"a page of origin {origin!r} may not drive this studio"
        return None


@contextlib.contextmanager
def _wrapping_serve(policy: OriginPolicy, installed: list[bool]) -> Iterator[None]:
    """Make ``websockets.asyncio.server.serve`` check ``policy`` first, for the servers started inside."""
    original = websockets.asyncio.server.serve

    def serve(*args, **kwargs):
        inner = kwargs.get("process_request")

        def process_request(connection, request):
            port = int(connection.local_address[1])
            upgrade = request.headers.get("Upgrade", "").lower() == "websocket"
            reason = policy.refusal(request.headers, port, upgrade=upgrade)
            if reason is not None:
                return connection.respond(http.HTTPStatus.FORBIDDEN, f"Refused: {reason}.\n")
            response = inner(connection, request) if inner is not None else None
            return with_boot_script(response)  # the page's HTML starts with the studio's boot script

        kwargs["process_request"] = process_request
        installed.append(True)
        return original(*args, **kwargs)

    websockets.asyncio.server.serve = serve  # type: ignore[assignment]
    try:
        yield
    finally:
        websockets.asyncio.server.serve = original  # type: ignore[assignment]


def guarded_server(
    host: str = "127.0.0.1",
    port: int = 8080,
    *,
    allowed_origins: Iterable[str] = (),
    label: str | None = "AUV Studio",
    verbose: bool = False,
) -> viser.ViserServer:
    """Start a viser server on ``host:port`` that refuses other origins (see module doc) and checks
    every incoming message (:class:`studio.ui.message_guard.MessageGuard`, as ``server.message_guard``).

    Raises
    ------
    RuntimeError
        If the guard could not be installed (viser no longer starts its server through websockets'
        ``serve``); the server is stopped first, so nothing unguarded keeps running.
    """
    policy = OriginPolicy(bind_host=host, allowed_origins=tuple(allowed_origins))
    installed: list[bool] = []
    with _INSTALL_LOCK, _wrapping_serve(policy, installed):
        server = viser.ViserServer(host=host, port=port, label=label, verbose=verbose)
    if not installed:
        server.stop()
        raise RuntimeError("the origin check could not be installed on this viser version; refusing to serve")
    server.origin_policy = policy  # type: ignore[attr-defined]
    server.message_guard = MessageGuard(server)  # type: ignore[attr-defined]
    return server

"""The station's HTTP front: who may talk to it, what a request may carry, and the server.

Only the station's own page may drive it (DESIGN.md §11; station/server.py has the endpoints):
`HostPolicy` checks each request's Host, Origin and content type (403 otherwise), `loads` and
`dumps` bound and check its JSON both ways, and `HttpServer` serves a WSGI app with waitress
within fixed bounds (threads, connections, silence, a request's deadline). The rules in full
are in the docstrings of `HostPolicy` and `HttpServer`.
"""

from __future__ import annotations

import ipaddress
import json
import logging
import math
import resource
import sys
import threading
import time
from collections.abc import Callable, Iterable
from typing import Any

from robotlib.common.errors import BadInput

LOOPBACK_NAMES = frozenset({"127.0.0.1", "localhost", "::1"})
MAX_BODY_BYTES = 64 * 1024
MAX_JSON_DEPTH = 32
HTTP_THREADS = 6
CONNECTION_LIMIT = 4096
BACKLOG = 2048
CHANNEL_TIMEOUT_S = 15
CLEANUP_INTERVAL_S = 2
#: Seconds from a request's first byte by which all of it (headers and body, at most 16 KiB and
#: `MAX_BODY_BYTES`) must have arrived; on loopback a request takes milliseconds, so 10 s is a
#: generous bound for a slow machine and short against the trickling of a slow-sender attack.
REQUEST_DEADLINE_S = 10.0
ACCEPT_BATCH = 256  # connections accepted per readiness of the listener

WsgiApp = Callable[[dict[str, Any], Callable[..., Any]], Iterable[bytes]]


class Forbidden(BadInput):
    """A request the station refuses to serve (403): bad input from a stranger."""


def is_loopback(address: str) -> bool:
    """True for a loopback host name or address (127.0.0.0/8, ::1, localhost)."""
    if address in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(address).is_loopback
    except ValueError:
        return False


def is_wildcard(address: str) -> bool:
    return address in ("0.0.0.0", "::", "")


def split_host(header: str) -> tuple[str, int | None]:
    """``"name:port"``, ``"[v6]:port"`` or ``"name"`` -> (name, port or None); Forbidden if
    malformed."""
    h = header.strip().lower()
    if h.startswith("["):
        name, sep, rest = h[1:].partition("]")
        if not sep or (rest and not rest.startswith(":")):
            raise Forbidden(f"malformed Host header {header!r}"[:120])
        port_text = rest[1:] if rest else ""
    else:
        name, _, port_text = h.partition(":") if h.count(":") <= 1 else (h, "", "")
    if port_text and not (port_text.isdigit() and len(port_text) <= 5):
        raise Forbidden(f"malformed Host header {header!r}"[:120])
    return name, (int(port_text) if port_text else None)


class HostPolicy:
    """Which Host headers and Origins are the station's own, and what a request may carry.

    - **Host.** Every request's Host header must name a loopback host (``127.0.0.1``,
      ``localhost``, ``::1``) or the bound address, with the served port if it gives one; anything
      else is 403. This stops DNS rebinding: a page of another site whose name resolves to
      127.0.0.1 sends its own name as the Host. When bound to a wildcard address (``0.0.0.0``,
      ``::``) any IP-address literal is accepted too (a literal cannot be rebound), but still no
      other name.
    - **Origin.** A state-changing request (POST) with an ``Origin`` header must come from the
      station's own origin, and one with ``Sec-Fetch-Site`` must say ``same-origin`` or ``none``;
      else 403. A client that sends neither (curl, a script) is let in: it is already on the
      machine.
    - **Content type.** A POST must say ``Content-Type: application/json``. A browser can send a
      cross-site form without a CORS preflight only as a form or text type; the station answers no
      preflight, so no other site can post JSON to it.
    - **JSON.** Bodies are at most `MAX_BODY_BYTES`, nested at most `MAX_JSON_DEPTH` deep, and hold
      finite numbers only (``NaN``, ``Infinity`` and overflowing literals such as ``1e400`` are
      rejected); `dumps` refuses to emit anything else, so the station never serves invalid JSON.
    """

    def __init__(self, bind: str, port: int) -> None:
        self.bind, self.port = bind, port
        self.names = set(LOOPBACK_NAMES) | ({bind.lower()} if not is_wildcard(bind) else set())

    def _host_ok(self, name: str) -> bool:
        if name in self.names:
            return True
        if is_wildcard(self.bind):
            try:
                ipaddress.ip_address(name)
                return True
            except ValueError:
                return False
        return False

    def check_host(self, header: str | None) -> None:
        if not header:
            raise Forbidden("a Host header is required")
        name, port = split_host(header)
        if not self._host_ok(name) or (port is not None and port != self.port):
            raise Forbidden(f"Host {header!r} is not this station's"[:120])

    def check_origin(self, origin: str | None, fetch_site: str | None) -> None:
        if fetch_site is not None and fetch_site.lower() not in ("same-origin", "none"):
            raise Forbidden(f"cross-site request refused (Sec-Fetch-Site: {fetch_site})"[:120])
        if origin is None:
            return
        scheme, sep, rest = origin.strip().lower().partition("://")
        if scheme != "http" or not sep:
            raise Forbidden(f"Origin {origin!r} is not this station's"[:120])
        name, port = split_host(rest)
        if not self._host_ok(name) or (port or 80) != self.port:
            raise Forbidden(f"Origin {origin!r} is not this station's"[:120])


def _no_constant(name: str) -> Any:
    raise BadInput(f"the request body holds {name}: numbers must be finite")


def _finite_float(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise BadInput(f"the request body holds {text[:20]}: numbers must be finite")
    return v


def _depth(obj: Any, limit: int) -> int:
    """Nesting depth of a parsed JSON value, stopping past ``limit``."""
    stack = [(obj, 1)]
    deepest = 0
    while stack:
        o, d = stack.pop()
        deepest = max(deepest, d)
        if d > limit:
            return d
        if isinstance(o, dict):
            stack.extend((v, d + 1) for v in o.values())
        elif isinstance(o, list):
            stack.extend((v, d + 1) for v in o)
    return deepest


def loads(raw: bytes) -> dict[str, Any]:
    """A request body -> a JSON object; BadInput for anything else (`HostPolicy`)."""
    if len(raw) > MAX_BODY_BYTES:
        raise BadInput(f"request body over {MAX_BODY_BYTES} bytes")
    if not raw.strip():
        return {}
    try:
        body = json.loads(raw.decode("utf-8"), parse_constant=_no_constant,
                          parse_float=_finite_float)
    except BadInput:
        raise
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError, ValueError):
        raise BadInput("the request body is not JSON") from None
    if not isinstance(body, dict):
        raise BadInput("the request body is a JSON object")
    if _depth(body, MAX_JSON_DEPTH) > MAX_JSON_DEPTH:
        raise BadInput(f"the request body is nested deeper than {MAX_JSON_DEPTH}")
    return body


def dumps(obj: Any) -> bytes:
    """JSON out; a non-finite number is a bug, never sent (ValueError)."""
    return json.dumps(obj, allow_nan=False).encode()


def warn_if_exposed(what: str, bind: str, port: int) -> None:
    """A loud warning on stderr when a socket is bound beyond the loopback interface."""
    if not is_loopback(bind):
        print(f"station: WARNING: the {what} on {bind or '*'}:{port} is reachable from other "
              f"machines; it has no authentication: anyone who can reach it can watch the "
              f"camera and drive the station", file=sys.stderr, flush=True)


def _raise_fd_limit(wanted: int) -> None:
    """Raise the soft open-file limit towards ``wanted`` (never above the hard limit)."""
    try:
        soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
        target = wanted if hard == resource.RLIM_INFINITY else min(wanted, hard)
        if soft != resource.RLIM_INFINITY and soft < target:
            resource.setrlimit(resource.RLIMIT_NOFILE, (target, hard))
    except (ValueError, OSError):
        pass


class HttpServer:
    """A waitress server for a WSGI app on ``bind:port`` (port 0: any free one).

    The server is `waitress` (a maintained pure-Python WSGI server): one I/O thread multiplexes
    every connection with ``poll`` and reads each request completely before a worker thread sees
    it, so idle, half-open or slow clients cost a file descriptor, never a thread. Bounds:
    `HTTP_THREADS` workers, `CONNECTION_LIMIT` open connections (beyond it new ones wait in the
    listen backlog of `BACKLOG`), `CHANNEL_TIMEOUT_S` of silence closes a connection, request
    bodies over `MAX_BODY_BYTES` get 413 from the server before the application runs. A request
    must arrive whole within `REQUEST_DEADLINE_S` of its first byte: a client that trickles a byte
    every few seconds (never silent for `CHANNEL_TIMEOUT_S`) is closed then, so slow senders cannot
    hold connections open for ever. Waiting connections are accepted in batches (`ACCEPT_BATCH`),
    not one per turn of the poll loop. A client that goes away mid-answer is dropped quietly.
    """

    def __init__(self, app: WsgiApp, port: int, bind: str, threads: int = HTTP_THREADS,
                 connection_limit: int = CONNECTION_LIMIT,
                 channel_timeout_s: int = CHANNEL_TIMEOUT_S,
                 request_deadline_s: float = REQUEST_DEADLINE_S,
                 cleanup_interval_s: float = CLEANUP_INTERVAL_S) -> None:
        from waitress.server import create_server

        if not isinstance(port, int) or isinstance(port, bool) or not 0 <= port <= 65535:
            raise BadInput(f"--port must be an integer in 0..65535, got {port!r}")
        _raise_fd_limit(connection_limit + 512)
        for name in ("waitress", "waitress.queue"):  # task-queue depth notes are not errors
            logging.getLogger(name).setLevel(logging.ERROR)
        try:
            self._server: Any = create_server(
                app, host=bind, port=port, threads=threads, backlog=BACKLOG,
                connection_limit=connection_limit, channel_timeout=channel_timeout_s,
                cleanup_interval=cleanup_interval_s, max_request_body_size=MAX_BODY_BYTES,
                max_request_header_size=16 * 1024, asyncore_use_poll=True,
                asyncore_loop_timeout=0.2, expose_tracebacks=False, ident="station",
                clear_untrusted_proxy_headers=True)
        except (OSError, ValueError) as exc:
            reason = getattr(exc, "strerror", None) or exc
            raise BadInput(f"cannot serve on {bind}:{port}: {reason}") from None
        self.bind = bind
        self.port: int = int(self._server.effective_port)
        self._thread: threading.Thread | None = None
        self._accept_in_batches()
        self._close_slow_senders(request_deadline_s)
        self.slow_closed = 0  # connections closed for sending too slowly

    def _close_slow_senders(self, deadline_s: float) -> None:
        """Time every request from its first byte (a channel class that notes it) and close,
        at each maintenance turn, a connection whose request is not whole ``deadline_s``
        later (waitress itself only closes connections that fall silent)."""
        from waitress.channel import HTTPChannel

        srv = self._server

        class _TimedChannel(HTTPChannel):
            request_started = 0.0

            def received(self, data: bytes) -> bool:
                if data and self.request is None:
                    self.request_started = time.time()
                return bool(super().received(data))

        srv.channel_class = _TimedChannel
        timeout_silent = srv.maintenance

        def maintenance(now: float) -> None:
            timeout_silent(now)
            cutoff = now - deadline_s
            for ch in list(srv.active_channels.values()):
                if getattr(ch, "request", None) is not None and not ch.requests \
                        and getattr(ch, "request_started", now) < cutoff and not ch.will_close:
                    ch.will_close = True
                    self.slow_closed += 1

        srv.maintenance = maintenance

    def _accept_in_batches(self) -> None:
        """Accept every waiting connection when the listener is ready, not one per turn of the
        poll loop: a turn costs time per open connection, so after a burst (a thousand
        half-open sockets) one accept per turn left a newcomer in the listen queue for
        seconds."""
        srv = self._server
        one = srv.handle_accept

        def handle_accept() -> None:
            for _ in range(ACCEPT_BATCH):
                before = len(srv.active_channels)
                one()
                # nothing more waiting, or waitress's own connection limit reached (`readable`
                # is where waitress stops listening: it counts its listener and trigger too)
                if len(srv.active_channels) == before or not srv.readable():
                    return

        srv.handle_accept = handle_accept

    def start(self) -> None:
        self._thread = threading.Thread(target=self._server.run, daemon=True, name="station-http")
        self._thread.start()

    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def join(self, timeout_s: float) -> None:
        if self._thread is not None:
            self._thread.join(timeout_s)

    def shutdown(self) -> None:
        """Close the listener and every connection, stop the workers."""
        srv = self._server

        def close_all() -> None:  # the poll loop ends when its map is empty
            for ch in [*srv.active_channels.values(), srv]:  # srv.close: listener and trigger
                try:
                    ch.close()
                except OSError:
                    pass

        if self.alive():
            srv.trigger.pull_trigger(close_all)
            self.join(3.0)
        else:
            close_all()
        srv.task_dispatcher.shutdown(timeout=2)


__all__ = ["BACKLOG", "CHANNEL_TIMEOUT_S", "CONNECTION_LIMIT", "Forbidden", "HTTP_THREADS",
           "HostPolicy", "HttpServer", "MAX_BODY_BYTES", "MAX_JSON_DEPTH", "REQUEST_DEADLINE_S",
           "dumps", "is_loopback", "loads", "split_host", "warn_if_exposed"]

"""The station's web front as an attacker and a crowd meet it: Host and Origin checks, strict
JSON, bounded resources under 200 clients and 1,000 half-open sockets, a live publisher that
gets through idle connections, and arbitrary request bodies (hypothesis)."""

from __future__ import annotations

import json
import socket
import statistics
import threading
import time
import urllib.request
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from station_served import Served

from robotlib.common.errors import BadInput
from robotlib.log import topics
from robotlib.log.synthetic import messages, write_log
from robotlib.stream import Publisher
from station.http import HostPolicy, loads
from station.plugins import PluginHost
from station.server import Station, StationApp
from station.sources import LiveSource, LogSource, Player


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    d = tmp_path_factory.mktemp("http")
    write_log(d / "run.mcap", 20, seed=3)
    s = Served([str(d / "run.mcap"), "--paused", "--plugin", "raw", "--label-dir",
                str(d / "labels")], d)
    s.dir = d  # type: ignore[attr-defined]
    yield s
    s.proc.terminate()
    _, err = s.proc.communicate(timeout=10)
    assert "Traceback" not in err and "Error" not in err, err[-2000:]


def _raw_request(port: int, request: bytes, timeout_s: float = 5.0) -> tuple[int, bytes]:
    with socket.create_connection(("127.0.0.1", port), timeout=timeout_s) as s:
        s.sendall(request)
        data = b""
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    return int(head.split()[1]), body


def _post(port: int, path: str, body: bytes, headers: dict[str, str]) -> tuple[int, bytes]:
    lines = [f"POST {path} HTTP/1.1", *(f"{k}: {v}" for k, v in headers.items()),
             f"Content-Length: {len(body)}", "Connection: close", "", ""]
    return _raw_request(port, "\r\n".join(lines).encode() + body)


def test_foreign_host_and_cross_origin_posts_get_403_and_change_nothing(served) -> None:  # type: ignore[no-untyped-def]
    port = served.http_port
    own = {"Host": f"127.0.0.1:{port}", "Content-Type": "application/json"}
    before = served.state()
    step = json.dumps({"action": "step", "n": 3}).encode()
    save = json.dumps({"seeds": [[1, 1, "green"]], "name": "evil"}).encode()
    refused = [
        {**own, "Host": "evil.example"},  # DNS rebinding: the attacker's name as Host
        {**own, "Host": f"evil.example:{port}"},
        {**own, "Host": "127.0.0.1:1"},  # another port
        {**own, "Origin": "http://evil.example"},
        {**own, "Origin": f"http://localhost.evil.example:{port}"},
        {**own, "Origin": "null"},
        {**own, "Sec-Fetch-Site": "cross-site"},
    ]
    for headers in refused:
        for path, body in (("/api/control", step), ("/api/label/grab", b"{}"),
                           ("/api/label/save", save)):
            status, answer = _post(port, path, body, headers)
            assert status == 403, (headers, path, answer)
            assert "error" in json.loads(answer)
    # a GET with a foreign Host cannot read a camera frame either
    status, _ = _raw_request(port, b"GET /api/view/raw.png HTTP/1.1\r\nHost: evil.example\r\n"
                                   b"Connection: close\r\n\r\n")
    assert status == 403
    # a form post (no JSON content type) is refused too
    status, _ = _post(port, "/api/control", b"action=step", {
        "Host": f"127.0.0.1:{port}", "Content-Type": "application/x-www-form-urlencoded"})
    assert status == 415
    after = served.state()
    assert after["delivered"] == before["delivered"] == 0 and after["paused"]
    assert not (served.dir / "labels").exists()  # nothing written
    # the station's own page passes: same Host, same Origin
    status, answer = _post(port, "/api/control", step,
                           {**own, "Origin": f"http://127.0.0.1:{port}",
                            "Sec-Fetch-Site": "same-origin"})
    assert status == 200 and json.loads(answer)["delivered"] > 0
    status, answer = _post(port, "/api/control", json.dumps({"action": "pause"}).encode(),
                           {**own, "Host": f"localhost:{port}"})
    assert status == 200


def _state(served) -> dict:  # type: ignore[no-untyped-def]
    with urllib.request.urlopen(served.url + "api/state", timeout=5) as r:
        return json.loads(r.read(), parse_constant=lambda c: pytest.fail(f"{c} in state"))


def test_non_finite_numbers_are_refused_and_state_stays_json(served) -> None:  # type: ignore[no-untyped-def]
    speed = _state(served)["speed"]
    for raw in (b'{"speed": NaN}', b'{"speed": Infinity}', b'{"speed": -Infinity}',
                b'{"speed": 1e400}', b'{"action": "step", "n": 1e400}'):
        status, answer = served.post("/api/control", raw)
        assert status == 400, raw
        assert "finite" in answer["error"]
    for bad in ({"speed": True}, {"speed": -1}, {"speed": "fast"}, {"speed": 1e9}):
        assert served.post("/api/control", bad)[0] == 400
    assert _state(served)["speed"] == speed  # refused, so unchanged


def test_a_body_shorter_than_its_content_length_holds_no_worker(served) -> None:  # type: ignore[no-untyped-def]
    """Requests that promise more body than they send are parked in the I/O loop, not in the
    worker threads: more of them than there are workers, and the page still answers."""
    port = served.http_port
    held = []
    for _ in range(30):
        s = socket.create_connection(("127.0.0.1", port), timeout=5)
        s.sendall(f"POST /api/control HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: "
                  f"application/json\r\nContent-Length: 5000\r\n\r\n{{".encode())
        held.append(s)
    try:
        t0 = time.monotonic()
        served.state()
        assert time.monotonic() - t0 < 1.0
    finally:
        for s in held:
            s.close()


def test_clients_that_go_away_mid_answer_leave_no_trace(served) -> None:  # type: ignore[no-untyped-def]
    """Clients that reset the connection before reading the answer (a PNG, the state): the
    station goes on, and its stderr stays clean (checked when the fixture stops it)."""
    import struct

    port = served.http_port
    for k in range(40):
        s = socket.create_connection(("127.0.0.1", port), timeout=5)
        path = "/api/view/raw.png" if k % 2 else "/api/state"
        s.sendall(f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n".encode())
        s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        s.close()  # RST at once
    assert served.state()["paused"]


def _threads(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("Threads:"):
            return int(line.split()[1])
    raise AssertionError("no thread count")


def _get_state(sock: socket.socket, port: int) -> None:
    """One GET /api/state on an open connection (HTTP/1.1 keep-alive), answer read whole."""
    sock.sendall(f"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n".encode())
    buf = b""
    while b"\r\n\r\n" not in buf:
        chunk = sock.recv(65536)
        if not chunk:
            raise ConnectionError("closed")
        buf += chunk
    head, _, body = buf.partition(b"\r\n\r\n")
    assert head.startswith(b"HTTP/1.1 200"), head[:40]
    n = int(head.lower().split(b"content-length:")[1].split(b"\r\n")[0])
    while len(body) < n:
        chunk = sock.recv(65536)
        if not chunk:
            raise ConnectionError("closed")
        body += chunk


@pytest.mark.realtime  # its deadlines hold on a machine that gives it the CPU
def test_200_clients_and_1000_half_open_sockets_leave_the_page_responsive(served) -> None:  # type: ignore[no-untyped-def]
    """1,000 half-open sockets (half silent, half a request cut short), then 200 clients that
    poll the state as the page does, every 200 ms (half on one kept-alive connection each,
    half with a new connection per request: 1,000 requests a second), for 2 s; meanwhile a
    normal request on a new connection is answered within 1 s, every client is served, and the
    half-open sockets cost the server no threads. (python -m station.loadtest measures the
    server saturated: clients that ask as fast as they can.)"""
    port = served.http_port
    half_open: list[socket.socket] = []
    stop = threading.Event()
    latencies: list[float] = []
    errors: list[str] = []

    served_per_client: list[int] = []

    def client(keep_alive: bool) -> None:
        sock = None
        n = 0
        try:
            while not stop.wait(0.2):
                if sock is None:
                    sock = socket.create_connection(("127.0.0.1", port), timeout=10)
                t0 = time.monotonic()
                _get_state(sock, port)
                latencies.append(time.monotonic() - t0)
                n += 1
                if not keep_alive:
                    sock.close()
                    sock = None
        except OSError as exc:
            errors.append(repr(exc))
        finally:
            served_per_client.append(n)
            if sock is not None:
                sock.close()

    try:
        for i in range(1000):
            s = socket.create_connection(("127.0.0.1", port), timeout=5)
            if i % 2:
                s.sendall(b"GET /api/state HTTP/1.1\r\nHost: 127.0.0.1\r\n")
            half_open.append(s)
        threads = [threading.Thread(target=client, args=(k % 2 == 0,)) for k in range(200)]
        for t in threads:
            t.start()
        stop.wait(0.5)  # the crowd builds up (a bounded load, not a wait for a result)
        probes = []
        for _ in range(5):
            t0 = time.monotonic()
            with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
                _get_state(s, port)
            probes.append(time.monotonic() - t0)
            stop.wait(0.3)
        n_threads = _threads(served.proc.pid)
        stop.set()
        for t in threads:
            t.join(10)
        assert not errors, errors[:3]
        assert max(probes) < 1.0, probes
        assert len(served_per_client) == 200 and min(served_per_client) >= 3
        assert statistics.median(latencies) < 0.25
        assert n_threads < 40, n_threads
        print(f"\n200 clients + 1000 half-open: {len(latencies)} requests in 2 s, median "
              f"{1000 * statistics.median(latencies):.0f} ms, worst "
              f"{1000 * max(latencies):.0f} ms; normal request worst {1000 * max(probes):.0f}"
              f" ms; server threads {n_threads}")
    finally:
        stop.set()
        for s in half_open:
            s.close()


def test_the_live_publisher_gets_through_20_idle_connections() -> None:
    with LiveSource(0) as live:
        idle = []
        for _ in range(20):
            s = socket.create_connection(("127.0.0.1", live.port), timeout=5)
            s.sendall(b"I")  # a trickled byte, never a frame
            idle.append(s)
        sample = list(messages(5, seed=1))
        with Publisher(live.port, queue_size=4096) as pub:
            assert pub.wait_connected(5.0)
            for topic, msg, t_ns in sample:
                pub.publish(topic, msg, t_ns)
            assert pub.flush(5.0)
            deadline = time.monotonic() + 5.0
            while live.stats.received < len(sample) and time.monotonic() < deadline:
                time.sleep(0.01)  # polling with a deadline
            assert pub.stats.dropped == 0
        st_ = live.stats
        assert st_.received == len(sample) and st_.open_connections <= live.max_connections
        assert st_.evicted_connections >= 20 - live.max_connections
        for s in idle:
            s.close()


# --- arbitrary bodies, in process (no sockets): always an answer, never a 500 --------------

def _station(tmp: Path) -> Station:
    write_log(tmp / "f.mcap", 4, seed=1)
    host = PluginHost.create(["raw"])
    src = LogSource(tmp / "f.mcap", [topics.FRAME])
    st_ = Station(host, Player(iter(src), speed=None, paused=True), label_dir=tmp / "labels")
    st_.player.step()
    st_.pump_once()
    return st_


def _call(app: StationApp, method: str, path: str, body: bytes,
          headers: dict[str, str] | None = None) -> tuple[int, bytes]:
    import io

    env: dict[str, Any] = {"REQUEST_METHOD": method, "PATH_INFO": path,
                           "HTTP_HOST": "127.0.0.1:8765", "CONTENT_TYPE": "application/json",
                           "CONTENT_LENGTH": str(len(body)), "wsgi.input": io.BytesIO(body)}
    for k, v in (headers or {}).items():
        env["HTTP_" + k.upper().replace("-", "_")] = v
    got: list[str] = []
    out = b"".join(app(env, lambda status, hdrs: got.append(status)))
    return int(got[0].split()[0]), out


@pytest.fixture(scope="module")
def app(tmp_path_factory: pytest.TempPathFactory) -> StationApp:
    d = tmp_path_factory.mktemp("fuzz")
    station = _station(d)
    station.grab()
    return StationApp(station, HostPolicy("127.0.0.1", 8765))


POSTS = ("/api/control", "/api/label/grab", "/api/label/mask", "/api/label/save", "/api/nope")
JSONISH = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=True)
    | st.text(max_size=12) | st.sampled_from(["play", "pause", "step", "seek", "green"]),
    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(
        st.sampled_from(["action", "speed", "n", "seeds", "tolerance", "name", "t_s", "frame",
                         "x"]), kids, max_size=4),
    max_leaves=12)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(path=st.sampled_from(POSTS), body=st.one_of(
    st.binary(max_size=300), JSONISH.map(lambda v: json.dumps(v).encode())))
def test_arbitrary_bodies_get_an_answer_never_a_500(app: StationApp, path: str,
                                                    body: bytes) -> None:
    status, answer = _call(app, "POST", path, body)
    assert status < 500, (status, answer)
    if status != 200 or not answer.startswith(b"\x89PNG"):
        json.loads(answer, parse_constant=lambda c: pytest.fail(f"{c} in an answer"))
    if path == "/api/control" and status == 200:  # the state is still valid JSON
        state = json.loads(_call(app, "GET", "/api/state", b"")[1])
        assert state["speed"] is None or state["speed"] >= 0
    app.station.player.pause()


def test_strict_json_parser() -> None:
    assert loads(b'{"a": [1, 2.5, "x"]}') == {"a": [1, 2.5, "x"]}
    for raw in (b'{"a": NaN}', b'[1]', b'{"a": 1e999}', b"\xff", b'{"a": ' * 40 + b"1" +
                b"}" * 40, b"[" * 100_000):
        with pytest.raises(BadInput):
            loads(raw)


def test_host_policy_and_the_exposure_warning(capsys: pytest.CaptureFixture[str]) -> None:
    from station.http import Forbidden, warn_if_exposed

    local = HostPolicy("127.0.0.1", 8765)
    for ok in ("127.0.0.1:8765", "localhost:8765", "[::1]:8765", "LOCALHOST", "127.0.0.1"):
        local.check_host(ok)
    for bad in ("evil.example", "10.0.0.5:8765", "127.0.0.1:80", "[::1", "a:b:c", "", None):
        with pytest.raises(Forbidden):
            local.check_host(bad)
    local.check_origin("http://localhost:8765", "same-origin")
    local.check_origin(None, None)
    for origin in ("https://127.0.0.1:8765", "http://127.0.0.1:9", "http://evil.example:8765"):
        with pytest.raises(Forbidden):
            local.check_origin(origin, None)
    wild = HostPolicy("0.0.0.0", 8765)  # any IP literal (cannot be rebound), never a name
    wild.check_host("192.0.2.7:8765")
    with pytest.raises(Forbidden):
        wild.check_host("station.example:8765")
    warn_if_exposed("web page", "127.0.0.1", 8765)
    assert capsys.readouterr().err == ""
    warn_if_exposed("web page", "0.0.0.0", 8765)
    err = capsys.readouterr().err
    assert "WARNING" in err and "no authentication" in err and len(err.splitlines()) == 1


def test_the_server_counts_and_closes_connections_through_waitress_public_names() -> None:
    """`HttpServer` relies on waitress's `active_channels`, `readable` and `close` (no private
    name): open connections are counted there, the connection limit is waitress's own, and a
    shutdown closes every connection and ends the poll loop."""
    from station.http import HttpServer

    def app(environ: dict[str, Any], start_response: Any) -> list[bytes]:
        start_response("200 OK", [("Content-Type", "text/plain")])
        return [b"ok"]

    server = HttpServer(app, 0, "127.0.0.1", connection_limit=6)
    server.start()
    clients = [socket.create_connection(("127.0.0.1", server.port), timeout=5) for _ in range(3)]
    try:
        deadline = time.monotonic() + 10
        while len(server._server.active_channels) < 3 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(server._server.active_channels) == 3
        assert server._server.readable()  # 3 channels + listener + trigger < the limit of 6
        clients.append(socket.create_connection(("127.0.0.1", server.port), timeout=5))
        while len(server._server.active_channels) < 4 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not server._server.readable()  # at waitress's limit: no more accepting
        server.shutdown()
        assert not server.alive()
        for c in clients:  # every connection closed by the server
            assert c.recv(1) == b""
    finally:
        for c in clients:
            c.close()

"""The station's web page in headless Chromium (Playwright), the live stream end to end, and
hostile input on the stream port.

Chromium is Debian's package (/usr/bin/chromium; .ci/browser-setup.sh installs it and the
`playwright` Python package). Without them the browser tests skip locally and FAIL in CI
(CI=true), so they are never silently skipped there.
"""

from __future__ import annotations

import json
import os
import re
import socket
import subprocess
import sys
import zlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from station_served import TIMEOUT_S, Served

from robotlib.log import topics
from robotlib.log.synthetic import write_log
from robotlib.stream import MAGIC, PREFIX, VERSION, encode
from vision.labels import load_mask

# a browser's waits and a live stream's drop counts hold on a machine that gives them the CPU
pytestmark = pytest.mark.realtime

CHROMIUM = "/usr/bin/chromium"
LAUNCH_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
               "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _need_browser() -> None:
    missing = []
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        missing.append("the playwright Python package")
    if not Path(CHROMIUM).exists():
        missing.append(CHROMIUM)
    if missing:
        msg = f"browser test needs {' and '.join(missing)} (run .ci/browser-setup.sh)"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(msg)
        pytest.skip(msg)


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    _need_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS, headless=True)
        yield b
        b.close()


def _listening_addresses(pid: int) -> set[str]:
    """Local addresses of the TCP sockets a process listens on (from /proc)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    out = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            f = line.split()
            if f[3] == "0A" and f[9] in inodes:  # 0A: LISTEN
                out.add(f[1])
    return out


def _shots(tmp_path: Path) -> Path:
    """Where screenshots go: $STATION_SHOTS if set (to look at them), else the test's tmp."""
    d = Path(os.environ.get("STATION_SHOTS", tmp_path))
    d.mkdir(parents=True, exist_ok=True)
    return d


@pytest.fixture()
def synthetic_log(tmp_path: Path) -> Path:
    path = tmp_path / "run.mcap"
    write_log(path, 45, seed=3)
    return path


def test_page_plays_pauses_steps_and_labels(browser, synthetic_log: Path, tmp_path: Path) -> None:
    served = Served([str(synthetic_log), "--paused", "--plugin", "raw", "--plugin", "imitation",
                     "--label-dir", str(tmp_path / "labels")], tmp_path)
    try:
        page = browser.new_page(bypass_csp=True)  # Playwright polls with eval
        page.goto(served.url)
        page.wait_for_selector("#view-raw img", timeout=TIMEOUT_S * 1000)
        assert served.state()["delivered"] == 0  # started paused: nothing delivered
        # step: exactly one frame's messages of the topics the two plugins consume: the frame,
        # joint targets, joint state and controller state (the synthetic log has 10 per frame)
        page.click("#step")
        page.wait_for_function("document.querySelector('#status').dataset.delivered == '4'",
                               timeout=TIMEOUT_S * 1000)
        s = served.state()
        assert s["frame_seq"] == 0 and s["paused"]
        page.click("#step")
        page.wait_for_function("document.querySelector('#status').dataset.delivered == '8'",
                               timeout=TIMEOUT_S * 1000)
        assert served.state()["frame_seq"] == 1
        # the raw view shows the frame: a real PNG of the doubled frame plus its caption
        img = page.wait_for_selector("#view-raw img[data-version]")
        page.wait_for_function("document.querySelector('#view-raw img').naturalWidth > 0")
        assert img.evaluate("e => e.naturalWidth") == 640
        assert "frame 1" in page.inner_text("#view-raw pre")
        # play runs to more frames; pause stops the count
        page.click("#play")
        page.wait_for_function("Number(document.querySelector('#status').dataset.delivered)>40",
                               timeout=TIMEOUT_S * 1000)
        page.click("#pause")
        page.wait_for_function("document.querySelector('#status').dataset.paused == 'true'")
        n = served.state()["delivered"]
        page.wait_for_timeout(400)
        assert served.state()["delivered"] == n
        page.screenshot(path=str(_shots(tmp_path) / "page.png"), full_page=True)
        # labeler: grab the frame, click two seeds, save the mask
        page.click("#label-grab")
        page.wait_for_function("document.querySelector('#label-img').width == 640")
        page.select_option("#label-class", "green")
        page.click("#label-img", position={"x": 40, "y": 40})
        page.wait_for_function("document.querySelector('#label-img').dataset.seeds == '1'")
        page.select_option("#label-class", "red")
        page.click("#label-img", position={"x": 540, "y": 400})
        page.wait_for_function("document.querySelector('#label-img').dataset.seeds == '2'")
        page.fill("#label-name", "frame_a")
        page.click("#label-save")
        page.wait_for_function("document.querySelector('#label-status').dataset.saved")
        page.screenshot(path=str(_shots(tmp_path) / "labeler.png"), full_page=True)
        mask = load_mask(tmp_path / "labels" / "frame_a.png")
        assert mask.shape == (240, 320)
        assert mask[20, 20] == 1 and mask[200, 270] == 2  # green=1, red=2 at the clicks
        assert (mask == 0).any()  # the flood fill stopped somewhere
        assert (tmp_path / "labels" / "frame_a_image.png").is_file()
    finally:
        served.close()


PUBLISHER_SCRIPT = r"""
import json, sys
from robotlib.log.synthetic import messages
from robotlib.stream import Publisher
port, n = int(sys.argv[1]), int(sys.argv[2])
with Publisher(port, queue_size=4096) as pub:
    assert pub.wait_connected(10.0), "no station"
    for topic, msg, t_ns in messages(n, seed=5):
        pub.publish(topic, msg, t_ns)
    pub.flush(10.0)
    s = pub.stats
print(json.dumps(s.__dict__))
"""


def test_live_stream_reaches_the_page_and_counts_match(browser, tmp_path: Path) -> None:
    served = Served(["--listen", "0", "--plugin", "raw", "--plugin", "stick"], tmp_path)
    try:
        assert served.stream_port is not None
        # both sockets are bound to 127.0.0.1 only (0100007F in /proc/net/tcp)
        addrs = _listening_addresses(served.proc.pid)
        assert addrs == {f"0100007F:{served.http_port:04X}", f"0100007F:{served.stream_port:04X}"}
        page = browser.new_page(bypass_csp=True)  # Playwright polls with eval
        page.goto(served.url)
        page.wait_for_selector("#view-raw")
        n_frames = 30
        pub = subprocess.run([sys.executable, "-c", PUBLISHER_SCRIPT, str(served.stream_port),
                              str(n_frames)], capture_output=True, text=True, timeout=60,
                             cwd=tmp_path)
        assert pub.returncode == 0, pub.stderr
        sent = json.loads(pub.stdout)
        per_frame = len(topics.NAMES)  # the synthetic log sends every topic once per frame
        assert sent["published"] == per_frame * n_frames and sent["dropped"] == 0
        s = served.wait_state(lambda s: s["stream"]["received"] >= sent["sent"], "all messages")
        assert s["stream"]["received"] == sent["sent"] == per_frame * n_frames
        assert s["stream"]["received_by_topic"]["/camera/frame"] == n_frames
        assert s["stream"]["rejected"] == 0
        page.wait_for_function(f"document.querySelector('#stream').dataset.received == "
                               f"'{sent['sent']}'", timeout=TIMEOUT_S * 1000)
        page.wait_for_function("document.querySelector('#view-raw pre').textContent"
                               f".includes('frame {n_frames - 1} ')", timeout=TIMEOUT_S * 1000)
        page.wait_for_function("document.querySelector('#view-raw img').naturalWidth == 640")
        page.screenshot(path=str(_shots(tmp_path) / "live.png"), full_page=True)
    finally:
        served.close()


def _hostile_frames(rng: np.random.Generator, n: int) -> list[bytes]:
    """n malformed frames, eight kinds in turn; each is rejected exactly once."""
    good_body = json.dumps({"state": "x"}).encode()
    topic = b"/controller/state"
    frames = []
    for i in range(n):
        kind = i % 8
        if kind == 0:  # random garbage (no magic inside)
            f = rng.integers(0, 256, int(rng.integers(1, 200)), dtype=np.uint8).tobytes()
            f = f.replace(MAGIC, b"XXXX")
        elif kind == 1:  # bad CRC
            f = bytearray(encode("/controller/state", {"state": "ok"}, i))
            f[24] ^= 0xFF
        elif kind == 2:  # bad JSON
            body = b"{not json" + bytes([i % 256])
            f = PREFIX.pack(MAGIC, VERSION, 0, len(topic), len(body), 0, i,
                            zlib.crc32(topic + body)) + topic + body
        elif kind == 3:  # schema violation
            body = json.dumps({"names": ["a"], "positions_rad": [1.0, 2.0]}).encode()
            t = b"/robot/joint_state"
            f = PREFIX.pack(MAGIC, VERSION, 0, len(t), len(body), 0, i,
                            zlib.crc32(t + body)) + t + body
        elif kind == 4:  # unknown topic
            t = b"/not/a/topic"
            f = PREFIX.pack(MAGIC, VERSION, 0, len(t), len(good_body), 0, i,
                            zlib.crc32(t + good_body)) + t + good_body
        elif kind == 5:  # oversized claim (1 GiB payload)
            f = PREFIX.pack(MAGIC, VERSION, 0, len(topic), 2, 1 << 30, i, 0) + topic + b"{}"
        elif kind == 6:  # wrong version
            f = PREFIX.pack(MAGIC, 99, 0, len(topic), len(good_body), 0, i,
                            zlib.crc32(topic + good_body)) + topic + good_body
        else:  # NaN smuggled in
            body = b'{"stick_rad": [NaN, 0, 0, 0]}'
            t = b"/truth/stick_figure"
            f = PREFIX.pack(MAGIC, VERSION, 0, len(t), len(body), 0, i,
                            zlib.crc32(t + body)) + t + body
        frames.append(bytes(f))
    return frames


def test_hostile_input_is_rejected_counted_and_the_station_keeps_serving(tmp_path: Path) -> None:
    served = Served(["--listen", "0", "--plugin", "raw"], tmp_path)
    try:
        rng = np.random.default_rng(11)
        frames = _hostile_frames(rng, 10_000)
        valid = [encode("/controller/state", {"state": f"ok{i}"}, 10_000 + i) for i in range(20)]
        stream = bytearray()
        for i, f in enumerate(frames):
            stream += f
            if i % 500 == 499:  # a valid frame now and then must still get through
                stream += valid[i // 500]
        with socket.create_connection(("127.0.0.1", served.stream_port), timeout=5) as s:
            s.sendall(bytes(stream))
        # plus connections that die mid-frame, and one that sends a truncated prefix
        for k in range(5):
            with socket.create_connection(("127.0.0.1", served.stream_port), timeout=5) as s:
                s.sendall(valid[0][: 10 + k])
        st = served.wait_state(lambda s: s["stream"]["open_connections"] == 0
                               and s["stream"]["received"] >= 20, "the hostile connections")
        stats = st["stream"]
        assert stats["received"] == 20  # every valid frame survived the garbage around it
        by = stats["rejected_by_reason"]
        assert by["truncated"] == 5
        assert by["bad_crc"] == 1250 and by["bad_version"] == 1250 and by["oversized"] == 1250
        assert by["bad_message"] == 4 * 1250  # bad JSON, schema, unknown topic, NaN
        assert by["bad_magic"] == 1250  # each run of garbage once
        assert stats["rejected"] == 10_000 + 5
        assert served.proc.poll() is None  # still up
        # still serving: the page and a fresh, valid stream
        import urllib.request

        with urllib.request.urlopen(served.url, timeout=5) as r:
            assert b"Station" in r.read()
        with socket.create_connection(("127.0.0.1", served.stream_port), timeout=5) as s:
            s.sendall(valid[1] + valid[2])
        served.wait_state(lambda s: s["stream"]["received"] == 22, "valid frames after attack")
    finally:
        served.close()


def test_imitate_publishes_to_a_listening_station(browser, tmp_path: Path) -> None:
    """`robotlib imitate --publish` and `station serve --listen` together: the page shows the
    robot's camera frames arriving and the station receives every message the run sent."""
    served = Served(["--listen", "0", "--plugin", "raw", "--plugin", "stick"], tmp_path)
    try:
        page = browser.new_page(bypass_csp=True)  # Playwright polls with eval
        page.goto(served.url)
        page.wait_for_selector("#view-raw")
        run = subprocess.run(
            [sys.executable, "-m", "robotlib.cli", "imitate", "--figure", "vline", "--backend",
             "kinematic", "--publish", str(served.stream_port), "--out", str(tmp_path / "run")],
            capture_output=True, text=True, timeout=300, cwd=tmp_path)
        assert run.returncode == 0, run.stderr
        m = re.search(r"stream: published (\d+), sent (\d+), dropped (\d+)", run.stdout)
        assert m, run.stdout
        published, sent, dropped = (int(x) for x in m.groups())
        assert dropped == 0 and sent == published > 0
        s = served.wait_state(lambda s: s["stream"]["received"] >= sent, "every message")
        assert s["stream"]["received"] == sent and s["stream"]["rejected"] == 0
        frames = s["stream"]["received_by_topic"]["/camera/frame"]
        metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
        assert frames == metrics["frames"]["total"]
        page.wait_for_function("document.querySelector('#view-raw img') &&"
                               " document.querySelector('#view-raw img').naturalWidth > 0",
                               timeout=TIMEOUT_S * 1000)
        page.wait_for_function(f"document.querySelector('#view-raw pre').textContent"
                               f".includes('frame {frames - 1} ')", timeout=TIMEOUT_S * 1000)
        page.screenshot(path=str(_shots(tmp_path) / "imitate_live.png"), full_page=True)
    finally:
        served.close()


CIRCLE = Path(__file__).resolve().parents[1] / "logs" / "circle.mcap"


def _views_at(frame: int) -> dict[str, tuple[str, np.ndarray]]:
    """Each default plugin's view (text, RGB) at ``frame``, computed here, without the page."""
    from station.cli import DEFAULT_SERVE_PLUGINS
    from station.plugins import PluginHost
    from station.sources import LogSource
    from station.timeline import Timeline, seek

    host = PluginHost.create(list(DEFAULT_SERVE_PLUGINS))
    with LogSource(CIRCLE) as src:
        tl = Timeline.of(src)
        host.set_log_start(tl.start_ns)
        seek(src, host, tl, tl.position_of_frame(frame))
    return {n: (host.render(n).text, host.render(n).image) for n in host.plugins}


def _settled(page, frame: int) -> None:  # type: ignore[no-untyped-def]
    """Wait until the page shows ``frame`` and every view's image and text are of that state."""
    page.wait_for_function(
        """(k) => {
          const tl = document.querySelector('#timeline');
          if (tl.dataset.frame !== String(k)) return false;
          const v = tl.dataset.version;
          return [...document.querySelectorAll('.view')].every((d) =>
            d.dataset.textVersion === v && d.querySelector('img').dataset.loaded === v);
        }""", arg=frame, timeout=TIMEOUT_S * 1000)


def _check_views(page, served: Served, frame: int) -> None:  # type: ignore[no-untyped-def]
    import urllib.request

    import cv2

    expected = _views_at(frame)
    for name, (text, image) in expected.items():
        assert page.inner_text(f"#view-{name} pre") == text, name
        with urllib.request.urlopen(f"{served.url}api/view/{name}.png", timeout=5) as r:
            png = np.frombuffer(r.read(), np.uint8)
        got = cv2.cvtColor(cv2.imdecode(png, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
        assert np.array_equal(got, image), name
    assert f"frame {frame} " in expected["raw"][0]


def test_the_page_seeks_and_every_view_follows(browser, tmp_path: Path) -> None:
    served = Served([str(CIRCLE), "--paused", "--at", "2.0", "--speed", "4"], tmp_path)
    try:
        s = served.state()
        assert s["seekable"] and s["frames"] == 120 and s["frame_index"] == 30  # 2.0 s at 15 fps
        # the page as it is served (its Content-Security-Policy on) shows the timeline
        strict = browser.new_page()
        strict.goto(served.url)
        strict.wait_for_selector("#timeline[data-frame='30']", timeout=TIMEOUT_S * 1000)
        strict.close()
        page = browser.new_page(bypass_csp=True)  # Playwright polls with eval
        page.set_viewport_size({"width": 1500, "height": 1000})
        page.goto(served.url)
        _settled(page, 30)
        _check_views(page, served, 30)
        # the frame field: type a frame, Enter
        page.fill("#frame", "57")
        page.press("#frame", "Enter")
        _settled(page, 57)
        _check_views(page, served, 57)
        page.screenshot(path=str(_shots(tmp_path) / "seek_57.png"), full_page=True)
        # keyboard: Left one back, Right one forward, End and Home
        page.keyboard.press("ArrowLeft")
        _settled(page, 56)
        _check_views(page, served, 56)
        page.keyboard.press("ArrowRight")
        _settled(page, 57)
        page.keyboard.press("End")
        _settled(page, 119)
        _check_views(page, served, 119)  # the execution: joints, drawing
        page.screenshot(path=str(_shots(tmp_path) / "seek_end.png"), full_page=True)
        page.keyboard.press("Home")
        _settled(page, 0)
        # the seek bar: to 5.0 s (frame 75)
        page.eval_on_selector("#seek", "(e) => { e.value = '5.0'; "
                                       "e.dispatchEvent(new Event('change')); }")
        _settled(page, 75)
        _check_views(page, served, 75)
        # Space plays (at 4x) and pauses
        page.keyboard.press("Space")
        page.wait_for_function("Number(document.querySelector('#timeline').dataset.frame) > 80",
                               timeout=TIMEOUT_S * 1000)
        page.keyboard.press("Space")
        page.wait_for_function("document.querySelector('#status').dataset.paused == 'true'")
        assert served.state()["paused"]
    finally:
        served.close()

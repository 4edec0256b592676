"""The station's local web page: live plugin views with play / pause / step, and the labeler.

A WSGI application (`StationApp`, whose docstring lists the endpoints) served by
`station.http.HttpServer` (waitress) on 127.0.0.1 (another address only if the caller passes
one, with a loud warning). Only the station's own page may drive it (`station.http`); a refused
request gets 403 and changes nothing. A pump thread polls the `Player` every ``tick_s`` and
routes the due messages through the `PluginHost`; the page (station/page.py) polls
``/api/state`` and reloads a view's PNG when the state's ``version`` changed. Anything
malformed gets a 4xx with a one-line JSON error, a bug a 500 with one line on stderr; nothing
is evaluated or unpickled.
"""

from __future__ import annotations

import math
import os
import re
import sys
import threading
import time
from collections.abc import Callable
from http import HTTPStatus
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotlib.common.errors import BadInput
from robotlib.common.output_files import check_output_folder
from robotlib.log import topics
from station.http import (
    MAX_BODY_BYTES,
    Forbidden,
    HostPolicy,
    HttpServer,
    dumps,
    loads,
    warn_if_exposed,
)
from station.labeler import (
    DEFAULT_TOLERANCE,
    Seed,
    class_counts,
    classes_to_json,
    colourise,
    seed_mask,
)
from station.outputs import encode_png, write_png_atomic
from station.page import PAGE
from station.plugins import PluginHost
from station.protocol import Message
from station.sources import LOOPBACK, LiveSource, LogSource, Player
from station.timeline import Seeker, Timeline
from vision.colour_table import DEFAULT_CLASSES, ColourClass
from vision.frame import YUV422Frame

MAX_SEEDS = 500
MAX_SPEED = 1000.0  # times the recorded rate
#: A label's name: a plain file name (it names NAME.png and NAME_image.png in the label folder),
#: starting with a letter or digit so that it is never hidden, never `.` or `..`.
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")


def png_bytes(rgb: NDArray[np.uint8]) -> bytes:
    return encode_png(rgb)


class Station:
    """The model behind the page: plugins, player, optional live source, labeler state.

    With a ``log`` (the `LogSource` the player reads) the station can seek: `seek_frame` and
    `seek_time` put every plugin into the state at the new position (station/timeline.py) and
    playback goes on from there. A live stream cannot seek.
    """

    def __init__(self, host: PluginHost, player: Player, live: LiveSource | None = None,
                 label_dir: str | Path = "labels",
                 classes: tuple[ColourClass, ...] = DEFAULT_CLASSES,
                 label_image: YUV422Frame | None = None, source_name: str = "",
                 tick_s: float = 0.03, log: LogSource | None = None) -> None:
        self.host, self.player, self.live = host, player, live
        self.log = log
        self.timeline = Timeline.of(log) if log is not None else None
        if self.timeline is not None:
            host.set_log_start(self.timeline.start_ns)
        self.position_ns: int | None = None  # log time of the last message shown
        self._seeker: Seeker | None = None
        self.last_seek_ms: float | None = None
        self.label_dir = Path(label_dir)
        self.classes = classes
        self.label_image = label_image
        self.source_name = source_name
        self.tick_s = tick_s
        self.version = 0
        self.lock = threading.RLock()
        self._last_frame: Message | None = None
        self._png_cache: dict[str, tuple[int, bytes, str]] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._pump, daemon=True, name="station-pump")

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)

    def _pump(self) -> None:
        while not self._stop.is_set():
            self.pump_once()
            self._stop.wait(self.tick_s)

    def pump_once(self) -> int:
        with self.lock:  # a seek must not interleave with a poll of the old position
            msgs = self.player.poll()
            if msgs:
                for m in msgs:
                    self.host.dispatch(m)
                    if m.topic == topics.FRAME:
                        self._last_frame = m
                self.position_ns = msgs[-1].log_time_ns
                self.version += 1
        return len(msgs)

    # --- seeking -------------------------------------------------------------------------
    def _seekable(self) -> tuple[LogSource, Timeline]:
        if self.log is None or self.timeline is None:
            raise BadInput("a live stream cannot seek")
        return self.log, self.timeline

    def seek_to(self, position_ns: int) -> None:
        """Show the state at ``position_ns`` and go on playing (or stay paused) from there."""
        log, tl = self._seekable()
        t0 = time.perf_counter()
        with self.lock:
            last: Message | None = None
            if self._seeker is None:
                self._seeker = Seeker(log, self.host, tl)
            for m in self._seeker.seek(position_ns):
                if m.topic == topics.FRAME:
                    last = m
            if last is None:  # started from a keyframe: the frame shown is before it
                k = tl.frame_at(position_ns)
                if k is not None:
                    t = tl.frame_times_ns[k]
                    last = next(log.between([topics.FRAME], t, t + 1), None)
            self._last_frame = last
            self.player.restart(log.between(log.topics, position_ns + 1, None))
            self.position_ns = position_ns
            self.version += 1
        self.last_seek_ms = 1000 * (time.perf_counter() - t0)

    def seek_frame(self, k: int) -> None:
        self.seek_to(self._seekable()[1].position_of_frame(k))

    def seek_time(self, t_s: float) -> None:
        self.seek_to(self._seekable()[1].position_of_time(t_s))

    # --- views ---------------------------------------------------------------------------
    def view_png(self, name: str) -> tuple[bytes, str]:
        with self.lock:
            cached = self._png_cache.get(name)
            if cached and cached[0] == self.version:
                return cached[1], cached[2]
            view = self.host.render(name)
            data = png_bytes(view.image)
            self._png_cache[name] = (self.version, data, view.text)
            return data, view.text

    def state(self) -> dict[str, Any]:
        with self.lock:
            p = self.player
            out: dict[str, Any] = {
                "source": self.source_name, "version": self.version,
                "delivered": p.delivered, "paused": p.paused, "speed": p.speed,
                "finished": p.finished, "live": self.live is not None,
                "plugins": [{"name": n, "title": pl.title, "topics": list(pl.topics),
                             "consumed": pl.consumed}
                            for n, pl in self.host.plugins.items()],
                "frame_seq": (self._last_frame.data["seq"] if self._last_frame else None),
                "label_image": self.label_image is not None,
                "seekable": self.timeline is not None,
            }
            tl = self.timeline
            if tl is not None:
                pos = self.position_ns
                out.update({
                    "frames": tl.n_frames, "duration_s": tl.duration_s,
                    "t_s": None if pos is None else tl.relative_s(pos),
                    "frame_index": None if pos is None else tl.frame_at(pos),
                    "last_seek_ms": self.last_seek_ms})
        if self.live is not None:
            out["stream"] = self.live.stats.to_json()
        return out

    def control(self, body: dict[str, Any]) -> dict[str, Any]:
        action = body.get("action")
        if "speed" in body:
            speed = body["speed"]
            if speed is not None and (isinstance(speed, bool) or not isinstance(speed, int | float)
                                      or not math.isfinite(speed) or not 0 <= speed <= MAX_SPEED):
                raise BadInput(f"speed must be a number in 0..{MAX_SPEED} or null, "
                               f"got {speed!r}"[:120])
            self.player.set_speed(speed)
        if action == "play":
            self.player.play()
        elif action == "pause":
            self.player.pause()
        elif action == "step":
            n = body.get("n", 1)
            if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 1000:
                raise BadInput(f"step n must be an int in 1..1000, got {n!r}"[:120])
            self.player.step(n)
            self.pump_once()
        elif action == "seek":
            if ("frame" in body) == ("t_s" in body):
                raise BadInput("seek takes a frame (index from 0) or t_s (seconds), not both")
            if "frame" in body:
                self.seek_frame(body["frame"])
            else:
                self.seek_time(body["t_s"])
        elif action is not None:
            raise BadInput(f"unknown action {action!r}; use play, pause, step or seek"[:120])
        return self.state()

    # --- labeler -------------------------------------------------------------------------
    def grab(self) -> dict[str, Any]:
        with self.lock:
            if self._last_frame is None:
                raise BadInput("no camera frame has arrived yet")
            d = self._last_frame.data
            self.label_image = YUV422Frame.from_bytes(d["data"], d["width_px"], d["height_px"])
            return {"width_px": d["width_px"], "height_px": d["height_px"], "seq": d["seq"]}

    def _label_frame(self) -> YUV422Frame:
        if self.label_image is None:
            raise BadInput("no image to label: grab a camera frame first")
        return self.label_image

    def label_image_png(self) -> bytes:
        return png_bytes(self._label_frame().to_rgb())

    def _seeds(self, body: dict[str, Any]) -> tuple[list[Seed], int]:
        raw = body.get("seeds")
        if not isinstance(raw, list) or len(raw) > MAX_SEEDS:
            raise BadInput(f"seeds must be a list of at most {MAX_SEEDS} [x, y, class]")
        seeds = []
        for s in raw:
            if not (isinstance(s, list) and len(s) == 3 and all(
                    isinstance(v, int) and not isinstance(v, bool) for v in s[:2])
                    and isinstance(s[2], str)):
                raise BadInput(f"a seed is [x, y, class], got {s!r}"[:120])
            seeds.append(Seed(s[0], s[1], s[2]))
        tol = body.get("tolerance", DEFAULT_TOLERANCE)
        if not isinstance(tol, int) or isinstance(tol, bool):
            raise BadInput(f"tolerance must be an int, got {tol!r}")
        return seeds, tol

    def mask_preview_png(self, body: dict[str, Any]) -> bytes:
        frame = self._label_frame()
        seeds, tol = self._seeds(body)
        mask = seed_mask(frame, seeds, self.classes, tol)
        rgb = frame.to_rgb().astype(np.float32)
        col = colourise(mask, self.classes).astype(np.float32)
        labelled = (mask > 0)[..., None]
        out = np.where(labelled, 0.35 * rgb + 0.65 * col, rgb).astype(np.uint8)
        return png_bytes(out)

    def save_mask(self, body: dict[str, Any]) -> dict[str, Any]:
        frame = self._label_frame()
        seeds, tol = self._seeds(body)
        name = body.get("name", "mask")
        if not isinstance(name, str) or not _NAME.match(name):
            raise BadInput("a label name is 1-64 characters of letters, digits, _ . - starting "
                           "with a letter or digit")
        overwrite = body.get("overwrite", False)
        if not isinstance(overwrite, bool):
            raise BadInput(f"overwrite must be true or false, got {overwrite!r}")
        mask = seed_mask(frame, seeds, self.classes, tol)
        folder = check_output_folder(self.label_dir, (), what="the label folder")
        targets = (self.label_dir / f"{name}.png", self.label_dir / f"{name}_image.png")
        taken = [p.name for p in targets if os.path.lexists(p)]
        if taken and not overwrite:  # both checked before either is written
            raise BadInput(f"the label {name!r} exists ({', '.join(taken)}): choose another "
                           "name, or save with overwrite")
        folder.mkdir(parents=True, exist_ok=True)
        mask_path = write_png_atomic(targets[0], mask, rgb=False, what="label mask",
                                     overwrite=overwrite)
        image_path = write_png_atomic(targets[1], frame.to_rgb(), what="label image",
                                      overwrite=overwrite)
        return {"mask": str(mask_path), "image": str(image_path),
                "counts": class_counts([mask], self.classes)}


class StationApp:
    """The WSGI application of the page and its API (endpoints below);
    every request passes the checks of `station.http` first.

    Endpoints (JSON unless said):

    - ``GET /`` the page; ``GET /api/state`` playback, counts and the live stream's statistics;
    - ``GET /api/view/NAME.png`` a plugin's current view (PNG), ``GET /api/text/NAME`` its text;
    - ``POST /api/control`` ``{"action": "play" | "pause" | "step", "speed": S}``, or ``{"action":
      "seek", "frame": K}`` / ``{"action": "seek", "t_s": T}`` (a log only: every view then shows
      the state at frame K, or at T seconds from the log start);
    - ``GET /api/label/classes``; ``GET /api/label/image.png`` the image being labelled (the latest
      camera frame when grabbed, or the ``--label-image`` file); ``POST /api/label/grab`` take the
      latest camera frame; ``POST /api/label/mask`` ``{"seeds": [[x, y, "class"], ...],
      "tolerance": T}`` -> PNG preview; ``POST /api/label/save`` the same plus ``"name"`` -> writes
      NAME.png (mask) and NAME_image.png (the image, RGB) into the label folder, answers the class
      counts; a name already saved is refused (400) unless ``"overwrite": true``.
    """

    def __init__(self, station: Station, policy: HostPolicy) -> None:
        self.station, self.policy = station, policy

    def __call__(self, environ: dict[str, Any], start_response: Callable[..., Any]
                 ) -> list[bytes]:
        method = environ.get("REQUEST_METHOD", "")
        path = environ.get("PATH_INFO", "") or "/"
        try:
            self.policy.check_host(environ.get("HTTP_HOST"))
            if method in ("GET", "HEAD"):
                status, body, ctype = self._get(path)
            elif method == "POST":
                self.policy.check_origin(environ.get("HTTP_ORIGIN"),
                                         environ.get("HTTP_SEC_FETCH_SITE"))
                ctype_in = environ.get("CONTENT_TYPE", "").split(";", 1)[0].strip().lower()
                if ctype_in != "application/json":
                    raise _HttpError(HTTPStatus.UNSUPPORTED_MEDIA_TYPE,
                                     "POST bodies are JSON (Content-Type: application/json)")
                status, body, ctype = self._post(path, loads(_read_body(environ)))
            else:
                raise _HttpError(HTTPStatus.METHOD_NOT_ALLOWED, f"{method[:16]} is not served")
        except Forbidden as exc:
            status, body, ctype = _error(HTTPStatus.FORBIDDEN, str(exc))
        except _HttpError as exc:
            status, body, ctype = _error(exc.status, exc.message)
        except BadInput as exc:
            status, body, ctype = _error(HTTPStatus.BAD_REQUEST, str(exc))
        except Exception as exc:  # noqa: BLE001 - one line on stderr, never a traceback page
            print(f"station: internal error on {method[:8]} {path[:80]}: "
                  f"{type(exc).__name__}: {exc}"[:300], file=sys.stderr, flush=True)
            status, body, ctype = _error(HTTPStatus.INTERNAL_SERVER_ERROR, "internal error")
        headers = [("Content-Type", ctype), ("Content-Length", str(len(body))),
                   ("Cache-Control", "no-store"), ("X-Content-Type-Options", "nosniff"),
                   ("X-Frame-Options", "DENY"), ("Referrer-Policy", "no-referrer"),
                   ("Content-Security-Policy", CSP)]
        start_response(f"{int(status)} {HTTPStatus(status).phrase}", headers)
        return [b""] if method == "HEAD" else [body]

    def _get(self, path: str) -> tuple[int, bytes, str]:
        st = self.station
        if path in ("/", "/index.html"):
            return 200, PAGE.encode(), "text/html; charset=utf-8"
        if path == "/api/state":
            return 200, dumps(st.state()), JSON
        if path.startswith("/api/view/") and path.endswith(".png"):
            data, _ = st.view_png(path[len("/api/view/"):-4])
            return 200, data, "image/png"
        if path.startswith("/api/text/"):
            _, text = st.view_png(path[len("/api/text/"):])
            return 200, dumps({"version": st.version, "text": text}), JSON
        if path == "/api/label/classes":
            return 200, dumps(classes_to_json(st.classes)), JSON
        if path == "/api/label/image.png":
            return 200, st.label_image_png(), "image/png"
        raise _HttpError(HTTPStatus.NOT_FOUND, f"no such page {path[:80]}")

    def _post(self, path: str, body: dict[str, Any]) -> tuple[int, bytes, str]:
        st = self.station
        if path == "/api/control":
            return 200, dumps(st.control(body)), JSON
        if path == "/api/label/grab":
            return 200, dumps(st.grab()), JSON
        if path == "/api/label/mask":
            return 200, st.mask_preview_png(body), "image/png"
        if path == "/api/label/save":
            return 200, dumps(st.save_mask(body)), JSON
        raise _HttpError(HTTPStatus.NOT_FOUND, f"no such endpoint {path[:80]}")


JSON = "application/json"
CSP = ("default-src 'self'; script-src 'self' 'unsafe-inline'; style-src 'self' 'unsafe-inline'; "
       "img-src 'self' blob:; connect-src 'self'; frame-ancestors 'none'; form-action 'none'")


class _HttpError(Exception):
    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status, self.message = status, message


def _error(status: int, message: str) -> tuple[int, bytes, str]:
    return status, dumps({"error": message[:300]}), JSON


def _read_body(environ: dict[str, Any]) -> bytes:
    try:
        n = int(environ.get("CONTENT_LENGTH") or 0)
    except ValueError:
        raise BadInput("bad Content-Length") from None
    if not 0 <= n <= MAX_BODY_BYTES:
        raise BadInput(f"request body over {MAX_BODY_BYTES} bytes")
    stream = environ["wsgi.input"]
    data = stream.read(n) if n else b""
    return bytes(data)


def make_server(station: Station, port: int = 0, bind: str = LOOPBACK) -> HttpServer:
    """An HTTP server for ``station`` on ``bind:port`` (not started; `serve` runs it)."""
    app = StationApp(station, HostPolicy(bind, port))
    server = HttpServer(app, port, bind)
    app.policy = HostPolicy(bind, server.port)  # port 0: the port actually bound
    return server


def serve(station: Station, server: HttpServer, max_seconds: float | None = None) -> None:
    """Run until interrupted (or for ``max_seconds``), then stop everything."""
    warn_if_exposed("web page", server.bind, server.port)
    station.start()
    server.start()
    deadline = None if max_seconds is None else time.monotonic() + max_seconds
    try:
        while deadline is None or time.monotonic() < deadline:
            server.join(0.5)
            if not server.alive():
                break
    except KeyboardInterrupt:
        pass
    finally:
        server.shutdown()
        station.stop()
        if station.live is not None:
            station.live.close()

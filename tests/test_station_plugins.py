"""Station plugins: discovery through the `station.plugins` entry points (built-ins and a
third-party plugin installed for the test), the host's routing, and each built-in's view
checked against what the log says."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from station.demo import write_demo_log
from station.labeler import Seed, seed_mask
from station.plugins import BUILTIN_ENTRY_POINTS, PluginHost, discover, plugin_class
from station.plugins.imitation import Imitation
from station.protocol import Message
from station.render import render_log
from station.sources import LogSource
from vision import table_file
from vision.colour_table import DEFAULT_CLASSES
from vision.frame import YUV422Frame
from vision.table_training import train_colour_table

BUILTINS = {"raw", "vision", "stick", "imitation", "drawing"}

PLUGIN_SOURCE = textwrap.dedent('''
    """A tiny third-party station plugin: counts the messages of one topic."""
    import numpy as np
    from station.plugins import Plugin, View

    class Counter(Plugin):
        name = "counter"
        title = "counts controller states"
        topics = ("/controller/state",)

        def __init__(self, options=None):
            super().__init__(options)
            self.n = 0

        def consume(self, message):
            self.n += 1

        def render(self):
            return View(np.full((4, 4, 3), min(self.n, 255), np.uint8), f"{self.n} states")
''')


def _write_dist(site: Path, name: str = "station_counter") -> None:
    """An installed distribution (dist-info with entry_points.txt), as pip leaves it."""
    (site / f"{name}.py").write_text(PLUGIN_SOURCE)
    info = site / f"{name}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[station.plugins]\ncounter = {name}:Counter\n")
    (info / "RECORD").write_text("")


@pytest.fixture()
def demo_log(tmp_path: Path) -> Path:
    return write_demo_log(tmp_path / "demo.mcap", n_frames=40, figure="circle", seed=1)


def test_builtins_are_listed_through_entry_points() -> None:
    infos = {i.name: i for i in discover()}
    assert BUILTINS | {"fuzzy", "msi"} <= set(infos)  # the result plugins: test_station_results
    for name in BUILTINS:
        assert infos[name].builtin and infos[name].error is None and infos[name].topics
    assert {ep.group for ep in BUILTIN_ENTRY_POINTS} == {"station.plugins"}


def test_a_third_party_plugin_is_discovered_and_runs(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    assert "counter" not in {i.name for i in discover()}
    _write_dist(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    infos = {i.name: i for i in discover()}
    assert infos["counter"].topics == ("/controller/state",) and not infos["counter"].builtin
    host = PluginHost.create(["counter", "raw"])
    for i in range(7):
        host.dispatch(Message("/controller/state", i, {"state": "x"}))
    assert host.render("counter").text == "7 states"
    assert host.plugins["raw"].consumed == 0  # the raw plugin never saw those topics


def _wheel(folder: Path) -> Path:
    """A pure-Python wheel of the tiny plugin (a wheel is a zip; no build backend needed)."""
    import base64
    import hashlib
    import zipfile

    files = {
        "station_counter.py": PLUGIN_SOURCE,
        "station_counter-0.1.dist-info/METADATA":
            "Metadata-Version: 2.1\nName: station-counter\nVersion: 0.1\n",
        "station_counter-0.1.dist-info/WHEEL":
            "Wheel-Version: 1.0\nGenerator: test\nRoot-Is-Purelib: true\nTag: py3-none-any\n",
        "station_counter-0.1.dist-info/entry_points.txt":
            "[station.plugins]\ncounter = station_counter:Counter\n",
    }
    path = folder / "station_counter-0.1-py3-none-any.whl"
    record = []
    with zipfile.ZipFile(path, "w") as z:
        for name, text in files.items():
            data = text.encode()
            z.writestr(name, data)
            digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=")
            record.append(f"{name},sha256={digest.decode()},{len(data)}")
        record.append("station_counter-0.1.dist-info/RECORD,,")
        z.writestr("station_counter-0.1.dist-info/RECORD", "\n".join(record) + "\n")
    return path


def test_a_plugin_installed_with_pip_is_listed_by_the_command(tmp_path: Path) -> None:
    target = tmp_path / "site"
    pip = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                          "--no-index", "--disable-pip-version-check", "--target", str(target),
                          str(_wheel(tmp_path))], capture_output=True, text=True, timeout=120)
    assert pip.returncode == 0, pip.stderr
    assert (target / "station_counter-0.1.dist-info" / "entry_points.txt").is_file()
    out = subprocess.run([sys.executable, "-m", "station.cli", "plugins"], capture_output=True,
                         text=True, env={"PYTHONPATH": str(target), "PATH": "/usr/bin"},
                         timeout=60)
    assert out.returncode == 0, out.stderr
    lines = {line.split()[0]: line for line in out.stdout.splitlines()}
    assert "counts controller states" in lines["counter"] and "built-in" not in lines["counter"]
    assert BUILTINS <= set(lines)


def test_a_broken_plugin_is_reported_not_fatal(tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    info = tmp_path / "broken-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: broken\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[station.plugins]\nbroken = no_such_module:X\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    infos = {i.name: i for i in discover()}
    assert "ModuleNotFoundError" in (infos["broken"].error or "")
    assert BUILTINS <= {n for n, i in infos.items() if i.error is None}
    with pytest.raises(BadInput, match="cannot be loaded"):
        plugin_class("broken")
    with pytest.raises(BadInput, match="unknown plugin"):
        plugin_class("nope")


def _host_after(log: Path, names: list[str], options: dict | None = None) -> PluginHost:
    host = PluginHost.create(names, options)
    with LogSource(log) as src:
        for m in src:
            host.dispatch(m)
    return host


def test_raw_view_is_the_frame(demo_log: Path) -> None:
    host = _host_after(demo_log, ["raw"])
    view = host.render("raw")
    with LogSource(demo_log, ["/camera/frame"]) as src:
        last = list(src)[-1].data
    rgb = YUV422Frame.from_bytes(last["data"], 320, 240).to_rgb()
    body = view.image[-480:]  # under the caption strip, enlarged 2x
    assert body.shape == (480, 640, 3)
    assert np.array_equal(body[::2, ::2], rgb)
    assert "frame 39" in view.text


def _demo_table(msgs: list, folder: Path) -> str:
    """A colour table trained on the demo log's first frame, seeded at its logged markers;
    returns its file."""
    frame = YUV422Frame.from_bytes(msgs[0].data["data"], 320, 240)
    mk = msgs[1].data
    seeds = [Seed(round(mk[j]["u_px"]), round(mk[j]["v_px"]), c)
             for j, c in (("shoulder", "green"), ("elbow", "red"), ("wrist", "yellow"))]
    seeds.append(Seed(5, 5, "black"))  # the background, so that it is not a marker colour
    mask = seed_mask(frame, seeds, DEFAULT_CLASSES, tolerance=30)
    table_file.save(train_colour_table([frame], [mask], seed=0, bits=5), folder / "t.npz")
    return str(folder / "t.npz")


def test_vision_tester_classifies_with_a_table_and_labels_markers(demo_log: Path,
                                                                  tmp_path: Path) -> None:
    with LogSource(demo_log, ["/camera/frame", "/vision/markers"]) as src:
        msgs = list(src)
    host = _host_after(demo_log, ["vision"], {"table": _demo_table(msgs, tmp_path)})
    view = host.render("vision")
    last = msgs[-1].data
    img = view.image[22:]  # below the caption
    for joint, colour in (("shoulder", (0, 200, 0)), ("elbow", (230, 0, 0)),
                          ("wrist", (250, 220, 0))):
        u, v = round(2 * last[joint]["u_px"]), round(2 * last[joint]["v_px"])
        # inside the disc, a few pixels from the centre cross: the class's display colour
        assert tuple(img[v + 4, u - 4]) == colour, joint
    assert "3 blobs" in view.text and "shoulder (" in view.text


def test_vision_tester_runs_the_vision_chain_where_the_log_has_no_blobs(demo_log: Path,
                                                                        tmp_path: Path) -> None:
    """Frames alone: the tester finds the blobs and the markers with the product's chain
    (MarkerFinder) where the log's own are."""
    with LogSource(demo_log, ["/camera/frame", "/vision/markers"]) as src:
        msgs = list(src)
    host = PluginHost.create(["vision"], {"table": _demo_table(msgs, tmp_path)})
    for m in msgs:
        if m.topic == "/camera/frame":
            host.dispatch(m)
    logged = [m.data for m in msgs if m.topic == "/vision/markers"][-1]
    text = host.render("vision").text
    assert "3 blobs" in text, text
    found = text.split("markers: ")[1]
    for joint in ("shoulder", "elbow", "wrist"):
        u, v = (float(x) for x in found.split(f"{joint} (")[1].split(")")[0].split(", "))
        assert abs(u - logged[joint]["u_px"]) < 1.5 and abs(v - logged[joint]["v_px"]) < 1.5


def test_stick_view_errors_match_the_log(demo_log: Path) -> None:
    host = _host_after(demo_log, ["stick"])
    plugin = host.plugins["stick"]
    errs = plugin.errors_deg()
    # perceived = true + 0.03 rad noise per angle; the robot is the closed form of perceived
    assert 0.0 < errs["perceived"][0] < 10.0 and 0.0 < errs["perceived"][1] < 10.0
    assert errs["robot"][0] < 15.0
    assert "perceived vs true" in host.render("stick").text


def test_imitation_view_smooths_with_the_main_jobs_centred_average() -> None:
    # the view uses robotlib.pipeline.smooth (tested in test_postprocess.py): a centred
    # window has an odd length
    with pytest.raises(BadInput, match="window must be odd"):
        Imitation({"window": "4"})
    assert Imitation({"window": "7"}).window == 7


def test_imitation_and_drawing_views(demo_log: Path) -> None:
    host = _host_after(demo_log, ["imitation", "drawing"])
    imit = host.plugins["imitation"]
    assert len(imit.targets) == 40 and len(imit.measured) == 40
    assert imit.names == ("RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll")
    assert "40 targets, 9 after spacing" in host.render("imitation").text
    text = host.render("drawing").text
    assert "demonstrated (true wrist): 40 points, class circle" in text
    err = float(text.split("shape error ")[1].split()[0])
    assert err < 0.3  # the robot's hand follows the circle


def test_bad_plugin_options_are_bad_input(tmp_path: Path) -> None:
    with pytest.raises(BadInput):
        PluginHost.create(["imitation"], {"window": "zero"})
    with pytest.raises(BadInput):
        PluginHost.create(["vision"], {"table": str(tmp_path / "none.npz")})
    with pytest.raises(BadInput):
        PluginHost.create([])


@pytest.mark.parametrize("plugin", sorted(BUILTINS))
def test_render_writes_a_readable_png_per_plugin(plugin: str, demo_log: Path,
                                                 tmp_path: Path) -> None:
    import cv2

    res = render_log(demo_log, plugin, tmp_path / "out", every=20)
    assert [p.name for p in res.paths] == [f"{plugin}_000020.png", f"{plugin}_000040.png"]
    img = cv2.imread(str(res.paths[-1]))
    assert img is not None and img.shape[0] > 200 and img.shape[1] > 300
    assert img.std() > 10  # not a blank canvas
    with pytest.raises(BadInput, match="either"):
        render_log(demo_log, plugin, tmp_path / "o2", at_s=1.0, every=2)


def test_imitation_shows_a_logged_plan_as_a_plan() -> None:
    """Targets logged in one burst (the controller's post-processed plan) are not re-smoothed;
    they are spread over the joint states that follow them."""
    host = PluginHost.create(["imitation"])
    names = ["a", "b"]
    for k in range(12):  # the plan: 12 targets within a millisecond
        host.dispatch(Message("/robot/joint_targets", 10**9 + k * 1000,
                              {"names": names, "positions_rad": [0.1 * k, -0.1 * k],
                               "target_index": k}))
    for i in range(30):  # then 2 s of execution
        host.dispatch(Message("/robot/joint_state", 2 * 10**9 + i * 66_666_667,
                              {"names": names, "positions_rad": [0.04 * i, -0.04 * i]}))
    plugin = host.plugins["imitation"]
    assert plugin.is_plan()
    text = host.render("imitation").text
    assert text.startswith("12 planned targets, shown spread over 1.00-2.93 s")
    assert "after spacing" not in text


def test_a_pen_that_left_no_ink_is_no_drawing_not_the_hand_path() -> None:
    """A log with pen messages but no pen-down sample (the pen never touched the board) shows
    no drawing: not the hand's forward-model path, no class, no shape error."""
    host = PluginHost.create(["drawing"])
    names = ["RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll"]
    for i in range(40):  # a demonstrated circle
        a = 2 * np.pi * i / 40
        host.dispatch(Message("/truth/markers", i * 10**8,
                              {"wrist_m": [0.4, -0.1 * np.cos(a), 0.1 * np.sin(a)]}))
    for i in range(30):  # the robot's arm moved, its pen touching nothing
        q = [0.3 + 0.01 * i, -0.5, 0.5, 0.8 + 0.01 * i]
        host.dispatch(Message("/robot/joint_state", 5 * 10**9 + i * 10**7,
                              {"names": names, "positions_rad": q}))
        host.dispatch(Message("/robot/pen", 5 * 10**9 + i * 10**7, {"samples": [
            {"u_m": float("nan"), "v_m": float("nan"), "down": False}]}))
    text = host.render("drawing").text
    assert "no drawing: the robot's pen left no ink: nothing drawn" in text
    assert "shape error" not in text and "hand" not in text
    # without pen messages (a backend that cannot draw) the hand's path is shown instead
    host = PluginHost.create(["drawing"])
    for i in range(30):
        host.dispatch(Message("/robot/joint_state", i * 10**7, {
            "names": names, "positions_rad": [0.3 + 0.01 * i, -0.5, 0.5, 0.8]}))
    assert "drawn by the robot (hand, no pen): 30 points" in host.render("drawing").text


def test_views_stack_top_aligned_side_by_side_and_left_aligned_one_above_the_other() -> None:
    from station import draw

    a = np.full((2, 3, 3), 10, np.uint8)
    b = np.full((4, 1, 3), 20, np.uint8)
    white = np.array(draw.BG, np.uint8)
    side = draw.hstack([a, b], gap_px=2)
    assert side.shape == (4, 6, 3)
    assert (side[:2, :3] == 10).all() and (side[2:, :3] == white).all()  # padded below
    assert (side[:, 3:5] == white).all() and (side[:, 5] == 20).all()
    tall = draw.vstack([a, b], gap_px=1)
    assert tall.shape == (7, 3, 3) and tall.flags.c_contiguous
    assert (tall[:2] == 10).all() and (tall[2] == white).all()
    assert (tall[3:, 0] == 20).all() and (tall[3:, 1:] == white).all()  # padded to the right


def test_the_drawing_names_the_program_the_ink_holds_and_reads_it_again_as_it_grows() -> None:
    """Ink of two figures side by side (a circle, then a line to the right, the pen lifted
    between) is read as a program of two; a third figure drawn later is in the next render."""
    host = PluginHost.create(["drawing"])
    t = [0]

    def stroke(points: np.ndarray) -> None:
        samples = [{"u_m": float(u), "v_m": float(v), "down": True} for u, v in points]
        samples.append({"u_m": float("nan"), "v_m": float("nan"), "down": False})
        t[0] += 10**8
        host.dispatch(Message("/robot/pen", t[0], {"samples": samples}))

    a = np.linspace(0.0, 2 * np.pi, 60)
    stroke(np.column_stack([-0.06 + 0.02 * np.cos(a), 0.02 * np.sin(a)]))
    stroke(np.column_stack([np.linspace(0.0, 0.04, 30), np.zeros(30)]))
    first = host.render("drawing").text
    (line,) = [li for li in first.splitlines() if li.startswith("robot's program:")]
    assert line.count(",") == 1 and "circle" in line and "line" in line, line
    assert host.render("drawing").text == first  # nothing new: the same reading
    stroke(np.column_stack([np.full(30, 0.1), np.linspace(-0.02, 0.02, 30)]))
    (line,) = [li for li in host.render("drawing").text.splitlines()
               if li.startswith("robot's program:")]
    assert line.count(",") == 2, line

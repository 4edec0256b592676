"""`robotlib msi`: outputs, summary, and one-line errors for bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from robotlib.cli import main
from robotlib.msi.experiment import MsiConfig, run_trials, trial_frames
from robotlib.msi.world import save_gif, save_png


def test_msi_writes_metrics_and_plot(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["msi", "--search", "exhaustive", "--trials", "3", "--seed", "4", "--no-animation",
               "--out", str(out)])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["trials"] == 3 and m["targets"] == 5 and m["search"] == "exhaustive"
    assert 0.0 <= m["accuracy"] <= 1.0
    for key in ("fraction_observed_when_correct", "final_error_fraction_of_board"):
        assert set(m[key]) >= {"median", "p90"}
    assert "accuracy" in capsys.readouterr().out
    with Image.open(out / "inference.png") as im:
        assert im.size[0] > 300 and np.asarray(im.convert("L")).std() > 10


def test_gif_and_png_of_a_trial(tmp_path):
    cfg = MsiConfig(search="sgd")
    trial = run_trials(cfg, 1, seed=3)[0]
    frames = trial_frames(trial, cfg, hold=2)
    picked = [frames[0], frames[trial.n_steps // 2], frames[trial.n_steps]]
    gif = save_gif(tmp_path / "t.gif", trial.scene, cfg.geometry, picked + picked[-1:])
    png = save_png(tmp_path / "t.png", trial.scene, cfg.geometry, picked)
    with Image.open(gif) as im:
        # Pillow may merge the held (identical) last frame into one longer frame
        durations = []
        for i in range(im.n_frames):
            im.seek(i)
            durations.append(im.info["duration"])
        assert im.n_frames >= 3 and sum(durations) == 4 * 250  # 4 frames at 4 fps
        im.seek(0)
        first = np.asarray(im.convert("RGB"), dtype=float)
        im.seek(2)
        last = np.asarray(im.convert("RGB"), dtype=float)
    assert np.abs(first - last).mean() > 0.5  # the arms moved between the frames
    with Image.open(png) as im:
        assert im.size[0] > 3 * 300
    assert "right" in frames[-1].caption or "wrong" in frames[-1].caption


@pytest.mark.slow
def test_msi_writes_the_animation(tmp_path):
    out = tmp_path / "run"
    assert main(["msi", "--search", "exhaustive", "--trials", "3", "--out", str(out)]) == 0
    k = json.loads((out / "metrics.json").read_text())["animated_trial"]
    with Image.open(out / f"trial{k}.gif") as gif:
        assert gif.n_frames > 10
    assert (out / f"trial{k}.png").stat().st_size > 10_000


def test_msi_noise_sweep_runs_both_searches(tmp_path):
    out = tmp_path / "sweep"
    rc = main(["msi", "--search", "sgd", "--trials", "2", "--sweep", "0.04,0,0.04",
               "--sweep-trials", "2", "--no-animation", "--out", str(out)])
    assert rc == 0
    sweep = json.loads((out / "noise_sweep.json").read_text())
    assert [(r["search"], r["noise_m"]) for r in sweep["rows"]] == [
        ("exhaustive", 0.0), ("exhaustive", 0.04), ("sgd", 0.0), ("sgd", 0.04)]
    assert (out / "noise_sweep.png").stat().st_size > 10_000
    assert not list(out.glob("*.gif"))


@pytest.mark.parametrize(
    "extra, word",
    [(["--targets", "0"], "targets"), (["--noise", "-0.1"], "noise"),
     (["--noise", "nan"], "noise"), (["--trials", "0"], "trials"),
     (["--sweep", "a,b"], "sweep"), (["--sweep", "0.1,-1"], "sweep"),
     (["--sweep-trials", "0"], "sweep-trials"), (["--delay", "-2"], "delay"),
     (["--seed", "-1"], "seed"), (["--targets", "101"], "targets")],
)
def test_msi_bad_input_is_one_line_and_exit_2(tmp_path, capsys, extra, word):
    rc = main(["msi", "--search", "exhaustive", "--out", str(tmp_path / "x"), *extra])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and word in err and "Traceback" not in err


def test_msi_unknown_search_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["msi", "--search", "bogus", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "bogus" in capsys.readouterr().err


def test_msi_out_must_be_a_directory(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["msi", "--search", "exhaustive", "--trials", "1", "--out", str(f)]) == 2

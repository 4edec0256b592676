"""tools/eval_headline.py: an evaluation's headline figures, every cell counted."""

import json
import subprocess
import sys
from pathlib import Path

TOOL = Path(__file__).resolve().parents[1] / "tools" / "eval_headline.py"


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True,
                          timeout=60)


def test_the_headline_names_failed_and_inkless_cells(tmp_path):
    rec = {"judged": 3, "correct": 1,
           "per_action": {"a1": {"judged": 2, "correct": 1}, "a9": {"judged": 1, "correct": 0}}}
    summary = {"cells": 3, "ok": 2, "failed": 1, "no_ink": 1, "groups": [
        {"level": "path", "perception": "perspective", "cells": 3, "failed": 1, "no_ink": 1,
         "recognition": {"demo": rec, "robot": rec},
         "metrics": {"drawing_shape_error": {"n": 3, "median": 0.5, "p90": 2.0}}}]}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    proc = run(str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[1] == "cells 3 (ok 2, failed 1, no ink 1)"
    assert lines[2] == ("path.perspective: cells 3 (failed 1, no ink 1); "
                        "demo 1/3 (a1 1/2, a9 0/1); robot 1/3 (a1 1/2, a9 0/1); "
                        "shape error median 0.500 p90 2.000 over 3")


def test_the_headline_gives_each_subject_and_the_worst(tmp_path):
    rec = {"judged": 2, "correct": 1, "per_action": {"a1": {"judged": 2, "correct": 1}}}
    shape = {"n": 2, "median": 0.25, "p90": 0.5}
    subj = {"subjects": ["s3"], "per_subject": {"s3": {
        "cells": 2, "failed": 1, "recognition": {"demo": rec, "robot": rec},
        "robot_of_recognised": {"judged": 1, "correct": 1}, "shape_error": shape}},
        "worst": {"demo_accuracy": {"subject": "s3", "value": 0.5},
                  "shape_error_p90": {"subject": "s3", "value": 0.5}}}
    summary = {"cells": 2, "ok": 1, "failed": 1, "no_ink": 0, "groups": [
        {"level": "path", "perception": "perspective", "cells": 2, "failed": 1, "no_ink": 0,
         "recognition": {"demo": rec}, "metrics": {"drawing_shape_error": shape},
         "subjects": subj}]}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    proc = run(str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[3] == ("  s3: cells 2 (failed 1); demo 1/2 (a1 1/2); robot 1/2; ink of "
                        "recognised 1/1; shape error median 0.250 p90 0.500")
    assert lines[4] == "  worst subject: demo_accuracy s3 0.500, shape_error_p90 s3 0.500"


def test_a_folder_without_a_summary_is_exit_2_and_one_line(tmp_path):
    proc = run(str(tmp_path))
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "summary.json" in proc.stderr

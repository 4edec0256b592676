"""Every constant of the segmenter, the recogniser, the retargeting and the pen plan says what it
is and what it was chosen on (tools/constants_audit.py), and the check finds one that does not."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import constants_audit  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

MADE_UP = '''"""A made-up module."""

import numpy as np

SILENT_M = 0.3
# The window that a9_s1_t1's circle needed.
ONE_CLIP_POINTS = 4
# A tenth of the figure's size, as a9_s1_t1 shows.
PRINCIPLED_REL = 0.1
# Groups share the comment above them: people draw to a tenth of the figure's size.
FIRST_REL = 0.1
SECOND_REL = 0.2
WITH_ITS_OWN = 5  # a trailing comment of its own: it does not take the block above

LOOKUP = {3: "triangle"}  # the polygons by their corners


def scale(x, points):
    if points.shape[1] != 3:  # a shape: no quantity
        raise ValueError(f"{x * 100:.0f} cm")  # a message: no quantity
    y = np.stack([x, x], axis=-1)[0, 1:4]  # an axis, an index, a slice
    return round(y * 0.5 - 1 + 2, 3) * 0.37 + LOOKUP[3].count("t")
'''


def test_every_constant_of_the_reader_and_the_pen_plan_says_what_it_is_and_its_basis() -> None:
    assert constants_audit.problems(ROOT, constants_audit.MODULES) == []


def test_the_audit_sees_every_module_and_its_constants() -> None:
    found, _ = constants_audit.audit(ROOT, constants_audit.MODULES)
    assert {c.module for c in found} == set(constants_audit.MODULES)
    names = {c.name for c in found}
    assert {"TAU_FLOOR_M", "SPAN_WINDOW_POINTS", "TRACE_STEP_M", "REACH_TOLERANCE_M"} <= names
    assert all(c.comment for c in found)


def test_the_check_flags_an_uncommented_and_a_one_clip_constant_and_a_bare_number(
        tmp_path: Path) -> None:
    (tmp_path / "made_up.py").write_text(MADE_UP)
    found = {c.name: c for c in constants_audit.constants(tmp_path / "made_up.py", "made_up.py")}
    assert found["SILENT_M"].flags == ("no comment",)
    assert found["ONE_CLIP_POINTS"].flags == ("one clip as its only basis",)
    assert found["PRINCIPLED_REL"].flags == ()  # a fraction of the figure's size, the clip beside
    assert found["SECOND_REL"].comment == found["FIRST_REL"].comment != ""
    assert found["WITH_ITS_OWN"].comment.startswith("a trailing comment")
    assert found["LOOKUP"].value == '{3: "triangle"}'
    loose = constants_audit.literals(tmp_path / "made_up.py", "made_up.py")
    assert [(x.function, x.value, x.line) for x in loose] == [("scale", "0.37", 22)]
    problems = constants_audit.problems(tmp_path, ("made_up.py",))
    assert problems == ["made_up.py:5 SILENT_M: no comment",
                        "made_up.py:7 ONE_CLIP_POINTS: one clip as its only basis",
                        "made_up.py:22 scale: bare number 0.37"]


def test_the_command_exits_1_on_a_flagged_module_and_2_on_a_missing_one(
        tmp_path: Path, capsys) -> None:
    (tmp_path / "made_up.py").write_text(MADE_UP)
    assert constants_audit.main([str(tmp_path / "made_up.py"), "--check"]) == 1
    assert "ONE_CLIP_POINTS = 4  [one clip as its only basis]" in capsys.readouterr().out
    assert constants_audit.main([str(tmp_path / "missing.py")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such module" in err[0]


def test_the_inventory_is_compared_with_an_earlier_one(tmp_path: Path, capsys) -> None:
    old, new = tmp_path / "old", tmp_path / "new"
    for root, text in ((old, "# a size\nA_M = 1.0\n# a count\nB = 2\n"),
                       (new, "# a size\nA_M = 1.5\n# a new one\nC_REL = 0.1\n")):
        root.mkdir()
        (root / "m.py").write_text(text)
    assert constants_audit.main(["m.py", "--json", "--root", str(old)]) == 0
    inventory = tmp_path / "old.json"
    inventory.write_text(capsys.readouterr().out)
    assert constants_audit.main(["m.py", "--root", str(new), "--against", str(inventory)]) == 0
    assert capsys.readouterr().out.splitlines() == [
        "changed m.py:A_M: 1.0 -> 1.5", "added m.py:C_REL = 0.1", "removed m.py:B = 2"]
    (tmp_path / "bad.json").write_text("[]")
    assert constants_audit.main(["m.py", "--root", str(new), "--against",
                                 str(tmp_path / "bad.json")]) == 2
    assert "not an inventory" in capsys.readouterr().err

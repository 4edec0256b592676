"""The main job's chains of steps (robotlib.pipeline.steps): every chain links up, the check
finds a chain that does not, the README lists the registry as `robotlib steps` prints it, and
the hand path is computed in one place."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from robotlib.common.errors import BadInput
from robotlib.gesture.read import hand_path
from robotlib.pipeline.config import LEVELS
from robotlib.pipeline.records import HandPath, InverseJoints, Perception, SmoothedJoints
from robotlib.pipeline.steps import Chain, Context, Records, chains, listing, unlinked
from robotlib.registry import Registry

ROOT = Path(__file__).resolve().parents[1]


def test_every_registered_chain_links_up():
    registry = chains()
    assert set(LEVELS) | {"perception"} <= set(registry.names)
    for name in registry:
        assert unlinked(registry[name]) == [], name


class _Made:
    """A step of a made-up chain: provides its records from nothing."""

    module = "tests.test_steps"

    def __init__(self, name: str, requires: tuple[type, ...], provides: tuple[type, ...]):
        self.name, self.requires, self.provides = name, requires, provides

    def run(self, records: Records, context: Context) -> tuple[object, ...]:
        return tuple(kind.__new__(kind) for kind in self.provides)


def test_the_link_check_finds_a_step_whose_record_nothing_gives():
    # the hand path read before anything provides it, and the smoothed joints never made
    broken = Chain("broken", "made up", (Perception,), (
        _Made("read", (HandPath,), (InverseJoints,)),
        _Made("hand path", (Perception,), (HandPath,)),
        _Made("targets", (SmoothedJoints, HandPath), ())))
    assert unlinked(broken) == ["read: HandPath", "targets: SmoothedJoints"]
    assert unlinked(broken.after("read")) == ["targets: SmoothedJoints"]


def test_a_chain_refuses_records_without_its_inputs_and_a_step_that_gives_other_records():
    chain = Chain("made", "made up", (Perception,), (_Made("x", (), (HandPath,)),))
    with pytest.raises(BadInput, match="the made chain needs Perception"):
        chain.run(Records(), Context(None, None))  # type: ignore[arg-type]

    class Liar(_Made):
        def run(self, records: Records, context: Context) -> tuple[object, ...]:
            return (HandPath(np.zeros((1, 3))), HandPath(np.zeros((1, 3))))

    with pytest.raises(TypeError, match="step lie provided"):
        Chain("made", "", (), (Liar("lie", (), (HandPath,)),)).run(
            Records(), Context(None, None))  # type: ignore[arg-type]


def test_the_listing_names_each_step_in_order_with_its_records_and_module():
    made: Registry[Chain] = Registry("chain", {"made": Chain("made", "a made-up chain", (
        Perception,), (_Made("hand path", (Perception,), (HandPath,)),))})
    assert listing(made).splitlines() == [
        "made: a made-up chain (from Perception)",
        "  hand path    Perception -> HandPath  [tests.test_steps]"]


def test_the_readme_lists_the_registry_as_robotlib_steps_prints_it():
    text = (ROOT / "README.md").read_text()
    found = re.search(r"<!-- robotlib steps -->\n```\n(.*?)```\n", text, re.S)
    assert found is not None, "README.md: no listing after <!-- robotlib steps -->"
    assert found.group(1).rstrip("\n") == listing()
    out = subprocess.run([sys.executable, "-m", "robotlib.cli", "steps"], capture_output=True,
                         text=True, cwd=ROOT, check=True).stdout
    assert out.rstrip("\n") == listing()


def test_one_module_defines_the_hand_path():
    defining = []
    for package in ("robotlib", "vision", "station"):
        for path in sorted((ROOT / package).rglob("*.py")):
            tree = ast.parse(path.read_text(), filename=str(path))
            defining += [str(path.relative_to(ROOT)) for node in ast.walk(tree)
                         if isinstance(node, ast.FunctionDef | ast.ClassDef)
                         and node.name == "hand_path"]
    assert defining == ["robotlib/gesture/read.py"]


def test_the_hand_path_adds_the_segments_and_scales_a_ratio_to_the_arm():
    upper = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [np.nan] * 3])
    lower = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [np.nan] * 3])
    got = hand_path(upper, lower, (0.3, 0.2))
    np.testing.assert_allclose(got[:2], [[0.2, 0.0, -0.3], [0.5, 0.0, 0.0]], atol=1e-12)
    assert np.all(np.isnan(got[2]))
    # lengths in a camera's units (pixels): only their ratio counts
    np.testing.assert_allclose(hand_path(upper, lower, (30.0, 20.0), arm_length_m=0.5)[:2],
                               got[:2], atol=1e-12)
    with pytest.raises(BadInput, match="must be positive"):
        hand_path(upper, lower, (0.3, 0.0))

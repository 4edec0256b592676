"""The trained artefacts are read once per process, and again only when their file changes."""

import os
import shutil

import pytest

from robotlib.common.errors import BadInput
from robotlib.models import (
    DEFAULT_COLOUR_TABLE,
    load_colour_table,
    load_counts,
    load_inverse_models,
)
from robotlib.robots import load_robot


def test_a_file_is_read_once_until_it_changes(tmp_path):
    path = tmp_path / "table.npz"
    shutil.copy(DEFAULT_COLOUR_TABLE, path)
    first = load_colour_table(path)
    assert load_colour_table(path) is first
    assert load_counts()[str(path.resolve())] == 1
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))  # rebuilt
    again = load_colour_table(path)
    assert again is not first and load_counts()[str(path.resolve())] == 2


def test_inverse_models_are_kept_too():
    arm = load_robot("nao").arm("right")
    assert load_inverse_models(None, arm) is load_inverse_models(None, arm)
    assert load_inverse_models(None, arm, "wide") is not load_inverse_models(None, arm)


def test_a_missing_file_is_still_bad_input(tmp_path):
    with pytest.raises(BadInput, match="not found"):
        load_colour_table(tmp_path / "absent.npz")

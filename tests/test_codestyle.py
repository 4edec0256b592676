"""Style that never drifts: ruff and mypy over the whole project, inside the test suite, and
module docstrings short enough to read."""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tool(name: str) -> str:
    path = Path(sys.executable).with_name(name)
    found = str(path) if path.exists() else shutil.which(name)
    if found is None:
        pytest.skip(f"{name} is not installed (pip install -e '.[test]')")
    return found


def test_ruff_is_clean():
    proc = subprocess.run([_tool("ruff"), "check", "--output-format", "concise", "."],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_mypy_is_clean():
    """The typed public API, checked (configuration in pyproject.toml [tool.mypy])."""
    proc = subprocess.run([_tool("mypy")], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr


#: A module's docstring says what it is for and how to use it, in a few lines; the detail lives
#: with the function or class it describes, measured figures in the README.
MAX_MODULE_DOCSTRING_LINES = 12
#: Modules allowed a longer docstring for a while (a module whose docstring is being trimmed
#: in a branch of its own); empty: every module is held to the limit.
PENDING_DOCSTRINGS: set[str] = set()


def docstring_lines(source: str) -> int:
    """How many lines a module's docstring takes (0: none)."""
    doc = ast.get_docstring(ast.parse(source), clean=False)
    return len(doc.splitlines()) if doc else 0


def long_docstrings(root: Path) -> dict[str, int]:
    return {p.relative_to(root).as_posix(): n
            for pkg in ("robotlib", "vision", "station", "sim_models", "tools")
            for p in sorted((root / pkg).rglob("*.py"))
            if (n := docstring_lines(p.read_text())) > MAX_MODULE_DOCSTRING_LINES}


def test_module_docstrings_are_short():
    long = long_docstrings(ROOT)
    assert sorted(set(long) - PENDING_DOCSTRINGS) == []
    assert sorted(PENDING_DOCSTRINGS - set(long)) == [], "trimmed: drop them from the list"


def test_the_docstring_check_counts_lines(tmp_path):
    lines = "\n".join(f"line {i}" for i in range(13))
    (tmp_path / "robotlib").mkdir()
    (tmp_path / "robotlib" / "long.py").write_text(f'"""{lines}\n"""\nX = 1\n')
    (tmp_path / "robotlib" / "short.py").write_text('"""One line.\n\nAnd a use.\n"""\n')
    (tmp_path / "robotlib" / "none.py").write_text("X = 1\n")
    assert long_docstrings(tmp_path) == {"robotlib/long.py": 13}
    assert docstring_lines('"""A.\n\nB.\n"""') == 3

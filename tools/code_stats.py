"""Size figures of the source tree: the largest modules, the functions over 80 lines and the
parameter lists over 8 (issue 31's before-and-after table).

    python tools/code_stats.py [ROOT] [--json]

Counts the packages robotlib, vision, station and sim_models (tests and tools apart). A
function's length is from its ``def`` line to its last line; its parameters are every name it
takes (``self`` and ``cls`` included, ``*args`` and ``**kwargs`` counted as one each)."""

from __future__ import annotations

import argparse
import ast
import json
import sys
from pathlib import Path

PACKAGES = ("robotlib", "vision", "station", "sim_models")
LONG_FUNCTION_LINES = 80
LONG_PARAMETER_LIST = 8


def parameter_count(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = fn.args
    return (len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
            + (a.vararg is not None) + (a.kwarg is not None))


def stats(root: Path) -> dict[str, object]:
    modules: list[tuple[int, str]] = []
    long_functions: list[str] = []
    long_parameters: list[str] = []
    for pkg in PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")):
            text = path.read_text()
            rel = path.relative_to(root).as_posix()
            modules.append((len(text.splitlines()), rel))
            for node in ast.walk(ast.parse(text, filename=rel)):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    length = (node.end_lineno or node.lineno) - node.lineno + 1
                    if length > LONG_FUNCTION_LINES:
                        long_functions.append(f"{rel}:{node.lineno} {node.name} ({length} lines)")
                    if parameter_count(node) > LONG_PARAMETER_LIST:
                        long_parameters.append(
                            f"{rel}:{node.lineno} {node.name} ({parameter_count(node)})")
    modules.sort(reverse=True)
    return {
        "modules": len(modules),
        "lines": sum(n for n, _ in modules),
        "largest_modules": [f"{rel} ({n} lines)" for n, rel in modules[:10]],
        "functions_over_80_lines": long_functions,
        "parameter_lists_over_8": long_parameters,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", nargs="?", type=Path, default=Path(__file__).resolve().parents[1])
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args(argv)
    if not all((args.root / pkg).is_dir() for pkg in PACKAGES):
        print(f"code_stats: {args.root} does not hold {', '.join(PACKAGES)}", file=sys.stderr)
        return 2
    s = stats(args.root)
    if args.json:
        print(json.dumps(s, indent=2))
        return 0
    print(f"{s['modules']} modules, {s['lines']} lines")
    print("largest modules:")
    for m in s["largest_modules"]:  # type: ignore[attr-defined]
        print(f"  {m}")
    for key in ("functions_over_80_lines", "parameter_lists_over_8"):
        items = s[key]
        print(f"{key.replace('_', ' ')}: {len(items)}")  # type: ignore[arg-type]
        for item in items:  # type: ignore[attr-defined]
            print(f"  {item}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

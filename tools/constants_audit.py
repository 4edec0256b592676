"""Every constant of the figure reader and the pen plan, with what it is and what it was chosen
on: the rule that a constant says both, checked (issue 30).

    python tools/constants_audit.py [MODULE.py ...] [--json] [--check]

Lists each module-level UPPER_CASE constant of `MODULES` (or of the modules given) with its
value and its comment (`constants`: the trailing one and the block above, shared by a group).
Flags a constant with no comment, one whose comment names clips (``a9_s1_t1``) and no wider
basis (`WIDER_BASIS`), and a number in a function body other than `PLAIN_NUMBERS` that is a
quantity (`_no_quantity`) outside a published formula (`FORMULAS`). ``--check`` exits 1 when
anything is flagged."""

from __future__ import annotations

import argparse
import ast
import io
import json
import re
import sys
import tokenize
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# the segmenter, the recogniser, the retargeting and the pen plan (issue 30, item 1)
MODULES = tuple(f"robotlib/gesture/{m}.py" for m in (
    "segment", "models", "pieces", "recognise", "clean", "ellipse", "plane", "read",
    "retarget", "reach", "records")) + tuple(f"robotlib/pipeline/{m}.py" for m in (
        "pen_plan", "pen_reach", "goal", "drawing"))
CONSTANT_NAME = re.compile(r"^_?[A-Z][A-Z0-9_]*$")
CLIP = re.compile(r"\ba\d+_s\d+_t\d+\b")
# What makes a comment that names a clip more than that clip's fit: a count of clips or paths
# measured, a range of subjects, the command that measures, a data file, or a principled
# quantity (geometry, a physical size, a sensor's noise, a description-length price, a
# fraction of the figure's own size).
WIDER_BASIS = re.compile(
    r"\d+\s+(?:\w+\s+){0,3}(?:clips|paths|logs|runs|recordings|subjects)"
    r"|\bs\d\s*(?:-|to)\s*s\d\b|robotlib\.gesture\.evaluate|robotlib evaluate|\.toml\b"
    r"|geometr|physic|description length|noise|jitter|fraction of|figure.s (?:own )?size"
    r"|tolerance|\bprice",
    re.IGNORECASE)
# the numbers a formula may hold without a name: nothing, one, two, a half, minus one
PLAIN_NUMBERS = frozenset({0, 1, 2, 0.5, -1})
# Functions that write out a published formula, whose numbers are its coefficients, not
# choices: Ramanujan's perimeter of an ellipse (1914), the direct least-squares ellipse
# (Fitzgibbon, Pilu and Fisher 1999; Halir and Flusser 1998) with the conic's discriminant.
FORMULAS = {"robotlib/gesture/ellipse.py": ("perimeter", "fit_ellipse")}


@dataclass(frozen=True)
class Constant:
    """One module-level constant: where, its value's source text, its attached comment."""

    module: str
    line: int
    name: str
    value: str
    comment: str
    flags: tuple[str, ...]


@dataclass(frozen=True)
class Literal:
    """A number literal inside a function body."""

    module: str
    line: int
    function: str
    value: str


def _comments(source: str) -> dict[int, str]:
    """Line number -> the text of the comment on it (without ``#``)."""
    found: dict[int, str] = {}
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            found[tok.start[0]] = tok.string.lstrip("#").strip()
    return found


def _constant_targets(node: ast.stmt) -> list[str]:
    targets: list[ast.expr] = []
    if isinstance(node, ast.Assign):
        targets = list(node.targets)
    elif isinstance(node, ast.AnnAssign) and node.value is not None:
        targets = [node.target]
    return [t.id for t in targets if isinstance(t, ast.Name) and CONSTANT_NAME.match(t.id)]


def one_clip_basis(comment: str) -> bool:
    """Does ``comment`` name clips and no wider basis for the value?"""
    return bool(CLIP.search(comment)) and not WIDER_BASIS.search(CLIP.sub("", comment))


def constants(path: Path, name: str) -> list[Constant]:
    """The module-level UPPER_CASE constants (a leading underscore allowed) of the module at
    ``path`` (reported as ``name``), each with the comment attached to it: the statement's
    trailing comment and the comment block right above it; a constant without a trailing
    comment also takes the block above the constants just before it (a group: consecutive
    lines, no blank line between)."""
    source = path.read_text()
    lines = source.splitlines()
    comments = _comments(source)
    tree = ast.parse(source, filename=name)
    statement_at: dict[int, ast.stmt] = {}
    for node in tree.body:
        for k in range(node.lineno, (node.end_lineno or node.lineno) + 1):
            statement_at[k] = node
    found = []
    for node in tree.body:
        for target in _constant_targets(node):
            end = node.end_lineno or node.lineno
            own = [comments[k] for k in range(node.lineno, end + 1) if k in comments]
            above: list[str] = []
            k = node.lineno - 1
            while k >= 1 and lines[k - 1].strip():  # up to a blank line
                if lines[k - 1].lstrip().startswith("#"):
                    above.insert(0, comments[k])
                    k -= 1
                elif (not above and not own and k in statement_at
                      and _constant_targets(statement_at[k])):
                    k = statement_at[k].lineno - 1  # a constant of the same group
                else:
                    break  # the group's comment block ends here
            comment = " ".join(above + own).strip()
            flags = []
            if not comment:
                flags.append("no comment")
            elif one_clip_basis(comment):
                flags.append("one clip as its only basis")
            value = ast.get_source_segment(source, node.value) if node.value else ""
            found.append(Constant(name, node.lineno, target, " ".join((value or "").split()),
                                  comment, tuple(flags)))
    return found


def _is_shape(node: ast.AST) -> bool:
    """Is ``node`` an array's ``.ndim``, ``.shape`` or ``.shape[k]``?"""
    if isinstance(node, ast.Subscript):
        node = node.value
    return isinstance(node, ast.Attribute) and node.attr in ("ndim", "shape")


def _no_quantity(node: ast.AST, parents: dict[ast.AST, ast.AST]) -> bool:
    """Is the literal ``node`` no quantity: an index, a slice bound, an ``axis=``, an array's
    shape (compared with ``.ndim`` or ``.shape[k]``, or given to ``reshape``), the digits of a
    ``round``, or part of a message (an f-string)?"""
    up = parents.get(node)
    while isinstance(up, ast.UnaryOp | ast.Tuple | ast.Slice):
        if isinstance(up, ast.Slice):
            return True
        node, up = up, parents.get(up)
    if isinstance(up, ast.Subscript) and up.slice is node:
        return True
    if isinstance(up, ast.keyword) and up.arg == "axis":
        return True
    if isinstance(up, ast.Compare) and any(_is_shape(x) for x in [up.left, *up.comparators]):
        return True
    if isinstance(up, ast.Call) and isinstance(up.func, ast.Attribute | ast.Name):
        name = up.func.attr if isinstance(up.func, ast.Attribute) else up.func.id
        if name == "reshape" or name == "round" and node in up.args[1:]:
            return True
    while up is not None:
        if isinstance(up, ast.JoinedStr):
            return True
        up = parents.get(up)
    return False


def _own_nodes(todo: list[ast.AST]) -> list[ast.AST]:
    """The nodes under ``todo``, not descending into a nested function (its own body is
    reported under its own name)."""
    nested = ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda
    todo = [t for t in todo if not isinstance(t, nested)]
    found = []
    while todo:
        node = todo.pop()
        found.append(node)
        todo += [c for c in ast.iter_child_nodes(node)
                 if not isinstance(c, nested)]
    return found


def literals(path: Path, name: str) -> list[Literal]:
    """The number literals in the function bodies of the module at ``path`` that are not
    `PLAIN_NUMBERS` or no quantity (`_no_quantity`)."""
    source = path.read_text()
    tree = ast.parse(source, filename=name)
    parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
    found = []
    for fn in ast.walk(tree):
        if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
            continue
        if getattr(fn, "name", None) in FORMULAS.get(name, ()):
            continue
        body: list[ast.AST] = [fn.body] if isinstance(fn, ast.Lambda) else list(fn.body)
        for node in _own_nodes(body):
            if (not isinstance(node, ast.Constant) or isinstance(node.value, bool)
                    or not isinstance(node.value, int | float)):
                continue
            value = node.value
            if isinstance(parents.get(node), ast.UnaryOp) and isinstance(
                    parents[node].op, ast.USub):  # type: ignore[attr-defined]
                value = -value
            if value in PLAIN_NUMBERS or _no_quantity(node, parents):
                continue
            label = "<lambda>" if isinstance(fn, ast.Lambda) else fn.name
            found.append(Literal(name, node.lineno, label, repr(value)))
    return sorted(set(found), key=lambda x: (x.line, x.value))


def audit(root: Path, modules: tuple[str, ...]) -> tuple[list[Constant], list[Literal]]:
    """Every constant and every flagged literal of ``modules`` (paths relative to ``root``)."""
    found: list[Constant] = []
    loose: list[Literal] = []
    for rel in modules:
        found += constants(root / rel, rel)
        loose += literals(root / rel, rel)
    return found, loose


def problems(root: Path, modules: tuple[str, ...]) -> list[str]:
    """One line per flagged constant or literal; empty when the rule holds."""
    found, loose = audit(root, modules)
    return ([f"{c.module}:{c.line} {c.name}: {', '.join(c.flags)}" for c in found if c.flags]
            + [f"{x.module}:{x.line} {x.function}: bare number {x.value}" for x in loose])


def changes(old: dict[tuple[str, str], str], new: dict[tuple[str, str], str]) -> list[str]:
    """The constants (module file, name) whose value changed, then those added and removed."""
    return ([f"changed {m}:{n}: {old[(m, n)]} -> {new[(m, n)]}"
             for m, n in sorted(old.keys() & new.keys()) if old[(m, n)] != new[(m, n)]]
            + [f"added {m}:{n} = {new[(m, n)]}" for m, n in sorted(new.keys() - old.keys())]
            + [f"removed {m}:{n} = {old[(m, n)]}" for m, n in sorted(old.keys() - new.keys())])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("modules", nargs="*", help="module files (default: MODULES)")
    parser.add_argument("--json", action="store_true", help="print the inventory as JSON")
    parser.add_argument("--check", action="store_true",
                        help="exit 1 when a constant or a literal is flagged")
    parser.add_argument("--root", type=Path, default=ROOT,
                        help="the checkout whose modules are read (default: this one; another "
                             "commit's, e.g. `git worktree add DIR REV`, to compare with "
                             "--against)")
    parser.add_argument("--against", type=Path, metavar="OLD.json",
                        help="print the constants changed, added and removed since an earlier "
                             "inventory (this tool's --json output)")
    args = parser.parse_args(argv)
    root = args.root.resolve()
    modules = tuple(args.modules) or MODULES
    for rel in modules:
        path = root / rel if not Path(rel).is_absolute() else Path(rel)
        if not path.is_file():
            print(f"constants_audit: no such module {rel}", file=sys.stderr)
            return 2
    try:
        found, loose = audit(root, modules)
    except SyntaxError as e:
        print(f"constants_audit: {e.filename}:{e.lineno}: {e.msg}", file=sys.stderr)
        return 2
    if args.against is not None:
        try:
            before = json.loads(args.against.read_text())["constants"]
            old = {(Path(c["module"]).name, c["name"]): c["value"] for c in before}
        except (OSError, ValueError, KeyError, TypeError) as e:
            print(f"constants_audit: {args.against}: not an inventory ({e})", file=sys.stderr)
            return 2
        for line in changes(old, {(Path(c.module).name, c.name): c.value for c in found}):
            print(line)
        return 0
    if args.json:
        print(json.dumps({"constants": [asdict(c) for c in found],
                          "literals": [asdict(x) for x in loose]}, indent=1))
    else:
        for c in found:
            mark = f"  [{', '.join(c.flags)}]" if c.flags else ""
            print(f"{c.module}:{c.line} {c.name} = {c.value}{mark}\n    {c.comment or '-'}")
        for x in loose:
            print(f"{x.module}:{x.line} {x.function}: bare number {x.value}")
    flagged = problems(root, modules)
    print(f"{len(found)} constants, {len(flagged)} flagged", file=sys.stderr)
    return 1 if args.check and flagged else 0


if __name__ == "__main__":
    sys.exit(main())

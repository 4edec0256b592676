"""Architecture rules of DESIGN.md §2 and STYLE.md §1-§4, checked on the source: who may
import what, no import cycles, the simulator and the topics in one place each."""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("robotlib", "vision", "station", "sim_models")
#: The base layer (errors, output and input files) that every package may import, vision too.
BASE = "robotlib.common"


def in_base(module: str) -> bool:
    return module == BASE or module.startswith(BASE + ".")


def top(module: str) -> str:
    """The node a module is at the package level: its package, or the base layer."""
    return BASE if in_base(module) else module.split(".")[0]


def sources(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def imported_modules(path: Path) -> Iterator[str]:
    """Every module an import statement of the file names (anywhere: lazy imports count)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    here = module_name(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            yield mod
            yield from (f"{mod}.{a.name}" for a in node.names)  # `from pkg import module`


def imports_of(path: Path) -> set[str]:
    return {m.split(".")[0] for m in imported_modules(path)}


def unit(module: str) -> str | None:
    """The unit a module belongs to for the cycle rules: a package's direct children
    (subpackages and top-level modules) for robotlib and station, the whole package for
    vision and sim_models; None outside the project."""
    parts = module.split(".")
    if parts[0] not in PACKAGES:
        return None
    if parts[0] in ("robotlib", "station") and len(parts) > 1:
        return ".".join(parts[:2])
    return parts[0]


def known_modules() -> set[str]:
    return {module_name(p) for pkg in PACKAGES for p in sources(pkg)}


def dependency_graph(level: str) -> dict[str, set[str]]:
    """unit -> units it imports (``level``: "package" or "unit")."""
    known = known_modules()
    graph: dict[str, set[str]] = {}
    for pkg in PACKAGES:
        for p in sources(pkg):
            src = module_name(p)
            a = top(src) if level == "package" else unit(src)
            assert a is not None
            for m in imported_modules(p):
                if m not in known:
                    continue  # a name imported from a module, or outside the project
                b = top(m) if level == "package" else unit(m)
                if b is not None and b != a:
                    graph.setdefault(a, set()).add(b)
            graph.setdefault(a, set())
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle_between_packages_or_subpackages():
    assert cycles(dependency_graph("package")) == []
    assert cycles(dependency_graph("unit")) == []


def test_the_cycle_check_finds_a_cycle():
    # the rule above is only as good as its detector: a made-up graph with a cycle
    g = {"robotlib.a": {"robotlib.b"}, "robotlib.b": {"robotlib.c"}, "robotlib.c": {"robotlib.a"},
         "vision": set()}
    assert cycles(g) == [["robotlib.a", "robotlib.b", "robotlib.c"]]


def test_only_the_pybullet_backend_imports_pybullet():
    offenders = [str(p.relative_to(ROOT)) for pkg in PACKAGES for p in sources(pkg)
                 if {"pybullet", "pybullet_utils"} & imports_of(p)
                 and p.relative_to(ROOT).as_posix() != "robotlib/backends/pybullet_backend.py"]
    assert offenders == []


QI_MODULES = ("robotlib/backends/naoqi_client.py", "robotlib/naoqi/")


def test_only_the_naoqi_modules_import_qi():
    # the NAOqi client (the backend and camera) and the simulated Nao; everything else reaches
    # a robot through RobotBackend and the names in robotlib/backends/naoqi_api.py
    users = [p.relative_to(ROOT).as_posix() for pkg in PACKAGES for p in sources(pkg)
             if "qi" in imports_of(p)]
    assert users and all(u.startswith(QI_MODULES) for u in users), users
    assert "qi" not in imports_of(ROOT / "robotlib/backends/naoqi_api.py")


def test_only_the_backends_use_the_pybullet_world():
    offenders = [str(p.relative_to(ROOT)) for pkg in PACKAGES for p in sources(pkg)
                 if not p.relative_to(ROOT).as_posix().startswith("robotlib/backends/")
                 and any(m.startswith("robotlib.backends.pybullet_backend")
                         for m in imported_modules(p))]
    assert offenders == []


def project_imports(path: Path) -> set[str]:
    """The modules of ours (or their packages) a file imports."""
    return {m for m in imported_modules(path) if m.split(".")[0] in PACKAGES}


def test_vision_depends_on_nothing_of_ours_but_the_base_layer():
    offenders = [f"{p.relative_to(ROOT)}: {m}" for p in sources("vision")
                 for m in sorted(project_imports(p))
                 if m.split(".")[0] != "vision" and not in_base(m)]
    assert offenders == []


def test_the_base_layer_imports_nothing_of_ours():
    offenders = [f"{p.relative_to(ROOT)}: {m}" for p in (ROOT / "robotlib/common").rglob("*.py")
                 for m in sorted(project_imports(p)) if not in_base(m)]
    assert offenders == []
    # robotlib/__init__.py runs on every import of the base layer: it must stay empty of imports
    assert project_imports(ROOT / "robotlib/__init__.py") == set()


def test_nothing_imports_station():
    offenders = [str(p.relative_to(ROOT)) for pkg in ("robotlib", "vision", "sim_models")
                 for p in sources(pkg) if "station" in imports_of(p)]
    assert offenders == []


def test_no_pickle_anywhere():
    offenders = [str(p.relative_to(ROOT)) for pkg in PACKAGES for p in sources(pkg)
                 if {"pickle", "dill", "joblib"} & imports_of(p)]
    assert offenders == []


def test_one_error_hierarchy():
    # every public exception class of ours derives from robotlib.common.errors.ImitationError (a
    # private one may carry control flow inside a module, never out of it)
    from robotlib.common.errors import ImitationError

    offenders = []
    for pkg in PACKAGES:
        for p in sources(pkg):
            for node in ast.walk(ast.parse(p.read_text())):
                if isinstance(node, ast.ClassDef) and not node.name.startswith("_") and any(
                        isinstance(b, ast.Name) and b.id.endswith(("Error", "Exception"))
                        and b.id != ImitationError.__name__ for b in node.bases):
                    if p.relative_to(ROOT).as_posix() != "robotlib/common/errors.py":
                        offenders.append(f"{p.relative_to(ROOT)}:{node.lineno} {node.name}")
    assert offenders == []


def string_literals(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(), filename=str(path))
    return [(n.lineno, n.value) for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str)]


def test_topics_are_named_only_in_the_topic_table():
    from robotlib.log import topics

    table = ROOT / "robotlib" / "log" / "topics.py"
    names = set(topics.NAMES)
    offenders = [f"{p.relative_to(ROOT)}:{line} {value!r}" for pkg in PACKAGES
                 for p in sources(pkg) if p != table
                 for line, value in string_literals(p) if value in names]
    assert offenders == []


#: "One of each": a name -> (the one module that may define it, what it is).
ONE_OF_EACH = {"moving_average": ("robotlib/pipeline/smooth.py", "the moving average")}
#: Names that bypass the one vision chain (`robotlib.pipeline.markers.MarkerFinder`) or the one
#: moving average; OpenCV's components are the tests' oracle and the benchmark's baseline.
SIDE_PATHS = ("find_blobs", "component_blobs", "connectedComponents",
              "connectedComponentsWithStats", "uniform_filter1d")


def side_paths(text: str, rel: str) -> list[str]:
    """The definitions of a "one of each" name in a file ``rel`` (of source ``text``) other than
    its one module, and the file's uses of a side path (imported or as an attribute)."""
    found = []
    for node in ast.walk(ast.parse(text, filename=rel)):
        if isinstance(node, ast.FunctionDef | ast.ClassDef) and node.name in ONE_OF_EACH \
                and ONE_OF_EACH[node.name][0] != rel:
            found.append(f"{rel}:{node.lineno} defines {ONE_OF_EACH[node.name][1]} again")
        names = [a.name for a in node.names] if isinstance(node, ast.ImportFrom) else \
            [node.attr] if isinstance(node, ast.Attribute) else []
        found += [f"{rel}:{node.lineno} uses {n}" for n in names if n in SIDE_PATHS]
    return found


def test_one_moving_average_and_one_vision_chain():
    rels = [p.relative_to(ROOT).as_posix() for pkg in ("robotlib", "station")
            for p in sources(pkg)]
    bad = [f for rel in rels if not rel.startswith("robotlib/bench/")
           for f in side_paths((ROOT / rel).read_text(), rel)]
    assert not bad, bad


def test_the_side_path_check_finds_one():
    probe = ("from scipy.ndimage import uniform_filter1d\nimport cv2\n"
             "n = cv2.connectedComponents\ndef moving_average(x):\n    return x\n")
    assert {f.split(" ", 1)[1] for f in side_paths(probe, "robotlib/fuzzy/x.py")} == {
        "uses uniform_filter1d", "uses connectedComponents", "defines the moving average again"}
    assert side_paths(probe.split("def ")[0], "robotlib/pipeline/smooth.py") != []
    assert side_paths("def moving_average(x):\n    return x\n",
                      "robotlib/pipeline/smooth.py") == []

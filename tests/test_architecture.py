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


#: "One of each": a function or class of one of these names is defined in the one module given
#: and nowhere else in the project (one recogniser, one resampling, one `Figure`, ...). To keep
#: another thing single, add its name and its module here.
ONE_OF_EACH: dict[str, str] = {
    "recognise_path": "robotlib/gesture/recognise.py",
    "recognise_strokes": "robotlib/gesture/recognise.py",
    "Figure": "robotlib/gesture/records.py",
    "FigureName": "robotlib/gesture/records.py",
    "action_table": "robotlib/gesture/actions.py",
    "resample_by_arc_length": "robotlib/arc_length.py",
    "cumulative_arc_length": "robotlib/arc_length.py",
    "hand_path": "robotlib/gesture/read.py",
    "moving_average": "robotlib/pipeline/smooth.py",
    "parse_program": "robotlib/motion/program.py",
    "read_program": "robotlib/gesture/program.py",
    "compose_motions": "robotlib/motion/program.py",
    "plan_layout": "robotlib/gesture/layout.py",
}


def definitions(source: str) -> Iterator[tuple[str, int]]:
    """The name and line of every function and class a module's source defines (nested too)."""
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            yield node.name, node.lineno


def second_definitions(files: dict[str, str], one_of_each: dict[str, str]) -> list[str]:
    """``file:line name`` of each definition of a listed name outside its one module
    (``files``: path relative to the root -> source)."""
    return [f"{path}:{line} {name} (the one is in {one_of_each[name]})"
            for path, source in sorted(files.items())
            for name, line in definitions(source)
            if name in one_of_each and path != one_of_each[name]]


def project_sources() -> dict[str, str]:
    return {p.relative_to(ROOT).as_posix(): p.read_text() for pkg in PACKAGES
            for p in sources(pkg)}


def test_one_of_each():
    files = project_sources()
    assert second_definitions(files, ONE_OF_EACH) == []
    # and the one module does define it (a renamed or moved one must be listed again)
    missing = [f"{name} in {path}" for name, path in ONE_OF_EACH.items()
               if name not in {n for n, _ in definitions(files.get(path, ""))}]
    assert missing == []


def test_the_one_of_each_check_finds_a_second_definition():
    files = project_sources()
    files["robotlib/pipeline/made_up.py"] = (
        "import numpy as np\n\n\nclass Figure:\n    pass\n\n\n"
        "def helper():\n    def resample_by_arc_length(p, n):\n        return p\n")
    assert second_definitions(files, ONE_OF_EACH) == [
        "robotlib/pipeline/made_up.py:4 Figure (the one is in robotlib/gesture/records.py)",
        "robotlib/pipeline/made_up.py:9 resample_by_arc_length (the one is in "
        "robotlib/arc_length.py)"]


# -- public seams: nothing reaches into another module's or a library's private names ----------

def is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def private_reaches(source: str, filename: str = "<source>") -> list[str]:
    """Where a file takes a private name from elsewhere: ``from m import _x``, a private module
    (``numpy._core``), or ``obj._x`` on anything but ``self``/``cls`` (an imported module, an
    object of another class, a library's object). Each as "line: what"."""
    out = []
    for node in ast.walk(ast.parse(source, filename=filename)):
        if isinstance(node, ast.ImportFrom | ast.Import):
            modules = [node.module or ""] if isinstance(node, ast.ImportFrom) else \
                [a.name for a in node.names]
            out += [f"{node.lineno}: module {m}" for m in modules
                    if any(is_private(part) for part in m.split("."))]
            if isinstance(node, ast.ImportFrom):
                out += [f"{node.lineno}: from {'.' * node.level}{node.module or ''} import "
                        f"{a.name}" for a in node.names if is_private(a.name)]
        elif isinstance(node, ast.Attribute) and is_private(node.attr) and not (
                isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
            out.append(f"{node.lineno}: {ast.unparse(node)}")
    return out


#: The one place allowed a library's private names, and which: argparse has no public name for
#: the types of what ``add_subparsers`` and ``add_argument_group`` return.
ARGPARSE_SEAM = ("robotlib/commands/shared/options.py",
                 {"argparse._SubParsersAction", "argparse._ArgumentGroup"})


def test_no_private_name_is_taken_from_another_module():
    # the library and its tools; the tests may pin a private helper of the module they test
    seam_file, seam_names = ARGPARSE_SEAM
    offenders = []
    for pkg in (*PACKAGES, "tools"):
        for p in sources(pkg):
            rel = p.relative_to(ROOT).as_posix()
            offenders += [f"{rel}:{f}" for f in private_reaches(p.read_text(), rel)]
    allowed = [o for o in offenders if o.startswith(seam_file + ":")
               and any(name in o for name in seam_names)]
    assert sorted(set(offenders) - set(allowed)) == []


def test_the_argparse_seam_still_names_argparse_classes():
    # fails when argparse renames the classes the seam names (then the aliases must follow)
    import argparse

    parser = argparse.ArgumentParser()
    assert type(parser.add_subparsers()).__name__ == "_SubParsersAction"
    assert type(parser.add_argument_group("g")).__name__ == "_ArgumentGroup"
    source = (ROOT / ARGPARSE_SEAM[0]).read_text()
    assert all(name in source for name in ARGPARSE_SEAM[1])


def test_the_private_name_check_finds_made_up_offenders():
    source = ("from robotlib.log.losses import Recovery, _Hidden\n"
              "import numpy._core\n"
              "from waitress import server\n"
              "def f(srv, models):\n"
              "    return srv._map, models._seeds(), server._internal\n"
              "class A:\n"
              "    def g(self):\n"
              "        return self._mine, A.__name__\n")
    assert sorted(private_reaches(source)) == sorted([
        "1: from robotlib.log.losses import _Hidden", "2: module numpy._core", "5: srv._map",
        "5: models._seeds", "5: server._internal"])


# -- vision is imported for vision only: errors and file writing are the base layer's -----------

def base_layer_names() -> set[str]:
    """The public names the base layer defines (errors, output and input files)."""
    names = set()
    for p in (ROOT / "robotlib/common").rglob("*.py"):
        for node in ast.parse(p.read_text()).body:
            if isinstance(node, ast.FunctionDef | ast.ClassDef):
                names.add(node.name)
            elif isinstance(node, ast.Assign):
                names |= {t.id for t in node.targets if isinstance(t, ast.Name)}
    return {n for n in names if not n.startswith("_")}


def base_layer_definitions(source: str, base: set[str]) -> list[str]:
    """What a vision module defines that belongs to the base layer: an exception class, or a
    function or class of a base-layer name (an output or input-file helper)."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ClassDef) and any(
                ast.unparse(b).endswith(("Error", "Exception", "Warning", "BadInput",
                                         "RuntimeFailure")) for b in node.bases):
            out.append(f"{node.lineno}: exception class {node.name}")
        elif isinstance(node, ast.FunctionDef | ast.ClassDef) and node.name in base:
            out.append(f"{node.lineno}: {node.name} (the base layer's)")
        elif isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets):
            out += [f"{node.lineno}: re-exports {e.value}" for e in ast.walk(node.value)
                    if isinstance(e, ast.Constant) and e.value in base]
    return out


def vision_imports_for_the_base(source: str, vision_modules: set[str], base: set[str]
                                ) -> list[str]:
    """Imports of vision that do not name a vision algorithm: a vision module that does not
    exist (``vision.errors``, ``vision.outputs`` are gone), or a name the base layer defines
    (an error, a file helper) taken through vision."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [f"{node.lineno}: import {a.name}" for a in node.names
                    if a.name.split(".")[0] == "vision" and a.name not in vision_modules]
        elif isinstance(node, ast.ImportFrom) and not node.level and \
                (node.module or "").split(".")[0] == "vision":
            mod = node.module or ""
            for a in node.names:
                sub = f"{mod}.{a.name}"
                if sub in vision_modules:
                    continue  # `from vision import table_file`
                if mod not in vision_modules or a.name in base:
                    out.append(f"{node.lineno}: from {mod} import {a.name}")
    return out


def test_vision_defines_no_errors_and_no_file_helpers():
    base = base_layer_names()
    assert {"BadInput", "ImitationError", "write_image", "atomic_write"} <= base
    offenders = [f"{p.relative_to(ROOT)}:{f}" for p in sources("vision")
                 for f in base_layer_definitions(p.read_text(), base)]
    assert offenders == []


def test_every_import_of_vision_names_a_vision_algorithm():
    base, vision_modules = base_layer_names(), {m for m in known_modules()
                                                if m.split(".")[0] == "vision"}
    offenders = [f"{p.relative_to(ROOT)}:{f}" for pkg in (*PACKAGES, "tests", "tools")
                 for p in sources(pkg)
                 for f in vision_imports_for_the_base(p.read_text(), vision_modules, base)]
    assert offenders == []


def test_the_vision_checks_find_made_up_offenders():
    base, vision_modules = base_layer_names(), {"vision", "vision.blobs", "vision.frame"}
    module = ("from robotlib.common.errors import BadInput\n"
              "class TableError(BadInput):\n    pass\n"
              "class VisionError(Exception):\n    pass\n"
              "def write_image(path, image):\n    pass\n"
              "def find_blobs(labels):\n    pass\n"
              "__all__ = ['BadInput', 'find_blobs']\n")
    assert sorted(base_layer_definitions(module, base)) == [
        "10: re-exports BadInput", "2: exception class TableError",
        "4: exception class VisionError", "6: write_image (the base layer's)"]
    user = ("from vision.errors import BadInput\n"
            "import vision.outputs\n"
            "from vision.frame import YUV422Frame, BadInput\n"
            "from vision import blobs, frame\n"
            "from vision.blobs import find_blobs\n")
    assert sorted(vision_imports_for_the_base(user, vision_modules, base)) == [
        "1: from vision.errors import BadInput", "2: import vision.outputs",
        "3: from vision.frame import BadInput"]


#: Names that bypass the one vision chain (`robotlib.pipeline.marker_step.MarkerFinder`) or the one
#: moving average (`ONE_OF_EACH`); OpenCV's components are the tests' oracle and the
#: benchmark's baseline.
SIDE_PATHS = ("find_blobs", "component_blobs", "connectedComponents",
              "connectedComponentsWithStats", "uniform_filter1d")


def side_paths(text: str, rel: str) -> list[str]:
    """A file's uses of a side path (imported or as an attribute), ``rel`` its path."""
    found = []
    for node in ast.walk(ast.parse(text, filename=rel)):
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
        "uses uniform_filter1d", "uses connectedComponents"}
    assert second_definitions({"robotlib/fuzzy/x.py": probe}, ONE_OF_EACH) == [
        "robotlib/fuzzy/x.py:4 moving_average (the one is in robotlib/pipeline/smooth.py)"]


def shared_names(groups: dict[str, list[str]]) -> list[str]:
    """The module names (file stems) that more than one of ``groups`` (folder -> stems) uses."""
    seen: dict[str, list[str]] = {}
    for folder, stems in groups.items():
        for stem in stems:
            seen.setdefault(stem, []).append(folder)
    return sorted(f"{stem}: {', '.join(folders)}" for stem, folders in seen.items()
                  if len(folders) > 1)


def test_step_and_plot_modules_have_names_to_grep():
    # a pipeline step's module is not named as the vision module it runs, and each package's
    # plots have a name of their own (grep finds the one that is meant)
    def stems(folder: Path, pattern: str = "*.py") -> list[str]:
        return [p.stem for p in folder.glob(pattern) if p.stem != "__init__"]

    assert shared_names({"vision": stems(ROOT / "vision"),
                         "robotlib/pipeline": stems(ROOT / "robotlib/pipeline")}) == []
    plots = {p.parent.relative_to(ROOT).as_posix(): [p.stem] for pkg in PACKAGES
             for p in sources(pkg) if "plot" in p.stem}
    assert len(plots) >= 8 and shared_names(plots) == []


def test_the_name_check_finds_a_shared_name():
    assert shared_names({"vision": ["markers", "blobs"], "robotlib/pipeline": ["markers"]}) == [
        "markers: vision, robotlib/pipeline"]

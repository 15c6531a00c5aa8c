"""The packages' import rules (docs/conventions.md): radar imports neither terrain nor flightsim; terrain imports
neither radar nor flightsim; and no module imports a module that imports it back, directly or through a chain.
Checked on the source, so a lazy import inside a function counts too."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = {"radar": {"terrain", "flightsim"}, "terrain": {"radar", "flightsim"}}
PACKAGES = ("radar", "terrain", "flightsim")


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_does_not_import_upwards(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"no sources found for {package}"
    bad = {str(f.relative_to(ROOT)): sorted(_imports(f) & FORBIDDEN[package]) for f in files}
    bad = {k: v for k, v in bad.items() if v}
    assert not bad, f"{package} imports forbidden packages: {bad}"


def test_checker_catches_a_forbidden_import(tmp_path):
    f = tmp_path / "x.py"
    f.write_text("def f():\n    from terrain.rays import RayCaster\n")
    assert _imports(f) & FORBIDDEN["radar"] == {"terrain"}


# ------------------------------------------------------------------------------------------ import cycles
def import_graph(root: Path, packages) -> dict[str, set[str]]:
    """Module name -> the modules of ``packages`` (directories under ``root``) it imports anywhere in its
    source: module-level and function-level, absolute and relative. A package is its ``__init__``; an import
    of a name that is not a module counts as an import of the module that defines it. The packages enclosing
    an imported module are not counted (Python runs their ``__init__`` first, whoever imports)."""
    files = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            files[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return {name: _imported(name, path, files) for name, path in files.items()}


def _imported(name: str, path: Path, modules) -> set[str]:
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()

    def add(target: str) -> None:  # the module named, or the nearest enclosing one of ours
        while target and target not in modules:
            target = target.rpartition(".")[0]
        if target:
            found.add(target)

    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1] + ([node.module] if node.module else []))
            for alias in node.names:
                add(f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base)
    found.discard(name)
    return found


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle through each group of modules that import one another (a strongly connected component
    of two modules or more): the modules in import order, the first repeated at the end."""
    index, low, stack, on_stack, groups = {}, {}, [], set(), []

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.add(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(group)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(_cycle_through(graph, group) for group in groups)


def _cycle_through(graph, group) -> list[str]:
    """The shortest cycle from the group's first module back to it, inside the group (breadth first)."""
    start = min(group)
    came_from = {start: None}
    queue = [start]
    for v in queue:
        for w in sorted(graph[v] & group):
            if w == start:
                path = [v]
                while came_from[path[-1]] is not None:
                    path.append(came_from[path[-1]])
                return [*reversed(path), start]
            if w not in came_from:
                came_from[w] = v
                queue.append(w)
    raise AssertionError(f"no cycle through {sorted(group)}")


def _report(cycles) -> str:
    return "import cycles:\n" + "\n".join("  " + " -> ".join(c) for c in cycles)


def test_no_import_cycle_anywhere():
    cycles = import_cycles(import_graph(ROOT, PACKAGES))
    assert not cycles, _report(cycles)


@pytest.mark.parametrize("package", ["radar", "terrain"])
def test_no_import_cycle_within(package):
    graph = import_graph(ROOT, [package])
    assert len(graph) > 5, f"no sources found for {package}"
    cycles = import_cycles(graph)
    assert not cycles, _report(cycles)


def test_cycle_checker_catches_cycles_through_every_kind_of_import(tmp_path):
    sources = {
        "__init__.py": "",
        "a.py": "def f():\n    from pkg import b\n",  # inside a function, a module from a package
        "b.py": "from .c import g\n",  # relative, a name from a module
        "c.py": "import pkg.a\n\n\ndef g():\n    pass\n",  # a plain import
        "sub/__init__.py": "from .. import d\n",  # two levels up
        "d.py": "import os\nfrom pkg.sub import e\n",  # not one of ours; a module of a subpackage
        "sub/e.py": "from pkg.sub import thing\n",  # a name of a package: its __init__
        "free.py": "from pkg import a, d\n",  # imports into the cycles, is not on one
    }
    for rel, text in sources.items():
        (tmp_path / "pkg" / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / "pkg" / rel).write_text(text)
    graph = import_graph(tmp_path, ["pkg"])
    assert graph["pkg.sub"] == {"pkg.d"} and graph["pkg.d"] == {"pkg.sub.e"} and graph["pkg.sub.e"] == {"pkg.sub"}
    assert graph["pkg.free"] == {"pkg.a", "pkg.d"} and graph["pkg"] == set()
    cycles = import_cycles(graph)
    assert cycles == [["pkg.a", "pkg.b", "pkg.c", "pkg.a"], ["pkg.d", "pkg.sub.e", "pkg.sub", "pkg.d"]]
    assert "pkg.a -> pkg.b -> pkg.c -> pkg.a" in _report(cycles)
    (tmp_path / "pkg" / "c.py").write_text("def g():\n    pass\n")
    (tmp_path / "pkg" / "sub" / "e.py").write_text("")
    assert import_cycles(import_graph(tmp_path, ["pkg"])) == []


#: The most lines a module may have: one concept a module, each readable whole.
MAX_MODULE_LINES = 700


def test_no_module_is_longer_than_the_limit():
    long = {str(f.relative_to(ROOT)): n for pkg in PACKAGES for f in sorted((ROOT / pkg).rglob("*.py"))
            if (n := len(f.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"

"""The layout of ``src/hydro`` (docs/architecture.md): each folder one layer, imports pointing one way.

Read from the source (every ``import`` statement, at module top, inside functions and under
``TYPE_CHECKING`` alike), so an import hidden in a function cannot hide a cycle.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator, Mapping
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
#: The node packages (each folder holds the package of its name): above the core, which imports none of
#: them (docs/architecture.md); with ``hydro_msgs``, the interfaces they are built with.
NODE_PACKAGES = ("hydro_sim", "hydro_control", "hydro_estimation", "hydro_bringup")
REPOSITORY_PACKAGES = ("hydro", *NODE_PACKAGES, "hydro_msgs")

#: The layers of the core, lowest first (docs/architecture.md). A module may import its own package and
#: the packages of lower layers; ``topics`` and ``bag`` sit with ``base`` at the bottom, ``safety`` beside
#: ``control`` (both read the plant's parameters, neither imports the other), the ``hydro`` command on top.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("hydro", "hydro.base", "hydro.topics", "hydro.bag"),
    ("hydro.plant",),
    ("hydro.control", "hydro.safety"),
    ("hydro.impedance",),
    ("hydro.estimation",),
    ("hydro.modifiers",),
    ("hydro.scenario",),
    ("hydro.loops", "hydro.graph"),
    ("hydro.studies",),
    ("hydro.bench",),
    ("hydro.design",),
    ("hydro.cli",),
    NODE_PACKAGES,
)
#: Modules of the node packages that are tools, not nodes of the graph: what ``hydro bench`` runs as an
#: executable of its own (``hydro.bench.cli``) may import the core up to its benchmarks, the nodes only
#: layers 0-6.
NODE_TOOLS: frozenset[str] = frozenset(
    {"hydro_bringup.fault_bench", "hydro_bringup.fault_cases", "hydro_bringup.fault_restart"}
)
#: Modules that import inside functions, each for a start-up cost measured and stated in its docstring
#: or comment: the command modules (``hydro --help`` imports them all) and the packages whose names load
#: lazily (importing ``hydro.plant`` must not import numba).
DEFERRED_IMPORTS: frozenset[str] = frozenset(
    {
        "hydro.cli",
        "hydro.plant",
        "hydro.control",
        "hydro.plant.cli",
        "hydro.graph.cli",
        "hydro.graph.bag_cli",
        "hydro.studies.cli",
        "hydro.bench.cli",
        "hydro.design.cli",
    }
)


def modules(root: Path = SRC) -> dict[str, Path]:
    """Every module under ``root`` by dotted name (packages by their ``__init__``)."""
    found = {}
    for path in sorted(root.rglob("*.py")):
        parts = path.relative_to(root).with_suffix("").parts
        found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def imports(name: str, path: Path, known: Mapping[str, Path]) -> Iterator[tuple[str, int, bool]]:
    """(imported module, line, inside a function) for every import of ``hydro`` or a node package in
    ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]

    def walk(node: ast.AST, in_function: bool) -> Iterator[tuple[str, int, bool]]:
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef)
            if isinstance(child, ast.Import):
                for alias in child.names:
                    if alias.name.split(".")[0] in ("hydro", *NODE_PACKAGES):
                        yield alias.name, child.lineno, in_function
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    parents = package.split(".")[: len(package.split(".")) - child.level + 1]
                    base = ".".join([*parents, base] if base else parents)
                if base.split(".")[0] not in ("hydro", *NODE_PACKAGES):
                    continue
                for alias in child.names:  # ``from package import module`` imports the module
                    target = f"{base}.{alias.name}"
                    yield (target if target in known else base), child.lineno, in_function
            yield from walk(child, inner)

    yield from walk(tree, False)


IMPORTERS = ("import_module", "__import__")


def imports_by_name(path: Path) -> Iterator[tuple[str, int]]:
    """(module, line) for every module of the repository's packages that ``path`` imports by a literal name
    at run time: ``importlib.import_module("…")``, ``__import__("…")``, or a function of the module that
    passes its argument on to one of them, called with a literal (``_ros("hydro_bringup.wire")``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))

    def called(call: ast.Call) -> str:
        func = call.func
        return func.attr if isinstance(func, ast.Attribute) else func.id if isinstance(func, ast.Name) else ""

    wrappers = {
        function.name
        for function in ast.walk(tree)
        if isinstance(function, ast.FunctionDef | ast.AsyncFunctionDef)
        for call in ast.walk(function)
        if isinstance(call, ast.Call) and called(call) in IMPORTERS and call.args
        and isinstance(call.args[0], ast.Name)
        and call.args[0].id in {a.arg for a in function.args.args}
    }  # fmt: skip
    for call in ast.walk(tree):
        if not (isinstance(call, ast.Call) and called(call) in (*IMPORTERS, *wrappers) and call.args):
            continue
        name = call.args[0]
        if not (isinstance(name, ast.Constant) and isinstance(name.value, str)):
            continue
        if name.value.split(".")[0] in REPOSITORY_PACKAGES:
            yield name.value, call.lineno


def import_graph(known: Mapping[str, Path]) -> dict[str, set[str]]:
    return {
        name: {target for target, _, _ in imports(name, path, known) if target != name}
        for name, path in known.items()
    }


def cycles(graph: Mapping[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph.get(node, ())):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def layer(module: str) -> int:
    """The layer of ``module``: that of the longest package prefix named in :data:`LAYERS`."""
    best, rank = "", -1
    for i, members in enumerate(LAYERS):
        for prefix in members:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > len(best):
                best, rank = prefix, i
    return rank


def owner(module: str) -> str:
    """The folder (package) a module belongs to, or the top-level module itself."""
    parts = module.split(".")
    return ".".join(parts[:2])


def test_no_import_cycle_between_modules_of_src_hydro() -> None:
    found = cycles(import_graph(modules()))
    assert found == [], f"import cycles: {found}"


def test_the_cycle_finder_finds_a_cycle() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_every_package_of_src_hydro_has_a_layer() -> None:
    unplaced = sorted({owner(m) for m in modules() if layer(m) < 0})
    assert unplaced == [], f"add these to LAYERS (and docs/architecture.md): {unplaced}"


def test_imports_point_down_the_layers() -> None:
    known = modules()
    upward = [
        f"{name} (layer {layer(name)}) imports {target} (layer {layer(target)}) at line {line}"
        for name, path in known.items()
        for target, line, _ in imports(name, path, known)
        if owner(target) != owner(name) and layer(target) >= layer(name) and name != "hydro"
    ]
    assert upward == []


def test_imports_are_at_module_top_except_for_a_measured_start_up_cost() -> None:
    known = modules()
    inside = [
        f"{name}:{line} imports {target}"
        for name, path in known.items()
        if name not in DEFERRED_IMPORTS
        for target, line, in_function in imports(name, path, known)
        if in_function
    ]
    assert inside == []


@pytest.mark.parametrize("name", sorted(DEFERRED_IMPORTS))
def test_a_deferred_import_says_why(name: str) -> None:
    text = modules()[name].read_text(encoding="utf-8")
    assert "measured start-up cost" in " ".join(text.split()), f"{name} defers imports without saying why"


def test_no_module_of_src_hydro_imports_a_repository_package_by_its_name_at_run_time() -> None:
    """An import by name is an import the layer rules cannot see (and a node package loaded by the core
    is a cycle between the core and the nodes)."""
    by_name = [
        f"{path.relative_to(SRC)}:{line} imports {target} by name"
        for path in modules().values()
        for target, line in imports_by_name(path)
    ]
    assert by_name == []


def test_the_by_name_finder_finds_an_import_by_name(tmp_path: Path) -> None:
    source = (
        "import importlib\nfrom importlib import import_module\n"
        "def _ros(module):\n    return importlib.import_module(module)\n"
        "wire = _ros('hydro_bringup.wire')\nrclpy = _ros('rclpy')\n"
        "core = import_module('hydro.loops')\nnode = __import__('hydro_sim.driver')\n"
        "for name in ('hydro.cli',):\n    importlib.import_module(name)\n"
    )
    path = tmp_path / "by_name.py"
    path.write_text(source, encoding="utf-8")
    found = sorted(imports_by_name(path))
    assert found == [("hydro.loops", 7), ("hydro_bringup.wire", 5), ("hydro_sim.driver", 8)]


def test_the_core_imports_no_node_package() -> None:
    known = modules()
    into_nodes = [
        f"{name}:{line} imports {target}"
        for name, path in known.items()
        for target, line, _ in imports(name, path, known)
        if target.split(".")[0] in NODE_PACKAGES
    ]
    assert into_nodes == []


def test_nodes_import_blocks_and_the_sample_clock_never_loops_graph_or_studies() -> None:
    root = SRC.parent
    known = modules()
    top = layer("hydro.scenario")
    above = [
        f"{path.relative_to(root)}:{line} imports {target}"
        for package in NODE_PACKAGES
        for path in sorted((root / package / package).glob("*.py"))
        if f"{package}.{path.stem}" not in NODE_TOOLS
        for target, line, _ in imports(f"{package}.{path.stem}", path, known)
        if target.split(".")[0] == "hydro" and layer(target) > top
    ]
    assert above == []


def test_node_tools_import_the_core_up_to_its_benchmarks() -> None:
    root = SRC.parent
    known = modules()
    top = layer("hydro.bench")
    above = [
        f"{tool}:{line} imports {target}"
        for tool in sorted(NODE_TOOLS)
        for target, line, _ in imports(
            tool, root / tool.split(".")[0] / f"{tool.replace('.', '/')}.py", known
        )
        if target.split(".")[0] == "hydro" and layer(target) > top
    ]
    assert above == []

"""Everything the repository cites is in the repository: documents, files and ``hydro…`` modules.

Scanned: every tracked text file (code, docstrings, comments, parameter files, docs). A reference is
- a Markdown document (``*.md``): it must exist, relative to the repository, to the citing file, or as
  the name of a tracked document;
- a path into one of the repository's folders (``docs/graph.md``, ``src/hydro/plant/unimate.yaml``,
  ``hydro/modifiers/modifiers.yaml``, ``hydro_sim/driver.py``): it must exist;
- a dotted module path (``hydro.scenario.wiring.resolve``, ``hydro_bringup.wire``): the module must exist
  and the first name after it must be defined there;
and nothing may cite the founding specification or the documents of the old layout, which are not here.
"""

from __future__ import annotations

import ast
import re
import subprocess
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TEXT_SUFFIXES = {".py", ".md", ".yaml", ".yml", ".msg", ".srv", ".toml", ".cfg", ".txt", ".xml", ".sh", ""}
#: Outside the repository: cited nowhere (what they held is in docs/).
ABSENT = re.compile(r"\bSPEC\b|\b(COMMON|GRAPH)\.md\b")
#: Files a run writes (named in docs as outputs, not as documents of the repository).
OUTPUTS = {"report.md"}
#: Python packages of the repository → the folder that holds them.
NODE_PACKAGES = ("hydro_sim", "hydro_control", "hydro_estimation", "hydro_bringup")
PACKAGES = {"hydro": ROOT / "src" / "hydro", **{name: ROOT / name / name for name in NODE_PACKAGES}}
#: A dotted name ending in one of these is a file name (``hydro_sim.log``), not a module.
FILE_ENDINGS = {"log", "py", "md", "yaml", "json", "csv", "png", "npz", "mcap", "txt"}
FOLDERS = ("docs", "src", "scenarios", "scripts", "tests", "hydro_msgs", *PACKAGES)

DOCUMENT = re.compile(r"(?<![\w./-])([\w./-]*[\w-]\.md)\b")
PATH = re.compile(rf"(?<![\w./-])((?:{'|'.join(FOLDERS)})/[\w./-]*\.\w+)")
MODULE = re.compile(rf"(?<![\w./])((?:{'|'.join(PACKAGES)})(?:\.\w+)+)(?![\w*])")


def tracked() -> list[Path]:
    """The tracked text files, this one left out (it spells what it looks for)."""
    files = tracked_all()
    return [f for f in files if f.is_file() and f.suffix in TEXT_SUFFIXES and f != Path(__file__)]


def _text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        return ""


@cache
def _defined(module: Path) -> frozenset[str]:
    """Top-level names of a module: definitions, assignments, imports, ``__all__``."""
    names: set[str] = set()
    tree = ast.parse(module.read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            for target in node.targets if isinstance(node, ast.Assign) else [node.target]:
                names.update(n.id for n in ast.walk(target) if isinstance(n, ast.Name))
            if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets
            ):
                names.update(ast.literal_eval(node.value))
        elif isinstance(node, ast.Import | ast.ImportFrom):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
    return frozenset(names)


def module_problem(reference: str) -> str | None:
    """Why the dotted ``reference`` does not resolve (None: it does)."""
    parts = reference.split(".")
    folder = PACKAGES[parts[0]]
    depth = 1
    while depth < len(parts) and (
        (folder.joinpath(*parts[1 : depth + 1]).with_suffix(".py")).is_file()
        or (folder.joinpath(*parts[1 : depth + 1]) / "__init__.py").is_file()
    ):
        depth += 1
    if depth == len(parts):
        return None
    inner = folder.joinpath(*parts[1:depth])
    module = inner / "__init__.py" if inner.is_dir() else inner.with_suffix(".py")
    if not module.is_file():
        return f"no module {'.'.join(parts[:depth])}"
    if parts[depth] in _defined(module):
        return None
    return f"{'.'.join(parts[:depth])} defines no {parts[depth]!r}"


@cache
def _documents() -> frozenset[str]:
    return frozenset(p.name for p in tracked_all() if p.suffix == ".md")


def tracked_all() -> list[Path]:
    names = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.splitlines()
    return [ROOT / n for n in names]


def problems(path: Path, text: str | None = None) -> list[str]:
    """What ``path`` (its ``text``, default: read) cites that the repository lacks, one line each."""
    text = _text(path) if text is None else text
    found = []
    documents = _documents()
    for number, line in enumerate(text.splitlines(), 1):
        where = f"{path.relative_to(ROOT)}:{number}"
        if ABSENT.search(line):
            found.append(f"{where}: cites a document outside the repository: {line.strip()[:90]}")
        for name in DOCUMENT.findall(line):
            if name in OUTPUTS or "*" in name:
                continue
            exists = (ROOT / name).is_file() or (path.parent / name).is_file()
            if not exists and ("/" in name or name not in documents):
                found.append(f"{where}: no document {name}")
        for name in PATH.findall(line):
            name = name.rstrip(".")
            if "*" in name or "<" in name:
                continue
            # from the top, or inside a package's folder (``hydro/…`` under src/, ``hydro_sim/…`` inside it)
            candidates = [ROOT / name, ROOT / "src" / name, ROOT / name.split("/")[0] / name]
            if not any(c.exists() for c in candidates):
                found.append(f"{where}: no file {name}")
        for name in MODULE.findall(line):
            if name.rsplit(".", 1)[-1] in FILE_ENDINGS:
                continue
            why = module_problem(name.rstrip("."))
            if why:
                found.append(f"{where}: {name}: {why}")
    return found


def test_every_reference_names_something_the_repository_holds() -> None:
    found = [p for path in tracked() for p in problems(path)]
    assert found == [], "\n".join(found)


@pytest.mark.parametrize(
    ("line", "bad"),
    [
        ("the force axis (see NOWHERE.md)", True),
        ("as docs/graph.md says", False),
        ("see docs/nothing.md", True),
        ("hydro.scenario.wiring.resolve", False),
        ("hydro.scenario.core.build", True),
        ("hydro.scenario.wiring.nothing", True),
        ("the rule (" + "SPEC §7)", True),
        ("``hydro_bringup.wire``", False),
        ("src/hydro/plant/unimate.yaml and hydro/modifiers/modifiers.yaml", False),
        ("src/hydro/plant/missing.yaml", True),
    ],
)
def test_the_checker_tells_a_good_reference_from_a_bad_one(line: str, bad: bool) -> None:
    assert bool(problems(ROOT / "tests" / "probe.md", line)) is bad

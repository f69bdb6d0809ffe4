"""The layout of ``sixdof_id`` (docs/architecture.md, issue 16), checked on the code.

The import graph is read from the source (every ``import``, also those inside functions), so
a cycle that only closes at run time is found too.  Checked: no cycle; no ``_private`` name
imported across packages; nothing outside the CLI imports ``sixdof_id.cli``; the generator
imports no identifier code; every module imports; and the tree at the top of
``docs/architecture.md`` names every package of the code and no other.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "sixdof_id"


def _modules() -> dict[str, tuple[Path, bool]]:
    mods = {}
    for p in sorted(PKG.rglob("*.py")):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        mods[".".join(parts)] = (p, is_pkg)
    return mods


MODS = _modules()


def _owner(name: str) -> str:
    """The module of a dotted name (``sixdof_id.io.adams.adm.read_adm`` → ``…adm``)."""
    while name and name not in MODS:
        name = name.rpartition(".")[0]
    return name


def _package(mod: str) -> str:
    return mod if MODS[mod][1] else mod.rpartition(".")[0]


def _imports(mod: str):
    """(target module, imported name or None) of every import in ``mod``."""
    path, is_pkg = MODS[mod]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{mod}: relative import (absolute imports only)"
            if not (node.module or "").startswith("sixdof_id"):
                continue
            for a in node.names:
                full = f"{node.module}.{a.name}"
                yield (full if full in MODS else _owner(node.module)), a.name
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("sixdof_id"):
                    yield _owner(a.name), None


GRAPH = {m: {t for t, _ in _imports(m) if t and t != m} for m in MODS}


def _cycles() -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, count = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = count[0]
        count[0] += 1
        stack.append(v)
        on.add(v)
        for w in GRAPH[v]:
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

    for v in GRAPH:
        if v not in index:
            visit(v)
    return out


def test_the_graph_is_read():
    assert len(MODS) > 50 and sum(map(len, GRAPH.values())) > 100
    assert "sixdof_id.wrench.solve" in GRAPH["sixdof_id.api"]


def test_no_import_cycle():
    assert _cycles() == []


def test_the_cycle_finder_finds_a_cycle(monkeypatch):
    monkeypatch.setitem(
        GRAPH, "sixdof_id.core.lsq", GRAPH["sixdof_id.core.lsq"] | {"sixdof_id.api"}
    )
    assert any("sixdof_id.api" in c for c in _cycles())


def test_no_private_name_crosses_a_package():
    crossing = [
        (m, t, name)
        for m in MODS
        for t, name in _imports(m)
        if t and name and name.startswith("_") and not name.startswith("__")
        and _package(t) != _package(m)
    ]  # fmt: skip
    assert crossing == []


def test_nothing_imports_the_cli():
    users = [m for m in MODS if not m.startswith("sixdof_id.cli") and any(
        t.startswith("sixdof_id.cli") for t in GRAPH[m])]  # fmt: skip
    assert users == []


def test_the_generator_imports_no_identifier_code():
    allowed = ("sixdof_id.generator", "sixdof_id.models.robot", "sixdof_id.models.samples",
               "sixdof_id.errors", "sixdof_id.io.atomic", "sixdof_id")  # fmt: skip
    for m in [m for m in MODS if m.startswith("sixdof_id.generator")]:
        bad = sorted(t for t in GRAPH[m] if not t.startswith(allowed))
        assert bad == [], m


def test_every_module_imports():
    """Each module imports in a fresh interpreter, the deepest first (a module that works
    only after another was imported fails here)."""
    # need numba, or the C built at install (tests/test_native_build.py imports that one)
    optional = ("sixdof_id.kernels.jit", "sixdof_id.kernels.compiled", "sixdof_id.kernels.native")
    mods = sorted((m for m in MODS if m not in optional and not m.endswith("__main__")),
                  key=lambda m: (-m.count("."), m))  # fmt: skip
    code = "import importlib, sys\nfor m in sys.argv[1:]:\n    importlib.import_module(m)\n"
    subprocess.run([sys.executable, "-c", code, *mods], cwd=ROOT, check=True)


def test_the_documented_tree_matches_the_packages():
    text = (ROOT / "docs" / "architecture.md").read_text()
    assert text.startswith("# Architecture\n\n```\nsixdof_id/\n"), "the tree comes first"
    tree = text.split("```")[1]
    documented, stack = set(), []
    for line in tree.splitlines()[1:]:
        m = re.match(r"^([│ ]*)[├└]── (\w+)/", line)
        if not m:
            continue
        depth = len(m.group(1)) // 4
        stack[depth:] = [m.group(2)]
        documented.add("/".join(stack))
    actual = {str(p.parent.relative_to(PKG)) for p in PKG.rglob("__init__.py") if p.parent != PKG}
    actual |= {str(p.parent.relative_to(PKG)) for p in PKG.rglob("*.c")}  # C source folders
    assert documented == actual

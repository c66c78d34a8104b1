"""The layering holds: no import circle among modules or among folders (grimp; lazy and
TYPE_CHECKING imports count), and the import-linter contract in pyproject.toml is kept."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from tests.conftest import ROOT

grimp = pytest.importorskip("grimp")

ROOTS = ("framework", "seeders", "optimisers")


def _graph():
    return grimp.build_graph(*ROOTS)


def _cycles(adj: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one node (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = 0
    for root in adj:
        if root in index:
            continue
        work = [(root, iter(adj[root]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(adj.get(w, ()))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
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
    return out


def test_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_module_circles():
    g = _graph()
    adj = {m: set(g.find_modules_directly_imported_by(m)) for m in g.modules}
    # a package's __init__ that re-exports a child is not a circle of the child's
    for m, deps in adj.items():
        deps.discard(m)
    assert _cycles(adj) == []


def test_no_folder_circles():
    g = _graph()
    folder = {m: (m if g.find_children(m) else m.rpartition(".")[0]) for m in g.modules}
    adj: dict[str, set[str]] = {}
    for m in g.modules:
        for d in g.find_modules_directly_imported_by(m):
            a, b = folder[m], folder[d]
            # a folder may use its own subfolders and they may use their parent's siblings
            if a != b and not b.startswith(a + ".") and not a.startswith(b + "."):
                adj.setdefault(a, set()).add(b)
            adj.setdefault(b, set())
    assert _cycles(adj) == []


@pytest.mark.skipif(shutil.which("lint-imports") is None, reason="import-linter not installed")
def test_import_linter_contract_is_kept():
    r = subprocess.run(["lint-imports"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:]

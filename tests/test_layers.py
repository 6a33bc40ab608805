"""The architecture as a test: the layer contract (import-linter) and an acyclic import graph."""

import shutil
import subprocess
import sys
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_layer_contract_is_kept():
    """Imports point one way, from the model up to the CLI (contract in pyproject.toml)."""
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.fail("lint-imports not installed: the test extra includes import-linter")
    res = subprocess.run([exe, "--config", str(ROOT / "pyproject.toml"), "--no-cache"],
                         capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stdout[-4000:] + res.stderr[-2000:]


def _cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """Every import cycle, once, as its sorted modules: an import ``a -> b`` closes one when
    grimp finds a chain back from ``b`` to ``a`` (its own graph search)."""
    out = set()
    for a in sorted(graph.modules):
        for b in sorted(graph.find_modules_directly_imported_by(a)):
            back = graph.find_shortest_chain(importer=b, imported=a)
            if back is not None:
                out.add(tuple(sorted(set(back) | {a})))
    return [list(c) for c in sorted(out)]


def test_import_graph_is_acyclic():
    """No module imports itself through others (lazy imports inside functions count)."""
    graph = grimp.build_graph("og5_fmi", include_external_packages=False)
    # The top-level package is the public API: it imports every layer and nothing imports it.
    importers_of_root = sorted(graph.find_modules_that_directly_import("og5_fmi"))
    assert importers_of_root == [], f"modules import the public API package: {importers_of_root}"
    assert _cycles(graph) == []


def test_cycle_finder_finds_a_cycle():
    graph = grimp.ImportGraph()
    for m in ("p", "p.a", "p.b", "p.c"):
        graph.add_module(m)
    graph.add_import(importer="p.a", imported="p.b")
    graph.add_import(importer="p.b", imported="p.a")
    graph.add_import(importer="p.c", imported="p.a")
    assert _cycles(graph) == [["p.a", "p.b"]]
    for m in ("p.d", "p.e"):  # a longer one: c -> d -> e -> c
        graph.add_module(m)
    graph.add_import(importer="p.c", imported="p.d")
    graph.add_import(importer="p.d", imported="p.e")
    graph.add_import(importer="p.e", imported="p.c")
    assert _cycles(graph) == [["p.a", "p.b"], ["p.c", "p.d", "p.e"]]

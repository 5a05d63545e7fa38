"""The import graph of every module of hhc, hhc.models and hhc.controllers has no cycle, no
module takes a private name of another, and a function-level import defers a third-party
package or does not exist.

The graph is read from the source (``tests/reference/import_graph.py``): function-level and
``TYPE_CHECKING`` imports are edges too, relative imports are resolved and ``from pkg import
submodule`` is an edge to the submodule.  A cycle closed by a function-level import is still a
cycle: the two modules are one concept cut in two (or a helper that belongs below both).  A
private name (``_y``, dunders such as ``__version__`` aside) is private to its module: a
module that needs it needs a public name.  A function-level import is a module-level import in
disguise unless the imported module loads a third-party package the importer does not load
itself (cvxpy, python-control, matplotlib, dask, pandas; numpy and scipy for the command line,
whose start must not pay for them).  The first tests run the checker on a synthetic package
with known faults, so it is proven able to fail.
"""

from __future__ import annotations

from pathlib import Path
from textwrap import dedent

import pytest

from tests.reference import import_graph as ig

ROOT = Path(__file__).resolve().parents[1]
#: source folder -> installed package
FOLDERS = {
    ROOT / "hhc": "hhc",
    ROOT / "models": "hhc.models",
    ROOT / "controllers": "hhc.controllers",
}
SOURCES = ig.module_sources(FOLDERS)
GRAPH = ig.graph(SOURCES)


def _write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(dedent(text))


#: a package with two cycles (one closed by a function-level relative import, one by a
#: TYPE_CHECKING import and a ``from pkg import submodule``), one private import, one name
#: taken through a lazy export map, and two function-level imports (one deferring a
#: third-party package, one deferring nothing)
SYNTHETIC = {
    "pkg/__init__.py": "",
    "pkg/a.py": """\
        from pkg.b import f
        public = 1
        _hidden = 2
        __version__ = "1"
        """,
    "pkg/b.py": """\
        def f():
            from . import a
            return a
        """,
    "pkg/c.py": "from .a import _hidden, public, __version__\n",
    "pkg/d.py": """\
        from typing import TYPE_CHECKING
        if TYPE_CHECKING:
            from pkg.e import E
        """,
    "pkg/e.py": "from pkg import d\nclass E: ...\n",
    "pkg/sub/__init__.py": '_EXPORTS = {"thing": "pkg.sub.impl"}\n',
    "pkg/sub/impl.py": "import json\nimport heavylib.core\nthing = 1\n",
    "pkg/sub/deep.py": "from .. import a\nfrom ..sub import impl\n",
    "pkg/f.py": "from pkg.sub import thing\n",
    "pkg/h.py": """\
        import os
        class H:
            def run(self):
                from pkg.f import thing
                return thing
            def idle(self):
                from pkg.c import public
                return public
        """,
}


def _synthetic(tmp_path):
    _write(tmp_path, SYNTHETIC)
    sources = ig.module_sources({tmp_path / "pkg": "pkg"})
    return sources, ig.graph(sources, prefixes=("pkg",))


def test_graph_resolves_relative_submodule_and_lazy_imports(tmp_path):
    sources, graph = _synthetic(tmp_path)
    assert set(sources) == {
        "pkg",
        "pkg.a",
        "pkg.b",
        "pkg.c",
        "pkg.d",
        "pkg.e",
        "pkg.f",
        "pkg.h",
        "pkg.sub",
        "pkg.sub.impl",
        "pkg.sub.deep",
    }

    def targets(module):
        return sorted({i.target for i in graph[module]})

    assert targets("pkg.b") == ["pkg.a"]  # `from . import a` is the submodule
    assert targets("pkg.e") == ["pkg.d"]  # `from pkg import d` too
    assert targets("pkg.sub.deep") == ["pkg.a", "pkg.sub.impl"]  # level-2 and level-1
    assert targets("pkg.f") == ["pkg.sub", "pkg.sub.impl"]  # the lazy name's origin
    assert targets("pkg.sub.impl") == []  # json and heavylib are not the package's
    (b,) = graph["pkg.b"]
    assert b.function_level and not b.type_checking and b.line == 2
    (d,) = graph["pkg.d"]
    assert d.type_checking and not d.function_level and d.names == ("E",)
    assert {i.function_level for i in graph["pkg.h"]} == {True}


def test_checker_finds_the_known_cycles(tmp_path):
    _, graph = _synthetic(tmp_path)
    found = ig.cycles(graph)
    assert [(m, [(i.importer, i.target, i.line) for i in c]) for m, c in found] == [
        (["pkg.a", "pkg.b"], [("pkg.a", "pkg.b", 1), ("pkg.b", "pkg.a", 2)]),
        (["pkg.d", "pkg.e"], [("pkg.d", "pkg.e", 3), ("pkg.e", "pkg.d", 1)]),
    ]
    # without the two closing statements the graph is acyclic
    graph["pkg.b"] = []
    graph["pkg.d"] = [i for i in graph["pkg.d"] if not i.type_checking]
    assert ig.cycles(graph) == []


def test_strongly_connected_components_on_a_known_graph():
    """Two components (a 3-cycle and a self-loop) among acyclic nodes."""
    edges = {"a": ["b"], "b": ["c"], "c": ["a", "d"], "d": ["e"], "e": ["e"], "f": ["a"]}
    assert ig.strongly_connected(edges) == [["a", "b", "c"], ["e"]]
    assert ig.find_cycle(edges, ["a", "b", "c"]) == ["a", "b", "c", "a"]
    assert ig.find_cycle(edges, ["e"]) == ["e", "e"]
    assert ig.strongly_connected({"a": ["b"], "b": []}) == []


def test_checker_finds_the_known_private_import(tmp_path):
    _, graph = _synthetic(tmp_path)
    found = [(i.importer, i.line, name) for i, name in ig.private_imports(graph)]
    assert found == [("pkg.c", 1, "_hidden")]  # public and __version__ are fine


def test_checker_finds_the_needless_function_level_import(tmp_path):
    sources, graph = _synthetic(tmp_path)
    loads = ig.third_party_at_import(sources, prefixes=("pkg",))
    assert loads["pkg.sub.impl"] == {"heavylib"}
    assert loads["pkg.f"] == {"heavylib"}  # through the lazy export
    assert loads["pkg.h"] == set()  # os is the standard library
    found = [(i.importer, i.target) for i, _ in ig.needless_function_imports(graph, loads)]
    # h.run defers heavylib (kept); h.idle defers nothing; b.f closes a cycle, deferring
    # nothing either
    assert sorted(found) == [("pkg.b", "pkg.a"), ("pkg.h", "pkg.c")]


def test_every_module_is_in_the_graph():
    """The three source folders are read whole (hhc/models and hhc/controllers are links to
    the top-level folders and are read once, under their package names)."""
    assert {"hhc", "hhc.cli._common", "hhc.models.fem", "hhc.controllers.registry"} <= set(GRAPH)
    assert not any(m.startswith(("hhc.examples",)) for m in GRAPH)
    files = [p.resolve() for p in SOURCES.values()]
    assert len(files) == len(set(files))
    assert sum(len(v) for v in GRAPH.values()) > 100


def test_no_import_cycles():
    """No cycle, function-level and TYPE_CHECKING imports included."""
    found = ig.cycles(GRAPH)
    lines = []
    for members, statements in found:
        lines.append(f"cycle among {', '.join(members)}:")
        lines += [
            f"    {i.where()}{'  (in a function)' if i.function_level else ''}" for i in statements
        ]
    if found:
        pytest.fail(f"{len(found)} import cycles:\n" + "\n".join(lines), pytrace=False)


def test_no_private_names_across_modules():
    """``from x import _y`` takes a name private to x: make it public or move it."""
    found = ig.private_imports(GRAPH)
    statements = {(i.importer, i.line) for i, _ in found}
    lines = [f"    {name:20s} {i.importer}:{i.line} from {i.target}" for i, name in found]
    if found:
        pytest.fail(
            f"{len(found)} private names imported across modules in {len(statements)} "
            "statements:\n" + "\n".join(lines),
            pytrace=False,
        )


def test_function_level_imports_defer_a_third_party_package():
    """A function-level import of a toolbox module is kept only when the module it imports
    loads a third-party package the importer does not (cvxpy, control, matplotlib, dask,
    pandas, a scipy subpackage; numpy too for the command line)."""
    loads = ig.third_party_at_import(SOURCES)
    found = ig.needless_function_imports(GRAPH, loads)
    lines = [f"    {i.where()}" for i, _ in found]
    if found:
        pytest.fail(
            f"{len(found)} function-level imports defer no third-party package (import them "
            "at module level, or cut the cycle they close):\n" + "\n".join(lines),
            pytrace=False,
        )

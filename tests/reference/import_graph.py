"""The import graph of a set of source folders, read from the source (no module is imported).

Every ``import`` and ``from ... import`` statement of every module counts, wherever it stands:
at module level, inside a function (a *function-level* import) or under
``if TYPE_CHECKING:``.  Relative imports are resolved against the importing module's package;
``from pkg import name`` is an edge to the submodule ``pkg.name`` when that module exists, and
otherwise an edge to ``pkg`` and, when ``pkg`` is a package with lazy exports (a literal
``_EXPORTS = {"name": "module", ...}`` in its ``__init__``), to the module the name comes from.

Used by ``tests/test_imports.py`` (cycles, private names, function-level imports) and
``tests/test_layout.py`` (layers).
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "Import",
    "cycles",
    "find_cycle",
    "imports_of",
    "lazy_exports",
    "module_sources",
    "graph",
    "private_imports",
    "strongly_connected",
]


@dataclass(frozen=True)
class Import:
    """One imported module of one statement.

    Parameters
    ----------
    importer : str
        The module holding the statement.
    target : str
        The imported module (absolute name).
    line : int
        Line of the statement in the importer's file.
    names : tuple of str
        For ``from target import a, b``: the names taken from ``target`` that are not
        submodules (empty for ``import target`` and for a submodule import).
    function_level : bool
        The statement is inside a function (or a method).
    type_checking : bool
        The statement is under ``if TYPE_CHECKING:`` (or ``typing.TYPE_CHECKING``).
    statement : str
        The statement as written (for messages).
    """

    importer: str
    target: str
    line: int
    names: tuple[str, ...] = ()
    function_level: bool = False
    type_checking: bool = False
    statement: str = ""

    def where(self) -> str:
        """``module:line: statement`` for a message."""
        return f"{self.importer}:{self.line}: {self.statement}"


def module_sources(folders: Mapping[Path, str]) -> dict[str, Path]:
    """Module name -> source file of every ``*.py`` under each folder.

    A file reached through a symbolic link to another folder (``hhc/models`` -> ``models``) is
    left out: that folder is listed with its own package name.

    Parameters
    ----------
    folders : mapping of Path to str
        Source folder -> the package name it is installed as.
    """
    out: dict[str, Path] = {}
    for folder, package in folders.items():
        root = Path(folder).resolve()
        for path in sorted(Path(folder).rglob("*.py")):
            if not path.resolve().is_relative_to(root):
                continue
            rel = path.relative_to(folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out[".".join([package, *parts])] = path
    return out


def lazy_exports(sources: Mapping[str, Path]) -> dict[str, dict[str, str]]:
    """Package -> its literal ``_EXPORTS`` map (public name -> defining module), if it has one."""
    out: dict[str, dict[str, str]] = {}
    for module, path in sources.items():
        if path.name != "__init__.py":
            continue
        for node in ast.parse(path.read_text()).body:
            targets = node.targets if isinstance(node, ast.Assign) else []
            if any(isinstance(t, ast.Name) and t.id == "_EXPORTS" for t in targets):
                value = ast.literal_eval(node.value)  # type: ignore[union-attr]
                out[module] = {str(k): str(v) for k, v in value.items()}
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _statements(tree: ast.Module):
    """(node, function_level, type_checking) for every import statement of a module."""

    def walk(node: ast.AST, function_level: bool, type_checking: bool):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Import | ast.ImportFrom):
                yield child, function_level, type_checking
            elif isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
                yield from walk(child, True, type_checking)
            elif isinstance(child, ast.If) and _is_type_checking(child.test):
                for stmt in child.body:
                    yield from walk(ast.Module(body=[stmt], type_ignores=[]), function_level, True)
                for stmt in child.orelse:
                    yield from walk(
                        ast.Module(body=[stmt], type_ignores=[]), function_level, type_checking
                    )
            else:
                yield from walk(child, function_level, type_checking)

    yield from walk(tree, False, False)


def imports_of(
    module: str,
    path: Path,
    modules: Iterable[str],
    exports: Mapping[str, Mapping[str, str]] | None = None,
    prefixes: tuple[str, ...] = ("hhc",),
) -> list[Import]:
    """Every import of ``module`` (file ``path``) whose target starts with one of ``prefixes``.

    Parameters
    ----------
    module : str
        The module's absolute name.
    path : Path
        Its source file.
    modules : iterable of str
        Every known module name (to tell ``from pkg import submodule`` from a name).
    exports : mapping, optional
        Lazy export maps (:func:`lazy_exports`).
    prefixes : tuple of str
        Top-level names whose imports are kept (the rest, third-party and standard library,
        is dropped).
    """
    known = set(modules)
    exports = exports or {}
    source = path.read_text()
    tree = ast.parse(source)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out: list[Import] = []

    def keep(name: str) -> bool:
        return any(name == p or name.startswith(p + ".") for p in prefixes)

    for node, function_level, type_checking in _statements(tree):
        text = " ".join((ast.get_source_segment(source, node) or "").split())
        common = dict(
            importer=module,
            line=node.lineno,
            function_level=function_level,
            type_checking=type_checking,
            statement=text,
        )
        if isinstance(node, ast.Import):
            out += [Import(target=a.name, **common) for a in node.names if keep(a.name)]
            continue
        if node.level:
            base = package
            for _ in range(node.level - 1):
                base = base.rpartition(".")[0]
            base = f"{base}.{node.module}" if node.module else base
        else:
            base = node.module or ""
        if not keep(base):
            continue
        names = []
        for alias in node.names:
            sub = f"{base}.{alias.name}"
            if sub in known:
                out.append(Import(target=sub, **common))
            else:
                names.append(alias.name)
        if names or not node.names:
            out.append(Import(target=base, names=tuple(names), **common))
        for name in names:
            origin = exports.get(base, {}).get(name)
            if origin is not None and origin != base:
                out.append(Import(target=origin, names=(name,), **common))
    return out


def graph(
    sources: Mapping[str, Path], prefixes: tuple[str, ...] = ("hhc",)
) -> dict[str, list[Import]]:
    """Module -> its imports (:func:`imports_of`) for every module of ``sources``."""
    exports = lazy_exports(sources)
    return {
        m: imports_of(m, p, sources, exports, prefixes=prefixes) for m, p in sorted(sources.items())
    }


def strongly_connected(edges: Mapping[str, Iterable[str]]) -> list[list[str]]:
    """Strongly connected components (Tarjan's algorithm, iterative), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = 0
    nodes = sorted(set(edges) | {t for ts in edges.values() for t in ts})
    succ = {n: sorted(set(edges.get(n, ()))) for n in nodes}
    for root in nodes:
        if root in index:
            continue
        work = [(root, 0)]
        while work:
            node, i = work.pop()
            if i == 0:
                index[node] = low[node] = counter
                counter += 1
                stack.append(node)
                on_stack.add(node)
            for j in range(i, len(succ[node])):
                nxt = succ[node][j]
                if nxt not in index:
                    work.append((node, j + 1))
                    work.append((nxt, 0))
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            else:
                if low[node] == index[node]:
                    comp = []
                    while True:
                        top = stack.pop()
                        on_stack.discard(top)
                        comp.append(top)
                        if top == node:
                            break
                    if len(comp) > 1 or node in succ[node]:
                        out.append(sorted(comp))
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[node])
    return sorted(out)


def find_cycle(edges: Mapping[str, Iterable[str]], component: list[str]) -> list[str]:
    """A shortest cycle through the first module of ``component`` (a strongly connected
    component), as ``[a, b, ..., a]``."""
    inside = set(component)
    start = component[0]
    previous: dict[str, str] = {}
    frontier = [start]
    while frontier:
        nxt_frontier = []
        for node in frontier:
            for nxt in sorted(set(edges.get(node, ()))):
                if nxt not in inside:
                    continue
                if nxt == start:
                    path = [node]
                    while path[-1] != start:
                        path.append(previous[path[-1]])
                    return [*reversed(path), start]
                if nxt not in previous:
                    previous[nxt] = node
                    nxt_frontier.append(nxt)
        frontier = nxt_frontier
    raise ValueError(f"{component} is not a cycle")


def cycles(imports: Mapping[str, list[Import]]) -> list[tuple[list[str], list[Import]]]:
    """Every import cycle: for each strongly connected component of the graph, its modules,
    and the statements of one shortest cycle through it followed by every other statement
    between its modules (all of them must go for the component to fall apart)."""
    edges: dict[str, set[str]] = {m: {i.target for i in imps} for m, imps in imports.items()}
    out = []
    for comp in strongly_connected(edges):
        path = find_cycle(edges, comp)
        cycle = [
            next(i for i in imports[a] if i.target == b)
            for a, b in zip(path[:-1], path[1:], strict=True)
        ]
        inside = set(comp)
        rest = [
            i for m in comp for i in imports.get(m, ()) if i.target in inside and i not in cycle
        ]
        out.append((comp, cycle + rest))
    return out


def private_imports(imports: Mapping[str, list[Import]]) -> list[tuple[Import, str]]:
    """``from x import _y`` across modules: (statement, private name) for every name that
    starts with an underscore and is not a dunder (``__version__``) nor a submodule."""
    out = []
    for imps in imports.values():
        for imp in imps:
            if imp.target == imp.importer:
                continue
            for name in imp.names:
                if name.startswith("_") and not (name.startswith("__") and name.endswith("__")):
                    out.append((imp, name))
    # a name taken from a lazy package appears twice (package and origin): report it once
    once = {(imp.importer, imp.line, name): (imp, name) for imp, name in out}
    return [once[k] for k in sorted(once)]


def _third_party_name(name: str, prefixes: tuple[str, ...]) -> str | None:
    """The third-party package an absolute import loads (scipy by subpackage: its submodules
    load separately), or None for the standard library and the package's own modules."""
    top = name.split(".")[0]
    if top in sys.stdlib_module_names or top == "__future__":
        return None
    if any(name == p or name.startswith(p + ".") for p in prefixes):
        return None
    return ".".join(name.split(".")[:2]) if top == "scipy" else top


def third_party_at_import(
    sources: Mapping[str, Path], prefixes: tuple[str, ...] = ("hhc",)
) -> dict[str, set[str]]:
    """Module -> the third-party packages that importing it loads: its own module-level
    imports (not those in functions or under ``TYPE_CHECKING``) and, transitively, those of
    the modules it imports at module level and of their parent packages."""
    exports = lazy_exports(sources)
    own: dict[str, set[str]] = {}
    deps: dict[str, set[str]] = {}
    for module, path in sources.items():
        tree = ast.parse(path.read_text())
        mine: set[str] = set()
        for node, function_level, type_checking in _statements(tree):
            if function_level or type_checking:
                continue
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif node.level == 0 and node.module:
                names = [node.module]
            else:
                names = []
            mine |= {t for n in names if (t := _third_party_name(n, prefixes))}
        own[module] = mine
        deps[module] = {
            i.target
            for i in imports_of(module, path, sources, exports, prefixes)
            if not (i.function_level or i.type_checking)
        }
    for module in sources:  # importing a module runs its parent packages first
        parts = module.split(".")
        deps[module] |= {".".join(parts[:k]) for k in range(1, len(parts))} & set(sources)
    out: dict[str, set[str]] = {}
    for module in sources:
        seen, todo, found = {module}, [module], set()
        while todo:
            m = todo.pop()
            found |= own.get(m, set())
            for d in deps.get(m, ()):
                if d not in seen:
                    seen.add(d)
                    todo.append(d)
        out[module] = found
    return out


def needless_function_imports(
    imports: Mapping[str, list[Import]], loads: Mapping[str, set[str]]
) -> list[tuple[Import, set[str]]]:
    """Function-level imports of the package's own modules that defer no third-party
    package: (statement, the packages it would defer -- empty) for each one.

    A function-level import is justified when the imported module loads a third-party package
    (:func:`third_party_at_import`) that the importing module does not load at import itself
    (cvxpy, control, matplotlib, dask, pandas; numpy and scipy for the command line, whose
    start must not pay for them); anything else is a module-level import in disguise.
    """
    out = []
    for module, imps in imports.items():
        for imp in imps:
            if not imp.function_level or imp.target not in loads:
                continue
            deferred = loads[imp.target] - loads.get(module, set())
            if not deferred:
                out.append((imp, deferred))
    return out

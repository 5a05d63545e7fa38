"""Every public function and class documents all its parameters (numpydoc), as python-control's
``docstrings_test`` checks its API.

"Public" is what a module exports in ``__all__``, and the public methods of exported classes.
A parameter is documented when the ``Parameters`` section of the docstring (the class
docstring for ``__init__``) has an entry ``name : ...`` for it (``a, b : ...`` documents both;
``*args`` / ``**kwargs`` entries are ``*args`` / ``**kwargs``).  Dataclasses document their
fields in the class docstring's ``Parameters`` or ``Attributes`` section.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import re

import pytest

import hhc

PACKAGES = ("hhc", "hhc.models", "hhc.controllers")
#: top-level packages of the optional extras (pyproject.toml)
OPTIONAL = ("dask", "distributed", "pandas")
#: entries of a numpydoc section: "name : type" or "name, other : type" at the section indent
_ENTRY = re.compile(r"^(\*{0,2}[A-Za-z_][\w]*(?:\s*,\s*\*{0,2}[A-Za-z_][\w]*)*)\s*:")
_SECTIONS = ("Parameters", "Other Parameters", "Attributes")


def _modules():
    seen = []
    for pkg_name in PACKAGES:
        pkg = importlib.import_module(pkg_name)
        seen.append(pkg)
        for info in pkgutil.walk_packages(pkg.__path__, pkg_name + "."):
            if info.name.startswith(("hhc.models", "hhc.controllers")) and pkg_name == "hhc":
                continue
            try:
                seen.append(importlib.import_module(info.name))
            except ModuleNotFoundError as exc:
                # a module of an optional extra (hhc.studies.dask_executor needs hhc[dask]) is
                # checked where the extra is installed; `make test-min` runs without it
                if exc.name is None or exc.name.split(".")[0] not in OPTIONAL:
                    raise
    return {m.__name__: m for m in seen}


MODULES = _modules()


def documented_names(doc: str | None) -> set[str]:
    """Names listed in the Parameters / Other Parameters / Attributes sections of ``doc``."""
    if not doc:
        return set()
    lines = inspect.cleandoc(doc).splitlines()
    names: set[str] = set()
    i = 0
    while i < len(lines):
        if (
            lines[i].strip() in _SECTIONS
            and i + 1 < len(lines)
            and set(lines[i + 1].strip()) == {"-"}
        ):
            indent = len(lines[i]) - len(lines[i].lstrip())
            i += 2
            while i < len(lines):
                line = lines[i]
                stripped = line.strip()
                if stripped and (len(line) - len(line.lstrip())) <= indent:
                    if i + 1 < len(lines) and set(lines[i + 1].strip()) == {"-"}:
                        break  # the next section
                    m = _ENTRY.match(stripped)
                    if m:
                        names |= {n.strip() for n in m.group(1).split(",")}
                    elif stripped.startswith("*") and _ENTRY.match(stripped + " :"):
                        names.add(stripped)  # "*args" / "**kwargs" without a type
                i += 1
            continue
        i += 1
    return names


def _params(func) -> list[str]:
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return []
    out = []
    for name, p in sig.parameters.items():
        if name in ("self", "cls"):
            continue
        if p.kind is p.VAR_POSITIONAL:
            out.append("*" + name)
        elif p.kind is p.VAR_KEYWORD:
            out.append("**" + name)
        else:
            out.append(name)
    return out


def _public_items():
    items = []
    for mod_name, mod in sorted(MODULES.items()):
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            if getattr(obj, "__module__", None) != mod_name:
                continue  # re-exported: checked where it is defined
            if inspect.isfunction(obj):
                items.append((f"{mod_name}.{name}", obj, obj.__doc__))
            elif inspect.isclass(obj):
                if dataclasses.is_dataclass(obj):
                    inherited = {
                        f.name
                        for base in obj.__mro__[1:]
                        if dataclasses.is_dataclass(base)
                        for f in dataclasses.fields(base)
                    }  # documented by the base class
                    fields = [
                        f.name
                        for f in dataclasses.fields(obj)
                        if not f.name.startswith("_") and f.name not in inherited
                    ]
                    items.append((f"{mod_name}.{name}", fields, obj.__doc__))
                elif "__init__" in vars(obj):
                    items.append((f"{mod_name}.{name}", obj.__init__, obj.__doc__))
                for meth_name, meth in vars(obj).items():
                    if isinstance(meth, classmethod | staticmethod):
                        meth = meth.__func__
                    if meth_name.startswith("_") or not inspect.isfunction(meth):
                        continue
                    items.append((f"{mod_name}.{name}.{meth_name}", meth, meth.__doc__))
    return items


ITEMS = _public_items()


def test_every_public_item_found():
    """The check covers the API: the layer packages and the main entry points are in it."""
    names = {n for n, _, _ in ITEMS}
    for expected in (
        "hhc.studies.comparison.compare",
        "hhc.core.simulation.simulate",
        "hhc.controllers.registry.build_controller",
        "hhc.models.statespace.build_model",
    ):
        assert expected in names
    assert len(ITEMS) > 150


@pytest.mark.parametrize("name, func, doc", ITEMS, ids=[n for n, _, _ in ITEMS])
def test_parameters_documented(name, func, doc):
    params = func if isinstance(func, list) else _params(func)
    if not params:
        return
    assert doc, f"{name} has no docstring"
    missing = [p for p in params if p not in documented_names(doc)]
    assert not missing, f"{name}: parameters not documented: {missing}"


def test_documented_names_parser():
    doc = """Summary.

    Parameters
    ----------
    a, b : int
        Two.
    c : float
        Three.
    **options
        Passed on.

    Returns
    -------
    x : float
    """
    assert documented_names(doc) == {"a", "b", "c", "**options"}


def test_package_exports_resolve():
    for name in hhc.__all__:
        assert getattr(hhc, name) is not None

"""Resolve the docstrings' cross-references to hhc names the way Python resolves the names.

The docstrings name objects as their readers import them: ``:func:`hhc.compare``` (a
re-export of :func:`hhc.studies.comparison.compare`), ``:class:`RotorProperties``` inside
:mod:`hhc.models.statespace` (imported there from :mod:`hhc.models.properties`),
``:attr:`RunResult.summary```.  Sphinx looks such a name up only among the names documented
under it, so the reference would stay unresolved (a warning with ``-n``).  This
``missing-reference`` handler imports the name in the referring module's (and class's)
namespace, finds where the object is documented (its defining module and qualified name, or
the documented name bound to the same object) and links there.  A name that imports nowhere,
or whose object is documented nowhere, stays unresolved: nitpicky reports it.
"""

from __future__ import annotations

import importlib
import inspect
import re
from typing import Any

from sphinx.util.nodes import make_refnode

__all__ = ["resolve_hhc_reference", "setup"]

_MISSING = object()


def _lookup(name: str) -> Any:
    """The object ``name`` (a dotted path: a module, then attributes), or ``_MISSING``."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj: Any = importlib.import_module(".".join(parts[:i]))
        except Exception:  # noqa: BLE001 - any failure means "not a module"
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return _MISSING
        return obj
    return _MISSING


def _documented(objects: dict, name: str, obj: Any) -> str | None:
    """The documented name of ``obj`` found as ``name``: its home, or a name bound to it."""
    candidates = []
    home, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if isinstance(home, str) and isinstance(qualname, str):
        candidates.append(f"{home}.{qualname}")
    if hasattr(obj, "__file__") and hasattr(obj, "__name__"):
        candidates.append(obj.__name__)  # a module
    candidates.append(name)
    for candidate in candidates:
        if candidate in objects:
            return candidate
    # constants and properties carry no home: a documented name bound to the same object
    last = "." + name.rsplit(".", 1)[-1]
    for documented in objects:
        if documented.endswith(last) and documented.startswith("hhc."):
            if _lookup(documented) is obj:
                return documented
    return None


def _private(name: str) -> bool:
    return any(part.startswith("_") and not part.startswith("__") for part in name.split("."))


def _defining_module(obj: Any, name: str, objects: dict) -> str | None:
    """The documented module that defines ``obj`` (bound as ``name``), else the shortest one
    that holds it: for a constant or an undocumented helper class, the page to land on."""
    last = name.rsplit(".", 1)[-1]
    pattern = re.compile(
        rf"^(?:{re.escape(last)}\s*(?::[^=\n]*)?=|(?:class|def)\s+{re.escape(last)}\b)", re.M
    )
    holders = []
    for module, entry in objects.items():
        if entry.objtype == "module" and module.startswith("hhc"):
            if getattr(_lookup(module), last, _MISSING) is obj:
                holders.append(module)
    for module in holders:
        try:
            source = inspect.getsource(_lookup(module))
        except (OSError, TypeError):
            continue
        if pattern.search(source):
            return module
    # defined in a private module: the documented module that exports or uses it
    return min(holders, key=len, default=None)


def _target(full: str, objects: dict) -> str | None:
    """The documented name a reference ``full`` (a dotted path) should link to, or None."""
    parts = full.split(".")
    found_obj = _MISSING
    for i in range(len(parts), 0, -1):
        prefix, rest = ".".join(parts[:i]), parts[i:]
        obj = _lookup(prefix)
        if obj is _MISSING:
            continue
        if found_obj is _MISSING and not rest:
            found_obj = obj
        found = _documented(objects, prefix, obj)
        if found is None:
            continue  # (a property, a field): its class may be documented
        name = ".".join([found, *rest])
        if name in objects:
            return name
        if objects[found].objtype == "module":
            break  # an undocumented name of a module: the module that defines it, below
        if len(rest) == 1 and objects[found].objtype in ("class", "exception"):
            return found  # an attribute the class's docstring describes
        return None
    if found_obj is not _MISSING:
        return _defining_module(found_obj, full, objects)
    return None


def resolve_hhc_reference(app, env, node, contnode):
    """``missing-reference`` handler: link a Python reference to where its object is documented.

    The name is looked up as Python would see it from the referring module and class (then as
    given); an attribute without an entry of its own links to its class, a constant or an
    undocumented helper to the module that defines it.  A name that only one documented hhc
    object ends with links to that object (as Sphinx's own ``.name`` search would).  Private
    names (``_x``) are left alone: the documentation does not show them."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "").lstrip(".~")
    if not target or _private(target) or target.endswith("."):
        return None
    module, cls = node.get("py:module"), node.get("py:class")
    scopes = ([f"{module}.{cls}"] if module and cls else []) + ([module] if module else []) + [""]
    objects = env.get_domain("py").objects
    name = None
    for scope in scopes:
        full = f"{scope}.{target}" if scope else target
        if full.startswith("hhc") and (name := _target(full, objects)):
            break
    if name is None:
        matches = [o for o in objects if o.startswith("hhc.") and o.endswith("." + target)]
        if len(matches) != 1:
            return None
        name = matches[0]
    entry = objects[name]
    return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id, contnode, name)


def setup(app) -> dict:
    app.connect("missing-reference", resolve_hhc_reference)
    return {"parallel_read_safe": True, "parallel_write_safe": True}

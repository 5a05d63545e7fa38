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


def resolve_hhc_reference(app, env, node, contnode):
    """``missing-reference`` handler: link a Python reference to where its object is documented."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "").lstrip(".~")
    module, cls = node.get("py:module"), node.get("py:class")
    scopes = ([f"{module}.{cls}"] if module and cls else []) + ([module] if module else []) + [""]
    objects = env.get_domain("py").objects
    for scope in scopes:
        full = f"{scope}.{target}" if scope else target
        if not full.startswith("hhc"):
            continue
        parts = full.split(".")
        # the longest prefix that imports, the rest (a dataclass field, say) appended
        for i in range(len(parts), 0, -1):
            obj = _lookup(".".join(parts[:i]))
            if obj is _MISSING:
                continue
            found = _documented(objects, ".".join(parts[:i]), obj)
            if found is None:
                break
            name = ".".join([found, *parts[i:]])
            if name in objects:
                entry = objects[name]
                return make_refnode(
                    app.builder, node["refdoc"], entry.docname, entry.node_id, contnode, name
                )
            break
    return None


def setup(app) -> dict:
    app.connect("missing-reference", resolve_hhc_reference)
    return {"parallel_read_safe": True, "parallel_write_safe": True}

"""Intersphinx inventories that work offline (``make docs`` on a machine without internet, CI).

Sphinx's intersphinx reads each project's ``objects.inv`` to link names such as
``numpy.ndarray`` to that project's pages.  The inventories are published on the projects'
sites only (no wheel or sdist carries one), so the build reads local copies, and never the
network:

* ``docs/_intersphinx/python.inv`` and ``scipy.inv`` are the real inventories, as Sphinx built
  them for the projects' own documentation, copied from Debian's documentation packages
  (``python3.11-doc`` 3.11.2 and ``python-scipy-doc`` 1.10.1, each the ``html/objects.inv``
  of the HTML documentation the package installs).  SciPy's
  is older than the installed scipy; the names hhc links have the same pages in both.
* numpy, matplotlib, python-control, cvxpy and dask.distributed have no such package.  Their
  inventories are written at build time (into ``docs/_build/intersphinx``) from
  :data:`GENERATED`: the names the hhc documentation links, each with the page the project's
  documentation gives it (the ``autosummary :toctree: generated/`` pages of numpy, matplotlib
  and python-control, cvxpy's ``api_reference`` pages, distributed's ``api`` and ``plugins``
  pages).  Every name is imported first, so a misspelt or vanished name fails the build
  instead of making a dead link.  Linking a new numpy (...) name means adding it here; the
  nitpicky build reports one that is missing.

With internet, a full inventory can replace a local one: download ``URL/objects.inv`` to
``docs/_intersphinx/NAME.inv``, which is then read instead of the generated one.
"""

from __future__ import annotations

import importlib
import zlib
from pathlib import Path

__all__ = ["GENERATED", "SITES", "intersphinx_mapping"]

#: project -> its documentation's root URL
SITES = {
    "python": "https://docs.python.org/3/",
    "numpy": "https://numpy.org/doc/stable/",
    "scipy": "https://docs.scipy.org/doc/scipy/",
    "matplotlib": "https://matplotlib.org/stable/",
    "control": "https://python-control.readthedocs.io/en/stable/",
    "cvxpy": "https://www.cvxpy.org/",
    "distributed": "https://distributed.dask.org/en/stable/",
}

_NP = "reference/generated/{name}.html#{name}"
_MPL = "api/_as_gen/{name}.html#{name}"
_CTRL = "generated/{name}.html#{name}"

#: project -> {name: (domain:role, page pattern)} for the projects without a shipped inventory
GENERATED: dict[str, dict[str, tuple[str, str]]] = {
    "numpy": {
        "numpy.ndarray": ("py:class", _NP),
        "numpy.linalg.LinAlgError": ("py:exception", _NP),
        "numpy.random.default_rng": ("py:function", "reference/random/generator.html#{name}"),
        "numpy.random.Generator": ("py:class", "reference/random/generator.html#{name}"),
        "numpy.interp": ("py:function", _NP),
        # numpydoc writes the parameter type "array_like" as this glossary term
        "array_like": ("std:term", "glossary.html#term-array_like"),
    },
    "matplotlib": {
        "matplotlib.figure.Figure": ("py:class", _MPL),
        "matplotlib.figure.Figure.savefig": ("py:method", _MPL),
        "matplotlib.axes.Axes": ("py:class", "api/axes_api.html#{name}"),
        "matplotlib.legend.Legend": ("py:class", "api/legend_api.html#{name}"),
        "matplotlib.lines.Line2D": ("py:class", _MPL),
    },
    "control": {
        "control.StateSpace": ("py:class", _CTRL),
        "control.TransferFunction": ("py:class", _CTRL),
        "control.FrequencyResponseData": ("py:class", _CTRL),
        "control.feedback": ("py:function", _CTRL),
        "control.lqr": ("py:function", _CTRL),
        "control.lqe": ("py:function", _CTRL),
        "control.ss": ("py:function", _CTRL),
        "control.sample_system": ("py:function", _CTRL),
        "control.stability_margins": ("py:function", _CTRL),
        "control.forced_response": ("py:function", _CTRL),
    },
    "cvxpy": {
        "cvxpy.Problem": ("py:class", "api_reference/cvxpy.problems.html#{name}"),
        "cvxpy.Minimize": ("py:class", "api_reference/cvxpy.problems.html#{name}"),
        "cvxpy.Variable": (
            "py:class",
            "api_reference/cvxpy.expressions.html#cvxpy.expressions.variable.Variable",
        ),
        "cvxpy.Parameter": (
            "py:class",
            "api_reference/cvxpy.expressions.html#cvxpy.expressions.constants.parameter.Parameter",
        ),
    },
    # the sweep's dask executor: its worker plugin's base class, the client and local cluster
    "distributed": {
        "distributed.diagnostics.plugin.WorkerPlugin": ("py:class", "plugins.html#{name}"),
        "distributed.Client": ("py:class", "api.html#{name}"),
        "distributed.LocalCluster": ("py:class", "api.html#{name}"),
    },
}


def _resolve(name: str) -> object:
    """The object ``name`` names (module, then attributes), or ImportError/AttributeError."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            obj = getattr(obj, attr)
        return obj
    raise ImportError(f"no module for {name!r}")


def write_inventory(path: Path, project: str, entries: dict[str, tuple[str, str]]) -> None:
    """Write a Sphinx (version 2) inventory of ``entries`` for ``project`` to ``path``.

    Parameters
    ----------
    path : pathlib.Path
        The ``.inv`` file to write.
    project : str
        The project (importable top-level module): its version is recorded.
    entries : dict
        ``{name: (domain:role, page pattern)}``; ``{name}`` in the pattern is the name.
    """
    version = getattr(importlib.import_module(project), "__version__", "")
    lines = []
    for name, (role, pattern) in sorted(entries.items()):
        if role.startswith("py:"):
            _resolve(name)  # a name the installed package lacks is an error, not a dead link
        uri = pattern.format(name=name)
        if uri.endswith("#" + name):
            uri = uri[: -len(name)] + "$"  # the inventory's shorthand for "the name itself"
        lines.append(f"{name} {role} 1 {uri} -")
    header = (
        "# Sphinx inventory version 2\n"
        f"# Project: {project}\n"
        f"# Version: {version}\n"
        "# The remainder of this file is compressed using zlib.\n"
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    body = zlib.compress(("\n".join(lines) + "\n").encode())
    data = header.encode() + body
    if not path.exists() or path.read_bytes() != data:
        path.write_bytes(data)


def intersphinx_mapping(docs: Path) -> dict[str, tuple[str, tuple[str]]]:
    """Sphinx's ``intersphinx_mapping``: every project read from a local inventory.

    Parameters
    ----------
    docs : pathlib.Path
        The documentation source folder (``docs/``).

    Returns
    -------
    dict
        ``{project: (site URL, (local inventory path,))}``.
    """
    shipped = docs / "_intersphinx"
    generated = docs / "_build" / "intersphinx"
    mapping = {}
    for project, site in SITES.items():
        path = shipped / f"{project}.inv"
        if not path.exists():
            path = generated / f"{project}.inv"
            write_inventory(path, project, GENERATED[project])
        mapping[project] = (site, (str(path),))
    return mapping

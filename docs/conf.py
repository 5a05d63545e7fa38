"""Sphinx configuration of the hhc documentation (``make docs``).

Pages: the tutorial, the modelling decisions and conventions, the scenario-format reference
(generated from the option schema, :mod:`hhc.studies.schema`), the API reference (one page
per module, from the numpydoc docstrings; written by :func:`write_api_pages` at build time
from the packages' ``__all__``) and the gallery (sphinx-gallery runs ``examples/*.py``).
"""

from __future__ import annotations

import importlib
import inspect
import os
import pkgutil
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("HHC_DOCS_OUT", str(HERE / "_build" / "example-output"))

import hhc_intersphinx  # noqa: E402

import hhc  # noqa: E402

project = "hhc"
author = "the hhc developers"
copyright = "the hhc developers"  # noqa: A001
release = getattr(hhc, "__version__", "0.1.0")

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "hhc_xref",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_ext", "Thumbs.db", ".DS_Store"]
html_theme = "furo"
html_title = "hhc: higher-harmonic control design"
templates_path: list[str] = []

# -- API reference -------------------------------------------------------------------------
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "none"  # the numpydoc sections state types and units
autodoc_member_order = "bysource"
numpydoc_show_class_members = False  # autodoc lists the members; no autosummary stubs
numpydoc_class_members_toctree = False
#: the parameter and return types link where they name a documented object: hhc's own
#: (every documented ``hhc...`` name, added by ``_documented_names``) and the aliases below,
#: resolved by intersphinx; any other word of a type ("array_like", "shape (2p,)") stays text
numpydoc_xref_param_type = True
numpydoc_xref_ignore = "all"
numpydoc_xref_aliases = {  # (numpydoc adds float, int, str, dict, ..., array_like)
    name: f":obj:`{name}`"
    for name in (
        "pathlib.Path",
        "argparse.ArgumentParser",
        "argparse.Namespace",
        "numpy.ndarray",
        "control.StateSpace",
        "control.TransferFunction",
        "control.FrequencyResponseData",
        "matplotlib.figure.Figure",
        "matplotlib.legend.Legend",
        "matplotlib.axes.Axes",
    )
}
numpydoc_xref_aliases |= {
    "ndarray": "numpy.ndarray",
    "np.ndarray": "numpy.ndarray",
    "Path": "pathlib.Path",
}
#: numpydoc's checks the project's docstring test does not already make: a docstring for
#: every public object, parameters that exist, sections in order, a summary line
numpydoc_validation_checks = {"GL08", "PR02", "GL06", "GL07"}
#: (module constants carry ``#:`` comments, which numpydoc's validator does not read)
numpydoc_validation_exclude = {
    r"\.__init__$",
    r"\.__post_init__$",
    r"\.as_dict$",
    r"^hhc\.options\.REQUIRED$",
}

myst_heading_anchors = 3

# -- links -----------------------------------------------------------------------------------
#: every cross-reference must arrive: nitpicky (with -W an unresolved reference fails the
#: build; hhc_xref resolves the docstrings' names through imports and re-exports), and make
#: docs then checks every internal link and anchor of the built pages (docs/_ext/check_links.py)
nitpicky = True
#: numpy, scipy, python-control, cvxpy, matplotlib and Python, from local inventories: the
#: build never reads the network (docs/_ext/hhc_intersphinx.py says where each comes from)
intersphinx_mapping = hhc_intersphinx.intersphinx_mapping(HERE)
#: private names (``_x``, ``hhc._archive``) are not documented, so a docstring or a base class
#: naming one makes no link; that is by design, not a broken reference
nitpick_ignore_regex = [(r"py:.*", r"(.+\.)?_[A-Za-z]\w*(\..+)?")]
intersphinx_disabled_reftypes = ["std:doc"]

#: packages whose __init__ re-exports names defined in their modules (documented there)
PACKAGES = ("hhc", "hhc.models", "hhc.controllers")


def _modules() -> list[str]:
    names = []
    for pkg_name in PACKAGES:
        pkg = importlib.import_module(pkg_name)
        names.append(pkg_name)
        for info in pkgutil.walk_packages(pkg.__path__, pkg_name + "."):
            if pkg_name == "hhc" and info.name.startswith(("hhc.models", "hhc.controllers")):
                continue
            if any(part.startswith("_") for part in info.name.split(".")):
                continue  # private modules
            names.append(info.name)
    return sorted(set(names))


def _is_package(name: str) -> bool:
    return hasattr(importlib.import_module(name), "__path__")


def _reexports(name: str, modules: list[str]) -> list[str]:
    """``home.attr`` for every name of ``name.__all__`` defined in another documented module."""
    mod = importlib.import_module(name)
    exported = []
    for attr in getattr(mod, "__all__", []):
        obj = getattr(mod, attr, None)
        if not (inspect.isclass(obj) or inspect.isroutine(obj)):
            continue  # a constant's __module__ is its class's, not where it is defined
        home = getattr(obj, "__module__", None)
        if home and home != name and home in modules:
            exported.append(f"{home}.{attr}")
    return exported


def write_api_pages(app) -> None:
    """docs/api/<module>.rst for every public module, and docs/api/index.rst.

    A module page documents the module's ``__all__``; a package page shows its docstring and
    a table of what it re-exports, linked to the defining module's page (documenting the
    same object twice would be a duplicate description)."""
    out = HERE / "api"
    out.mkdir(exist_ok=True)
    modules = _modules()
    for name in modules:
        title = f"``{name}``"
        lines = [title, "=" * len(title), ""]
        exported = _reexports(name, modules)
        if _is_package(name):
            lines += [f".. automodule:: {name}", "   :no-members:", ""]
        else:
            # a module's own names only: a re-exported class documented here too would be a
            # second description whose source links point at the first one's page
            lines += [f".. automodule:: {name}"]
            if exported:
                lines += [
                    f"   :exclude-members: {', '.join(e.rsplit('.', 1)[1] for e in exported)}"
                ]
            lines += [""]
        if exported:
            lines += [
                "Re-exported here (documented in their modules):",
                "",
                *[f"* :py:obj:`{e}`" for e in exported],
                "",
            ]
        text = "\n".join(lines)
        path = out / f"{name}.rst"
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
    index = [
        "API reference",
        "=============",
        "",
        "One page per module, from the numpydoc docstrings.  The layers import downward only: "
        "``hhc.models`` (rotor physics), ``hhc.core`` (plant, simulation), "
        "``hhc.controllers``, ``hhc.analysis``, ``hhc.studies``, ``hhc.plotting``, "
        "``hhc.cli``.",
        "",
        ".. toctree::",
        "   :maxdepth: 1",
        "",
        *[f"   {name}" for name in modules],
        "",
    ]
    text = "\n".join(index)
    path = out / "index.rst"
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def check_scenario_format(app) -> None:
    """The generated format references must be current (``make schema-doc``)."""
    from sphinx.util import logging

    from hhc.models.calibration_config import calibration_format_markdown
    from hhc.models.properties import rotor_format_markdown
    from hhc.studies.schema import reference_markdown

    for name, generate in (
        ("scenario-format.md", reference_markdown),
        ("rotor-format.md", rotor_format_markdown),
        ("calibration-format.md", calibration_format_markdown),
    ):
        path = HERE / name
        if not path.exists() or path.read_text() != generate():
            logging.getLogger(__name__).warning(
                f"docs/{name} is not what its declarations generate: run `make schema-doc`"
            )


#: ``|x|`` (a magnitude, as the project's docstrings write it in plain text), with a
#: subscript such as ``|lambda|_max``
_MAGNITUDE = re.compile(r"(?<![`|\w])\|([^|`\n]{1,80}?)\|(_\w+)?(?![`|\w])")
_LITERAL = re.compile(r"(``.+?``)")


def literal_magnitudes(app, what, name, obj, options, lines) -> None:
    """Show ``|G|``-style magnitudes as literals: reST would read them as substitutions.

    The docstrings write their formulas in plain text (``|G_eta0|``, ``|1 + l|``); this is
    the one markup they share with reST, so it is translated here rather than escaped in
    every docstring.  Inline literals and literal blocks (after ``::``) are left alone."""
    literal, indent = False, 0
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        width = len(line) - len(stripped)
        if literal and stripped and width <= indent:
            literal = False
        if not literal and "|" in line:
            parts = _LITERAL.split(line)
            lines[i] = "".join(
                part if k % 2 else _MAGNITUDE.sub(lambda m: f"``{m.group(0)}``", part)
                for k, part in enumerate(parts)
            )
        if line.rstrip().endswith("::"):
            literal, indent = True, width


def _documented_names() -> list[str]:
    """The qualified name of everything a module page documents (its own ``__all__``)."""
    modules = _modules()
    names = []
    for name in modules:
        if _is_package(name):
            continue
        mod = importlib.import_module(name)
        elsewhere = {e.rsplit(".", 1)[1] for e in _reexports(name, modules)}
        names += [f"{name}.{attr}" for attr in getattr(mod, "__all__", []) if attr not in elsewhere]
    return names


numpydoc_xref_aliases.update({name: f":obj:`{name}`" for name in _documented_names()})


def setup(app) -> None:
    app.connect("builder-inited", write_api_pages)
    app.connect("builder-inited", check_scenario_format)
    app.connect("autodoc-process-docstring", literal_magnitudes, priority=400)


# -- gallery -------------------------------------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"\.py$",  # run every example
    "ignore_pattern": r"__init__\.py",
    "image_scrapers": ("hhc_gallery.figure_scraper",),
    "reset_modules": ("hhc_gallery.track_figures",),
    "reset_argv": "hhc_gallery.example_argv",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "show_memory": False,
    "min_reported_time": 1.0,
    "matplotlib_animations": False,
}

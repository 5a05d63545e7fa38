"""Sphinx-gallery support for hhc's examples.

hhc's plot functions build :class:`matplotlib.figure.Figure` objects without pyplot (headless,
no global state), so sphinx-gallery's matplotlib scraper, which asks pyplot for its open
figures, finds none.  :func:`track_figures` (a ``reset_modules`` hook, run before each example)
records every Figure created while the example runs; :func:`figure_scraper` (an image
scraper, run after each code block) saves the figures created since the last block into the
gallery and returns their reST.  :func:`example_argv` gives each example its output folder in
the build tree, so examples that write files (``python examples/x.py OUTDIR``) never write
into the source tree.
"""

from __future__ import annotations

import os
from pathlib import Path

from matplotlib.figure import Figure

__all__ = ["example_argv", "figure_scraper", "track_figures"]

_CREATED: list[Figure] = []
_SAVED: set[int] = set()
_ORIGINAL_INIT = Figure.__init__


def _recording_init(self, *args, **kwargs):
    _ORIGINAL_INIT(self, *args, **kwargs)
    _CREATED.append(self)


def track_figures(gallery_conf, fname) -> None:
    """Before each example: forget the previous example's figures and record new ones."""
    _CREATED.clear()
    _SAVED.clear()
    Figure.__init__ = _recording_init


def figure_scraper(block, block_vars, gallery_conf, **kwargs) -> str:
    """After each code block: save the figures it created, return the reST showing them."""
    from sphinx_gallery.scrapers import figure_rst

    paths = []
    for fig in _CREATED:
        if id(fig) in _SAVED:
            continue
        _SAVED.add(id(fig))
        path = next(block_vars["image_path_iterator"])
        fig.savefig(path, dpi=90)
        paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])


def example_argv(gallery_conf, script_vars) -> list[str]:
    """``sys.argv[1:]`` of an example: an output folder under the build tree."""
    out = Path(os.environ.get("HHC_DOCS_OUT", "_build/example-output")).resolve()
    name = Path(script_vars["src_file"]).stem
    return [str(out / name)]

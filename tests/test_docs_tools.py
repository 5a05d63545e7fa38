"""The documentation build's own tools (docs/_ext): the internal-link checker that `make docs`
runs on the built site, and the offline intersphinx inventories.

Both are checked on small sites and inventories written here, so each check is shown able to
fail: a link to a missing page and one to a missing anchor must be reported, a good one not.
"""

from __future__ import annotations

import importlib.util
import zlib
from pathlib import Path

import pytest

EXT = Path(__file__).resolve().parents[1] / "docs" / "_ext"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXT / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


check_links = _load("check_links")


def _site(tmp_path: Path) -> Path:
    site = tmp_path / "html"
    (site / "api").mkdir(parents=True)
    (site / "_static").mkdir()
    (site / "_static" / "style.css").write_text("")
    (site / "index.html").write_text(
        '<html><head><link href="_static/style.css" rel="stylesheet"></head><body>'
        '<h1 id="top">hhc</h1>'
        '<a href="#top">self</a>'
        '<a href="api/mod.html#mod.f">good</a>'
        '<a href="api/mod.html#mod.gone">missing anchor</a>'
        '<a href="api/nothing.html">missing page</a>'
        '<a href="https://numpy.org/doc/stable/#x">external</a>'
        '<a href="mailto:a@b">mail</a>'
        "</body></html>"
    )
    (site / "api" / "mod.html").write_text(
        '<html><body><dl><dt id="mod.f">f</dt></dl><a name="legacy"></a>'
        '<a href="../index.html#top">up</a><a href="mod.html#legacy">old-style anchor</a>'
        '<img src="../_images/missing.png"></body></html>'
    )
    return site


def test_link_checker_reports_missing_pages_and_anchors(tmp_path):
    site = _site(tmp_path)
    assert check_links.broken_links(site) == [
        "api/mod.html: ../_images/missing.png: no file _images/missing.png",
        "index.html: api/mod.html#mod.gone: no anchor #mod.gone in api/mod.html",
        "index.html: api/nothing.html: no file api/nothing.html",
    ]
    assert check_links.main([str(site)]) == 1


def test_link_checker_passes_a_clean_site(tmp_path):
    site = tmp_path / "html"
    site.mkdir()
    (site / "index.html").write_text('<p id="a"></p><a href="#a">a</a><a href="index.html">i</a>')
    assert check_links.broken_links(site) == []
    assert check_links.main([str(site)]) == 0
    assert check_links.main([str(tmp_path / "nowhere")]) == 2


def test_generated_inventory_reads_back(tmp_path):
    """The inventory written for a project without a published one is a valid Sphinx (v2)
    inventory whose entries point at the pages given, and a name the installed package does not
    have is refused rather than written as a dead link."""
    inv = _load("hhc_intersphinx")
    path = tmp_path / "numpy.inv"
    entries = {
        "numpy.ndarray": ("py:class", "reference/generated/{name}.html#{name}"),
        "array_like": ("std:term", "glossary.html#term-array_like"),
    }
    inv.write_inventory(path, "numpy", entries)
    header, _, body = path.read_bytes().partition(b"zlib.\n")
    assert header.startswith(b"# Sphinx inventory version 2\n# Project: numpy\n")
    lines = zlib.decompress(body).decode().splitlines()
    assert lines == [
        "array_like std:term 1 glossary.html#term-array_like -",
        "numpy.ndarray py:class 1 reference/generated/numpy.ndarray.html#$ -",
    ]
    inventory = pytest.importorskip("sphinx.util.inventory")
    with path.open("rb") as f:
        data = inventory.InventoryFile.load(f, "https://numpy.org/doc/stable/", lambda a, b: b)
    ref = data["py:class"]["numpy.ndarray"]
    uri = ref.uri if hasattr(ref, "uri") else ref[2]  # an item object from Sphinx 8.2 on
    assert (
        uri == "https://numpy.org/doc/stable/reference/generated/numpy.ndarray.html#numpy.ndarray"
    )
    with pytest.raises(AttributeError):
        inv.write_inventory(
            tmp_path / "x.inv", "numpy", {"numpy.no_such_name": entries["numpy.ndarray"]}
        )


def test_reference_resolver_finds_where_a_name_is_documented():
    """docs/_ext/hhc_xref: a docstring's name is followed the way Python imports it to the
    entry that documents its object (a re-export to its defining module, an attribute without
    an entry to its class, a constant of a private module to the documented module holding
    it), and a name that does not exist stays unresolved."""
    from collections import namedtuple

    pytest.importorskip("sphinx", reason="the docs extra (make docs) installs Sphinx")
    xref = _load("hhc_xref")
    entry = namedtuple("entry", "docname node_id objtype")
    objects = {
        "hhc.studies.comparison.compare": entry("api/c", "x", "function"),
        "hhc.studies.run": entry("api/r", "m", "module"),
        "hhc.studies.run.RunResult": entry("api/r", "y", "class"),
        "hhc.plotting.study": entry("api/s", "m", "module"),
    }
    assert xref._target("hhc.compare", objects) == "hhc.studies.comparison.compare"
    assert xref._target("hhc.studies.run.RunResult.summary", objects) == "hhc.studies.run.RunResult"
    assert xref._target("hhc.plotting.study.RELATIVE_FLOOR", objects) == "hhc.plotting.study"
    assert xref._target("hhc.studies.run.no_such_name", objects) is None
    assert xref._target("hhc.no_such_module", objects) is None
    assert xref._private("hhc._archive.Archived") and not xref._private("hhc.core.plant.Plant")

"""Check every internal link of the built HTML site: the page exists and so does its anchor.

Sphinx's ``-n`` (nitpicky) reports cross-references it cannot resolve, but a reference it
does resolve can still point at an anchor the target page lacks (a re-exported name linked to
a module page that does not document it, a heading anchor that changed, a hand-written
``page.html#id``), and ``linkcheck`` needs the network for the external links it checks too.
This reads the built pages only: every ``href`` and ``src`` without a URL scheme must name a
file of the site, and its ``#fragment`` an ``id`` (or an ``<a name>``) on that page.

Run by ``make docs`` after the build::

    python docs/_ext/check_links.py docs/_build/html

It prints one line per broken link (page, link, what is missing) and exits 1 if there is any.
"""

from __future__ import annotations

import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

__all__ = ["broken_links", "main"]

#: generated pages whose links are the search machinery's, not the documentation's
_SKIPPED_PAGES = ("_static/", "_sources/", "_images/", "_downloads/")


class _Page(HTMLParser):
    """The anchors a page defines and the internal links it makes."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.links: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        values = dict(attrs)
        for key in ("id",) + (("name",) if tag == "a" else ()):
            if values.get(key):
                self.ids.add(str(values[key]))
        for key in ("href", "src") if tag in ("a", "img", "link", "script") else ():
            if values.get(key):
                self.links.append(str(values[key]))


def _parse(path: Path, cache: dict[Path, _Page]) -> _Page:
    if path not in cache:
        page = _Page()
        page.feed(path.read_text(encoding="utf-8", errors="replace"))
        cache[path] = page
    return cache[path]


def broken_links(site: Path) -> list[str]:
    """Every internal link of the HTML pages under ``site`` that has no target.

    Parameters
    ----------
    site : pathlib.Path
        The built site (Sphinx's HTML output folder).

    Returns
    -------
    list of str
        ``"page: link: reason"`` per broken link, sorted; empty when every link resolves.
    """
    site = site.resolve()
    cache: dict[Path, _Page] = {}
    problems = set()
    for page_path in sorted(site.rglob("*.html")):
        rel = page_path.relative_to(site).as_posix()
        if rel.startswith(_SKIPPED_PAGES):
            continue
        for link in _parse(page_path, cache).links:
            parts = urlsplit(link)
            if parts.scheme or parts.netloc or link.startswith(("#!", "javascript:")):
                continue  # external (not this site's to check) or a script action
            target = page_path if not parts.path else (page_path.parent / unquote(parts.path))
            target = target.resolve()
            if target.is_dir():
                target = target / "index.html"
            if not target.is_relative_to(site):
                problems.add(f"{rel}: {link}: points outside the site")
                continue
            if not target.exists():
                problems.add(f"{rel}: {link}: no file {target.relative_to(site).as_posix()}")
                continue
            fragment = unquote(parts.fragment)
            if fragment and target.suffix == ".html":
                if fragment not in _parse(target, cache).ids:
                    where = target.relative_to(site).as_posix()
                    problems.add(f"{rel}: {link}: no anchor #{fragment} in {where}")
    return sorted(problems)


def main(argv: list[str] | None = None) -> int:
    """Print the broken internal links of the site named on the command line.

    Parameters
    ----------
    argv : list of str, optional
        ``[SITE]``: the built HTML folder (default ``docs/_build/html``).

    Returns
    -------
    int
        0 when every internal link resolves, 1 otherwise (2 when the site is missing).
    """
    args = sys.argv[1:] if argv is None else argv
    site = Path(args[0] if args else "docs/_build/html")
    if not (site / "index.html").is_file():
        print(f"check_links: no built site in {site} (run sphinx-build first)", file=sys.stderr)
        return 2
    problems = broken_links(site)
    for line in problems:
        print(f"broken link: {line}", file=sys.stderr)
    pages = sum(1 for _ in site.rglob("*.html"))
    print(f"check_links: {pages} pages, {len(problems)} broken internal links", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())

"""The typed face of the lazy packages: ``hhc``, ``hhc.core``, ``hhc.controllers``,
``hhc.analysis`` and ``hhc.studies`` import their public names on first use (a module
``__getattr__`` over an ``_EXPORTS`` map), which a type checker or an IDE cannot follow: without
help ``hhc.simulate`` would be ``Any`` and ``hhc.simulat`` no error.  Each of them has an
``__init__.pyi`` stub generated from its ``_EXPORTS`` (``make stubs`` runs this file), so static
tools see every public name with its real type; the test below fails when a stub drifts from
its map.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the lazy packages and their folders
PACKAGES = {
    "hhc": ROOT / "hhc",
    "hhc.core": ROOT / "hhc" / "core",
    "hhc.analysis": ROOT / "hhc" / "analysis",
    "hhc.studies": ROOT / "hhc" / "studies",
    "hhc.controllers": ROOT / "controllers",
}
HEADER = "# generated from _EXPORTS by `make stubs` (tests/test_stubs.py): do not edit\n"


def stub_text(init: Path) -> str:
    """The ``__init__.pyi`` of the package whose ``__init__.py`` is ``init``."""
    tree = ast.parse(init.read_text())
    exports: dict[str, str] = {}
    version = False
    for node in tree.body:
        if isinstance(node, ast.Assign):
            names = {t.id for t in node.targets if isinstance(t, ast.Name)}
            if "_EXPORTS" in names:
                exports = ast.literal_eval(node.value)
            version |= "__version__" in names
    assert exports, f"{init} has no literal _EXPORTS map"
    lines = [HEADER]
    lines += [
        f"from {module} import {name} as {name}\n"
        for name, module in sorted(exports.items(), key=lambda kv: (kv[1], kv[0]))
    ]
    lines.append("\n")
    if version:
        lines.append("__version__: str\n")
    lines.append("__all__: list[str]\n\n")
    lines.append("def __dir__() -> list[str]: ...\n")
    return "".join(lines)


def test_stubs_match_the_export_maps():
    stale = [
        str(folder.relative_to(ROOT) / "__init__.pyi")
        for folder in PACKAGES.values()
        if not (folder / "__init__.pyi").is_file()
        or (folder / "__init__.pyi").read_text() != stub_text(folder / "__init__.py")
    ]
    assert not stale, f"stale stubs {stale}: run `make stubs`"


if __name__ == "__main__":
    for folder in PACKAGES.values():
        (folder / "__init__.pyi").write_text(stub_text(folder / "__init__.py"))
    sys.exit(0)

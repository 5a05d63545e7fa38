"""A small TOML writer for the values the toolbox writes (scenario and rotor files).

Python's ``tomllib`` only reads; the files written here are tables of strings, booleans,
integers, finite floats and (nested) lists of them.  Floats are written with ``repr``, which
round-trips exactly, so a written scenario reads back to the same numbers.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping

from hhc.errors import InputError

__all__ = ["dumps", "toml_value"]

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k, ensure_ascii=False)


def toml_value(v) -> str:
    """A value as TOML text (floats with ``repr``, which round-trips exactly).

    Parameters
    ----------
    v : object
        A string, bool, integer, finite float, list or mapping of them (numpy scalars too).

    Returns
    -------
    str

    Raises
    ------
    InputError
        For a non-finite float or a value TOML cannot hold.
    """
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise InputError(f"cannot write the non-finite number {v!r} to TOML")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    if hasattr(v, "item"):  # numpy scalars
        return toml_value(v.item())
    raise InputError(f"cannot write a {type(v).__name__} to TOML: {v!r}")


def dumps(data: Mapping, *, header: str = "") -> str:
    """TOML text of a table (nested mappings become ``[section]`` / ``[section.sub]`` tables).

    Parameters
    ----------
    data : mapping
        The document.
    header : str, optional
        Comment lines written first (each prefixed with ``# ``).

    Returns
    -------
    str
    """
    lines = [f"# {ln}".rstrip() for ln in header.splitlines()]

    def table(d: Mapping, path: tuple[str, ...]) -> None:
        scalars = [(k, v) for k, v in d.items() if not isinstance(v, Mapping)]
        subs = [(k, v) for k, v in d.items() if isinstance(v, Mapping)]
        if path and (scalars or not subs):
            if lines:
                lines.append("")
            lines.append("[" + ".".join(_key(p) for p in path) + "]")
        for k, v in scalars:
            lines.append(f"{_key(k)} = {toml_value(v)}")
        for k, v in subs:
            table(v, (*path, k))

    table(data, ())
    return "\n".join(lines) + "\n"

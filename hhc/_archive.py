"""Saved results: one format for ``.npz`` and ``.json`` files, read back exactly.

A result's content is a tree of dicts, lists, strings, numbers and numpy arrays
(``to_dict``/``from_dict`` of the result classes).  ``.npz`` files keep the arrays as numpy
arrays (bit-exact) and the rest as JSON in the entry ``__meta__``; ``.json`` files write the
arrays as nested lists (floats with ``repr``, exact too; NaN and infinity as ``null``; the
header one key a line, the data compact).  Both start with a header naming the format, its
version, the result's kind and the toolbox version, so that :func:`read_result` can refuse a
file that is not a saved result of the kind asked for.
Reading never unpickles (``allow_pickle=False``).
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from hhc._files import toolbox_version, write_file
from hhc.errors import InputError, MissingFileError

__all__ = ["FORMAT", "VERSION", "Archived", "plain", "read_result", "write_result"]

FORMAT = "hhc-result"
VERSION = 1
SUFFIXES = (".npz", ".json")
_REF = "__array__"


def plain(v):
    """The tree with arrays as nested lists and numpy scalars as Python numbers (JSON-ready;
    non-finite floats become ``None``).

    Parameters
    ----------
    v : object
        A result tree.

    Returns
    -------
    object
    """
    if isinstance(v, dict):
        return {str(k): plain(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return plain(v.tolist())
    if isinstance(v, bool | np.bool_):
        return bool(v)
    if isinstance(v, int | np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        x = float(v)
        return x if math.isfinite(x) else None
    return v


def _split(v, arrays: dict, path: str):
    if isinstance(v, dict):
        return {str(k): _split(x, arrays, f"{path}/{k}") for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_split(x, arrays, f"{path}/{i}") for i, x in enumerate(v)]
    if isinstance(v, np.ndarray):
        key = f"a{len(arrays)}"
        arrays[key] = v
        return {_REF: key}
    return plain(v)


def _join(v, arrays):
    if isinstance(v, dict):
        if set(v) == {_REF}:
            return arrays[v[_REF]]
        return {k: _join(x, arrays) for k, x in v.items()}
    if isinstance(v, list):
        return [_join(x, arrays) for x in v]
    return v


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise InputError(f"{path}: save results to a .npz or .json file (got {suffix or 'none'})")
    return suffix


def write_result(path, kind: str, tree: dict, *, summary: dict | None = None) -> Path:
    """Write a result tree to ``path`` (``.npz`` or ``.json``, by its suffix).

    Parameters
    ----------
    path : str or pathlib.Path
        Destination file.
    kind : str
        The result's class name (checked on reading).
    tree : dict
        The content (``to_dict`` of the result, arrays as numpy arrays).
    summary : dict, optional
        ``.json`` only: plain keys written beside the header (a result's ``summary``, so that
        a reader of the file finds the headline figures at the top level); reading ignores
        them.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InputError
        If ``summary`` is given for a ``.npz`` file or uses a header key.
    """
    p = Path(path)
    head = {"format": FORMAT, "version": VERSION, "kind": kind, "hhc_version": toolbox_version()}
    extra = plain(summary or {})
    clash = sorted(set(extra) & {*head, "data"})
    if clash:
        raise InputError(f"summary keys {clash} clash with the result file's header")
    if extra and _suffix(p) != ".json":
        raise InputError(f"{p}: a summary beside the header is written to .json files only")
    if _suffix(p) == ".json":
        # header and summary one key a line (readable); the data compact (a third of the size)
        top = json.dumps({**head, **extra}, indent=1, allow_nan=False)
        data = json.dumps(plain(tree), separators=(",", ":"), allow_nan=False)
        return write_file(p, f'{top[:-2]},\n "data": {data}\n}}\n')
    arrays: dict[str, np.ndarray] = {}
    meta = json.dumps({**head, "data": _split(tree, arrays, "")}, allow_nan=False)
    buf = io.BytesIO()
    entries: dict[str, Any] = {"__meta__": np.array(meta), **arrays}
    np.savez_compressed(buf, **entries)
    return write_file(p, buf.getvalue())


def read_result(path, kinds: tuple[str, ...] | None = None) -> tuple[str, dict]:
    """Read a file written by :func:`write_result`.

    Parameters
    ----------
    path : str or pathlib.Path
        The file (``.npz`` or ``.json``).
    kinds : tuple of str, optional
        The kinds accepted (default any).

    Returns
    -------
    kind : str
    tree : dict
        The content, arrays as numpy arrays (``.npz``) or nested lists (``.json``).

    Raises
    ------
    InputError
        If the file is missing, unreadable, not a saved result, of a newer format version or
        of another kind.
    """
    p = Path(path)
    suffix = _suffix(p)
    try:
        if suffix == ".json":
            doc = json.loads(p.read_text(encoding="utf-8"))
            arrays = {}
        else:
            with np.load(p, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
            doc = json.loads(str(arrays.pop("__meta__")))
    except FileNotFoundError:
        raise MissingFileError(f"{p}: no such file") from None
    except (OSError, ValueError, KeyError) as exc:
        raise InputError(f"{p}: not a saved hhc result ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise InputError(f"{p}: not a saved hhc result (no '{FORMAT}' header)")
    if not isinstance(doc.get("version"), int) or doc["version"] > VERSION:
        raise InputError(
            f"{p}: saved with result format version {doc.get('version')!r}; this hhc reads "
            f"version <= {VERSION} (upgrade hhc)"
        )
    kind = doc.get("kind")
    if not isinstance(kind, str):
        raise InputError(f"{p}: not a saved hhc result (its header names no kind)")
    if kinds is not None and kind not in kinds:
        raise InputError(f"{p}: holds a {kind}, not a {' or '.join(kinds)}")
    return kind, _join(doc.get("data", {}), arrays)


class Archived:
    """``to_dict``, ``save`` and ``load`` for a result class.

    The class provides ``_tree()`` (its content: dicts, lists, numbers, strings and arrays) and
    the classmethod ``from_dict(content)``; files carry the class's name as their kind, so
    :meth:`load` refuses a file of another kind.
    """

    def _tree(self) -> dict:
        """The result's content (each result class provides it)."""
        raise NotImplementedError

    def to_dict(self) -> dict:
        """Everything :meth:`save` writes, as plain JSON types (:meth:`from_dict` reads it).

        Returns
        -------
        dict
        """
        return plain(self._tree())

    def save(self, path, *, with_summary: bool = False) -> Path:
        """Write the result to ``path``: ``.npz`` (arrays bit-exact) or ``.json``;
        :meth:`load` reads it back and ``hhc plot`` redraws its figures.

        Parameters
        ----------
        path : str or pathlib.Path
            Destination (suffix ``.npz`` or ``.json``).
        with_summary : bool, optional
            ``.json`` only: also write the result's ``summary`` (its headline figures, as
            ``--json`` prints them) at the top level of the file, beside the header (what
            ``hhc demo`` writes to ``demo.json``).

        Returns
        -------
        pathlib.Path
        """
        summary = None
        if with_summary:
            s = getattr(self, "summary", None)
            if s is None:
                raise InputError(f"{type(self).__name__} has no summary to write")
            summary = s() if callable(s) else s
        return write_result(path, type(self).__name__, self._tree(), summary=summary)

    @classmethod
    def load(cls, path):
        """Read a result of this class written by :meth:`save`.

        Parameters
        ----------
        path : str or pathlib.Path
            A ``.npz`` or ``.json`` file.

        Returns
        -------
        The result (an instance of this class).
        """
        return cls.from_dict(read_result(path, (cls.__name__,))[1])

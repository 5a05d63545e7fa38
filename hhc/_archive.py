"""Saved results: one format for ``.npz`` and ``.json`` files, read back exactly.

A result's content is a tree of dicts, lists, strings, numbers and numpy arrays
(``to_dict``/``from_dict`` of the result classes).  ``.npz`` files keep the arrays as numpy
arrays (bit-exact) and the rest as JSON in the entry ``__meta__``; ``.json`` files write the
arrays as nested lists (floats with ``repr``, exact too; NaN and infinity as ``null``; the
header one key a line, the data compact).  Both start with a header naming the format, its
version, the result's kind and the toolbox version, so that :func:`read_result` can refuse a
file that is not a saved result of the kind asked for.
Reading never unpickles (``allow_pickle=False``) and trusts nothing in the file: it is read
like every input (a regular file, never a FIFO or device, its size and the sizes its arrays
declare checked against the memory budget before they are read); a damaged or edited file (a
truncated archive, missing or mistyped entries, ragged or text arrays, shapes that disagree,
``steps_per_rev`` 0 or 1e9) is an :class:`~hhc.errors.InputError` naming the file and the
entry; non-finite numbers in the histories are kept (drawn as gaps) with a warning saying
how many and where.
"""

from __future__ import annotations

import io
import json
import math
import warnings
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from hhc._collector import older_objects_frozen
from hhc._files import read_bytes, toolbox_version, write_file
from hhc._limits import check_memory, memory_budget
from hhc.errors import HHCError, InputError, MissingFileError

__all__ = [
    "FORMAT",
    "VERSION",
    "Archived",
    "check_loaded",
    "plain",
    "read_result",
    "rebuild",
    "write_result",
]

FORMAT = "hhc-result"
VERSION = 1
SUFFIXES = (".npz", ".json")
_REF = "__array__"
#: a JSON document takes up to this many times its size once parsed (Python lists of floats:
#: a pointer and a float object, 32 bytes, for each number written in ~10-20 characters; the
#: nested lists of short numbers more); the file's size times this is checked against the
#: memory budget before it is read
JSON_EXPANSION = 16
#: array element kinds a saved result holds: booleans, integers, floats, complex, text
_KINDS = "biufcU"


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
        # tolist() already gives Python bools, ints, floats and str: only a non-finite float
        # needs converting (a saved comparison holds ~10^6 numbers: walking each was ~0.7 s)
        if v.dtype.kind in "biuU" or (v.dtype.kind == "f" and np.isfinite(v).all()):
            return v.tolist()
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


def _join(v, arrays, p):
    if isinstance(v, dict):
        if set(v) == {_REF}:
            ref = v[_REF]
            if not isinstance(ref, str) or ref not in arrays:
                raise InputError(
                    f"{p}: not a saved hhc result (it refers to an array {ref!r} it does not "
                    "hold: a damaged or edited file)"
                )
            return arrays[ref]
        return {k: _join(x, arrays, p) for k, x in v.items()}
    if isinstance(v, list):
        return [_join(x, arrays, p) for x in v]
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
        with older_objects_frozen():  # the nested lists: no full passes over the rest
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
    budget = memory_budget()
    limit = budget // JSON_EXPANSION if suffix == ".json" else budget
    try:
        raw = read_bytes(p, "saved result (a .npz or .json file)", limit=limit)
    except MissingFileError:
        raise MissingFileError(f"{p}: no such file") from None
    arrays: dict[str, np.ndarray] = {}
    try:
        if suffix == ".json":
            doc = json.loads(raw.decode("utf-8"))
        else:
            arrays = _npz_arrays(raw, p)
            if "__meta__" not in arrays:
                raise InputError(f"{p}: not a saved hhc result (the archive has no __meta__)")
            doc = json.loads(str(arrays.pop("__meta__")))
    except RecursionError:
        raise InputError(f"{p}: not a saved hhc result (nested too deep)") from None
    except (ValueError, EOFError, OSError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        if isinstance(exc, HHCError):
            raise
        raise InputError(f"{p}: not a saved hhc result ({_reason(exc)})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise InputError(f"{p}: not a saved hhc result (no '{FORMAT}' header)")
    if type(doc.get("version")) is not int or doc["version"] > VERSION:
        raise InputError(
            f"{p}: saved with result format version {doc.get('version')!r}; this hhc reads "
            f"version <= {VERSION} (upgrade hhc)"
        )
    kind = doc.get("kind")
    if not isinstance(kind, str):
        raise InputError(f"{p}: not a saved hhc result (its header names no kind)")
    if kinds is not None and kind not in kinds:
        raise InputError(f"{p}: holds a {kind}, not a {' or '.join(kinds)}")
    try:
        tree = _join(doc.get("data", {}), arrays, p)
    except RecursionError:
        raise InputError(f"{p}: not a saved hhc result (nested too deep)") from None
    if not isinstance(tree, dict):
        raise InputError(
            f"{p}: a damaged saved {kind}: its data is a {type(tree).__name__}, not a table"
        )
    return kind, tree


def _reason(exc: BaseException) -> str:
    """An exception in words, for a file that cannot be read."""
    if isinstance(exc, EOFError):
        return "it is empty or truncated"
    if isinstance(exc, zipfile.BadZipFile | zlib.error):
        return f"not a .npz archive, or a truncated one: {exc}"
    if isinstance(exc, UnicodeDecodeError):
        return f"not UTF-8 text: byte {exc.start}"
    if isinstance(exc, json.JSONDecodeError):
        return f"not JSON: {exc}"
    return str(exc) or type(exc).__name__


def _npz_arrays(raw: bytes, p: Path) -> dict[str, np.ndarray]:
    """The arrays of a ``.npz`` archive held in memory, their declared sizes checked first.

    Every entry must be a ``.npy`` array of plain numbers or text (never objects: nothing is
    unpickled); the sizes their headers declare are summed and checked against the memory
    budget before any is decompressed (a few compressed kilobytes can declare gigabytes).
    """
    with zipfile.ZipFile(io.BytesIO(raw)) as zf:
        total = 0
        for info in zf.infolist():
            name = info.filename
            if not name.endswith(".npy"):
                raise InputError(f"{p}: not a saved hhc result (entry {name!r} is not an array)")
            with zf.open(info) as f:
                version = np.lib.format.read_magic(f)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(f)
                elif version == (2, 0):
                    shape, _, dtype = np.lib.format.read_array_header_2_0(f)
                else:
                    raise InputError(
                        f"{p}: not a saved hhc result (array {name!r} in .npy format {version})"
                    )
            if dtype.hasobject or dtype.kind not in _KINDS:
                raise InputError(
                    f"{p}: not a saved hhc result (array {name!r} holds {dtype}, not numbers "
                    "or text; objects are never unpickled)"
                )
            total += math.prod(shape) * dtype.itemsize
        check_memory(total, f"{p}: the arrays of this file", "check that it is the right file")
        with np.load(io.BytesIO(raw), allow_pickle=False) as z:
            return {k: z[k] for k in z.files}


def rebuild(cls, tree: dict, path) -> Any:
    """A result of class ``cls`` from a file's content, checked (:func:`check_loaded`).

    Parameters
    ----------
    cls : type
        The result class (its ``from_dict`` builds it).
    tree : dict
        The content :func:`read_result` returned.
    path : str or pathlib.Path
        The file, for messages.

    Returns
    -------
    object
        The result.

    Raises
    ------
    InputError
        If an entry is missing, of the wrong type or shape, or inconsistent with the others
        (the message names the file and the entry).
    """
    kind = cls.__name__
    try:
        result = cls.from_dict(tree)
        check_loaded(result, path)
    except HHCError as exc:
        if str(path) in str(exc):
            raise
        raise type(exc)(f"{path}: {exc}") from exc
    except KeyError as exc:
        raise InputError(
            f"{path}: a damaged saved {kind}: the entry {exc} is missing (an edited or "
            "truncated file)"
        ) from None
    except (TypeError, ValueError, AttributeError, IndexError, OverflowError) as exc:
        raise InputError(
            f"{path}: a damaged saved {kind}: an entry of the wrong type or shape "
            f"({type(exc).__name__}: {exc})"
        ) from None
    return result


def _shape(a, expected: tuple, name: str, path) -> None:
    shape = np.shape(a)
    if len(shape) != len(expected) or any(
        e is not None and s != e for s, e in zip(shape, expected, strict=True)
    ):
        want = str(tuple("any" if e is None else e for e in expected)).replace("'", "")
        raise InputError(
            f"{path}: a damaged saved result: {name} has shape {shape}, expected {want}"
        )


def check_loaded(result, path) -> None:
    """Check a loaded result's parts against each other before anything is drawn from them.

    A simulation (also each run's of a run or comparison): ``steps_per_rev`` >= 1, the
    histories' shapes (R revolutions, R x K samples, p outputs, m inputs), the actuator
    groups' input positions, the blade count against the memory budget (the blade deflections
    are N_blades x R x K per group).  Non-finite numbers are kept with a warning.

    Parameters
    ----------
    result : object
        A result built by ``from_dict``.
    path : str or pathlib.Path
        The file, for messages.

    Raises
    ------
    InputError
        If the parts disagree.
    """
    for run in getattr(result, "runs", ()):
        check_loaded(run, path)
    sim = getattr(result, "simulation", None)
    if sim is not None:
        check_loaded(sim, path)
        summary = getattr(result, "summary", None)
        if not isinstance(summary, dict):
            raise InputError(f"{path}: a damaged saved run: its summary is not a table")
        return
    if not hasattr(result, "harmonics"):
        return
    s = result
    K = s.steps_per_rev
    if K < 1:
        raise InputError(f"{path}: a damaged saved result: steps_per_rev = {K}, expected >= 1")
    plant = s.plant
    p, m, nb = len(plant.output_names), len(plant.input_names), plant.n_blades
    if nb < 1:
        raise InputError(f"{path}: a damaged saved result: n_blades = {nb}, expected >= 1")
    R = np.shape(s.harmonics)[0] if np.ndim(s.harmonics) else 0
    _shape(s.harmonics, (R, 2 * p), "harmonics", path)
    _shape(s.baseline_harmonics, (R, 2 * p), "baseline_harmonics", path)
    _shape(s.u_history, (R, 2 * m), "u_history", path)
    _shape(s.vibration, (R,), "vibration", path)
    _shape(s.baseline, (R,), "baseline", path)
    if s.vibration_weights is not None:
        _shape(s.vibration_weights, (2 * p, 2 * p), "vibration_weights", path)
    if s.harmonic_names and len(s.harmonic_names) != 2 * p:
        raise InputError(
            f"{path}: a damaged saved result: {len(s.harmonic_names)} harmonic names for "
            f"{2 * p} harmonics"
        )
    check_memory(
        8.0 * nb * R * K * max(len(plant.groups), 1) * 4,
        f"{path}: the blade deflections of {nb} blades x {R} revolutions x {K} steps",
        "check that it is the right file",
    )
    samples = s._samples
    if not isinstance(samples, dict):
        raise InputError(f"{path}: a damaged saved result: its samples are not a table")
    widths = {"outputs": p, "commands": m, "positions": m}
    for key, width in widths.items():
        if key not in samples:
            raise InputError(f"{path}: a damaged saved result: the samples have no {key!r}")
        _shape(samples[key], (R * K, width), f"samples/{key} ({R} revolutions x {K} steps)", path)
    for g in plant.groups:
        if len(g.index) != 3 or not all(0 <= i < m for i in g.index):
            raise InputError(
                f"{path}: a damaged saved result: actuator group {g.name!r} has input positions "
                f"{list(g.index)}, expected three of 0-{m - 1}"
            )
    for attr in ("peak_deflection", "sampled_peak_deflection"):
        peaks = s.__dict__.get(attr)
        if peaks is None:
            continue
        for name, v in peaks.items():
            _shape(v, (R,), f"peaks of {name!r}", path)
    bad = {
        name: int(np.size(a) - np.count_nonzero(np.isfinite(a)))
        for name, a in (
            ("harmonics", s.harmonics),
            ("baseline_harmonics", s.baseline_harmonics),
            ("u_history", s.u_history),
            ("vibration", s.vibration),
            ("baseline", s.baseline),
            *((f"samples/{k}", samples[k]) for k in widths),
        )
    }
    bad = {k: v for k, v in bad.items() if v}
    if bad:
        where = ", ".join(f"{n} in {k}" for k, n in bad.items())
        warnings.warn(
            f"{path}: {sum(bad.values())} values are not finite (NaN or infinity: {where}); "
            "a run that finishes has none, so the file was edited or damaged; the figures "
            "draw them as gaps",
            stacklevel=2,
        )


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
        return rebuild(cls, read_result(path, (cls.__name__,))[1], path)

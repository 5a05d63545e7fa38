"""Files in and out: input files read safely (regular, readable, not too large, UTF-8 with a
byte-order mark tolerated, then TOML), output files written atomically.

Every writer of the toolbox (results, templates, archives, calibrated rotors, saved scenarios)
goes through :func:`write_file` / :func:`write_text` / :func:`atomic_path`: the data goes to a
temporary file in the destination's folder that is renamed over the destination in one step.

Every rotor file, scenario file and calibration config goes through :func:`read_toml`, so that a
FIFO, a device (``/dev/zero``), a directory, a binary or Latin-1 file, or a file saved by an
editor with a UTF-8 byte-order mark gives the same one-line error (or, for the mark, just
works) wherever it is read.  The error class is the caller's (:class:`~hhc.errors.RotorInputError`
for rotor files and configs, :class:`~hhc.errors.ScenarioError` for scenarios); the message names
the file and what kind of file it is, and says what to do.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
import tomllib
from collections.abc import Iterator
from pathlib import Path

from hhc.errors import InputError, missing_file_class

__all__ = [
    "MAX_INPUT_BYTES",
    "atomic_path",
    "parse_toml",
    "read_text",
    "read_toml",
    "toolbox_version",
    "write_file",
    "write_text",
]

#: the largest input file read [bytes]: rotor and scenario files are a few kB; a larger file is
#: not one of them (and reading it whole would be the first step of a denial of service)
MAX_INPUT_BYTES = 16 * 2**20


def toolbox_version() -> str:
    """The installed hhc's version, written into saved results and manifests.

    Returns
    -------
    str
        The version, or ``"unknown"`` when hhc runs from a source tree that is not installed.
    """
    from importlib import metadata

    try:
        return metadata.version("hhc")
    except metadata.PackageNotFoundError:
        return "unknown"


def read_text(path, what: str, *, error: type[InputError] = InputError) -> str:
    """The text of a regular, readable UTF-8 file (a leading byte-order mark is dropped).

    The file is checked before it is read: ``stat`` of the path (not following it into a FIFO or
    device), its size against :data:`MAX_INPUT_BYTES`; then it is opened without blocking, so
    that a FIFO cannot hang the reader.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    what : str
        What the file is, for messages (``"rotor file"``, ``"scenario file"``).
    error : type, optional
        Exception class raised (an :class:`~hhc.errors.InputError` subclass).

    Returns
    -------
    str

    Raises
    ------
    InputError
        (of class ``error``) if the path does not exist, is not a regular file, cannot be read,
        is larger than :data:`MAX_INPUT_BYTES` or is not UTF-8 text.
    """
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise missing_file_class(error)(f"{p}: no such {what}") from None
    except OSError as exc:
        raise error(f"{p}: cannot read the {what}: {exc.strerror or exc}") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{p}: is a directory, not a {what}; give the path of the file")
    if not stat.S_ISREG(st.st_mode):
        kind = "a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device or special file"
        raise error(f"{p}: is {kind}, not a regular file; give the path of a {what}")
    if st.st_size > MAX_INPUT_BYTES:
        raise error(
            f"{p}: {st.st_size / 2**20:.1f} MiB is too large for a {what} "
            f"(at most {MAX_INPUT_BYTES // 2**20} MiB); is it the right file?"
        )
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise error(f"{p}: cannot read the {what}: {exc.strerror or exc}") from None
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):  # replaced since the stat above
            raise error(f"{p}: is not a regular file; give the path of a {what}")
        data = f.read(MAX_INPUT_BYTES + 1)
    if len(data) > MAX_INPUT_BYTES:
        raise error(f"{p}: too large for a {what} (at most {MAX_INPUT_BYTES // 2**20} MiB)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(
            f"{p}: is not UTF-8 text (byte {exc.start}: {data[exc.start : exc.start + 1]!r}); "
            f"a {what} is TOML, saved as UTF-8"
        ) from None


def read_toml(path, what: str, *, error: type[InputError] = InputError) -> dict:
    """Parse a TOML file read with :func:`read_text`.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    what : str
        What the file is, for messages.
    error : type, optional
        Exception class raised.

    Returns
    -------
    dict
        The parsed tables.

    Raises
    ------
    InputError
        (of class ``error``) for every reason of :func:`read_text`, or invalid TOML (the
        message gives the line and column).
    """
    text = read_text(path, what, error=error)
    return parse_toml(text, str(path), error=error)


def parse_toml(text: str, source: str, *, error: type[InputError] = InputError) -> dict:
    """Parse TOML text, turning a syntax error into ``error`` naming ``source``.

    Parameters
    ----------
    text : str
        The TOML document (a leading byte-order mark is dropped).
    source : str
        File name or label for the message.
    error : type, optional
        Exception class raised.

    Returns
    -------
    dict
    """
    try:
        return tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{source}: not valid TOML: {exc}") from None
    except RecursionError:
        raise error(f"{source}: not valid TOML here: arrays or tables nested too deep") from None


@contextlib.contextmanager
def atomic_path(path) -> Iterator[Path]:
    """A temporary file next to ``path`` that replaces ``path`` when the block succeeds.

    The block writes the temporary file (by name: matplotlib, csv, json all take a path); on
    success it is renamed over ``path`` in one step (``os.replace``), so a reader never sees a
    half-written file and a failure leaves the old file as it was.  On an exception the
    temporary file is removed and the exception propagates.

    Parameters
    ----------
    path : str or pathlib.Path
        The destination (its folder must exist).

    Yields
    ------
    pathlib.Path
        The temporary file (same folder, same suffix: writers that go by the extension work).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, path)
    finally:
        tmp_path.unlink(missing_ok=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`atomic_path`).

    Parameters
    ----------
    path : str or pathlib.Path
        The destination (its folder must exist).
    text : str
        The content.

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def write_file(path: str | Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` atomically (its folder is created); returns the path.

    Parameters
    ----------
    path : str or pathlib.Path
        Destination file.
    data : bytes or str
        Content; text is written as UTF-8.

    Returns
    -------
    pathlib.Path
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(p) as tmp:
        if isinstance(data, str):
            tmp.write_text(data, encoding="utf-8")
        else:
            tmp.write_bytes(data)
    return p

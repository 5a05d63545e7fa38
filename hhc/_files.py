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
    "check_destination",
    "read_bytes",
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


def read_bytes(
    path, what: str, *, error: type[InputError] = InputError, limit: int | None = None
) -> bytes:
    """The content of a regular, readable file of at most ``limit`` bytes.

    The file is checked before it is read: ``stat`` of the path (a symbolic link is followed
    to what it names, so a link to ``/dev/zero`` is a device), its size against ``limit``;
    then it is opened without blocking, so that a FIFO cannot hang the reader, and read no
    further than ``limit`` + 1 bytes.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    what : str
        What the file is, for messages (``"rotor file"``, ``"saved result"``).
    error : type, optional
        Exception class raised (an :class:`~hhc.errors.InputError` subclass).
    limit : int, optional
        The largest size read [bytes] (default :data:`MAX_INPUT_BYTES`).

    Returns
    -------
    bytes

    Raises
    ------
    InputError
        (of class ``error``) if the path does not exist, is not a regular file, cannot be read
        or is larger than ``limit``.
    """
    p = Path(path)
    limit = MAX_INPUT_BYTES if limit is None else limit
    try:
        st = p.stat()
    except FileNotFoundError:
        raise missing_file_class(error)(f"{p}: no such {what}") from None
    except OSError as exc:
        raise error(f"{p}: cannot read the {what}: {exc.strerror or exc}") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{p}: is a directory, not a {what}; give the path of the file")
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{p}: is {_kind(st.st_mode)}, not a regular file; give the path of a {what}")
    if st.st_size > limit:
        raise error(
            f"{p}: {st.st_size / 2**20:.1f} MiB is too large for a {what} "
            f"(at most {_size(limit)}); is it the right file?"
        )
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise error(f"{p}: cannot read the {what}: {exc.strerror or exc}") from None
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):  # replaced since the stat above
            raise error(f"{p}: is not a regular file; give the path of a {what}")
        try:
            data = f.read(limit + 1)
        except OSError as exc:
            raise error(f"{p}: cannot read the {what}: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise error(f"{p}: too large for a {what} (at most {_size(limit)})")
    return data


def _size(n: int) -> str:
    """A size limit in words (MiB, or bytes below one)."""
    return f"{n / 2**20:.0f} MiB" if n >= 2**20 else f"{n} bytes"


def _kind(mode: int) -> str:
    """What a file that is not regular is, in words."""
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISDIR(mode):
        return "a directory"
    return "a device or special file"


def read_text(path, what: str, *, error: type[InputError] = InputError) -> str:
    """The text of a regular, readable UTF-8 file (a leading byte-order mark is dropped).

    The file is read by :func:`read_bytes` (regular, at most :data:`MAX_INPUT_BYTES`, a FIFO
    never waited on).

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
    data = read_bytes(p, what, error=error)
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


def check_destination(path, what: str = "output", *, error: type[InputError] = InputError) -> Path:
    """The file that writing ``path`` replaces, refused unless it is a regular file or absent.

    An output is written to a temporary file renamed over the destination
    (:func:`atomic_path`): over a device node (a copy of ``/dev/null``), a FIFO or a socket
    that rename would replace the node itself with a regular file (as root, ``/dev/null``), so
    those are refused.  A symbolic link is followed: the file it names is the one replaced,
    the link is kept.

    Parameters
    ----------
    path : str or pathlib.Path
        The destination.
    what : str, optional
        The option or role that named it, for messages (``--save``).
    error : type, optional
        Exception class raised.

    Returns
    -------
    pathlib.Path
        The path written (``path``, or the regular file a symbolic link names).

    Raises
    ------
    InputError
        (of class ``error``) if ``path`` names a directory, device, FIFO or socket.
    """
    p = Path(path)
    try:
        st = p.stat()
    except (FileNotFoundError, NotADirectoryError):  # a new file, or a folder the caller checks
        st = None
    except OSError as exc:
        raise error(f"{what} {p}: cannot write there: {exc.strerror or exc}") from None
    if st is not None and not stat.S_ISREG(st.st_mode):
        if stat.S_ISDIR(st.st_mode):
            raise error(f"{what} {p}: is a folder; give a file name")
        raise error(
            f"{what} {p}: is {_kind(st.st_mode)}, not a regular file; hhc writes regular files "
            "only (it would replace the node): give a file name"
        )
    return Path(os.path.realpath(p)) if p.is_symlink() else p


@contextlib.contextmanager
def atomic_path(path) -> Iterator[Path]:
    """A temporary file next to ``path`` that replaces ``path`` when the block succeeds.

    The block writes the temporary file (by name: matplotlib, csv, json all take a path); on
    success it is renamed over ``path`` in one step (``os.replace``), so a reader never sees a
    half-written file and a failure leaves the old file as it was.  On an exception the
    temporary file is removed and the exception propagates.  The destination is checked by
    :func:`check_destination` first: a device, FIFO or socket is refused, never replaced; a
    symbolic link is kept and the file it names is replaced.

    Parameters
    ----------
    path : str or pathlib.Path
        The destination (its folder must exist).

    Yields
    ------
    pathlib.Path
        The temporary file (same folder, same suffix: writers that go by the extension work).
    """
    path = check_destination(path)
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

"""What a command writes: destinations checked before the work, files written atomically, and a
``manifest.json`` in every folder written to.

A command declares its outputs first (:meth:`Outputs.folder`, :meth:`Outputs.file`), so that an
unwritable destination (``--plot /dev/null/x.png``, a folder where a file is, a file where a
folder is) is a one-line error before any model is built.  Each file is then written to a
temporary file in the same folder and renamed over the destination in one step
(:func:`hhc._files.atomic_path`): a reader never sees half a plot, a failure leaves the old file.
Replacing an existing file is noted on stderr.  :meth:`Outputs.finish` writes ``manifest.json``
(command line, version, inputs with their SHA-256, the files written, the time) into each folder
it wrote to; files that an earlier run's manifest lists and this run did not rewrite are named
on stderr and in the manifest (``earlier_files``), so a folder never silently mixes two runs.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

from hhc._files import atomic_path, check_destination, toolbox_version
from hhc.cli._common import PROG, note
from hhc.errors import InputError

__all__ = ["MANIFEST", "Outputs", "figure_path", "save_figure"]

#: the manifest's file name (one per output folder)
MANIFEST = "manifest.json"


def _blocker(path: Path) -> Path | None:
    """The first existing ancestor of ``path`` (itself included) that is not a directory."""
    for p in [path, *path.parents]:
        if p.exists():
            return None if p.is_dir() else p
    return None


class Outputs:
    """The files one command writes (see the module docstring).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (its ``_argv``, set by :func:`hhc.cli.main`, is recorded).
    inputs : dict, optional
        Input name -> file path or built-in name, recorded with a SHA-256 of each file.
    manifest : str, optional
        The manifest's file name (default ``manifest.json``; ``hhc plot`` writes its own
        beside a run's, so that redrawing never replaces the manifest of the run).
    """

    def __init__(self, args, inputs: dict | None = None, *, manifest: str = MANIFEST) -> None:
        # ``args`` may be None for a bare destination check (:func:`figure_path`)
        self.argv = list(getattr(args, "_argv", None) or [])
        self.inputs = {k: v for k, v in (inputs or {}).items() if v is not None}
        self.written: dict[Path, list[str]] = {}
        self.manifest = manifest

    # -- declaring destinations (before the work) -------------------------------------------
    def folder(self, path, option: str) -> Path:
        """Create (if needed) and check an output folder.

        Parameters
        ----------
        path : str or pathlib.Path
            The folder.
        option : str
            The option that named it, for messages (``--plot``).

        Returns
        -------
        pathlib.Path

        Raises
        ------
        InputError
            If the folder cannot be created or written to.
        """
        p = Path(path)
        blocker = _blocker(p)
        if blocker is not None:
            what = "is a file" if blocker == p else f"{blocker} is not a folder"
            raise InputError(f"{option} {path}: cannot write there: {what}; give a folder")
        try:
            p.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryFile(dir=p):
                pass
        except OSError as exc:
            raise InputError(
                f"{option} {path}: cannot write to this folder: {exc.strerror or exc}"
            ) from None
        return p

    def file(self, path, option: str) -> Path:
        """Check an output file's destination (its folder is created).

        Parameters
        ----------
        path : str or pathlib.Path
            The file.
        option : str
            The option that named it, for messages.

        Returns
        -------
        pathlib.Path

        Raises
        ------
        InputError
            If the path is a folder, a device, FIFO or socket (never replaced: see
            :func:`hhc._files.check_destination`), or its folder cannot be created or written
            to.
        """
        p = Path(path)
        check_destination(p, option)
        blocker = _blocker(p.parent)
        if blocker is not None:
            raise InputError(
                f"{option} {path}: cannot write there: {blocker} is not a folder; give a path "
                "in a folder"
            )
        self.folder(p.parent, option)
        return p

    # -- writing ----------------------------------------------------------------------------
    def _record(self, path: Path, existed: bool) -> None:
        self.written.setdefault(path.parent, []).append(path.name)
        note(f"wrote {path}" + (" (replaced the existing file)" if existed else ""))

    def write_text(self, path, text: str) -> Path:
        """Write a text file atomically and note it.

        Parameters
        ----------
        path : str or pathlib.Path
            Destination (declared with :meth:`file` or in a declared folder).
        text : str
            The content.

        Returns
        -------
        pathlib.Path
        """
        p = Path(path)
        existed = p.exists()
        with atomic_path(p) as tmp:
            tmp.write_text(text, encoding="utf-8")
        self._record(p, existed)
        return p

    def write_with(self, path, writer) -> Path:
        """Write a file through ``writer(tmp_path)`` atomically and note it.

        Parameters
        ----------
        path : str or pathlib.Path
            Destination.
        writer : callable
            Called with the temporary path (same folder and suffix) to write to.

        Returns
        -------
        pathlib.Path
        """
        p = Path(path)
        existed = p.exists()
        with atomic_path(p) as tmp:
            writer(tmp)
        self._record(p, existed)
        return p

    def figure(self, handle, path, *, dpi: int = 120) -> Path:
        """Save a plot handle's figure atomically and note it.

        Parameters
        ----------
        handle : object
            A plot handle with a ``figure`` (:mod:`hhc.plotting`).
        path : str or pathlib.Path
            Destination.
        dpi : int, optional
            Resolution in dots per inch.

        Returns
        -------
        pathlib.Path
        """
        return self.write_with(path, lambda tmp: handle.figure.savefig(tmp, dpi=dpi))

    def move_in(self, produced: Path, path) -> Path:
        """Move a file written elsewhere (a scratch folder) onto ``path`` in one step.

        Parameters
        ----------
        produced : pathlib.Path
            The finished file.
        path : str or pathlib.Path
            Destination.

        Returns
        -------
        pathlib.Path
        """
        return self.write_with(path, lambda tmp: shutil.move(produced, tmp))

    def add(self, paths) -> None:
        """Record files that library code wrote itself (atomically), for the manifest.

        Parameters
        ----------
        paths : iterable of str or pathlib.Path
            The files.
        """
        for path in paths:
            p = Path(path)
            self.written.setdefault(p.parent, []).append(p.name)

    # -- the manifest -----------------------------------------------------------------------
    def _inputs(self) -> dict:
        out = {}
        for name, value in self.inputs.items():
            p = Path(str(value))
            entry: dict[str, str | bool] = {"path": str(value)}
            if p.is_file():
                entry["sha256"] = _sha256(p.read_bytes())
            else:
                entry["builtin"] = True
            out[name] = entry
        return out

    def finish(self) -> None:
        """Write ``manifest.json`` into every folder written to (module docstring)."""
        import datetime  # here: only a command that writes files needs it

        when = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
        for folder, names in self.written.items():
            earlier = []
            old_path = folder / self.manifest
            # this run's inputs and the manifests are not leftovers of an earlier run
            mine = {MANIFEST, self.manifest}
            for value in self.inputs.values():
                p = Path(str(value))
                if p.is_file() and p.resolve().parent == folder.resolve():
                    mine.add(p.name)
            try:
                old = json.loads(old_path.read_text(encoding="utf-8"))
                listed = old.get("files", []) + old.get("earlier_files", [])
                earlier = sorted(
                    {n for n in listed if isinstance(n, str) and n not in names and n not in mine}
                    & {p.name for p in folder.iterdir()}
                )
            except (OSError, ValueError, AttributeError, TypeError):
                earlier = []
            if earlier:
                note(
                    f"note: {folder} also holds {', '.join(earlier)} from an earlier run "
                    f"(not rewritten now; {self.manifest} lists which files this run wrote)"
                )
            manifest = {
                "command": " ".join([PROG, *self.argv]),
                "version": toolbox_version(),
                "time": when,
                "inputs": self._inputs(),
                "files": sorted(set(names)),
                "earlier_files": earlier,
            }
            with atomic_path(old_path) as tmp:
                tmp.write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")


def _sha256(data: bytes) -> str:
    """Hex SHA-256 of ``data`` (hashlib imported here: most commands write nothing)."""
    import hashlib

    return hashlib.sha256(data).hexdigest()


def figure_path(name: str):
    """Validate a figure path (an extension matplotlib can write, a folder that can be written
    to, created if needed).

    Parameters
    ----------
    name : str
        Figure file path, e.g. ``out/bode.png``.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InputError
        If matplotlib cannot write the file's extension, or the folder cannot be written.
    """
    from matplotlib.figure import Figure

    path = Path(name)
    formats = Figure().canvas.get_supported_filetypes()
    ext = path.suffix.lstrip(".").lower()
    if ext not in formats:
        raise InputError(
            f"cannot write {name!r}: give a figure file ending in one of "
            f"{', '.join('.' + f for f in sorted(formats))}"
        )
    return Outputs(None).file(path, "figure")


def save_figure(handle, path, *, dpi: int = 120) -> None:
    """Save a plot handle's figure atomically and note the file on stderr (a replaced file
    too); commands that write a manifest use :class:`Outputs` instead.

    Parameters
    ----------
    handle : object
        A plot handle with a ``figure`` (:mod:`hhc.plotting`).
    path : str or pathlib.Path
        Output file (see :func:`figure_path`).
    dpi : int, optional
        Resolution in dots per inch.
    """
    existed = Path(path).exists()
    with atomic_path(path) as tmp:
        handle.figure.savefig(tmp, dpi=dpi)
    note(f"wrote {path}" + (" (replaced the existing file)" if existed else ""))

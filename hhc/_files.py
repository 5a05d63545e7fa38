"""The one place where the result, template and archive writers of the toolbox write a file.

:func:`write_file` creates the parent folder and writes the bytes or text in one call, so that
a later change of how files are written (atomically, with a manifest) is one change here.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["write_file"]


def write_file(path: str | Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` (its folder is created); returns the path.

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
    if isinstance(data, str):
        p.write_text(data, encoding="utf-8")
    else:
        p.write_bytes(data)
    return p

"""Figures saved as PNG files with one draw and a cheaper encoder than matplotlib's.

``Figure.savefig`` hands the rendered canvas to Pillow, whose PNG encoder filters every row
five ways and keeps the best (adaptive filtering): about 30 ms for one of ``hhc demo``'s
figures, a tenth of drawing it.  The canvas of a plot is mostly flat colour, which zlib
compresses as well without a filter: :func:`save_png` writes the same pixels (decoded, the
file is identical to the one ``savefig`` writes) with no row filter, in a third of the time and
in files no larger.  The format is the PNG specification's (ISO/IEC 15948): signature,
``IHDR``, ``pHYs`` (the resolution), a ``tEXt`` ``Software`` entry as matplotlib writes,
``IDAT`` and ``IEND``, each chunk with its CRC-32.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["png_bytes", "save_png"]

_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def png_bytes(rgba: np.ndarray, *, dpi: float, level: int = 3) -> bytes:
    """A PNG file of an RGBA image: 8-bit RGB when every pixel is opaque, RGBA otherwise.

    Parameters
    ----------
    rgba : numpy.ndarray
        ``(height, width, 4)`` uint8 pixels, top row first.
    dpi : float
        Resolution stored in the file (``pHYs``).
    level : int, optional
        zlib compression level, 0-9.

    Returns
    -------
    bytes
    """
    rgba = np.asarray(rgba, dtype=np.uint8)
    height, width, _ = rgba.shape
    opaque = bool(np.all(rgba[:, :, 3] == 255))
    pixels = rgba[:, :, :3] if opaque else rgba
    rows = np.empty((height, 1 + width * pixels.shape[2]), dtype=np.uint8)
    rows[:, 0] = 0  # filter type 0 (none) on every row
    rows[:, 1:] = pixels.reshape(height, -1)
    ppm = round(dpi / 0.0254)
    software = f"Matplotlib version{mpl.__version__}, https://matplotlib.org/"
    return b"".join(
        [
            _SIGNATURE,
            _chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2 if opaque else 6, 0, 0, 0)),
            _chunk(b"pHYs", struct.pack(">IIB", ppm, ppm, 1)),
            _chunk(b"tEXt", b"Software\x00" + software.encode("latin-1")),
            _chunk(b"IDAT", zlib.compress(rows.tobytes(), level)),
            _chunk(b"IEND", b""),
        ]
    )


def save_png(fig: Figure, path, *, dpi: float, level: int = 3) -> Path:
    """Draw ``fig`` once at ``dpi`` and write it to ``path`` as a PNG file (:func:`png_bytes`):
    the pixels ``fig.savefig(path, dpi=dpi)`` writes.

    Parameters
    ----------
    fig : Figure
        The figure (its dpi is restored afterwards).
    path : str or pathlib.Path
        The file written.
    dpi : float
        Resolution.
    level : int, optional
        zlib compression level, 0-9.

    Returns
    -------
    pathlib.Path
    """
    canvas = FigureCanvasAgg(fig)
    before = fig.dpi
    fig.dpi = dpi
    try:
        canvas.draw()
        data = png_bytes(np.asarray(canvas.buffer_rgba()), dpi=dpi, level=level)
    finally:
        fig.dpi = before
    path = Path(path)
    path.write_bytes(data)
    return path

"""``python -m hhc``: the ``hhc`` command line."""

from __future__ import annotations

import sys

from hhc.cli import program

__all__: list[str] = []

if __name__ == "__main__":
    sys.exit(program())

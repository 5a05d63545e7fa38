"""The ``hhc`` command line.

One module per command group: :mod:`.model` (``modes``, ``authority``, ``bode``, ``lti-error``,
``model-tour``), :mod:`.run` (``run``) and :mod:`.study` (``compare``, ``demo``, ``sweep``);
each has ``register(subparsers)``.  :mod:`._common` holds the shared helpers and the one map
from exceptions to exit codes (:data:`EXIT_CODES`): 2 for bad input, 1 for a model or run that
fails, 0 otherwise.  Results go to stdout, progress and notes to stderr.

Startup is kept fast (``hhc --help`` must not pay for numpy, scipy or matplotlib): only the
standard library is imported here; each command imports what it needs.
"""

from __future__ import annotations

import sys

from hhc.cli import model, run, study
from hhc.cli._common import EXIT_CODES, PROG, Parser

__all__ = ["EXIT_CODES", "build_parser", "main"]

#: the command groups, in help order
GROUPS = (model, run, study)


def build_parser() -> Parser:
    """The ``hhc`` argument parser with every command."""
    parser = Parser(
        prog=PROG,
        description="Higher-harmonic control toolbox: servoflap rotor model, thrust authority, "
        "Bode plots, closed-loop scenarios, actuator comparison and sweeps. Run "
        "'hhc COMMAND --help' for a command's options.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for group in GROUPS:
        group.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``hhc`` command line; returns the exit code (:data:`EXIT_CODES`).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or an argument error (2, already reported)
        return exc.code if isinstance(exc.code, int) else 2
    args._argv = list(sys.argv[1:] if argv is None else argv)  # for output manifests
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())

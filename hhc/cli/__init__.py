"""The ``hhc`` command line.

One module per command group: :mod:`.model` (``modes``, ``authority``, ``bode``, ``lti-error``,
``calibrate``, ``model-tour``), :mod:`.run` (``run``), :mod:`.study` (``compare``, ``demo``,
``sweep``), :mod:`.loop` (``margins``), :mod:`.plot` (``plot``) and :mod:`.init` (``init``);
each has ``COMMANDS``, the functions that add its commands to the parser.  ``hhc --version``
prints the version; ``python -m hhc`` is the same command line.  :mod:`._common` holds the
shared helpers and the one map from exceptions to exit codes (:data:`EXIT_CODES`): 2 for bad
input, 1 for a model or run that fails, 0 otherwise.  Results go to stdout, progress and notes
to stderr.

Startup is kept fast (``hhc --help`` must not pay for numpy, scipy or matplotlib): only the
standard library is imported here; each command imports what it needs.
"""

from __future__ import annotations

import os
import sys

from hhc import __version__
from hhc._threads import blas_threads, limit_process_threads
from hhc.cli import init, loop, model, plot, run, study
from hhc.cli._common import EXIT_CODES, PROG, Parser, unrecognized

__all__ = ["EXIT_CODES", "build_parser", "main", "program"]

#: the command groups, in help order
GROUPS = (model, run, study, loop, plot, init)


def build_parser() -> Parser:
    """The ``hhc`` argument parser with every command."""
    parser = Parser(
        prog=PROG,
        description="Higher-harmonic control toolbox: servoflap rotor model, thrust authority, "
        "Bode plots, closed-loop scenarios, actuator comparison and sweeps. Run "
        "'hhc COMMAND --help' for a command's options.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for group in GROUPS:
        for add in group.COMMANDS:
            add(sub)
    parser.commands = sub.choices  # type: ignore[attr-defined]  # for unrecognized()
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
    limit_process_threads()  # a fresh process: before numpy loads its BLAS (hhc._threads)
    parser = build_parser()
    try:
        args, extras = parser.parse_known_args(argv)
        if extras:  # reported by the command, in its own usage, with close matches
            unrecognized(parser.commands[args.command], extras)  # type: ignore[attr-defined]
    except SystemExit as exc:  # --help (0) or an argument error (2, already reported)
        return _flushed(exc.code if isinstance(exc.code, int) else 2)
    except OSError as exc:  # --help or --version could not be written (Parser._print_message)
        return _lost(exc)
    args._argv = list(sys.argv[1:] if argv is None else argv)  # for output manifests
    with blas_threads():
        return _flushed(args.func(args))


def program(argv: list[str] | None = None) -> int:
    """The ``hhc`` program (the console script and ``python -m hhc``): :func:`main`, then the
    process ends without the interpreter's teardown.

    Once a command has finished, its output flushed and the ``atexit`` handlers run, the
    process ends with ``os._exit``: tearing down the interpreter (every module of numpy,
    scipy, matplotlib, python-control and cvxpy, and the objects of the command) takes
    0.3-0.5 s of a process that needs them, a sixth of ``hhc demo``, and writes nothing.  A
    process with threads of its own still running (not daemons) ends the normal way, after
    them.  Call :func:`main` to run a command inside a Python session.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code, when the process does not end here (threads still running).
    """
    code = main(argv)
    import atexit
    import threading

    others = [t for t in threading.enumerate() if t is not threading.main_thread()]
    if any(not t.daemon for t in others):
        return code  # Python waits for them, then tears down as usual
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # reported by main already (_flushed)
            pass
    os._exit(code)


def _flushed(code: int) -> int:
    """``code``, or 2 if what was printed cannot be written (``hhc --help > /dev/full``: the
    output is lost, the exit code says so; a closed pipe stays quiet, :func:`._common.command`)."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        return code
    except OSError as exc:
        return _lost(exc)
    return code


def _lost(exc: OSError) -> int:
    """Report an output that could not be written; exit code 2."""
    if isinstance(exc, BrokenPipeError):
        return 0
    try:  # a failed flush keeps its buffer: drop it, or the exit would fail on it again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    print(f"{PROG}: error: cannot write the output: {exc.strerror or exc}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(program())

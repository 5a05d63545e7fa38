"""Helpers shared by the command modules, and the one exception -> exit-code map.

Only the standard library is imported here, so that ``hhc --help`` stays fast.
"""

from __future__ import annotations

import argparse
import functools
import json
import sys

from hhc import errors

__all__ = [
    "EXIT_CODES",
    "PROG",
    "Parser",
    "add_aero",
    "add_flight",
    "add_inflow_forcing",
    "aero_changes",
    "add_rotor",
    "command",
    "emit_json",
    "exit_code",
    "note",
]

PROG = "hhc"

#: exception class name (in hhc.errors) -> exit code; the first match in order wins.
#: 2: bad input (a value, a file, an option); 1: a model or run that fails; 0 otherwise.
EXIT_CODES = (
    ("InputError", 2),
    ("ModelError", 1),
    ("RunError", 1),
)


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors read ``hhc: error: ...`` (exit code 2) for every command."""

    def error(self, message: str):
        """Print the usage and ``hhc: error: <message>`` on stderr and exit with code 2.

        Parameters
        ----------
        message : str
            The argparse error message (an invalid choice gets the close matches).
        """
        import re

        m = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        if m:
            message += _close(m.group(1), re.findall(r"'([^']*)'", m.group(2)))
        self.print_usage(sys.stderr)
        self.exit(2, f"{PROG}: error: {message}\n")

    def _print_message(self, message, file=None):
        # argparse drops an OSError here, so that ``hhc --help > /dev/full`` would exit 0 with
        # its output lost; :func:`hhc.cli.main` reports it (exit code 2)
        if message:
            (file or sys.stderr).write(message)


def _close(word: str, choices) -> str:
    """``" (did you mean 'x'?)"`` for the close matches of ``word`` among ``choices``."""
    import difflib

    close = difflib.get_close_matches(word, list(choices), n=2, cutoff=0.6)
    return " (did you mean " + " or ".join(f"'{c}'" for c in close) + "?)" if close else ""


def unrecognized(parser, extras: list[str]) -> None:
    """Report arguments that no option of ``parser`` (a command's) took, with the close
    matches among its options, in that command's usage; exits with code 2.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    extras : list of str
        The arguments left over.
    """
    options = [s for a in parser._actions for s in a.option_strings]
    first = next((e for e in extras if e.startswith("-")), extras[0]).split("=")[0]
    parser.error(f"unrecognized arguments: {' '.join(extras)}{_close(first, options)}")


def note(message: str) -> None:
    """A note or progress message, on stderr.

    Parameters
    ----------
    message : str
        The text (one line is printed per call).
    """
    print(message, file=sys.stderr)


def emit_json(data) -> None:
    """Print ``data`` as JSON on stdout (no NaN).

    Parameters
    ----------
    data : object
        JSON-serializable data (plain types); NaN or infinity raises ``ValueError``.
    """
    print(json.dumps(data, indent=2, allow_nan=False))


def exit_code(exc: BaseException) -> int | None:
    """The exit code of an exception (:data:`EXIT_CODES`), ``None`` for an unexpected one.

    Parameters
    ----------
    exc : BaseException
        The exception.

    Returns
    -------
    int or None
    """

    for name, code in EXIT_CODES:
        if isinstance(exc, getattr(errors, name)):
            return code
    if isinstance(exc, OSError):
        return 2
    return None


def _os_message(exc: OSError) -> str:
    if exc.filename is not None and exc.strerror:
        return f"{exc.strerror}: {exc.filename}"
    return str(exc)


def command(fn):
    """Wrap a command function so that the toolbox's errors become exit codes.

    The toolbox's errors print ``hhc: error: ...`` and return their exit code
    (:data:`EXIT_CODES`); a closed stdout returns 0 quietly; anything else is a bug and
    propagates.  Warnings raised during the command are collected: after a success they are
    printed once each as ``note: ...`` lines, after an error not at all (never before it).

    Parameters
    ----------
    fn : callable
        ``fn(args) -> int``: the command, given the parsed :class:`argparse.Namespace`.

    Returns
    -------
    callable
        ``run(args) -> int``, the wrapped command.
    """

    @functools.wraps(fn)
    def run(args) -> int:
        import warnings

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            try:
                code = fn(args)
            except BrokenPipeError:
                _quiet_pipe()
                return 0
            except MemoryError as exc:  # past the estimates (hhc._limits): no raw traceback
                print(
                    f"{PROG}: error: out of memory ({exc or 'MemoryError'}); ask for a smaller "
                    "computation (fewer revolutions, cases or members)",
                    file=sys.stderr,
                )
                return 2
            except Exception as exc:
                code = exit_code(exc)
                if code is None:
                    raise
                msg = _os_message(exc) if isinstance(exc, OSError) else str(exc)
                prefix = "model could not be built: " if type(exc).__name__ == "ModelError" else ""
                # the error is the message: warnings that led to it are not printed before it
                print(f"{PROG}: error: {prefix}{msg}", file=sys.stderr)
                return code
        seen = set()
        for w in caught:
            text = f"note: {w.category.__name__}: {w.message}"
            if text not in seen:
                seen.add(text)
                note(text)
        return code

    return run


def _quiet_pipe() -> None:
    """A closed stdout (``hhc ... | head``) ends quietly: stop Python's flush at exit."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def add_rotor(p: argparse.ArgumentParser, *, required: bool = True, default=None) -> None:
    """``--rotor NAME|FILE``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    required : bool, optional
        Whether ``--rotor`` must be given.
    default : str, optional
        Rotor used when the option is absent (shown in the help).
    """
    p.add_argument(
        "--rotor",
        required=required,
        default=default,
        metavar="NAME|FILE",
        help="built-in rotor (ch47-model, ch47-model-complete, h34) or a rotor TOML file"
        + ("" if default is None else f" (default {default})"),
    )


def add_flight(p: argparse.ArgumentParser, *, mu_required: bool) -> None:
    """``--mu``, ``--alpha-deg`` and ``--flap-span``.

    ``--mu`` takes one or more advance ratios, ``--alpha-deg`` the disk angle in degrees and
    ``--flap-span`` (repeatable) a servoflap span r1/R r2/R.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    mu_required : bool
        Whether ``--mu`` must be given (otherwise it defaults to ``[0.0]``, hover).
    """
    p.add_argument(
        "--mu",
        type=float,
        nargs="+",
        required=mu_required,
        default=None if mu_required else [0.0],
        metavar="MU",
        help="advance ratio(s) mu >= 0" + ("" if mu_required else " (default 0: hover)"),
    )
    p.add_argument(
        "--alpha-deg",
        type=float,
        default=None,
        metavar="A",
        help="disk angle [deg] (default: 90 = axial in hover, 0 = edgewise for mu > 0)",
    )
    p.add_argument(
        "--flap-span",
        type=float,
        nargs=2,
        action="append",
        metavar=("R1", "R2"),
        help="servoflap span r1/R r2/R (repeatable; default: the rotor file's flap)",
    )


def add_aero(p: argparse.ArgumentParser) -> None:
    """``--aero quasi-steady|unsteady``: ``[aerodynamics] model`` of the rotor model.

    The value is checked by the model's declaration (``hhc.models.properties``), so that the
    command names the allowed values as a rotor file would.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    """
    p.add_argument(
        "--aero",
        default=None,
        metavar="quasi-steady|unsteady",
        help="aerodynamics.model: section airloads of the rotor model, quasi-steady (the "
        "thesis's) or unsteady (finite-state lift deficiency) (default: the "
        "rotor file's [aerodynamics] model, quasi-steady)",
    )


def add_inflow_forcing(p: argparse.ArgumentParser) -> None:
    """``--inflow-forcing hub-reactions|disk-moments``: ``[aerodynamics] inflow_forcing``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    """
    p.add_argument(
        "--inflow-forcing",
        default=None,
        metavar="hub-reactions|disk-moments",
        help="aerodynamics.inflow_forcing: what drives the Pitt-Peters inflow, the "
        "aerodynamic hub reactions (the thesis's) or the disk's aerodynamic moments (Pitt and "
        "Peters') (default: the rotor file's, hub-reactions)",
    )


def aero_changes(args) -> dict:
    """The ``[aerodynamics]`` keys set by ``--aero`` / ``--inflow-forcing`` (absent: none).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command line.

    Returns
    -------
    dict
        ``{"model": ..., "inflow_forcing": ...}`` of the options given.
    """
    out = {}
    for attr, key in (("aero", "model"), ("inflow_forcing", "inflow_forcing")):
        v = getattr(args, attr, None)
        if v is not None:
            out[key] = v
    return out

"""The ``hhc init rotor|scenario|calibration FILE`` command: write a commented template.

The templates come from the built-in files and the option schema
(:mod:`hhc.studies.templates`), so that an installed user has the rotor files, the scenario
format and the examples without the repository.
"""

from __future__ import annotations

from pathlib import Path

from hhc.cli._common import command, note
from hhc.cli._output import Outputs
from hhc.errors import InputError

__all__ = ["COMMANDS"]

KINDS = ("rotor", "scenario", "calibration")


def _add_init(sub) -> None:
    p = sub.add_parser(
        "init",
        help="write a commented template: a rotor, scenario or calibration file",
        description="Write a commented template to FILE: 'rotor' a built-in rotor file "
        "(--from ch47-model or h34), 'scenario' a scenario with every key of the format "
        "described and set to the default study (or, with --from NAME, one of the example "
        "scenarios: --list shows them; the module of an example's user controller is written "
        "beside it; with --controller NAME, the options of that controller only), 'calibration' "
        "the built-in calibration of the model "
        "CH-47 (input of 'hhc calibrate').  Run a scenario with 'hhc run FILE'.",
    )
    p.add_argument("kind", choices=KINDS, help="what to write")
    p.add_argument("file", metavar="FILE", nargs="?", help="the file to write")
    p.add_argument(
        "--from",
        dest="source",
        default=None,
        metavar="NAME",
        help="rotor: a built-in rotor (default ch47-model); scenario: an example scenario "
        "(default: the schema template); calibration: ch47-model",
    )
    p.add_argument(
        "--controller",
        default=None,
        metavar="NAME",
        help="scenario: the controller of the template (a registered name or "
        "'package.module:Class'); the template then lists that controller's options only, "
        "with their defaults (with --from, the example switched to NAME, every key written)",
    )
    p.add_argument("--list", action="store_true", help="list the names --from accepts and exit")
    p.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    p.set_defaults(func=cmd_init)


def _names(kind: str) -> list[str]:
    from hhc.models import BUILTIN_ROTORS
    from hhc.studies.templates import CALIBRATIONS, example_names

    if kind == "rotor":
        return list(BUILTIN_ROTORS)
    if kind == "calibration":
        return list(CALIBRATIONS)
    return example_names()


def _text(kind: str, source: str | None, controller: str | None = None) -> str:
    from hhc.studies import templates

    if controller is not None and kind != "scenario":
        raise InputError(f"hhc init {kind}: --controller applies to 'hhc init scenario' only")
    if kind == "rotor":
        return templates.rotor_template(source or "ch47-model")
    if kind == "calibration":
        return templates.calibration_template(source or "ch47-model")
    if source is None or controller is not None:
        return templates.scenario_template(controller, example=source)
    return templates.example_scenario(source)


@command
def cmd_init(args) -> int:
    """``hhc init``: exit code 0 ok, 2 bad input (unknown name, existing file)."""
    if args.list:
        print("\n".join(_names(args.kind)))
        return 0
    if args.file is None:
        raise InputError(f"hhc init {args.kind}: give the FILE to write")
    path = Path(args.file)
    if path.exists() and not args.force:
        raise InputError(f"{path} exists; give --force to overwrite it")
    if path.is_dir():
        raise InputError(f"{path} is a directory; give a file name")
    out = Outputs(args, {"source": args.source})
    out.file(path, "FILE")  # a device or FIFO is refused, never replaced
    out.write_text(path, _text(args.kind, args.source, args.controller))
    if args.kind == "scenario" and args.source is not None and args.controller is None:
        from hhc.studies.templates import example_modules  # deferred: numpy and the models

        for name, text in example_modules(args.source).items():  # its user controller
            module = path.parent / name
            if module.exists() and not args.force:
                note(f"kept {module} (exists; --force overwrites it)")
                continue
            out.write_text(module, text)
    out.finish()
    return 0


#: the functions that add the ``init`` to the ``hhc`` parser's subparsers
COMMANDS = (_add_init,)

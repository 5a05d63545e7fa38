"""The ``hhc plot FILE`` command: redraw the figures of a saved result without rerunning it."""

from __future__ import annotations

from hhc.cli._common import PROG, command
from hhc.cli._output import MANIFEST, Outputs
from hhc.cli.run import write_run_plots
from hhc.cli.study import write_compare_plots
from hhc.errors import HHCError, InputError

__all__ = ["COMMANDS"]


def _add_plot(sub) -> None:
    p = sub.add_parser(
        "plot",
        help="redraw the figures of a saved run, comparison or sweep",
        description="Read a result saved by 'hhc run --save', 'hhc compare --save', 'hhc sweep "
        "--json' or a result's save() (.npz or .json) and write its figures, as the command "
        "that made it would have: a run's time history and harmonics (and blade outputs on "
        "the periodic plant), a comparison's vibration, deflection and harmonics, a sweep's "
        "y against x.  In a folder whose manifest.json another command wrote (the run's own "
        "folder) the redraw's record goes to plot_manifest.json.  The file is read like every "
        "input (a regular file within the memory budget) and checked before anything is drawn: "
        "a damaged or edited file is refused naming the entry; NaN or infinity in its "
        "histories is drawn as a gap with a note counting them.",
    )
    p.add_argument("file", metavar="FILE", help="the saved result (.npz or .json)")
    p.add_argument(
        "--out", default=None, metavar="DIR", help="output folder (default: beside FILE)"
    )
    p.add_argument("--x", default=None, metavar="NAME", help="sweep: x column (default first)")
    p.add_argument(
        "--y",
        default="vibration_reduction_percent",
        metavar="NAME",
        help="sweep: y column (default vibration_reduction_percent)",
    )
    p.set_defaults(func=cmd_plot)


def _manifest_name(folder) -> str:
    """``manifest.json``, unless the folder's manifest is another command's (the run whose
    result is redrawn): then ``plot_manifest.json`` beside it, never replacing it."""
    import json
    from pathlib import Path

    try:
        old = json.loads((Path(folder) / MANIFEST).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return MANIFEST
    except (OSError, ValueError):
        return "plot_manifest.json"  # unreadable: leave it as it is
    command = old.get("command", "") if isinstance(old, dict) else ""
    if isinstance(command, str) and command.split()[:2] == [PROG, "plot"]:
        return MANIFEST
    return "plot_manifest.json"


@command
def cmd_plot(args) -> int:
    """``hhc plot``: exit code 0 ok, 2 for a file that is not a saved result."""
    from pathlib import Path

    from hhc.studies.comparison import ComparisonResult
    from hhc.studies.load import load_result
    from hhc.studies.sweeps import SweepResult

    path = Path(args.file)
    folder = Path(args.out) if args.out else path.parent
    outputs = Outputs(args, {"result": str(path)}, manifest=_manifest_name(folder))
    out = outputs.folder(folder, "--out")
    result = load_result(path)  # checked: entries, types, shapes (hhc._archive.check_loaded)
    try:
        if isinstance(result, ComparisonResult):
            write_compare_plots(result, outputs, out)
        elif isinstance(result, SweepResult):
            from hhc.plotting.study import sweep_plot

            outputs.figure(sweep_plot(result, x=args.x, y=args.y), out / f"{path.stem}.png")
        else:
            write_run_plots(result, out, outputs)
    except (TypeError, ValueError, KeyError, IndexError, AttributeError) as exc:
        if isinstance(exc, HHCError):
            raise
        # what the checks of the loaded result do not cover (a sweep's rows, a run's blade
        # outputs) is the file's content, not a bug: say so, naming the file
        raise InputError(
            f"{path}: its content cannot be drawn ({type(exc).__name__}: {exc}); the file is "
            "damaged or was edited"
        ) from None
    outputs.finish()
    return 0


#: the functions that add the ``plot`` to the ``hhc`` parser's subparsers
COMMANDS = (_add_plot,)

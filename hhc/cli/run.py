"""The ``hhc run SCENARIO.toml`` command: simulate a scenario file and summarise it."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hhc.cli._common import command, emit_json, note
from hhc.cli._output import Outputs
from hhc.cli.study import add_plant_options, scenario_values
from hhc.errors import InputError

__all__ = ["COMMANDS", "write_run_plots"]

TIME_HISTORY_PNG = "run_time_history.png"
HARMONICS_PNG = "run_harmonics.png"
BLADE_PNG = "run_blade_outputs.png"


def _add_run(sub) -> None:
    p = sub.add_parser(
        "run",
        help="simulate a scenario file (rotor, disturbance, controller) and summarise it",
        description="Simulate the closed loop described by a scenario TOML file and print "
        "the baseline and final vibration index, the reduction, the peak actuator deflections "
        "against their limits and the convergence.  Start from a template: 'hhc init scenario "
        "FILE' writes every key of the format with its description, 'hhc init scenario FILE "
        "--from NAME' one of the examples ('hhc init scenario --list'); 'hhc compare "
        "--save-scenarios DIR' writes the scenarios of a comparison.",
    )
    p.add_argument("scenario", metavar="SCENARIO.toml", help="the scenario file to run")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument(
        "--plot",
        metavar="DIR",
        help=f"write {TIME_HISTORY_PNG} and {HARMONICS_PNG} (and {BLADE_PNG} on the periodic "
        "plant) and manifest.json into DIR (created if needed)",
    )
    p.add_argument(
        "--save",
        metavar="FILE",
        help="save the run (scenario, summary, time histories) to FILE.npz or FILE.json; "
        "'hhc plot FILE' redraws its figures, hhc.load_result(FILE) reads it back",
    )
    p.add_argument(
        "--revolutions",
        type=int,
        metavar="N",
        help="simulate N revolutions instead of the file's [simulation] revolutions",
    )

    add_plant_options(p)
    p.set_defaults(func=cmd_run)


@command
def cmd_run(args) -> int:
    """``hhc run``: exit code 0 ok, 2 bad input, 1 a run that fails."""
    from pathlib import Path

    from hhc.studies.run import run_scenario, summary_text
    from hhc.studies.scenario import load_scenario

    if args.revolutions is not None and args.revolutions < 1:
        raise InputError(f"--revolutions {args.revolutions}: must be an integer >= 1")
    if args.save and Path(args.save).suffix.lower() not in (".npz", ".json"):
        raise InputError(f"--save {args.save}: give a .npz or .json file")
    out = Outputs(args, {"scenario": args.scenario})
    plot_dir = out.folder(args.plot, "--plot") if args.plot else None
    if args.save:
        out.file(args.save, "--save")

    scenario = load_scenario(args.scenario)
    values = scenario_values(args)  # --revolutions, --plant, --design-model
    if values:
        scenario = scenario.with_values(values)
    result = run_scenario(scenario, progress=note)
    if args.json:
        emit_json(result.summary)
    else:
        print(summary_text(result.summary))
    if args.save:
        existed = Path(args.save).exists()
        saved = result.save(args.save)
        out.add([saved])
        note(f"wrote {saved}" + (" (replaced the existing file)" if existed else ""))
    if plot_dir is not None:
        write_run_plots(result, plot_dir, out)
    if args.save or plot_dir is not None:
        out.inputs["rotor"] = result.scenario.rotor
        out.finish()
    return 0


def write_run_plots(result, plot_dir, outputs=None) -> list:
    """Write the figures of a run (``hhc run --plot``, ``hhc plot``) into ``plot_dir``.

    Parameters
    ----------
    result : hhc.studies.run.RunResult or hhc.core.results.SimulationResult
        The run (a simulation has no blade outputs).
    plot_dir : str or pathlib.Path
        Output folder (created).
    outputs : hhc.cli._output.Outputs, optional
        The command's outputs (atomic writes, recorded for its manifest); without it the
        figures are written atomically and a manifest of these files is written.

    Returns
    -------
    list of pathlib.Path
    """
    from hhc.plotting.simulation import blade_output_plot, harmonic_bar_plot, time_history_plot

    out = Outputs(None) if outputs is None else outputs
    plot_dir = out.folder(plot_dir, "--plot")
    plots: list[tuple[str, Callable[..., Any]]] = [
        (TIME_HISTORY_PNG, time_history_plot),
        (HARMONICS_PNG, harmonic_bar_plot),
    ]
    summary = getattr(result, "summary", None)
    if isinstance(summary, dict) and "blade_outputs" in summary:
        plots.append((BLADE_PNG, blade_output_plot))
    paths = [out.figure(plot(result), plot_dir / name) for name, plot in plots]
    if outputs is None:
        out.finish()
    return paths


#: the functions that add the ``run`` to the ``hhc`` parser's subparsers
COMMANDS = (_add_run,)

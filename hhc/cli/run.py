"""The ``hhc run SCENARIO.toml`` command: simulate a scenario file and summarise it."""

from __future__ import annotations

from hhc.cli._common import command, emit_json, note

__all__ = ["register"]

TIME_HISTORY_PNG = "run_time_history.png"
HARMONICS_PNG = "run_harmonics.png"
BLADE_PNG = "run_blade_outputs.png"


def _add_run(sub) -> None:
    p = sub.add_parser(
        "run",
        help="simulate a scenario file (rotor, disturbance, controller) and summarise it",
        description="Simulate the closed loop described by a scenario TOML file (the format: "
        "docs/scenario-format.md; 'hhc compare --save-scenarios DIR' writes examples) and print "
        "the baseline and final vibration index, the reduction, the peak actuator deflections "
        "against their limits and the convergence.",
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
        "--revolutions",
        type=int,
        metavar="N",
        help="simulate N revolutions instead of the file's [simulation] revolutions",
    )
    from hhc.cli.study import add_plant_options

    add_plant_options(p)
    p.set_defaults(func=cmd_run)


@command
def cmd_run(args) -> int:
    """``hhc run``: exit code 0 ok, 2 bad input, 1 a run that fails."""
    from hhc.cli._output import Outputs
    from hhc.errors import InputError
    from hhc.studies.run import run_scenario, summary_text
    from hhc.studies.scenario import load_scenario

    if args.revolutions is not None and args.revolutions < 1:
        raise InputError(f"--revolutions {args.revolutions}: must be an integer >= 1")
    out = Outputs(args, {"scenario": args.scenario})
    plot_dir = out.folder(args.plot, "--plot") if args.plot else None
    from hhc.cli.study import plant_values

    scenario = load_scenario(args.scenario)
    values = plant_values(args)
    if args.revolutions is not None:
        values["simulation.revolutions"] = args.revolutions
    if values:
        scenario = scenario.with_values(values)
    result = run_scenario(scenario, progress=note)
    if args.json:
        emit_json(result.summary)
    else:
        print(summary_text(result.summary))
    if plot_dir is not None:
        from hhc.plotting.simulation import (
            blade_output_plot,
            harmonic_bar_plot,
            time_history_plot,
        )

        plots = [(TIME_HISTORY_PNG, time_history_plot), (HARMONICS_PNG, harmonic_bar_plot)]
        if "blade_outputs" in result.summary:
            plots.append((BLADE_PNG, blade_output_plot))
        for name, plot in plots:
            out.figure(plot(result), plot_dir / name)
        out.inputs["rotor"] = result.scenario.rotor
        out.finish()
    return 0


def register(sub) -> None:
    """Add ``run`` to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subparsers object of the ``hhc`` parser (``add_subparsers()``).
    """
    _add_run(sub)

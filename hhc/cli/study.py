"""The study commands: ``compare``, ``demo`` (the main job) and ``sweep``.

Every option maps to a scenario key of the default study (:func:`hhc.default_study`), so the
defaults shown here are the schema's and the values go through the same validation as a
scenario file.
"""

from __future__ import annotations

from hhc import defaults
from hhc.cli._common import (
    add_aero,
    add_inflow_forcing,
    command,
    emit_json,
    note,
)
from hhc.cli._output import Outputs, figure_path
from hhc.cli._overlap import overlapped
from hhc.errors import InputError, RunError

__all__ = [
    "COMMANDS",
    "SCENARIO_KEYS",
    "add_plant_options",
    "scenario_values",
    "write_compare_plots",
    "write_demo_files",
]

DEMO_OUT = "out"
#: the demo's files (names of its own: ``compare --plot`` writes compare_*.png)
DEMO_JSON = "demo.json"


def _add_base_options(p) -> None:
    """Options that set keys of the base scenario (compare and sweep)."""
    p.add_argument(
        "--scenario",
        default=None,
        metavar="FILE",
        help="base scenario file (default: the default study, below)",
    )
    p.add_argument(
        "--rotor",
        default=None,
        metavar="NAME|FILE",
        help=f"rotor.name: built-in rotor or rotor TOML file (default {defaults.STUDY_ROTOR})",
    )
    p.add_argument(
        "--mu",
        type=float,
        default=None,
        help=f"flight.mu: advance ratio (default {defaults.STUDY_MU})",
    )
    p.add_argument(
        "--revolutions",
        type=int,
        default=None,
        metavar="N",
        help=f"simulation.revolutions (default {defaults.STUDY_REVOLUTIONS})",
    )
    add_plant_options(p)
    p.add_argument(
        "--noise",
        type=float,
        default=None,
        metavar="STD",
        help="noise.std_g: white measurement noise on the sampled hub loads [g] (default none)",
    )


def add_plant_options(p) -> None:
    """Add ``--plant``, ``--design-model`` (``[plant] model`` and ``design_model``), ``--aero``
    and ``--inflow-forcing`` (``[aerodynamics]``).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-command parser to extend.
    """
    p.add_argument(
        "--plant",
        default=None,
        choices=("auto", "lti", "periodic"),
        help="plant.model: the rotor simulated, the periodic (blade-by-blade) truth or the LTI "
        "model (default auto: periodic for mu > 0, lti in hover)",
    )
    p.add_argument(
        "--design-model",
        default=None,
        choices=("lti", "periodic"),
        help="plant.design_model: the model the controllers are designed on (default lti)",
    )
    add_aero(p)
    add_inflow_forcing(p)


#: option (argparse ``dest``) -> the scenario key it sets; an option not given (``None``) keeps
#: the scenario's value.  ``compare``, ``demo``, ``sweep``, ``margins`` and ``run`` read it.
SCENARIO_KEYS = {
    "rotor": "rotor.name",
    "mu": "flight.mu",
    "revolutions": "simulation.revolutions",
    "disturbance": "disturbance.hub.amplitude_g",
    "phase_deg": "disturbance.hub.phase_deg",
    "flap_span": "rotor.flaps",
    "servoflap_limit": "actuators.servoflap.limit_deg",
    "root_pitch_limit": "actuators.swashplate.limit_deg",
    "alpha": "controller.alpha",
    "controller": "controller.name",
    "noise": "noise.std_g",
    "plant": "plant.model",
    "design_model": "plant.design_model",
    "aero": "aerodynamics.model",
    "inflow_forcing": "aerodynamics.inflow_forcing",
}


def scenario_values(args) -> dict:
    """The scenario keys set by the command's options (:data:`SCENARIO_KEYS`).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command line; absent options leave the scenario's values.

    Returns
    -------
    dict
        Dotted scenario keys (``flight.mu``, ``plant.model``, ...) to values.

    Raises
    ------
    InputError
        If ``--phase-deg`` has neither one nor three values.
    """
    values = {}
    for attr, key in SCENARIO_KEYS.items():
        v = getattr(args, attr, None)
        if v is None:
            continue
        if attr == "phase_deg":
            if len(v) not in (1, 3):
                raise InputError(
                    "--phase-deg takes one phase (all components) or three (CT CM CL); "
                    f"got {len(v)}"
                )
            v = v[0] if len(v) == 1 else list(v)
        elif attr == "flap_span":
            v = [v]  # the one servoflap span R1 R2
        values[key] = v
    return values


def _add_compare(sub) -> None:
    from_ = ", ".join(f"{a:g}" for a in defaults.HUB_DISTURBANCE_G)
    p = sub.add_parser(
        "compare",
        help="closed-loop comparison: actuators x controllers on one N/rev disturbance",
        description="Close the loop on the same N/rev hub disturbance with every actuator set "
        "(swashplate, servoflap, both) and controller (hhc-clipped: fixed-gain T-matrix HHC "
        "clipped to the limits; hhc-rls: identified online; allocation: convex flap-limited "
        "allocation; lqg) and tabulate vibration reduction, peak blade deflection vs limit, "
        "convergence and limit violations, plus each actuator set's disturbance capacity "
        "(largest disturbance of this shape reduced by 90 % within the limits).  Each run is "
        "a scenario of the controller registry (--save-scenarios writes them).",
    )
    _add_base_options(p)
    p.add_argument(
        "--disturbance",
        type=float,
        nargs=3,
        metavar=("CT", "CM", "CL"),
        default=None,
        help=f"disturbance.hub.amplitude_g: N/rev hub amplitudes in g (default {from_})",
    )
    p.add_argument(
        "--phase-deg",
        type=float,
        nargs="+",
        default=None,
        metavar="DEG",
        help="disturbance.hub.phase_deg: one phase for all three or CT CM CL (default 0)",
    )
    p.add_argument(
        "--controllers",
        nargs="+",
        default=None,
        metavar="NAME",
        help="registered controllers (default hhc-clipped hhc-rls allocation lqg)",
    )
    p.add_argument(
        "--actuators",
        nargs="+",
        default=None,
        metavar="NAME",
        help="subset of: swashplate servoflap both (default all)",
    )
    p.add_argument(
        "--flap-span",
        type=float,
        nargs=2,
        default=None,
        metavar=("R1", "R2"),
        help="rotor.flaps: servoflap span r1/R r2/R (default: the rotor file's)",
    )
    p.add_argument(
        "--servoflap-limit",
        type=float,
        default=None,
        metavar="DEG",
        help="actuators.servoflap.limit_deg: blade-frame limit +-deg "
        f"(default {defaults.SERVOFLAP_LIMIT_DEG:g})",
    )
    p.add_argument(
        "--root-pitch-limit",
        type=float,
        default=None,
        metavar="DEG",
        help="actuators.swashplate.limit_deg: blade-frame limit +-deg "
        f"(default {defaults.SWASHPLATE_LIMIT_DEG:g})",
    )
    p.add_argument(
        "--alpha",
        type=float,
        default=None,
        help="controller.alpha: HHC relaxation factor (default: each controller's)",
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of the table")
    p.add_argument(
        "--plot",
        metavar="DIR",
        help="write vibration, deflection, harmonics and power (reduction against actuator "
        "power) plots",
    )
    p.add_argument(
        "--save-scenarios",
        metavar="DIR",
        default=None,
        help="write every run as a scenario file that 'hhc run' reproduces",
    )
    p.add_argument(
        "--save",
        metavar="FILE",
        default=None,
        help="save the comparison with every run's time histories to FILE.npz or FILE.json "
        "('hhc plot FILE' redraws the figures)",
    )
    p.set_defaults(func=cmd_compare)


def _base_scenario(args, extra: dict | None = None):
    """The base scenario: --scenario (or the default study) with the options' keys set."""
    from hhc.studies.scenario import default_study, load_scenario

    base = default_study() if args.scenario is None else load_scenario(args.scenario)
    values = scenario_values(args) | (extra or {})
    return base.with_values(values, source="command line") if values else base


def write_compare_plots(result, out, folder, prefix: str = "compare_") -> None:
    """Write a comparison's figures (:func:`hhc.plotting.study.write_plots`) into ``folder``
    as ``<prefix>vibration.png``, ... and record them in the command's outputs.

    Parameters
    ----------
    result : hhc.studies.comparison.ComparisonResult
        The comparison.
    out : hhc.cli._output.Outputs
        The command's outputs.
    folder : pathlib.Path
        A checked output folder (:meth:`~hhc.cli._output.Outputs.folder`).
    prefix : str, optional
        File name prefix.
    """
    import tempfile
    from pathlib import Path

    from hhc.plotting.study import write_plots

    with tempfile.TemporaryDirectory(dir=folder, prefix=".hhc-") as scratch:
        for path in write_plots(result, Path(scratch)).values():
            name = prefix + Path(path).name.removeprefix("compare_")
            out.move_in(Path(path), folder / name)


def _run_compare(args, *, json_out: bool, plot_dir, prefix: str = "compare_", write=None):
    """The comparison; plots into ``plot_dir`` (their names start with ``prefix``), by
    ``write(result, out, folder)`` when given (the demo: plots and its JSON at once)."""
    from pathlib import Path

    from hhc.studies.comparison import ACTUATORS, COMPARE_CONTROLLERS, compare, table

    base = _base_scenario(args)
    out = Outputs(args, {"scenario": getattr(args, "scenario", None), "rotor": base.rotor})
    if plot_dir is not None:
        plot_dir = out.folder(plot_dir, "--plot" if prefix == "compare_" else "--out")
    save = getattr(args, "save_scenarios", None)
    if save:
        out.folder(save, "--save-scenarios")
    saved = getattr(args, "save", None)
    if saved:  # before the work, like every other destination
        if Path(saved).suffix.lower() not in (".npz", ".json"):
            raise InputError(f"--save {saved}: give a .npz or .json file")
        out.file(saved, "--save")
    result = compare(
        base,
        controllers=tuple(getattr(args, "controllers", None) or COMPARE_CONTROLLERS),
        actuators=tuple(getattr(args, "actuators", None) or ACTUATORS),
        progress=note,
    )
    if plot_dir is not None:
        if write is None:
            write_compare_plots(result, out, plot_dir, prefix)
        else:
            write(result, out, plot_dir)
    if save:
        paths = result.save_scenarios(save)
        out.add(paths)
        note(f"wrote {len(paths)} scenario files to {save}")
    if saved:
        out.write_with(saved, result.save)
    if json_out:
        emit_json(result.summary)
    else:
        print(table(result))
    return result, out


@command
def cmd_compare(args) -> int:
    """``hhc compare``: print the comparison table (or JSON); optional plots and scenarios."""
    _, out = _run_compare(args, json_out=args.json, plot_dir=args.plot)
    out.finish()
    return 0


# -- demo ----------------------------------------------------------------------------------
def _add_demo(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="the main job: compare actuators x controllers on the default study",
        description="Closed-loop comparison on the default study (model CH-47, mu = "
        f"{defaults.STUDY_MU:g}, 3/rev hub disturbance "
        + ", ".join(f"{a:g}" for a in defaults.HUB_DISTURBANCE_G)
        + " g CT, CM, CL): prints the table and writes demo_vibration.png, "
        f"demo_deflection.png, demo_harmonics.png, demo_power.png (reduction against "
        f"actuator power), {DEMO_JSON} and manifest.json to the "
        "output folder.",
    )
    p.add_argument(
        "--out", default=DEMO_OUT, metavar="DIR", help=f"output directory (default {DEMO_OUT}/)"
    )
    add_plant_options(p)
    p.set_defaults(func=cmd_demo)


@command
def cmd_demo(args) -> int:
    """``hhc demo``: the comparison on defaults, table on stdout, plots and JSON in ``--out``."""
    import argparse

    base = argparse.Namespace(
        scenario=None, plant=args.plant, design_model=args.design_model, _argv=args._argv
    )
    _, out = _run_compare(base, json_out=False, plot_dir=args.out, write=write_demo_files)
    out.finish()
    return 0


def write_demo_files(result, out, folder) -> None:
    """Write the demo's figures (``demo_vibration.png``, ...) and :data:`DEMO_JSON`, the saved
    comparison (``hhc.load_result``, ``hhc plot``) with its summary at the top level, into
    ``folder`` and record them in the command's outputs.

    The JSON is written in a forked child while this process draws the figures
    (:func:`hhc.cli._overlap.overlapped`; serial with one usable CPU): the same files.

    Parameters
    ----------
    result : hhc.studies.comparison.ComparisonResult
        The comparison.
    out : hhc.cli._output.Outputs
        The command's outputs.
    folder : pathlib.Path
        A checked output folder (:meth:`~hhc.cli._output.Outputs.folder`).
    """

    def both(tmp) -> None:
        overlapped(
            lambda: write_compare_plots(result, out, folder, "demo_"),
            lambda: result.save(tmp, with_summary=True),
            what=f"writing {DEMO_JSON}",
        )

    out.write_with(folder / DEMO_JSON, both)


# -- sweep ---------------------------------------------------------------------------------
def _add_sweep(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="parameter sweep of the closed loop (local processes or dask)",
        description="Run one closed loop per combination of the --param values (cartesian "
        "product) on the base scenario and tabulate the results.  Parameters are scenario keys "
        "(flight.mu, controller.alpha, actuators.servoflap.limit_deg, ...) or their short names "
        "(mu, flap_span (r1-r2), actuators, controller, alpha, settle_revs, revolutions, "
        "servoflap_limit_deg, root_pitch_limit_deg, rotor, ...); values are TOML literals.",
    )
    p.add_argument(
        "--param",
        nargs="+",
        action="append",
        required=True,
        metavar=("NAME", "VALUE"),
        help="a swept key and its values, e.g. --param mu 0 0.1 0.2 (repeatable)",
    )
    _add_base_options(p)
    p.add_argument(
        "--controller",
        default=None,
        metavar="NAME",
        help="controller.name if not swept (default: the base scenario's)",
    )
    p.add_argument(
        "--actuators",
        default=None,
        choices=("swashplate", "servoflap", "both"),
        help="actuators.use if not swept (default: the base scenario's)",
    )
    p.add_argument(
        "--capacity", action="store_true", help="also compute each case's disturbance capacity"
    )
    p.add_argument(
        "--keep-going",
        action="store_true",
        help="keep the other cases when one fails (the exit code is still 1)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local processes (default: CPU count; 1 = serial)",
    )
    p.add_argument(
        "--dask",
        default=None,
        metavar="ADDRESS",
        help="run the cases on the dask scheduler at ADDRESS, host:port or scheme://host:port "
        "(needs hhc[dask])",
    )
    p.add_argument(
        "--dask-timeout",
        type=float,
        default=None,
        metavar="SECONDS",
        help="with --dask: how long to wait for the scheduler and, whenever no worker is alive, "
        f"for one to appear before failing (default {defaults.DASK_TIMEOUT_S:g})",
    )
    p.add_argument(
        "--json",
        default=None,
        metavar="FILE",
        help="save the sweep (base scenario, grid, rows) as a .json result "
        "(hhc.load_result and 'hhc plot' read it)",
    )
    p.add_argument("--csv", default=None, metavar="FILE", help="write the rows as CSV")
    p.add_argument(
        "--plot", default=None, metavar="FILE", help="plot y against the first swept parameter"
    )
    p.add_argument(
        "--x", default=None, metavar="NAME", help="plot x column (default first --param)"
    )
    p.add_argument(
        "--y",
        default="vibration_reduction_percent",
        metavar="NAME",
        help="plot y column (default vibration_reduction_percent)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=cmd_sweep)


@command
def cmd_sweep(args) -> int:
    """``hhc sweep``: run the grid, print the table; optional JSON, CSV and plot files."""
    from hhc.studies.sweeps import ALIASES, sweep

    grid: dict[str, list] = {}
    for entry in args.param:
        name, *values = entry
        if not values:
            raise InputError(f"--param {name} needs at least one value")
        if name in grid:
            raise InputError(f"--param {name} given twice; list all its values once")
        grid[name] = values
    swept = {ALIASES.get(k, k) for k in grid}
    keys = SCENARIO_KEYS | {"actuators": "actuators.use"}
    for attr in ("controller", "actuators", "rotor", "mu", "revolutions"):
        if getattr(args, attr) is not None and keys[attr] in swept:
            raise InputError(f"{keys[attr]} is both swept (--param) and fixed (--{attr})")
    extra = {} if args.actuators is None else {"actuators.use": args.actuators}
    dask = {}
    if args.dask_timeout is not None:
        if args.dask is None:
            raise InputError("--dask-timeout applies to a dask sweep; give --dask ADDRESS too")
        dask["dask_timeout"] = args.dask_timeout
    from pathlib import Path

    out = Outputs(args, {"scenario": args.scenario, "rotor": args.rotor})
    files: dict[str, Path] = {}
    for attr, opt in (("json", "--json"), ("csv", "--csv"), ("plot", "--plot")):
        path = getattr(args, attr)
        if path:
            if any(Path(path).resolve() == f.resolve() for f in files.values()):
                raise InputError(f"{opt} {path}: the same file is given for two outputs")
            files[attr] = out.file(figure_path(path) if attr == "plot" else path, opt)
    if "json" in files and files["json"].suffix.lower() != ".json":
        raise InputError(
            f"--json {files['json']}: give a .json file (the sweep is saved as a result, "
            "read back by hhc.load_result and 'hhc plot')"
        )
    result = sweep(
        _base_scenario(args, extra),
        grid,
        capacity=args.capacity,
        workers=args.workers,
        dask_address=args.dask,
        progress=not args.no_progress,
        keep_going=args.keep_going,
        **dask,
    )
    print(result.table())
    if "json" in files:
        out.write_with(files["json"], result.save)
    if "csv" in files:
        out.write_with(files["csv"], result.to_csv)
    if "plot" in files:
        from hhc.plotting.study import sweep_plot

        out.figure(sweep_plot(result, x=args.x, y=args.y), files["plot"])
    out.finish()
    if result.failures:
        raise RunError(f"{len(result.failures)} of {len(result.rows)} sweep cases failed")
    return 0


#: the functions that add the ``compare``, ``demo`` and ``sweep`` to the ``hhc`` parser's subparsers
COMMANDS = (_add_compare, _add_demo, _add_sweep)

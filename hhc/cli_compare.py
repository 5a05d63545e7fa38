"""``hhc compare``, ``hhc demo`` and ``hhc sweep``: the closed-loop comparison commands.

:func:`add_parser` registers the three subcommands on an ``argparse`` subparsers object (the
main ``hhc`` parser wires it in); each sets ``func`` to its ``cmd_*`` function, which returns
the exit code: 0 on success, 2 on a user error (printed as ``hhc: error: <message>``).

Only argparse, json and sys are imported at module level, so ``hhc --help`` stays fast; the
commands import numpy, the models and matplotlib when they run.
"""

from __future__ import annotations

import argparse
import json
import sys

PROG = "hhc"
USER_ERROR = 2
DEMO_OUT = "out"


class CompareCLIError(ValueError):
    """An invalid combination of command-line arguments."""


def _note(message: str) -> None:
    print(message, file=sys.stderr)


def _error(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return USER_ERROR


def _is_user_error(exc: BaseException) -> bool:
    """ValueErrors raised by the toolbox's own packages (CompareError, RotorInputError, ...)."""
    if isinstance(exc, CompareCLIError):
        return True
    if not isinstance(exc, ValueError):
        return False
    return any(
        cls.__module__.split(".")[0] in {"hhc", "models", "controllers"}
        for cls in type(exc).__mro__
        if issubclass(cls, ValueError) and cls is not ValueError
    )


def _guard(fn):
    """Run a command; toolbox ValueErrors and OS errors become ``hhc: error`` and code 2."""

    def run(args) -> int:
        try:
            return fn(args)
        except OSError as exc:
            msg = f"{exc.strerror}: {exc.filename}" if exc.filename and exc.strerror else str(exc)
            return _error(msg)
        except Exception as exc:
            if _is_user_error(exc):
                return _error(str(exc))
            raise

    run.__name__, run.__doc__ = fn.__name__, fn.__doc__
    return run


def _emit_json(data) -> None:
    print(json.dumps(data, indent=2, allow_nan=False))


def _figure_path(name: str):
    """Validate a figure file name (an extension matplotlib can write); create its folder."""
    from pathlib import Path

    from matplotlib.figure import Figure

    path = Path(name)
    formats = Figure().canvas.get_supported_filetypes()
    if path.suffix.lstrip(".").lower() not in formats:
        raise CompareCLIError(
            f"cannot write {name!r}: give a figure file ending in one of "
            + ", ".join("." + f for f in sorted(formats))
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


# -- compare -------------------------------------------------------------------------------
def _add_compare(sub) -> None:
    p = sub.add_parser(
        "compare",
        help="closed-loop comparison: actuators x controllers on one N/rev disturbance",
        description="Close the loop on the same N/rev hub disturbance with every actuator set "
        "(swashplate, servoflap, both) and controller (hhc: fixed-gain T-matrix HHC clipped to "
        "the limits; allocation: convex flap-limited allocation; lqg) and tabulate vibration "
        "reduction, peak blade deflection vs limit, convergence and limit violations, plus "
        "each actuator's authority (largest disturbance of this shape reduced by 90 % "
        "within the limits).",
    )
    p.add_argument(
        "--rotor",
        default="ch47-model",
        metavar="NAME|FILE",
        help="built-in rotor or rotor TOML file (default ch47-model)",
    )
    p.add_argument("--mu", type=float, default=0.2, help="advance ratio (default 0.2)")
    p.add_argument(
        "--disturbance",
        type=float,
        nargs=3,
        metavar=("CT", "CM", "CL"),
        default=None,
        help="N/rev hub disturbance amplitudes in g (default 0.05 0.02 0.02)",
    )
    p.add_argument(
        "--phase-deg",
        type=float,
        nargs="+",
        default=None,
        metavar="DEG",
        help="disturbance phase(s) [deg]: one for all three or CT CM CL (default 0)",
    )
    p.add_argument(
        "--revolutions",
        type=int,
        default=None,
        metavar="N",
        help="simulated revolutions (default 60)",
    )
    p.add_argument(
        "--controllers",
        nargs="+",
        default=None,
        metavar="NAME",
        help="subset of: hhc hhc-rls allocation lqg (default all)",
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
        help="servoflap span r1/R r2/R (default: the rotor file's)",
    )
    p.add_argument(
        "--servoflap-limit",
        type=float,
        default=5.0,
        metavar="DEG",
        help="servoflap blade-frame limit +-deg (default 5)",
    )
    p.add_argument(
        "--root-pitch-limit",
        type=float,
        default=3.0,
        metavar="DEG",
        help="root-pitch blade-frame limit +-deg (default 3)",
    )
    p.add_argument("--alpha", type=float, default=1.0, help="HHC relaxation factor (default 1)")
    p.add_argument("--json", action="store_true", help="print JSON instead of the table")
    p.add_argument("--plot", metavar="DIR", help="write vibration, deflection and harmonics plots")
    p.set_defaults(func=cmd_compare)


def _disturbance(args):
    from hhc.comparison import DEFAULT_DISTURBANCE
    from hhc.disturbance import HubDisturbance

    amp = DEFAULT_DISTURBANCE.amplitude if args.disturbance is None else tuple(args.disturbance)
    ph = DEFAULT_DISTURBANCE.phase_deg
    if args.phase_deg is not None:
        if len(args.phase_deg) == 1:
            ph = (args.phase_deg[0],) * 3
        elif len(args.phase_deg) == 3:
            ph = tuple(args.phase_deg)
        else:
            raise CompareCLIError(
                f"--phase-deg takes one phase (all components) or three (CT CM CL); "
                f"got {len(args.phase_deg)}"
            )
    return HubDisturbance(amplitude=amp, phase_deg=ph)


def _run_compare(args, *, json_out: bool, plot_dir):
    from hhc.comparison import ACTUATORS, CONTROLLERS, DEFAULT_REVOLUTIONS, compare, table

    result = compare(
        args.rotor,
        args.mu,
        disturbance=_disturbance(args),
        controllers=tuple(args.controllers or CONTROLLERS),
        actuators=tuple(args.actuators or ACTUATORS),
        revolutions=DEFAULT_REVOLUTIONS if args.revolutions is None else args.revolutions,
        servoflap_limit_deg=args.servoflap_limit,
        root_pitch_limit_deg=args.root_pitch_limit,
        flap_span=None if args.flap_span is None else tuple(args.flap_span),
        alpha=args.alpha,
        progress=_note,
    )
    if plot_dir is not None:
        from hhc.compare_plots import write_plots

        for path in write_plots(result, plot_dir).values():
            _note(f"wrote {path}")
    if json_out:
        _emit_json(result.as_dict())
    else:
        print(table(result))
    return result


@_guard
def cmd_compare(args) -> int:
    """``hhc compare``: print the comparison table (or JSON); optional plots."""
    _run_compare(args, json_out=args.json, plot_dir=args.plot)
    return 0


# -- demo ----------------------------------------------------------------------------------
def _add_demo(sub) -> None:
    p = sub.add_parser(
        "demo",
        help="the main job: compare actuators x controllers on the model CH-47, mu = 0.2",
        description="Closed-loop comparison on the built-in defaults (model CH-47, mu = 0.2, "
        "3/rev hub disturbance 0.05 g CT, 0.02 g CM and CL): prints the table and writes "
        "vibration.png, deflection.png, harmonics.png and compare.json to the output folder.",
    )
    p.add_argument(
        "--out", default=DEMO_OUT, metavar="DIR", help=f"output directory (default {DEMO_OUT}/)"
    )
    p.set_defaults(func=cmd_demo)


@_guard
def cmd_demo(args) -> int:
    """``hhc demo``: the comparison on defaults, table on stdout, plots and JSON in ``--out``."""
    from pathlib import Path

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    defaults = argparse.Namespace(
        rotor="ch47-model",
        mu=0.2,
        disturbance=None,
        phase_deg=None,
        revolutions=None,
        controllers=None,
        actuators=None,
        flap_span=None,
        servoflap_limit=5.0,
        root_pitch_limit=3.0,
        alpha=1.0,
    )
    result = _run_compare(defaults, json_out=False, plot_dir=out)
    path = out / "compare.json"
    path.write_text(json.dumps(result.as_dict(), indent=2, allow_nan=False) + "\n")
    _note(f"wrote {path}")
    return 0


# -- sweep ---------------------------------------------------------------------------------
def _add_sweep(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="parameter sweep of the closed loop (local processes or dask)",
        description="Run one closed loop per combination of the --param values (cartesian "
        "product) and tabulate the results.  Parameters: mu, flap_span (r1-r2), alpha, wz, wu, "
        "wdu, q_vib, r_u, ct_g, cm_g, cl_g, ct_phase_deg, cm_phase_deg, cl_phase_deg, "
        "phase_deg, scale, actuator, controller, revolutions, servoflap_limit_deg, "
        "root_pitch_limit_deg, alpha_d_deg, rotor.",
    )
    p.add_argument(
        "--param",
        nargs="+",
        action="append",
        required=True,
        metavar=("NAME", "VALUE"),
        help="a swept parameter and its values, e.g. --param mu 0 0.1 0.2 (repeatable)",
    )
    p.add_argument("--rotor", default=None, metavar="NAME|FILE", help="rotor (default ch47-model)")
    p.add_argument("--mu", type=float, default=None, help="advance ratio if not swept (0.2)")
    p.add_argument(
        "--controller",
        default=None,
        choices=("hhc", "allocation", "lqg"),
        help="controller if not swept (default allocation)",
    )
    p.add_argument(
        "--actuator",
        default=None,
        choices=("swashplate", "servoflap", "both"),
        help="actuator set if not swept (default servoflap)",
    )
    p.add_argument(
        "--revolutions",
        type=int,
        default=None,
        metavar="N",
        help="revolutions per case (default 60)",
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
        help="run the cases on the dask scheduler at ADDRESS (needs hhc[dask])",
    )
    p.add_argument("--json", default=None, metavar="FILE", help="write the rows as JSON")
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


@_guard
def cmd_sweep(args) -> int:
    """``hhc sweep``: run the grid, print the table; optional JSON, CSV and plot files."""
    from hhc.sweeps import sweep

    grid: dict[str, list] = {}
    for entry in args.param:
        name, *values = entry
        if not values:
            raise CompareCLIError(f"--param {name} needs at least one value")
        if name in grid:
            raise CompareCLIError(f"--param {name} given twice; list all its values once")
        grid[name] = values
    base = {}
    for key in ("rotor", "mu", "controller", "actuator", "revolutions"):
        v = getattr(args, key)
        if v is not None:
            if key in grid:
                raise CompareCLIError(f"{key} is both swept (--param) and fixed (--{key})")
            base[key] = v
    plot_path = _figure_path(args.plot) if args.plot else None
    result = sweep(
        base,
        grid,
        workers=args.workers,
        dask_address=args.dask,
        progress=not args.no_progress,
    )
    print(result.table())
    if args.json:
        _note(f"wrote {result.to_json(args.json)}")
    if args.csv:
        _note(f"wrote {result.to_csv(args.csv)}")
    if plot_path is not None:
        from hhc.compare_plots import sweep_plot

        h = sweep_plot(result, x=args.x, y=args.y)
        h.figure.savefig(plot_path, dpi=120)
        _note(f"wrote {plot_path}")
    return 0


def add_parser(subparsers) -> None:
    """Register ``compare``, ``demo`` and ``sweep`` on an argparse subparsers object."""
    _add_compare(subparsers)
    _add_demo(subparsers)
    _add_sweep(subparsers)


#: (name, command function) of the subcommands registered by :func:`add_parser`.
COMMANDS = (("compare", cmd_compare), ("demo", cmd_demo), ("sweep", cmd_sweep))

"""The loop-analysis command: ``margins`` (convergence margins of the HHC loop)."""

from __future__ import annotations

from hhc.cli._common import command, emit_json, note
from hhc.cli._output import figure_path, save_figure
from hhc.cli.study import add_plant_options, plant_values
from hhc.errors import InputError

__all__ = ["register"]


def _add_margins(sub) -> None:

    p = sub.add_parser(
        "margins",
        help="convergence margins of the HHC loop against T-matrix error",
        description="For the scenario's T-matrix HHC (default: the default study's) and each "
        "actuator set: the exact sampled-data loop radius of the controller as built on the "
        "simulated plant, the largest uniform phase error and the gain-error range of the "
        "model for which the loop still converges, and the worst-case radius over a declared "
        "set of model errors (uniform phase +-PHASE, gain x G1-G2, additive ||dT|| <= DELTA "
        "||T||).  --plot draws the radius over the phase x gain plane with the stability "
        "boundary and the declared set.",
    )
    p.add_argument(
        "scenario",
        nargs="?",
        default=None,
        metavar="SCENARIO.toml",
        help="scenario whose controller is analysed (default: the default study)",
    )
    p.add_argument(
        "--actuators",
        nargs="+",
        default=None,
        metavar="NAME",
        help="actuator sets: swashplate servoflap both (default: the scenario's)",
    )
    p.add_argument("--mu", type=float, default=None, help="flight.mu: advance ratio")
    p.add_argument(
        "--controller",
        default=None,
        metavar="NAME",
        help="controller.name: hhc, hhc-clipped, hhc-rls, hhc-kalman or allocation",
    )
    p.add_argument("--alpha", type=float, default=None, help="controller.alpha: relaxation")
    add_plant_options(p)
    p.add_argument(
        "--phase",
        type=float,
        default=40.0,
        metavar="DEG",
        help="declared uniform phase error +-DEG of the model (default 40)",
    )
    p.add_argument(
        "--gain",
        type=float,
        nargs=2,
        default=(0.9, 1.1),
        metavar=("G1", "G2"),
        help="declared gain-error interval of the model (default 0.9 1.1)",
    )
    p.add_argument(
        "--delta",
        type=float,
        default=0.0,
        help="declared additive error ||dT|| <= DELTA ||T|| (default 0)",
    )
    p.add_argument(
        "--uncertainty",
        choices=("uniform", "per-element", "norm"),
        default=None,
        help="also bound the loop radius over a declared set: 'uniform' (one phase +-PHASE and "
        "gain G1-G2 for the whole T), 'per-element' (each element of T its own phase within "
        "+-PHASE and gain within G1-G2) or 'norm' (T = T_hat (I + Delta), ||Delta|| <= DELTA): "
        "the worst radius found (a lower bound), a guaranteed radius (an upper bound valid for "
        "every model of the set) and the largest guaranteed phase error (default: the "
        "scenario's [controller.uncertainty], if it declares one)",
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of the table")
    p.add_argument(
        "--plot",
        metavar="DIR",
        default=None,
        help="write margins_<actuators>.png (radius maps) to DIR",
    )
    p.set_defaults(func=cmd_margins)


@command
def cmd_margins(args) -> int:
    """``hhc margins``."""
    from pathlib import Path

    from hhc.analysis.robustness import ModelUncertainty
    from hhc.analysis.uncertainty import (
        NormBoundedUncertainty,
        PerElementUncertainty,
        UncertaintySet,
        UniformUncertainty,
        uncertainty_set,
    )
    from hhc.studies.margins import margins, margins_table
    from hhc.studies.scenario import default_study, load_scenario

    unc = ModelUncertainty(args.phase, tuple(args.gain), args.delta)
    bounds: UncertaintySet | None = None
    if args.uncertainty == "uniform":
        bounds = UniformUncertainty(args.phase, tuple(args.gain))
    elif args.uncertainty == "per-element":
        bounds = PerElementUncertainty(args.phase, tuple(args.gain))
    elif args.uncertainty == "norm":
        if args.delta <= 0:
            raise InputError("--uncertainty norm needs --delta DELTA > 0 (the bound on ||Delta||)")
        bounds = NormBoundedUncertainty(args.delta)
    plot_dir = None
    if args.plot:
        plot_dir = Path(args.plot)
        if plot_dir.exists() and not plot_dir.is_dir():
            raise InputError(f"--plot {args.plot}: exists and is not a directory")
    base = default_study() if args.scenario is None else load_scenario(args.scenario)
    values = plant_values(args)
    for attr, key in (("mu", "flight.mu"), ("controller", "controller.name")):
        if getattr(args, attr) is not None:
            values[key] = getattr(args, attr)
    if args.alpha is not None:
        values["controller.alpha"] = args.alpha
    if values:
        base = base.with_values(values, source="command line")
    declared = base.controller.option("uncertainty")
    if bounds is None and declared is not None:  # the scenario's [controller.uncertainty]
        bounds = uncertainty_set(declared)
    res = margins(
        base,
        actuators=args.actuators,
        uncertainty=unc,
        with_map=plot_dir is not None,
        bounds=bounds,
        progress=note,
    )
    if plot_dir is not None:
        from hhc.plotting.loop import radius_map_plot

        plot_dir.mkdir(parents=True, exist_ok=True)
        for r in res.results:
            path = figure_path(str(plot_dir / f"margins_{r.actuators}.png"))
            title = f"{base.rotor}, mu = {base.flight.mu:g}, {r.actuators}, {base.controller.name}"
            save_figure(radius_map_plot(r.radius_map, uncertainty=unc, title=title), path)
    if args.json:
        emit_json(res.as_dict())
    else:
        print(margins_table(res))
    return 0


def register(sub) -> None:
    """Add the loop-analysis commands to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subparsers object of the ``hhc`` parser (``add_subparsers()``).
    """
    _add_margins(sub)

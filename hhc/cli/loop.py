"""The loop-analysis command: ``margins`` (convergence margins of the HHC loop)."""

from __future__ import annotations

from hhc.cli._common import command, emit_json, note
from hhc.cli._output import Outputs
from hhc.cli.study import add_plant_options, scenario_values
from hhc.errors import InputError

__all__ = ["COMMANDS"]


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
    p.add_argument(
        "--subdivide",
        action="store_true",
        help="where one certificate leaves the guaranteed radius over the declared set "
        "undecided (infinite, or more than 10 %% above the worst found), split the set into "
        "boxes of phase x gain, worst first, until decided or --max-leaves (slower: up to a "
        "minute per undecided actuator set)",
    )
    p.add_argument(
        "--max-leaves",
        type=int,
        default=64,
        metavar="N",
        help="--subdivide: largest number of boxes (default 64)",
    )
    p.add_argument(
        "--design",
        action="store_true",
        help="also choose alpha, the relative control weight and the settle time that maximise "
        "the guaranteed phase tolerance over the declared per-element or uniform set (default "
        "per-element +-20 deg x 0.9-1.1) at the speed --max-radius, for each actuator set, and "
        "compare with the defaults",
    )
    p.add_argument(
        "--max-radius",
        type=float,
        default=0.7,
        metavar="R",
        help="--design: largest nominal loop radius per revolution allowed (default 0.7)",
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

    if args.max_leaves < 1:
        raise InputError(f"--max-leaves must be an integer >= 1 (boxes); got {args.max_leaves}")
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
    out = Outputs(args, {"scenario": args.scenario})
    plot_dir = out.folder(args.plot, "--plot") if args.plot else None  # before the work
    base = default_study() if args.scenario is None else load_scenario(args.scenario)
    values = scenario_values(args)  # --mu, --controller, --alpha, --plant, --design-model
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
        subdivide=args.subdivide,
        max_leaves=args.max_leaves,
        progress=note,
    )
    if plot_dir is not None:
        from hhc.plotting.loop import radius_map_plot

        for r in res.results:
            title = f"{base.rotor}, mu = {base.flight.mu:g}, {r.actuators}, {base.controller.name}"
            handle = radius_map_plot(r.radius_map, uncertainty=unc, title=title)
            out.figure(handle, plot_dir / f"margins_{r.actuators}.png")
        out.finish()
    designs = _set_designs(base, res, bounds, args.max_radius) if args.design else None
    if args.json:
        emit_json(res.as_dict() | ({} if designs is None else {"design_for_set": designs}))
    else:
        print(margins_table(res))
        for act, d in (designs or {}).items():
            best = d["design"]
            print(
                f"{act}: robust design alpha {best['alpha']:g}, wu {best['wu']:g}, settle "
                f"{best['settle_revs']} rev: guaranteed phase tolerance "
                f"{d['phase_tolerance_deg']:.1f} deg at radius {d['radius_per_rev']:.3f}/rev "
                f"(defaults: {d['default_phase_tolerance_deg']:.1f} deg at "
                f"{d['default_radius_per_rev']:.3f}/rev)"
            )
    return 0


def _set_designs(base, res, bounds, max_radius: float) -> dict:
    """``--design``: :func:`hhc.analysis.uncertainty.design_for_set` per actuator set."""
    from hhc.analysis.uncertainty import (
        PerElementUncertainty,
        UniformUncertainty,
        design_for_set,
    )
    from hhc.studies.scenario import plant_of

    uset = (
        bounds
        if isinstance(bounds, PerElementUncertainty | UniformUncertainty)
        else PerElementUncertainty(20.0, (0.9, 1.1))
    )
    out = {}
    for r in res.results:
        s = (
            base.with_values({"actuators.use": r.actuators})
            if r.actuators != base.actuators
            else base
        )
        _, dp = plant_of(s)
        note(f"{r.actuators}: designing against {uset.as_dict()}")
        out[r.actuators] = design_for_set(dp, uset, max_radius_per_rev=max_radius).as_dict()
    return out


#: the functions that add the loop-analysis commands to the ``hhc`` parser's subparsers
COMMANDS = (_add_margins,)

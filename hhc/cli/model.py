"""The model commands: ``modes``, ``authority``, ``bode``, ``lti-error``, ``calibrate`` and
``model-tour``."""

from __future__ import annotations

from hhc import defaults
from hhc.cli._common import (
    add_aero,
    add_flight,
    add_inflow_forcing,
    add_rotor,
    aero_changes,
    command,
    emit_json,
    note,
)
from hhc.cli._output import Outputs, figure_path
from hhc.errors import CalibrationError, InputError

__all__ = ["COMMANDS"]

TOUR_ROTOR = "ch47-model"
TOUR_MUS = (0.0, 0.2, 0.4)
TOUR_SPANS = ((0.4, 0.6), (0.6, 0.8), (0.8, 1.0))
#: the files model-tour writes (names of its own: no other command writes them)
TOUR_FILES = ("tour_bode_root_pitch.png", "tour_bode_servoflap.png", "tour_modes.png")


# -- modes ---------------------------------------------------------------------------------
def _add_modes(sub) -> None:

    p = sub.add_parser(
        "modes",
        help="rotating in-vacuo blade modes",
        description="Rotating in-vacuo blade modes: frequency per rev, kind (rigid-flap, "
        "flap, torsion) and node positions r/R.",
    )
    add_rotor(p)
    p.add_argument(
        "--n-modes",
        type=int,
        default=defaults.N_MODES,
        help=f"number of modes ({defaults.N_MODES})",
    )
    p.add_argument(
        "--elements",
        type=int,
        default=defaults.N_ELEMENTS,
        help=f"finite elements along the blade (at least; default {defaults.N_ELEMENTS})",
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--plot", metavar="FILE.png", help="write a mode-shape plot")
    p.set_defaults(func=cmd_modes)


@command
def cmd_modes(args) -> int:
    """``hhc modes``."""
    from hhc.analysis.modes import modes_table
    from hhc.models import blade_modes, load_rotor, nondimensional

    out = Outputs(args, {"rotor": args.rotor})
    path = out.file(figure_path(args.plot), "--plot") if args.plot else None
    props = load_rotor(args.rotor)
    modes = blade_modes(nondimensional(props), n_modes=args.n_modes, n_elements=args.elements)
    if args.json:
        emit_json({"rotor": props.summary(), "modes": modes.table()})
    else:
        print(modes_table(modes, props.summary()))
    if path is not None:
        from hhc.plotting.model import mode_shape_plot

        out.figure(mode_shape_plot(modes, props.name), path)
    out.finish()
    return 0


# -- lti-error -----------------------------------------------------------------------------
def _add_lti_error(sub) -> None:
    p = sub.add_parser(
        "lti-error",
        help="error of the constant-coefficient (LTI) model against the periodic rotor",
        description="Compares the N/rev T-matrix of the thesis's LTI model with that of the "
        "blade-by-blade linear time-periodic rotor it approximates (harmonic balance), for "
        "each advance ratio: relative T difference, per output row, the worst channel, and "
        "the C_T magnitude/phase errors for collective root pitch and servoflap, and the "
        "convergence (spectral radius) of an HHC designed on the LTI model when it runs on "
        "the periodic rotor.",
    )
    add_rotor(p)
    p.add_argument(
        "--mu",
        type=float,
        nargs="+",
        default=[0.0, 0.1, 0.2, 0.3, 0.4],
        help="advance ratios (default 0 0.1 0.2 0.3 0.4)",
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=cmd_lti_error)


@command
def cmd_lti_error(args) -> int:
    """``hhc lti-error``."""
    from hhc.analysis.lti_error import lti_error_report, lti_error_table

    rows = lti_error_report(args.rotor, args.mu)
    if args.json:
        emit_json({"rotor": args.rotor, "cases": rows})
    else:
        print(lti_error_table(rows, args.rotor))
    return 0


# -- calibrate -----------------------------------------------------------------------------
def _add_calibrate(sub) -> None:
    p = sub.add_parser(
        "calibrate",
        help="fit a rotor's blade properties to frequency, Lock-number and response targets",
        description="Calibrates a rotor's blade property tables to the targets of a calibration "
        "config (TOML; models/data/ch47-model.calibration.toml is the shipped model CH-47's): "
        "bounded least squares on log-ratios from several starts, with a report of the "
        "residuals, which parameter combinations the targets determine, correlations and, "
        "with --ensemble, the spread of the config's forward-flight predictions over blades "
        "that all meet the targets.  Exit 1 (report still printed, no file written) when the "
        "fit misses a target.",
    )
    p.add_argument("config", metavar="CONFIG.toml", help="calibration config")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("-o", "--output", metavar="ROTOR.toml", help="write the calibrated rotor file")
    p.add_argument(
        "--ensemble",
        type=int,
        default=0,
        metavar="K",
        help="also fit K blades from random prior centres that meet the targets (default 0)",
    )
    p.set_defaults(func=cmd_calibrate)


@command
def cmd_calibrate(args) -> int:
    """``hhc calibrate``."""
    from hhc.models.calibrate import calibrate

    if args.ensemble < 0:
        raise InputError(f"--ensemble must be >= 0; got {args.ensemble}")
    if args.output and not args.output.endswith(".toml"):
        raise InputError(f"--output {args.output}: a rotor file ends in .toml")
    out = Outputs(args, {"config": args.config})
    if args.output:
        out.file(args.output, "--output")

    def show(result) -> None:
        if args.json:
            emit_json(result.as_dict())
        else:
            print(result.text())

    try:
        result = calibrate(args.config, ensemble=args.ensemble, progress=note)
    except CalibrationError as exc:
        if exc.result is not None:
            show(exc.result)
        raise
    show(result)
    if args.output:
        out.write_with(args.output, result.write_rotor)
    out.finish()
    return 0


# -- authority -----------------------------------------------------------------------------
def _add_authority(sub) -> None:
    p = sub.add_parser(
        "authority",
        help="thrust authority of root pitch and servoflap at N/rev",
        description="Thrust authority: (C_T/sigma) per degree of collective root pitch and "
        "servoflap at omega = H Omega (magnitude, phase) and the degrees needed for 0.1 g "
        "(Delta C_T/sigma = 0.1 x nominal), and what those degrees cost the actuators per "
        "blade in hover (mu = 0, whole harmonic): servoflap hinge moment and power, the "
        "centrifugal load at the flap, pitch-link moment and power (null with a note "
        "elsewhere). With --sweep: every (mu, flap span) pair. With "
        "--map: the servoflap authority over flap centre x the --mu values at a fixed flap "
        "length, root pitch beside it, the hover loads per flap centre (--plot FILE.png "
        "draws the map). With --aero unsteady: also the authority of every case beside the "
        "quasi-steady one, with the gain ratio and the phase change (Table 4.1: --mu 0 0.2 0.4 "
        "--sweep and the flap spans 0.4 0.6, 0.6 0.8, 0.8 1.0).",
    )
    add_rotor(p)
    add_flight(p, mu_required=True)
    add_aero(p)
    add_inflow_forcing(p)
    p.add_argument(
        "--harmonic",
        type=float,
        default=None,
        metavar="H",
        help="frequency omega/Omega [per rev] (default: N blades; 0 = static)",
    )
    p.add_argument("--sweep", action="store_true", help="tabulate all mu x flap-span cases")
    p.add_argument(
        "--map",
        action="store_true",
        help="map over flap centre (every 0.025 R along the blade) x the --mu values",
    )
    p.add_argument(
        "--flap-length",
        type=float,
        default=None,
        metavar="L",
        help="flap length r2/R - r1/R of the --map (default 0.2)",
    )
    p.add_argument("--plot", metavar="FILE.png", help="with --map: write the authority map")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.set_defaults(func=cmd_authority)


@command
def cmd_authority(args) -> int:
    """``hhc authority``."""
    from hhc.analysis.aero_effect import authority_change, authority_change_table
    from hhc.analysis.thrust import authority_table, thrust_authority, thrust_authority_sweep
    from hhc.models import rotor_structure

    spans = args.flap_span
    if args.map:
        return _authority_map(args)
    if args.plot or args.flap_length is not None:
        raise InputError("--plot and --flap-length go with --map")
    if not args.sweep and (len(args.mu) > 1 or (spans is not None and len(spans) > 1)):
        raise InputError("several --mu values or --flap-span options need --sweep")
    changes = aero_changes(args)
    st = rotor_structure(args.rotor).with_aerodynamics(**changes)
    # the unsteady model beside the quasi-steady one (Table 4.1 with the phase change)
    compare = st.aerodynamics.unsteady and "model" in changes
    extra: dict = {"aerodynamics": st.aerodynamics.as_dict()} if changes else {}
    kw = {"alpha_deg": args.alpha_deg, "harmonic": args.harmonic}
    if compare:
        mus, cases = args.mu if args.sweep else args.mu[:1], spans if args.sweep else None
        if not args.sweep and spans is not None:
            cases = spans[:1]
        diff = authority_change(st, mus, cases, **kw)
        extra["aero_change"] = [d.as_dict() for d in diff]
    if args.sweep:
        results = thrust_authority_sweep(st, args.mu, spans, **kw)
        if args.json:
            emit_json(
                {"rotor": st.props.summary(), "cases": [r.as_dict() for r in results]} | extra
            )
        else:
            print(authority_table(results))
            if compare:
                print()
                print(authority_change_table(diff))
        return 0
    result = thrust_authority(
        st,
        args.mu[0],
        alpha_deg=args.alpha_deg,
        flap_span=None if spans is None else spans[0],
        harmonic=args.harmonic,
    )
    if args.json:
        emit_json(result.as_dict() | extra)
    else:
        print(authority_table([result]))
        if compare:
            print()
            print(authority_change_table(diff))
    return 0


def _authority_map(args) -> int:
    """``hhc authority --map``."""
    from hhc.analysis.thrust import MAP_FLAP_LENGTH, authority_map, authority_map_table
    from hhc.models import rotor_structure

    if args.sweep or args.flap_span:
        raise InputError("--map takes neither --sweep nor --flap-span (it sweeps the centre)")
    out = Outputs(args, {"rotor": args.rotor})
    path = out.file(figure_path(args.plot), "--plot") if args.plot else None
    changes = aero_changes(args)
    amap = authority_map(
        rotor_structure(args.rotor).with_aerodynamics(**changes) if changes else args.rotor,
        mus=args.mu,
        flap_length=MAP_FLAP_LENGTH if args.flap_length is None else args.flap_length,
        harmonic=args.harmonic,
        alpha_deg=args.alpha_deg,
    )
    if args.json:
        emit_json(amap.as_dict())
    else:
        print(authority_map_table(amap))
    if path is not None:
        from hhc.plotting.model import authority_map_plot

        out.figure(authority_map_plot(amap), path)
        out.finish()
    return 0


# -- bode ----------------------------------------------------------------------------------
def _add_bode(sub) -> None:
    p = sub.add_parser(
        "bode",
        help="Bode plot of C_T/sigma per degree of root pitch or servoflap",
        description="Frequency response (C_T/sigma) per degree of collective root pitch or "
        "servoflap, one curve per (mu, flap span) case, omega/Omega = 0.1..20.",
    )
    add_rotor(p)
    p.add_argument(
        "--input",
        choices=("root-pitch", "servoflap"),
        default="root-pitch",
        help="collective input (default root-pitch)",
    )
    add_flight(p, mu_required=False)
    add_aero(p)
    add_inflow_forcing(p)
    p.add_argument("-o", "--output", metavar="FILE.png", help="write the Bode plot")
    p.add_argument("--json", action="store_true", help="print the response data as JSON")
    p.set_defaults(func=cmd_bode)


@command
def cmd_bode(args) -> int:
    """``hhc bode``."""
    from hhc.analysis.thrust import bode_data, bode_summary
    from hhc.models import rotor_structure

    if not args.output and not args.json:
        raise InputError("nothing to do: give -o FILE.png to write the plot and/or --json")
    out = Outputs(args, {"rotor": args.rotor})
    path = out.file(figure_path(args.output), "--output") if args.output else None
    changes = aero_changes(args)
    data = bode_data(
        rotor_structure(args.rotor).with_aerodynamics(**changes) if changes else args.rotor,
        input=args.input,
        mus=args.mu,
        flap_spans=args.flap_span,
        alpha_deg=args.alpha_deg,
    )
    if path is not None:
        from hhc.plotting.model import bode_plot

        out.figure(bode_plot(data), path)
    out.finish()
    if args.json:
        res = data.as_dict()
        res["plot"] = None if path is None else str(path)
        if changes:
            res["aerodynamics"] = changes
        emit_json(res)
    else:
        print(bode_summary(data))
    return 0


# -- model tour ----------------------------------------------------------------------------
def _add_model_tour(sub) -> None:
    p = sub.add_parser(
        "model-tour",
        help="model tour on the model CH-47: modes, authority table, Bode plots",
        description=f"Blade modes and the {TOUR_ROTOR} thrust-authority table at 3/rev for "
        "mu = 0, 0.2, 0.4 x flap spans 0.4-0.6, 0.6-0.8, 0.8-1.0; writes "
        + ", ".join(TOUR_FILES)
        + " and manifest.json.",
    )
    p.add_argument("--out", default="out", metavar="DIR", help="output directory (default out/)")
    p.set_defaults(func=cmd_model_tour)


@command
def cmd_model_tour(args) -> int:
    """``hhc model-tour``."""
    from hhc.analysis.modes import modes_table
    from hhc.analysis.thrust import authority_table, bode_data, thrust_authority_sweep
    from hhc.models import rotor_structure
    from hhc.plotting.model import bode_plot, mode_shape_plot

    outputs = Outputs(args, {"rotor": TOUR_ROTOR})
    out = outputs.folder(args.out, "--out")
    note(f"{TOUR_ROTOR}: blade modes and rotor integrals ...")
    st = rotor_structure(TOUR_ROTOR)
    print(modes_table(st.modes, st.props.summary()))
    print()
    print(authority_table(thrust_authority_sweep(st, TOUR_MUS, TOUR_SPANS)))
    for name, inp in ((TOUR_FILES[0], "root-pitch"), (TOUR_FILES[1], "servoflap")):
        outputs.figure(bode_plot(bode_data(st, input=inp, mus=TOUR_MUS)), out / name)
    outputs.figure(mode_shape_plot(st.modes, st.props.name), out / TOUR_FILES[2])
    outputs.finish()
    return 0


#: the functions that add the model commands to the ``hhc`` parser's subparsers
COMMANDS = (_add_modes, _add_authority, _add_bode, _add_lti_error, _add_calibrate, _add_model_tour)

"""The ``hhc`` command line.

Each subcommand is a pair of functions, ``_add_<name>(subparsers)`` declaring its arguments and
``cmd_<name>(args) -> int`` running it, registered in :data:`COMMANDS`; adding a command
(``run``, ``compare``, ``sweep``) means adding that pair and one registry entry.

Startup is kept fast (``hhc --help`` must not pay for numpy, scipy or matplotlib): only
argparse, sys and json are imported here; each command imports what it needs.

Results go to stdout, progress and notes to stderr.  User errors (a bad rotor file, an
out-of-range argument, a missing file) print ``hhc: error: <message>`` and exit with code 2;
a model that cannot be built (:class:`hhc.models.ModelError`) exits with code 1.
"""

from __future__ import annotations

import argparse
import json
import sys

PROG = "hhc"
USER_ERROR = 2
MODEL_ERROR = 1

DEMO_ROTOR = "ch47-model"
DEMO_MUS = (0.0, 0.2, 0.4)
DEMO_SPANS = ((0.4, 0.6), (0.6, 0.8), (0.8, 1.0))


class CLIError(ValueError):
    """An invalid combination of command-line arguments."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors read ``hhc: error: ...`` for every subcommand."""

    def error(self, message: str):
        self.print_usage(sys.stderr)
        self.exit(USER_ERROR, f"{PROG}: error: {message}\n")


def _note(message: str) -> None:
    print(message, file=sys.stderr)


def _emit_json(data) -> None:
    print(json.dumps(data, indent=2, allow_nan=False))


def _add_rotor(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--rotor",
        required=True,
        metavar="NAME|FILE",
        help="built-in rotor (ch47-model, h34) or a rotor TOML file",
    )


def _add_flight(p: argparse.ArgumentParser, *, mu_required: bool) -> None:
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


def _output_path(name: str):
    """Validate a figure path (supported extension) and create its directory."""
    from pathlib import Path

    from matplotlib.figure import Figure

    path = Path(name)
    formats = Figure().canvas.get_supported_filetypes()
    ext = path.suffix.lstrip(".").lower()
    if ext not in formats:
        raise CLIError(
            f"cannot write {name!r}: give a figure file ending in one of "
            f"{', '.join('.' + f for f in sorted(formats))}"
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _save(handle, path) -> None:
    handle.figure.savefig(path, dpi=120)
    _note(f"wrote {path}")


# -- text tables ---------------------------------------------------------------------------
def _fmt_rotor(summary: dict) -> str:
    return (
        f"{summary['name']}: N = {summary['blades']}, sigma = {summary['solidity']:.4f}, "
        f"a = {summary['lift_slope']:g}/rad, gamma = {summary['lock_number']:.2f}, "
        f"C_T/sigma = {summary['ct_sigma']:g}"
    )


def modes_table(modes, summary: dict) -> str:
    """The readable modes table printed by ``hhc modes``."""
    n_el = modes.fe.mesh.n_elements
    lines = [
        _fmt_rotor(summary),
        f"rotating in-vacuo blade modes ({modes.n_modes} modes, {n_el} finite elements)",
        f"{'#':>3}  {'freq [/rev]':>11}  {'kind':<10}  {'mode':<10}  nodes r/R",
    ]
    for row in modes.table():
        nodes = ", ".join(f"{r:.3f}" for r in row["nodes_r"]) or "-"
        lines.append(
            f"{row['index']:>3}  {row['frequency_per_rev']:>11.4f}  {row['kind']:<10}  "
            f"{row['label']:<10}  {nodes}"
        )
    return "\n".join(lines)


def authority_table(results) -> str:
    """The readable authority table printed by ``hhc authority`` and ``hhc demo``."""
    from .authority import span_label

    first = results[0]
    h = first.harmonic
    head = [
        _fmt_rotor(first.rotor),
        f"C_T/sigma per degree of collective input at omega = {h:g} Omega"
        + (" (static)" if h == 0 else f" ({h:g}/rev)")
        + f"; 0.1 g = Delta C_T/sigma {0.1 * first.ct_sigma:g}",
        f"{'mu':>5} {'alpha_d':>7} {'flap':>8} | {'|G_theta|':>10} {'phase':>7} | "
        f"{'|G_eta|':>10} {'phase':>7} | {'theta_0 0.1g':>12} {'eta_0 0.1g':>12}",
        f"{'':>5} {'[deg]':>7} {'r/R':>8} | {'[1/deg]':>10} {'[deg]':>7} | "
        f"{'[1/deg]':>10} {'[deg]':>7} | {'[deg]':>12} {'[deg]':>12}",
    ]
    rows = []
    for r in results:
        rows.append(
            f"{r.mu:>5.2f} {r.alpha_d_deg:>7.1f} {span_label(r.flap_span):>8} | "
            f"{r.root_pitch_per_deg:>10.6f} {r.root_pitch_phase_deg:>7.1f} | "
            f"{r.servoflap_per_deg:>10.6f} {r.servoflap_phase_deg:>7.1f} | "
            f"{r.root_pitch_deg_for_0p1g:>12.3f} {r.servoflap_deg_for_0p1g:>12.3f}"
        )
    return "\n".join(head + rows)


def bode_summary(data) -> str:
    """Per-case peak and low-frequency magnitude of a :class:`BodeData` (text)."""
    import numpy as np

    w, mag = data.omega_per_rev, data.magnitude
    lines = [
        _fmt_rotor(data.rotor),
        f"(C_T/sigma)/{data.input_name} per degree, omega/Omega = {w[0]:.3g}..{w[-1]:.3g} "
        f"({w.size} points)",
        f"{'case':<28} {'|G| at w_min':>12} {'peak |G|':>10} {'at w/Omega':>10}",
    ]
    for i, label in enumerate(data.labels):
        k = int(np.argmax(mag[i]))
        lines.append(f"{label:<28} {mag[i, 0]:>12.6f} {mag[i, k]:>10.6f} {w[k]:>10.3f}")
    return "\n".join(lines)


# -- modes ---------------------------------------------------------------------------------
def _add_modes(sub) -> None:
    p = sub.add_parser(
        "modes",
        help="rotating in-vacuo blade modes",
        description="Rotating in-vacuo blade modes: frequency per rev, kind (rigid-flap, "
        "flap, torsion) and node positions r/R.",
    )
    _add_rotor(p)
    p.add_argument("--n-modes", type=int, default=9, help="number of modes (default 9)")
    p.add_argument(
        "--elements",
        type=int,
        default=40,
        help="finite elements along the blade (at least; default 40)",
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--plot", metavar="FILE.png", help="write a mode-shape plot")


def cmd_modes(args) -> int:
    from .models import blade_modes, load_rotor, nondimensional

    path = _output_path(args.plot) if args.plot else None
    props = load_rotor(args.rotor)
    modes = blade_modes(nondimensional(props), n_modes=args.n_modes, n_elements=args.elements)
    if args.json:
        _emit_json({"rotor": props.summary(), "modes": modes.table()})
    else:
        print(modes_table(modes, props.summary()))
    if path is not None:
        from .plots import mode_shape_plot

        _save(mode_shape_plot(modes, props.name), path)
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
    _add_rotor(p)
    p.add_argument(
        "--mu",
        type=float,
        nargs="+",
        default=[0.0, 0.1, 0.2, 0.3, 0.4],
        help="advance ratios (default 0 0.1 0.2 0.3 0.4)",
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _lti_hhc_radius(structure, mu: float) -> dict:
    """Spectral radius of a fixed-gain HHC designed on the LTI T (alpha = 1, Wz = I in g units,
    Wu = 0) applied to the periodic rotor, per actuator: < 1 means an LTI-based HHC still
    converges on the time-periodic rotor (the quasi-static update map, Johnson 1982)."""
    import numpy as np

    from .controllers.hhc import HHCWeights, update_map
    from .harmonics import tmatrix_from_response
    from .models import FlightCondition, build_model
    from .models.periodic import periodic_tmatrix

    flight = FlightCondition(float(mu))
    model = build_model(structure, flight)
    n = structure.props.blades
    T_lti = tmatrix_from_response(model.frequency_response([float(n)])[0][:3])
    T_per = periodic_tmatrix(structure, flight)
    e = structure.props.hinge_offset
    g = np.repeat([1.0, e, e], 2)  # common row scaling of the g units (C_T0 cancels)
    T_lti, T_per = T_lti / g[:, None], T_per / g[:, None]
    out = {}
    for name, cols in (("swashplate", slice(0, 6)), ("servoflap", slice(6, 12))):
        _, rho = update_map(T_per[:, cols], T_lti[:, cols], HHCWeights(1.0, 0.0, 0.0), 1.0)
        out[name] = float(rho)
    return out


def cmd_lti_error(args) -> int:
    from .models import rotor_structure
    from .models.periodic import lti_error

    st = rotor_structure(args.rotor)
    rows = lti_error(st, args.mu)
    for r in rows:
        r["hhc_spectral_radius"] = _lti_hhc_radius(st, r["mu"])
    if args.json:
        _emit_json({"rotor": args.rotor, "cases": rows})
        return 0
    head = (
        f"{'mu':>5} {'rel T diff':>10} {'CT row':>8} {'CM row':>8} {'CL row':>8}  "
        f"{'CT/th0 %':>8} {'deg':>6}  {'CT/eta0 %':>9} {'deg':>6}  {'rho sw':>6} {'rho fl':>6}"
        "  worst channel"
    )
    print(f"LTI (constant-coefficient MBC) vs periodic rotor, {args.rotor}, N/rev")
    print(head)
    for r in rows:
        rr = r["row_rel"]
        print(
            f"{r['mu']:5.2f} {r['rel_frobenius']:10.2e} {rr['CT']:8.2e} {rr['CM']:8.2e} "
            f"{rr['CL']:8.2e}  {r['ct_theta0_mag_pct']:8.3f} {r['ct_theta0_phase_deg']:6.2f}  "
            f"{r['ct_eta0_mag_pct']:9.3f} {r['ct_eta0_phase_deg']:6.2f}  "
            f"{r['hhc_spectral_radius']['swashplate']:6.3f} "
            f"{r['hhc_spectral_radius']['servoflap']:6.3f}  "
            f"{r['worst_channel']} {100 * r['worst_channel_rel']:.1f} %"
        )
    print(
        "rho: spectral radius of a fixed-gain HHC (alpha = 1) designed on the LTI T and run on "
        "the periodic rotor, swashplate / servoflap (< 1: converges)"
    )
    return 0


# -- authority -----------------------------------------------------------------------------
def _add_authority(sub) -> None:
    p = sub.add_parser(
        "authority",
        help="thrust authority of root pitch and servoflap at N/rev",
        description="(C_T/sigma) per degree of collective root pitch and servoflap at "
        "omega = H Omega (magnitude, phase) and the degrees needed for 0.1 g "
        "(Delta C_T/sigma = 0.1 x nominal). With --sweep: every (mu, flap span) pair.",
    )
    _add_rotor(p)
    _add_flight(p, mu_required=True)
    p.add_argument(
        "--harmonic",
        type=float,
        default=None,
        metavar="H",
        help="frequency omega/Omega [per rev] (default: N blades; 0 = static)",
    )
    p.add_argument("--sweep", action="store_true", help="tabulate all mu x flap-span cases")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


def cmd_authority(args) -> int:
    from .authority import authority, authority_sweep
    from .models import rotor_structure

    spans = args.flap_span
    if not args.sweep and (len(args.mu) > 1 or (spans is not None and len(spans) > 1)):
        raise CLIError("several --mu values or --flap-span options need --sweep")
    st = rotor_structure(args.rotor)
    if args.sweep:
        results = authority_sweep(
            st, args.mu, spans, alpha_deg=args.alpha_deg, harmonic=args.harmonic
        )
        if args.json:
            _emit_json({"rotor": st.props.summary(), "cases": [r.as_dict() for r in results]})
        else:
            print(authority_table(results))
        return 0
    result = authority(
        st,
        args.mu[0],
        alpha_deg=args.alpha_deg,
        flap_span=None if spans is None else spans[0],
        harmonic=args.harmonic,
    )
    if args.json:
        _emit_json(result.as_dict())
    else:
        print(authority_table([result]))
    return 0


# -- bode ----------------------------------------------------------------------------------
def _add_bode(sub) -> None:
    p = sub.add_parser(
        "bode",
        help="Bode plot of C_T/sigma per degree of root pitch or servoflap",
        description="Frequency response (C_T/sigma) per degree of collective root pitch or "
        "servoflap, one curve per (mu, flap span) case, omega/Omega = 0.1..20.",
    )
    _add_rotor(p)
    p.add_argument(
        "--input",
        choices=("root-pitch", "servoflap"),
        default="root-pitch",
        help="collective input (default root-pitch)",
    )
    _add_flight(p, mu_required=False)
    p.add_argument("-o", "--output", metavar="FILE.png", help="write the Bode plot")
    p.add_argument("--json", action="store_true", help="print the response data as JSON")


def cmd_bode(args) -> int:
    if not args.output and not args.json:
        raise CLIError("nothing to do: give -o FILE.png to write the plot and/or --json")
    from .authority import bode_data

    path = _output_path(args.output) if args.output else None
    data = bode_data(
        args.rotor,
        input=args.input,
        mus=args.mu,
        flap_spans=args.flap_span,
        alpha_deg=args.alpha_deg,
    )
    if path is not None:
        from .plots import bode_plot

        _save(bode_plot(data), path)
    if args.json:
        out = data.as_dict()
        out["plot"] = None if path is None else str(path)
        _emit_json(out)
    else:
        print(bode_summary(data))
    return 0


# -- demo ----------------------------------------------------------------------------------
def _add_demo(sub) -> None:
    p = sub.add_parser(
        "model-tour",
        help="model tour on the model CH-47: modes, authority table, Bode plots",
        description=f"Blade modes and the {DEMO_ROTOR} authority table at 3/rev for "
        "mu = 0, 0.2, 0.4 x flap spans 0.4-0.6, 0.6-0.8, 0.8-1.0; writes bode_root_pitch.png, "
        "bode_servoflap.png and modes.png.",
    )
    p.add_argument("--out", default="out", metavar="DIR", help="output directory (default out/)")


def cmd_demo(args) -> int:
    from pathlib import Path

    from .authority import authority_sweep, bode_data
    from .models import rotor_structure
    from .plots import bode_plot, mode_shape_plot

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    _note(f"{DEMO_ROTOR}: blade modes and rotor integrals ...")
    st = rotor_structure(DEMO_ROTOR)
    summary = st.props.summary()
    print(modes_table(st.modes, summary))
    print()
    print(authority_table(authority_sweep(st, DEMO_MUS, DEMO_SPANS)))
    for name, inp in (("bode_root_pitch.png", "root-pitch"), ("bode_servoflap.png", "servoflap")):
        _save(bode_plot(bode_data(st, input=inp, mus=DEMO_MUS)), out / name)
    _save(mode_shape_plot(st.modes, st.props.name), out / "modes.png")
    return 0


#: (name, add-subparser function, command function); the order is the help order.
from . import cli_compare, cli_run  # noqa: E402  (argparse-only at import time)

COMMANDS = (
    ("modes", _add_modes, cmd_modes),
    ("authority", _add_authority, cmd_authority),
    ("bode", _add_bode, cmd_bode),
    ("lti-error", _add_lti_error, cmd_lti_error),
    ("run", cli_run.add_parser, cli_run.cmd_run),
    ("model-tour", _add_demo, cmd_demo),
)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description="Higher-harmonic control toolbox: servoflap rotor model, authority, Bode "
        "plots, closed-loop scenarios, actuator comparison and sweeps. Run "
        "'hhc COMMAND --help' for a command's options.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, add, run in COMMANDS:
        add(sub)
        sub.choices[name].set_defaults(func=run)
    cli_compare.add_parser(sub)  # compare, demo (the main job) and sweep
    return parser


def _is_user_error(exc: BaseException) -> bool:
    """ValueErrors raised by our own packages (RotorInputError, HarmonicsError, CLIError)."""
    if not isinstance(exc, ValueError):
        return False
    return any(
        cls.__module__.split(".")[0] in {"hhc", "models", "controllers"}
        for cls in type(exc).__mro__
        if issubclass(cls, ValueError) and cls is not ValueError
    )


def _os_message(exc: OSError) -> str:
    if exc.filename is not None and exc.strerror:
        return f"{exc.strerror}: {exc.filename}"
    return str(exc)


def main(argv: list[str] | None = None) -> int:
    """Run the ``hhc`` command line; returns the exit code (0 ok, 2 user error)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or an argument error (2, already reported)
        return exc.code if isinstance(exc.code, int) else USER_ERROR
    try:
        return args.func(args)
    except OSError as exc:
        print(f"{PROG}: error: {_os_message(exc)}", file=sys.stderr)
        return USER_ERROR
    except Exception as exc:
        if _is_user_error(exc):
            print(f"{PROG}: error: {exc}", file=sys.stderr)
            return USER_ERROR
        from .models.errors import ModelError

        if isinstance(exc, ModelError):
            print(f"{PROG}: error: model could not be built: {exc}", file=sys.stderr)
            return MODEL_ERROR
        raise


if __name__ == "__main__":
    sys.exit(main())

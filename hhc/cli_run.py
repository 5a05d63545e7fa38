"""The ``hhc run SCENARIO.toml`` command: simulate a scenario file and summarise it.

:func:`add_parser` registers the subcommand on an argparse ``subparsers`` object and
:func:`cmd_run` runs it (the pair that :mod:`hhc.cli` registers).  Only argparse, json and sys
are imported at module level; numpy, the models and matplotlib are imported when the command
runs.  Results go to stdout, progress to stderr; a user error (a bad scenario, an unwritable
plot directory) prints ``hhc: error: <message>`` on stderr and returns 2.
"""

from __future__ import annotations

import argparse
import json
import sys

PROG = "hhc"
USER_ERROR = 2

TIME_HISTORY_PNG = "time_history.png"
HARMONICS_PNG = "harmonics.png"

__all__ = ["add_parser", "cmd_run", "format_summary"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register ``run SCENARIO.toml [--json] [--plot DIR] [--revolutions N]``."""
    p = subparsers.add_parser(
        "run",
        help="simulate a scenario file (rotor, disturbance, controller) and summarise it",
        description="Simulate the closed loop described by a scenario TOML file (see "
        "examples/*.toml and hhc.scenario) and print the baseline and final vibration index, "
        "the reduction, the peak actuator deflections against their limits and the "
        "convergence.",
    )
    p.add_argument("scenario", metavar="SCENARIO.toml", help="the scenario file to run")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument(
        "--plot",
        metavar="DIR",
        help=f"write {TIME_HISTORY_PNG} and {HARMONICS_PNG} into DIR (created if needed)",
    )
    p.add_argument(
        "--revolutions",
        type=int,
        metavar="N",
        help="simulate N revolutions instead of the file's [simulation] revolutions",
    )
    p.set_defaults(func=cmd_run)
    return p


def _fmt(x, spec: str = ".4g") -> str:
    return "-" if x is None else format(x, spec)


def format_summary(summary: dict) -> str:
    """The readable summary printed by ``hhc run``."""
    s = summary
    lines = [
        f"scenario   {s['scenario']}" + (f"  ({s['title']})" if s.get("title") else ""),
        f"plant      {s['rotor']}, mu = {s['mu']:g}, {s['actuators']}, {s['harmonic']}/rev; "
        f"controller {s['controller']}",
        f"run        {s['revolutions']} revolutions x {s['steps_per_rev']} steps",
        f"vibration  baseline {_fmt(s['baseline_vibration'])} g -> final "
        f"{_fmt(s['final_vibration'])} g "
        f"(reduction {_fmt(s['vibration_reduction_percent'], '.2f')} %)",
    ]
    conv = s.get("converged_rev")
    lines.append(
        "converged  "
        + ("no reduction" if conv is None else f"at revolution {conv} (95 % of the reduction)")
    )
    rho0, rho = s.get("initial_spectral_radius"), s.get("predicted_spectral_radius")
    if rho is not None or rho0 is not None:
        lines.append(
            f"rho        predicted spectral radius {_fmt(rho, '.3f')} "
            f"(initial model {_fmt(rho0, '.3f')}; < 1 converges)"
        )
    rho_cl = s.get("closed_loop_spectral_radius")
    if rho_cl is not None:
        lines.append(f"rho        sampled closed loop, per step {rho_cl:.4f} (< 1 stable)")
    lines.append(f"{'actuator':<12} {'peak [deg]':>10} {'limit [deg]':>11} {'violations':>10}")
    for g, peak in s["peak_actuator_deg"].items():
        lim = s["actuator_limit_deg"][g]
        n = s["limit_violations"][g]
        flag = "  EXCEEDED" if n else ""
        lines.append(f"{g:<12} {peak:>10.3f} {lim:>11.3f} {n:>10d}{flag}")
    lines.append(f"events     {s['events']}")
    return "\n".join(lines)


def _error(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return USER_ERROR


def _is_user_error(exc: BaseException) -> bool:
    """A ValueError raised by the toolbox itself (ScenarioError, RotorInputError, ...)."""
    return isinstance(exc, ValueError) and any(
        c.__module__.split(".")[0] in {"hhc", "models", "controllers"}
        for c in type(exc).__mro__
        if issubclass(c, ValueError) and c is not ValueError
    )


def cmd_run(args) -> int:
    """Run ``hhc run``; returns the exit code (0 ok, 2 user error)."""
    try:
        return _run(args)
    except OSError as exc:
        where = f": {exc.filename}" if exc.filename is not None else ""
        return _error(f"{exc.strerror or exc}{where}")
    except ValueError as exc:
        if _is_user_error(exc):
            return _error(str(exc))
        raise


def _run(args) -> int:
    from pathlib import Path

    from .scenario import load_scenario, run_scenario

    if args.revolutions is not None and args.revolutions < 1:
        return _error(f"--revolutions {args.revolutions}: must be an integer >= 1")
    plot_dir = None
    if args.plot:
        plot_dir = Path(args.plot)
        if plot_dir.exists() and not plot_dir.is_dir():
            return _error(f"--plot {args.plot}: exists and is not a directory")
    scenario = load_scenario(args.scenario)
    if args.revolutions is not None:
        scenario = scenario.with_revolutions(args.revolutions)

    def progress(msg: str) -> None:
        print(msg, file=sys.stderr)

    result = run_scenario(scenario, progress=progress)
    if args.json:
        print(json.dumps(result.summary, indent=2, allow_nan=False))
    else:
        print(format_summary(result.summary))
    if plot_dir is not None:
        from .simplots import harmonic_bar_plot, time_history_plot

        plot_dir.mkdir(parents=True, exist_ok=True)
        for name, plot in (
            (TIME_HISTORY_PNG, time_history_plot),
            (HARMONICS_PNG, harmonic_bar_plot),
        ):
            path = plot_dir / name
            plot(result).figure.savefig(path, dpi=120)
            print(f"wrote {path}", file=sys.stderr)
    return 0

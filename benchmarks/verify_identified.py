"""Verify the identified HHC as the remedy for per-element model error (issue 18, item 3).

Not a timing benchmark (``make bench`` runs ``bench_*.py`` only).  For the model CH-47 and the
H-34 at mu = 0, 0.1, 0.2, 0.3 and every actuator set, ``hhc-rls`` and ``hhc-kalman`` (built by
the registry, as a scenario builds them: clipping minus the probe's margin, the transition
governor) start from a model drawn from the per-element set ``+-40 deg x [0.9, 1.1]``
(:class:`hhc.analysis.uncertainty.PerElementUncertainty`: each complex element of T off by
its own phase and gain) and run 60 revolutions of the default disturbance scaled to a random
fraction in [0.5, 0.9] of the actuators' capacity
(:func:`hhc.analysis.capacity.disturbance_capacity`), with white measurement noise on, on the
plant the scenario simulates (the periodic rotor for mu > 0).  A case passes when the
vibration reduction over the last 10 % of the run is >= 90 % and no blade crosses its limit
at any instant.  The target: >= 95 % of the cases pass.

Each row also gives the exact loop radius the drawn model would give the fixed-gain HHC
(:func:`hhc.analysis.uncertainty.sampled_radii`, robust defaults), so the cases where the
identification is the remedy (radius >= 1) are visible, and the final relative
identification error ``||T_hat - T|| / ||T||`` (Frobenius).

``--trade`` runs the probing-level / forgetting table: on a few hard cases, the final
identification error and the residual vibration (percent of the baseline) for probing
amplitudes and RLS forgetting factors.

Usage::

    .venv/bin/python benchmarks/verify_identified.py              # full grid (~15 min)
    .venv/bin/python benchmarks/verify_identified.py --quick      # model CH-47, mu = 0.2
    .venv/bin/python benchmarks/verify_identified.py --draws 4    # models per configuration
    .venv/bin/python benchmarks/verify_identified.py --trade      # probing / forgetting table
    .venv/bin/python benchmarks/verify_identified.py --json out.json

The exit code is 1 if fewer than 95 % of the cases of a controller pass.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

REVOLUTIONS = 60
ROTORS = ("ch47-model", "h34")
MUS = (0.0, 0.1, 0.2, 0.3)
ACTUATORS = ("servoflap", "swashplate", "both")
CONTROLLERS = ("hhc-rls", "hhc-kalman")
PHASE_DEG = 40.0
GAIN = (0.9, 1.1)
FRACTIONS = (0.5, 0.9)  # disturbance scale range, x capacity
NOISE_STD_G = 0.002  # per sample, each of CT, CM, CL (the identified example's)
TARGET_PERCENT = 90.0
SHARE = 0.95


def _study(rotor: str, mu: float, actuators: str):
    from hhc.studies.scenario import default_study

    return default_study().with_values(
        {
            "rotor.name": rotor,
            "flight.mu": mu,
            "actuators.use": actuators,
            "simulation.revolutions": REVOLUTIONS,
        }
    )


def configuration(rotor: str, mu: float, actuators: str) -> dict:
    """The simulated plant, the design plant and its T-matrix and the capacity of one
    rotor / advance ratio / actuator set (the scenario machinery's cached plants)."""
    from hhc.analysis.capacity import disturbance_capacity
    from hhc.studies.comparison import DEFAULT_DISTURBANCE
    from hhc.studies.scenario import design_of, plant_of

    sc = _study(rotor, mu, actuators)
    _, dp = plant_of(sc)
    design, dd = design_of(sc)
    cap = disturbance_capacity(dd, DEFAULT_DISTURBANCE, P=dd.position_map()).scale
    return {"scenario": sc, "simulated": dp, "design": design, "discrete": dd,
            "T": dd.tmatrix(), "capacity": cap}  # fmt: skip


def draw_models(T, n: int, seed: int, phase_deg: float = PHASE_DEG, gain=GAIN) -> np.ndarray:
    """``n`` controller models from the per-element set around ``T`` (seeded)."""
    from hhc.analysis.uncertainty import PerElementUncertainty

    return PerElementUncertainty(phase_deg, gain).sample(T, n, seed=seed)


def run_identified(
    cfg: dict,
    controller: str,
    T_model,
    *,
    fraction: float,
    seed: int = 0,
    noise_std_g: float = NOISE_STD_G,
    options: dict | None = None,
    revolutions: int = REVOLUTIONS,
) -> dict:
    """One closed loop: the identified controller ``controller`` started from ``T_model`` on
    the configuration ``cfg``, the default disturbance at ``fraction`` x capacity, noise on.

    Returns
    -------
    dict
        ``reduction_percent`` (last 10 % of the run), ``violations`` (revolutions over a
        limit at some instant, all groups), ``rev_90`` (first revolution from which the
        vibration stays <= 10 % of the baseline, or None), ``id_error`` (final
        ``||T_hat - T|| / ||T||``), ``initial_id_error`` and ``passed``.
    """
    from hhc.controllers.registry import BuildContext, build_controller
    from hhc.core.disturbance import HubDisturbance, Noise
    from hhc.core.simulation import simulate
    from hhc.studies.comparison import DEFAULT_DISTURBANCE

    T = cfg["T"]
    ctx = BuildContext(cfg["design"], cfg["discrete"], np.asarray(T_model, dtype=float), seed)
    ctl = build_controller(controller, options or {}, ctx)
    scale = fraction * cfg["capacity"]
    dist = HubDisturbance(
        amplitude=tuple(scale * a for a in DEFAULT_DISTURBANCE.amplitude),
        phase_deg=DEFAULT_DISTURBANCE.phase_deg,
    )
    noise = Noise(std_g=(noise_std_g,) * 3, seed=seed) if noise_std_g > 0 else None
    res = simulate(cfg["simulated"], ctl, revolutions=revolutions, disturbance=dist, noise=noise)
    above = np.nonzero(res.vibration > 0.1 * res.baseline)[0]
    rev90 = 0 if above.size == 0 else int(above[-1]) + 1
    rev90 = rev90 if rev90 < res.revolutions else None
    norm = float(np.linalg.norm(T))
    out = {
        "reduction_percent": float(res.reduction_percent()),
        "violations": int(sum(res.limit_violations().values())),
        "rev_90": rev90,
        "id_error": float(np.linalg.norm(ctl.T_hat - T)) / norm,
        "initial_id_error": float(np.linalg.norm(np.asarray(T_model) - T)) / norm,
    }
    out["passed"] = out["reduction_percent"] >= TARGET_PERCENT and out["violations"] == 0
    return out


def fixed_gain_radius(cfg: dict, models) -> np.ndarray:
    """Exact per-update loop radius of the fixed-gain HHC (robust defaults) designed on each
    model, on the simulated plant."""
    from hhc.analysis.loop_design import ROBUST_DEFAULTS
    from hhc.analysis.uncertainty import sampled_radii

    return sampled_radii(cfg["simulated"], ROBUST_DEFAULTS.for_model(cfg["T"]), models)


def verify(
    rotors=ROTORS,
    mus=MUS,
    actuators=ACTUATORS,
    controllers=CONTROLLERS,
    draws: int = 3,
    progress=print,
) -> list[dict]:
    """Every configuration x ``draws`` random models x every controller (module docstring)."""
    rows = []
    for rotor in rotors:
        for mu in mus:
            for act in actuators:
                cfg = configuration(rotor, mu, act)
                seed = int(sum(map(ord, f"{rotor}{mu:g}{act}")))  # stable across processes
                models = draw_models(cfg["T"], draws, seed)
                radii = fixed_gain_radius(cfg, models)
                fractions = np.random.default_rng(seed).uniform(*FRACTIONS, draws)
                for i, Tm in enumerate(models):
                    for name in controllers:
                        r = run_identified(cfg, name, Tm, fraction=float(fractions[i]),
                                           seed=seed + i)  # fmt: skip
                        rows.append({"rotor": rotor, "mu": mu, "actuators": act,
                                     "controller": name, "draw": i,
                                     "fraction": float(fractions[i]),
                                     "fixed_gain_radius": float(radii[i]), **r})  # fmt: skip
                progress(f"{rotor} mu={mu:g} {act}: done")
    return rows


HEADER = (
    f"{'rotor':<10s} {'mu':>4s} {'actuators':<10s} {'controller':<10s} {'draw':>4s}"
    f" {'x cap':>5s} {'rho fixed':>9s}  {'red %':>7s} {'vio':>3s} {'r90':>4s}"
    f" {'id err0':>7s} {'id err':>7s}"
)


def _fmt(r: dict) -> str:
    rv = "-" if r["rev_90"] is None else str(r["rev_90"])
    return (
        f"{r['rotor']:<10s} {r['mu']:4.1f} {r['actuators']:<10s} {r['controller']:<10s}"
        f" {r['draw']:4d} {r['fraction']:5.2f} {r['fixed_gain_radius']:9.3f}"
        f"  {r['reduction_percent']:7.2f} {r['violations']:3d} {rv:>4s}"
        f" {r['initial_id_error']:7.3f} {r['id_error']:7.3f}"
    )


def summary(rows) -> dict[str, dict]:
    """Per controller: cases, passed, share, and the failures."""
    out = {}
    for name in sorted({r["controller"] for r in rows}):
        mine = [r for r in rows if r["controller"] == name]
        ok = sum(r["passed"] for r in mine)
        out[name] = {"cases": len(mine), "passed": ok, "share": ok / len(mine),
                     "failures": [r for r in mine if not r["passed"]]}  # fmt: skip
    return out


#: the trade-off cases: (rotor, mu, actuators, draw seed)
TRADE_CASES = (("ch47-model", 0.2, "servoflap"), ("h34", 0.3, "servoflap"))
PROBING = (0.0, 0.01, 0.02, 0.05, 0.1)
FORGETTING = (0.9, 0.95, 0.98, 1.0)


def trade(progress=print, draws: int = 3) -> list[dict]:
    """Probing level x forgetting of ``hhc-rls`` on :data:`TRADE_CASES`: mean final
    identification error and residual vibration (percent of the baseline) over ``draws``
    models each, at 0.7 x capacity, noise on."""
    rows = []
    for rotor, mu, act in TRADE_CASES:
        cfg = configuration(rotor, mu, act)
        models = draw_models(cfg["T"], draws, 11)
        for probe in PROBING:
            for lam in FORGETTING:
                res = [run_identified(cfg, "hhc-rls", Tm, fraction=0.7, seed=5 + i,
                                      options={"probing_deg": probe, "forgetting": lam})
                       for i, Tm in enumerate(models)]  # fmt: skip
                rows.append({
                    "rotor": rotor, "mu": mu, "actuators": act, "probing_deg": probe,
                    "forgetting": lam,
                    "id_error": float(np.mean([r["id_error"] for r in res])),
                    "residual_percent": float(np.mean([100 - r["reduction_percent"]
                                                       for r in res])),
                    "passed": int(sum(r["passed"] for r in res)), "cases": len(res),
                })  # fmt: skip
            progress(f"trade {rotor} mu={mu:g} {act} probing {probe:g}: done")
    return rows


def _print_trade(rows) -> None:
    print(f"{'case':<26s} {'probe deg':>9s} {'lambda':>6s} {'id err':>7s} {'resid %':>8s}"
          f" {'pass':>5s}")  # fmt: skip
    for r in rows:
        case = f"{r['rotor']} mu{r['mu']:g} {r['actuators']}"
        print(f"{case:<26s} {r['probing_deg']:9.3f} {r['forgetting']:6.2f} {r['id_error']:7.3f}"
              f" {r['residual_percent']:8.2f} {r['passed']:2d}/{r['cases']}")  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="model CH-47 at mu = 0.2 only")
    ap.add_argument("--draws", type=int, default=3, help="models per configuration")
    ap.add_argument("--trade", action="store_true", help="probing / forgetting table only")
    ap.add_argument("--json", metavar="FILE", help="write every row as JSON")
    args = ap.parse_args(argv)

    def note(msg):
        print(msg, file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    result: dict = {}
    if args.trade:
        result["trade"] = trade(note)
        _print_trade(result["trade"])
        code = 0
    else:
        kw = {"rotors": ("ch47-model",), "mus": (0.2,)} if args.quick else {}
        rows = verify(draws=args.draws, progress=note, **kw)
        result["rows"] = rows
        print(HEADER)
        for r in rows:
            print(_fmt(r))
        s = summary(rows)
        result["summary"] = {k: {kk: vv for kk, vv in v.items() if kk != "failures"}
                             for k, v in s.items()}  # fmt: skip
        code = 0
        for name, v in s.items():
            print(f"\n{name}: {v['passed']}/{v['cases']} cases pass ({100 * v['share']:.1f} %)")
            for f in v["failures"]:
                print("  FAIL", _fmt(f))
            code |= v["share"] < SHARE
        print(f"{time.perf_counter() - t0:.0f} s")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=1, default=float)
    return int(code)


if __name__ == "__main__":
    sys.exit(main())

"""Verify the robust HHC defaults in compare-like closed loops (issue 9, item 3).

Not a timing benchmark (``make bench`` runs ``bench_*.py`` only).  For the model CH-47 and
the H-34 at mu = 0, 0.1, 0.2, 0.3, every actuator set, the fixed-gain HHC with the naive
clipper and the convex allocation (the ``hhc-clipped`` and ``allocation`` controllers of
:func:`hhc.compare` as the registry builds them: ``ClippedHHCAllocator`` /
``PositionLimitedAllocator`` on the steady-state position map, each limit less the hold
ripple and what transients leave, and the transition governor), designed on a model
``g x T`` rotated by ``phi`` for the nominal model and the corners of +-40 deg x [0.9, 1.1],
it simulates 60 revolutions of the default disturbance scaled into the actuators' authority
(:func:`hhc.analysis.capacity.disturbance_capacity`, the convex allocation's 90 % limit): at
``min(1, 0.9 x authority)`` (the default disturbance, or
near the limit where the default exceeds it) and at ``0.5 x authority``, and reports the
vibration reduction, the limit violations and the revolution from which the reduction stays
>= 90 %, next to the exact loop radius (``hhc.analysis.loop.loop_spectral_radius``), the
quasi-static radius and the decay observed in an unlimited run
(:func:`hhc.analysis.loop.observed_radius`).  Both the current defaults (alpha 1, update
every revolution) and :data:`hhc.analysis.loop_design.ROBUST_DEFAULTS` are run.

``--per-element`` (issue 18, item 2) runs the fixed-gain limit-aware controllers and, beside
them, the identified ones from models of the per-element set +-20 deg x 0.9-1.1 (random draws
and the worst model found), at mu = 0 and 0.3 (``--quick``: model CH-47, mu = 0.2), and says
where a singular rotor of the set proves that no integral-action fixed gain can be
guaranteed (:func:`per_element_table`).

Usage::

    .venv/bin/python benchmarks/verify_robust_defaults.py            # full grid (~3 min)
    .venv/bin/python benchmarks/verify_robust_defaults.py --quick    # model CH-47, mu = 0.2
    .venv/bin/python benchmarks/verify_robust_defaults.py --search   # also the design search
    .venv/bin/python benchmarks/verify_robust_defaults.py --maps     # robustness-map figures
    .venv/bin/python benchmarks/verify_robust_defaults.py --capacity # exact model, 0.5-0.9 x cap.
    .venv/bin/python benchmarks/verify_robust_defaults.py --capacity --periodic  # periodic rotor
    .venv/bin/python benchmarks/verify_robust_defaults.py --per-element  # +-20 deg x 0.9-1.1
    .venv/bin/python benchmarks/verify_robust_defaults.py --json out.json

The exit code is 1 if a robust-default run misses 90 % reduction within 60 revolutions or
violates a limit, except where the same controller misses it with the exact model too (the
naive clipper's steady state near the authority, whatever the loop design): those are listed
as limited by the clipper.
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
ERRORS = ((0.0, 1.0), (-40.0, 0.9), (40.0, 0.9), (-40.0, 1.1), (40.0, 1.1))
CONTROLLERS = ("hhc", "allocation")


def _designs():
    from hhc.analysis.loop_design import ROBUST_DEFAULTS
    from hhc.controllers.tmatrix import HHCDesign

    return {"current": HHCDesign(alpha=1.0), "robust": ROBUST_DEFAULTS}


def _controller(kind, dp, design, T_hat, P):
    """The ``hhc-clipped`` or ``allocation`` controller as the registry builds it (limits less
    the governor's remnant, hold ripples at the simulation's steps, the transition governor),
    with the loop design ``design`` on the model ``T_hat``."""
    from hhc.controllers.allocation import PositionLimitedAllocator
    from hhc.controllers.limiters import ClippedHHCAllocator
    from hhc.controllers.registry import BuildContext, _governor, _groups

    pl = dp.plant
    ctx = BuildContext(pl, dp, T_hat)
    w = design.weights(T_hat)
    governor = _governor(ctx)
    groups = _groups(ctx, governor, P=P)
    if kind == "hhc":
        lim = ClippedHHCAllocator(P, groups, w, pl.n_blades, pl.harmonic)
    else:
        lim = PositionLimitedAllocator(
            P, groups, w, pl.n_blades, pl.harmonic, n_outputs=T_hat.shape[0]
        )
    return design.controller(T_hat, allocator=lim, transition=governor)


def _rev90(res) -> int | None:
    """First revolution from which the vibration stays at or below 10 % of the baseline."""
    above = np.nonzero(res.vibration > 0.1 * res.baseline)[0]
    if above.size == 0:
        return 0
    r = int(above[-1]) + 1
    return r if r < res.revolutions else None


def run_case(dp, design, phase, gain, scale, P, T, controllers=CONTROLLERS, sim=None):
    """One row: the controllers designed on ``dp`` (model ``T`` with the error ``phase``,
    ``gain``; position map ``P``) simulated on ``sim`` (default ``dp``, e.g. the periodic rotor
    the scenario machinery simulates) for the disturbance ``scale``."""
    sim = dp if sim is None else sim
    from hhc.analysis.loop import loop_spectral_radius, observed_radius
    from hhc.analysis.robustness import model_error
    from hhc.core.disturbance import HubDisturbance
    from hhc.core.simulation import simulate
    from hhc.studies.comparison import DEFAULT_DISTURBANCE

    T_hat = model_error(T, phase, gain)
    d = design.for_model(T_hat)
    dist = HubDisturbance(
        amplitude=tuple(scale * a for a in DEFAULT_DISTURBANCE.amplitude),
        phase_deg=DEFAULT_DISTURBANCE.phase_deg,
    )
    linear = d.controller(T_hat)
    simulate(sim, linear, revolutions=REVOLUTIONS, disturbance=dist)
    obs = observed_radius([h["u"] for h in linear.history])
    out = {
        "phase_deg": phase,
        "gain": gain,
        "reported_radius": loop_spectral_radius(sim, linear),
        "quasi_static_radius": linear.quasi_static_spectral_radius(T),
        "observed_radius": float(obs),
        "observed_std_error": obs.std_error,
        "observed_separated": obs.separated,
    }
    for kind in controllers:
        ctl = _controller(kind, dp, d, T_hat, P)
        res = simulate(sim, ctl, revolutions=REVOLUTIONS, disturbance=dist)
        out[kind] = {
            "reduction_percent": res.reduction_percent(),
            "violations": int(sum(res.limit_violations().values())),
            "rev_90": _rev90(res),
        }
    return out


def verify(rotors=ROTORS, mus=MUS, actuators=ACTUATORS, progress=print) -> list[dict]:
    from hhc.analysis.capacity import disturbance_capacity
    from hhc.core.discrete import discretize
    from hhc.core.plant import make_plant
    from hhc.models import FlightCondition, build_model, rotor_structure
    from hhc.studies.comparison import DEFAULT_DISTURBANCE

    rows = []
    designs = _designs()
    for rotor in rotors:
        st = rotor_structure(rotor)
        for mu in mus:
            model = build_model(st, FlightCondition(mu))
            for act in actuators:
                dp = discretize(make_plant(model, actuators=act), 64)
                T, P = dp.tmatrix(), dp.position_map()
                auth = disturbance_capacity(dp, DEFAULT_DISTURBANCE, P=P).scale
                for scale in (min(1.0, 0.9 * auth), 0.5 * auth):
                    for name, design in designs.items():
                        for phase, gain in ERRORS:
                            row = {"rotor": rotor, "mu": mu, "actuators": act, "design": name}
                            row |= {"authority_scale": auth, "disturbance_scale": scale}
                            row |= run_case(dp, design, phase, gain, scale, P, T)
                            rows.append(row)
                progress(f"{rotor} mu={mu:g} {act}: done")
    return rows


def _fmt(row) -> str:
    def c(k):
        r = row[k]
        rv = "-" if r["rev_90"] is None else str(r["rev_90"])
        return f"{r['reduction_percent']:8.2f} {r['violations']:3d} {rv:>4s}"

    return (
        f"{row['rotor']:<10s} {row['mu']:4.1f} {row['actuators']:<10s} "
        f"{row['disturbance_scale']:5.2f} {row['design']:<8s}"
        f" {row['phase_deg']:+5.0f} {row['gain']:4.2f}  {row['reported_radius']:7.4f}"
        f" {row['observed_radius']:7.4f} {row['quasi_static_radius']:7.4f}  {c('hhc')}   "
        f"{c('allocation')}"
    )


HEADER = (
    f"{'rotor':<10s} {'mu':>4s} {'actuators':<10s} {'scale':>5s} {'design':<8s} {'phi':>5s}"
    f" {'gain':>4s}"
    f"  {'rho':>7s} {'rho_obs':>7s} {'rho_qs':>7s}  {'hhc red%':>8s} {'vio':>3s} {'r90':>4s}"
    f"   {'alloc %':>8s} {'vio':>3s} {'r90':>4s}"
)


def _missed(c) -> bool:
    return c["reduction_percent"] < 90.0 or c["violations"] > 0 or c["rev_90"] is None


def failures(rows) -> tuple[list[dict], list[dict]]:
    """Robust-default runs that miss 90 % within 60 revolutions or violate a limit: those the
    loop design is responsible for, and those whose controller misses it with the exact model
    as well (limited by the clipper's steady state, not by the model error)."""
    nominal = {
        (r["rotor"], r["mu"], r["actuators"], r["disturbance_scale"], r["design"]): r
        for r in rows
        if r["phase_deg"] == 0.0 and r["gain"] == 1.0
    }
    bad, limited = [], []
    for r in rows:
        if r["design"] != "robust":
            continue
        key = (r["rotor"], r["mu"], r["actuators"], r["disturbance_scale"], r["design"])
        for kind in CONTROLLERS:
            if _missed(r[kind]):
                target = limited if _missed(nominal[key][kind]) else bad
                target.append({**r, "controller": kind})
    return bad, limited


FRACTIONS = (0.5, 0.6, 0.7, 0.8, 0.9)


def capacity_table(
    rotors=ROTORS, mus=MUS, actuators=ACTUATORS, progress=print, plant: str = "lti"
) -> list[dict]:
    """Both limiters with the exact model and the robust defaults at 0.5, 0.6, ..., 0.9 of the
    disturbance capacity, for every rotor, mu and actuator set (issue 18, item 4: the clipped
    HHC on ``both`` was never run between 0.5 and 0.9 of capacity), simulated on the LTI
    model or (``plant = "periodic"``, mu > 0) on the periodic rotor, designed on the LTI."""
    from hhc.analysis.capacity import disturbance_capacity
    from hhc.analysis.loop_design import ROBUST_DEFAULTS
    from hhc.core.discrete import discretize
    from hhc.core.plant import make_plant
    from hhc.models import FlightCondition, build_model, rotor_structure
    from hhc.studies.comparison import DEFAULT_DISTURBANCE

    rows = []
    for rotor in rotors:
        st = rotor_structure(rotor)
        for mu in mus:
            model = build_model(st, FlightCondition(mu))
            for act in actuators:
                dp = discretize(make_plant(model, actuators=act), 64)
                T, P = dp.tmatrix(), dp.position_map()
                auth = disturbance_capacity(dp, DEFAULT_DISTURBANCE, P=P).scale
                sim = _periodic(rotor, mu, act) if plant == "periodic" and mu > 0 else dp
                for f in FRACTIONS:
                    r = run_case(dp, ROBUST_DEFAULTS, 0.0, 1.0, f * auth, P, T, sim=sim)
                    rows.append({"rotor": rotor, "mu": mu, "actuators": act, "fraction": f,
                                 "plant": plant if sim is not dp else "lti",
                                 "authority_scale": auth, **r})  # fmt: skip
                progress(f"capacity {rotor} mu={mu:g} {act}: done")
    return rows


def _periodic(rotor: str, mu: float, actuators: str):
    """The periodic rotor's discretization at 64 steps, as a scenario simulates it."""
    from hhc.studies.scenario import default_study, plant_of

    sc = default_study().with_values(
        {"rotor.name": rotor, "flight.mu": mu, "actuators.use": actuators,
         "plant.model": "periodic"}
    )  # fmt: skip
    return plant_of(sc)[1]


def _print_capacity(rows) -> int:
    print(f"{'rotor':<10s} {'mu':>4s} {'actuators':<10s} {'x cap':>5s}  {'hhc-clipped %':>13s}"
          f" {'vio':>3s} {'r90':>4s}   {'allocation %':>12s} {'vio':>3s} {'r90':>4s}")  # fmt: skip
    short = 0
    for r in rows:
        cells = []
        for kind in CONTROLLERS:
            c = r[kind]
            rv = "-" if c["rev_90"] is None else str(c["rev_90"])
            cells.append(f"{c['reduction_percent']:12.2f} {c['violations']:3d} {rv:>4s}")
            short += _missed(c)
        print(f"{r['rotor']:<10s} {r['mu']:4.1f} {r['actuators']:<10s} {r['fraction']:5.2f}  "
              f"{cells[0]}    {cells[1]}")  # fmt: skip
    print(f"\nruns missing 90 % in {REVOLUTIONS} revolutions or violating a limit: {short}")
    return short


PER_ELEMENT = (20.0, (0.9, 1.1))  # the default set: per-element phase, gain interval
FIXED_LIMITED = ("hhc-clipped", "allocation")
IDENTIFIED = ("hhc-rls", "hhc-kalman")


def per_element_table(
    rotors=ROTORS, mus=(0.0, 0.3), actuators=ACTUATORS, draws: int = 2, progress=print
) -> list[dict]:
    """The fixed-gain limit-aware controllers (``hhc-clipped``, ``allocation``, registry
    defaults) and, beside them, the identified ones (``hhc-rls``, ``hhc-kalman``), each started
    from the same models of the per-element set +-20 deg x 0.9-1.1 (issue 18, item 2): ``draws``
    random models and the worst model found for the fixed-gain defaults
    (:func:`hhc.analysis.uncertainty.worst_case`, with the construction near a singular model
    of :func:`hhc.analysis.uncertainty.analyze_uncertainty`), 60 revolutions of the default
    disturbance at a random 0.5-0.9 of capacity with noise on, on the plant the scenario
    simulates (``verify_identified.run_identified``).  Each row also says whether the set is
    proven to hold a singular rotor (no integral-action fixed gain can be guaranteed,
    :func:`hhc.analysis.fixed_gain.singular_member`)."""
    import verify_identified as vi

    from hhc.analysis.fixed_gain import singular_member
    from hhc.analysis.uncertainty import PerElementUncertainty, analyze_uncertainty
    from hhc.controllers.tmatrix import HHCDesign

    uset = PerElementUncertainty(*PER_ELEMENT)
    rows = []
    for rotor in rotors:
        for mu in mus:
            for act in actuators:
                cfg = vi.configuration(rotor, mu, act)
                T = cfg["T"]
                seed = int(sum(map(ord, f"pe{rotor}{mu:g}{act}")))
                rep = analyze_uncertainty(
                    cfg["discrete"], HHCDesign().for_model(T), uset, T, phase_tolerance=False
                )
                proven = (
                    T.shape[0] == T.shape[1] and singular_member(T, *uset.bounds(T)) is not None
                )
                models = np.vstack([uset.sample(T, draws, seed=seed), rep.worst.model[None]])
                radii = vi.fixed_gain_radius(cfg, models)
                fractions = np.random.default_rng(seed).uniform(*vi.FRACTIONS, len(models))
                for i, Tm in enumerate(models):
                    for name in FIXED_LIMITED + IDENTIFIED:
                        r = vi.run_identified(cfg, name, Tm, fraction=float(fractions[i]),
                                              seed=seed + i)  # fmt: skip
                        rows.append({"rotor": rotor, "mu": mu, "actuators": act,
                                     "controller": name,
                                     "model": "worst found" if i == draws else f"draw {i}",
                                     "fraction": float(fractions[i]),
                                     "fixed_gain_radius": float(radii[i]),
                                     "no_integral_gain_proven": proven, **r})  # fmt: skip
                progress(f"per-element {rotor} mu={mu:g} {act}: done")
    return rows


def _print_per_element(rows) -> None:
    names = FIXED_LIMITED + IDENTIFIED
    print(
        f"{'rotor':<10s} {'mu':>4s} {'actuators':<10s} {'model':<11s} {'rho fixed':>9s} "
        f"{'proof':>5s}  " + "  ".join(f"{n:>15s}" for n in names)
    )
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["rotor"], r["mu"], r["actuators"], r["model"]), []).append(r)
    for (rotor, mu, act, model), rs in groups.items():
        proof = "yes" if rs[0]["no_integral_gain_proven"] else "-"
        cells = []
        for r in rs:
            rv = "-" if r["rev_90"] is None else str(r["rev_90"])
            cells.append(f"{r['reduction_percent']:7.1f} {r['violations']:2d} {rv:>4s}")
        print(
            f"{rotor:<10s} {mu:4.1f} {act:<10s} {model:<11s} {rs[0]['fixed_gain_radius']:9.3g} "
            f"{proof:>5s}  " + "  ".join(cells)
        )
    print("\ncells: reduction % (last 10 % of the run), limit violations, revolution from which")
    print("the reduction stays >= 90 %; proof: a singular rotor of the set (no integral gain)")
    for name in names:
        mine = [r for r in rows if r["controller"] == name]
        ok = sum(r["passed"] for r in mine)
        print(f"{name}: {ok} of {len(mine)} runs >= 90 % with 0 violations")


def search(progress=print) -> dict:
    """The joint robust-design search the defaults come from (one per actuator set)."""
    from hhc.analysis.loop_design import robust_design
    from hhc.core.discrete import discretize
    from hhc.core.plant import make_plant
    from hhc.models import FlightCondition, build_model, rotor_structure

    out = {}
    for act in ACTUATORS:
        plants = []
        for rotor in ROTORS:
            st = rotor_structure(rotor)
            for mu in MUS:
                model = build_model(st, FlightCondition(mu))
                plants.append(discretize(make_plant(model, actuators=act), 64))
        t0 = time.perf_counter()
        rd = robust_design(plants)
        res = rd.as_dict()
        res["search_s"] = time.perf_counter() - t0
        out[act] = res
        d = res["design"]
        progress(
            f"search {act}: alpha {d['alpha']:.3f}, settle {d['settle_revs']}, update_every "
            f"{d['update_every']}, average {d['average']}, wu {d['wu']:g}; worst "
            f"{rd.worst_per_revolution:.4f}/rev; exact-model optimum "
            f"{res['exact_optimum']}; revolutions per decade {res['revolutions_per_decade']}"
        )
    return out


def maps(progress=print) -> dict:
    """Robustness-map figures of the servoflap and swashplate HHC on the model CH-47 at
    mu = 0.2, current and robust defaults: margins, worst case over the declared set (and
    with a 10 % norm-bounded additive error: attained lower and small-gain upper bound), the
    converging share of the default 41 x 41 map and a coarse table of it."""
    from hhc.analysis.robustness import (
        ModelUncertainty,
        convergence_margins,
        radius_map,
        worst_case_radius,
    )
    from hhc.core.discrete import discretize
    from hhc.core.plant import make_plant
    from hhc.models import FlightCondition

    out = {}
    phases = [-60.0, -40.0, -20.0, 0.0, 20.0, 40.0, 60.0]
    gains = [0.7, 0.9, 1.0, 1.1, 1.3]
    for act in ("servoflap", "swashplate"):
        dp = discretize(make_plant("ch47-model", FlightCondition(0.2), actuators=act), 64)
        T = dp.tmatrix()
        for name, design in _designs().items():
            m = convergence_margins(dp, design, T)
            wc = worst_case_radius(dp, design, ModelUncertainty(40.0, (0.9, 1.1)), T)
            wd = worst_case_radius(dp, design, ModelUncertainty(0.0, (1.0, 1.0), 0.1), T,
                                   bound=True)  # fmt: skip
            full = radius_map(dp, design, T)
            coarse = radius_map(dp, design, T, phase_deg=phases, gain=gains, exact=True)
            out[f"{act}/{name}"] = {
                "design": design.as_dict(),
                "margins": m.as_dict(),
                "worst_40deg_0.9_1.1": wc.as_dict(),
                "norm_bounded_0.1": {"lower": wd.radius, "upper": wd.upper_bound},
                "converging_share_of_map": float(full.stable.mean()),
                "map_worst": full.worst(),
                "table": {"phase_deg": phases, "gain": gains, "radius": coarse.radius.tolist()},
            }
            progress(f"maps {act}/{name}: done")
    return out


def _print_maps(res: dict) -> None:
    for key, v in res.items():
        m, w, nb = v["margins"], v["worst_40deg_0.9_1.1"], v["norm_bounded_0.1"]
        gmax = "inf" if m["gain_range"][1] is None else f"{m['gain_range'][1]:.3f}"
        print(f"\n{key}: alpha {v['design']['alpha']:g}, settle {v['design']['settle_revs']}, "
              f"update_every {v['design']['update_every']}")  # fmt: skip
        print(f"  nominal radius {m['nominal_radius']:.4f}/update; phase margins "
              f"-{m['phase_margin_deg'][0]:.1f}/+{m['phase_margin_deg'][1]:.1f} deg; gain range "
              f"{m['gain_range'][0]:.3f}..{gmax}")  # fmt: skip
        print(f"  worst over +-40 deg x0.9-1.1: {w['radius']:.4f}/update ({w['per_revolution']:.4f}"
              f"/rev) at {w['phase_deg']:+.1f} deg x{w['gain']:.3f}")  # fmt: skip
        print(f"  ||dT|| <= 0.1 ||T||: {nb['lower']:.4f} <= worst <= {nb['upper']:.4f}")
        print(f"  converging share of the 41 x 41 map (+-90 deg, x0.5-1.5): "
              f"{100 * v['converging_share_of_map']:.1f} %")  # fmt: skip
        t = v["table"]
        print("  gain \\ phase " + " ".join(f"{p:+7.0f}" for p in t["phase_deg"]))
        for j, g in enumerate(t["gain"]):
            print(f"  {g:12.2f} " + " ".join(f"{t['radius'][i][j]:7.3f}"
                                             for i in range(len(t["phase_deg"]))))  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="model CH-47 at mu = 0.2 only")
    ap.add_argument("--search", action="store_true", help="also run the design search")
    ap.add_argument("--maps", action="store_true", help="robustness-map figures only")
    ap.add_argument(
        "--capacity", action="store_true", help="exact model at 0.5-0.9 of capacity only"
    )
    ap.add_argument(
        "--periodic", action="store_true", help="with --capacity: simulate the periodic rotor"
    )
    ap.add_argument(
        "--per-element",
        action="store_true",
        help="fixed-gain and identified controllers on +-20 deg x 0.9-1.1 per-element models",
    )
    ap.add_argument("--json", metavar="FILE", help="write every row as JSON")
    args = ap.parse_args(argv)

    def note(msg):
        print(msg, file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    result = {}
    if args.maps:
        result["maps"] = maps(note)
        _print_maps(result["maps"])
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(result, fh, indent=1, default=float)
        return 0
    kw = {"rotors": ("ch47-model",), "mus": (0.2,)} if args.quick else {}
    if args.per_element:
        result["per_element"] = per_element_table(progress=note, **kw)
        _print_per_element(result["per_element"])
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(result, fh, indent=1, default=float)
        return 0
    if args.capacity:
        plant = "periodic" if args.periodic else "lti"
        result["capacity"] = capacity_table(progress=note, plant=plant, **kw)
        _print_capacity(result["capacity"])
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(result, fh, indent=1, default=float)
        return 0
    if args.search:
        result["search"] = search(note)
    rows = verify(progress=note, **kw)
    result["rows"] = rows
    print(HEADER)
    for r in rows:
        print(_fmt(r))
    bad, limited = failures(rows)
    n = sum(r["design"] == "robust" for r in rows) * len(CONTROLLERS)
    print(f"\nrobust-default runs: {n}, failing: {len(bad)}, limited by the controller with the")
    print(f"exact model too: {len(limited)}; {time.perf_counter() - t0:.0f} s")
    for b in bad:
        print("FAIL", b["controller"], _fmt(b))
    for b in limited:
        print("LIMITED", b["controller"], _fmt(b))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=1, default=float)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

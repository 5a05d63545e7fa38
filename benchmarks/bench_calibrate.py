"""Calibration benchmarks: the cost of one calibration of the model CH-47, counted and timed.

Two calibrations run against the thesis targets of ``models/data/ch47-model.calibration.toml``
(four hover authorities with the 0.6-0.8 R phase, three flap frequencies, a node, the Lock
number: 10 residuals, torsion held at 4.5/rev):

* ``shipped``: the config as checked in (9 parameters), the run that writes the built-in blade;
* ``six_parameters``: 6 of them free (inertia, outboard cg, tip loss, three mass scales) from
  their start values, the other 3 fixed at the shipped fit.

Each must cost at most 500 model evaluations (an evaluation: the blade structure, or its reuse
when only the tip loss changed, plus every model and response the targets need).  Timed in the
same run: the parts of one evaluation (rotor_structure, the structure reused with new
aerodynamics, build_model + the responses).  Timings are machine-dependent and never asserted.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np
from _timing import best_and_median, figure

CONFIG = Path(__file__).resolve().parents[1] / "models" / "data" / "ch47-model.calibration.toml"
BUDGET = 500
FREE = (
    "radius_of_gyration",
    "cg_outboard",
    "tip_loss",
    "mass_root_fitting",
    "mass_0.5R",
    "mass_tip_weight",
)
SPANS = ((0.4, 0.6), (0.6, 0.8), (0.8, 1.0))


def _calibration_entry(result, seconds: float) -> dict:
    ev = result.evaluations
    n = ev["evaluations"]
    return {
        "parameters": len(result.config.parameters),
        "residuals": int(sum(t.target.n_residuals for t in result.targets)),
        "evaluations": n,
        "budget": BUDGET,
        "pass": bool(n <= BUDGET and result.met),
        "met": bool(result.met),
        "blade_solves": ev["blade_solves"],
        "structures_reused": ev["structures_reused"],
        "seconds": seconds,
        "ms_per_evaluation": 1e3 * seconds / n,
    }


def run() -> dict:
    from hhc.models import FlightCondition, build_model, rotor_structure
    from hhc.models.calibrate import calibrate, load_calibration, rotor_at
    from hhc.models.properties import nondimensional
    from hhc.models.statespace import structure_from_modes

    out: dict = {"calibrations": {}, "evaluation_parts": {}}
    cfg = load_calibration(CONFIG)
    t0 = time.perf_counter()
    shipped = calibrate(cfg)
    out["calibrations"]["shipped"] = _calibration_entry(shipped, time.perf_counter() - t0)

    fitted = dict(zip([p.name for p in cfg.parameters], shipped.values, strict=True))
    values = {p.name: (p.start if p.name in FREE else fitted[p.name]) for p in cfg.parameters}
    start = rotor_at(dataclasses.replace(cfg, hold=None), values)
    six = dataclasses.replace(
        cfg, start=start, parameters=tuple(p for p in cfg.parameters if p.name in FREE)
    )
    t0 = time.perf_counter()
    res6 = calibrate(six)
    out["calibrations"]["six_parameters"] = _calibration_entry(res6, time.perf_counter() - t0)

    # the parts of one evaluation, on the calibrated blade
    props = shipped.rotor
    st = rotor_structure(props)
    w = np.array([3.0])

    def structure():
        return rotor_structure(props)

    def reuse():
        p = props.replace(tip_loss=0.97)
        return structure_from_modes(p, nondimensional(p), st.modes)

    def responses():
        model = build_model(st, FlightCondition(0.0), flaps=list(SPANS))
        return model.frequency_response(w, method="solve")

    parts = out["evaluation_parts"]
    for name, fn, note in (
        ("rotor_structure", structure, "modes + integrals (9 modes, 40 elements)"),
        ("structure_reused", reuse, "integrals only (tip loss changed)"),
        ("build_model+responses", responses, "hover, 3 flaps, 1 frequency"),
    ):
        best, med = best_and_median(fn, 20)
        parts[name] = {"best": best, "median": med, "note": note}
    return out


def format_table(results: dict) -> str:
    lines = [
        f"{'calibration':<16} {'params':>6} {'resid':>5} {'evals':>6} {'budget':>6} {'':<4} "
        f"{'solves':>6} {'reused':>6} {'time':>8} {'per eval':>9}  targets"
    ]
    for name, e in results["calibrations"].items():
        lines.append(
            f"{name:<16} {e['parameters']:>6} {e['residuals']:>5} {e['evaluations']:>6} "
            f"{e['budget']:>6} {'PASS' if e['pass'] else 'FAIL':<4} {e['blade_solves']:>6} "
            f"{e['structures_reused']:>6} {e['seconds']:>7.1f}s {e['ms_per_evaluation']:>7.1f}ms"
            f"  {'met' if e['met'] else 'NOT met'}"
        )
    lines += ["", f"{'one evaluation, parts':<24} {'best':>9} {'median':>9}  note"]
    for name, e in results["evaluation_parts"].items():
        lines.append(
            f"{name:<24} {e['best'] * 1e3:>7.2f}ms {e['median'] * 1e3:>7.2f}ms  {e['note']}"
        )
    return "\n".join(lines)


def figures(r: dict) -> list[dict]:
    """The headline figures: model evaluations against the 500-evaluation budget."""
    out = []
    for name, label in (("shipped", "9 parameters"), ("six_parameters", "6 parameters")):
        e = r["calibrations"][name]
        out.append(
            figure(
                f"calibration of the model CH-47, {label}, {e['residuals']} residuals",
                e["evaluations"],
                "model evaluations",
                target=BUDGET,
                note=f"{e['seconds']:.1f} s; targets {'met' if e['met'] else 'NOT met'}",
            )
        )
    return out


if __name__ == "__main__":
    print(format_table(run()))

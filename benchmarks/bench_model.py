"""Model benchmarks: LTI build, authority sweep, frequency response vs python-control, CLI startup.

Run by `make bench` (benchmarks/run.py) or directly; timings are machine-dependent and never
asserted in tests.  Each entry of :func:`run` holds best and median seconds over repeats
(``time.perf_counter``), the target and whether the best time meets it.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from _timing import best_and_median, figure

ROTOR = "ch47-model"
MUS = (0.0, 0.2, 0.4)
SPANS = ((0.4, 0.6), (0.6, 0.8), (0.8, 1.0))
N_POINTS = 1000


def _entry(best, median, target, *, unit="s", note="", lower_is_better=True) -> dict:
    ok = best <= target if lower_is_better else best >= target
    return {
        "best": best,
        "median": median,
        "target": target,
        "unit": unit,
        "pass": bool(ok),
        "note": note,
    }


def _cli_command() -> list[str]:
    script = Path(sys.executable).parent / "hhc"
    return (
        [str(script), "--help"] if script.exists() else [sys.executable, "-m", "hhc.cli", "--help"]
    )


def run() -> dict:
    import control

    from hhc.analysis.thrust import thrust_authority_sweep as authority_sweep
    from hhc.models import FlightCondition, build_model, rotor_structure

    out: dict = {}

    # 1. LTI model from scratch: rotor file -> modes, integrals -> state space
    def build():
        st = rotor_structure(ROTOR, n_modes=9, n_elements=40)
        return build_model(st, FlightCondition(0.2))

    best, med = best_and_median(build, 30)
    out["build_from_scratch"] = _entry(best, med, 10e-3, note="rotor_structure + build_model")
    st = rotor_structure(ROTOR)
    best, med = best_and_median(lambda: rotor_structure(ROTOR), 30)
    out["rotor_structure"] = _entry(best, med, np.inf, note="modes + integrals (once per rotor)")
    best, med = best_and_median(lambda: build_model(st, FlightCondition(0.2)), 100)
    out["build_model"] = _entry(best, med, np.inf, note="per flight condition / flap set")

    # 2. the 9-case authority sweep (structure computed once inside)
    best, med = best_and_median(lambda: authority_sweep(ROTOR, MUS, SPANS), 20)
    out["authority_sweep_9"] = _entry(best, med, 0.1, note="3 mu x 3 flap spans, from scratch")

    # 3. 1000-point frequency response of all channels vs control.frequency_response on the
    #    same system, the same 1000 points:
    #    (a) the thesis-form model (63 states, 4 outputs x 6 inputs: root-pitch acceleration and
    #        servoflap), ours through the angle form (no defective double integrator);
    #    (b) the plant with both actuators (69 states, 3 x 6, actuator dynamics included).
    from hhc.core.plant import make_plant

    model = build_model(st, FlightCondition(0.2))
    plant = make_plant(model, actuators="both")
    w = np.logspace(-1, 1.3, N_POINTS)
    cases = {
        "thesis_form": (lambda: model.thesis_frequency_response(w), model.state_space()),
        "plant": (
            lambda: plant.response(w, units="coefficient"),
            plant.state_space(units="coefficient"),
        ),
    }
    for key, (ours, sys_) in cases.items():

        def theirs(sys_=sys_):
            return control.frequency_response(sys_, w)

        ours_t = best_and_median(ours, 20)
        ctl_t = best_and_median(theirs, 5)
        G_ctl = np.moveaxis(np.asarray(theirs().frdata), -1, 0)
        err = float(np.max(np.abs(ours() - G_ctl)) / np.max(np.abs(G_ctl)))
        n = sys_.nstates
        out[f"freqresp_ours_{key}"] = _entry(*ours_t, np.inf, note=f"{n} states, all channels")
        out[f"freqresp_control_{key}"] = _entry(*ctl_t, np.inf, note="same system")
        out[f"freqresp_ratio_{key}"] = _entry(
            ours_t[0] / ctl_t[0],
            ours_t[1] / ctl_t[1],
            1 / 20,
            unit="x",
            note=f"ours / control; max rel. difference {err:.1e}",
        )

    # 4. CLI startup
    cmd = _cli_command()

    def cli_help():
        subprocess.run(cmd, check=True, capture_output=True)

    best, med = best_and_median(cli_help, 7)
    out["hhc_help_wall"] = _entry(best, med, 0.5, note=" ".join(Path(c).name for c in cmd))

    # baselines for the ratios of figures(): a dense eigendecomposition of the model's state
    # matrix, and the interpreter importing numpy and scipy
    A = model.A
    best, med = best_and_median(lambda: np.linalg.eig(A), 30)
    out["eig_state_matrix"] = _entry(
        best, med, np.inf, note=f"numpy.linalg.eig, {A.shape[0]} states"
    )
    py = [sys.executable, "-c", "import numpy, scipy, scipy.linalg"]
    best, med = best_and_median(lambda: subprocess.run(py, check=True, capture_output=True), 7)
    out["python_import_numpy_scipy"] = _entry(
        best, med, np.inf, note="python -c 'import numpy, scipy, scipy.linalg'"
    )
    return out


def figures(r: dict) -> list[dict]:
    """The headline figures (ratios to baselines timed in the same run)."""
    b = {k: v["best"] for k, v in r.items()}
    return [
        figure(
            "LTI model from the rotor file (modes, integrals, state space)",
            b["build_from_scratch"],
            "s",
            baseline=b["eig_state_matrix"],
            baseline_label="one eigendecomposition of its state matrix",
        ),
        figure(
            "thrust authority, 3 mu x 3 flap spans",
            b["authority_sweep_9"],
            "s",
            baseline=9 * b["build_from_scratch"],
            baseline_label="9 models built from scratch",
            target=1.0,
        ),
        figure(
            "frequency response, 1000 points, all channels (plant, 69 states)",
            b["freqresp_ours_plant"],
            "s",
            baseline=b["freqresp_control_plant"],
            baseline_label="control.frequency_response, same system and points",
            target=1 / 20,
        ),
    ]
    # hhc --help against python -c 'import numpy, scipy' is bench_commands' figure


def format_table(results: dict) -> str:
    """Fixed-width table: benchmark, best, median, target, PASS/FAIL (or '-' without one)."""

    def fmt(v, unit):
        if not np.isfinite(v):
            return "-"
        return f"{v:.4f} x" if unit == "x" else f"{v * 1e3:.2f} ms"

    lines = [f"{'benchmark':<28} {'best':>11} {'median':>11} {'target':>11}  {'':<4}  note"]
    for name, e in results.items():
        has_target = np.isfinite(e["target"])
        verdict = ("PASS" if e["pass"] else "FAIL") if has_target else ""
        lines.append(
            f"{name:<28} {fmt(e['best'], e['unit']):>11} {fmt(e['median'], e['unit']):>11} "
            f"{fmt(e['target'], e['unit']):>11}  {verdict:<4}  {e['note']}"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    print(format_table(run()))

"""Periodic-rotor benchmarks: harmonic-balance T-matrix timing and the LTI error table.

Run by `make bench` (benchmarks/run.py) or directly.  Timings are machine-dependent and never
asserted in tests; the error table is the deliverable of :func:`hhc.analysis.lti_error.lti_error`
(relative Frobenius T difference, C_T-row magnitude [%] and phase [deg] differences for root
pitch and servoflap collective, worst over input phase).
"""

from __future__ import annotations

from _timing import best_and_median

ROTORS = ("ch47-model", "h34")
MUS = (0.0, 0.1, 0.2, 0.3, 0.4)


def run() -> dict:
    from hhc.analysis.lti_error import lti_error
    from hhc.models import FlightCondition, rotor_structure
    from hhc.models.periodic import periodic_rotor, periodic_tmatrix

    out: dict = {"timing": {}, "lti_error": {}}
    for name in ROTORS:
        st = rotor_structure(name)
        fl = FlightCondition(0.3)
        best, med = best_and_median(lambda st=st, fl=fl: periodic_rotor(st, fl), 5)
        out["timing"][f"{name} assemble"] = {"best": best, "median": med}
        system = periodic_rotor(st, fl)
        best, med = best_and_median(lambda s=system: periodic_tmatrix(s), 5)
        out["timing"][f"{name} periodic_tmatrix (auto K)"] = {"best": best, "median": med}
        out["lti_error"][name] = lti_error(st, MUS)
    return out


def format_table(results: dict) -> str:
    lines = [f"{'timing':<40} {'best':>10} {'median':>10}"]
    for key, e in results["timing"].items():
        lines.append(f"{key:<40} {e['best'] * 1e3:>8.1f}ms {e['median'] * 1e3:>8.1f}ms")
    head = (
        f"{'rotor':<11} {'mu':>4} {'rel T diff':>11} {'CT/th0 mag%':>12} {'CT/th0 deg':>11} "
        f"{'CT/eta0 mag%':>13} {'CT/eta0 deg':>12} {'CM row':>8} {'CL row':>8}  worst channel"
    )
    lines += ["", head]
    for name, rows in results["lti_error"].items():
        for r in rows:
            lines.append(
                f"{name:<11} {r['mu']:>4.1f} {r['rel_frobenius']:>11.3e} "
                f"{r['ct_theta0_mag_pct']:>12.4f} {r['ct_theta0_phase_deg']:>11.4f} "
                f"{r['ct_eta0_mag_pct']:>13.4f} {r['ct_eta0_phase_deg']:>12.4f} "
                f"{r['row_rel']['CM']:>8.4f} {r['row_rel']['CL']:>8.4f}  "
                f"{r['worst_channel']} {r['worst_channel_rel']:.3f}"
            )
    return "\n".join(lines)


if __name__ == "__main__":
    print(format_table(run()))

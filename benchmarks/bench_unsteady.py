"""Unsteady aerodynamics: the LTI model with unsteady aerodynamics ([aerodynamics] model =
"unsteady": apparent mass, rate terms and the lift deficiency's lag states) built in at most
3 x the quasi-steady model's time (issue 22), both timed in the same run, interleaved.

Run by `make bench` (benchmarks/run.py) or directly; never asserted in tests.
"""

from __future__ import annotations

from _timing import best_and_median, figure

from hhc.models import FlightCondition, build_model, rotor_structure

REPEAT = 5
ROUNDS = 8


def run() -> dict:
    structure = rotor_structure("ch47-model")
    unsteady = structure.with_aerodynamics(model="unsteady")  # [aerodynamics] model
    disk = structure.with_aerodynamics(inflow_forcing="disk-moments")
    flight = FlightCondition(0.2)
    # interleaved, so that a load change on the shared machine hits all three alike
    qs, us, dm = [], [], []
    for _ in range(ROUNDS):
        qs.append(best_and_median(lambda: build_model(structure, flight), REPEAT))
        us.append(best_and_median(lambda: build_model(unsteady, flight), REPEAT))
        dm.append(best_and_median(lambda: build_model(disk, flight), REPEAT))
    (qs, qs_med), (us, us_med), (dm, dm_med) = (
        (min(t[0] for t in x), sorted(t[1] for t in x)[len(x) // 2]) for x in (qs, us, dm)
    )
    return {
        "quasi_steady_build_s": qs,
        "quasi_steady_build_median_s": qs_med,
        "unsteady_build_s": us,
        "unsteady_build_median_s": us_med,
        "disk_moment_build_s": dm,
        "disk_moment_build_median_s": dm_med,
    }


def figures(r: dict) -> list[dict]:
    """The headline figure: unsteady build time over the quasi-steady build (same run)."""
    return [
        figure(
            "LTI model with unsteady aerodynamics (Jones lift deficiency), build, mu 0.2",
            r["unsteady_build_s"],
            "s",
            baseline=r["quasi_steady_build_s"],
            baseline_label="the quasi-steady LTI model, same structure and flight condition",
            target=3.0,
        ),
        figure(
            "LTI model with the disk-moment inflow forcing, build, mu 0.2",
            r["disk_moment_build_s"],
            "s",
            baseline=r["quasi_steady_build_s"],
            baseline_label="the quasi-steady LTI model, same structure and flight condition",
        ),
    ]


if __name__ == "__main__":
    res = run()
    for f in figures(res):
        target = f" (target <= {f['target']:g})" if f.get("target") else ""
        print(f"{f['name']}: {f['value'] * 1e3:.2f} ms, {f['ratio']:.2f} x{target}")

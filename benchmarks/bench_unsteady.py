"""Unsteady aerodynamics: the LTI model with the lift deficiency built in at most 3 x the
quasi-steady model's time (issue 22), both timed in the same run.

Run by `make bench` (benchmarks/run.py) or directly; never asserted in tests.
"""

from __future__ import annotations

from _timing import best_and_median, figure

from hhc.models import FlightCondition, build_model, rotor_structure
from hhc.models.unsteady_rotor import with_lift_deficiency

REPEAT = 20


def run() -> dict:
    structure = rotor_structure("ch47-model")
    flight = FlightCondition(0.2)
    qs, qs_med = best_and_median(lambda: build_model(structure, flight), REPEAT)
    us, us_med = best_and_median(
        lambda: with_lift_deficiency(build_model(structure, flight)), REPEAT
    )
    return {
        "quasi_steady_build_s": qs,
        "quasi_steady_build_median_s": qs_med,
        "unsteady_build_s": us,
        "unsteady_build_median_s": us_med,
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
        )
    ]


if __name__ == "__main__":
    res = run()
    for f in figures(res):
        print(f"{f['name']}: {f['value'] * 1e3:.2f} ms, {f['ratio']:.2f} x (target <= 3)")

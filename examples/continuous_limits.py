"""
Limits at every instant: the continuous blade peak against the sampled one
==========================================================================

Run:  ``python examples/continuous_limits.py [--plot out/continuous_peak.png]``

The default study (model CH-47, mu = 0.2, servoflap, 60 revolutions) with the default hub
disturbance scaled to 1.23 x the servoflap's disturbance capacity (so the limit is active; on
the first release's blade that was twice the default) under the clipped HHC and the convex
allocation.  For each: the vibration reduction, the peak blade deflection at every
instant (``peak_deflection_deg``: the exact actuator positions at 16 instants per control step,
refined around the peak), at the samples only (``sampled_peak_deflection_deg``), the final
command's steady peak of its position harmonics (``steady_peak_deg``) and the revolutions over
the +-5 deg limit at some instant.  ``--plot`` draws both peaks per revolution against the
limit.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from hhc import defaults
from hhc.studies.run import run_scenario
from hhc.studies.scenario import default_study

CONTROLLERS = ("hhc-clipped", "allocation")


def beyond_capacity(factor: float = 1.23) -> list[float]:
    """The default disturbance's amplitudes [g] at ``factor`` x the servoflap's capacity."""
    from hhc.analysis.capacity import disturbance_capacity
    from hhc.core.disturbance import HubDisturbance
    from hhc.studies.scenario import design_of

    _, dp = design_of(default_study())
    shape = HubDisturbance(defaults.HUB_DISTURBANCE_G, defaults.HUB_DISTURBANCE_PHASE_DEG)
    scale = factor * disturbance_capacity(dp, shape).scale
    return [scale * a for a in defaults.HUB_DISTURBANCE_G]


def runs() -> dict:
    """controller -> RunResult on the disturbance beyond capacity."""
    amp = beyond_capacity()
    out = {}
    for name in CONTROLLERS:
        sc = default_study().with_values(
            {"controller.name": name, "disturbance.hub.amplitude_g": amp}
        )
        out[name] = run_scenario(sc)
    return out


def table(results: dict) -> str:
    """The comparison table (degrees, servoflap)."""
    lines = [
        f"{'controller':<12} {'reduction %':>11} {'continuous':>11} {'sampled':>9} "
        f"{'steady':>9} {'over limit':>10}"
    ]
    for name, r in results.items():
        s = r.summary
        lines.append(
            f"{name:<12} {s['vibration_reduction_percent']:>11.2f} "
            f"{s['peak_deflection_deg']['servoflap']:>11.6f} "
            f"{s['sampled_peak_deflection_deg']['servoflap']:>9.6f} "
            f"{s['steady_peak_deg']['servoflap']:>9.6f} "
            f"{s['limit_violations']['servoflap']:>10d}"
        )
    return "\n".join(lines)


def plot(results: dict, path: str | None = None):
    """Per revolution: the peak blade deflection at every instant and at the samples only,
    against the limit, zoomed to the last 0.3 deg below it; written to ``path`` if given."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5 * len(results), 3.6), layout="tight")
    axes = fig.subplots(1, len(results), squeeze=False)
    for ax, (name, r) in zip(axes[0], results.items(), strict=True):
        sim = r.simulation
        revs = np.arange(sim.revolutions)
        lim = sim.limits["servoflap"]
        ax.plot(revs, sim.peak_deflection["servoflap"], label="continuous peak")
        ax.plot(revs, sim.sampled_peak_deflection["servoflap"], "--", label="sampled peak")
        ax.axhline(lim, color="k", linewidth=0.8, label="limit")
        ax.set_ylim(lim - 0.3, lim + 0.02)
        ax.set_title(name)
        ax.set_xlabel("revolution")
        ax.set_ylabel("peak blade flap [deg]")
        ax.legend(loc="lower right")
    if path:
        fig.savefig(path, dpi=120)
    return fig


def main(argv=None) -> None:
    """Print the table; ``--plot FILE`` also writes the figure."""
    parser = argparse.ArgumentParser(
        description="The continuous blade peak against the sampled one, beyond capacity."
    )
    parser.add_argument("--plot", metavar="FILE", help="write the figure (PNG)")
    args = parser.parse_args(argv)
    results = runs()
    print(table(results))
    plot(results, args.plot)


if __name__ == "__main__":
    # no command line when sphinx-gallery runs this file (it has no __file__ there)
    main(sys.argv[1:] if "__file__" in globals() else [])

"""
Actuator comparison: swashplate, servoflap and both under four controllers
==========================================================================

The main job of the toolbox (``hhc demo``): on the default study (model CH-47 at mu = 0.2, a
3/rev hub disturbance of 0.05 g CT and 0.02 g CM, CL) close the loop with each actuator set
under the clipped fixed-gain HHC, the RLS-identified HHC, the flap-limited convex allocation
and the LQG, and compare vibration, blade deflections against their limits and the residual
harmonics.  Then check one run's convergence against the loop radius predicted for it.

Run:  ``python examples/compare_actuators.py [OUTDIR]``
"""

from __future__ import annotations

import sys
from pathlib import Path

import hhc
from hhc.analysis.convergence import convergence_history
from hhc.plotting.loop import convergence_plot
from hhc.plotting.study import deflection_plot, harmonics_plot, vibration_plot
from hhc.studies.comparison import table

OUT = Path(sys.argv[1] if len(sys.argv) > 1 else "out")
OUT.mkdir(parents=True, exist_ok=True)

# %%
# Every actuator set x controller on the default study (the periodic rotor is the plant in
# forward flight; the controllers are designed on the LTI model).
result = hhc.compare(hhc.default_study())
print(table(result))

# %%
# Vibration index per revolution (each controller keeps its colour in every figure).
vibration_plot(result).figure.savefig(OUT / "compare_vibration.png")

# %%
# Blade 1's actuator deflection over the whole run (per-revolution envelope) ...
deflection_plot(result).figure.savefig(OUT / "compare_deflection.png")

# %%
# ... and zoomed into the first eight revolutions, where the transient comes closest to a limit.
deflection_plot(result, revolutions=(0, 8)).figure.savefig(OUT / "compare_deflection_zoom.png")

# %%
# The N/rev harmonics of the last revolution, on a log axis: the residuals of the converged
# controllers are many decades below the baseline; those at round-off are marked at the floor.
harmonics_plot(result).figure.savefig(OUT / "compare_harmonics.png")

# %%
# Convergence against prediction: the servoflap runs' distance from their final harmonics
# and command increments, beside rho^k from each loop's predicted radius.
servo = [r for r in result.runs if r.actuators == "servoflap"]
convergence_plot([convergence_history(r) for r in servo]).figure.savefig(
    OUT / "compare_convergence.png"
)
print(f"wrote the figures to {OUT}/")

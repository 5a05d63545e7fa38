"""
Identification: an RLS-identified HHC under a drifting disturbance
==================================================================

The scenario ``examples/identified_hhc_drift.toml``: the controller starts from a T-matrix that
knows only the size of the rotor's response, identifies T online by recursive least squares
with a small probing signal, and meets a disturbance that drifts and then steps at revolution
100.  The figures show the T estimate's error against the true (sampled-data) T update by
update, and the run's time history.

Run:  ``python examples/identified_hhc.py [OUTDIR]``
"""

from __future__ import annotations

import sys
from pathlib import Path

import hhc
from hhc.analysis.identify import identification_history
from hhc.plotting.loop import identification_plot
from hhc.plotting.simulation import harmonic_bar_plot, time_history_plot
from hhc.studies.run import summary_text

OUT = Path(sys.argv[1] if len(sys.argv) > 1 else "out")
OUT.mkdir(parents=True, exist_ok=True)
HERE = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()

# %%
# Run the scenario file.
run = hhc.run_scenario(hhc.load_scenario(HERE / "identified_hhc_drift.toml"))
print(summary_text(run.summary))

# %%
# The T estimate converges within about 25 revolutions; the step at revolution 100 disturbs
# the difference-model regression, which recovers as the forgetting factor lets old data go.
ident = identification_history(run)
print(f"T error: first update {ident.relative_error[0]:.2f}, last {ident.final_error:.3f}")
identification_plot(ident).figure.savefig(OUT / "identification.png")

# %%
# The whole run, and a zoom on the step.
time_history_plot(run).figure.savefig(OUT / "identified_time_history.png")
time_history_plot(run, revolutions=(95, 110)).figure.savefig(OUT / "identified_step.png")
harmonic_bar_plot(run).figure.savefig(OUT / "identified_harmonics.png")

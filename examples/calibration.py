"""
Calibration: fitting the model CH-47 blade to what the thesis states
====================================================================

The thesis prints neither rotor's blade property tables.  The shipped model CH-47 blade is
calibrated (``hhc calibrate``, :mod:`hhc.models.calibrate`) to the stated hover 3/rev thrust
authorities of root pitch and three servoflap spans, the elastic flap frequencies, the node of
the first elastic flap mode and the Lock number, within physically plausible bounds.  This
runs the shipped calibration config, prints the report (residuals, which parameter
combinations the targets determine, correlations) and draws the calibrated blade's servoflap
response for the three spans next to the thesis's hover values.

Run:  ``python examples/calibration.py [OUTDIR]``  (writes the calibrated rotor file there)
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

from hhc.analysis.thrust import bode_data
from hhc.models import rotor_structure
from hhc.models.calibrate import calibrate
from hhc.plotting.model import bode_plot

OUT = Path(sys.argv[1] if len(sys.argv) > 1 else "out")
OUT.mkdir(parents=True, exist_ok=True)
CONFIG = Path(str(resources.files("hhc.models").joinpath("data", "ch47-model.calibration.toml")))

# %%
# The calibration: bounded least squares on log-ratios from two starts, within 500 model
# evaluations (a few seconds).
result = calibrate(CONFIG)
print(result.text())
rotor_file = result.write_rotor(OUT / "ch47-model-calibrated.toml")
print(f"wrote {rotor_file}")

# %%
# The calibrated blade's thrust per degree of servoflap in hover for the thesis's three spans;
# its 3/rev values are the calibration targets (2.05e-3, 3.36e-3 and 1.70e-3 per degree).
st = rotor_structure(str(rotor_file))
spans = ((0.4, 0.6), (0.6, 0.8), (0.8, 1.0))
handle = bode_plot(
    bode_data(st, input="servoflap", mus=(0.0,), flap_spans=spans),
    title="calibrated model CH-47, hover: $C_T/\\sigma$ per degree of servoflap",
)
handle.figure.savefig(OUT / "calibrated_bode.png")

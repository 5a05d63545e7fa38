"""
Model tour: blade modes, thrust authority and the authority map
===============================================================

The rotor model of the model-scale CH-47: its rotating in-vacuo blade modes, the frequency
response of thrust to collective root pitch and servoflap, and the thesis's design question --
where along the blade a 0.2 R servoflap gives the most thrust per degree at 3/rev, and how
forward flight changes that -- as a map over flap centre x advance ratio, root pitch beside it.

Run:  ``python examples/model_tour.py [OUTDIR]``  (figures written to OUTDIR, default out/)
"""

from __future__ import annotations

import sys
from pathlib import Path

from hhc.analysis.modes import modes_table
from hhc.analysis.thrust import (
    authority_map,
    authority_map_table,
    authority_table,
    bode_data,
    thrust_authority_sweep,
)
from hhc.models import rotor_structure
from hhc.plotting.model import authority_map_plot, bode_plot, mode_shape_plot

OUT = Path(sys.argv[1] if len(sys.argv) > 1 else "out")
OUT.mkdir(parents=True, exist_ok=True)

# %%
# The blade: modes and integrals are computed once and reused for every flight condition.
st = rotor_structure("ch47-model")
print(modes_table(st.modes, st.props.summary()))
mode_shape_plot(st.modes, st.props.name).figure.savefig(OUT / "modes.png")

# %%
# Thrust per degree of collective servoflap against frequency, in hover and forward flight;
# the dotted line is 3/rev, the blade-passage frequency of a three-bladed rotor.
bode = bode_data(st, input="servoflap", mus=(0.0, 0.2, 0.4))
bode_plot(bode).figure.savefig(OUT / "bode_servoflap.png")

# %%
# The thesis's three flap spans at 3/rev: (C_T/sigma) per degree and degrees for 0.1 g.
print(
    authority_table(
        thrust_authority_sweep(st, (0.0, 0.2, 0.4), ((0.4, 0.6), (0.6, 0.8), (0.8, 1.0)))
    )
)

# %%
# The authority map: every flap centre from the root cutout to the tip, advance ratio 0..0.4.
# The best centre sits just inboard of the first elastic flap mode's node and hardly moves
# with mu; root pitch, beside it, needs more degrees than the best flap for the same 0.1 g.
amap = authority_map(st)
print(authority_map_table(amap))
authority_map_plot(amap).figure.savefig(OUT / "authority_map.png")
print(f"wrote {OUT}/modes.png, bode_servoflap.png, authority_map.png")

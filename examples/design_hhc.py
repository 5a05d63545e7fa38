"""
HHC design: a T-matrix HHC for the model CH-47 servoflap
========================================================

Design a T-matrix HHC for the model CH-47 servoflap and check it in closed loop.

Run:  ``python examples/design_hhc.py [OUTDIR]``

1. build the rotor model once, the plant at mu = 0.2 with the servoflap actuator;
2. the N/rev T-matrix of the sampled-data loop and the predicted convergence of the relaxed
   update (spectral radius) and its tolerance to model phase error;
3. the closed loop on a 3/rev hub disturbance, with the blade-frame flap limit checked;
4. a time-history plot written to OUTDIR (default out/).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import hhc
from hhc.controllers.tmatrix import HHCWeights, TMatrixController, max_phase_error_deg
from hhc.models import FlightCondition, build_model, rotor_structure
from hhc.plotting.simulation import time_history_plot


def main(outdir: str = "out") -> None:
    structure = rotor_structure("ch47-model")  # modes and integrals, once
    model = build_model(structure, FlightCondition(mu=0.2))
    plant = hhc.make_plant(model, actuators="servoflap")
    dp = hhc.discretize(plant, 64)
    T = dp.tmatrix()  # g per degree, [CT_3c, CT_3s, CM_3c, ...] x [eta_0_3c, eta_0_3s, ...]

    weights = HHCWeights(Wz=1.0, Wu=1e-6, Wdu=0.0)  # T is ~0.03 g/deg: Wu << T^T T
    ctl = TMatrixController(T, weights=weights, alpha=0.7, update_every=2, settle_revs=1)
    print(f"predicted spectral radius {ctl.quasi_static_spectral_radius(T):.3f}")
    print(f"tolerated model phase error +-{max_phase_error_deg(T, weights, alpha=0.7):.1f} deg")

    dist = hhc.HubDisturbance(amplitude=(0.05, 0.02, 0.02), phase_deg=(0.0, 30.0, 60.0))
    res = hhc.simulate(dp, ctl, revolutions=60, disturbance=dist)
    s = res.summary
    print(
        f"vibration {s['baseline_vibration_g']:.4f} g -> {s['final_vibration_g']:.2e} g "
        f"({s['vibration_reduction_percent']:.1f} %), converged by revolution "
        f"{s['converged_rev']}"
    )
    print(
        f"peak flap {s['peak_deflection_deg']['servoflap']:.2f} deg "
        f"(limit {s['limit_deg']['servoflap']} deg), "
        f"violations {s['limit_violations']['servoflap']}"
    )
    print("final command harmonics [deg]:", np.round(res.u_history[-1], 3))
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    handle = time_history_plot(res)
    handle.figure.savefig(out / "design_hhc.png", dpi=110)
    print(f"wrote {out / 'design_hhc.png'}")


if __name__ == "__main__":
    main(*sys.argv[1:2])

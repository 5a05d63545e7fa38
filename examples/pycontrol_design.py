"""
python-control: design a vibration controller and run it in a scenario
======================================================================

The design uses python-control only: the plant comes out of hhc as a ``control.StateSpace`` in
the controllers' units (hub loads in g, commands in degrees, psi-time) with named signals, the
controller is a resonant (internal-model) compensator at N/rev phase-compensated by the plant's
inverse at N/rev, the classical LTI form of HHC (Hall and Wereley 1993),

    C(s) = k [Re(P(jN)^-1) s - Im(P(jN)^-1) N] / (s^2 + N^2),    u = -C y,

whose loop gain near N/rev is that of an integrator of gain k/2 on the N/rev harmonics, and the
closed loop is checked and simulated in python-control.  C follows python-control's
negative-feedback convention (``control.feedback(P, C)``), as the toolbox's compensators
do.  ``ResonantController`` wraps the same design as an hhc controller (a
:class:`hhc.controllers.compensators.StateSpaceController` that designs itself on the
scenario's plant), so ``pycontrol_resonant.toml`` runs it::

    hhc run examples/pycontrol_resonant.toml
    python examples/pycontrol_design.py [OUTDIR]

The second also draws the scenario run's time history (``OUTDIR/pycontrol_time_history.png``,
default ``out/``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import control
import numpy as np

from hhc.controllers.compensators import StateSpaceController
from hhc.options import Option

__all__ = ["ResonantController", "resonant_design"]


#: the examples folder (also when sphinx-gallery runs this file without __file__)
HERE = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()


def resonant_design(plant, gain: float):
    """The resonant compensator for ``plant`` (a python-control system in g, psi-time).

    Parameters
    ----------
    plant : hhc.core.plant.Plant
        The design plant.
    gain : float
        k: the N/rev harmonics converge like exp(-k psi / 2).

    Returns
    -------
    control.StateSpace
        Inputs ``CT, CM, CL`` [g], outputs the plant's commands [deg], psi-time; negative
        feedback, ``u = -C y`` (``control.feedback(P, C)``).
    """
    P = plant.state_space(units="g")  # psi-time, hub loads in g: the controllers' units
    N = plant.harmonic
    M = np.linalg.pinv(P(1j * N))  # (m, p) inverse of the N/rev response
    p = P.noutputs
    # one resonator per hub load: x1' = x2, x2' = -N^2 x1 + y; s/(s^2+N^2) y = x2
    res = control.ss([[0.0, 1.0], [-(N**2), 0.0]], [[0.0], [1.0]], np.eye(2), 0.0)
    R = control.append(*([res] * p))  # outputs [x1, x2] per hub load
    Cx2 = gain * M.real  # on s/(s^2 + N^2) y (u = -C y)
    Cx1 = -gain * N * M.imag  # on N/(s^2 + N^2) y = N x1
    Cout = np.zeros((M.shape[0], 2 * p))
    Cout[:, 0::2], Cout[:, 1::2] = Cx1, Cx2
    return control.ss(
        R.A, R.B, Cout @ R.C, 0.0,
        inputs=P.output_labels, outputs=P.input_labels, name="resonant",
    )  # fmt: skip


class ResonantController(StateSpaceController):
    """Resonant N/rev compensator designed in python-control on the scenario's plant.

    Parameters
    ----------
    system : control.StateSpace
        The compensator (:func:`resonant_design`).
    """

    options = (
        Option("gain", "float", 0.3, "resonant gain k (harmonics converge like exp(-k psi/2))",
               unit="per rad", lo=0.0, hi=1.0, lo_open=True),
    )  # fmt: skip

    @classmethod
    def from_context(cls, context, options):
        """Design on the scenario's plant.

        Parameters
        ----------
        context : hhc.controllers.registry.BuildContext
            The design plant (``context.plant``).
        options : dict
            ``gain``.

        Returns
        -------
        ResonantController
        """
        controller = cls(resonant_design(context.plant, options["gain"]), name="resonant")
        controller.check_signals(context.plant)
        return controller


def main(outdir: str = "out") -> None:
    import hhc
    from hhc.plotting.simulation import time_history_plot  # (matplotlib: only when drawing)
    from hhc.studies.scenario import plant_of

    scenario = hhc.load_scenario(HERE / "pycontrol_resonant.toml")
    plant, dp = plant_of(scenario)
    # design and check in python-control: the sampled loop with the exact ZOH plant
    C = resonant_design(plant, scenario.controller.option("gain"))
    Cd = control.sample_system(C, dp.dt, method="zoh")
    loop = control.feedback(dp.state_space(), Cd)  # u = -C y: python-control's convention
    print(f"sampled closed-loop spectral radius {np.max(np.abs(loop.poles())):.5f} (< 1)")
    # ... and run it in the scenario (the same design, made by ResonantController)
    result = hhc.run_scenario(scenario)
    base, final = result.baseline_vibration_g, result.final_vibration_g
    print(f"vibration {base:.4f} g -> {final:.2e} g")
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    time_history_plot(result).figure.savefig(out / "pycontrol_time_history.png")


if __name__ == "__main__":
    main(*sys.argv[1:2])

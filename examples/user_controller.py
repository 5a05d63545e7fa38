"""
A user controller: your own control law, run by name from a scenario file
=========================================================================

``LeakyHarmonicIntegrator`` is a harmonic (once-per-revolution) controller: at the end of each
revolution it measures the N/rev hub-load harmonics z [g] and updates its N/rev command
harmonics [deg] with a leaky integral law on the least-squares inverse of the plant's T-matrix,

    u <- (1 - leak) u - gain T^+ z,

so that with ``leak = 0`` the vibration converges to the part the inputs cannot reach, and with
``leak > 0`` the command stays bounded even when the model is poor.  It declares its two options
(``options``, validated and documented like a built-in controller's) and designs on the plant
the scenario gives it (``from_context``).  ``user_controller.toml`` names it::

    [controller]
    name = "user_controller:LeakyHarmonicIntegrator"
    gain = 0.5

and runs with ``hhc run examples/user_controller.toml`` (the module is found beside the scenario
file, or anywhere on the Python path).  From Python (which also draws the run's time history,
``OUTDIR/user_controller_time_history.png``, default ``out/``)::

    python examples/user_controller.py [OUTDIR]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from hhc.controllers.base import HarmonicController
from hhc.options import Option

__all__ = ["LeakyHarmonicIntegrator"]


#: the examples folder (also when sphinx-gallery runs this file without __file__)
HERE = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()


class LeakyHarmonicIntegrator(HarmonicController):
    """Leaky integral HHC on the least-squares inverse of the T-matrix.

    Parameters
    ----------
    T : array_like, shape (2p, 2m)
        The plant's N/rev T-matrix [g per deg].
    gain : float
        Integral gain per revolution, in (0, 1].
    leak : float
        Leak per revolution, in [0, 1).
    """

    options = (
        Option("gain", "float", 0.5, "integral gain per revolution", lo=0.0, hi=1.0, lo_open=True),
        Option("leak", "float", 0.0, "leak of the command per revolution", lo=0.0, hi=1.0,
               hi_open=True),
    )  # fmt: skip

    def __init__(self, T, *, gain: float = 0.5, leak: float = 0.0) -> None:
        self.T = np.asarray(T, dtype=float)
        self.gain, self.leak = float(gain), float(leak)
        self.pinv = np.linalg.pinv(self.T)
        self.events = []
        self.reset()

    @classmethod
    def from_context(cls, context, options):
        """Design on the scenario's plant: its sampled-data T-matrix.

        Parameters
        ----------
        context : hhc.controllers.registry.BuildContext
            The design plant (``context.T``).
        options : dict
            ``gain`` and ``leak``, validated.

        Returns
        -------
        LeakyHarmonicIntegrator
        """
        return cls(context.T, **options)

    def reset(self) -> None:
        """Zero command, no events."""
        self.u = np.zeros(self.T.shape[1])
        self.events = []

    def initial_command(self):
        """Zero command."""
        return self.u.copy()

    def update(self, rev, z):
        """The leaky integral update.

        Parameters
        ----------
        rev : int
            Revolution index.
        z : numpy.ndarray, shape (2p,)
            Measured harmonics [g].

        Returns
        -------
        numpy.ndarray, shape (2m,)
        """
        self.u = (1.0 - self.leak) * self.u - self.gain * (self.pinv @ z)
        return self.u.copy()


def main(outdir: str = "out") -> None:
    import hhc
    from hhc.plotting.simulation import time_history_plot  # (matplotlib: only when drawing)

    scenario = hhc.load_scenario(HERE / "user_controller.toml")
    result = hhc.run_scenario(scenario)
    base, final = result.baseline_vibration_g, result.final_vibration_g
    print(f"{scenario.controller.name}: vibration {base:.4f} g -> {final:.2e} g")
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    time_history_plot(result).figure.savefig(out / "user_controller_time_history.png")


if __name__ == "__main__":
    main(*sys.argv[1:2])

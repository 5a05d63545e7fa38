"""A run's convergence against the loop radius predicted before it.

A T-matrix HHC's loop contracts by the exact sampled-data radius rho per update
(:func:`hhc.analysis.loop.loop_spectral_radius`, reported as ``predicted_spectral_radius``
by :func:`hhc.studies.run.run_scenario`), so the distance of the harmonics from their final
value and the command increments fall like rho^k after k updates, i.e. rho^(n / P) after n
revolutions with one update every P revolutions.  An LQG's sampled closed loop contracts by
its per-step radius to the power of the steps per revolution.  :func:`convergence_history`
collects both sides from a run; :func:`hhc.plotting.loop.convergence_plot` draws them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hhc.errors import InputError

__all__ = ["ConvergenceHistory", "convergence_history"]

#: errors below this fraction of the first one are round-off, left out of the rate fit
_ROUND_OFF = 1e-9


@dataclass(frozen=True)
class ConvergenceHistory:
    """Measured convergence of one run and the rate predicted for it.

    Attributes
    ----------
    controller : str
        Registry name of the controller.
    revolutions : numpy.ndarray, shape (R,)
        Revolution index 0 .. R-1.
    error : numpy.ndarray, shape (R,)
        ||z_n - z_final|| [g]: distance of the N/rev harmonics of revolution n from their
        final value (the mean of the last 10 % of the run).
    vibration, baseline : numpy.ndarray, shape (R,)
        Vibration index and open-loop baseline [g].
    update_revolutions : numpy.ndarray, shape (U,)
        Revolutions at which the controller updated (empty for a sampled controller).
    increments : numpy.ndarray, shape (U,)
        ||u_k - u_(k-1)|| [deg], the command change of each update.
    radius : float or None
        The predicted radius per update (per revolution for a sampled controller).
    period : float
        Revolutions per update P (1 for a sampled controller).
    anchor : int
        The revolution at which the prediction starts from the measured error (the first
        update).
    observed_rate : float or None
        The measured contraction per update (log-linear fit of the error at the updates that
        are above round-off), to compare with ``radius``.
    """

    controller: str
    revolutions: np.ndarray
    error: np.ndarray
    vibration: np.ndarray
    baseline: np.ndarray
    update_revolutions: np.ndarray
    increments: np.ndarray
    radius: float | None
    period: float
    anchor: int
    observed_rate: float | None

    @property
    def rate_per_revolution(self) -> float | None:
        """Predicted contraction per revolution, radius ** (1 / period)."""
        if self.radius is None:
            return None
        return float(self.radius ** (1.0 / self.period))

    @property
    def predicted(self) -> np.ndarray:
        """(R,) predicted error envelope: the error at ``anchor`` times rho^((n - anchor) / P)
        (NaN before the anchor, or everywhere without a predicted radius)."""
        n = self.revolutions.astype(float)
        if self.radius is None:
            return np.full(n.shape, np.nan)
        start = float(self.error[self.anchor])
        out = start * self.radius ** ((n - self.anchor) / self.period)
        out[n < self.anchor] = np.nan
        return out

    def as_dict(self) -> dict:
        """JSON-friendly dict."""
        return {
            "controller": self.controller,
            "radius": self.radius,
            "period": self.period,
            "rate_per_revolution": self.rate_per_revolution,
            "observed_rate": self.observed_rate,
            "anchor": self.anchor,
            "error": self.error.tolist(),
            "update_revolutions": self.update_revolutions.tolist(),
            "increments": self.increments.tolist(),
        }


def _fit_rate(x: np.ndarray, e: np.ndarray, floor: float) -> float | None:
    """exp(slope) of log e against x over the points well above the final floor (noise,
    probing, round-off), leaving out the first third of them (the start-up transient)."""
    if e.size == 0 or not np.any(e > 0):
        return None
    keep = np.nonzero(e > max(_ROUND_OFF * e.max(), 10.0 * floor))[0]
    keep = keep[keep.size // 3 :]
    if keep.size < 3 or np.ptp(x[keep]) == 0:
        return None
    return float(math.exp(np.polyfit(x[keep], np.log(e[keep]), 1)[0]))


def convergence_history(run) -> ConvergenceHistory:
    """The convergence of a run next to the radius predicted for its loop.

    Parameters
    ----------
    run : RunResult
        A run (:func:`hhc.studies.run.run_scenario`) of a T-matrix HHC (its summary's
        ``predicted_spectral_radius``, per update) or of an LQG
        (``closed_loop_spectral_radius``, per sample).

    Returns
    -------
    ConvergenceHistory

    Raises
    ------
    InputError
        If ``run`` is not a run result.
    """
    sim = getattr(run, "simulation", None)
    summary = getattr(run, "summary", None)
    if sim is None or not isinstance(summary, dict):
        raise InputError(
            f"convergence_history needs a RunResult (hhc.run_scenario); got {type(run).__name__}"
        )
    z = np.asarray(sim.harmonics, dtype=float)
    R = z.shape[0]
    window = max(1, R // 10)
    z_final = z[-window:].mean(axis=0)
    error = np.linalg.norm(z - z_final[None, :], axis=1)
    floor = float(np.median(error[-window:]))
    ctl = getattr(run, "controller_object", None)
    history = list(getattr(ctl, "history", None) or [])
    updates = np.array([h["rev"] for h in history], dtype=float)
    if history:
        u = np.array([h["u"] for h in history], dtype=float)
        u_prev = np.asarray(history[0]["u_prev"], dtype=float)
        steps = np.diff(np.vstack([u_prev[None, :], u]), axis=0)
        increments = np.linalg.norm(steps, axis=1)
    else:
        increments = np.zeros(0)
    radius, period = summary.get("predicted_spectral_radius"), 1.0
    if radius is not None and updates.size > 1:
        period = float(np.median(np.diff(updates)))
        anchor = int(updates[0])
        observed = _fit_rate(updates, error[updates.astype(int)], floor)
        if observed is not None:
            observed = float(observed**period)  # per update, like the radius
    else:
        rho_step = summary.get("closed_loop_spectral_radius")
        radius = None if rho_step is None else float(rho_step) ** sim.steps_per_rev
        anchor = 0
        observed = _fit_rate(np.arange(R, dtype=float), error, floor)
    scenario = getattr(run, "scenario", None)
    return ConvergenceHistory(
        controller=scenario.controller.name if scenario is not None else "",
        revolutions=np.arange(R),
        error=error,
        vibration=np.asarray(sim.vibration, dtype=float),
        baseline=np.asarray(sim.baseline, dtype=float),
        update_revolutions=updates,
        increments=increments,
        radius=None if radius is None else float(radius),
        period=period,
        anchor=min(anchor, R - 1),
        observed_rate=observed,
    )

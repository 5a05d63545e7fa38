"""Flight condition, trim inflow and Pitt-Peters dynamic inflow (thesis Sec. 2.5, App. C).

Axes and signs follow the thesis: x aft, y starboard, z up; C_M is the pitch moment
(positive nose up, produced by lift over the front of the disk), C_L the roll moment
(positive when the advancing side lifts); lambda is positive down through the disk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hhc.errors import RotorInputError
from hhc.options import Option, Table, document_options

__all__ = [
    "FLIGHT_OPTIONS",
    "FlightCondition",
    "InflowState",
    "pitt_peters_matrices",
    "trim_inflow",
]


#: the flight condition's keys (a scenario's ``[flight]`` table): below alpha_d = -20 deg
#: (strong upflow through the disk, towards the windmill and vortex-ring states where momentum
#: inflow is invalid) the Pitt-Peters model in the disk angle yields unstable inflow dynamics
FLIGHT_OPTIONS = (
    Option("mu", "float", 0.0, "advance ratio V cos(alpha_d) / (Omega R) (thesis Eq. 2.22)",
           lo=0.0, hi=1.0),
    Option(
        "alpha_d_deg", "float", None,
        "disk angle to the free stream (90 = axial flight, 0 = edgewise)", unit="deg",
        lo=-20.0, hi=90.0, default_doc="90 in hover (mu = 0), 0 for mu > 0",
    ),
    Option(
        "ct_sigma", "float", None,
        "blade loading C_T/sigma, at most 0.2 as in rotor files (blade stall near 0.12-0.15; "
        "the model's linear aerodynamics do not stall, so beyond 0.2 its loads mean nothing)",
        lo=0.0, hi=0.2, lo_open=True, default_doc="the rotor file's",
    ),
)  # fmt: skip
_CLIMB = Option(
    "climb_ratio", "float", 0.0, "axial climb velocity ratio V / (Omega R) (axial flight only)",
    lo=0.0,
)  # fmt: skip


@document_options(*FLIGHT_OPTIONS, _CLIMB)
@dataclass(frozen=True)
class FlightCondition:
    """Advance ratio, disk angle and blade loading.

    Parameters
    ----------
    {options}
    """

    mu: float = 0.0
    alpha_d_deg: float | None = None
    ct_sigma: float | None = None
    climb_ratio: float = 0.0

    def __post_init__(self) -> None:
        keys = (*FLIGHT_OPTIONS, _CLIMB)
        given = {o.key: getattr(self, o.key) for o in keys if getattr(self, o.key) is not None}
        Table(given, "flight", "", RotorInputError).read_all(keys)
        if self.alpha_d_deg == 90.0 and self.mu > 0:
            raise RotorInputError(
                "flight alpha_d_deg = 90 (axial flight) needs mu = 0; give climb_ratio for "
                "axial speed, or a disk angle below 90 deg for forward flight"
            )
        c = self.climb_ratio
        if c > 0 and self.alpha_deg != 90.0:
            raise RotorInputError("flight climb_ratio > 0 applies to axial flight (alpha_d = 90)")

    @property
    def alpha_deg(self) -> float:
        """The disk angle used [deg]."""
        if self.alpha_d_deg is not None:
            return float(self.alpha_d_deg)
        return 90.0 if self.mu == 0 else 0.0

    @property
    def axial(self) -> bool:
        return self.alpha_deg == 90.0


@dataclass(frozen=True)
class InflowState:
    """Trim inflow ratios (App. C) and the Pitt-Peters mass-flow parameter v_P (Eq. C.5).

    Inflow ratios are positive down through the disk, in units of Omega R.

    Parameters
    ----------
    mu : float
        Advance ratio.
    alpha_deg : float
        Disk angle used [deg] (:attr:`FlightCondition.alpha_deg`).
    ct : float
        Thrust coefficient C_T (not C_T/sigma).
    lambda_f : float
        Free-stream part of the inflow: mu tan(alpha_d) in forward flight, the climb ratio in
        axial flight.
    lambda_i : float
        Induced inflow (momentum theory).
    v_p : float
        Mass-flow parameter (mu^2 + lambda (lambda + lambda_i)) / sqrt(mu^2 + lambda^2).
    """

    mu: float
    alpha_deg: float
    ct: float
    lambda_f: float
    lambda_i: float
    v_p: float

    @property
    def lam(self) -> float:
        return self.lambda_f + self.lambda_i

    def as_dict(self) -> dict:
        return {
            "mu": self.mu,
            "alpha_d_deg": self.alpha_deg,
            "ct": self.ct,
            "lambda_f": self.lambda_f,
            "lambda_i": self.lambda_i,
            "lambda": self.lam,
            "v_p": self.v_p,
        }


def trim_inflow(flight: FlightCondition, ct: float) -> InflowState:
    """Momentum-theory trim inflow of a flight condition.

    Axial flight Eq. C.6 (hover C.7), forward flight C.8-C.10 iterated (here by Newton's
    method on lambda, started from Eq. C.10).

    Parameters
    ----------
    flight : FlightCondition
        Advance ratio, disk angle and climb ratio (its ``ct_sigma`` is not used here).
    ct : float
        Thrust coefficient C_T = sigma (C_T/sigma), > 0.

    Returns
    -------
    InflowState

    Raises
    ------
    RotorInputError
        If ``ct <= 0`` (or the forward-flight iteration does not converge).
    """
    if not ct > 0:
        raise RotorInputError(f"thrust coefficient C_T = {ct} must be positive")
    mu = float(flight.mu)
    alpha = math.radians(flight.alpha_deg)
    if flight.axial:
        # Eq. C.6 is the *total* inflow lambda = vc/2 + sqrt((vc/2)^2 + CT/2) of momentum theory
        # (Johnson, Helicopter Theory, Sec. 2.4); the induced part is lambda - vc.
        vc = float(flight.climb_ratio)
        lam_f = vc
        lam_i = -vc / 2 + math.sqrt((vc / 2) ** 2 + ct / 2)
    else:
        lam_f = mu * math.tan(alpha)
        lam = lam_f + ct / (2 * math.sqrt(mu**2 + ct / 2))  # Eq. C.10
        for _ in range(50):
            root = math.sqrt(mu**2 + lam**2)
            f = lam - lam_f - ct / (2 * root)
            df = 1 + ct * lam / (2 * root**3)
            step = f / df
            lam -= step
            if abs(step) < 1e-14:
                break
        else:  # pragma: no cover - Newton converges in a handful of steps for CT > 0
            raise RotorInputError("forward-flight inflow iteration did not converge")
        lam_i = lam - lam_f
    lam = lam_f + lam_i
    v_p = (mu**2 + lam * (lam + lam_i)) / math.sqrt(mu**2 + lam**2)
    return InflowState(mu, flight.alpha_deg, ct, lam_f, lam_i, v_p)


def pitt_peters_matrices(state: InflowState) -> tuple[np.ndarray, np.ndarray]:
    """(M_lambda, L_lambda) of App. C (Eqs. C.3, C.4) in the thesis's axes and load order
    [C_T, C_M, C_L] / [lambda_0, lambda_c, lambda_s].

    The off-diagonal entries are taken as printed (both +15 pi/64 sqrt((1-sin a)/(1+sin a)));
    with the thesis's negative M_22 this is the sign pair that keeps the inflow dynamics
    stable in edgewise flight (checked in tests/test_inflow.py), and it makes uniform thrust
    raise the inflow aft (lambda_c > 0), as Glauert's and Coleman's wake models do.

    Parameters
    ----------
    state : InflowState
        Trim inflow; its disk angle and mass-flow parameter v_P set the matrices.

    Returns
    -------
    M, L : numpy.ndarray, shape (3, 3)
        Apparent-mass matrix M_lambda and gain matrix L_lambda (already divided by v_P) of
        ``M_lambda lambda' + L_lambda^-1 lambda = [C_T, C_M, C_L]_aero`` (psi time).
    """
    s = math.sin(math.radians(state.alpha_deg))
    x = 15 * math.pi / 64 * math.sqrt(max(0.0, (1 - s) / (1 + s)))
    L = (
        np.array(
            [
                [0.5, x, 0.0],
                [x, -4 * s / (1 + s), 0.0],
                [0.0, 0.0, 4 / (1 + s)],
            ]
        )
        / state.v_p
    )
    M = np.diag([128 / (75 * math.pi), -16 / (45 * math.pi), 16 / (45 * math.pi)])
    return M, L

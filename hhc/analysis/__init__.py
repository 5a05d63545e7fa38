"""hhc.analysis: what a model or a loop can do, computed without simulating it.

:mod:`.thrust` (thrust authority, (C_T/sigma) per degree of root pitch or servoflap at N/rev,
its map over flap centre x advance ratio, and Bode data), :mod:`.capacity` (the largest
disturbance an actuator set reduces within its limits), :mod:`.lti_error` (the LTI model
against the periodic rotor), :mod:`.identify` (the T-matrix identified from simulation, and
the identification error of an identified controller's run), :mod:`.convergence` (a run's
convergence against the predicted loop radius) and :mod:`.modes` (text views of the blade
modes).
LQG margins are :meth:`hhc.controllers.lqg.LQGController.report`.
"""

from hhc.analysis.capacity import Capacity, disturbance_capacity
from hhc.analysis.identify import identify_tmatrix
from hhc.analysis.lti_error import lti_error_report, lti_hhc_spectral_radius
from hhc.analysis.thrust import (
    AuthorityMap,
    BodeData,
    ThrustAuthority,
    authority_map,
    bode_data,
    thrust_authority,
    thrust_authority_sweep,
)

__all__ = [
    "AuthorityMap",
    "BodeData",
    "Capacity",
    "ThrustAuthority",
    "authority_map",
    "bode_data",
    "disturbance_capacity",
    "identify_tmatrix",
    "lti_error_report",
    "lti_hhc_spectral_radius",
    "thrust_authority",
    "thrust_authority_sweep",
]

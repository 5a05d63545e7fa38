"""hhc.analysis: what a model or a loop can do, computed without simulating it.

:mod:`.thrust` (thrust authority, (C_T/sigma) per degree of root pitch or servoflap at N/rev,
its map over flap centre x advance ratio, and Bode data), :mod:`.capacity` (the largest
disturbance an actuator set reduces within its limits), :mod:`.lti_error` (the LTI model
against the periodic rotor), :mod:`.identify` (the T-matrix identified from simulation, and
the identification error of an identified controller's run), :mod:`.convergence` (a run's
convergence against the predicted loop radius) and :mod:`.modes` (text views of the blade
modes).
LQG margins are :meth:`hhc.controllers.lqg.LQGController.report`.

The names below are imported on first use, so that importing one submodule (as every command
of the command line does) does not import the others and their dependencies.
"""

from __future__ import annotations

from hhc._lazy import lazy_exports

_EXPORTS = {
    "AuthorityMap": "hhc.analysis.thrust",
    "BodeData": "hhc.analysis.thrust",
    "Capacity": "hhc.analysis.capacity",
    "ThrustAuthority": "hhc.analysis.thrust",
    "authority_map": "hhc.analysis.thrust",
    "bode_data": "hhc.analysis.thrust",
    "disturbance_capacity": "hhc.analysis.capacity",
    "identify_tmatrix": "hhc.analysis.identify",
    "lti_error_report": "hhc.analysis.lti_error",
    "lti_hhc_spectral_radius": "hhc.analysis.lti_error",
    "thrust_authority": "hhc.analysis.thrust",
    "thrust_authority_sweep": "hhc.analysis.thrust",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)

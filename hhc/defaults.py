"""The toolbox's default values, each in one place.

The scenario option schema (:mod:`hhc.studies.schema`), the plant (:mod:`hhc.core.plant`), the
comparison and the command line all take their defaults from here, so they cannot drift.

Sources of the numbers: the swashplate servo (8/rev, damping 0.7, +-3 deg root pitch, Shaw et
al. 1989 HHC tests) and the servoflap actuator (10/rev, damping 0.7, +-5 deg, thesis Ch. 1) are
described in :mod:`hhc.core.plant`; the default study disturbance in
:mod:`hhc.studies.comparison`.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "CAPACITY_REDUCTION",
    "DASK_TIMEOUT_S",
    "HHC_DESIGN",
    "HUB_DISTURBANCE_G",
    "HUB_DISTURBANCE_PHASE_DEG",
    "LQG_DESIGN",
    "MEMORY_BUDGET_BYTES",
    "N_ELEMENTS",
    "N_MODES",
    "SERVOFLAP_BANDWIDTH_PER_REV",
    "SERVOFLAP_DAMPING",
    "SERVOFLAP_LIMIT_DEG",
    "STEPS_PER_REV",
    "STUDY_MU",
    "STUDY_REVOLUTIONS",
    "STUDY_ROTOR",
    "SWASHPLATE_BANDWIDTH_PER_REV",
    "SWASHPLATE_DAMPING",
    "SWASHPLATE_LIMIT_DEG",
    "WIDE_T_WU",
]

#: samples per revolution of the sampled-data loop (zero-order-held commands, sampled loads)
STEPS_PER_REV = 64

#: blade modes kept by the modal reduction, and finite elements along the blade (at least)
N_MODES = 9
N_ELEMENTS = 40

#: swashplate (root-pitch) servo: natural frequency [per rev], damping ratio, blade limit [deg]
SWASHPLATE_BANDWIDTH_PER_REV = 8.0
SWASHPLATE_DAMPING = 0.7
SWASHPLATE_LIMIT_DEG = 3.0

#: servoflap actuator: natural frequency [per rev], damping ratio, blade limit [deg]
SERVOFLAP_BANDWIDTH_PER_REV = 10.0
SERVOFLAP_DAMPING = 0.7
SERVOFLAP_LIMIT_DEG = 5.0

#: the default study (``hhc compare``, ``hhc demo``, ``hhc sweep``): rotor, advance ratio,
#: revolutions, and the N/rev hub disturbance (CT, CM, CL) in g units with its phases [deg]
STUDY_ROTOR = "ch47-model"
STUDY_MU = 0.2
STUDY_REVOLUTIONS = 60
HUB_DISTURBANCE_G = (0.05, 0.02, 0.02)
HUB_DISTURBANCE_PHASE_DEG = (0.0, 0.0, 0.0)

#: memory a single computation (run, discretization, mesh, allocator, sweep) may plan to use
#: [bytes]; raise it with the environment variable HHC_MEMORY_BUDGET (:mod:`hhc._limits`)
MEMORY_BUDGET_BYTES = 2 * 2**30

#: reduction that defines the disturbance capacity (largest disturbance reduced this much)
CAPACITY_REDUCTION = 0.9

#: a dask sweep waits this long [s] for its scheduler, and for a live worker whenever it has none
DASK_TIMEOUT_S = 60.0

#: the LQG design (:class:`hhc.controllers.lqg.LQGDesign`): weights [g, deg], noise intensities,
#: internal-model damping, DC washout corner [per rev], internal-model harmonic (None: N)
LQG_DESIGN: dict[str, Any] = {
    "q_vib": 1.0,
    "r_u": 0.01,
    "q_state": 0.0,
    "process_noise": 1.0,
    "measurement_noise": 1.0,
    "input_noise": 100.0,
    "disturbance_damping": 0.0,
    "washout_per_rev": 0.3,
    "harmonic": None,
}

#: the T-matrix HHC design (:class:`hhc.controllers.HHCDesign`, the registry's HHC options,
#: :class:`hhc.controllers.TMatrixController`): relaxation, timing [rev] and cost weights (wz
#: [1/g^2]; wu, wdu relative to ``trace(T' Wz T) / 2m`` in a design, absolute [1/deg^2] in a
#: controller).  Update every revolution without waiting, half the step to the estimated
#: optimum, no control weight: the robust design of :mod:`hhc.analysis.loop_design` (it
#: converges for +-40 deg phase and x0.9-1.1 gain error of the model on both built-in rotors
#: at mu = 0 to 0.3, where alpha = 1 diverges)
HHC_DESIGN: dict[str, Any] = {
    "alpha": 0.5,
    "settle_revs": 0,
    "update_every": 1,
    "average": False,
    "wz": 1.0,
    "wu": 0.0,
    "wdu": 0.0,
}

#: the automatic control weight of a wide T (T'T singular: more inputs than it resolves, e.g.
#: swashplate and servoflap together), relative to ``trace(T' Wz T) / 2m``: it picks the
#: (nearly) minimum-norm cancelling command and leaves < 0.01 % of the vibration
WIDE_T_WU = 1e-4

"""hhc.models: rotor physics.

Data flow: blade properties (:mod:`.properties`) -> finite elements (:mod:`.fem`) -> modes
(:mod:`.modes`) -> rotor integrals (:mod:`.integrals`) -> MBC matrices (:mod:`.mbc`) and inflow
(:mod:`.inflow`) -> LTI state space (:mod:`.statespace`).
"""

from hhc.errors import ModelError, RotorInputError

from .inflow import FlightCondition, InflowState, pitt_peters_matrices, trim_inflow
from .modes import BladeModes, blade_modes
from .properties import (
    BUILTIN_ROTORS,
    NondimensionalBlade,
    RotorProperties,
    Servoflap,
    load_rotor,
    nondimensional,
    rotor_file_text,
    rotor_from_dict,
)
from .statespace import RotorModel, RotorStructure, build_model, rotor_structure

__all__ = [
    "BUILTIN_ROTORS",
    "BladeModes",
    "FlightCondition",
    "InflowState",
    "ModelError",
    "NondimensionalBlade",
    "RotorInputError",
    "RotorModel",
    "RotorProperties",
    "RotorStructure",
    "Servoflap",
    "blade_modes",
    "build_model",
    "load_rotor",
    "nondimensional",
    "pitt_peters_matrices",
    "rotor_file_text",
    "rotor_from_dict",
    "rotor_structure",
    "trim_inflow",
]

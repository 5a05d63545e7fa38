"""An actuator subset of a plant and of its discretization, cut out of those with all actuators.

The actuators are in series with the rotor and driven only by their own commands: the state
equations of a group's actuator have no rotor or other-actuator terms, and no other group's
command enters them.  Ordered as [rotor, kept actuators, dropped actuators], every matrix of the
plant with all actuators (A(psi), its exponentials, the per-step maps, their products over a
revolution) is block upper triangular, and its [rotor, kept] block is the same matrix of the
plant with the kept actuators only.  So the exact discretization of a plant with fewer actuators
is the corresponding rows and columns of the discretization with all of them (to the
discretization's tolerance, here round-off), which is what :func:`actuator_subset` returns for
the LTI and the periodic plant, and :func:`subset_plant` is the continuous plant with fewer
actuators built from the one with all (the periodic rotor is reused, not rebuilt).  A sweep or
a comparison over actuator sets so integrates the periodic rotor once per rotor and flight
condition instead of once per actuator set (:func:`hhc.studies.scenario.plant_of`).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from hhc.core.discrete import DiscretePlant, PeriodicDiscretePlant
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import ACTUATOR_CHOICES, Plant, make_plant
from hhc.errors import InputError

__all__ = ["actuator_subset", "subset_plant"]


def _n_rotor(plant) -> int:
    if isinstance(plant, PeriodicPlant):
        return plant.n_rotor_states
    return dict(plant.info.get("blocks", [])).get("rotor", 0)


def subset_plant(plant, actuators: str):
    """The plant with the actuator set ``actuators``, built from ``plant`` with more actuators.

    Parameters
    ----------
    plant : hhc.core.plant.Plant or hhc.core.periodic.PeriodicPlant
        A plant whose actuator groups include those of ``actuators`` (usually ``"both"``).
    actuators : {"swashplate", "servoflap", "both"}
        The actuator set to keep.

    Returns
    -------
    Plant or PeriodicPlant
        The same as ``make_plant(plant.model, actuators=actuators, ...)`` (or its
        :meth:`~hhc.core.periodic.PeriodicPlant.of`) with the actuator settings of ``plant``,
        its periodic rotor shared rather than rebuilt.

    Raises
    ------
    InputError
        If ``actuators`` is unknown or asks for a group ``plant`` does not have.
    """
    if actuators not in ACTUATOR_CHOICES:
        raise InputError(f"actuators = {actuators!r}; allowed: {', '.join(ACTUATOR_CHOICES)}")
    if not isinstance(plant, Plant | PeriodicPlant):
        raise InputError("subset_plant needs a Plant or a PeriodicPlant")
    settings: dict[str, Any] = {}
    for g in plant.groups:
        settings["swashplate" if g.name == "swashplate" else "servoflap"] = g.actuator
    missing = [
        a for a in ("swashplate", "servoflap") if actuators in (a, "both") and a not in settings
    ]
    if missing:
        raise InputError(f"subset_plant: the plant has no {missing[0]} to keep")
    lti = plant.lti if isinstance(plant, PeriodicPlant) else plant
    sub = make_plant(lti.model, actuators=actuators, **settings)
    if isinstance(plant, Plant):
        return sub
    return PeriodicPlant.of(sub, rotor=plant.rotor)  # the periodic rotor shared, not rebuilt


def actuator_subset(dp: DiscretePlant, plant) -> DiscretePlant:
    """The discretization of ``plant`` cut out of ``dp``, whose plant has all its actuators.

    Parameters
    ----------
    dp : hhc.core.discrete.DiscretePlant or hhc.core.discrete.PeriodicDiscretePlant
        Discretization of a plant with every actuator group of ``plant`` (and others).
    plant : hhc.core.plant.Plant or hhc.core.periodic.PeriodicPlant
        The same rotor and flight condition with some of those groups (same actuator settings),
        e.g. :func:`subset_plant` of ``dp.plant``, of the same kind as ``dp.plant``.

    Returns
    -------
    DiscretePlant or PeriodicDiscretePlant
        The maps of ``plant``: those of ``dp`` on its rotor and kept actuator states and its
        kept commands (module docstring); the same as ``discretize(plant, K)`` to the
        tolerance of ``dp``.

    Raises
    ------
    InputError
        If ``plant`` is not a subset of ``dp.plant`` (another rotor, another actuator, or a
        group ``dp.plant`` does not have).
    """
    periodic = isinstance(dp, PeriodicDiscretePlant)
    kinds = (PeriodicPlant,) if periodic else (Plant,)
    if not isinstance(dp, DiscretePlant) or not isinstance(plant, kinds):
        raise InputError(
            "actuator_subset needs a DiscretePlant and a Plant (or a PeriodicDiscretePlant and "
            "a PeriodicPlant)"
        )
    full = dp.plant
    nz = _n_rotor(full)
    same_rotor = (
        _n_rotor(plant) == nz
        and plant.state_names[:nz] == full.state_names[:nz]
        and plant.model.flight == full.model.flight
        and plant.model.inflow_model == full.model.inflow_model
        and np.array_equal(plant.model.A, full.model.A)
        and np.array_equal(plant.model.B, full.model.B)
    )
    if not same_rotor:
        raise InputError(
            "actuator_subset: the plant's rotor, flight condition or flaps are not those of the "
            "discretized plant; discretize it (discretize)"
        )
    index = {g.name: (i, g) for i, g in enumerate(full.groups)}
    states, inputs = list(range(nz)), list[int]()
    for g in plant.groups:
        if g.name not in index or index[g.name][1].actuator != g.actuator:
            raise InputError(
                f"actuator_subset: actuator group {g.name!r} (with its settings) is not one of "
                f"the discretized plant's: {', '.join(index)}"
            )
        i, fg = index[g.name]
        states += range(nz + 6 * i, nz + 6 * i + 6)
        inputs += fg.index
    I, J = np.array(states), np.array(inputs)
    if tuple(full.state_names[k] for k in I) != plant.state_names:
        raise InputError("actuator_subset: the plant's states are not a subset of the plant's")
    J2 = np.column_stack([2 * J, 2 * J + 1]).ravel()  # command harmonics (cos, sin) per input

    def rows_cols(a, rows, cols):  # (..., r, c) -> (..., rows, cols), copies of the entries
        if a is None:
            return None
        if not isinstance(rows, slice):  # np.take: some 3 x the fancy index's speed
            a = np.take(a, rows, axis=-2)
        return np.take(a, cols, axis=-1)

    Phi_rev = rows_cols(dp.Phi_rev, I, I)
    cut = {
        "plant": plant,
        "Phi": rows_cols(dp.Phi, I, I),
        "Gamma": rows_cols(dp.Gamma, I, J),
        "G_air": dp.G_air[:, I],
        "S": rows_cols(dp.S, J, J2),
        "Phi_rev": Phi_rev,
        "L_u": rows_cols(dp.L_u, I, J2),
        "L_air": dp.L_air[I],
        "O": dp.O[..., I],
        "H_u": dp.H_u[..., J2],
        "O_pos": rows_cols(dp.O_pos, J, I),
        "Hpos_u": rows_cols(dp.Hpos_u, J, J2),
        "Hpos_air": dp.Hpos_air[:, J],
        "actuator_states": np.arange(nz, I.size),
        "Z_x": dp.Z_x[:, I],
        "Z_u": dp.Z_u[:, J2],
    }
    if isinstance(dp, PeriodicDiscretePlant):
        info = dict(dp.maps_info)
        info["floquet_spectral_radius"] = float(np.abs(np.linalg.eigvals(Phi_rev)).max())
        info["cut_from"] = full.info.get("actuators")
        every = slice(None)
        cut |= {  # (the continuous-command maps are None unless computed)
            "Phi_j": rows_cols(dp.Phi_j, I, I),
            "Gamma_j": rows_cols(dp.Gamma_j, I, J),
            "C_j": dp.C_j[..., I],
            "D_j": dp.D_j[..., J],
            "G_cmd": rows_cols(dp.G_cmd, I, J2),
            "L_cmd": rows_cols(dp.L_cmd, I, J2),
            "Z_cmd": rows_cols(dp.Z_cmd, every, J2),
            "H_cmd": rows_cols(dp.H_cmd, every, J2),
            "Hpos_cmd": rows_cols(dp.Hpos_cmd, J, J2),
            "maps_info": info,
        }
    return dataclasses.replace(dp, **cut)

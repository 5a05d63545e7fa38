"""How far the thesis's LTI model is from the periodic rotor it approximates, per advance ratio.

:func:`hhc.models.periodic.lti_error` compares the N/rev T-matrices of the constant-coefficient
(MBC) model and of the blade-by-blade linear time-periodic rotor; :func:`lti_error_report` adds,
per actuator, the spectral radius of a fixed-gain HHC designed on the LTI T and run on the
periodic rotor (the quasi-static update map, Johnson 1982): below one, an HHC designed on the
LTI model still converges on the rotor; and the periodic rotor's Floquet multipliers
(:func:`hhc.models.ltp.floquet_multipliers`) with its least-damped exponent, against the LTI
model's least-damped eigenvalue.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hhc.conventions import tmatrix_from_response

__all__ = ["lti_error_report", "lti_error_table", "lti_hhc_spectral_radius"]


def lti_hhc_spectral_radius(structure, mu: float) -> dict[str, float]:
    """Spectral radius of an LTI-designed fixed-gain HHC on the periodic rotor, per actuator.

    The HHC has alpha = 1, Wz = I in g units and Wu = 0; its model is the LTI T-matrix and the
    plant the periodic one (rotor only, continuous harmonic response).

    Parameters
    ----------
    structure : hhc.models.RotorStructure
        The rotor.
    mu : float
        Advance ratio (edgewise flight).

    Returns
    -------
    dict
        ``{"swashplate": rho, "servoflap": rho}``.
    """
    from hhc.controllers.hhc import HHCWeights, update_map
    from hhc.models import FlightCondition, build_model
    from hhc.models.periodic import periodic_tmatrix

    flight = FlightCondition(float(mu))
    model = build_model(structure, flight)
    n = structure.props.blades
    T_lti = tmatrix_from_response(model.frequency_response([float(n)])[0][:3])
    T_per = periodic_tmatrix(structure, flight)
    e = structure.props.hinge_offset
    g = np.repeat([1.0, e, e], 2)  # common row scaling of the g units (C_T0 cancels)
    T_lti, T_per = T_lti / g[:, None], T_per / g[:, None]
    out = {}
    for name, cols in (("swashplate", slice(0, 6)), ("servoflap", slice(6, 12))):
        _, rho = update_map(T_per[:, cols], T_lti[:, cols], HHCWeights(1.0, 0.0, 0.0), 1.0)
        out[name] = float(rho)
    return out


def lti_error_report(rotor, mus: Sequence[float]) -> list[dict]:
    """:func:`hhc.models.periodic.lti_error` rows, each with ``hhc_spectral_radius`` added.

    Parameters
    ----------
    rotor : str, RotorProperties or RotorStructure
        The rotor.
    mus : sequence of float
        Advance ratios.

    Returns
    -------
    list of dict
        Per advance ratio: the comparison of :func:`hhc.models.periodic.lti_error`,
        ``hhc_spectral_radius`` (per actuator), ``floquet`` (the periodic rotor's Floquet
        multipliers over one revolution, their spectral radius and the least-damped exponent
        [per rev]) and ``lti_least_damped_eigenvalue_per_rev`` (the LTI model's largest real
        part of its eigenvalues, per rev, comparable with the exponent).
    """
    from hhc.models import FlightCondition, RotorStructure, build_model, rotor_structure
    from hhc.models.ltp import floquet_multipliers
    from hhc.models.periodic import lti_error

    st = rotor if isinstance(rotor, RotorStructure) else rotor_structure(rotor)
    rows = lti_error(st, mus)
    for r in rows:
        r["hhc_spectral_radius"] = lti_hhc_spectral_radius(st, r["mu"])
        flight = FlightCondition(float(r["mu"]))
        fl = floquet_multipliers(st, flight)
        r["floquet"] = fl.as_dict()
        # eigenvalues in nondimensional time psi = Omega t, i.e. per rev like the exponents
        r["lti_least_damped_eigenvalue_per_rev"] = float(
            np.max(build_model(st, flight).eigenvalues().real)
        )
    return rows


def lti_error_table(rows: Sequence[dict], rotor_name: str) -> str:
    """Readable table of :func:`lti_error_report` rows (``hhc lti-error``).

    Parameters
    ----------
    rows : sequence of dict
        Report rows.
    rotor_name : str
        Rotor name for the title.

    Returns
    -------
    str
    """
    head = (
        f"{'mu':>5} {'rel T diff':>10} {'CT row':>8} {'CM row':>8} {'CL row':>8}  "
        f"{'CT/th0 %':>8} {'deg':>6}  {'CT/eta0 %':>9} {'deg':>6}  {'rho sw':>6} {'rho fl':>6}"
        f"  {'Floquet':>8} {'s_max':>7} {'LTI':>7}  worst channel"
    )
    lines = [f"LTI (constant-coefficient MBC) vs periodic rotor, {rotor_name}, N/rev", head]
    for r in rows:
        rr = r["row_rel"]
        lines.append(
            f"{r['mu']:5.2f} {r['rel_frobenius']:10.2e} {rr['CT']:8.2e} {rr['CM']:8.2e} "
            f"{rr['CL']:8.2e}  {r['ct_theta0_mag_pct']:8.3f} {r['ct_theta0_phase_deg']:6.2f}  "
            f"{r['ct_eta0_mag_pct']:9.3f} {r['ct_eta0_phase_deg']:6.2f}  "
            f"{r['hhc_spectral_radius']['swashplate']:6.3f} "
            f"{r['hhc_spectral_radius']['servoflap']:6.3f}  "
            f"{r['floquet']['spectral_radius']:8.4f} "
            f"{r['floquet']['least_damped_exponent_per_rev']:7.4f} "
            f"{r['lti_least_damped_eigenvalue_per_rev']:7.4f}  "
            f"{r['worst_channel']} {100 * r['worst_channel_rel']:.1f} %"
        )
    lines.append(
        "rho: spectral radius of a fixed-gain HHC (alpha = 1) designed on the LTI T and run on "
        "the periodic rotor, swashplate / servoflap (< 1: converges); Floquet: the periodic "
        "rotor's largest multiplier modulus per revolution, s_max its least-damped exponent "
        "[1/rev], LTI the LTI model's least-damped eigenvalue real part [1/rev]"
    )
    return "\n".join(lines)

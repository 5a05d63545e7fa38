"""How far the thesis's LTI model is from the periodic rotor it approximates, per advance ratio.

:func:`lti_error` compares the N/rev T-matrices of the constant-coefficient (MBC) model
(:func:`lti_tmatrix`) and of the blade-by-blade linear time-periodic rotor
(:func:`hhc.models.periodic.periodic_tmatrix`); :func:`lti_error_report` adds, per actuator, the
spectral radius of a fixed-gain HHC designed on the LTI T and run on the periodic rotor (the
quasi-static update map, Johnson 1982): below one, an HHC designed on the LTI model still
converges on the rotor; and the periodic rotor's Floquet multipliers
(:func:`hhc.models.ltp.floquet_multipliers`) with its least-damped exponent, against the LTI
model's least-damped eigenvalue.

T-matrix conventions (docs/conventions.md): rows [CT_hc, CT_hs, CM_hc, CM_hs, CL_hc, CL_hs],
columns [x1_hc, x1_hs, x2_hc, x2_hs, ...]; coefficient units per degree.  The LTI T-matrix has
blocks [[g_r, g_i], [-g_i, g_r]]; a periodic 2x2 block is a direct part plus an "image" part,
y = g u + g_img conj(u) with phasors u = u_c - i u_s, y = y_c - i y_s (:func:`split_block`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hhc.controllers.tmatrix import HHCWeights, update_map
from hhc.conventions import tmatrix_from_response
from hhc.models import FlightCondition, build_model, rotor_structure
from hhc.models.ltp import floquet_multipliers
from hhc.models.periodic import (
    default_harmonic,
    periodic_rotor,
    periodic_tmatrix,
)

__all__ = [
    "lti_error",
    "lti_error_report",
    "lti_error_table",
    "lti_hhc_spectral_radius",
    "lti_tmatrix",
    "split_block",
]


def lti_tmatrix(
    rotor_or_structure, flight=None, *, harmonic=None, flaps=None, inflow: str = "dynamic"
) -> np.ndarray:
    """The LTI model's T-matrix (6, 6 (1 + n_flaps)) at ``harmonic`` (default N/rev): rows C_T,
    C_M, C_L of :meth:`RotorModel.frequency_response` per degree, blocks
    [[g_r, g_i], [-g_i, g_r]].

    Parameters
    ----------
    rotor_or_structure : str, RotorProperties or RotorStructure
        The rotor.
    flight : FlightCondition or float, optional
        Flight condition or advance ratio mu (default hover).
    harmonic : int, optional
        Fixed-frame harmonic (per rev); default the blade count N.
    flaps : list of (float, float), optional
        Servoflap spans r/R overriding the rotor file's.
    inflow : str, optional
        ``"dynamic"``, ``"quasi-static"`` or ``"off"``.

    Returns
    -------
    numpy.ndarray, shape (6, 6 (1 + n_flaps))
        Hub-load coefficients per degree of input.
    """
    st = rotor_structure(rotor_or_structure)
    model = build_model(st, flight, flaps=flaps, inflow=inflow)
    h = st.props.blades if harmonic is None else int(harmonic)
    G = model.frequency_response([h])[0, :3, :]
    return tmatrix_from_response(G)


def split_block(B: np.ndarray) -> tuple[complex, complex]:
    """(g, g_img) of a real 2x2 harmonic block: y = g u + g_img conj(u) with phasors
    u = u_c - i u_s, y = y_c - i y_s.  An LTI block [[g_r, g_i], [-g_i, g_r]] has g_img = 0.

    Parameters
    ----------
    B : array_like, shape (2, 2)
        Real block mapping (u_c, u_s) to (y_c, y_s).

    Returns
    -------
    g, g_img : complex
        Direct and image gains.
    """
    (a, b), (c, d) = np.asarray(B, dtype=float)
    return 0.5 * ((a + d) + 1j * (b - c)), 0.5 * ((a - d) - 1j * (b + c))


def _phase_sweep_error(Bp: np.ndarray, g_lti: complex, n: int = 721) -> tuple[float, float]:
    """Worst magnitude error [%] and phase error [deg] of the periodic block ``Bp`` against the
    LTI gain ``g_lti`` over all input phases: the gain seen by u = e^{i phi} is
    g + g_img e^{-2 i phi}."""
    g, gi = split_block(Bp)
    phi = np.linspace(0.0, np.pi, n)
    ge = g + gi * np.exp(-2j * phi)
    mag = 100.0 * (np.abs(ge) - abs(g_lti)) / abs(g_lti)
    ph = np.degrees(np.angle(ge / g_lti))
    return float(mag[np.argmax(np.abs(mag))]), float(ph[np.argmax(np.abs(ph))])


def lti_error(
    rotor,
    mus,
    *,
    flaps=None,
    harmonic=None,
    inflow: str = "dynamic",
    ct_sigma: float | None = None,
    n_harmonics: int | None = None,
) -> list[dict]:
    """LTI (constant-coefficient MBC) error against the periodic rotor for each advance ratio.

    For each mu (edgewise flight, hover axial at mu = 0): ``rel_frobenius`` =
    ||T_periodic - T_LTI||_F / ||T_LTI||_F over the C_T, C_M, C_L rows and all inputs (per
    degree), and for the C_T row with root-pitch collective (``theta_0``) and servoflap
    collective (``eta_0``, the first flap): the largest magnitude difference [%] and phase
    difference [deg] of the N/rev thrust gain over all input phases (the cosine and sine columns
    included), the relative difference of the direct gain g and the image-gain ratio
    |g_img| / |g_LTI| (see :func:`split_block`).

    The Frobenius measure is dominated by the large C_T entries; small channels can be far
    worse, so each row also carries ``row_rel`` {C_T, C_M, C_L} (relative Frobenius error of
    that output row) and ``worst_channel`` / ``worst_channel_rel``: the output/input pair with
    the largest relative error of its 2x2 block, ||B_p - B_LTI||_F / ||B_LTI||_F (channels that
    vanish in the LTI model are skipped).

    Parameters
    ----------
    rotor : str, RotorProperties or RotorStructure
        The rotor.
    mus : iterable of float
        Advance ratios.
    flaps : list of (float, float), optional
        Servoflap spans r/R overriding the rotor file's.
    harmonic : int, optional
        Fixed-frame harmonic (per rev); default the blade count N.
    inflow : str, optional
        ``"dynamic"``, ``"quasi-static"`` or ``"off"``.
    ct_sigma : float, optional
        Blade loading C_T/sigma; ``None`` takes the rotor file's value.
    n_harmonics : int, optional
        Fixed harmonic-balance truncation K (default: automatic, see
        :func:`periodic_tmatrix`).

    Returns
    -------
    list of dict
        One row per advance ratio: ``mu``, ``rel_frobenius``, ``n_harmonics``, ``row_rel``,
        ``worst_channel``, ``worst_channel_rel`` and, for ``theta0`` and ``eta0``,
        ``ct_<name>_mag_pct``, ``ct_<name>_phase_deg``, ``ct_<name>_direct_rel`` and
        ``ct_<name>_image_ratio``.
    """
    st = rotor_structure(rotor)
    out = []
    for mu in mus:
        fl = FlightCondition(float(mu), ct_sigma=ct_sigma)
        system = periodic_rotor(st, fl, flaps=flaps, inflow=inflow)
        h = default_harmonic(system, harmonic)
        Tp, info = periodic_tmatrix(system, harmonic=h, n_harmonics=n_harmonics, return_info=True)
        Tl = lti_tmatrix(st, fl, harmonic=h, flaps=flaps, inflow=inflow)
        row = {
            "mu": float(mu),
            "rel_frobenius": float(np.linalg.norm(Tp - Tl) / np.linalg.norm(Tl)),
            "n_harmonics": info["n_harmonics"],
            "row_rel": {
                out_name: float(
                    np.linalg.norm(Tp[2 * i : 2 * i + 2] - Tl[2 * i : 2 * i + 2])
                    / np.linalg.norm(Tl[2 * i : 2 * i + 2])
                )
                for i, out_name in enumerate(("CT", "CM", "CL"))
            },
        }
        worst = (0.0, "")
        for i, out_name in enumerate(("CT", "CM", "CL")):
            for j, in_name in enumerate(system.input_names):
                blk = (slice(2 * i, 2 * i + 2), slice(2 * j, 2 * j + 2))
                ref = np.linalg.norm(Tl[blk])
                if ref <= 1e-8 * np.linalg.norm(Tl[2 * i : 2 * i + 2]):
                    continue  # zero in the LTI model by symmetry, e.g. hover C_T/theta_c
                r = float(np.linalg.norm(Tp[blk] - Tl[blk]) / ref)
                worst = max(worst, (r, f"{out_name}/{in_name}"))
        row["worst_channel"], row["worst_channel_rel"] = worst[1], worst[0]
        for name, col in (("theta0", 0), ("eta0", 3)):
            Bp = Tp[0:2, 2 * col : 2 * col + 2]
            gl = split_block(Tl[0:2, 2 * col : 2 * col + 2])[0]
            g, gi = split_block(Bp)
            mag, ph = _phase_sweep_error(Bp, gl)
            row[f"ct_{name}_mag_pct"] = mag
            row[f"ct_{name}_phase_deg"] = ph
            row[f"ct_{name}_direct_rel"] = float(abs(g - gl) / abs(gl))
            row[f"ct_{name}_image_ratio"] = float(abs(gi) / abs(gl))
        out.append(row)
    return out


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
    flight = FlightCondition(float(mu))
    T_lti = lti_tmatrix(structure, flight)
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
    """:func:`lti_error` rows, each with ``hhc_spectral_radius`` added.

    Parameters
    ----------
    rotor : str, RotorProperties or RotorStructure
        The rotor.
    mus : sequence of float
        Advance ratios.

    Returns
    -------
    list of dict
        Per advance ratio: the comparison of :func:`lti_error`,
        ``hhc_spectral_radius`` (per actuator), ``floquet`` (the periodic rotor's Floquet
        multipliers over one revolution, their spectral radius and the least-damped exponent
        [per rev]) and ``lti_least_damped_eigenvalue_per_rev`` (the LTI model's largest real
        part of its eigenvalues, per rev, comparable with the exponent).
    """
    st = rotor_structure(rotor)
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

"""What the aerodynamic options of issue 22 change: authority and T-matrix, side by side.

:func:`authority_change` pairs the thrust authority (Table 4.1 quantities: 3/rev C_T/sigma per
degree of collective root pitch and servoflap) of a rotor on its aerodynamic options with the
same cases on a reference set (default: quasi-steady airloads, the same inflow forcing);
:func:`authority_change_table` prints them with the gain ratio and the phase change (what
``hhc authority --aero unsteady`` shows).  :func:`tmatrix_change` gives, per entry of the 3 x 3
block [C_T, C_M, C_L] x [eta_0, eta_c, eta_s] (or the root pitch's) of the LTI T-matrix, the
gain ratio and phase change between two aerodynamic option sets (``docs/unsteady-aerodynamics.md``).
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hhc.analysis.thrust import ThrustAuthority, span_label, thrust_authority_sweep
from hhc.conventions import HUB_OUTPUTS
from hhc.errors import InputError
from hhc.models import FlightCondition, build_model, rotor_structure
from hhc.models.properties import Aerodynamics

__all__ = [
    "AuthorityChange",
    "authority_change",
    "authority_change_table",
    "tmatrix_change",
]


def _phase_change_deg(new: complex, ref: complex) -> float:
    """Phase of new / ref in degrees (-180, 180]; NaN for a zero reference."""
    if ref == 0 or new == 0:
        return math.nan
    return math.degrees(cmath.phase(new / ref))


@dataclass(frozen=True)
class AuthorityChange:
    """One (mu, flap span) case on two aerodynamic option sets.

    Parameters
    ----------
    case : ThrustAuthority
        The authority on the rotor's aerodynamic options.
    reference : ThrustAuthority
        The same case on the reference options.
    aero, reference_aero : str
        Labels of the two option sets (:meth:`Aerodynamics.label`).
    """

    case: ThrustAuthority
    reference: ThrustAuthority
    aero: str
    reference_aero: str

    @property
    def root_pitch_ratio(self) -> float:
        return self.case.root_pitch_per_deg / self.reference.root_pitch_per_deg

    @property
    def servoflap_ratio(self) -> float:
        return self.case.servoflap_per_deg / self.reference.servoflap_per_deg

    @property
    def root_pitch_phase_change_deg(self) -> float:
        return _phase_change_deg(self.case.root_pitch, self.reference.root_pitch)

    @property
    def servoflap_phase_change_deg(self) -> float:
        return _phase_change_deg(self.case.servoflap, self.reference.servoflap)

    def as_dict(self) -> dict:
        """JSON-friendly: both cases' magnitudes, the ratios and phase changes."""
        return {
            "mu": self.case.mu,
            "flap_span": list(self.case.flap_span),
            "aerodynamics": self.aero,
            "reference_aerodynamics": self.reference_aero,
            "root_pitch_per_deg": self.case.root_pitch_per_deg,
            "root_pitch_per_deg_reference": self.reference.root_pitch_per_deg,
            "root_pitch_ratio": self.root_pitch_ratio,
            "root_pitch_phase_change_deg": self.root_pitch_phase_change_deg,
            "servoflap_per_deg": self.case.servoflap_per_deg,
            "servoflap_per_deg_reference": self.reference.servoflap_per_deg,
            "servoflap_ratio": self.servoflap_ratio,
            "servoflap_phase_change_deg": self.servoflap_phase_change_deg,
        }


def authority_change(
    rotor,
    mus: Sequence[float],
    flap_spans: Sequence[tuple[float, float]] | None,
    *,
    reference: Aerodynamics | None = None,
    alpha_deg: float | None = None,
    harmonic: float | None = None,
) -> list[AuthorityChange]:
    """The authority of every (mu, flap span) case on the rotor's aerodynamics and a reference.

    Parameters
    ----------
    rotor : str, RotorProperties or RotorStructure
        The rotor, carrying its aerodynamic options (``RotorStructure.with_aerodynamics``).
    mus : sequence of float
        Advance ratios.
    flap_spans : sequence of (float, float) or None
        Servoflap spans (``None``: the rotor file's flap).
    reference : Aerodynamics, optional
        The reference options (default: the rotor's with ``model = "quasi-steady"``).
    alpha_deg : float, optional
        Disk angle [deg] (default axial in hover, edgewise in forward flight).
    harmonic : float, optional
        omega / Omega (default N/rev).

    Returns
    -------
    list of AuthorityChange
        mu-major, as :func:`hhc.analysis.thrust.thrust_authority_sweep`.
    """
    st = rotor_structure(rotor)
    ref = st.aerodynamics.replace(model="quasi-steady") if reference is None else reference
    ref_st = st.with_aerodynamics(ref)
    kw = {"alpha_deg": alpha_deg, "harmonic": harmonic}
    new = thrust_authority_sweep(st, mus, flap_spans, **kw)
    old = thrust_authority_sweep(ref_st, mus, flap_spans, **kw)
    a, b = st.aerodynamics.label(), ref_st.aerodynamics.label()
    return [AuthorityChange(n, o, a, b) for n, o in zip(new, old, strict=True)]


def authority_change_table(changes: Sequence[AuthorityChange]) -> str:
    """The authority of :func:`authority_change` beside the reference, with the ratio and the
    phase change, one line per case.

    Parameters
    ----------
    changes : sequence of AuthorityChange

    Returns
    -------
    str
    """
    if not changes:
        return ""
    c0 = changes[0]
    h = c0.case.harmonic
    lines = [
        f"{c0.aero} against {c0.reference_aero}: (C_T/sigma)/deg at {h:g}/rev, reference -> "
        "new (ratio, phase change)",
        f"{'mu':>5} {'flap':>9} | {'root pitch':^40} | {'servoflap':^40}",
    ]
    for c in changes:

        def cell(ref: float, new: float, ratio: float, dphi: float) -> str:
            return f"{ref:9.3e} -> {new:9.3e} ({ratio:5.3f}, {dphi:+6.1f} deg)"

        rp = cell(
            c.reference.root_pitch_per_deg,
            c.case.root_pitch_per_deg,
            c.root_pitch_ratio,
            c.root_pitch_phase_change_deg,
        )
        sf = cell(
            c.reference.servoflap_per_deg,
            c.case.servoflap_per_deg,
            c.servoflap_ratio,
            c.servoflap_phase_change_deg,
        )
        lines.append(f"{c.case.mu:5.2f} {span_label(c.case.flap_span):>9} | {rp} | {sf}")
    return "\n".join(lines)


def tmatrix_change(
    rotor,
    mu: float,
    new: Aerodynamics,
    reference: Aerodynamics | None = None,
    *,
    inputs: str = "servoflap",
    harmonic: float | None = None,
) -> dict:
    """Gain ratio and phase change of the 3 x 3 LTI response block between two option sets.

    The block is [C_T, C_M, C_L] (rows) per [x_0, x_c, x_s] (columns) of the servoflap (the
    first flap) or the root pitch at omega = harmonic (default N/rev): the complex N/rev
    response of which the T-matrix's 2 x 2 blocks are made.

    Parameters
    ----------
    rotor : str, RotorProperties or RotorStructure
        The rotor.
    mu : float
        Advance ratio.
    new, reference : Aerodynamics
        The two option sets (reference default: the thesis's, :class:`Aerodynamics`).
    inputs : str, optional
        ``"servoflap"`` or ``"root-pitch"``.
    harmonic : float, optional
        omega / Omega (default N/rev).

    Returns
    -------
    dict
        ``"gain_ratio"`` and ``"phase_change_deg"`` (3 x 3 lists; NaN where the reference
        entry is zero by symmetry, e.g. C_T per cyclic input in hover), ``"reference"`` and
        ``"new"`` (the 3 x 3 magnitudes per degree), ``"rows"``, ``"columns"``.

    Raises
    ------
    InputError
        For an unknown ``inputs``.
    """
    if inputs not in ("servoflap", "root-pitch"):
        raise InputError(f"inputs = {inputs!r}; allowed: servoflap, root-pitch")
    st = rotor_structure(rotor)
    ref = Aerodynamics() if reference is None else reference
    h = float(st.props.blades if harmonic is None else harmonic)
    cols = slice(3, 6) if inputs == "servoflap" else slice(0, 3)
    G = []
    for aero in (ref, new):
        model = build_model(st.with_aerodynamics(aero), FlightCondition(mu))
        G.append(model.frequency_response([h])[0, :3, cols])
    # entries zero by symmetry (hover: C_T per cyclic input) have no ratio: NaN
    zero = np.abs(G[0]) <= 1e-9 * np.abs(G[0]).max(axis=1, keepdims=True)
    safe = np.where(zero, 1.0, G[0])
    ratio = np.where(zero, np.nan, np.abs(G[1]) / np.abs(safe))
    phase = np.where(zero, np.nan, np.degrees(np.angle(G[1] / safe)))
    names = ("0", "c", "s")
    tag = "eta" if inputs == "servoflap" else "theta"
    return {
        "rows": list(HUB_OUTPUTS),
        "columns": [f"{tag}_{b}" for b in names],
        "reference": np.abs(G[0]).tolist(),
        "new": np.abs(G[1]).tolist(),
        "gain_ratio": ratio.tolist(),
        "phase_change_deg": phase.tolist(),
    }

"""Thrust authority of root pitch and servoflap (thesis Sec. 3.1, Eq. 3.1) and Bode data.

The thesis quotes control authority as the blade-loading response (C_T/sigma) per degree of
collective input, G_theta_r0(j omega) = (C_T/sigma)/theta_r0 and G_eta0(j omega) =
(C_T/sigma)/eta_0, evaluated at the frequency of interest omega = H Omega (H = N blades for
N/rev vibration control; H = 0 is the static response).  The nominal C_T/sigma (0.1) is about
1 g of thrust, so the input amplitude giving Delta C_T/sigma = 0.1 x nominal is the input
needed for "0.1 g" of vibratory thrust: deg = 0.1 (C_T/sigma) / |G|.

Frames and units: fixed-frame (MBC) collective inputs in degrees (theta_0 positive nose up,
eta_0 positive trailing edge down); frequencies per rev (omega/Omega); phases in degrees in
(-180, 180], the phase of the thrust response relative to the input.

Everything here returns data; :mod:`hhc.plotting.model` draws it.  This *thrust authority*
(per degree of input) is distinct from the *disturbance capacity* of
:mod:`hhc.analysis.capacity` (the largest disturbance an actuator set reduces within its
limits).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hhc._validation import check_array
from hhc.errors import ModelError, RotorInputError
from hhc.models import (
    FlightCondition,
    RotorProperties,
    RotorStructure,
    build_model,
    rotor_structure,
)
from hhc.models.actuator_loads import G0, SI_SCALE, actuator_authority, flap_properties

__all__ = [
    "ACTUATOR_KEYS",
    "INPUTS",
    "AuthorityMap",
    "BodeData",
    "ThrustAuthority",
    "authority_map",
    "authority_map_table",
    "authority_table",
    "rotor_line",
    "bode_data",
    "bode_summary",
    "span_label",
    "thrust_authority",
    "thrust_authority_sweep",
]

#: Bode inputs: user-facing name -> (angle input of the model, description)
INPUTS = {
    "root-pitch": ("theta_0", "collective root pitch"),
    "servoflap": ("eta_0", "collective servoflap"),
}
#: Fraction of the nominal thrust that defines the "0.1 g" authority requirement.
G_FRACTION = 0.1
#: Default Bode frequency grid [per rev].
DEFAULT_OMEGA = (-1.0, 1.3, 400)  # np.logspace arguments


def _r_label(r: float) -> str:
    s = f"{r:g}"
    return s if any(c in s for c in ".en") else s + ".0"


def span_label(span: tuple[float, float]) -> str:
    """``'0.6-0.8'`` (``'0.8-1.0'``) for a flap span (r/R).

    Parameters
    ----------
    span : (float, float)
        Flap edges (r1/R, r2/R).

    Returns
    -------
    str
        The edges formatted with ``:g``, a whole number getting ``.0``.
    """
    return f"{_r_label(span[0])}-{_r_label(span[1])}"


def _wrap_phase_deg(g: complex) -> float:
    """Phase of ``g`` in degrees, in (-180, 180] (a round-off-negative imaginary part of a
    real negative response gives +180, not -180)."""
    phase = math.degrees(math.atan2(g.imag, g.real))
    if phase <= -180.0 + 1e-9:
        phase += 360.0
    return phase


def _check_harmonic(harmonic, blades: int) -> float:
    if harmonic is None:
        return float(blades)
    if isinstance(harmonic, bool) or not isinstance(harmonic, int | float | np.integer):
        raise RotorInputError(f"harmonic must be a number (per rev); got {harmonic!r}")
    h = float(harmonic)
    if not math.isfinite(h) or h < 0:
        raise RotorInputError(
            f"harmonic = {harmonic!r} must be >= 0 (frequency omega/Omega; 0 is the static "
            f"response, {blades} the N/rev of this rotor)"
        )
    return h


def _check_span(span) -> tuple[float, float] | None:
    if span is None:
        return None
    try:
        r1, r2 = (float(v) for v in span)
    except (TypeError, ValueError) as exc:
        raise RotorInputError(
            f"flap span must be a pair (r1, r2) of r/R values; got {span!r}"
        ) from exc
    return (r1, r2)


def _check_mus(mus) -> list[float]:
    arr = check_array(np.atleast_1d(np.asarray(mus, dtype=object)), "mus", (None,))
    if arr.size == 0:
        raise RotorInputError("give at least one advance ratio mu")
    return [float(m) for m in arr]


def _number(x: float) -> float | None:
    """JSON-friendly number: infinities (a zero response) become None."""
    if not math.isfinite(x):
        return None
    return x


#: the actuator-load keys of :meth:`ThrustAuthority.as_dict` (per blade, SI; issue 19), from
#: :func:`hhc.models.actuator_loads.actuator_authority`: amplitudes of the harmonic for the
#: 0.1 g input, power as the mean absolute (and mean, peak) of moment x rate
ACTUATOR_KEYS = (
    "servoflap_hinge_moment_for_0p1g_Nm",
    "servoflap_power_for_0p1g_W",
    "servoflap_mean_power_for_0p1g_W",
    "servoflap_peak_power_for_0p1g_W",
    "root_pitch_moment_for_0p1g_Nm",
    "root_pitch_power_for_0p1g_W",
    "root_pitch_mean_power_for_0p1g_W",
)


def _flap_section(props: RotorProperties, span: tuple[float, float]):
    """Section aerodynamics and mass properties (SI) of the rotor file's first flap moved to
    ``span`` (:func:`hhc.models.actuator_loads.flap_properties`: its chord fraction,
    effectiveness and stated lift / moment / hinge moment and mass values, the absent ones from
    thin-airfoil theory and the stated plate assumption)."""
    proto = props.servoflaps[0]
    return flap_properties(
        props, dataclasses.replace(proto, inner=float(span[0]), outer=float(span[1]))
    )


def _centrifugal_g(props: RotorProperties, span: tuple[float, float]) -> float:
    """Centrifugal acceleration Omega^2 r at the flap's mid-span, in g (any flight condition)."""
    R = props.radius * SI_SCALE[props.units]["length"]
    return props.omega**2 * 0.5 * (span[0] + span[1]) * R / G0


def _actuator_loads(model, h: float) -> tuple[dict[str, float], str]:
    """Actuator loads for 0.1 g at harmonic h, or ({}, why not)."""
    mu = model.flight.mu
    if mu != 0.0:
        return {}, (
            f"actuator loads need a hover model (the harmonic blade loads are computed for "
            f"mu = 0); mu = {mu:g} here"
        )
    if not (float(h).is_integer() and h >= 1):
        return {}, f"actuator loads need a whole harmonic >= 1 per rev; harmonic = {h:g} here"
    props = model.structure.props
    if not props.servoflaps:
        return {}, "actuator loads need a [[servoflap]] in the rotor file"
    aero, mass = _flap_section(props, model.flaps[0])
    try:
        loads = actuator_authority(model, harmonic=int(h), aero=aero, mass=mass)
    except (RotorInputError, ModelError) as exc:
        return {}, f"actuator loads not computed: {exc}"
    return {k: float(loads[k]) for k in ACTUATOR_KEYS}, ""


@dataclass(frozen=True)
class ThrustAuthority:
    """Root-pitch and servoflap thrust authority at one frequency and flight condition.

    Attributes
    ----------
    root_pitch, servoflap : complex
        G_theta_r0(j H) and G_eta0(j H): (C_T/sigma) per degree of collective root pitch and of
        collective servoflap (fixed frame, thesis Eq. 3.1).
    harmonic : float
        H, the frequency omega/Omega [per rev] of the evaluation.
    flap_span : (float, float)
        Servoflap span (r1/R, r2/R) used.
    ct_sigma : float
        Nominal blade loading C_T/sigma defining the 0.1 g requirement.
    rotor : dict
        ``RotorProperties.summary()`` of the rotor (the file's properties).
    flight : dict
        ``InflowState.as_dict()``: mu, alpha_d_deg, ct and the trim inflow ratios.
    actuators : dict
        Per blade, SI, for the 0.1 g input amplitudes: :data:`ACTUATOR_KEYS` (hinge moment and
        pitch-link moment amplitudes, actuator power); empty where they are not computed.
    actuator_note : str
        Why ``actuators`` is empty ("" when computed).
    centrifugal_g : float or None
        Centrifugal acceleration at the flap's mid-span [g].
    """

    root_pitch: complex
    servoflap: complex
    harmonic: float
    flap_span: tuple[float, float]
    ct_sigma: float
    rotor: dict
    flight: dict
    actuators: dict = field(default_factory=dict)
    actuator_note: str = ""
    centrifugal_g: float | None = None

    def __post_init__(self) -> None:
        for name in ("root_pitch", "servoflap"):
            v = complex(getattr(self, name))
            if not (math.isfinite(v.real) and math.isfinite(v.imag)):
                raise RotorInputError(f"authority {name} response is not finite: {v!r}")
            object.__setattr__(self, name, v)
        if not (math.isfinite(self.harmonic) and self.harmonic >= 0):
            raise RotorInputError(f"authority harmonic = {self.harmonic!r} must be >= 0")
        if not self.ct_sigma > 0:
            raise RotorInputError(f"authority ct_sigma = {self.ct_sigma!r} must be positive")
        object.__setattr__(self, "flap_span", tuple(float(v) for v in self.flap_span))

    # -- derived quantities ------------------------------------------------------------------
    @property
    def mu(self) -> float:
        return float(self.flight["mu"])

    @property
    def alpha_d_deg(self) -> float:
        return float(self.flight["alpha_d_deg"])

    @property
    def root_pitch_per_deg(self) -> float:
        """|G_theta_r0| [(C_T/sigma) per deg]."""
        return abs(self.root_pitch)

    @property
    def servoflap_per_deg(self) -> float:
        """|G_eta0| [(C_T/sigma) per deg]."""
        return abs(self.servoflap)

    @property
    def root_pitch_phase_deg(self) -> float:
        return _wrap_phase_deg(self.root_pitch)

    @property
    def servoflap_phase_deg(self) -> float:
        return _wrap_phase_deg(self.servoflap)

    def deg_for(self, g_fraction: float = G_FRACTION) -> tuple[float, float]:
        """(root pitch, servoflap) amplitudes [deg] giving Delta C_T/sigma = g_fraction x the
        nominal C_T/sigma (``inf`` for a zero response).

        Parameters
        ----------
        g_fraction : float, optional
            Required vibratory thrust as a fraction of the nominal thrust (0.1: "0.1 g").

        Returns
        -------
        (float, float)
            Collective root-pitch and servoflap amplitudes (degrees, fixed frame).
        """
        target = g_fraction * self.ct_sigma
        pitch, flap = (
            target / abs(g) if abs(g) > 0 else math.inf for g in (self.root_pitch, self.servoflap)
        )
        return pitch, flap

    @property
    def root_pitch_deg_for_0p1g(self) -> float:
        return self.deg_for()[0]

    @property
    def servoflap_deg_for_0p1g(self) -> float:
        return self.deg_for()[1]

    @property
    def label(self) -> str:
        return f"mu = {self.mu:g}, flap {span_label(self.flap_span)}"

    def as_dict(self) -> dict:
        """JSON-friendly dict (an infinite 0.1 g amplitude becomes ``None``)."""
        h = self.harmonic
        return {
            "root_pitch_per_deg": self.root_pitch_per_deg,
            "servoflap_per_deg": self.servoflap_per_deg,
            "root_pitch_phase_deg": self.root_pitch_phase_deg,
            "servoflap_phase_deg": self.servoflap_phase_deg,
            "root_pitch_deg_for_0p1g": _number(self.root_pitch_deg_for_0p1g),
            "servoflap_deg_for_0p1g": _number(self.servoflap_deg_for_0p1g),
            "harmonic": int(h) if h.is_integer() else h,
            "flap_span": list(self.flap_span),
            "rotor": dict(self.rotor),
            "flight": dict(self.flight),
            **{k: self.actuators.get(k) for k in ACTUATOR_KEYS},
            "servoflap_centrifugal_g": self.centrifugal_g,
            "actuator_note": self.actuator_note or None,
        }


def _authority_case(
    st: RotorStructure,
    mu: float,
    alpha_deg: float | None,
    span: tuple[float, float] | None,
    h: float,
    rotor_summary: dict,
    *,
    actuators: bool = True,
) -> ThrustAuthority:
    flight = FlightCondition(mu=mu, alpha_d_deg=alpha_deg)
    model = build_model(st, flight, flaps=None if span is None else [span])
    # one frequency point: a direct solve is ~10x cheaper than the modal decomposition
    G = model.frequency_response(np.array([h]), method="solve")[0]
    out = model.output_names.index("CT_sigma")
    names = model.angle_input_names
    loads, note = _actuator_loads(model, h) if actuators else ({}, "")
    return ThrustAuthority(
        root_pitch=complex(G[out, names.index("theta_0")]),
        servoflap=complex(G[out, 3]),  # first servoflap's collective (eta_0 or eta1_0)
        harmonic=h,
        flap_span=model.flaps[0],
        ct_sigma=st.props.ct_sigma,
        rotor=rotor_summary,
        flight=model.inflow.as_dict(),
        actuators=loads,
        actuator_note=note,
        centrifugal_g=_centrifugal_g(st.props, model.flaps[0]),
    )


def thrust_authority(
    structure_or_rotor: RotorStructure | RotorProperties | str,
    mu: float,
    *,
    alpha_deg: float | None = None,
    flap_span: tuple[float, float] | None = None,
    harmonic: float | None = None,
) -> ThrustAuthority:
    """Root-pitch and servoflap thrust authority at omega = H Omega.

    Parameters
    ----------
    structure_or_rotor : rotor name (``'ch47-model'``, ``'h34'``), rotor TOML path,
        :class:`RotorProperties` or a precomputed :class:`RotorStructure` (reuse it across
        calls: it holds the blade modes).
    mu : advance ratio (>= 0).
    alpha_deg : disk angle [deg]; ``None`` is axial for mu = 0 and edgewise otherwise.
    flap_span : servoflap (r1/R, r2/R); ``None`` keeps the rotor file's (first) flap.
    harmonic : H, the frequency omega/Omega [per rev]; ``None`` is N (blades), 0 is static.

    Returns
    -------
    ThrustAuthority

    Raises
    ------
    RotorInputError
        For a negative mu or harmonic, a flap span outside the blade, an unknown rotor.
    """
    st = rotor_structure(structure_or_rotor)
    h = _check_harmonic(harmonic, st.props.blades)
    return _authority_case(st, mu, alpha_deg, _check_span(flap_span), h, st.props.summary())


def thrust_authority_sweep(
    rotor: RotorStructure | RotorProperties | str,
    mus: Sequence[float],
    flap_spans: Sequence[tuple[float, float]] | None,
    *,
    alpha_deg: float | None = None,
    harmonic: float | None = None,
) -> list[ThrustAuthority]:
    """:func:`thrust_authority` over every (mu, flap span) pair, mu-major order.

    The blade modes and rotor integrals are computed once; each case assembles its LTI model
    (~1 ms) and evaluates the single frequency point H.

    Parameters
    ----------
    rotor : str, RotorProperties or RotorStructure
        Rotor name, rotor TOML path, properties or a precomputed structure.
    mus : sequence of float
        Advance ratios (>= 0), at least one.
    flap_spans : sequence of (float, float) or None
        Servoflap spans (r1/R, r2/R); ``None`` uses the rotor file's flap.
    alpha_deg : float, optional
        Disk angle [deg]; ``None`` is axial for mu = 0 and edgewise otherwise.
    harmonic : float, optional
        H, the frequency omega/Omega [per rev]; ``None`` is N (blades), 0 is static.

    Returns
    -------
    list of ThrustAuthority
        ``len(mus) x len(flap_spans)`` cases, mu-major.

    Raises
    ------
    RotorInputError
        For no advance ratio or flap span, a negative mu or harmonic, a flap span outside the
        blade, an unknown rotor.
    """
    st = rotor_structure(rotor)
    h = _check_harmonic(harmonic, st.props.blades)
    mus = _check_mus(mus)
    spans = [None] if flap_spans is None else [_check_span(s) for s in flap_spans]
    if not spans:
        raise RotorInputError("authority sweep needs at least one flap span (or None)")
    summary = st.props.summary()
    return [_authority_case(st, mu, alpha_deg, span, h, summary) for mu in mus for span in spans]


@dataclass(frozen=True)
class BodeData:
    """Frequency responses of C_T/sigma to one collective input, several cases.

    Attributes
    ----------
    omega_per_rev : (F,) frequencies omega/Omega
    response : (n_cases, F) complex (C_T/sigma) per degree of the input
    labels : case labels (``'mu = 0.2'``, ``'flap 0.6-0.8'`` or both)
    mus, flap_spans : the flight condition and flap span of each case
    input : ``'root-pitch'`` or ``'servoflap'``
    input_name : the model's angle input (``'theta_0'`` or ``'eta_0'``)
    rotor : ``RotorProperties.summary()``; ``blades`` N (the N/rev marker)
    output : the model output (``'CT_sigma'``, C_T/sigma)
    """

    omega_per_rev: np.ndarray
    response: np.ndarray
    labels: tuple[str, ...]
    mus: tuple[float, ...]
    flap_spans: tuple[tuple[float, float], ...]
    input: str
    input_name: str
    rotor: dict
    output: str = "CT_sigma"

    def __post_init__(self) -> None:
        w = check_array(self.omega_per_rev, "omega_per_rev", (None,))
        n = len(self.labels)
        G = check_array(self.response, "response", (n, w.size), dtype=complex)
        if len(self.mus) != n or len(self.flap_spans) != n:
            raise RotorInputError(
                f"BodeData: labels, mus and flap_spans need one entry per case ({n})"
            )
        if self.input not in INPUTS:
            raise RotorInputError(f"input = {self.input!r}; allowed: {', '.join(INPUTS)}")
        object.__setattr__(self, "omega_per_rev", w)
        object.__setattr__(self, "response", G)

    @property
    def n_cases(self) -> int:
        return len(self.labels)

    @property
    def blades(self) -> int:
        return int(self.rotor["blades"])

    @property
    def rotor_name(self) -> str:
        return str(self.rotor["name"])

    @property
    def magnitude(self) -> np.ndarray:
        """|G| (n_cases, F) [(C_T/sigma) per deg]."""
        return np.abs(self.response)

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase (n_cases, F) [deg], unwrapped along frequency from the lowest point, which
        lies in (-180, 180]."""
        ph = np.unwrap(np.angle(self.response), axis=1)
        first = np.array([_wrap_phase_deg(g) for g in self.response[:, 0]])
        ph = np.degrees(ph)
        return ph + (first - ph[:, 0])[:, None]

    def as_dict(self) -> dict:
        mag, ph = self.magnitude, self.phase_deg
        return {
            "rotor": dict(self.rotor),
            "input": self.input,
            "input_name": self.input_name,
            "output": self.output,
            "omega_per_rev": self.omega_per_rev.tolist(),
            "cases": [
                {
                    "label": self.labels[i],
                    "mu": self.mus[i],
                    "flap_span": list(self.flap_spans[i]),
                    "magnitude_per_deg": mag[i].tolist(),
                    "phase_deg": ph[i].tolist(),
                }
                for i in range(self.n_cases)
            ],
        }


def bode_data(
    rotor: RotorStructure | RotorProperties | str,
    *,
    input: str = "root-pitch",
    mus: Sequence[float] = (0.0,),
    flap_spans: Sequence[tuple[float, float]] | None = None,
    alpha_deg: float | None = None,
    omega: np.ndarray | None = None,
) -> BodeData:
    """(C_T/sigma) per degree of collective root pitch or servoflap over frequency.

    Parameters
    ----------
    rotor : rotor name, path, :class:`RotorProperties` or :class:`RotorStructure`.
    input : ``'root-pitch'`` (theta_0) or ``'servoflap'`` (eta_0 of the first flap).
    mus : advance ratios; one case per (mu, flap span) pair.
    flap_spans : servoflap spans (r1/R, r2/R); ``None`` keeps the rotor file's flap.
    alpha_deg : disk angle [deg] (``None``: axial in hover, edgewise in forward flight).
    omega : frequencies omega/Omega [per rev]; default ``np.logspace(-1, 1.3, 400)``.

    Returns
    -------
    BodeData
        One case per (mu, flap span) pair, labelled by what varies: ``'mu = 0.2'``,
        ``'flap 0.6-0.8'`` or ``'mu = 0.2, flap 0.6-0.8'``.
    """
    if input not in INPUTS:
        raise RotorInputError(f"input = {input!r}; allowed: {', '.join(INPUTS)}")
    st = rotor_structure(rotor)
    w = np.logspace(*DEFAULT_OMEGA) if omega is None else omega
    w = check_array(w, "omega", (None,))
    if w.size == 0 or np.any(w < 0):
        raise RotorInputError("omega must be a non-empty vector of frequencies omega/Omega >= 0")
    mus = _check_mus(mus)
    spans = [None] if flap_spans is None else [_check_span(s) for s in flap_spans]
    if not spans:
        raise RotorInputError("bode_data needs at least one flap span (or None)")
    col = 0 if input == "root-pitch" else 3
    rows, labels, case_mu, case_span = [], [], [], []
    for mu in mus:
        for span in spans:
            model = build_model(
                st,
                FlightCondition(mu=mu, alpha_d_deg=alpha_deg),
                flaps=None if span is None else [span],
            )
            out = model.output_names.index("CT_sigma")
            rows.append(model.frequency_response(w)[:, out, col])
            parts = []
            if len(mus) > 1 or len(spans) == 1:
                parts.append(f"mu = {mu:g}")
            if len(spans) > 1:
                parts.append(f"flap {span_label(model.flaps[0])}")
            labels.append(", ".join(parts))
            case_mu.append(mu)
            case_span.append(model.flaps[0])
    return BodeData(
        omega_per_rev=w,
        response=np.array(rows),
        labels=tuple(labels),
        mus=tuple(case_mu),
        flap_spans=tuple(case_span),
        input=input,
        input_name=INPUTS[input][0],
        rotor=st.props.summary(),
    )


def rotor_line(summary: dict) -> str:
    """One line naming a rotor: blades, solidity, lift slope, Lock number, loading.

    Parameters
    ----------
    summary : dict
        ``RotorProperties.summary()``.

    Returns
    -------
    str
    """
    return (
        f"{summary['name']}: N = {summary['blades']}, sigma = {summary['solidity']:.4f}, "
        f"a = {summary['lift_slope']:g}/rad, gamma = {summary['lock_number']:.2f}, "
        f"C_T/sigma = {summary['ct_sigma']:g}"
    )


def authority_table(results: Sequence[ThrustAuthority]) -> str:
    """Readable table of thrust authorities (``hhc authority``, ``hhc model-tour``).

    Parameters
    ----------
    results : sequence of ThrustAuthority
        Cases of one rotor and harmonic.

    Returns
    -------
    str
    """
    first = results[0]
    h = first.harmonic
    head = [
        rotor_line(first.rotor),
        f"C_T/sigma per degree of collective input at omega = {h:g} Omega"
        + (" (static)" if h == 0 else f" ({h:g}/rev)")
        + f"; 0.1 g = Delta C_T/sigma {0.1 * first.ct_sigma:g}",
        f"{'mu':>5} {'alpha_d':>7} {'flap':>8} | {'|G_theta|':>10} {'phase':>7} | "
        f"{'|G_eta|':>10} {'phase':>7} | {'theta_0 0.1g':>12} {'eta_0 0.1g':>12}",
        f"{'':>5} {'[deg]':>7} {'r/R':>8} | {'[1/deg]':>10} {'[deg]':>7} | "
        f"{'[1/deg]':>10} {'[deg]':>7} | {'[deg]':>12} {'[deg]':>12}",
    ]
    rows = [
        f"{r.mu:>5.2f} {r.alpha_d_deg:>7.1f} {span_label(r.flap_span):>8} | "
        f"{r.root_pitch_per_deg:>10.6f} {r.root_pitch_phase_deg:>7.1f} | "
        f"{r.servoflap_per_deg:>10.6f} {r.servoflap_phase_deg:>7.1f} | "
        f"{r.root_pitch_deg_for_0p1g:>12.3f} {r.servoflap_deg_for_0p1g:>12.3f}"
        for r in results
    ]
    return "\n".join(head + rows + [""] + _actuator_table(results))


def _fmt(v: float | None, spec: str, width: int) -> str:
    return f"{'n/a':>{width}}" if v is None else f"{v:>{width}{spec}}"


def _actuator_table(results: Sequence[ThrustAuthority]) -> list[str]:
    """What the 0.1 g inputs cost the actuators, per blade (issue 19)."""
    lines = [
        "actuator loads for 0.1 g, per blade: amplitude of the harmonic moment, mean absolute "
        "power (moment x rate)",
        f"{'mu':>5} {'flap':>8} | {'flap g':>7} {'hinge M':>10} {'flap P':>10} | "
        f"{'pitch M':>10} {'pitch P':>10}",
        f"{'':>5} {'r/R':>8} | {'[g]':>7} {'[N m]':>10} {'[W]':>10} | {'[N m]':>10} {'[W]':>10}",
    ]
    notes = []
    for r in results:
        a = r.actuators
        lines.append(
            f"{r.mu:>5.2f} {span_label(r.flap_span):>8} | "
            f"{_fmt(r.centrifugal_g, '.0f', 7)} "
            f"{_fmt(a.get('servoflap_hinge_moment_for_0p1g_Nm'), '.4g', 10)} "
            f"{_fmt(a.get('servoflap_power_for_0p1g_W'), '.4g', 10)} | "
            f"{_fmt(a.get('root_pitch_moment_for_0p1g_Nm'), '.4g', 10)} "
            f"{_fmt(a.get('root_pitch_power_for_0p1g_W'), '.4g', 10)}"
        )
        if r.actuator_note and r.actuator_note not in notes:
            notes.append(r.actuator_note)
    return lines + [f"n/a: {n}" for n in notes]


def bode_summary(data: BodeData) -> str:
    """Per-case low-frequency magnitude and peak of a :class:`BodeData` (text).

    Parameters
    ----------
    data : BodeData
        Frequency responses.

    Returns
    -------
    str
    """
    w, mag = data.omega_per_rev, data.magnitude
    lines = [
        rotor_line(data.rotor),
        f"(C_T/sigma)/{data.input_name} per degree, omega/Omega = {w[0]:.3g}..{w[-1]:.3g} "
        f"({w.size} points)",
        f"{'case':<28} {'|G| at w_min':>12} {'peak |G|':>10} {'at w/Omega':>10}",
    ]
    for i, label in enumerate(data.labels):
        k = int(np.argmax(mag[i]))
        lines.append(f"{label:<28} {mag[i, 0]:>12.6f} {mag[i, k]:>10.6f} {w[k]:>10.3f}")
    return "\n".join(lines)


#: default advance ratios of :func:`authority_map`
MAP_MUS = tuple(np.round(np.linspace(0.0, 0.4, 9), 10))
#: default flap length of :func:`authority_map` (thesis: 0.2 R) and centre spacing [r/R]
MAP_FLAP_LENGTH = 0.2
MAP_CENTRE_STEP = 0.025


@dataclass(frozen=True)
class AuthorityMap:
    """Servoflap thrust authority over flap centre x advance ratio, root pitch beside it.

    The thesis's design question (where on the blade should a servoflap of given length sit,
    and how does forward flight change the answer), answered on a grid: the (C_T/sigma)
    response per degree of collective servoflap at omega = H Omega for a flap of length
    ``flap_length`` centred at each ``flap_centres`` value, at each advance ratio, and the
    root-pitch response at the same advance ratios for comparison.

    Attributes
    ----------
    flap_centres : numpy.ndarray, shape (C,)
        Flap centres r/R (the flap spans centre -+ flap_length / 2).
    flap_length : float
        Flap length (r2 - r1)/R.
    mus : numpy.ndarray, shape (M,)
        Advance ratios.
    servoflap : numpy.ndarray, shape (M, C), complex
        G_eta0(j H): (C_T/sigma) per degree of collective servoflap.
    root_pitch : numpy.ndarray, shape (M,), complex
        G_theta_r0(j H): (C_T/sigma) per degree of collective root pitch.
    harmonic : float
        H [per rev].
    ct_sigma : float
        Nominal blade loading C_T/sigma (1 g of thrust).
    rotor : dict
        ``RotorProperties.summary()``.
    node_r : float or None
        Node r/R of the first elastic flap mode (the thesis's best flap location is near it).
    alpha_deg : float or None
        The disk angle asked for (``None``: axial in hover, edgewise in forward flight).
    hover_actuators : dict of str to list
        Per flap centre (lists of length C), the hover (mu = 0) actuator loads for 0.1 g of
        :data:`ACTUATOR_KEYS` (``None`` entries where not computed); empty without mu = 0.
    centrifugal_g : numpy.ndarray, shape (C,), optional
        Centrifugal acceleration at each flap's mid-span [g].
    actuator_note : str
        Why ``hover_actuators`` is empty or has ``None`` entries ("" otherwise).
    """

    flap_centres: np.ndarray
    flap_length: float
    mus: np.ndarray
    servoflap: np.ndarray
    root_pitch: np.ndarray
    harmonic: float
    ct_sigma: float
    rotor: dict
    node_r: float | None = None
    alpha_deg: float | None = None
    hover_actuators: dict = field(default_factory=dict)
    centrifugal_g: np.ndarray | None = None
    actuator_note: str = ""

    def __post_init__(self) -> None:
        c = check_array(self.flap_centres, "flap_centres", (None,))
        m = check_array(self.mus, "mus", (None,))
        G = check_array(self.servoflap, "servoflap", (m.size, c.size), dtype=complex)
        r = check_array(self.root_pitch, "root_pitch", (m.size,), dtype=complex)
        if not self.ct_sigma > 0:
            raise RotorInputError(f"AuthorityMap ct_sigma = {self.ct_sigma!r} must be positive")
        for name, v in (("flap_centres", c), ("mus", m), ("servoflap", G), ("root_pitch", r)):
            object.__setattr__(self, name, v)

    @property
    def flap_spans(self) -> list[tuple[float, float]]:
        """The flap spans (r1/R, r2/R), one per centre."""
        h = self.flap_length / 2
        return [(round(float(c - h), 10), round(float(c + h), 10)) for c in self.flap_centres]

    @property
    def servoflap_per_deg(self) -> np.ndarray:
        """|G_eta0| (M, C) [(C_T/sigma) per deg]."""
        return np.abs(self.servoflap)

    @property
    def root_pitch_per_deg(self) -> np.ndarray:
        """|G_theta_r0| (M,) [(C_T/sigma) per deg]."""
        return np.abs(self.root_pitch)

    def deg_for(self, g_fraction: float = G_FRACTION) -> tuple[np.ndarray, np.ndarray]:
        """Input amplitudes [deg] giving Delta C_T/sigma = g_fraction x the nominal C_T/sigma.

        Parameters
        ----------
        g_fraction : float, optional
            Vibratory thrust as a fraction of the nominal thrust (0.1: "0.1 g").

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            Servoflap (M, C) and root pitch (M,) amplitudes (``inf`` for a zero response).
        """
        target = g_fraction * self.ct_sigma
        with np.errstate(divide="ignore"):
            return target / self.servoflap_per_deg, target / self.root_pitch_per_deg

    @property
    def best_centres(self) -> np.ndarray:
        """(M,) flap centre r/R of the largest servoflap authority at each advance ratio."""
        return self.flap_centres[np.argmax(self.servoflap_per_deg, axis=1)]

    def as_dict(self) -> dict:
        """JSON-friendly dict (magnitudes, phases in degrees, degrees for 0.1 g)."""
        flap_deg, root_deg = self.deg_for()
        return {
            "rotor": dict(self.rotor),
            "harmonic": int(self.harmonic) if float(self.harmonic).is_integer() else self.harmonic,
            "flap_length": self.flap_length,
            "flap_centres": self.flap_centres.tolist(),
            "mus": self.mus.tolist(),
            "node_r": self.node_r,
            "servoflap_per_deg": self.servoflap_per_deg.tolist(),
            "servoflap_phase_deg": np.degrees(np.angle(self.servoflap)).tolist(),
            "servoflap_deg_for_0p1g": [[_number(float(v)) for v in row] for row in flap_deg],
            "root_pitch_per_deg": self.root_pitch_per_deg.tolist(),
            "root_pitch_phase_deg": np.degrees(np.angle(self.root_pitch)).tolist(),
            "root_pitch_deg_for_0p1g": [_number(float(v)) for v in root_deg],
            "best_centres": self.best_centres.tolist(),
            # hover (mu = 0) actuator loads for 0.1 g, one value per flap centre (issue 19)
            **{k: self.hover_actuators.get(k) for k in ACTUATOR_KEYS},
            "servoflap_centrifugal_g": (
                None if self.centrifugal_g is None else self.centrifugal_g.tolist()
            ),
            "actuator_note": self.actuator_note or None,
        }


def _first_elastic_node(st: RotorStructure) -> float | None:
    modes = st.modes
    for k, kind in enumerate(modes.kinds):
        if kind == "flap" and len(modes.nodes_r[k]):
            return float(np.asarray(modes.nodes_r[k])[-1])
    return None


def authority_map(
    rotor: RotorStructure | RotorProperties | str,
    *,
    mus: Sequence[float] = MAP_MUS,
    flap_centres: Sequence[float] | None = None,
    flap_length: float = MAP_FLAP_LENGTH,
    harmonic: float | None = None,
    alpha_deg: float | None = None,
) -> AuthorityMap:
    """Servoflap authority over flap centre x advance ratio (and root pitch) at N/rev.

    Parameters
    ----------
    rotor : str, RotorProperties or RotorStructure
        Rotor name, rotor TOML path, properties or a precomputed structure.
    mus : sequence of float, optional
        Advance ratios (default 0, 0.05, ..., 0.4).
    flap_centres : sequence of float, optional
        Flap centres r/R; default every 0.025 from the root cutout + flap_length / 2 to the
        tip - flap_length / 2.
    flap_length : float, optional
        Flap length (r2 - r1)/R (default 0.2, the thesis's).
    harmonic : float, optional
        H [per rev]; ``None`` is N (blades).
    alpha_deg : float, optional
        Disk angle [deg]; ``None`` is axial for mu = 0 and edgewise otherwise.

    Returns
    -------
    AuthorityMap

    Raises
    ------
    RotorInputError
        For a flap length outside (0, tip - root cutout], a flap that leaves the blade, a
        negative mu or harmonic, an unknown rotor.
    """
    st = rotor_structure(rotor)
    h = _check_harmonic(harmonic, st.props.blades)
    mu_list = _check_mus(mus)
    length = float(flap_length)
    inner, tip = float(st.props.root_cutout), 1.0
    if not (math.isfinite(length) and 0 < length <= tip - inner):
        raise RotorInputError(
            f"flap_length = {flap_length!r} must lie in (0, {tip - inner:g}] (the blade from the "
            f"root cutout r/R = {inner:g} to the tip)"
        )
    if flap_centres is None:
        lo, hi = inner + length / 2, tip - length / 2
        n = int(math.floor((hi - lo) / MAP_CENTRE_STEP + 1e-9)) + 1
        centres = lo + MAP_CENTRE_STEP * np.arange(n)
    else:
        centres = check_array(np.asarray(flap_centres, dtype=float), "flap_centres", (None,))
        if centres.size == 0:
            raise RotorInputError("give at least one flap centre")
    centres = np.round(centres, 10)
    G = np.empty((len(mu_list), centres.size), dtype=complex)
    root = np.empty(len(mu_list), dtype=complex)
    summary = st.props.summary()
    hover: dict[str, list] = {}
    notes: list[str] = []
    cg = np.empty(centres.size)
    for i, mu in enumerate(mu_list):
        loads = mu == 0.0 and not hover  # the first hover row gives the actuator loads
        for j, c in enumerate(centres):
            span = (round(c - length / 2, 10), round(c + length / 2, 10))
            case = _authority_case(st, mu, alpha_deg, span, h, summary, actuators=loads)
            G[i, j] = case.servoflap
            assert case.centrifugal_g is not None
            cg[j] = case.centrifugal_g
            if loads:
                for k in ACTUATOR_KEYS:
                    hover.setdefault(k, []).append(case.actuators.get(k))
                if case.actuator_note and case.actuator_note not in notes:
                    notes.append(case.actuator_note)
        root[i] = case.root_pitch
    if not hover:
        notes.append("actuator loads are computed in hover only: give --mu 0")
    return AuthorityMap(
        flap_centres=centres,
        flap_length=length,
        mus=np.array(mu_list),
        servoflap=G,
        root_pitch=root,
        harmonic=h,
        ct_sigma=st.props.ct_sigma,
        rotor=summary,
        node_r=_first_elastic_node(st),
        alpha_deg=alpha_deg,
        hover_actuators=hover,
        centrifugal_g=cg,
        actuator_note="; ".join(notes),
    )


def authority_map_table(amap: AuthorityMap) -> str:
    """Readable summary of an :class:`AuthorityMap`: per advance ratio the best flap centre,
    its authority and degrees for 0.1 g, beside root pitch.

    Parameters
    ----------
    amap : AuthorityMap
        The map.

    Returns
    -------
    str
    """
    flap_deg, root_deg = amap.deg_for()
    per = amap.servoflap_per_deg
    h = amap.harmonic
    c = amap.flap_centres
    head = [
        rotor_line(amap.rotor),
        f"servoflap {amap.flap_length:g} R long, centres {c[0]:g}..{c[-1]:g} R ({c.size}); "
        f"omega = {h:g} Omega; 0.1 g = Delta C_T/sigma {G_FRACTION * amap.ct_sigma:g}",
        *([] if amap.node_r is None else [f"first elastic flap mode node at {amap.node_r:.3f} R"]),
        f"{'mu':>5} | {'best centre':>11} {'|G_eta|':>10} {'eta_0 0.1g':>10} | "
        f"{'worst':>6} {'|G_eta|':>10} | {'|G_theta|':>10} {'theta_0 0.1g':>12}",
        f"{'':>5} | {'r/R':>11} {'[1/deg]':>10} {'[deg]':>10} | {'r/R':>6} {'[1/deg]':>10} | "
        f"{'[1/deg]':>10} {'[deg]':>12}",
    ]
    rows = []
    for i, mu in enumerate(amap.mus):
        b, w = int(np.argmax(per[i])), int(np.argmin(per[i]))
        rows.append(
            f"{mu:>5.2f} | {c[b]:>11.3f} {per[i, b]:>10.6f} {flap_deg[i, b]:>10.3f} | "
            f"{c[w]:>6.3f} {per[i, w]:>10.6f} | {amap.root_pitch_per_deg[i]:>10.6f} "
            f"{root_deg[i]:>12.3f}"
        )
    return "\n".join(head + rows + [""] + _map_actuator_table(amap))


def _map_actuator_table(amap: AuthorityMap) -> list[str]:
    """Hover actuator loads for 0.1 g per flap centre (issue 19)."""
    a = amap.hover_actuators
    if not a:
        return [f"n/a: {amap.actuator_note}"]
    cg = amap.centrifugal_g
    assert cg is not None
    lines = [
        "hover actuator loads for 0.1 g, per blade (amplitude of the harmonic moment, mean "
        "absolute power); root pitch: "
        f"{_fmt(a['root_pitch_moment_for_0p1g_Nm'][0], '.4g', 0).strip()} N m, "
        f"{_fmt(a['root_pitch_power_for_0p1g_W'][0], '.4g', 0).strip()} W",
        f"{'centre':>6} | {'flap g':>7} {'hinge M':>10} {'flap P':>10}",
        f"{'r/R':>6} | {'[g]':>7} {'[N m]':>10} {'[W]':>10}",
    ]
    for j, c in enumerate(amap.flap_centres):
        lines.append(
            f"{c:>6.3f} | {cg[j]:>7.0f} "
            f"{_fmt(a['servoflap_hinge_moment_for_0p1g_Nm'][j], '.4g', 10)} "
            f"{_fmt(a['servoflap_power_for_0p1g_W'][j], '.4g', 10)}"
        )
    return lines + ([f"n/a: {amap.actuator_note}"] if amap.actuator_note else [])

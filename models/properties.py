"""Rotor and blade descriptions: the TOML rotor file, its validation and its nondimensional form.

A rotor file has a ``units`` system, a ``[rotor]`` table of the scalars of thesis Table 3.1,
``[tables]`` of spanwise properties ``[[r/R, value], ...]`` (linear between stations, from the
hinge to the tip) and ``[[servoflap]]`` tables.  Every key is declared once with
:mod:`hhc.options` (:data:`TOP_OPTIONS`, :data:`ROTOR_OPTIONS`, :data:`TABLE_OPTIONS`,
:data:`SERVOFLAP_OPTIONS`); they validate the file and every :class:`RotorProperties`, write it
(:func:`rotor_file_text`) and generate the format reference ``docs/rotor-format.md``
(:func:`rotor_format_markdown`, ``make schema-doc``).  ``models/data/ch47-model.toml`` is a
commented example.

Every problem raises :class:`RotorInputError` naming the file, the section, the key and the
allowed range.

Physical plausibility
---------------------
Beyond the hard limits of the model (types, finiteness, ranges the equations need), a rotor must
look like a rotor: :data:`PLAUSIBILITY` lists the bounds, each with where it comes from, in
nondimensional form where units would otherwise matter.  A rotor outside them is refused with a
message naming the bound; ``allow_implausible = true`` in ``[rotor]`` lets a researcher go past
plausibility (never past a type, a finiteness or a hard range).  Both built-in rotors pass.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from hhc._files import parse_toml, read_toml
from hhc._toml import toml_value
from hhc._validation import is_number
from hhc.errors import MissingRotorFileError, RotorInputError
from hhc.options import (
    REQUIRED,
    TOP,
    Option,
    Table,
    did_you_mean,
    document_options,
    file_error,
    format_value,
    reference_markdown,
)

from .flap_aero import servoflap_coefficients

__all__ = [
    "AERODYNAMICS_OPTIONS",
    "AERO_MODELS",
    "BUILTIN_ROTORS",
    "DEFICIENCY_NAMES",
    "INFLOW_FORCINGS",
    "PLAUSIBILITY",
    "ROTOR_OPTIONS",
    "SERVOFLAP_OPTIONS",
    "TABLE_NAMES",
    "TABLE_OPTIONS",
    "TOP_OPTIONS",
    "UNIT_SYSTEMS",
    "Aerodynamics",
    "NondimensionalBlade",
    "RotorProperties",
    "Servoflap",
    "SpanTable",
    "load_rotor",
    "nondimensional",
    "rotor_file_text",
    "rotor_format_markdown",
    "rotor_from_dict",
]

UNIT_SYSTEMS = ("ft-slug-s", "m-kg-s")
TABLE_NAMES = ("mass", "torsional_inertia", "EI", "GJ", "cg_offset")
_POSITIVE_TABLES = ("mass", "torsional_inertia", "EI", "GJ")
BUILTIN_ROTORS = {
    "h34": "h34.toml",
    "ch47-model": "ch47-model.toml",
    # the same rotor calibrated with the complete torsion equation ([rotor] torsion_terms)
    "ch47-model-complete": "ch47-model-complete.toml",
}
#: metres per foot and (kg/m^3) per (slug/ft^3): plausibility bounds are stated in SI
_M_PER_UNIT = {"ft-slug-s": 0.3048, "m-kg-s": 1.0}
_DENSITY_SI = {"ft-slug-s": 515.379, "m-kg-s": 1.0}


def _short(v, limit: int = 60) -> str:
    """A value as it would read in the file, shortened for a message."""
    text = format_value(v)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _pitch_link(v, fail):
    if isinstance(v, str):
        if v != "rigid":
            raise fail(
                f"pitch_link_stiffness = {v!r}: give 'rigid' or a positive number (torque per "
                "radian)"
            )
        return v
    if not is_number(v) or not math.isfinite(v) or v <= 0:
        raise fail(
            f"pitch_link_stiffness = {_short(v)} must be 'rigid' or positive: a free root (zero "
            "stiffness) duplicates the rigid-pitch mode q0, which the model carries separately "
            "(thesis Sec. 2.3)"
        )
    return float(v)


def _span_table(name: str):
    """The check of table ``name``: ``[[r/R, value], ...]`` rows -> SpanTable; a SpanTable's
    stations and values."""

    def check(v, fail) -> SpanTable:
        if not isinstance(v, SpanTable):
            if not (isinstance(v, list) and all(isinstance(r, list) and len(r) == 2 for r in v)):
                raise fail(f"rows must be [r/R, value] pairs; got {_short(v)}")
            if not all(is_number(x) for row in v for x in row):
                raise fail(
                    "rows must be [r/R, value] number pairs (true, false and strings are not "
                    f"numbers); got {_short(v)}"
                )
            try:
                arr = np.asarray(v, dtype=float).reshape(-1, 2)
            except OverflowError as exc:
                raise fail("a value is too large for a float") from exc
            # the rotor it goes into checks it (once, as every SpanTable)
            return SpanTable(name, arr[:, 0].copy(), arr[:, 1].copy())
        r, y = np.asarray(v.stations), np.asarray(v.values)
        if r.ndim != 1 or r.size < 2 or y.shape != r.shape:
            raise fail("needs at least two [r/R, value] rows")
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(y))):
            raise fail("contains NaN or infinite values")
        if np.any(np.diff(r) <= 0):
            i = int(np.argmax(np.diff(r) <= 0))
            raise fail(f"stations must be strictly increasing; r/R = {r[i + 1]} follows {r[i]}")
        if name in _POSITIVE_TABLES and np.any(y <= 0):
            i = int(np.argmax(y <= 0))
            raise fail(f"value {y[i]} at r/R = {r[i]} must be positive")
        return v

    return check


#: top-level keys of a rotor file (besides the sections)
TOP_OPTIONS = (
    Option(
        "units", "str", REQUIRED,
        "unit system: lengths ft, mass slug, force lbf; or lengths m, mass kg, force N",
        choices=UNIT_SYSTEMS,
    ),
    Option("description", "str", "", "free text"),
)  # fmt: skip

#: the ``[rotor]`` scalars (thesis Table 3.1); the ranges are hard limits of the model
#: ``[rotor] torsion_terms``: the thesis's torsion equation, or with the centrifugal terms it
#: leaves out (propeller moment, centrifugal cg-offset coupling)
TORSION_TERMS = ("thesis", "complete")

ROTOR_OPTIONS = (
    Option("name", "str", None, "rotor name", default_doc="the file stem"),
    Option(
        "blades", "int", REQUIRED,
        "number of blades N (the constant-coefficient MBC model keeps collective and first "
        "cyclic only)", lo=3,
    ),
    Option("radius", "float", REQUIRED, "rotor radius R", unit="ft or m", lo=0.0, lo_open=True),
    Option(
        "rotor_speed_rpm", "float", REQUIRED, "rotor speed Omega", unit="rev/min", lo=0.0,
        lo_open=True,
    ),
    Option(
        "air_density", "float", REQUIRED, "air density rho", unit="slug/ft^3 or kg/m^3", lo=0.0,
        lo_open=True,
    ),
    Option("chord", "float", REQUIRED, "blade chord c/R", unit="r/R", lo=0.0, hi=0.5, lo_open=True),
    Option("hinge_offset", "float", REQUIRED, "flap hinge offset e/R", unit="r/R", lo=0.0, hi=0.3),
    Option(
        "root_cutout", "float", REQUIRED,
        "root cutout r_c/R, the inboard end of the aerodynamic span; >= hinge_offset",
        unit="r/R", lo=0.0, hi=0.9,
    ),
    Option(
        "tip_loss", "float", REQUIRED,
        "tip-loss station B (no lift outboard of it); outboard of root_cutout", unit="r/R",
        lo=0.5, hi=1.0, lo_open=True,
    ),
    Option(
        "lift_slope", "float", REQUIRED, "section lift-curve slope a", unit="1/rad", lo=0.0,
        lo_open=True,
    ),
    Option(
        "ct_sigma", "float", REQUIRED,
        "nominal blade loading C_T/sigma (sets the 1 g reference C_T0 = sigma C_T/sigma)",
        lo=0.0, lo_open=True,
    ),
    Option(
        "pitch_link_stiffness", "raw", "rigid",
        "'rigid' or the pitch-link torsional stiffness k, > 0", unit="ft lbf/rad or N m/rad",
        check=_pitch_link,
    ),
    Option(
        "delta3_deg", "float", 0.0,
        "pitch-flap coupling angle delta_3; non-zero needs a finite pitch_link_stiffness",
        unit="deg", lo=-60.0, hi=60.0,
    ),
    Option(
        "torsion_terms", "str", "thesis",
        "'thesis': the torsion equation of the thesis (Sec. 2.3); 'complete': adds the "
        "propeller moment Omega^2 I_theta theta and the centrifugal half of the cg-offset "
        "pitch-flap coupling m Omega^2 r x_cg w' (thin section; hhc.models.fem)",
        choices=TORSION_TERMS,
    ),
    Option(
        "allow_implausible", "bool", False,
        "accept a rotor outside the plausibility bounds (never outside a hard range)",
    ),
)  # fmt: skip

_TABLE_DOC = {
    "mass": ("mass per length", "slug/ft or kg/m"),
    "torsional_inertia": ("sectional polar inertia about the cg", "slug ft^2/ft or kg m^2/m"),
    "EI": ("flap bending stiffness", "lbf ft^2 or N m^2"),
    "GJ": ("torsional stiffness", "lbf ft^2 or N m^2"),
    "cg_offset": (
        "chordwise cg offset, positive aft of the pitch axis (the quarter chord, thesis Sec. 2.1)",
        "ft or m",
    ),
}
#: the ``[tables]``: rows ``[r/R, value]``, stations strictly increasing from the hinge
#: (r/R = e) to the tip (r/R = 1), linear between stations
TABLE_OPTIONS = tuple(
    Option(
        t, "raw", REQUIRED,
        f"{doc}: [[r/R, value], ...] from the hinge to the tip, stations strictly increasing"
        + (", values > 0" if t in _POSITIVE_TABLES else ""),
        unit=unit, check=_span_table(t),
    )
    for t, (doc, unit) in _TABLE_DOC.items()
)  # fmt: skip

#: one ``[[servoflap]]`` table per flap
SERVOFLAP_OPTIONS = (
    Option("inner", "float", REQUIRED, "inner edge, inside the aerodynamic span", unit="r/R"),
    Option("outer", "float", REQUIRED, "outer edge, outboard of inner, at most 1", unit="r/R"),
    Option(
        "lift", "float", None, "lift effectiveness n-bar = c_l_eta / a, non-zero",
        default_doc="thin-airfoil flap theory: effectiveness c_l_eta / a of a plain flap of "
        "chord_fraction hinged at its leading edge (hhc.models.flap_aero)",
    ),
    Option(
        "moment", "float", None,
        "moment effectiveness p-bar = c_m_eta / a about the quarter chord (negative: a "
        "trailing-edge-down flap pitches the section nose down, thesis Eq. 2.32)",
        default_doc="thin-airfoil flap theory: effectiveness c_m_eta / a about the quarter "
        "chord (hhc.models.flap_aero)",
    ),
    Option(
        "chord_fraction", "float", 0.2,
        "flap chord / blade chord; the hinge is the flap's leading edge.  Gives lift, moment "
        "and the hinge moment when they are not stated",
        lo=0.0, hi=1.0, lo_open=True, hi_open=True,
    ),
    Option(
        "effectiveness", "float", 1.0,
        "flap effectiveness (gap and viscous losses) on the thin-airfoil flap terms; it scales "
        "the lift and moment only where they are not stated",
        lo=0.0, hi=1.5, lo_open=True,
    ),
    Option(
        "hinge_moment", "float", None,
        "hinge-moment effectiveness c_h_eta / a about the hinge, blade-chord based, positive "
        "trailing edge down (negative: the air pushes a deflected flap back); an explicit "
        "override of the steady thin-airfoil value (loads only, not the rotor dynamics)",
        default_doc="thin-airfoil flap theory (times effectiveness)",
    ),
    Option(
        "mass_per_span", "float", None, "flap mass per unit span m_f",
        unit="slug/ft or kg/m", lo=0.0,
        default_doc="assumption: a uniform plate carrying its chord share (chord_fraction) of "
        "the blade's section mass over the flap span",
    ),
    Option(
        "static_moment", "float", None,
        "flap static moment about the hinge per unit span S_f = int s dm, s aft of the hinge "
        "positive",
        unit="slug ft/ft or kg m/m",
        default_doc="assumption: uniform plate hinged at its leading edge, m_f c_f / 2 "
        "(c_f = chord_fraction x chord)",
    ),
    Option(
        "inertia", "float", None,
        "flap moment of inertia about the hinge per unit span I_f = int s^2 dm, at least "
        "static_moment^2 / mass_per_span",
        unit="slug ft^2/ft or kg m^2/m", lo=0.0,
        default_doc="assumption: uniform plate hinged at its leading edge, m_f c_f^2 / 3",
    ),
)  # fmt: skip

#: the section aerodynamics of the rotor model (issue 22; docs/unsteady-aerodynamics.md)
AERO_MODELS = ("quasi-steady", "unsteady")
#: what forces the Pitt-Peters inflow: the thesis's hub reactions or the disk's moments
INFLOW_FORCINGS = ("hub-reactions", "disk-moments")
#: finite-state lift deficiencies (hhc.models.unsteady.DEFICIENCIES)
DEFICIENCY_NAMES = ("jones", "fit4")

#: the ``[aerodynamics]`` table of a rotor file (scenarios can override each key)
AERODYNAMICS_OPTIONS = (
    Option(
        "model", "str", "quasi-steady",
        "section airloads: the thesis's quasi-steady ones (Sec. 2.4), or unsteady: "
        "Theodorsen's blade loads, the apparent mass, the three-quarter-chord pitch-rate lift "
        "and the circulatory lift deficiency C(k) in a finite-state form with aerodynamic lag "
        "states at spanwise stations, the servoflap's rate and acceleration terms included "
        "(LTI model and periodic rotor alike)",
        choices=AERO_MODELS,
    ),
    Option(
        "lift_deficiency", "bool", True,
        "with model = 'unsteady': the circulatory lift deficiency; false keeps the apparent "
        "mass and the pitch-rate lift with C = 1 (no lag states)",
    ),
    Option(
        "deficiency", "str", "jones",
        "finite-state approximation of C(k): R. T. Jones' two-state form (error <= 0.0146 "
        "over 0 <= k <= 2) or a four-state fit (<= 0.0015)",
        choices=DEFICIENCY_NAMES,
    ),
    Option(
        "inflow_forcing", "str", "hub-reactions",
        "what drives the Pitt-Peters inflow: the aerodynamic hub reactions (thesis Eqs. "
        "2.56-2.57, e x root shear) or the aerodynamic moments of the disk loading (Pitt and "
        "Peters' own forcing); the hub-load outputs are the hub reactions either way",
        choices=INFLOW_FORCINGS,
    ),
)  # fmt: skip


@document_options(*AERODYNAMICS_OPTIONS)
@dataclass(frozen=True)
class Aerodynamics:
    """The aerodynamic options of the rotor model (``[aerodynamics]``).

    Parameters
    ----------
    {options}

    Raises
    ------
    RotorInputError
        If a value is not one of the allowed ones.
    """

    model: str = "quasi-steady"
    lift_deficiency: bool = True
    deficiency: str = "jones"
    inflow_forcing: str = "hub-reactions"

    def __post_init__(self) -> None:
        given = {o.key: getattr(self, o.key) for o in AERODYNAMICS_OPTIONS}
        Table(given, "aerodynamics", "", RotorInputError).read_all(AERODYNAMICS_OPTIONS)

    @property
    def is_default(self) -> bool:
        """The thesis's model: quasi-steady airloads, hub-reaction inflow forcing."""
        return self == Aerodynamics()

    @property
    def unsteady(self) -> bool:
        return self.model == "unsteady"

    def replace(self, **changes) -> Aerodynamics:
        """A validated copy with some options changed (``None`` values are ignored).

        Parameters
        ----------
        **changes
            Option values by key (:data:`AERODYNAMICS_OPTIONS`).

        Returns
        -------
        Aerodynamics
        """
        known = {o.key for o in AERODYNAMICS_OPTIONS}
        for k in changes:
            if k not in known:
                raise RotorInputError(
                    f"unknown [aerodynamics] key {k!r}; allowed: {', '.join(sorted(known))}"
                )
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})

    def as_dict(self) -> dict:
        return {o.key: getattr(self, o.key) for o in AERODYNAMICS_OPTIONS}

    def label(self) -> str:
        """A short label, e.g. ``"unsteady (jones), disk-moments"``."""
        aero = self.model
        if self.unsteady:
            aero += f" ({self.deficiency})" if self.lift_deficiency else " (apparent mass)"
        return f"{aero}, {self.inflow_forcing}"


#: Plausibility bounds: quantity -> (lo, hi, what it is, where the bound comes from).  A rotor
#: outside them needs ``allow_implausible = true`` in ``[rotor]``.  The built-in rotors (model
#: CH-47: sigma 0.085, gamma 10.1, tip speed 210 m/s; H-34: 0.062, 8.1, 198 m/s) lie inside.
PLAUSIBILITY: dict[str, tuple[float, float, str, str]] = {
    "blades": (
        2, 8, "blade count N",
        "helicopters fly 2 to 8 blades (Mi-26: 8); the model needs N >= 3 in any case",
    ),
    "solidity": (
        0.03, 0.25, "solidity sigma = N c / (pi R)",
        "main rotors 0.05-0.12, heavy-lift and model rotors up to 0.2 (Leishman, Principles of "
        "Helicopter Aerodynamics, Ch. 2)",
    ),
    "chord": (
        0.02, 0.15, "chord c/R",
        "blade aspect ratios R/c of about 7 to 50",
    ),
    "lock_number": (
        2.0, 20.0, "Lock number gamma = rho a c R^4 / I_b",
        "articulated blades 5-10, light model and hingeless blades up to ~15, heavy blades ~3 "
        "(Johnson, Helicopter Theory, Sec. 9.2; Leishman Ch. 4)",
    ),
    "tip_speed": (
        30.0, 350.0, "tip speed Omega R [m/s]",
        "full-scale rotors 190-230 m/s, Mach-scaled models alike, low-speed models from ~30 m/s; "
        "350 m/s is past Mach 1 at the tip",
    ),
    "air_density": (
        0.1, 5.0, "density rho [kg/m^3]",
        "air from 15 km altitude (0.19) to cold sea level (1.4); heavy-gas tunnels (R-134a, "
        "about 4.2) included",
    ),
    "lift_slope": (
        2.0, 9.0, "lift slope a [1/rad]",
        "thin-airfoil 2 pi = 6.28, with compressibility up to ~8 (Prandtl-Glauert at M 0.6)",
    ),
    "ct_sigma": (0.01, 0.2, "blade loading C_T/sigma", "blade stall near 0.12-0.15"),
    "hinge_offset": (
        0.0, 0.15, "hinge offset e/R",
        "articulated 0.02-0.06, equivalent offset of hingeless rotors 0.1-0.15",
    ),
    "root_cutout": (0.0, 0.4, "root cutout r_c/R", "typically 0.15-0.25 R"),
    "tip_loss": (
        0.9, 1.0, "tip-loss station B",
        "Prandtl's 1 - sqrt(2 C_T)/N gives 0.95-0.98 (thesis: typically 0.96-0.98)",
    ),
    "cg_offset": (
        -0.5, 0.5, "cg offset x_cg / c from the pitch axis",
        "the section cg lies inside the chord, within +-0.5 c of the quarter chord",
    ),
    "radius_of_gyration": (
        0.05, 0.6, "section radius of gyration about the cg sqrt(I_cg / m) / c",
        "a thin plate of chord c has 0.29 c, all the mass at both edges 0.5 c",
    ),
    "mass_ratio": (
        1.0, 100.0, "max/min of the mass table",
        "root fittings and tip weights make a blade 5-20 times heavier locally",
    ),
    "EI": (
        1e-5, 1e6, "flap stiffness EI / (I_b R Omega^2)",
        "real blades 0.005-0.05 (first elastic flap 2.4-3/rev); a rigid-blade idealization up to "
        "1e6 (the H-34 file: 3.2e4) keeps the stiffness matrix's condition number "
        "(~EI x elements^4) within double precision",
    ),
    "GJ": (
        1e-5, 1e6, "torsional stiffness GJ / (I_b R Omega^2)",
        "real blades 0.005-0.05 (first torsion 3-10/rev); the upper bound as for EI",
    ),
    "flap_lift": (
        0.0, 1.0, "servoflap lift n-bar = c_l_eta / a",
        "thin-airfoil theory: 0.2 to 0.7 for 10-40 % chord flaps, below 1 (a whole-chord flap)",
    ),
    "flap_moment": (
        -0.3, 0.0, "servoflap moment p-bar = c_m_eta / a",
        "thin-airfoil theory: a trailing-edge-down flap pitches nose down, |p-bar| < 0.25",
    ),
    "flap_chord_fraction": (0.05, 0.5, "servoflap chord fraction", "flaps of 10-30 % chord"),
}  # fmt: skip


@document_options(*SERVOFLAP_OPTIONS)
@dataclass(frozen=True)
class Servoflap:
    """A trailing-edge servoflap on every blade (the keys of a ``[[servoflap]]`` table).

    Parameters
    ----------
    {options}
    """

    inner: float
    outer: float
    # None: not stated, from the flap geometry.  Typed float because every flap a
    # RotorProperties holds (all the model ever reads) has them resolved to floats in
    # RotorProperties.__post_init__ (Servoflap.resolved).
    lift: float = None  # type: ignore[assignment]
    moment: float = None  # type: ignore[assignment]
    chord_fraction: float = 0.2
    effectiveness: float = 1.0
    hinge_moment: float | None = None
    mass_per_span: float | None = None
    static_moment: float | None = None
    inertia: float | None = None

    def __post_init__(self) -> None:
        given = {
            o.key: getattr(self, o.key)
            for o in SERVOFLAP_OPTIONS
            if getattr(self, o.key) is not None  # absent: from the geometry
        }
        Table(given, "servoflap", "", RotorInputError, label="[[servoflap]]").read_all(
            SERVOFLAP_OPTIONS
        )
        if not self.outer > self.inner:
            raise RotorInputError(
                f"servoflap span {self.inner}-{self.outer}: outer edge must lie outboard of the "
                "inner edge"
            )

    @property
    def span(self) -> tuple[float, float]:
        return (self.inner, self.outer)

    def resolved(self, lift_slope: float) -> Servoflap:
        """This flap with ``lift`` and ``moment`` filled in from thin-airfoil flap theory where
        the file does not state them (:func:`~hhc.models.flap_aero.servoflap_coefficients` of
        the chord fraction, the blade's lift slope and the effectiveness).

        Parameters
        ----------
        lift_slope : float
            The blade's section lift slope a [1/rad].

        Returns
        -------
        Servoflap
            ``self`` if both are stated, else a copy with both set.
        """
        if self.lift is not None and self.moment is not None:
            return self
        n_bar, p_bar = servoflap_coefficients(
            self.chord_fraction, lift_slope, effectiveness=self.effectiveness
        )
        return dataclasses.replace(
            self,
            lift=n_bar if self.lift is None else self.lift,
            moment=p_bar if self.moment is None else self.moment,
        )


@dataclass(frozen=True)
class SpanTable:
    """A spanwise property table: stations r/R and values, linear in between.

    Calling the table, ``table(r)``, interpolates linearly (``numpy.interp``; constant beyond
    the end stations).

    Parameters
    ----------
    name : str
        Table name, one of :data:`TABLE_NAMES` (``mass``, ``torsional_inertia``, ``EI``,
        ``GJ``, ``cg_offset``).
    stations : numpy.ndarray, shape (n,)
        Spanwise stations r/R, strictly increasing from the hinge (r/R = e) to the tip (1).
    values : numpy.ndarray, shape (n,)
        Property values at the stations, in the rotor file's unit system (see the module
        docstring for each table's dimension).
    """

    name: str
    stations: np.ndarray
    values: np.ndarray

    def __call__(self, r: np.ndarray) -> np.ndarray:
        return np.interp(r, self.stations, self.values)


def _fail(source: str, where: str, msg: str) -> RotorInputError:
    """The error ``"<source>: <where>: <msg>"`` of a rotor (where: section and key)."""
    return file_error(RotorInputError, source, where, msg)


@document_options(*ROTOR_OPTIONS, *TOP_OPTIONS)
@dataclass(frozen=True)
class RotorProperties:
    """A validated rotor: scalars (thesis Table 3.1), spanwise tables and servoflaps.

    Dimensional quantities are in the file's unit system (``units``); the model uses the
    nondimensional form given by :meth:`nondimensional`.

    Parameters
    ----------
    {options}
    tables : dict of str to SpanTable
        The spanwise tables of :data:`TABLE_NAMES`, stations r/R from e to 1, values in the
        file's units.
    servoflaps : tuple of Servoflap
        The blade's servoflaps, inside the aerodynamic span and not overlapping (may be empty).
    aerodynamics : Aerodynamics, optional
        The ``[aerodynamics]`` options (default: the thesis's quasi-steady model).
    source : str, optional
        Where the rotor came from (file path or built-in name); prefixes error messages.

    Raises
    ------
    RotorInputError
        If any field is missing, of the wrong type, out of range, inconsistent or physically
        implausible (the message names the file, the field and the bound).
    """

    name: str
    units: str
    blades: int
    radius: float
    rotor_speed_rpm: float
    air_density: float
    chord: float
    hinge_offset: float
    root_cutout: float
    tip_loss: float
    lift_slope: float
    ct_sigma: float
    pitch_link_stiffness: float | str
    delta3_deg: float
    tables: dict[str, SpanTable]
    servoflaps: tuple[Servoflap, ...]
    source: str = ""
    description: str = ""
    allow_implausible: bool = False
    torsion_terms: str = "thesis"
    aerodynamics: Aerodynamics = field(default_factory=Aerodynamics)

    def __post_init__(self) -> None:
        src = self.source
        if not isinstance(src, str):
            raise RotorInputError(f"source = {src!r} must be a string")
        if not isinstance(self.aerodynamics, Aerodynamics):
            raise file_error(
                RotorInputError, src, "[aerodynamics]", "must be an Aerodynamics object"
            )
        for options, section in ((TOP_OPTIONS, TOP), (ROTOR_OPTIONS, "rotor")):
            given = {o.key: getattr(self, o.key) for o in options}
            Table(given, section, src, RotorInputError).read_all(options)
        if self.root_cutout < self.hinge_offset:
            raise _fail(
                src,
                "[rotor] root_cutout",
                f"root_cutout = {self.root_cutout} lies inboard of the hinge "
                f"(hinge_offset = {self.hinge_offset}); it must be >= the hinge offset",
            )
        if self.tip_loss <= self.root_cutout:
            raise _fail(
                src,
                "[rotor] tip_loss",
                f"tip_loss = {self.tip_loss} must lie outboard of root_cutout = {self.root_cutout}",
            )
        if self.delta3_deg != 0.0 and self.pitch_link_stiffness == "rigid":
            raise _fail(
                src,
                "[rotor] delta3_deg",
                "delta3_deg != 0 needs a finite pitch_link_stiffness (the pitch-flap coupling "
                "acts through the pitch-link spring)",
            )
        tables = Table(self.tables, "tables", src, RotorInputError)
        tables.read_all(TABLE_OPTIONS)
        tables.finish()
        if not isinstance(self.servoflaps, tuple) or not all(
            isinstance(f, Servoflap) for f in self.servoflaps
        ):
            raise file_error(
                RotorInputError, src, "servoflaps", "must be a tuple of Servoflap objects"
            )
        # lift / moment a file leaves out come from the flap geometry (thin-airfoil theory)
        resolved = tuple(f.resolved(self.lift_slope) for f in self.servoflaps)
        if any(a is not b for a, b in zip(resolved, self.servoflaps, strict=True)):
            object.__setattr__(self, "servoflaps", resolved)
        self._validate_tables()
        self._validate_flaps()
        self._validate_derived()
        self._validate_flap_mass()
        if not self.allow_implausible:
            problem = next(iter(self.implausibilities()), None)
            if problem is not None:
                raise file_error(
                    RotorInputError,
                    src,
                    "[rotor]",
                    f"physically implausible rotor: {problem}; fix the value, or set "
                    "allow_implausible = true in [rotor] to go past the plausibility bounds",
                )

    # -- validation helpers --------------------------------------------------------------
    def _validate_derived(self) -> None:
        """The quantities the model divides by or raises to powers must be finite: a valid
        but extreme input (radius 1e300) must not overflow into inf or NaN later."""
        src = self.source
        with np.errstate(all="ignore"):
            try:
                derived = {
                    "blade inertia I_b (mass table x radius^3)": self.blade_inertia,
                    "Lock number (density x chord x radius^4 / I_b)": self.lock_number,
                    "rotor speed Omega^2": self.omega**2,
                }
                nd = nondimensional(self)
            except OverflowError:
                derived, nd = {"radius^4": math.inf}, None
            except ZeroDivisionError:  # radius 1e-300: I_b underflows to 0 (the Lock number)
                derived = {
                    "blade inertia I_b (mass table x radius^3)": self.blade_inertia,
                    "radius^4": self.radius**4,
                }
                nd = None
        for what, v in derived.items():
            if not (math.isfinite(v) and v > 0.0):
                raise _fail(
                    src,
                    "[rotor]",
                    f"the {what} is {v:g}: the values are too extreme to compute with; give "
                    "the radius, rotor speed, density and tables in ordinary magnitudes",
                )
        for field_name in ("mass", "inertia", "EI", "GJ", "xcg"):
            arr = getattr(nd, field_name)
            positive = field_name != "xcg"
            if not np.all(np.isfinite(arr)) or (positive and np.any(arr <= 0.0)):
                raise _fail(
                    src,
                    "[tables]",
                    f"the nondimensional {field_name} table (normalized by R, Omega and I_b) "
                    "overflows or vanishes: the values are too extreme to compute with",
                )

    def implausibilities(self) -> list[str]:
        """Every plausibility bound of :data:`PLAUSIBILITY` the rotor violates, in words.

        Returns
        -------
        list of str
            One message per violated bound (empty for a plausible rotor), each naming the
            quantity, its value, the bound and its source.
        """
        c = self.chord * self.radius
        t = self.tables
        m = t["mass"].values
        nd = nondimensional(self)
        k_over_c = np.sqrt(nd.inertia / nd.mass) / self.chord  # sqrt(I_cg / m) / c
        xcg_over_c = t["cg_offset"].values / c
        # the quantities first, then what derives from several (solidity, Lock number)
        values: dict[str, tuple[float, float]] = {
            "blades": (self.blades, self.blades),
            "chord": (self.chord, self.chord),
            "tip_speed": (self.omega * self.radius * _M_PER_UNIT[self.units],) * 2,
            "air_density": (self.air_density * _DENSITY_SI[self.units],) * 2,
            "lift_slope": (self.lift_slope, self.lift_slope),
            "ct_sigma": (self.ct_sigma, self.ct_sigma),
            "hinge_offset": (self.hinge_offset, self.hinge_offset),
            "root_cutout": (self.root_cutout, self.root_cutout),
            "tip_loss": (self.tip_loss, self.tip_loss),
            "cg_offset": (float(np.min(xcg_over_c)), float(np.max(xcg_over_c))),
            "radius_of_gyration": (float(np.min(k_over_c)), float(np.max(k_over_c))),
            "mass_ratio": (float(np.max(m) / np.min(m)),) * 2,
            "EI": (float(np.min(nd.EI)), float(np.max(nd.EI))),
            "GJ": (float(np.min(nd.GJ)), float(np.max(nd.GJ))),
            "solidity": (self.solidity, self.solidity),
            "lock_number": (self.lock_number, self.lock_number),
        }
        values.update(self._flap_ranges())
        return _out_of_bounds(values)

    def _flap_ranges(self) -> dict[str, tuple[float, float]]:
        """The servoflaps' plausibility quantities (:meth:`implausibilities`), as (min, max)."""
        values: dict[str, tuple[float, float]] = {}
        for f in self.servoflaps:
            # __post_init__ resolved absent lift / moment from the geometry
            assert f.lift is not None and f.moment is not None
            for key, v in (
                ("flap_lift", f.lift),
                ("flap_moment", f.moment),
                ("flap_chord_fraction", f.chord_fraction),
            ):
                lo, hi = values.get(key, (v, v))
                values[key] = (min(lo, v), max(hi, v))
        return values

    def _validate_tables(self) -> None:
        e = self.hinge_offset
        for name in TABLE_NAMES:
            r = self.tables[name].stations
            if abs(r[0] - e) > 1e-9 or abs(r[-1] - 1.0) > 1e-9:
                raise _fail(
                    self.source,
                    f"[tables] {name}",
                    f"stations must run from the hinge r/R = {e} to the tip r/R = 1 (inside "
                    f"[e, 1]); got {r[0]} to {r[-1]}",
                )

    def flap_mass(self, flap: Servoflap) -> tuple[float, float, float]:
        """Mass per span, static moment and inertia about the hinge of a servoflap, in the
        file's units: the ``[[servoflap]]`` values, each absent one from the stated
        assumption (a uniform plate of chord c_f = chord_fraction x chord hinged at its
        leading edge, carrying its chord share of the blade's section mass over the flap span:
        m_f = chord_fraction x mean mass, S_f = m_f c_f / 2, I_f = m_f c_f^2 / 3).

        Parameters
        ----------
        flap : Servoflap
            One of this rotor's flaps.

        Returns
        -------
        (float, float, float)
            m_f, S_f, I_f per unit span.
        """
        E = flap.chord_fraction
        c_f = E * self.chord * self.radius
        if flap.mass_per_span is None:
            tab = self.tables["mass"]
            a, b = flap.inner, flap.outer
            x = np.concatenate(([a], tab.stations[(tab.stations > a) & (tab.stations < b)], [b]))
            y = tab(x)
            mean = float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)) / (b - a))
            m_f = E * mean
        else:
            m_f = float(flap.mass_per_span)
        s_f = m_f * c_f / 2.0 if flap.static_moment is None else float(flap.static_moment)
        i_f = m_f * c_f**2 / 3.0 if flap.inertia is None else float(flap.inertia)
        return m_f, s_f, i_f

    def _validate_flap_mass(self) -> None:
        # after _validate_derived: a finite chord x radius keeps c_f^2 finite
        src = self.source
        for f in sorted(self.servoflaps, key=lambda f: f.inner):
            m_f, s_f, i_f = self.flap_mass(f)
            if m_f == 0.0 and (s_f != 0.0 or i_f != 0.0):
                raise _fail(
                    src,
                    "[[servoflap]] mass_per_span",
                    f"servoflap {f.inner}-{f.outer}: mass_per_span = 0 with static_moment = "
                    f"{s_f:g} and inertia = {i_f:g}; a massless flap has neither, set them to 0",
                )
            if m_f > 0.0 and i_f < s_f**2 / m_f * (1.0 - 1e-12):
                raise _fail(
                    src,
                    "[[servoflap]] inertia",
                    f"servoflap {f.inner}-{f.outer}: inertia = {i_f:g} is below "
                    f"static_moment^2 / mass_per_span = {s_f**2 / m_f:g}; no mass distribution "
                    "has that, check the values",
                )

    def _validate_flaps(self) -> None:
        src = self.source
        flaps = sorted(self.servoflaps, key=lambda f: f.inner)
        for f in flaps:
            if f.inner < self.root_cutout - 1e-12 or f.outer > 1.0 + 1e-12:
                raise _fail(
                    src,
                    "[[servoflap]]",
                    f"servoflap span {f.inner}-{f.outer} lies outside the aerodynamic span "
                    f"r/R = {self.root_cutout}-1.0; move it inside",
                )
        B = self.tip_loss
        for f in flaps:
            inside = min(f.outer, B) - f.inner
            if inside <= 0.0:
                raise _fail(
                    src,
                    "[[servoflap]]",
                    f"servoflap span {f.inner}-{f.outer} lies outboard of the tip-loss station "
                    f"B = {B:g}, where the model drops all loading: the flap would have no "
                    "authority; move it inboard of B",
                )
            if inside < 0.5 * (f.outer - f.inner) and not self.allow_implausible:
                raise _fail(
                    src,
                    "[[servoflap]]",
                    f"servoflap span {f.inner}-{f.outer}: only {inside / (f.outer - f.inner):.0%} "
                    f"of it lies inboard of the tip-loss station B = {B:g} (the model drops the "
                    "loading outboard of B); move it inboard, or set allow_implausible = true",
                )
            if f.lift == 0.0:
                raise _fail(
                    src,
                    "[[servoflap]]",
                    f"servoflap {f.inner}-{f.outer}: lift = 0 gives the flap no authority; "
                    "give n-bar = c_l_eta / a > 0",
                )
        for a, b in zip(flaps, flaps[1:], strict=False):
            if b.inner < a.outer - 1e-12:
                raise _fail(
                    src,
                    "[[servoflap]]",
                    f"servoflaps {a.inner}-{a.outer} and {b.inner}-{b.outer} overlap; "
                    "flaps must not overlap",
                )

    # -- derived quantities ---------------------------------------------------------------
    @property
    def solidity(self) -> float:
        """sigma = N c / (pi R)."""
        return self.blades * self.chord / math.pi

    @property
    def omega(self) -> float:
        """Rotor speed Omega [rad/s]."""
        return self.rotor_speed_rpm * 2.0 * math.pi / 60.0

    @property
    def blade_inertia(self) -> float:
        """Characteristic inertia I_b = int_e^R m r^2 dr (thesis notation list, App. A.2),
        exact for the piecewise-linear mass table, in the file's units."""
        tab = self.tables["mass"]
        r = tab.stations * self.radius
        m = tab.values
        r0, r1, m0, m1 = r[:-1], r[1:], m[:-1], m[1:]
        h = r1 - r0
        slope = (m1 - m0) / h
        # int (m0 + slope (x - r0)) x^2 dx over [r0, r1]
        a = m0 - slope * r0
        integral = a * (r1**3 - r0**3) / 3.0 + slope * (r1**4 - r0**4) / 4.0
        return float(np.sum(integral))

    @property
    def lock_number(self) -> float:
        """gamma = rho a c R^4 / I_b (thesis notation list)."""
        c = self.chord * self.radius
        return self.air_density * self.lift_slope * c * self.radius**4 / self.blade_inertia

    def with_servoflaps(self, spans) -> RotorProperties:
        """A copy with the servoflaps replaced by flaps over ``spans``.

        Each new flap keeps the first existing flap's chord fraction and lift and moment
        coefficients.

        Parameters
        ----------
        spans : iterable of (float, float)
            ``[(inner, outer), ...]`` spanwise edges r/R of the new flaps.

        Returns
        -------
        RotorProperties
            The validated copy.

        Raises
        ------
        RotorInputError
            If the rotor has no servoflap to copy coefficients from, or a span is invalid.
        """
        if not self.servoflaps:
            raise RotorInputError(f"{self.name}: has no servoflap to copy coefficients from")
        proto = self.servoflaps[0]
        flaps = tuple(dataclasses.replace(proto, inner=float(a), outer=float(b)) for a, b in spans)
        if type(self) is not RotorProperties:  # a subclass may validate more: the full path
            return dataclasses.replace(self, servoflaps=flaps)
        return self._with_validated_flaps(flaps)

    def _with_validated_flaps(self, flaps: tuple[Servoflap, ...]) -> RotorProperties:
        """A copy with ``flaps``, checking only what depends on the flaps.

        The trusted internal path of :meth:`with_servoflaps`: ``self`` passed
        ``__post_init__`` (a frozen, validated rotor), and every check of ``__post_init__``
        that does not read the servoflaps (the options, tables and derived quantities, the
        plausibility of the blade) has the same result on the copy, so the copy runs the
        others only, in ``__post_init__``'s order: the same first error as a full validation
        (the flaps themselves are user input and always checked).  Never a path for a rotor
        built from unvalidated fields.
        """
        new = object.__new__(RotorProperties)
        for name in _ROTOR_FIELDS:
            object.__setattr__(new, name, getattr(self, name))
        if not isinstance(flaps, tuple) or not all(isinstance(f, Servoflap) for f in flaps):
            raise file_error(
                RotorInputError, self.source, "servoflaps", "must be a tuple of Servoflap objects"
            )
        object.__setattr__(new, "servoflaps", tuple(f.resolved(self.lift_slope) for f in flaps))
        new._validate_flaps()
        new._validate_flap_mass()
        if not self.allow_implausible:
            problem = next(iter(_out_of_bounds(new._flap_ranges())), None)
            if problem is not None:
                raise file_error(
                    RotorInputError,
                    self.source,
                    "[rotor]",
                    f"physically implausible rotor: {problem}; fix the value, or set "
                    "allow_implausible = true in [rotor] to go past the plausibility bounds",
                )
        return new

    def replace(self, **changes) -> RotorProperties:
        """A validated copy with some fields changed.

        Parameters
        ----------
        **changes
            New field values by name (as for :func:`dataclasses.replace`).

        Returns
        -------
        RotorProperties
            The copy, validated like a new rotor.
        """
        return dataclasses.replace(self, **changes)

    def summary(self) -> dict:
        """Scalars a report echoes (JSON-friendly)."""
        return {
            "name": self.name,
            "blades": self.blades,
            "radius": self.radius,
            "units": self.units,
            "rotor_speed_rpm": self.rotor_speed_rpm,
            "solidity": self.solidity,
            "chord": self.chord,
            "hinge_offset": self.hinge_offset,
            "lift_slope": self.lift_slope,
            "root_cutout": self.root_cutout,
            "tip_loss": self.tip_loss,
            "ct_sigma": self.ct_sigma,
            "lock_number": self.lock_number,
            "pitch_link_stiffness": self.pitch_link_stiffness,
            "servoflaps": [
                {"inner": f.inner, "outer": f.outer, "lift": f.lift, "moment": f.moment}
                for f in self.servoflaps
            ],
        }


#: the fields of a RotorProperties (what its trusted copy carries over)
_ROTOR_FIELDS = tuple(f.name for f in dataclasses.fields(RotorProperties))


def _out_of_bounds(values: dict[str, tuple[float, float]]) -> list[str]:
    """The :data:`PLAUSIBILITY` bounds that (min, max) ranges by key violate, in words."""
    out = []
    for key, (vmin, vmax) in values.items():
        lo, hi, what, why = PLAUSIBILITY[key]
        if vmin < lo or vmax > hi:
            v = vmin if vmin < lo else vmax
            out.append(f"{what} = {v:.4g} outside [{lo:g}, {hi:g}] ({why})")
    return out


@dataclass(frozen=True)
class NondimensionalBlade:
    """The blade in the thesis's nondimensional form (normalized by R, Omega, I_b).

    Tables are on a common station vector ``r`` (r/R, from the hinge to the tip).

    Parameters
    ----------
    r : numpy.ndarray, shape (n,)
        Stations r/R (the union of all table stations), from the hinge to the tip.
    mass : numpy.ndarray, shape (n,)
        Mass per length, m R^3 / I_b.
    inertia : numpy.ndarray, shape (n,)
        Sectional polar inertia about the cg, I_cg R / I_b.
    EI : numpy.ndarray, shape (n,)
        Flap bending stiffness, EI / (I_b R Omega^2).
    GJ : numpy.ndarray, shape (n,)
        Torsional stiffness, GJ / (I_b R Omega^2).
    xcg : numpy.ndarray, shape (n,)
        Chordwise cg offset x_cg / R, positive aft of the pitch axis (quarter chord).
    k_theta : float
        Pitch-link stiffness k / (I_b Omega^2) (``inf`` for a rigid pitch link).
    delta3 : float
        Pitch-flap coupling angle delta_3 (rad).
    hinge : float
        Hinge offset e/R.
    stations : numpy.ndarray, shape (n,)
        The table stations r/R (the same vector as ``r``).
    complete_torsion : bool, optional
        ``[rotor] torsion_terms = "complete"``: the finite-element stiffness carries the
        propeller moment and the centrifugal cg-offset coupling (:mod:`hhc.models.fem`).
    """

    r: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    EI: np.ndarray
    GJ: np.ndarray
    xcg: np.ndarray
    k_theta: float
    delta3: float
    hinge: float
    stations: np.ndarray | None = field(repr=False, default=None)
    complete_torsion: bool = False


def nondimensional(props: RotorProperties) -> NondimensionalBlade:
    """The nondimensional blade on the union of all table stations (thesis App. D units).

    Parameters
    ----------
    props : RotorProperties
        The dimensional rotor.

    Returns
    -------
    NondimensionalBlade
        Tables normalized by R, Omega and I_b; ``delta3`` converted from degrees to rad.
    """
    # the union of the table stations (sorted, each once; np.unique would import numpy.ma)
    r = np.sort(np.concatenate([props.tables[t].stations for t in TABLE_NAMES]))
    r = r[np.concatenate(([True], np.diff(r) > 0))]
    R = props.radius
    Ib = props.blade_inertia
    Om = props.omega
    t = props.tables
    k = props.pitch_link_stiffness
    k_nd = math.inf if k == "rigid" else float(k) / (Ib * Om**2)
    return NondimensionalBlade(
        r=r,
        mass=t["mass"](r) * R**3 / Ib,
        inertia=t["torsional_inertia"](r) * R / Ib,
        EI=t["EI"](r) / (Ib * R * Om**2),
        GJ=t["GJ"](r) / (Ib * R * Om**2),
        xcg=t["cg_offset"](r) / R,
        k_theta=k_nd,
        delta3=math.radians(props.delta3_deg),
        hinge=props.hinge_offset,
        stations=r,
        complete_torsion=props.torsion_terms == "complete",
    )


# -- the rotor file: reading, writing, reference ---------------------------------------------
def rotor_from_dict(data: dict, source: str = "") -> RotorProperties:
    """Build and validate a :class:`RotorProperties` from parsed TOML data.

    Parameters
    ----------
    data : dict
        The parsed rotor file (keys: :data:`TOP_OPTIONS`, ``[rotor]`` :data:`ROTOR_OPTIONS`,
        ``[tables]`` :data:`TABLE_OPTIONS`, ``[[servoflap]]`` :data:`SERVOFLAP_OPTIONS`,
        the optional ``[aerodynamics]`` :data:`AERODYNAMICS_OPTIONS`).
    source : str, optional
        File path or name used in error messages (and, without ``rotor.name``, for the name).

    Returns
    -------
    RotorProperties

    Raises
    ------
    RotorInputError
        If a section or key is missing or unknown, or a value is invalid.
    """
    top = Table(data, TOP, source, RotorInputError)  # the values: RotorProperties checks them
    head = top.given(TOP_OPTIONS)
    rotor = top.table("rotor", required=True)
    section = top.table("tables", required=True)
    assert rotor is not None and section is not None  # required: never None
    scalars = rotor.given(ROTOR_OPTIONS)
    rotor.finish()
    tables = section.read_all(TABLE_OPTIONS)
    section.finish()
    flaps = []
    for entry in top.tables("servoflap"):
        given = entry.read_all(SERVOFLAP_OPTIONS)
        entry.finish()
        try:
            flaps.append(Servoflap(**given))
        except RotorInputError as exc:
            raise entry.fail(str(exc)) from exc
    aero = Aerodynamics()
    aero_section = top.table("aerodynamics")
    if aero_section is not None:
        given = aero_section.read_all(AERODYNAMICS_OPTIONS)
        aero_section.finish()
        aero = Aerodynamics(**given)
    top.finish()
    if scalars["name"] is None:
        scalars["name"] = Path(source).stem if source else "rotor"
    return RotorProperties(
        **head,
        **scalars,
        tables=tables,
        servoflaps=tuple(flaps),
        source=source,
        aerodynamics=aero,
    )


def load_rotor(name_or_path: str | Path) -> RotorProperties:
    """Load a built-in rotor by name (``h34``, ``ch47-model``) or a rotor TOML file by path.

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        A key of :data:`BUILTIN_ROTORS` or the path of a rotor TOML file.

    Returns
    -------
    RotorProperties

    Raises
    ------
    RotorInputError
        If the name is neither a built-in rotor nor an existing file, the file is not a regular
        readable UTF-8 file (:func:`hhc._files.read_text`), not valid TOML, or its contents are
        invalid.
    """
    key = str(name_or_path)
    if key in BUILTIN_ROTORS:
        text = resources.files("hhc.models").joinpath("data", BUILTIN_ROTORS[key]).read_text()
        source = f"built-in rotor '{key}'"
        data = parse_toml(text, source, error=RotorInputError)
    else:
        path = Path(key)
        if not path.exists():
            raise MissingRotorFileError(
                f"unknown rotor {key!r}{did_you_mean(key, BUILTIN_ROTORS)}: not a built-in "
                f"({', '.join(BUILTIN_ROTORS)}) and no such file"
            )
        source = str(path)
        data = read_toml(path, "rotor file", error=RotorInputError)
    return rotor_from_dict(data, source)


def _number_text(v: float) -> str:
    """A float in a written rotor file: 7 significant digits, always with a decimal point."""
    s = f"{v:.7g}"
    return s if "e" in s or "." in s else s + ".0"


def rotor_file_text(rotor: RotorProperties, *, header: str = "", description: str = "") -> str:
    """The rotor-file text of a rotor, written key by key from the declarations.

    Floats are written with 7 significant digits (a written rotor reads back to within
    5e-8 relative); each dimensional value carries its unit in the file's unit system.

    Parameters
    ----------
    rotor : RotorProperties
        The rotor.
    header : str, optional
        Comment lines written first (each prefixed with ``#``).
    description : str, optional
        The file's ``description``; default the rotor's.

    Returns
    -------
    str
    """
    out = [f"# {line}".rstrip() for line in header.splitlines()]

    def _unit(opt: Option) -> str:  # "ft or m": the unit in the rotor's system
        units = opt.unit.split(" or ")
        return units[UNIT_SYSTEMS.index(rotor.units)] if len(units) == 2 else opt.unit

    def line(opt: Option, v) -> str:
        text = toml_value(v) if isinstance(v, str | bool | int) else _number_text(float(v))
        unit = _unit(opt)
        return f"{opt.key} = {text}" + (f"  # {unit}" if unit and not isinstance(v, str) else "")

    out += [f"units = {toml_value(rotor.units)}"]
    out += [f"description = {toml_value(description or rotor.description)}", "", "[rotor]"]
    out += [line(opt, getattr(rotor, opt.key)) for opt in ROTOR_OPTIONS]
    out += ["", "[tables]", "# [r/R, value]; linear between stations"]
    for opt in TABLE_OPTIONS:
        tab = rotor.tables[opt.key]
        rows = [
            f"[{_number_text(r)}, {_number_text(v)}]"
            for r, v in zip(tab.stations, tab.values, strict=True)
        ]
        out.append(f"{opt.key} = [  # {_unit(opt)}")
        out += ["  " + ", ".join(rows[i : i + 3]) + "," for i in range(0, len(rows), 3)]
        out.append("]")
    if not rotor.aerodynamics.is_default:
        out += ["", "[aerodynamics]"] + [
            line(o, getattr(rotor.aerodynamics, o.key))
            for o in AERODYNAMICS_OPTIONS
            if getattr(rotor.aerodynamics, o.key) != o.default
        ]
    for f in rotor.servoflaps:
        out += ["", "[[servoflap]]"] + [
            line(o, getattr(f, o.key)) for o in SERVOFLAP_OPTIONS if getattr(f, o.key) is not None
        ]
    return "\n".join(out) + "\n"


def rotor_format_markdown() -> str:
    """The rotor-file format reference (the content of ``docs/rotor-format.md``)."""
    bounds = [
        f"| {what} | [{lo:g}, {hi:g}] | {why.replace('|', chr(92) + '|')} |"
        for lo, hi, what, why in PLAUSIBILITY.values()
    ]
    plausible = (
        "Beyond the hard ranges above, a rotor must look like a rotor. A rotor outside one of "
        "these bounds is refused unless `[rotor] allow_implausible = true` (which never lifts a "
        "type, a finiteness or a hard range, nor the servoflap rules).\n\n"
        "| quantity | bounds | where the bound comes from |\n|---|---|---|\n" + "\n".join(bounds)
    )
    return reference_markdown(
        "Rotor file format",
        "models/properties.py",
        "A rotor file is a TOML file describing one rotor and its blade: the scalars of the "
        "thesis's Table 3.1, spanwise property tables and the servoflaps. Scenarios name it in "
        "`[rotor] name` and `hhc calibrate` writes one; `models/data/ch47-model.toml` is a "
        "commented example. Dimensional values are in the file's unit system. Unknown keys and "
        "sections are rejected, and every error names the file, the section, the key and the "
        "allowed range.",
        [
            ("## Top level", "", TOP_OPTIONS),
            ("## [rotor] (required)", "The rotor's scalars.", ROTOR_OPTIONS),
            (
                "## [tables] (required)",
                "Spanwise tables `[[r/R, value], ...]`, stations strictly increasing from the "
                "hinge (r/R = e) to the tip (r/R = 1); properties are linear between stations.",
                TABLE_OPTIONS,
            ),
            (
                "## [[servoflap]]",
                "One table per trailing-edge servoflap (on every blade); flaps lie inside the "
                "aerodynamic span (root_cutout to 1), do not overlap, and at least half of each "
                "lies inboard of the tip-loss station B.",
                SERVOFLAP_OPTIONS,
            ),
            (
                "## [aerodynamics]",
                "The rotor model's section aerodynamics and inflow forcing (issue 22, "
                "`docs/unsteady-aerodynamics.md`); a scenario's `[aerodynamics]` overrides "
                "each key. The defaults are the thesis's model.",
                AERODYNAMICS_OPTIONS,
            ),
            ("## Physical plausibility", plausible, ()),
        ],
    )

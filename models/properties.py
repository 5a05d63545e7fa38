"""Rotor and blade descriptions: the TOML rotor file, its validation and its nondimensional form.

A rotor file has four parts (see ``models/data/ch47-model.toml`` for a commented example):

``units``
    ``"ft-slug-s"`` (lengths ft, mass slug, force lbf) or ``"m-kg-s"`` (m, kg, N).
``[rotor]``
    The scalars of thesis Table 3.1: ``blades``, ``radius``, ``rotor_speed_rpm``,
    ``air_density``, ``chord`` (c/R), ``hinge_offset`` (e/R), ``root_cutout`` (r_c/R),
    ``tip_loss`` (B), ``lift_slope`` (a, 1/rad), ``ct_sigma`` (nominal blade loading),
    ``pitch_link_stiffness`` (``"rigid"`` or torque per radian, force*length/rad) and
    ``delta3_deg``.
``[tables]``
    Spanwise tables ``[[r/R, value], ...]``, stations strictly increasing from the hinge
    (r/R = e) to the tip (r/R = 1), properties linear between stations:
    ``mass`` (mass/length), ``torsional_inertia`` (sectional polar inertia about the cg,
    mass*length^2/length), ``EI`` and ``GJ`` (force*length^2), ``cg_offset`` (length, positive
    aft of the pitch axis, which is the quarter chord, thesis Sec. 2.1).
``[[servoflap]]``
    One table per flap: ``inner`` and ``outer`` edge (r/R), ``chord_fraction``, ``lift``
    (n-bar = c_l_eta / a) and ``moment`` (p-bar = c_m_eta / a).

Every problem raises :class:`RotorInputError` naming the file, the field and the allowed range.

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
from hhc._validation import is_number
from hhc.errors import RotorInputError

__all__ = [
    "BUILTIN_ROTORS",
    "PLAUSIBILITY",
    "TABLE_NAMES",
    "UNIT_SYSTEMS",
    "NondimensionalBlade",
    "RotorProperties",
    "Servoflap",
    "SpanTable",
    "load_rotor",
    "nondimensional",
    "rotor_from_dict",
]

UNIT_SYSTEMS = {"ft-slug-s", "m-kg-s"}
TABLE_NAMES = ("mass", "torsional_inertia", "EI", "GJ", "cg_offset")
_POSITIVE_TABLES = ("mass", "torsional_inertia", "EI", "GJ")
_ROTOR_KEYS = {
    "name",
    "blades",
    "radius",
    "rotor_speed_rpm",
    "air_density",
    "chord",
    "hinge_offset",
    "root_cutout",
    "tip_loss",
    "lift_slope",
    "ct_sigma",
    "pitch_link_stiffness",
    "delta3_deg",
    "allow_implausible",
}
_FLAP_KEYS = {"inner", "outer", "chord_fraction", "lift", "moment"}
_TOP_KEYS = {"units", "rotor", "tables", "servoflap", "description"}
BUILTIN_ROTORS = {"h34": "h34.toml", "ch47-model": "ch47-model.toml"}
#: metres per foot and (kg/m^3) per (slug/ft^3): plausibility bounds are stated in SI
_M_PER_UNIT = {"ft-slug-s": 0.3048, "m-kg-s": 1.0}
_DENSITY_SI = {"ft-slug-s": 515.379, "m-kg-s": 1.0}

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


@dataclass(frozen=True)
class Servoflap:
    """A trailing-edge servoflap on every blade.

    Parameters
    ----------
    inner, outer : float
        Spanwise edges r/R (inner < outer).
    chord_fraction : float
        Flap chord / blade chord (informational; the aerodynamics enter through lift/moment).
    lift : float
        n-bar = c_l_eta / a, the flap lift effectiveness normalized by the lift slope.
    moment : float
        p-bar = c_m_eta / a about the quarter chord, negative: a trailing-edge-down flap
        pitches the section nose down (thesis Eq. 2.32).
    """

    inner: float
    outer: float
    lift: float
    moment: float
    chord_fraction: float = 0.2

    def __post_init__(self) -> None:
        for name in ("inner", "outer", "chord_fraction", "lift", "moment"):
            v = getattr(self, name)
            if not is_number(v) or not math.isfinite(v):
                raise RotorInputError(f"servoflap {name} must be a finite number; got {v!r}")
        if not self.outer > self.inner:
            raise RotorInputError(
                f"servoflap span {self.inner}-{self.outer}: outer edge must lie outboard of the "
                "inner edge"
            )
        if not 0.0 < self.chord_fraction < 1.0:
            raise RotorInputError(
                f"servoflap chord_fraction {self.chord_fraction} must lie in (0, 1)"
            )

    @property
    def span(self) -> tuple[float, float]:
        return (self.inner, self.outer)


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


def _short(v, limit: int = 60) -> str:
    """A value as it would read in the file, shortened for a message."""
    text = repr(v).replace("True", "true").replace("False", "false")
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _fail(source: str, msg: str) -> RotorInputError:
    prefix = f"{source}: " if source else ""
    return RotorInputError(prefix + msg)


@dataclass(frozen=True)
class RotorProperties:
    """A validated rotor: scalars (thesis Table 3.1), spanwise tables and servoflaps.

    Dimensional quantities are in the file's unit system (``units``); the model uses the
    nondimensional form given by :meth:`nondimensional`.

    Parameters
    ----------
    name : str
        Rotor name (the file's ``rotor.name``, else the file stem).
    units : str
        Unit system, one of :data:`UNIT_SYSTEMS`: ``"ft-slug-s"`` or ``"m-kg-s"``.
    blades : int
        Number of blades N >= 3 (the constant-coefficient MBC model keeps collective and first
        cyclic only).
    radius : float
        Rotor radius R (ft or m), > 0.
    rotor_speed_rpm : float
        Rotor speed Omega in rev/min, > 0.
    air_density : float
        Air density rho (slug/ft^3 or kg/m^3), > 0.
    chord : float
        Blade chord c/R, in (0, 0.5].
    hinge_offset : float
        Flap hinge offset e/R, in [0, 0.3].
    root_cutout : float
        Root cutout r_c/R (inboard end of the aerodynamic span), in [e, 0.9].
    tip_loss : float
        Tip-loss station B (r/R; no lift outboard of it), in (0.5, 1], outboard of the root
        cutout.
    lift_slope : float
        Section lift-curve slope a (1/rad), > 0.
    ct_sigma : float
        Nominal blade loading C_T/sigma, > 0 (sets the 1 g reference C_T0 = sigma C_T/sigma).
    pitch_link_stiffness : float or str
        ``"rigid"`` or the pitch-link torsional stiffness k (torque per radian,
        force*length/rad), > 0.
    delta3_deg : float
        Pitch-flap coupling angle delta_3 (degrees), in [-60, 60]; non-zero needs a finite
        ``pitch_link_stiffness``.
    tables : dict of str to SpanTable
        The spanwise tables of :data:`TABLE_NAMES`, stations r/R from e to 1, values in the
        file's units.
    servoflaps : tuple of Servoflap
        The blade's servoflaps, inside the aerodynamic span and not overlapping (may be empty).
    source : str, optional
        Where the rotor came from (file path or built-in name); prefixes error messages.
    description : str, optional
        Free text from the file's ``description``.
    allow_implausible : bool, optional
        Accept a rotor outside the plausibility bounds of :data:`PLAUSIBILITY` (the hard
        checks still apply).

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

    def __post_init__(self) -> None:
        src = self.source
        for key in ("name", "source", "description"):
            if not isinstance(getattr(self, key), str):
                raise _fail(src, f"rotor.{key} = {getattr(self, key)!r} must be a string")
        if not isinstance(self.allow_implausible, bool):
            raise _fail(
                src, f"rotor.allow_implausible = {self.allow_implausible!r} must be true or false"
            )
        if not isinstance(self.units, str) or self.units not in UNIT_SYSTEMS:
            raise _fail(
                src, f"units {self.units!r} unknown; allowed: {', '.join(sorted(UNIT_SYSTEMS))}"
            )
        if not isinstance(self.blades, int) or isinstance(self.blades, bool) or self.blades < 3:
            raise _fail(
                src,
                f"rotor.blades = {self.blades!r}: needs an integer >= 3 (the constant-coefficient "
                "MBC model keeps collective and first cyclic only)",
            )
        positive = {
            "radius": self.radius,
            "rotor_speed_rpm": self.rotor_speed_rpm,
            "air_density": self.air_density,
            "lift_slope": self.lift_slope,
            "ct_sigma": self.ct_sigma,
        }
        for key, v in positive.items():
            if not is_number(v) or not math.isfinite(v) or v <= 0:
                raise _fail(src, f"rotor.{key} = {v!r} must be a positive finite number")
        ratios = {
            "chord": (self.chord, 0.0, 0.5),
            "hinge_offset": (self.hinge_offset, 0.0, 0.3),
            "root_cutout": (self.root_cutout, 0.0, 0.9),
            "tip_loss": (self.tip_loss, 0.5, 1.0),
        }
        for key, (v, lo, hi) in ratios.items():
            if not is_number(v) or not math.isfinite(v):
                raise _fail(src, f"rotor.{key} = {v!r} must be a finite number")
            lo_ok = v >= lo if key in ("hinge_offset", "root_cutout") else v > lo
            if not (lo_ok and v <= hi):
                bracket = "[" if key in ("hinge_offset", "root_cutout") else "("
                raise _fail(
                    src, f"rotor.{key} = {v} outside the allowed range {bracket}{lo}, {hi}] (r/R)"
                )
        if self.root_cutout < self.hinge_offset:
            raise _fail(
                src,
                f"rotor.root_cutout = {self.root_cutout} lies inboard of the hinge "
                f"(hinge_offset = {self.hinge_offset}); it must be >= the hinge offset",
            )
        if self.tip_loss <= self.root_cutout:
            raise _fail(src, "rotor.tip_loss must lie outboard of rotor.root_cutout")
        k = self.pitch_link_stiffness
        if isinstance(k, str):
            if k != "rigid":
                raise _fail(
                    src,
                    f"rotor.pitch_link_stiffness = {k!r}: give 'rigid' or a positive number "
                    "(torque per radian)",
                )
        elif not is_number(k) or not math.isfinite(k) or k <= 0:
            raise _fail(
                src,
                f"rotor.pitch_link_stiffness = {k!r} must be 'rigid' or positive: a free root "
                "(zero stiffness) duplicates the rigid-pitch mode q0, which the model carries "
                "separately (thesis Sec. 2.3)",
            )
        if not is_number(self.delta3_deg) or not -60.0 <= self.delta3_deg <= 60.0:
            raise _fail(src, f"rotor.delta3_deg = {self.delta3_deg!r} must lie in [-60, 60] deg")
        if self.delta3_deg != 0.0 and k == "rigid":
            raise _fail(
                src,
                "rotor.delta3_deg != 0 needs a finite pitch_link_stiffness (the pitch-flap "
                "coupling acts through the pitch-link spring)",
            )
        if not isinstance(self.tables, dict) or not all(
            isinstance(t, SpanTable) for t in self.tables.values()
        ):
            raise _fail(src, "tables must map table names to SpanTable objects")
        if not isinstance(self.servoflaps, tuple) or not all(
            isinstance(f, Servoflap) for f in self.servoflaps
        ):
            raise _fail(src, "servoflaps must be a tuple of Servoflap objects")
        self._validate_tables()
        self._validate_flaps()
        self._validate_derived()
        if not self.allow_implausible:
            problem = next(iter(self.implausibilities()), None)
            if problem is not None:
                raise _fail(
                    src,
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
        for what, v in derived.items():
            if not (math.isfinite(v) and v > 0.0):
                raise _fail(
                    src,
                    f"the {what} is {v:g}: the values are too extreme to compute with; give "
                    "the radius, rotor speed, density and tables in ordinary magnitudes",
                )
        for field_name in ("mass", "inertia", "EI", "GJ", "xcg"):
            arr = getattr(nd, field_name)
            positive = field_name != "xcg"
            if not np.all(np.isfinite(arr)) or (positive and np.any(arr <= 0.0)):
                raise _fail(
                    src,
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
        for f in self.servoflaps:
            for key, v in (
                ("flap_lift", f.lift),
                ("flap_moment", f.moment),
                ("flap_chord_fraction", f.chord_fraction),
            ):
                lo, hi = values.get(key, (v, v))
                values[key] = (min(lo, v), max(hi, v))
        out = []
        for key, (vmin, vmax) in values.items():
            lo, hi, what, why = PLAUSIBILITY[key]
            if vmin < lo or vmax > hi:
                v = vmin if vmin < lo else vmax
                out.append(f"{what} = {v:.4g} outside [{lo:g}, {hi:g}] ({why})")
        return out

    def _validate_tables(self) -> None:
        src = self.source
        missing = [t for t in TABLE_NAMES if t not in self.tables]
        if missing:
            raise _fail(src, f"tables: missing {', '.join(missing)} (needed: {TABLE_NAMES})")
        e = self.hinge_offset
        for name in TABLE_NAMES:
            tab = self.tables[name]
            r, v = tab.stations, tab.values
            if r.ndim != 1 or r.size < 2 or v.shape != r.shape:
                raise _fail(src, f"tables.{name}: needs at least two [r/R, value] rows")
            if not (np.all(np.isfinite(r)) and np.all(np.isfinite(v))):
                raise _fail(src, f"tables.{name}: contains NaN or infinite values")
            if np.any(np.diff(r) <= 0):
                i = int(np.argmax(np.diff(r) <= 0))
                raise _fail(
                    src,
                    f"tables.{name}: stations must be strictly increasing; r/R = {r[i + 1]} "
                    f"follows {r[i]}",
                )
            if abs(r[0] - e) > 1e-9 or abs(r[-1] - 1.0) > 1e-9:
                raise _fail(
                    src,
                    f"tables.{name}: stations must run from the hinge r/R = {e} to the tip "
                    f"r/R = 1 (inside [e, 1]); got {r[0]} to {r[-1]}",
                )
            if name in _POSITIVE_TABLES and np.any(v <= 0):
                i = int(np.argmax(v <= 0))
                raise _fail(
                    src,
                    f"tables.{name}: value {v[i]} at r/R = {r[i]} must be positive",
                )

    def _validate_flaps(self) -> None:
        src = self.source
        flaps = sorted(self.servoflaps, key=lambda f: f.inner)
        for f in flaps:
            if f.inner < self.root_cutout - 1e-12 or f.outer > 1.0 + 1e-12:
                raise _fail(
                    src,
                    f"servoflap span {f.inner}-{f.outer} lies outside the aerodynamic span "
                    f"r/R = {self.root_cutout}-1.0; move it inside",
                )
        B = self.tip_loss
        for f in flaps:
            inside = min(f.outer, B) - f.inner
            if inside <= 0.0:
                raise _fail(
                    src,
                    f"servoflap span {f.inner}-{f.outer} lies outboard of the tip-loss station "
                    f"B = {B:g}, where the model drops all loading: the flap would have no "
                    "authority; move it inboard of B",
                )
            if inside < 0.5 * (f.outer - f.inner) and not self.allow_implausible:
                raise _fail(
                    src,
                    f"servoflap span {f.inner}-{f.outer}: only {inside / (f.outer - f.inner):.0%} "
                    f"of it lies inboard of the tip-loss station B = {B:g} (the model drops the "
                    "loading outboard of B); move it inboard, or set allow_implausible = true",
                )
            if f.lift == 0.0:
                raise _fail(
                    src,
                    f"servoflap {f.inner}-{f.outer}: lift = 0 gives the flap no authority; "
                    "give n-bar = c_l_eta / a > 0",
                )
        for a, b in zip(flaps, flaps[1:], strict=False):
            if b.inner < a.outer - 1e-12:
                raise _fail(
                    src,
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
        return dataclasses.replace(self, servoflaps=flaps)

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
    stations: np.ndarray = field(repr=False, default=None)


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
    )


# -- TOML reading ----------------------------------------------------------------------------
def _table(source: str, name: str, rows) -> SpanTable:
    if not (isinstance(rows, list) and all(isinstance(r, list) and len(r) == 2 for r in rows)):
        raise _fail(source, f"tables.{name}: rows must be [r/R, value] pairs; got {_short(rows)}")
    if not all(is_number(x) for row in rows for x in row):
        raise _fail(
            source,
            f"tables.{name}: rows must be [r/R, value] number pairs (true, false and strings are "
            f"not numbers); got {_short(rows)}",
        )
    try:
        arr = np.asarray(rows, dtype=float).reshape(-1, 2)
    except OverflowError as exc:
        raise _fail(source, f"tables.{name}: a value is too large for a float") from exc
    return SpanTable(name, arr[:, 0].copy(), arr[:, 1].copy())


def rotor_from_dict(data: dict, source: str = "") -> RotorProperties:
    """Build and validate a :class:`RotorProperties` from parsed TOML data.

    Parameters
    ----------
    data : dict
        The parsed rotor file: ``units``, ``rotor``, ``tables`` and optionally ``servoflap``
        (a list of tables) and ``description`` (the format of the module docstring).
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
    if not isinstance(data, dict):
        raise _fail(source, f"a rotor file is a table of sections; got {_short(data)}")
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise _fail(source, f"unknown key(s) {sorted(unknown)}; allowed: {sorted(_TOP_KEYS)}")
    for section in ("units", "rotor", "tables"):
        if section not in data:
            raise _fail(source, f"missing section or key '{section}'")
    for key, kind, what in (
        ("units", str, f"a string, one of {sorted(UNIT_SYSTEMS)}"),
        ("rotor", dict, "a table [rotor] of the rotor's scalars"),
        ("tables", dict, "a table [tables] of spanwise [[r/R, value], ...] lists"),
        ("servoflap", list, "an array of tables [[servoflap]]"),
        ("description", str, "a string"),
    ):
        if key in data and not isinstance(data[key], kind):
            raise _fail(source, f"{key} = {_short(data[key])} must be {what}")
    rotor = data["rotor"]
    unknown = set(rotor) - _ROTOR_KEYS
    if unknown:
        raise _fail(
            source, f"[rotor]: unknown key(s) {sorted(unknown)}; allowed: {sorted(_ROTOR_KEYS)}"
        )
    required = _ROTOR_KEYS - {"name", "pitch_link_stiffness", "delta3_deg", "allow_implausible"}
    missing = sorted(required - set(rotor))
    if missing:
        raise _fail(source, f"[rotor]: missing key(s) {missing}")
    if "name" in rotor and not isinstance(rotor["name"], str):
        raise _fail(source, f"rotor.name = {_short(rotor['name'])} must be a string")
    tables = data["tables"]
    unknown = set(tables) - set(TABLE_NAMES)
    if unknown:
        raise _fail(source, f"[tables]: unknown table(s) {sorted(unknown)}; allowed: {TABLE_NAMES}")
    flaps = []
    for i, f in enumerate(data.get("servoflap", [])):
        if not isinstance(f, dict):
            raise _fail(source, f"[[servoflap]] #{i + 1} must be a table; got {_short(f)}")
        unknown = set(f) - _FLAP_KEYS
        if unknown:
            raise _fail(source, f"[[servoflap]] #{i + 1}: unknown key(s) {sorted(unknown)}")
        need = sorted({"inner", "outer", "lift", "moment"} - set(f))
        if need:
            raise _fail(
                source,
                f"[[servoflap]] #{i + 1}: missing key(s) {need} (edges r/R, n-bar, p-bar)",
            )
        try:
            flaps.append(Servoflap(**f))
        except RotorInputError as exc:
            raise _fail(source, str(exc)) from exc
    return RotorProperties(
        name=str(rotor.get("name", Path(source).stem if source else "rotor")),
        units=data["units"],
        blades=rotor["blades"],
        radius=rotor["radius"],
        rotor_speed_rpm=rotor["rotor_speed_rpm"],
        air_density=rotor["air_density"],
        chord=rotor["chord"],
        hinge_offset=rotor["hinge_offset"],
        root_cutout=rotor["root_cutout"],
        tip_loss=rotor["tip_loss"],
        lift_slope=rotor["lift_slope"],
        ct_sigma=rotor["ct_sigma"],
        pitch_link_stiffness=rotor.get("pitch_link_stiffness", "rigid"),
        delta3_deg=rotor.get("delta3_deg", 0.0),
        tables={name: _table(source, name, rows) for name, rows in tables.items()},
        servoflaps=tuple(flaps),
        source=source,
        description=data.get("description", ""),
        allow_implausible=rotor.get("allow_implausible", False),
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
            raise RotorInputError(
                f"unknown rotor {key!r}: not a built-in ({', '.join(BUILTIN_ROTORS)}) "
                "and no such file"
            )
        source = str(path)
        data = read_toml(path, "rotor file", error=RotorInputError)
    return rotor_from_dict(data, source)

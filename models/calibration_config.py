"""Calibration configs: the TOML file format of :mod:`hhc.models.calibrate`, declared and
validated with :mod:`hhc.options`.

A config has a ``[calibration]`` table (:data:`CALIBRATION_OPTIONS`: the start blade, by name or
file, or an inline ``[start]`` rotor table; the fit's budget and mesh), ``[[parameter]]``
tables (the fitted blade properties, :data:`PARAMETER_KINDS`), an optional ``[hold]``
(:data:`HOLD_OPTIONS`), ``[[target]]`` tables (:data:`TARGET_KINDS`) and ``[[prediction]]``
tables (:data:`PREDICTION_OPTIONS`).  The declarations generate the format reference
``docs/calibration-format.md`` (:func:`calibration_format_markdown`, ``make schema-doc``).

Every problem raises :class:`RotorInputError` naming the file, the section (``[[parameter]] #2
('rg')``), the key and the allowed values or range.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import cast

import numpy as np

from hhc._files import parse_toml, read_text
from hhc.errors import MissingRotorFileError, RotorInputError
from hhc.options import (
    REQUIRED,
    TOP,
    Option,
    Table,
    document_options,
    file_error,
    reference_markdown,
)

from .inflow import FlightCondition
from .properties import BUILTIN_ROTORS, TABLE_NAMES, RotorProperties, load_rotor, rotor_from_dict
from .statespace import OUTPUTS

__all__ = [
    "CALIBRATION_OPTIONS",
    "HOLD_OPTIONS",
    "PARAMETER_KINDS",
    "PARAMETER_OPTIONS",
    "PREDICTION_OPTIONS",
    "TARGET_KINDS",
    "TARGET_OPTIONS",
    "CalibrationConfig",
    "Hold",
    "Parameter",
    "Prediction",
    "Target",
    "calibration_format_markdown",
    "calibration_from_dict",
    "load_calibration",
]

_ANGLE_INPUTS = ("theta_0", "theta_c", "theta_s", "eta_0", "eta_c", "eta_s")


def _name(v, fail):
    if not v:
        raise fail("name = '' must be a non-empty string")
    return v


def _mode_label(v, fail) -> str:
    words = v.split()
    if not (
        v == "rigid flap"
        or (
            len(words) == 2
            and words[0] in ("flap", "torsion")
            and words[1].isdigit()
            and int(words[1]) >= 1
        )
    ):
        raise fail(
            f"mode = {v!r}: give a mode label 'rigid flap', 'flap K' or 'torsion K' (K >= 1, "
            "the ordinal among modes of that kind, as `hhc modes` prints)"
        )
    return v


def _bounds(v, fail) -> tuple[float, float]:
    if not v[0] < v[1]:
        raise fail(f"bounds = {list(v)}: lower must be below upper")
    return v


_MODE = Option(
    "mode", "str", REQUIRED, "mode label: 'rigid flap', 'flap K' or 'torsion K' (K >= 1, the "
    "ordinal among modes of that kind, as `hhc modes` prints)", check=_mode_label,
)  # fmt: skip

#: ``[calibration]``: the start blade and the fit's options
CALIBRATION_OPTIONS = (
    Option(
        "start", "str", None,
        "the start blade: a built-in rotor (ch47-model, ch47-model-complete, h34) or a rotor "
        "file, relative to the config file; or give an inline [start] table with the rotor-file "
        "sections (units, [start.rotor], [start.tables], [[start.servoflap]])",
        default_doc="the inline [start] table (one of the two is required)",
    ),
    Option("name", "str", None, "name of the calibrated rotor", default_doc="the start's name"),
    Option("notes", "str", "", "notes copied into the written rotor file's header"),
    Option("starts", "int", 3, "number of local fits", lo=1, hi=50),
    Option(
        "screen", "int", 16, "quasi-random screening points that choose the extra starts",
        lo=0, hi=4096,
    ),
    Option("seed", "int", 0, "seed of the quasi-random points", lo=0),
    Option(
        "prior", "float", 0.1,
        "weight of the regularization toward the start, per box width of a parameter (at "
        "most 1e3: a weight of 1e3 already holds every parameter within about 1e-3 box "
        "widths of the start, beyond it the residuals overflow the least-squares solver)",
        lo=0.0, hi=1e3,
    ),
    Option(
        "max_evaluations", "int", 500,
        "model-evaluation budget of one calibration; at least what one fit of the declared "
        "parameters needs (the start, the screening, a fit of n + 2 and the report's n + 1 "
        "evaluations for n parameters: the message of a smaller value names that minimum)",
        lo=10,
    ),
    Option(
        "member_evaluations", "int", 150, "model-evaluation budget of one ensemble member", lo=10
    ),
    Option("n_modes", "int", 9, "number of blade modes solved", lo=2, hi=60),
    Option(
        "n_elements", "int", 40,
        "minimum number of finite elements of the blade (hhc.models.fem.make_mesh)", lo=4, hi=400,
    ),
)  # fmt: skip
_DEFAULTS = {o.key: o.default for o in CALIBRATION_OPTIONS}

_TABLE = Option("table", "str", REQUIRED, "the property table", choices=TABLE_NAMES)
_SPAN = Option(
    "span", "floats", REQUIRED, "[a, b] with hinge <= a < b <= 1: the stations changed",
    unit="r/R", length=2,
)  # fmt: skip
_STATION = Option("station", "float", None, "one station, hinge to tip", unit="r/R")

#: Parameter kinds: options beyond :data:`PARAMETER_OPTIONS`, doc, units of start and bounds
#: (``units``, ``short``), fitted in log space (``log``; ``None``: for the positive tables).
#: Values at table stations with a <= r/R <= b change; a and b are inserted into the table,
#: which stays linear between stations.
PARAMETER_KINDS: dict[str, dict] = {
    "scale": {
        "options": (_TABLE, dataclasses.replace(_SPAN, default=None), _STATION),
        "doc": "factor on table `table` over `span`, or at one `station` (give one of them)",
        "units": "factor on the start blade's values",
        "short": "x start",
        "log": True,
    },
    "knot": {
        "options": (_TABLE, dataclasses.replace(_STATION, default=REQUIRED)),
        "doc": "the value of table `table` at `station`, in file units",
        "units": "table value in the rotor file's units",
        "short": "file units",
        "log": None,
    },
    "radius_of_gyration": {
        "options": (dataclasses.replace(_SPAN, default=None, default_doc="the whole blade"),),
        "doc": "k / c over `span`: sets the torsional inertia (about the cg) to m (k c)^2",
        "units": "k / chord (torsional inertia about the cg = m (k c)^2)",
        "short": "k/c",
        "log": True,
    },
    "cg_offset": {
        "options": (_SPAN,),
        "doc": "x_cg / c over `span`, positive aft of the pitch axis",
        "units": "x_cg / chord, positive aft of the pitch axis",
        "short": "x_cg/c, +aft",
        "log": False,
    },
    "tip_loss": {
        "options": (),
        "doc": "B (r/R), the only aerodynamic parameter (the blade modes are reused when only "
        "B changes)",
        "units": "B, r/R",
        "short": "r/R",
        "log": False,
    },
    "pitch_link_stiffness": {
        "options": (),
        "doc": "torque per radian in the file's units",
        "units": "torque per radian in the rotor file's units",
        "short": "torque/rad",
        "log": True,
    },
}
#: keys of every ``[[parameter]]``
PARAMETER_OPTIONS = (
    Option("name", "str", REQUIRED, "label, unique in the config", check=_name),
    Option("kind", "str", REQUIRED, "what is fitted", choices=tuple(sorted(PARAMETER_KINDS))),
    Option(
        "bounds", "floats", REQUIRED, "[lower, upper]: the plausible range, in the kind's units",
        length=2, check=_bounds,
    ),
    Option(
        "start", "float", None, "start value, inside the bounds",
        default_doc="the start blade's value",
    ),
)  # fmt: skip

#: keys of a response (a ``response`` target or a ``[[prediction]]``)
RESPONSE_OPTIONS = (
    Option("input", "str", REQUIRED, "the input (an angle)", choices=_ANGLE_INPUTS),
    Option("output", "str", "CT_sigma", "the output", choices=tuple(OUTPUTS)),
    Option("frequency", "float", REQUIRED, "frequency", unit="per rev", lo=0.0),
    Option("mu", "float", 0.0, "advance ratio", lo=0.0, hi=1.0),
    Option(
        "alpha_d_deg", "float", None, "disk angle", unit="deg", lo=-20.0, hi=90.0,
        default_doc="axial flight in hover, edgewise in forward flight",
    ),
    Option(
        "flap_span", "floats", None, "[r1, r2] of the servoflap an eta_* input drives",
        unit="r/R", length=2, default_doc="the rotor's first flap",
    ),
)  # fmt: skip
_TOLERANCE = Option("tolerance", "float", REQUIRED, "relative tolerance", lo=0.0, lo_open=True)
#: Target kinds: options beyond :data:`TARGET_OPTIONS` and doc
TARGET_KINDS: dict[str, dict] = {
    "frequency": {
        "options": (
            _MODE,
            Option(
                "value", "float", REQUIRED, "mode frequency", unit="per rev", lo=0.0, lo_open=True
            ),
            dataclasses.replace(_TOLERANCE, doc="relative tolerance (met within 1 + tolerance)"),
        ),
        "doc": "a mode's frequency",
    },
    "node": {
        "options": (
            _MODE,
            Option("node", "int", 1, "which node of the mode, from the root", lo=1),
            Option("value", "float", REQUIRED, "node position", unit="r/R", lo=0.0, hi=1.0),
            dataclasses.replace(_TOLERANCE, doc="absolute tolerance", unit="r/R"),
        ),
        "doc": "the position of a mode's node",
    },
    "lock_number": {
        "options": (
            Option("value", "float", REQUIRED, "Lock number", lo=0.0, lo_open=True),
            dataclasses.replace(_TOLERANCE, doc="relative tolerance"),
        ),
        "doc": "the Lock number gamma = rho a c R^4 / I_b",
    },
    "response": {
        "options": (
            *RESPONSE_OPTIONS,
            Option(
                "magnitude", "float", None, "response magnitude", unit="per deg", lo=0.0,
                lo_open=True, default_doc="not fitted",
            ),
            dataclasses.replace(
                _TOLERANCE, default=None, doc="relative tolerance of the magnitude (given with "
                "it)", default_doc="none",
            ),
            Option(
                "phase_deg", "float", None, "response phase", unit="deg", lo=-360.0, hi=360.0,
                default_doc="not fitted",
            ),
            Option(
                "phase_tolerance_deg", "float", None, "absolute phase tolerance (given with "
                "phase_deg)", unit="deg", lo=0.0, hi=180.0, lo_open=True, default_doc="none",
            ),
        ),
        "doc": "a hub-load response (magnitude and/or phase)",
    },
}  # fmt: skip
#: keys of every ``[[target]]``
TARGET_OPTIONS = (
    Option("name", "str", None, "label, unique among the targets", check=_name,
           default_doc="built from the target"),
    Option("kind", "str", REQUIRED, "what is matched", choices=tuple(sorted(TARGET_KINDS))),
    Option("weight", "float", 1.0, "factor on the target's residuals", lo=0.0, lo_open=True),
)  # fmt: skip
#: keys of a ``[[prediction]]``: a response reported for the fit and the ensemble, never fitted
PREDICTION_OPTIONS = (
    Option("name", "str", None, "label", check=_name, default_doc="built from the response"),
    *RESPONSE_OPTIONS,
)
#: keys of ``[hold]``: after the parameters are applied, the whole table is rescaled (secant
#: iteration on the eigenvalue) so that the mode stays at the frequency
HOLD_OPTIONS = (
    Option("table", "str", REQUIRED, "the table rescaled as a whole", choices=("EI", "GJ")),
    dataclasses.replace(_MODE, doc="the held mode (" + _MODE.doc + ")"),
    Option(
        "frequency", "float", REQUIRED, "the held frequency", unit="per rev", lo=0.0, lo_open=True
    ),
)


# -- config objects ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Parameter:
    """One fitted blade property.

    Parameters
    ----------
    name : str
        Label, unique in the config.
    kind : str
        One of :data:`PARAMETER_KINDS`.
    start, lower, upper : float
        Start value and plausible bounds, in the kind's units (see :data:`PARAMETER_KINDS`).
    table : str or None
        Property table (``scale``, ``knot``).
    span : (float, float) or None
        r/R range (``scale``, ``radius_of_gyration``, ``cg_offset``).
    station : float or None
        r/R station (``knot``).
    log : bool
        Fitted in log space (positive quantities).
    """

    name: str
    kind: str
    start: float
    lower: float
    upper: float
    table: str | None = None
    span: tuple[float, float] | None = None
    station: float | None = None
    log: bool = False

    @property
    def region(self) -> tuple[str, float, float] | None:
        """``(table, a, b)``: the property table the parameter writes and the r/R range of the
        stations it changes (a = b at one station); ``None`` for a scalar (``tip_loss``,
        ``pitch_link_stiffness``)."""
        table = {"radius_of_gyration": "torsional_inertia", "cg_offset": "cg_offset"}.get(
            self.kind, self.table
        )
        if table is None:
            return None
        a, b = cast(tuple[float, float], self.span or (self.station, self.station))
        return table, a, b

    @property
    def structural(self) -> bool:
        """True when the parameter changes the blade modes (all but ``tip_loss``)."""
        return self.kind != "tip_loss"

    @property
    def units(self) -> str:
        return PARAMETER_KINDS[self.kind]["units"]

    def to_box(self, value: float) -> float:
        """Box coordinate z in [0, 1] of a physical value.

        Parameters
        ----------
        value : float
            Physical value in the kind's units; ``lower`` maps to 0 and ``upper`` to 1
            (linearly in log space when ``log``).

        Returns
        -------
        float
            The box coordinate z (not clipped: values outside the bounds give z outside
            [0, 1]).
        """
        t = np.log if self.log else (lambda v: v)
        return float((t(value) - t(self.lower)) / (t(self.upper) - t(self.lower)))

    def from_box(self, z: float) -> float:
        """Physical value of a box coordinate.

        Parameters
        ----------
        z : float
            Box coordinate, 0 at ``lower`` and 1 at ``upper`` (linear in log space when
            ``log``); the inverse of :meth:`to_box`.

        Returns
        -------
        float
            The physical value in the kind's units.
        """
        if self.log:
            lo, hi = math.log(self.lower), math.log(self.upper)
            return float(math.exp(lo + z * (hi - lo)))
        return float(self.lower + z * (self.upper - self.lower))

    def describe(self) -> str:
        where = ""
        if self.table:
            where += f" {self.table}"
        if self.span:
            where += f" r/R {self.span[0]:g}-{self.span[1]:g}"
        if self.station is not None:
            where += f" at r/R {self.station:g}"
        return f"{self.kind}{where}"


@document_options(
    TARGET_OPTIONS[1],
    TARGET_OPTIONS[2],
    *TARGET_KINDS["node"]["options"][:2],
    *(o for o in TARGET_KINDS["response"]["options"] if o.key not in ("magnitude", "tolerance")),
)
@dataclass(frozen=True)
class Target:
    """One calibration target (the kinds: :data:`TARGET_KINDS`).

    ``value`` is the frequency [per rev], node r/R, Lock number or response magnitude [per
    deg]; ``tolerance`` is relative (ratio within 1 + tolerance) except for nodes (absolute,
    r/R); ``phase_deg``/``phase_tolerance_deg`` [deg] are optional for responses.

    Parameters
    ----------
    name : str
        Label, unique among the targets; the config's ``name`` or a default built from the
        target (e.g. ``"flap 1 frequency"``, ``"flap 1 node 1"``, ``"Lock number"``, or the
        output, input, frequency, mu and flap span of a response).
    value : float or None
        Target value: mode frequency [per rev], node position [r/R] (in [0, 1]), Lock number,
        or response ``magnitude`` [per deg]; ``None`` for a response given by its phase only.
    tolerance : float or None
        Relative tolerance (met within a factor 1 + tolerance), absolute [r/R] for a node;
        ``None`` for a response without a magnitude.
    {options}
    """

    name: str
    kind: str
    value: float | None
    tolerance: float | None
    weight: float = 1.0
    mode: str | None = None
    node: int = 1
    input: str | None = None
    output: str = "CT_sigma"
    frequency: float | None = None
    mu: float = 0.0
    alpha_d_deg: float | None = None
    flap_span: tuple[float, float] | None = None
    phase_deg: float | None = None
    phase_tolerance_deg: float | None = None

    @property
    def n_residuals(self) -> int:
        if self.kind == "response":
            return int(self.value is not None) + int(self.phase_deg is not None)
        return 1


@document_options(*PREDICTION_OPTIONS)
@dataclass(frozen=True)
class Prediction:
    """A response reported for the fit and the ensemble, never fitted (keys as a response
    target without values).

    Parameters
    ----------
    {options}
    """

    name: str
    input: str
    output: str = "CT_sigma"
    frequency: float = 0.0
    mu: float = 0.0
    alpha_d_deg: float | None = None
    flap_span: tuple[float, float] | None = None


@document_options(*HOLD_OPTIONS)
@dataclass(frozen=True)
class Hold:
    """Rescale ``table`` (GJ or EI) so that ``mode`` stays at ``frequency`` [per rev].

    Parameters
    ----------
    {options}
    """

    table: str
    mode: str
    frequency: float


@document_options(*CALIBRATION_OPTIONS[2:])
@dataclass(frozen=True)
class CalibrationConfig:
    """A validated calibration: start blade, parameters, hold, targets, predictions, options.

    Build it with :func:`load_calibration` or :func:`calibration_from_dict`.

    Parameters
    ----------
    source : str
        Name of the config file, used in error messages (empty when built from a dict
        without one).
    start : RotorProperties
        The start blade (``[calibration] start`` or the inline ``[start]`` table).
    name : str
        Name of the calibrated rotor; default the start blade's name.
    parameters : tuple of Parameter
        The fitted properties (``[[parameter]]``), at least one.
    targets : tuple of Target
        The targets (``[[target]]``), at least one, with unique names.
    predictions : tuple of Prediction
        The reported, never fitted, responses (``[[prediction]]``); default none.
    hold : Hold or None
        The ``[hold]`` section; ``None`` (default) for no hold.
    {options}
    text : str
        The config file's text (set by :func:`load_calibration`; empty when built from a
        dict), hashed by :attr:`sha256`.
    """

    source: str
    start: RotorProperties
    name: str
    parameters: tuple[Parameter, ...]
    targets: tuple[Target, ...]
    predictions: tuple[Prediction, ...] = ()
    hold: Hold | None = None
    notes: str = ""
    starts: int = _DEFAULTS["starts"]
    screen: int = _DEFAULTS["screen"]
    seed: int = _DEFAULTS["seed"]
    prior: float = _DEFAULTS["prior"]
    max_evaluations: int = _DEFAULTS["max_evaluations"]
    member_evaluations: int = _DEFAULTS["member_evaluations"]
    n_modes: int = _DEFAULTS["n_modes"]
    n_elements: int = _DEFAULTS["n_elements"]
    text: str = ""

    @property
    def sha256(self) -> str:
        """SHA-256 of the config file's text (empty string when built from a dict)."""
        return hashlib.sha256(self.text.encode()).hexdigest() if self.text else ""

    @property
    def file_name(self) -> str:
        return Path(self.source).name if self.source else "<dict>"


# -- config parsing ---------------------------------------------------------------------------
def _start_rotor(top: Table, ref: str | None, base: Path) -> RotorProperties:
    source = top.source
    inline = top.data.get("start")
    top.has("start")
    if (inline is None) == (ref is None):
        raise file_error(
            RotorInputError,
            source,
            "[calibration]",
            "give the start blade either as start = 'rotor name or file' or as an inline "
            "[start] table (units, [start.rotor], [start.tables], [[start.servoflap]]), "
            "not both or neither",
        )
    if inline is not None:
        return rotor_from_dict(inline, f"{source} [start]")
    assert ref is not None
    if ref in BUILTIN_ROTORS:
        return load_rotor(ref)
    path = Path(ref)
    if not path.is_absolute():
        path = base / path
    if not path.is_file():
        raise file_error(
            RotorInputError,
            source,
            "[calibration]",
            f"start = {ref!r}: not a built-in rotor ({', '.join(BUILTIN_ROTORS)}) and no "
            "such file (paths are relative to the config file)",
        )
    return load_rotor(path)


def _parse_parameter(t: Table, start: RotorProperties) -> Parameter:
    kw = t.read_all(PARAMETER_OPTIONS)
    kind = kw["kind"]
    spec = PARAMETER_KINDS[kind]
    kw.update(t.read_all(spec["options"]))
    t.finish()
    lower, upper = kw.pop("bounds")
    e = start.hinge_offset
    if kind == "scale" and (kw["span"] is None) == (kw["station"] is None):
        raise t.fail("a scale needs either span = [a, b] or station = r/R")
    if kw.get("station") is not None and not e <= kw["station"] <= 1.0:
        raise t.error("station", f"station = {kw['station']} must lie in [{e} (hinge), 1 (tip)]")
    if kind == "radius_of_gyration" and kw["span"] is None:
        kw["span"] = (e, 1.0)
    if kw.get("span") is not None:
        a, b = kw["span"]
        if not (e - 1e-12 <= a < b <= 1.0 + 1e-12):
            raise t.error("span", f"span = {[a, b]} must satisfy {e} (hinge) <= a < b <= 1 (tip)")
    log = spec["log"]
    kw["log"] = kw.get("table") != "cg_offset" if log is None else log
    if kw["log"] and lower <= 0:
        raise t.error(
            "bounds", f"bounds = {[lower, upper]}: a {kind} ({spec['units']}) must be positive"
        )
    if kind == "tip_loss" and not (start.root_cutout < lower and upper <= 1.0):
        raise t.error(
            "bounds",
            f"bounds = {[lower, upper]}: B must lie in (root cutout {start.root_cutout}, 1]",
        )
    p = Parameter(lower=lower, upper=upper, **{**kw, "start": math.nan})
    value = kw["start"] if kw["start"] is not None else _default_start(t, p, start)
    if not lower <= value <= upper:
        raise t.error(
            "start",
            f"start = {value:g} lies outside bounds [{lower:g}, {upper:g}]; widen the bounds or "
            "give a start inside them",
        )
    return dataclasses.replace(p, start=value)


def _default_start(t: Table, p: Parameter, start: RotorProperties) -> float:
    c = start.chord * start.radius
    if p.kind == "scale":
        return 1.0
    if p.kind == "knot":
        assert p.table is not None and p.station is not None  # a knot has both
        return float(start.tables[p.table](np.asarray(p.station)))
    if p.kind == "tip_loss":
        return float(start.tip_loss)
    if p.kind == "pitch_link_stiffness":
        k = start.pitch_link_stiffness
        if k == "rigid":
            raise t.fail("the start blade has a rigid pitch link; give start = a finite stiffness")
        return float(k)
    assert p.span is not None
    a, b = p.span
    table = "torsional_inertia" if p.kind == "radius_of_gyration" else "cg_offset"
    r = np.unique(np.concatenate([start.tables[table].stations, [a, b]]))
    r = r[(r >= a - 1e-12) & (r <= b + 1e-12)]
    if p.kind == "radius_of_gyration":
        vals = np.sqrt(start.tables["torsional_inertia"](r) / start.tables["mass"](r)) / c
    else:
        vals = start.tables["cg_offset"](r) / c
    if np.ptp(vals) > 1e-3 * max(1.0, float(np.max(np.abs(vals)))):
        raise t.fail(
            f"the start blade's {p.kind} varies over r/R {a:g}-{b:g} "
            f"({np.min(vals):.4g} to {np.max(vals):.4g}); give start explicitly"
        )
    return float(np.mean(vals))


def _response(t: Table, kw: dict) -> str:
    """Check a response's keys together; its default name."""
    try:
        FlightCondition(mu=kw["mu"], alpha_d_deg=kw["alpha_d_deg"])
    except RotorInputError as exc:
        raise t.fail(str(exc)) from exc
    span = kw["flap_span"]
    if span is not None and kw["input"].startswith("theta"):
        raise t.error("flap_span", "flap_span applies to servoflap inputs (eta_*) only")
    where = f", flap {span[0]:g}-{span[1]:g}" if span else ""
    return f"{kw['output']}/{kw['input']} at {kw['frequency']:g}/rev, mu {kw['mu']:g}{where}"


def _parse_target(t: Table) -> Target:
    kw = t.read_all(TARGET_OPTIONS)
    kind = kw["kind"]
    kw.update(t.read_all(TARGET_KINDS[kind]["options"]))
    t.finish()
    name = kw.pop("name")
    if kind == "response":
        default = _response(t, kw)
        kw["value"] = kw.pop("magnitude")
        if kw["value"] is None and kw["phase_deg"] is None:
            raise t.fail("a response target needs magnitude and/or phase_deg")
        if (kw["value"] is None) != (kw["tolerance"] is None):
            raise t.error(
                "tolerance",
                "magnitude needs a relative tolerance (e.g. 0.10)"
                if kw["value"] is not None
                else "tolerance applies to magnitude; use phase_tolerance_deg",
            )
        if (kw["phase_deg"] is None) != (kw["phase_tolerance_deg"] is None):
            raise t.error(
                "phase_tolerance_deg",
                "phase_deg needs phase_tolerance_deg"
                if kw["phase_deg"] is not None
                else "phase_tolerance_deg needs phase_deg",
            )
    elif kind == "frequency":
        default = f"{kw['mode']} frequency"
    elif kind == "node":
        default = f"{kw['mode']} node {kw['node']}"
    else:
        default = "Lock number"
    return Target(name=name or default, **kw)


def _parse_prediction(t: Table) -> Prediction:
    kw = t.read_all(PREDICTION_OPTIONS)
    t.finish()
    default = _response(t, kw)
    return Prediction(**{**kw, "name": kw["name"] or default})


def _parse_hold(t: Table, params: list[Parameter], start: RotorProperties) -> Hold:
    hold = Hold(**t.read_all(HOLD_OPTIONS))
    t.finish()
    e = start.hinge_offset
    clash = [
        p.name
        for p in params
        if p.table == hold.table
        and (
            p.kind == "knot"
            or (p.span is not None and p.span[0] <= e + 1e-9 and p.span[1] >= 1 - 1e-9)
        )
    ]
    if clash:
        raise t.fail(
            f"table {hold.table} is rescaled as a whole to hold {hold.mode}; parameter(s) "
            f"{clash} set its level too (a knot, or a scale over the whole blade): drop them or "
            "the hold (scales over part of the span, which shape the table, are allowed)"
        )
    return hold


def calibration_from_dict(
    data: dict, source: str = "", base_dir: str | Path = "."
) -> CalibrationConfig:
    """Build and validate a :class:`CalibrationConfig` from parsed TOML data.

    Parameters
    ----------
    data : dict
        The parsed config (sections as in the module docstring).
    source : str
        Name used in error messages (the file name).
    base_dir : str or Path
        Directory that a relative ``[calibration] start`` path is taken from.

    Returns
    -------
    CalibrationConfig

    Raises
    ------
    RotorInputError
        Naming the section, key and allowed values of any problem.
    """
    top = Table(data, TOP, source, RotorInputError)
    cal = top.table("calibration", required=True)
    assert cal is not None
    opts = cal.read_all(CALIBRATION_OPTIONS)
    cal.finish()
    start = _start_rotor(top, opts.pop("start"), Path(base_dir))
    params = [_parse_parameter(t, start) for t in top.tables("parameter", "name")]
    if not params:
        raise file_error(RotorInputError, source, "[[parameter]]", "declare at least one parameter")
    _check_parameter_set(source, params)
    least = minimum_evaluations(len(params), opts["starts"], opts["screen"])
    if opts["max_evaluations"] < least:
        raise file_error(
            RotorInputError,
            source,
            "[calibration] max_evaluations",
            f"{opts['max_evaluations']} is less than one fit of the {len(params)} declared "
            f"parameters needs (the start, the screening, a fit of n + 2 = {len(params) + 2} "
            f"and the report's n + 1 = {len(params) + 1} evaluations); give >= {least}",
        )
    targets = [_parse_target(t) for t in top.tables("target", "name")]
    if not targets:
        raise file_error(RotorInputError, source, "[[target]]", "declare at least one target")
    names = [t.name for t in targets]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise file_error(
            RotorInputError,
            source,
            "[[target]]",
            f"duplicate target name(s) {dup}; give each a name",
        )
    predictions = [_parse_prediction(t) for t in top.tables("prediction", "name")]
    hold_table = top.table("hold")
    hold = None if hold_table is None else _parse_hold(hold_table, params, start)
    top.finish()
    return CalibrationConfig(
        source=source,
        start=start,
        **{**opts, "name": opts["name"] or start.name},
        parameters=tuple(params),
        targets=tuple(targets),
        predictions=tuple(predictions),
        hold=hold,
    )


def minimum_evaluations(n: int, starts: int, screen: int) -> int:
    """The smallest ``max_evaluations`` that leaves :func:`hhc.models.calibrate.calibrate` a
    first local fit of ``n`` parameters.

    The calibration spends one evaluation on the start, ``min(screen, M // 4)`` on the
    screening and keeps ``n + 1`` for the report's Jacobian; the rest is shared by the (at most
    ``min(starts, 1 + screened)``) local fits, the first of which needs ``n + 2``.

    Parameters
    ----------
    n : int
        Declared parameters.
    starts, screen : int
        ``[calibration] starts`` and ``screen``.

    Returns
    -------
    int
    """
    M = 10
    while True:
        S = min(screen, M // 4)
        if (M - 1 - S - (n + 1)) // min(starts, 1 + S) >= n + 2:
            return M
        M += 1


def _check_parameter_set(source: str, params: list[Parameter]) -> None:
    names = [p.name for p in params]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise file_error(
            RotorInputError, source, "[[parameter]]", f"duplicate parameter name(s) {dup}"
        )
    for kind in ("tip_loss", "pitch_link_stiffness"):
        if sum(p.kind == kind for p in params) > 1:
            raise file_error(
                RotorInputError, source, "[[parameter]]", f"{kind} may be declared once"
            )
    # regions of each table that the parameters write: they must not overlap
    regions: dict[str, list[tuple[float, float, str]]] = {}
    for p in params:
        if p.region is None:
            continue
        table, a, b = p.region
        for a2, b2, other in regions.get(table, []):
            if a <= b2 + 1e-12 and a2 <= b + 1e-12:
                raise file_error(
                    RotorInputError,
                    source,
                    f"[[parameter]] '{p.name}'",
                    f"changes table {table} at r/R {max(a, a2):g}-{min(b, b2):g}, as "
                    f"'{other}' does; give disjoint spans (a table stays linear between them)",
                )
        regions.setdefault(table, []).append((a, b, p.name))


def load_calibration(path: str | Path) -> CalibrationConfig:
    """Read and validate a calibration config file (TOML; format in the module docstring).

    Parameters
    ----------
    path : str or Path
        The config file; a relative ``start`` rotor path is taken from its directory.

    Returns
    -------
    CalibrationConfig

    Raises
    ------
    RotorInputError
        Missing file, invalid TOML, or any invalid entry (named with its section and key).
    """
    path = Path(path)
    if not path.exists():
        raise MissingRotorFileError(f"calibration config {str(path)!r}: no such file")
    text = read_text(path, "calibration config", error=RotorInputError)
    data = parse_toml(text, str(path), error=RotorInputError)
    cfg = calibration_from_dict(data, str(path), path.parent)
    return dataclasses.replace(cfg, text=text)


def calibration_format_markdown() -> str:
    """The calibration-config format reference (the content of ``docs/calibration-format.md``)."""
    logs = {True: "fitted in log space", False: "fitted linearly"}

    def kinds(table: dict, units: bool) -> list:
        out = []
        for kind, spec in table.items():
            text = spec["doc"][0].upper() + spec["doc"][1:] + "."
            if units:
                log = logs.get(spec["log"], "fitted in log space for the positive tables")
                text += f" Start and bounds: {spec['units']}; {log}."
            out.append((f"### kind = `{kind}`", text, spec["options"]))
        return out

    return reference_markdown(
        "Calibration config format",
        "models/calibration_config.py",
        "A calibration config is a TOML file that `hhc calibrate CONFIG -o ROTOR.toml` fits: "
        "blade properties the data do not give (`[[parameter]]`, each within plausible bounds) "
        "are adjusted until the model meets its targets (`[[target]]`: frequencies, nodes, the "
        "Lock number, responses); `[[prediction]]` responses are reported, never fitted. The "
        "written rotor file (see the rotor file format) records the fit in its header. "
        "`models/data/ch47-model.calibration.toml` is an example. Unknown keys and sections are "
        "rejected, and every error names the file, the section, the key and the allowed range.",
        [
            (
                "## [calibration] (required)",
                "The start blade and the fit's options.",
                CALIBRATION_OPTIONS,
            ),
            (
                "## [[parameter]] (at least one)",
                "A fitted blade property. Values at table stations with a <= r/R <= b change; "
                "the stations a and b are inserted into the table, which stays linear between "
                "stations. Parameters writing the same table need disjoint spans.",
                PARAMETER_OPTIONS,
            ),
            *kinds(PARAMETER_KINDS, units=True),
            (
                "## [hold] (optional)",
                "After the parameters are applied, the whole table is rescaled (secant "
                "iteration on the eigenvalue) so that the mode stays at the frequency; scale "
                "parameters over part of the span may shape that table (the hold sets its "
                "level).",
                HOLD_OPTIONS,
            ),
            (
                "## [[target]] (at least one)",
                "What the fit matches; names are unique.",
                TARGET_OPTIONS,
            ),
            *kinds(TARGET_KINDS, units=False),
            (
                "## [[prediction]]",
                "A response reported for the fit and across the ensemble, never fitted.",
                PREDICTION_OPTIONS,
            ),
        ],
    )

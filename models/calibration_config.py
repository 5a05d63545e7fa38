"""Calibration configs: the TOML file format of :mod:`hhc.models.calibrate`, its schema and its
validation.

Config file (TOML)
------------------
``[calibration]``
    ``start``: the start blade, a built-in rotor name or a rotor file path (relative to the
    config file); or give the start blade inline as a ``[start]`` table with the rotor-file
    sections (``units``, ``[start.rotor]``, ``[start.tables]``, ``[[start.servoflap]]``).
    Optional: ``name`` (of the calibrated rotor), ``notes`` (copied into the written rotor
    file's header), ``starts`` (local fits, default 3), ``screen`` (quasi-random screening
    points that choose the extra starts, default 16), ``seed`` (0), ``prior`` (weight of the
    regularization toward the start, per box width of a parameter, default 0.1),
    ``max_evaluations`` (budget of one calibration, default 500), ``member_evaluations``
    (budget of one ensemble member, default 150), ``n_modes`` (9), ``n_elements`` (40).
``[[parameter]]``
    ``name``, ``kind``, ``bounds = [lower, upper]`` and optionally ``start`` (default: the
    start blade's value).  Kinds (values at table stations with a <= r/R <= b change; the
    stations a and b are inserted into the table, which stays linear between stations):

    * ``scale``: factor on table ``table`` over ``span = [a, b]``, or at one ``station``
      (log-scaled);
    * ``knot``: the value of table ``table`` at ``station`` in file units (log-scaled for
      the positive tables);
    * ``radius_of_gyration``: k / c over ``span`` (default the whole blade); sets the
      torsional inertia (about the cg) to m (k c)^2 at the stations (log-scaled);
    * ``cg_offset``: x_cg / c over ``span`` (positive aft of the pitch axis);
    * ``tip_loss``: B (r/R); the only aerodynamic parameter (the blade modes are reused
      when only B changes);
    * ``pitch_link_stiffness``: torque per radian in the file's units (log-scaled).
``[hold]`` (optional)
    ``table`` (``"GJ"`` or ``"EI"``), ``mode`` (a mode label such as ``"torsion 1"``) and
    ``frequency`` (per rev): after the parameters are applied, the whole table is rescaled
    (secant iteration on the eigenvalue) so that the mode stays at that frequency; scale
    parameters over part of the span may shape that table (the hold sets its level).
``[[target]]``
    ``kind`` and ``tolerance``, optional ``name`` and ``weight`` (default 1).  Kinds:

    * ``frequency``: ``mode`` (label, e.g. ``"flap 1"``), ``value`` per rev, relative
      tolerance (met when within a factor 1 + tolerance);
    * ``node``: ``mode``, ``node`` (1-based, default 1), ``value`` r/R, absolute tolerance;
    * ``lock_number``: ``value``, relative tolerance;
    * ``response``: ``input`` (``theta_0``, ``theta_c``, ``theta_s``, ``eta_0``, ``eta_c``,
      ``eta_s``), ``output`` (``CT``, ``CM``, ``CL``, ``CT_sigma``), ``frequency`` per rev,
      ``mu`` (default 0), ``alpha_d_deg`` (default axial in hover, edgewise in forward
      flight), ``flap_span`` (default the rotor's first flap), ``magnitude`` per degree with its
      relative ``tolerance``, and/or ``phase_deg`` with ``phase_tolerance_deg``.
``[[prediction]]``
    ``name``, ``input``, ``output``, ``frequency``, ``mu``, ``alpha_d_deg``, ``flap_span``
    as for a response target, without values: reported for the fit and across the ensemble,
    never fitted.

Every problem raises :class:`RotorInputError` naming the file, the section (``[[parameter]] #2
('rg')``), the key and the allowed values or range.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hhc._files import parse_toml, read_text
from hhc.errors import RotorInputError

from .inflow import FlightCondition
from .properties import BUILTIN_ROTORS, TABLE_NAMES, RotorProperties, load_rotor, rotor_from_dict
from .statespace import OUTPUTS

__all__ = [
    "PARAMETER_KINDS",
    "TARGET_KINDS",
    "CalibrationConfig",
    "Hold",
    "Parameter",
    "Prediction",
    "Target",
    "calibration_from_dict",
    "load_calibration",
]

#: Parameter kinds: keys beyond the common ones, units of start/bounds, log-scaled, structural.
PARAMETER_KINDS: dict[str, dict] = {
    "scale": {
        "keys": {"table", "span", "station"},
        "required": {"table"},
        "units": "factor on the start blade's values",
        "short": "x start",
        "log": True,
    },
    "knot": {
        "keys": {"table", "station"},
        "required": {"table", "station"},
        "units": "table value in the rotor file's units",
        "short": "file units",
        "log": None,  # log for the positive tables
    },
    "radius_of_gyration": {
        "keys": {"span"},
        "required": set(),
        "units": "k / chord (torsional inertia about the cg = m (k c)^2)",
        "short": "k/c",
        "log": True,
    },
    "cg_offset": {
        "keys": {"span"},
        "required": {"span"},
        "units": "x_cg / chord, positive aft of the pitch axis",
        "short": "x_cg/c, +aft",
        "log": False,
    },
    "tip_loss": {
        "keys": set(),
        "required": set(),
        "units": "B, r/R",
        "short": "r/R",
        "log": False,
    },
    "pitch_link_stiffness": {
        "keys": set(),
        "required": set(),
        "units": "torque per radian in the rotor file's units",
        "short": "torque/rad",
        "log": True,
    },
}
_PARAM_COMMON = {"name", "kind", "start", "bounds"}

#: Target kinds and their keys (beyond ``name``, ``kind``, ``weight``).
TARGET_KINDS: dict[str, dict] = {
    "frequency": {"keys": {"mode", "value", "tolerance"}, "required": {"mode", "value"}},
    "node": {"keys": {"mode", "node", "value", "tolerance"}, "required": {"mode", "value"}},
    "lock_number": {"keys": {"value", "tolerance"}, "required": {"value"}},
    "response": {
        "keys": {
            "input",
            "output",
            "frequency",
            "mu",
            "alpha_d_deg",
            "flap_span",
            "magnitude",
            "tolerance",
            "phase_deg",
            "phase_tolerance_deg",
        },
        "required": {"input", "frequency"},
    },
}
_TARGET_COMMON = {"name", "kind", "weight"}
_PREDICTION_KEYS = {"name", "input", "output", "frequency", "mu", "alpha_d_deg", "flap_span"}
_CAL_KEYS = {
    "start",
    "name",
    "notes",
    "starts",
    "screen",
    "seed",
    "prior",
    "max_evaluations",
    "member_evaluations",
    "n_modes",
    "n_elements",
}
_TOP_KEYS = {"calibration", "start", "hold", "parameter", "target", "prediction"}
_HOLD_KEYS = {"table", "mode", "frequency"}
_ANGLE_INPUTS = ("theta_0", "theta_c", "theta_s", "eta_0", "eta_c", "eta_s")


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


@dataclass(frozen=True)
class Target:
    """One calibration target (see the module docstring for the kinds).

    ``value`` is the frequency [per rev], node r/R, Lock number or response magnitude [per
    deg]; ``tolerance`` is relative (ratio within 1 + tolerance) except for nodes (absolute,
    r/R); ``phase_deg``/``phase_tolerance_deg`` [deg] are optional for responses.

    Parameters
    ----------
    name : str
        Label, unique among the targets; the config's ``name`` or a default built from the
        target (e.g. ``"flap 1 frequency"``, ``"flap 1 node 1"``, ``"Lock number"``, or the
        output, input, frequency, mu and flap span of a response).
    kind : str
        One of :data:`TARGET_KINDS`: ``frequency``, ``node``, ``lock_number`` or ``response``.
    value : float or None
        Target value: mode frequency [per rev], node position [r/R] (in [0, 1]), Lock number,
        or response ``magnitude`` [per deg]; ``None`` for a response given by its phase only.
    tolerance : float or None
        Relative tolerance (met within a factor 1 + tolerance), absolute [r/R] for a node;
        ``None`` for a response without a magnitude.
    weight : float
        Factor (> 0) on the target's residuals, default 1.
    mode : str or None
        Mode label (``"rigid flap"``, ``"flap K"`` or ``"torsion K"``) of a ``frequency`` or
        ``node`` target.
    node : int
        Which node of the mode (1-based, from the root) a ``node`` target places; default 1.
    input : str or None
        Response input: ``theta_0``, ``theta_c``, ``theta_s``, ``eta_0``, ``eta_c`` or
        ``eta_s`` (``response`` targets only).
    output : str
        Response output, one of the model outputs (``CT``, ``CM``, ``CL``, ``CT_sigma``);
        default ``CT_sigma``.
    frequency : float or None
        Response frequency [per rev], >= 0.
    mu : float
        Advance ratio of the response, in [0, 1]; default 0 (hover).
    alpha_d_deg : float or None
        Disk angle [deg], in [-20, 90]; ``None`` (default) gives axial flight in hover and
        edgewise flight in forward flight.
    flap_span : (float, float) or None
        Span [r1, r2] (r/R) of the servoflap driven by an ``eta_*`` input; ``None`` (default)
        uses the rotor's first flap.  Not allowed for ``theta_*`` inputs.
    phase_deg : float or None
        Target response phase [deg], in [-360, 360]; ``None`` when not fitted.
    phase_tolerance_deg : float or None
        Absolute phase tolerance [deg], in (0, 180]; given with ``phase_deg``.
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


@dataclass(frozen=True)
class Prediction:
    """A response reported for the fit and the ensemble, never fitted (keys as a response
    target without values).

    Parameters
    ----------
    name : str
        Label; default built from the output, input, frequency, mu and flap span.
    input : str
        Input: ``theta_0``, ``theta_c``, ``theta_s``, ``eta_0``, ``eta_c`` or ``eta_s``.
    output : str
        Output, one of the model outputs (``CT``, ``CM``, ``CL``, ``CT_sigma``); default
        ``CT_sigma``.
    frequency : float
        Frequency [per rev], >= 0 (required in a config file).
    mu : float
        Advance ratio, in [0, 1]; default 0 (hover).
    alpha_d_deg : float or None
        Disk angle [deg], in [-20, 90]; ``None`` (default) gives axial flight in hover and
        edgewise flight in forward flight.
    flap_span : (float, float) or None
        Span [r1, r2] (r/R) of the servoflap driven by an ``eta_*`` input; ``None`` (default)
        uses the rotor's first flap.  Not allowed for ``theta_*`` inputs.
    """

    name: str
    input: str
    output: str = "CT_sigma"
    frequency: float = 0.0
    mu: float = 0.0
    alpha_d_deg: float | None = None
    flap_span: tuple[float, float] | None = None


@dataclass(frozen=True)
class Hold:
    """Rescale ``table`` (GJ or EI) so that ``mode`` stays at ``frequency`` [per rev].

    Parameters
    ----------
    table : str
        The table rescaled as a whole: ``"GJ"`` or ``"EI"``.
    mode : str
        Label of the held mode (``"rigid flap"``, ``"flap K"`` or ``"torsion K"``).
    frequency : float
        Frequency (> 0) the mode is held at [per rev].
    """

    table: str
    mode: str
    frequency: float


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
    notes : str
        Notes copied into the written rotor file's header; default empty.
    starts : int
        Number of local fits, in [1, 50]; default 3.
    screen : int
        Number of quasi-random screening points that choose the extra starts, in [0, 4096];
        default 16.
    seed : int
        Seed (>= 0) of the quasi-random points; default 0.
    prior : float
        Weight (>= 0) of the regularization toward the start, per box width of a parameter;
        default 0.1.
    max_evaluations : int
        Model-evaluation budget of one calibration, >= 10; default 500.
    member_evaluations : int
        Model-evaluation budget of one ensemble member, >= 10; default 150.
    n_modes : int
        Number of blade modes solved, in [2, 60]; default 9.
    n_elements : int
        Minimum number of finite elements of the blade (see :func:`hhc.models.fem.make_mesh`),
        in [4, 400]; default 40.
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
    starts: int = 3
    screen: int = 16
    seed: int = 0
    prior: float = 0.1
    max_evaluations: int = 500
    member_evaluations: int = 150
    n_modes: int = 9
    n_elements: int = 40
    text: str = ""

    @property
    def sha256(self) -> str:
        """SHA-256 of the config file's text (empty string when built from a dict)."""
        return hashlib.sha256(self.text.encode()).hexdigest() if self.text else ""

    @property
    def file_name(self) -> str:
        return Path(self.source).name if self.source else "<dict>"


# -- config parsing ---------------------------------------------------------------------------
def _err(source: str, where: str, msg: str) -> RotorInputError:
    prefix = f"{source}: " if source else ""
    return RotorInputError(f"{prefix}{where}: {msg}")


def _number(source, where, key, v, *, positive=False, lo=None, hi=None, integer=False):
    ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    if integer:
        ok = ok and isinstance(v, int)
    if ok and positive:
        ok = v > 0
    if ok and lo is not None:
        ok = v >= lo
    if ok and hi is not None:
        ok = v <= hi
    if not ok:
        rng = []
        if positive:
            rng.append("> 0")
        if lo is not None:
            rng.append(f">= {lo}")
        if hi is not None:
            rng.append(f"<= {hi}")
        kind = "an integer" if integer else "a finite number"
        extra = f" ({', '.join(rng)})" if rng else ""
        raise _err(source, where, f"{key} = {v!r} must be {kind}{extra}")
    return int(v) if integer else float(v)


def _check_keys(source, where, entry, allowed, required=()):
    if not isinstance(entry, dict):
        raise _err(source, where, f"must be a table of keys; got {entry!r}")
    unknown = sorted(set(entry) - set(allowed))
    if unknown:
        raise _err(source, where, f"unknown key(s) {unknown}; allowed: {sorted(allowed)}")
    missing = sorted(set(required) - set(entry))
    if missing:
        raise _err(source, where, f"missing key(s) {missing}")


def _span(source, where, v, e) -> tuple[float, float]:
    try:
        a, b = (float(x) for x in v)
    except (TypeError, ValueError) as exc:
        raise _err(source, where, f"span = {v!r} must be a pair [a, b] of r/R") from exc
    if not (e - 1e-12 <= a < b <= 1.0 + 1e-12):
        raise _err(source, where, f"span = {[a, b]} must satisfy {e} (hinge) <= a < b <= 1 (tip)")
    return (a, b)


def _mode_label(source, where, v) -> str:
    if not isinstance(v, str) or not (
        v == "rigid flap"
        or (
            v.split()[0] in ("flap", "torsion")
            and len(v.split()) == 2
            and v.split()[1].isdigit()
            and int(v.split()[1]) >= 1
        )
    ):
        raise _err(
            source,
            where,
            f"mode = {v!r}: give a mode label 'rigid flap', 'flap K' or 'torsion K' (K >= 1, "
            "the ordinal among modes of that kind, as `hhc modes` prints)",
        )
    return v


def _start_rotor(data: dict, base: Path, source: str) -> RotorProperties:
    cal = data.get("calibration", {})
    inline = data.get("start")
    ref = cal.get("start")
    if (inline is None) == (ref is None):
        raise _err(
            source,
            "[calibration]",
            "give the start blade either as start = 'rotor name or file' or as an inline "
            "[start] table (units, [start.rotor], [start.tables], [[start.servoflap]]), "
            "not both or neither",
        )
    if inline is not None:
        return rotor_from_dict(inline, f"{source} [start]")
    if not isinstance(ref, str):
        raise _err(source, "[calibration]", f"start = {ref!r} must be a string")
    if ref in BUILTIN_ROTORS:
        return load_rotor(ref)
    path = Path(ref)
    if not path.is_absolute():
        path = base / path
    if not path.is_file():
        raise _err(
            source,
            "[calibration]",
            f"start = {ref!r}: not a built-in rotor ({', '.join(BUILTIN_ROTORS)}) and no "
            "such file (paths are relative to the config file)",
        )
    return load_rotor(path)


def _parse_parameter(source, i, entry, start: RotorProperties) -> dict:
    where = f"[[parameter]] #{i + 1}"
    if isinstance(entry, dict) and isinstance(entry.get("name"), str):
        where += f" ('{entry['name']}')"
    if not isinstance(entry, dict) or "kind" not in entry:
        raise _err(source, where, f"needs kind, one of {sorted(PARAMETER_KINDS)}")
    kind = entry["kind"]
    if kind not in PARAMETER_KINDS:
        raise _err(
            source,
            where,
            f"kind = {kind!r} unknown; allowed: {', '.join(sorted(PARAMETER_KINDS))}",
        )
    spec = PARAMETER_KINDS[kind]
    _check_keys(
        source, where, entry, _PARAM_COMMON | spec["keys"], {"name", "bounds"} | spec["required"]
    )
    name = entry["name"]
    if not isinstance(name, str) or not name:
        raise _err(source, where, f"name = {name!r} must be a non-empty string")
    b = entry["bounds"]
    if not (isinstance(b, list) and len(b) == 2):
        raise _err(source, where, f"bounds = {b!r} must be [lower, upper]")
    lower = _number(source, where, "bounds[0]", b[0])
    upper = _number(source, where, "bounds[1]", b[1])
    if not lower < upper:
        raise _err(source, where, f"bounds = {b}: lower must be below upper")
    out = {"name": name, "kind": kind, "lower": lower, "upper": upper}
    e = start.hinge_offset
    if "table" in spec["keys"]:
        table = entry["table"]
        if table not in TABLE_NAMES:
            raise _err(
                source, where, f"table = {table!r} unknown; allowed: {', '.join(TABLE_NAMES)}"
            )
        out["table"] = table
    if kind == "scale" and ("span" in entry) == ("station" in entry):
        raise _err(source, where, "a scale needs either span = [a, b] or station = r/R")
    if "station" in entry:
        out["station"] = _number(source, where, "station", entry["station"], lo=e, hi=1.0)
    elif "span" in spec["keys"]:
        out["span"] = _span(source, where, entry.get("span", [e, 1.0]), e)
    log = spec["log"]
    if log is None:
        log = out["table"] != "cg_offset"
    out["log"] = log
    if log and lower <= 0:
        raise _err(source, where, f"bounds = {b}: a {kind} ({spec['units']}) must be positive")
    if kind == "tip_loss" and not (start.root_cutout < lower and upper <= 1.0):
        raise _err(
            source,
            where,
            f"bounds = {b}: B must lie in (root cutout {start.root_cutout}, 1]",
        )
    if "start" in entry:
        out["start"] = _number(source, where, "start", entry["start"])
    else:
        out["start"] = _default_start(source, where, out, start)
    if not lower <= out["start"] <= upper:
        raise _err(
            source,
            where,
            f"start = {out['start']:g} lies outside bounds [{lower:g}, {upper:g}]; widen the "
            "bounds or give a start inside them",
        )
    return out


def _default_start(source, where, p: dict, start: RotorProperties) -> float:
    kind = p["kind"]
    c = start.chord * start.radius
    if kind == "scale":
        return 1.0
    if kind == "knot":
        return float(start.tables[p["table"]](p["station"]))
    if kind == "tip_loss":
        return float(start.tip_loss)
    if kind == "pitch_link_stiffness":
        k = start.pitch_link_stiffness
        if k == "rigid":
            raise _err(
                source,
                where,
                "the start blade has a rigid pitch link; give start = a finite stiffness",
            )
        return float(k)
    a, b = p["span"]
    if kind == "radius_of_gyration":
        r = np.unique(np.concatenate([start.tables["torsional_inertia"].stations, [a, b]]))
        r = r[(r >= a - 1e-12) & (r <= b + 1e-12)]
        vals = np.sqrt(start.tables["torsional_inertia"](r) / start.tables["mass"](r)) / c
    else:  # cg_offset
        r = np.unique(np.concatenate([start.tables["cg_offset"].stations, [a, b]]))
        r = r[(r >= a - 1e-12) & (r <= b + 1e-12)]
        vals = start.tables["cg_offset"](r) / c
    if np.ptp(vals) > 1e-3 * max(1.0, float(np.max(np.abs(vals)))):
        raise _err(
            source,
            where,
            f"the start blade's {kind} varies over r/R {a:g}-{b:g} "
            f"({np.min(vals):.4g} to {np.max(vals):.4g}); give start explicitly",
        )
    return float(np.mean(vals))


def _flap_span(source, where, v):
    if v is None:
        return None
    try:
        a, b = (float(x) for x in v)
    except (TypeError, ValueError) as exc:
        raise _err(source, where, f"flap_span = {v!r} must be a pair [r1, r2] of r/R") from exc
    return (a, b)


def _parse_response_keys(source, where, entry) -> dict:
    inp = entry["input"]
    if inp not in _ANGLE_INPUTS:
        raise _err(source, where, f"input = {inp!r} unknown; allowed: {', '.join(_ANGLE_INPUTS)}")
    out = entry.get("output", "CT_sigma")
    if out not in OUTPUTS:
        raise _err(source, where, f"output = {out!r} unknown; allowed: {', '.join(OUTPUTS)}")
    freq = _number(source, where, "frequency", entry["frequency"], lo=0.0)
    mu = _number(source, where, "mu", entry.get("mu", 0.0), lo=0.0, hi=1.0)
    alpha = entry.get("alpha_d_deg")
    if alpha is not None:
        alpha = _number(source, where, "alpha_d_deg", alpha, lo=-20.0, hi=90.0)
    try:
        FlightCondition(mu=mu, alpha_d_deg=alpha)
    except RotorInputError as exc:
        raise _err(source, where, str(exc)) from exc
    span = _flap_span(source, where, entry.get("flap_span"))
    if span is not None and inp.startswith("theta"):
        raise _err(source, where, "flap_span applies to servoflap inputs (eta_*) only")
    return {
        "input": inp,
        "output": out,
        "frequency": freq,
        "mu": mu,
        "alpha_d_deg": alpha,
        "flap_span": span,
    }


def _response_label(d: dict) -> str:
    span = d.get("flap_span")
    where = f", flap {span[0]:g}-{span[1]:g}" if span else ""
    return f"{d['output']}/{d['input']} at {d['frequency']:g}/rev, mu {d['mu']:g}{where}"


def _parse_target(source, i, entry) -> Target:
    where = f"[[target]] #{i + 1}"
    if isinstance(entry, dict) and isinstance(entry.get("name"), str):
        where += f" ('{entry['name']}')"
    if not isinstance(entry, dict) or "kind" not in entry:
        raise _err(source, where, f"needs kind, one of {sorted(TARGET_KINDS)}")
    kind = entry["kind"]
    if kind not in TARGET_KINDS:
        raise _err(
            source, where, f"kind = {kind!r} unknown; allowed: {', '.join(sorted(TARGET_KINDS))}"
        )
    spec = TARGET_KINDS[kind]
    _check_keys(source, where, entry, _TARGET_COMMON | spec["keys"], spec["required"])
    weight = _number(source, where, "weight", entry.get("weight", 1.0), positive=True)
    kw: dict = {"kind": kind, "weight": weight}
    if kind in ("frequency", "node"):
        kw["mode"] = _mode_label(source, where, entry["mode"])
    if kind == "response":
        kw.update(_parse_response_keys(source, where, entry))
        has_mag = "magnitude" in entry
        has_phase = "phase_deg" in entry
        if not (has_mag or has_phase):
            raise _err(source, where, "a response target needs magnitude and/or phase_deg")
        if has_mag:
            kw["value"] = _number(source, where, "magnitude", entry["magnitude"], positive=True)
            if "tolerance" not in entry:
                raise _err(source, where, "magnitude needs a relative tolerance (e.g. 0.10)")
            kw["tolerance"] = _number(source, where, "tolerance", entry["tolerance"], positive=True)
        else:
            kw["value"] = None
            kw["tolerance"] = None
            if "tolerance" in entry:
                raise _err(source, where, "tolerance applies to magnitude; use phase_tolerance_deg")
        if has_phase:
            kw["phase_deg"] = _number(
                source, where, "phase_deg", entry["phase_deg"], lo=-360.0, hi=360.0
            )
            if "phase_tolerance_deg" not in entry:
                raise _err(source, where, "phase_deg needs phase_tolerance_deg")
            kw["phase_tolerance_deg"] = _number(
                source,
                where,
                "phase_tolerance_deg",
                entry["phase_tolerance_deg"],
                positive=True,
                hi=180.0,
            )
        elif "phase_tolerance_deg" in entry:
            raise _err(source, where, "phase_tolerance_deg needs phase_deg")
        default = _response_label(kw)
    else:
        if "tolerance" not in entry:
            raise _err(source, where, "needs a tolerance")
        kw["tolerance"] = _number(source, where, "tolerance", entry["tolerance"], positive=True)
        if kind == "frequency":
            kw["value"] = _number(source, where, "value", entry["value"], positive=True)
            default = f"{kw['mode']} frequency"
        elif kind == "node":
            kw["node"] = _number(source, where, "node", entry.get("node", 1), lo=1, integer=True)
            kw["value"] = _number(source, where, "value", entry["value"], lo=0.0, hi=1.0)
            default = f"{kw['mode']} node {kw['node']}"
        else:
            kw["value"] = _number(source, where, "value", entry["value"], positive=True)
            default = "Lock number"
    name = entry.get("name", default)
    if not isinstance(name, str) or not name:
        raise _err(source, where, f"name = {name!r} must be a non-empty string")
    return Target(name=name, **kw)


def _parse_prediction(source, i, entry) -> Prediction:
    where = f"[[prediction]] #{i + 1}"
    _check_keys(source, where, entry, _PREDICTION_KEYS, {"input", "frequency"})
    kw = _parse_response_keys(source, where, entry)
    name = entry.get("name", _response_label(kw))
    if not isinstance(name, str) or not name:
        raise _err(source, where, f"name = {name!r} must be a non-empty string")
    return Prediction(name=name, **kw)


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
    if not isinstance(data, dict):
        raise _err(source, "config", "must be a TOML table")
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        raise _err(source, "config", f"unknown section(s) {unknown}; allowed: {sorted(_TOP_KEYS)}")
    if "calibration" not in data:
        raise _err(source, "config", "missing section [calibration]")
    cal = data["calibration"]
    _check_keys(source, "[calibration]", cal, _CAL_KEYS)
    start = _start_rotor(data, Path(base_dir), source)
    opts: dict = {}
    ints = {
        "starts": (1, 50),
        "screen": (0, 4096),
        "seed": (0, None),
        "max_evaluations": (10, None),
        "member_evaluations": (10, None),
        "n_modes": (2, 60),
        "n_elements": (4, 400),
    }
    for key, (lo, hi) in ints.items():
        if key in cal:
            opts[key] = _number(source, "[calibration]", key, cal[key], lo=lo, hi=hi, integer=True)
    if "prior" in cal:
        opts["prior"] = _number(source, "[calibration]", "prior", cal["prior"], lo=0.0)
    for key in ("name", "notes"):
        if key in cal and not isinstance(cal[key], str):
            raise _err(source, "[calibration]", f"{key} = {cal[key]!r} must be a string")
    raw_params = data.get("parameter", [])
    if not isinstance(raw_params, list) or not raw_params:
        raise _err(source, "[[parameter]]", "declare at least one parameter")
    params = [Parameter(**_parse_parameter(source, i, e, start)) for i, e in enumerate(raw_params)]
    _check_parameter_set(source, params)
    raw_targets = data.get("target", [])
    if not isinstance(raw_targets, list) or not raw_targets:
        raise _err(source, "[[target]]", "declare at least one target")
    targets = [_parse_target(source, i, e) for i, e in enumerate(raw_targets)]
    names = [t.name for t in targets]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise _err(source, "[[target]]", f"duplicate target name(s) {dup}; give each a name")
    raw_pred = data.get("prediction", [])
    if not isinstance(raw_pred, list):
        raise _err(source, "[[prediction]]", "must be an array of tables")
    predictions = [_parse_prediction(source, i, e) for i, e in enumerate(raw_pred)]
    hold = None
    if "hold" in data:
        h = data["hold"]
        _check_keys(source, "[hold]", h, _HOLD_KEYS, _HOLD_KEYS)
        if h["table"] not in ("GJ", "EI"):
            raise _err(source, "[hold]", f"table = {h['table']!r}; allowed: EI, GJ")
        hold = Hold(
            table=h["table"],
            mode=_mode_label(source, "[hold]", h["mode"]),
            frequency=_number(source, "[hold]", "frequency", h["frequency"], positive=True),
        )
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
            raise _err(
                source,
                "[hold]",
                f"table {hold.table} is rescaled as a whole to hold {hold.mode}; parameter(s) "
                f"{clash} set its level too (a knot, or a scale over the whole blade): drop "
                "them or the hold (scales over part of the span, which shape the table, are "
                "allowed)",
            )
    return CalibrationConfig(
        source=source,
        start=start,
        name=cal.get("name", start.name),
        parameters=tuple(params),
        targets=tuple(targets),
        predictions=tuple(predictions),
        hold=hold,
        notes=cal.get("notes", ""),
        **opts,
    )


def _check_parameter_set(source: str, params: list[Parameter]) -> None:
    names = [p.name for p in params]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise _err(source, "[[parameter]]", f"duplicate parameter name(s) {dup}")
    for kind in ("tip_loss", "pitch_link_stiffness"):
        if sum(p.kind == kind for p in params) > 1:
            raise _err(source, "[[parameter]]", f"{kind} may be declared once")
    # regions of each table that the parameters write: they must not overlap
    regions: dict[str, list[tuple[float, float, str]]] = {}
    for p in params:
        table = {"radius_of_gyration": "torsional_inertia", "cg_offset": "cg_offset"}.get(
            p.kind, p.table
        )
        if table is None:
            continue
        a, b = p.span if p.span else (p.station, p.station)
        for a2, b2, other in regions.get(table, []):
            if a <= b2 + 1e-12 and a2 <= b + 1e-12:
                raise _err(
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
        raise RotorInputError(f"calibration config {str(path)!r}: no such file")
    text = read_text(path, "calibration config", error=RotorInputError)
    data = parse_toml(text, str(path), error=RotorInputError)
    cfg = calibration_from_dict(data, str(path), path.parent)
    return dataclasses.replace(cfg, text=text)

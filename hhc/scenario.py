"""Scenario files: one TOML file describes a complete closed-loop HHC simulation.

A scenario names the rotor, the flight condition, the actuators, the disturbance and noise, the
controller and the simulation length; :func:`load_scenario` parses and validates it into a frozen
:class:`Scenario`, :func:`build` turns that into the simulation objects and :func:`run_scenario`
runs it and summarises the result (:class:`RunResult`).

File format (every key is optional unless marked *required*; the default follows the ``=``)
--------------------------------------------------------------------------------------------
Top level: ``title = ""``, ``description = ""`` and the sections below.  Unknown keys and
sections are rejected, naming the key, the section and the file.

``[rotor]`` (*required* section)
    ``name`` (*required*): a built-in rotor (``ch47-model``, ``h34``) or the path of a rotor TOML
    file, relative to the scenario file;
    ``flaps``: servoflap spans ``[[r1, r2], ...]`` (r/R) replacing the rotor file's flaps
    (default: the rotor file's);
    ``inflow = "dynamic"`` (Pitt-Peters) | ``"quasi-static"`` | ``"off"``.
``[flight]``
    ``mu = 0.0`` (advance ratio, 0..1); ``alpha_d_deg`` = automatic (90 deg = axial in hover,
    0 deg = edgewise for mu > 0); ``ct_sigma`` = the rotor file's blade loading (0..0.3].
``[actuators]``
    ``use = "servoflap"`` | ``"swashplate"`` | ``"both"``;
    ``[actuators.swashplate]`` and ``[actuators.servoflap]``: ``bandwidth_per_rev`` (> 0),
    ``damping`` (> 0), ``limit_deg`` (> 0, blade-frame), ``trim_deg = [x0, xc, xs]``.  Defaults are
    :data:`hhc.plant.SWASHPLATE_DEFAULT` (8/rev, 0.7, +-3 deg, no trim) and
    :data:`hhc.plant.SERVOFLAP_DEFAULT` (10/rev, 0.7, +-5 deg, no trim).
``[disturbance]`` (default: none)
    ``[disturbance.hub]``: N/rev hub loads, ``amplitude_g = [CT, CM, CL]`` (*required* in the
    table, g units of :mod:`hhc.plant`, >= 0), ``phase_deg = 0`` (one number or three),
    ``growth_per_rev = 0`` (> -1), ``phase_rate_deg_per_rev = 0``, ``step_rev`` (none),
    ``step_scale = 1`` (>= 0), ``step_phase_deg = 0``.
    ``[disturbance.airload]``: N/rev uniform angle of attack, ``amplitude_deg = [a0, ac, as]``
    (*required* in the table) and the same drift and step keys.
``[noise]`` (default: none)
    ``std_g = 0`` (one number or [CT, CM, CL], g units, >= 0), ``seed`` = ``[simulation] seed``.
``[controller]`` (default: ``name = "none"``); ``name`` (*required* in the section) selects an
    entry of :data:`CONTROLLERS`:

    ``"none"``
        no control (the open-loop baseline).
    ``"open-loop"``
        a fixed N/rev command ``u_deg`` (*required*): a list of 2m numbers in the interleaved
        order of ``docs/conventions.md`` (e.g. ``eta_0_3c, eta_0_3s, eta_c_3c, ...``) or a table
        ``{eta_0_3c = 1.0, ...}`` (missing entries 0).
    ``"hhc"``
        fixed-gain T-matrix HHC (:class:`~hhc.controllers.hhc.TMatrixHHC`).  The model is the T
        of the *discretized* plant, ``discretize(plant, steps_per_rev).tmatrix()``, i.e. exactly
        what the sampled-data loop realises.  Keys common to all HHC variants: ``alpha = 1.0``
        (0, 1]; ``update_every = 1`` (>= 1); ``settle_revs = 0`` (>= 0); ``average = false``;
        ``wz = 1.0`` (> 0), ``wu = 0.0``, ``wdu = 0.0`` (>= 0), each a scalar (times identity)
        or a list (diagonal); ``model_phase_deg = 0.0``: rotate every 2x2 block of the
        controller's model by this phase, to study model error (the plant is unchanged).
    ``"hhc-rls"``
        HHC with an online recursive-least-squares T (:class:`RLSIdentifier`): the common keys
        and ``forgetting = 0.98`` (0, 1], ``p0 = 1000.0`` (> 0), ``model = "global"`` |
        ``"difference"``, ``max_trace`` (none, > 0), ``probing_deg = 0.0`` (>= 0),
        ``probing_mode = "random"`` | ``"rotate"``, ``initial_T = "model"`` |
        ``"identity-scaled"``, ``initial_T_scale`` (see below).
    ``"hhc-kalman"``
        HHC with a Kalman-filter T (:class:`KalmanTIdentifier`): the common keys and ``q = 1e-6``
        (>= 0), ``r = 1e-4`` (> 0), ``p0 = 1.0`` (> 0), ``model = "difference"`` | ``"global"``,
        ``probing_deg``, ``probing_mode``, ``initial_T``, ``initial_T_scale`` as for RLS.
        ``initial_T = "identity-scaled"`` starts from ``s I`` (a (2p, 2m) identity) with
        ``s = initial_T_scale`` or, by default, the RMS singular value of the model T: the
        right size and no knowledge of the phases.
    ``"allocation"``
        HHC whose update is the convex flap-limited allocation
        (:class:`~hhc.controllers.allocation.FlapLimitedAllocator`; the blade-frame limits and
        trims come from ``[actuators]``): the common keys and ``constraint = "sampled"`` |
        ``"cone"``, ``rate_limit_deg`` (none, > 0), ``n_azimuth`` (the allocator's default),
        ``limit_on = "position"`` | ``"command"``.  With ``"position"`` the allocator works on
        the N/rev harmonics of the actuator *positions*, M u (M: the sampled actuator response
        at N/rev, its gain and lag), so the limit holds on the deflection the blade reaches;
        ``"command"`` constrains the command itself, which the actuator lag lets the blade
        exceed by a few per cent.
    ``"lqg"``
        sampled-data LQG with an N/rev internal model (:class:`~hhc.controllers.lqg.LQGController`,
        designed on the continuous plant, discretized exactly): ``q_vib``, ``r_u``,
        ``process_noise``, ``measurement_noise`` (> 0), ``input_noise`` (>= 0), each a scalar or
        a list per channel; ``q_state`` (>= 0), ``disturbance_damping`` ([0, 0.1]),
        ``harmonic`` (>= 1), ``on_unstable = "raise"`` | ``"event"``.  Absent keys take the
        controller's defaults (q_vib 1, r_u 0.01, noises 1, 1, 100 (process, measurement,
        input), q_state 0, damping 0, washout_per_rev 0.3, harmonic N).  Needs at least as
        many inputs as outputs (3): any ``use``.
``[simulation]`` (*required* section)
    ``revolutions`` (*required*, >= 1), ``steps_per_rev = 64`` (> 2 (N + 1)), ``seed = 0``
    (>= 0; seeds the noise unless ``[noise] seed`` is given and the probing signal).

Every error is a :class:`ScenarioError` (a ``ValueError``) whose message names the file, the
section and key, and the allowed values.

Decisions
---------
* The controller registry :data:`CONTROLLERS` is the one place that knows the controllers: an
  entry reads (and thereby declares) its options and builds the controller; a new controller
  is one entry.  Allocation and LQG are imported only when a scenario uses them.
* Options are validated when the file is read wherever that needs no model (types, ranges,
  choices); sizes that depend on the plant (``u_deg``, weight lists) are checked by
  :func:`build`, whose errors name the file and section too.
* ``actuators.use`` defaults to ``"servoflap"``, the toolbox's subject; the ``[actuators.*]``
  table of an unused actuator is validated and ignored.
"""

from __future__ import annotations

import dataclasses
import math
import time
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hhc.disturbance import AirloadDisturbance, HubDisturbance, Noise
from hhc.models import BUILTIN_ROTORS, FlightCondition
from hhc.plant import ACTUATOR_CHOICES, SERVOFLAP_DEFAULT, SWASHPLATE_DEFAULT, Actuator

__all__ = [
    "CONTROLLERS",
    "ControllerEntry",
    "ControllerSpec",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "build",
    "load_scenario",
    "run_scenario",
    "scenario_from_dict",
]

INFLOW_CHOICES = ("dynamic", "quasi-static", "off")
SECTIONS = ("rotor", "flight", "actuators", "disturbance", "noise", "controller", "simulation")
REQUIRED_SECTIONS = ("rotor", "simulation")
DEFAULT_STEPS_PER_REV = 64


class ScenarioError(ValueError):
    """An invalid scenario; the message names the file, the section and key and what is allowed."""


# ----------------------------------------------------------------------------------------------
# reading one TOML table
# ----------------------------------------------------------------------------------------------
_REQUIRED = object()
_TOP = "top level"


def _fmt(v) -> str:
    return repr(v) if isinstance(v, str) else str(v).lower() if isinstance(v, bool) else str(v)


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _range_text(lo, hi, lo_open, hi_open) -> str:
    if lo is not None and hi is not None:
        return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {lo:g}"
    if hi is not None:
        return f"{'<' if hi_open else '<='} {hi:g}"
    return "any finite number"


class _Section:
    """A TOML table being read: every read declares an allowed key; :meth:`finish` rejects
    the rest.  Errors name the file, the section and the key."""

    def __init__(self, data, name: str, source: str) -> None:
        self.name, self.source = name, source
        if not isinstance(data, dict):
            raise ScenarioError(f"{source}: [{name}] must be a table (section), got {_fmt(data)}")
        self.data = data
        self.allowed: list[str] = []

    def error(self, key: str, message: str) -> ScenarioError:
        return ScenarioError(f"{self.source}: [{self.name}] {key}: {message}")

    def _get(self, key: str, default):
        if key not in self.allowed:
            self.allowed.append(key)
        if key in self.data:
            return self.data[key], True
        if default is _REQUIRED:
            raise ScenarioError(f"{self.source}: [{self.name}] missing required key '{key}'")
        return default, False

    def number(self, key, default=_REQUIRED, *, lo=None, hi=None, lo_open=False, hi_open=False):
        v, given = self._get(key, default)
        if not given:
            return v
        return self._check_number(key, v, lo, hi, lo_open, hi_open)

    def _check_number(self, key, v, lo, hi, lo_open, hi_open, what="") -> float:
        rng = _range_text(lo, hi, lo_open, hi_open)
        if not _is_number(v) or not math.isfinite(v):
            raise self.error(key, f"{what}{_fmt(v)} is not a number; allowed: {rng}")
        bad = (lo is not None and (v <= lo if lo_open else v < lo)) or (
            hi is not None and (v >= hi if hi_open else v > hi)
        )
        if bad:
            raise self.error(key, f"{what}{key} = {_fmt(v)} is outside the allowed range {rng}")
        return float(v)

    def integer(self, key, default=_REQUIRED, *, lo=None, hi=None) -> int | None:
        v, given = self._get(key, default)
        if not given:
            return v
        rng = _range_text(lo, hi, False, False).replace("number", "integer")
        if not isinstance(v, int) or isinstance(v, bool):
            raise self.error(key, f"{_fmt(v)} is not an integer; allowed: integer {rng}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise self.error(key, f"{key} = {v} is outside the allowed range: integer {rng}")
        return v

    def string(self, key, default=_REQUIRED, *, choices=None) -> str | None:
        v, given = self._get(key, default)
        if not given:
            return v
        allowed = ", ".join(repr(c) for c in choices) if choices else "a string"
        if not isinstance(v, str) or (choices is not None and v not in choices):
            raise self.error(key, f"{key} = {_fmt(v)} is not allowed; allowed: {allowed}")
        return v

    def boolean(self, key, default=_REQUIRED) -> bool:
        v, given = self._get(key, default)
        if given and not isinstance(v, bool):
            raise self.error(key, f"{key} = {_fmt(v)} must be true or false")
        return v

    def numbers(
        self,
        key,
        default=_REQUIRED,
        *,
        length: int | None = None,
        scalar_ok: bool = False,
        lo=None,
        lo_open=False,
    ):
        """A number or a list of numbers (each checked against ``lo``); returns a float when a
        scalar is given (``scalar_ok``) and a tuple for a list."""
        v, given = self._get(key, default)
        if not given:
            return v
        shape = f"a list of {length} numbers" if length else "a list of numbers"
        shape = f"a number or {shape}" if scalar_ok else shape
        if _is_number(v) and scalar_ok:
            return self._check_number(key, v, lo, None, lo_open, False)
        if not isinstance(v, list) or (length is not None and len(v) != length) or not v:
            raise self.error(key, f"{key} = {_fmt(v)} must be {shape}")
        return tuple(
            self._check_number(key, x, lo, None, lo_open, False, what=f"entry {i}: ")
            for i, x in enumerate(v)
        )

    def raw(self, key, default=_REQUIRED):
        return self._get(key, default)[0]

    def table(self, key) -> _Section | None:
        if key not in self.allowed:
            self.allowed.append(key)
        if key not in self.data:
            return None
        name = key if self.name == _TOP else f"{self.name}.{key}"
        return _Section(self.data[key], name, self.source)

    def finish(self) -> None:
        unknown = [k for k in self.data if k not in self.allowed]
        if unknown:
            allowed = ", ".join(self.allowed) or "(none)"
            raise ScenarioError(
                f"{self.source}: unknown key '{unknown[0]}' in [{self.name}]; "
                f"allowed keys: {allowed}"
            )


def _freeze(v):
    """Lists -> tuples and tables -> sorted (key, value) tuples, so options are immutable."""
    if isinstance(v, list | tuple):
        return tuple(_freeze(x) for x in v)
    if isinstance(v, dict):
        return tuple(sorted((k, _freeze(x)) for k, x in v.items()))
    return v


def _is_pairs(v) -> bool:
    return bool(v) and all(
        isinstance(x, tuple) and len(x) == 2 and isinstance(x[0], str) for x in v
    )


def _thaw(v):
    """The inverse of :func:`_freeze`: (key, value) tuples -> dicts, other tuples -> lists."""
    if isinstance(v, tuple):
        return {k: _thaw(x) for k, x in v} if _is_pairs(v) else [_thaw(x) for x in v]
    return v


# ----------------------------------------------------------------------------------------------
# the scenario
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ControllerSpec:
    """A controller choice: a :data:`CONTROLLERS` name and its options.

    ``options`` (a mapping or (key, value) pairs) is validated by the entry's parser, completed
    with its defaults and stored frozen (lists as tuples, tables as sorted pairs).
    """

    name: str = "none"
    options: Any = ()

    def __post_init__(self) -> None:
        if self.name not in CONTROLLERS:
            raise ScenarioError(
                f"[controller] name: unknown controller {_fmt(self.name)}; "
                f"allowed: {', '.join(CONTROLLERS)}"
            )
        given = self.options if isinstance(self.options, Mapping) else dict(self.options)
        sec = _Section({k: _thaw(_freeze(v)) for k, v in given.items()}, "controller", "<spec>")
        opts = CONTROLLERS[self.name].parse(sec)
        sec.finish()
        object.__setattr__(self, "options", _freeze(opts))

    def option(self, key: str, default=None):
        return dict(self.options).get(key, default)

    @property
    def as_dict(self) -> dict:
        return dict(self.options)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (see the module docstring for the file format and defaults).

    ``rotor`` is a built-in rotor name or an absolute rotor file path; ``source`` is the
    scenario file (or a label) that error messages name.
    """

    rotor: str
    revolutions: int
    source: str = "<scenario>"
    title: str = ""
    description: str = ""
    flaps: tuple[tuple[float, float], ...] | None = None
    inflow: str = "dynamic"
    flight: FlightCondition = field(default_factory=FlightCondition)
    actuators: str = "servoflap"
    swashplate: Actuator = SWASHPLATE_DEFAULT
    servoflap: Actuator = SERVOFLAP_DEFAULT
    hub: HubDisturbance | None = None
    airload: AirloadDisturbance | None = None
    noise: Noise | None = None
    controller: ControllerSpec = field(default_factory=ControllerSpec)
    steps_per_rev: int = DEFAULT_STEPS_PER_REV
    seed: int = 0

    def __post_init__(self) -> None:
        src = self.source

        def bad(section, key, msg):
            raise ScenarioError(f"{src}: [{section}] {key}: {msg}")

        if not isinstance(self.rotor, str) or not self.rotor:
            bad("rotor", "name", "must be a non-empty string")
        for key, lo in (("revolutions", 1), ("steps_per_rev", 1), ("seed", 0)):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < lo:
                bad(
                    "simulation",
                    key,
                    f"{key} = {v!r} is outside the allowed range: integer >= {lo}",
                )
            object.__setattr__(self, key, int(v))
        if self.actuators not in ACTUATOR_CHOICES:
            bad("actuators", "use", f"{self.actuators!r}; allowed: {', '.join(ACTUATOR_CHOICES)}")
        if self.inflow not in INFLOW_CHOICES:
            bad("rotor", "inflow", f"{self.inflow!r}; allowed: {', '.join(INFLOW_CHOICES)}")
        checks = (
            ("flight", "", self.flight, FlightCondition),
            ("actuators.swashplate", "", self.swashplate, Actuator),
            ("actuators.servoflap", "", self.servoflap, Actuator),
            ("controller", "", self.controller, ControllerSpec),
        )
        for section, key, value, cls in checks:
            if not isinstance(value, cls):
                bad(section, key or "value", f"must be a {cls.__name__}")
        for section, value, cls in (
            ("disturbance.hub", self.hub, HubDisturbance),
            ("disturbance.airload", self.airload, AirloadDisturbance),
            ("noise", self.noise, Noise),
        ):
            if value is not None and not isinstance(value, cls):
                bad(section, "value", f"must be a {cls.__name__} or None")
        if self.flaps is not None:
            object.__setattr__(self, "flaps", tuple(tuple(map(float, f)) for f in self.flaps))

    def with_revolutions(self, revolutions: int) -> Scenario:
        """A copy simulating ``revolutions`` revolutions (validated)."""
        return dataclasses.replace(self, revolutions=revolutions)

    @property
    def label(self) -> str:
        return self.title or Path(self.source).stem


# ----------------------------------------------------------------------------------------------
# controller registry
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Context:
    scenario: Scenario
    plant: Any
    discrete: Any
    T: np.ndarray  # T-matrix of the discretized plant, g per deg

    def error(self, message: str) -> ScenarioError:
        sc = self.scenario
        return ScenarioError(f"{sc.source}: [controller] name = {sc.controller.name!r}: {message}")


@dataclass(frozen=True)
class ControllerEntry:
    """One controller of the registry.

    ``parse(section) -> dict`` reads (and so declares) the options from the ``[controller]``
    table; ``build(context, options)`` returns the controller (``None`` for no control).
    ``module`` names the module it needs (imported lazily), for a clear skip or error.
    """

    description: str
    parse: Callable[[_Section], dict]
    build: Callable[[_Context, dict], Any]
    module: str | None = None
    hhc_family: bool = False


def _parse_none(sec: _Section) -> dict:
    return {}


def _build_none(ctx: _Context, opts: dict):
    return None


def _parse_open_loop(sec: _Section) -> dict:
    v = sec.raw("u_deg")
    if isinstance(v, dict):
        for k, x in v.items():
            if not _is_number(x) or not math.isfinite(x):
                raise sec.error("u_deg", f"entry {k} = {_fmt(x)} is not a finite number")
        return {"u_deg": {k: float(x) for k, x in v.items()}}
    return {"u_deg": sec.numbers("u_deg")}  # a list: checked number by number


def _build_open_loop(ctx: _Context, opts: dict):
    from hhc.harmonics import harmonic_vector_names
    from hhc.simulation import OpenLoopInput

    names = harmonic_vector_names(list(ctx.plant.input_names), ctx.plant.harmonic)
    u = opts["u_deg"]
    if _is_pairs(u):  # a table of named harmonics (frozen)
        table = dict(u)
        unknown = [k for k in table if k not in names]
        if unknown:
            raise ctx.error(f"u_deg has unknown input harmonic '{unknown[0]}'; allowed: {names}")
        vec = np.array([table.get(n, 0.0) for n in names])
    else:
        vec = np.asarray(u, dtype=float)
        if vec.shape != (len(names),):
            raise ctx.error(
                f"u_deg has {vec.size} values; this plant has 2m = {len(names)} harmonic inputs "
                f"({', '.join(names)})"
            )
    return OpenLoopInput(vec)


def _parse_hhc_common(sec: _Section) -> dict:
    return {
        "alpha": sec.number("alpha", 1.0, lo=0.0, hi=1.0, lo_open=True),
        "update_every": sec.integer("update_every", 1, lo=1),
        "settle_revs": sec.integer("settle_revs", 0, lo=0),
        "average": sec.boolean("average", False),
        "wz": sec.numbers("wz", 1.0, scalar_ok=True, lo=0.0, lo_open=True),
        "wu": sec.numbers("wu", 0.0, scalar_ok=True, lo=0.0),
        "wdu": sec.numbers("wdu", 0.0, scalar_ok=True, lo=0.0),
        "model_phase_deg": sec.number("model_phase_deg", 0.0, lo=-180.0, hi=180.0),
    }


def _parse_identified_common(sec: _Section) -> dict:
    out = {
        "probing_deg": sec.number("probing_deg", 0.0, lo=0.0),
        "probing_mode": sec.string("probing_mode", "random", choices=("random", "rotate")),
        "initial_T": sec.string("initial_T", "model", choices=("model", "identity-scaled")),
    }
    scale = sec.number("initial_T_scale", None)
    if scale is not None:
        if scale == 0.0:
            raise sec.error("initial_T_scale", "initial_T_scale must be non-zero")
        out["initial_T_scale"] = scale
    return out


def _parse_hhc(sec: _Section) -> dict:
    return _parse_hhc_common(sec)


def _parse_rls(sec: _Section) -> dict:
    opts = _parse_hhc_common(sec)
    opts.update(
        forgetting=sec.number("forgetting", 0.98, lo=0.0, hi=1.0, lo_open=True),
        p0=sec.number("p0", 1000.0, lo=0.0, lo_open=True),
        model=sec.string("model", "global", choices=("global", "difference")),
    )
    mt = sec.number("max_trace", None, lo=0.0, lo_open=True)
    if mt is not None:
        opts["max_trace"] = mt
    opts.update(_parse_identified_common(sec))
    return opts


def _parse_kalman(sec: _Section) -> dict:
    opts = _parse_hhc_common(sec)
    opts.update(
        q=sec.number("q", 1e-6, lo=0.0),
        r=sec.number("r", 1e-4, lo=0.0, lo_open=True),
        p0=sec.number("p0", 1.0, lo=0.0, lo_open=True),
        model=sec.string("model", "difference", choices=("global", "difference")),
    )
    opts.update(_parse_identified_common(sec))
    return opts


def _parse_allocation(sec: _Section) -> dict:
    opts = _parse_hhc_common(sec)
    opts["constraint"] = sec.string("constraint", "sampled", choices=("sampled", "cone"))
    opts["limit_on"] = sec.string("limit_on", "position", choices=("position", "command"))
    rate = sec.number("rate_limit_deg", None, lo=0.0, lo_open=True)
    if rate is not None:
        opts["rate_limit_deg"] = rate
    n_az = sec.integer("n_azimuth", None, lo=1)
    if n_az is not None:
        opts["n_azimuth"] = n_az
    return opts


def _weights(ctx: _Context, opts: dict):
    from hhc.controllers.hhc import HHCWeights

    w = {}
    for key, name in (("wz", "Wz"), ("wu", "Wu"), ("wdu", "Wdu")):
        v = opts[key]
        w[name] = np.asarray(v, dtype=float) if isinstance(v, tuple) else float(v)
    n_out, n_in = ctx.T.shape
    if n_in > n_out and not (np.any(w["Wu"]) or np.any(w["Wdu"])):
        raise ctx.error(
            f"this plant has more harmonic inputs (2m = {n_in}) than outputs (2p = {n_out}), so "
            "T'Wz T is singular; set wu or wdu > 0 (e.g. wu = 1e-4) to choose among the inputs"
        )
    weights = HHCWeights(**w)
    try:
        weights.matrices(n_out, n_in)
    except ValueError as exc:
        raise ctx.error(
            f"weights wz/wu/wdu: {exc} (wz has 2p = {n_out}, wu and wdu 2m = {n_in})"
        ) from exc
    return weights


def _model_T(ctx: _Context, opts: dict) -> np.ndarray:
    from hhc.controllers.hhc import rotate_phase

    phi = opts.get("model_phase_deg", 0.0)
    return rotate_phase(ctx.T, phi) if phi else ctx.T.copy()


def _initial_T(ctx: _Context, opts: dict) -> np.ndarray:
    T = _model_T(ctx, opts)
    if opts["initial_T"] == "model":
        return T
    scale = opts.get("initial_T_scale")
    if scale is None:
        scale = float(np.sqrt(np.mean(np.linalg.svd(ctx.T, compute_uv=False) ** 2)))
    return scale * np.eye(*T.shape)


def _hhc_kwargs(ctx: _Context, opts: dict) -> dict:
    return {
        "weights": _weights(ctx, opts),
        "alpha": opts["alpha"],
        "update_every": opts["update_every"],
        "settle_revs": opts["settle_revs"],
        "average": opts["average"],
    }


def _probing(ctx: _Context, opts: dict):
    from hhc.controllers.identification import ProbingSignal

    if opts["probing_deg"] <= 0:
        return None
    return ProbingSignal(
        ctx.T.shape[1], opts["probing_deg"], mode=opts["probing_mode"], seed=ctx.scenario.seed
    )


def _build_hhc(ctx: _Context, opts: dict):
    from hhc.controllers.hhc import TMatrixHHC

    return TMatrixHHC(_model_T(ctx, opts), **_hhc_kwargs(ctx, opts))


def _build_rls(ctx: _Context, opts: dict):
    from hhc.controllers.hhc import TMatrixHHC
    from hhc.controllers.identification import RLSIdentifier

    T0 = _initial_T(ctx, opts)
    ident = RLSIdentifier(
        *T0.shape,
        forgetting=opts["forgetting"],
        initial_T=T0,
        p0=opts["p0"],
        model=opts["model"],
        max_trace=opts.get("max_trace"),
    )
    return TMatrixHHC(T0, identifier=ident, probing=_probing(ctx, opts), **_hhc_kwargs(ctx, opts))


def _build_kalman(ctx: _Context, opts: dict):
    from hhc.controllers.hhc import TMatrixHHC
    from hhc.controllers.identification import KalmanTIdentifier

    T0 = _initial_T(ctx, opts)
    ident = KalmanTIdentifier(
        *T0.shape, Q=opts["q"], R=opts["r"], P0=opts["p0"], initial_T=T0, model=opts["model"]
    )
    return TMatrixHHC(T0, identifier=ident, probing=_probing(ctx, opts), **_hhc_kwargs(ctx, opts))


def _build_allocation(ctx: _Context, opts: dict):
    from hhc.controllers.allocation import ActuatorGroup, FlapLimitedAllocator
    from hhc.controllers.hhc import TMatrixHHC

    groups = [
        ActuatorGroup(
            g.name,
            tuple(2 * i + k for i in g.index for k in (0, 1)),
            g.actuator.limit_deg,
            rate_limit_deg=opts.get("rate_limit_deg"),
            trim_deg=tuple(g.actuator.trim_deg),
        )
        for g in ctx.plant.groups
    ]
    kw = _hhc_kwargs(ctx, opts)
    extra = {"n_azimuth": opts["n_azimuth"]} if "n_azimuth" in opts else {}
    n_out, n_in = ctx.T.shape
    Wz, Wu, Wdu = kw["weights"].matrices(n_out, n_in)
    M = np.eye(n_in) if opts["limit_on"] == "command" else _position_response(ctx)
    Mi = np.linalg.inv(M)
    allocator = FlapLimitedAllocator(
        ctx.T.shape,
        groups,
        {"Wz": Wz, "Wu": Mi.T @ Wu @ Mi, "Wdu": Mi.T @ Wdu @ Mi},
        ctx.plant.n_blades,
        ctx.plant.harmonic,
        constraint=opts["constraint"],
        **extra,
    )
    if opts["limit_on"] == "position":
        allocator = _PositionFrameAllocator(allocator, M)
    return TMatrixHHC(_model_T(ctx, opts), allocator=allocator, **kw)


def _position_response(ctx: _Context) -> np.ndarray:
    """Real (2m, 2m) map from the N/rev command harmonics to the N/rev harmonics of the sampled
    actuator positions in steady state: C_pos (zI - Phi)^-1 Gamma at z = e^{j N h} (actuator
    dynamics and zero-order hold), in the T-matrix block form."""
    from hhc.harmonics import tmatrix_from_response

    dp, pl = ctx.discrete, ctx.plant
    zN = np.exp(1j * pl.harmonic * dp.dt)
    n = dp.Phi.shape[0]
    G = pl.C_pos @ np.linalg.solve(zN * np.eye(n) - dp.Phi, dp.Gamma)
    return tmatrix_from_response(G)


class _PositionFrameAllocator:
    """Runs an allocator in actuator-position coordinates v = M u, so that its blade-frame
    limits hold on the deflection the actuators actually reach (their N/rev lag and gain), not
    on the command: solve(z, u, T) = M^-1 inner.solve(z, M u, T M^-1)."""

    def __init__(self, inner, M: np.ndarray) -> None:
        self.inner, self.M, self.Mi = inner, M, np.linalg.inv(M)

    def solve(self, z_meas, u_curr, T):
        dv, status = self.inner.solve(z_meas, self.M @ u_curr, np.asarray(T) @ self.Mi)
        return self.Mi @ np.asarray(dv, dtype=float), status


def _parse_lqg(sec: _Section) -> dict:
    """Keys of ``LQGController(plant, ...)``; absent keys keep the controller's defaults."""
    opts = {}
    for key, positive in (
        ("q_vib", True),
        ("r_u", True),
        ("process_noise", True),
        ("measurement_noise", True),
        ("input_noise", False),
    ):
        v = sec.numbers(key, None, scalar_ok=True, lo=0.0, lo_open=positive)
        if v is not None:
            opts[key] = v
    for key, kw in (
        ("q_state", {"lo": 0.0}),
        ("disturbance_damping", {"lo": 0.0, "hi": 0.1}),
        ("washout_per_rev", {"lo": 0.0}),
    ):
        v = sec.number(key, None, **kw)
        if v is not None:
            opts[key] = v
    harmonic = sec.integer("harmonic", None, lo=1)
    if harmonic is not None:
        opts["harmonic"] = harmonic
    opts["on_unstable"] = sec.string("on_unstable", "raise", choices=("raise", "event"))
    return opts


def _build_lqg(ctx: _Context, opts: dict):
    from hhc.controllers.lqg import LQGController

    kw = {k: (list(v) if isinstance(v, tuple) else v) for k, v in opts.items()}
    controller = LQGController(ctx.plant, **kw)
    controller.discrete(ctx.discrete.dt)  # the sampled-loop check, reported at build time
    return controller


#: Controller registry: ``[controller] name`` -> entry.  A new controller is one entry.
CONTROLLERS: dict[str, ControllerEntry] = {
    "none": ControllerEntry("no control (open-loop baseline)", _parse_none, _build_none),
    "open-loop": ControllerEntry("fixed N/rev command u_deg", _parse_open_loop, _build_open_loop),
    "hhc": ControllerEntry(
        "fixed-gain T-matrix HHC (T of the discretized plant)",
        _parse_hhc,
        _build_hhc,
        "hhc.controllers.hhc",
        True,
    ),
    "hhc-rls": ControllerEntry(
        "T-matrix HHC with recursive-least-squares identification",
        _parse_rls,
        _build_rls,
        "hhc.controllers.identification",
        True,
    ),
    "hhc-kalman": ControllerEntry(
        "T-matrix HHC with Kalman-filter identification",
        _parse_kalman,
        _build_kalman,
        "hhc.controllers.identification",
        True,
    ),
    "allocation": ControllerEntry(
        "T-matrix HHC with flap-limited convex allocation",
        _parse_allocation,
        _build_allocation,
        "hhc.controllers.allocation",
        True,
    ),
    "lqg": ControllerEntry(
        "sampled-data LQG", _parse_lqg, _build_lqg, "hhc.controllers.lqg", False
    ),
}


# ----------------------------------------------------------------------------------------------
# parsing
# ----------------------------------------------------------------------------------------------
def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file (rotor paths are relative to it)."""
    p = Path(path)
    source = str(path)
    try:
        text = p.read_text()
    except FileNotFoundError as exc:
        raise ScenarioError(f"{source}: no such scenario file") from exc
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read the scenario file: {exc.strerror}") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from exc
    return scenario_from_dict(data, source, base_dir=p.resolve().parent)


def _resolve_rotor(sec: _Section, base_dir: Path) -> str:
    name = sec.string("name")
    if name in BUILTIN_ROTORS:
        return name
    path = Path(name)
    if not path.is_absolute():
        path = base_dir / path
    if not path.is_file():
        raise sec.error(
            "name",
            f"unknown rotor {name!r}: not a built-in ({', '.join(BUILTIN_ROTORS)}) and no rotor "
            f"file {path} (paths are relative to the scenario file)",
        )
    return str(path)


def _parse_flaps(sec: _Section):
    v = sec.raw("flaps", None)
    if v is None:
        return None
    ok = (
        isinstance(v, list)
        and v
        and all(isinstance(f, list) and len(f) == 2 and all(_is_number(x) for x in f) for f in v)
    )
    if not ok:
        raise sec.error("flaps", f"flaps = {_fmt(v)} must be a list of [r1, r2] spans (r/R)")
    for r1, r2 in v:
        if not 0.0 <= r1 < r2 <= 1.0:
            raise sec.error(
                "flaps", f"span [{r1}, {r2}] is outside the allowed range 0 <= r1 < r2 <= 1 (r/R)"
            )
    return tuple((float(a), float(b)) for a, b in v)


def _wrap(section: str, source: str, build: Callable[[], Any]):
    """Construct a model object, turning its ValueError into a ScenarioError naming the file."""
    try:
        return build()
    except ScenarioError:
        raise
    except ValueError as exc:
        raise ScenarioError(f"{source}: [{section}] {exc}") from exc


def _parse_actuator(sec: _Section | None, default: Actuator) -> Actuator:
    if sec is None:
        return default
    kw = {
        "bandwidth_per_rev": sec.number(
            "bandwidth_per_rev", default.bandwidth_per_rev, lo=0.0, lo_open=True
        ),
        "damping": sec.number("damping", default.damping, lo=0.0, lo_open=True),
        "limit_deg": sec.number("limit_deg", default.limit_deg, lo=0.0, lo_open=True),
        "trim_deg": sec.numbers("trim_deg", default.trim_deg, length=3),
    }
    sec.finish()
    return _wrap(sec.name, sec.source, lambda: Actuator(**kw))


def _three(v) -> tuple[float, float, float]:
    return (v, v, v) if isinstance(v, float) else tuple(v)


def _parse_harmonic(sec: _Section, amp_key: str, cls):
    kw = {
        "amplitude": sec.numbers(amp_key, length=3, lo=0.0),
        "phase_deg": _three(sec.numbers("phase_deg", 0.0, length=3, scalar_ok=True)),
        "growth_per_rev": sec.number("growth_per_rev", 0.0, lo=-1.0, lo_open=True),
        "phase_rate_deg_per_rev": sec.number("phase_rate_deg_per_rev", 0.0),
        "step_rev": sec.integer("step_rev", None, lo=0),
        "step_scale": sec.number("step_scale", 1.0, lo=0.0),
        "step_phase_deg": sec.number("step_phase_deg", 0.0),
    }
    sec.finish()
    return _wrap(sec.name, sec.source, lambda: cls(**kw))


def scenario_from_dict(
    data: Mapping, source: str = "<scenario>", *, base_dir: str | Path | None = None
) -> Scenario:
    """Validate a scenario given as a dict (the parsed TOML).

    Parameters
    ----------
    data : the scenario tables (see the module docstring).
    source : the file name or label that error messages name.
    base_dir : directory against which a relative rotor path is resolved (default: the
        directory of ``source`` if it is a file, else the working directory).
    """
    if base_dir is None:
        sp = Path(source)
        base_dir = sp.resolve().parent if sp.is_file() else Path.cwd()
    base_dir = Path(base_dir)
    top = _Section(dict(data), _TOP, source)
    title = top.string("title", "")
    description = top.string("description", "")
    sections = {}
    for name in SECTIONS:
        sections[name] = top.table(name)
    unknown = [k for k in top.data if k not in top.allowed]
    if unknown:
        raise ScenarioError(
            f"{source}: unknown section or key '{unknown[0]}' at the top level; allowed: "
            f"title, description, {', '.join(f'[{s}]' for s in SECTIONS)}"
        )
    for name in REQUIRED_SECTIONS:
        if sections[name] is None:
            raise ScenarioError(f"{source}: missing required section [{name}]")

    # [rotor]
    rs = sections["rotor"]
    rotor = _resolve_rotor(rs, base_dir)
    flaps = _parse_flaps(rs)
    inflow = rs.string("inflow", "dynamic", choices=INFLOW_CHOICES)
    rs.finish()

    # [flight]
    flight = FlightCondition()
    fs = sections["flight"]
    if fs is not None:
        kw = {
            "mu": fs.number("mu", 0.0, lo=0.0, hi=1.0),
            "alpha_d_deg": fs.number("alpha_d_deg", None, lo=-90.0, hi=90.0, lo_open=True),
            "ct_sigma": fs.number("ct_sigma", None, lo=0.0, hi=0.3, lo_open=True),
        }
        fs.finish()
        flight = _wrap("flight", source, lambda: FlightCondition(**kw))

    # [actuators]
    use, swash, flap = "servoflap", SWASHPLATE_DEFAULT, SERVOFLAP_DEFAULT
    acs = sections["actuators"]
    if acs is not None:
        use = acs.string("use", "servoflap", choices=ACTUATOR_CHOICES)
        swash = _parse_actuator(acs.table("swashplate"), SWASHPLATE_DEFAULT)
        flap = _parse_actuator(acs.table("servoflap"), SERVOFLAP_DEFAULT)
        acs.finish()

    # [disturbance]
    hub = airload = None
    ds = sections["disturbance"]
    if ds is not None:
        hs, als = ds.table("hub"), ds.table("airload")
        ds.finish()
        if hs is not None:
            hub = _parse_harmonic(hs, "amplitude_g", HubDisturbance)
        if als is not None:
            airload = _parse_harmonic(als, "amplitude_deg", AirloadDisturbance)

    # [simulation]
    ss = sections["simulation"]
    revolutions = ss.integer("revolutions", lo=1)
    steps = ss.integer("steps_per_rev", DEFAULT_STEPS_PER_REV, lo=1)
    seed = ss.integer("seed", 0, lo=0)
    ss.finish()

    # [noise]
    noise = None
    ns = sections["noise"]
    if ns is not None:
        std = _three(ns.numbers("std_g", 0.0, length=3, scalar_ok=True, lo=0.0))
        nseed = ns.integer("seed", seed, lo=0)
        ns.finish()
        noise = _wrap("noise", source, lambda: Noise(std_g=std, seed=nseed))

    # [controller]
    spec = ControllerSpec()
    cs = sections["controller"]
    if cs is not None:
        name = cs.raw("name")
        if name not in CONTROLLERS:
            raise cs.error(
                "name", f"unknown controller {_fmt(name)}; allowed: {', '.join(CONTROLLERS)}"
            )
        opts = CONTROLLERS[name].parse(cs)
        cs.finish()
        spec = ControllerSpec(name, opts)

    return Scenario(
        rotor=rotor,
        revolutions=revolutions,
        source=source,
        title=title,
        description=description,
        flaps=flaps,
        inflow=inflow,
        flight=flight,
        actuators=use,
        swashplate=swash,
        servoflap=flap,
        hub=hub,
        airload=airload,
        noise=noise,
        controller=spec,
        steps_per_rev=steps,
        seed=seed,
    )


# ----------------------------------------------------------------------------------------------
# building and running
# ----------------------------------------------------------------------------------------------
def build(scenario: Scenario):
    """Build the simulation objects of a scenario.

    Returns
    -------
    plant : :class:`hhc.plant.Plant`
    discrete_plant : :class:`hhc.simulation.DiscretePlant` at ``steps_per_rev``
    controller : the controller of ``[controller]`` (``None`` for ``"none"``)
    disturbance : :class:`hhc.simulation.Disturbance`
    noise : :class:`hhc.disturbance.Noise` or ``None``
    """
    from hhc.models import load_rotor
    from hhc.plant import make_plant
    from hhc.simulation import Disturbance, discretize

    if not isinstance(scenario, Scenario):
        raise ScenarioError(f"build needs a Scenario, got {type(scenario).__name__}")
    src = scenario.source
    rotor = _wrap("rotor", src, lambda: load_rotor(scenario.rotor))
    try:
        plant = make_plant(
            rotor,
            scenario.flight,
            actuators=scenario.actuators,
            swashplate=scenario.swashplate,
            servoflap=scenario.servoflap,
            flaps=None if scenario.flaps is None else [list(f) for f in scenario.flaps],
            inflow=scenario.inflow,
        )
    except ValueError as exc:
        raise ScenarioError(
            f"{src}: cannot build the plant from [rotor], [flight] and [actuators]: {exc}"
        ) from exc
    dp = _wrap("simulation", src, lambda: discretize(plant, scenario.steps_per_rev))
    ctx = _Context(scenario, plant, dp, dp.tmatrix())
    entry = CONTROLLERS[scenario.controller.name]
    try:
        controller = entry.build(ctx, scenario.controller.as_dict)
    except ImportError as exc:
        raise ctx.error(f"needs {entry.module}, which cannot be imported: {exc}") from exc
    except ScenarioError:
        raise
    except ValueError as exc:
        raise ctx.error(str(exc)) from exc
    disturbance = Disturbance(hub=scenario.hub, airload=scenario.airload)
    return plant, dp, controller, disturbance, scenario.noise


@dataclass(frozen=True)
class RunResult:
    """A scenario, its simulation and the JSON-ready summary (see :func:`run_scenario`).

    ``controller`` is the controller after the run (its ``history`` and ``events``);
    ``elapsed_s`` the wall time of build + simulation [s].
    """

    scenario: Scenario
    simulation: Any  # hhc.simulation.SimulationResult
    summary: dict
    controller: Any = field(default=None, compare=False, repr=False)
    elapsed_s: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, Scenario):
            raise ScenarioError("RunResult scenario must be a Scenario")
        if not isinstance(self.summary, dict):
            raise ScenarioError("RunResult summary must be a dict")


def _finite_or_none(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _spectral_radius(controller, T) -> float | None:
    f = getattr(controller, "predicted_spectral_radius", None)
    if f is None:
        return None
    try:
        return _finite_or_none(f(T))
    except ValueError:
        return None


def run_scenario(scenario: Scenario, progress: Callable[[str], None] | None = None) -> RunResult:
    """Build and simulate a scenario.

    Parameters
    ----------
    scenario : a validated :class:`Scenario`.
    progress : called with a short message at each stage (e.g. print to stderr), optional.

    Returns
    -------
    RunResult
        ``summary`` holds (JSON types): ``scenario``, ``title``, ``rotor``, ``mu``,
        ``actuators``, ``controller``, ``harmonic``, ``baseline_vibration`` and
        ``final_vibration`` [g] (mean over the last 10 % of the run),
        ``vibration_reduction_percent``, ``peak_actuator_deg`` and ``actuator_limit_deg`` (per
        actuator group, blade frame), ``limit_violations`` (revolutions over the limit, per
        group), ``converged_rev`` (or ``None``), ``revolutions``, ``steps_per_rev``, ``events``
        (count), and for HHC variants ``initial_spectral_radius`` / ``predicted_spectral_radius``
        (``TMatrixHHC.predicted_spectral_radius(T_true)`` of the model before / after the run,
        T_true = the discretized plant's T; ``None`` otherwise) and for the LQG
        ``closed_loop_spectral_radius`` (per sample, the discrete loop with the exact ZOH
        plant; ``None`` otherwise).
    """
    from hhc.simulation import simulate

    def note(msg: str) -> None:
        if progress is not None:
            progress(msg)

    t0 = time.perf_counter()
    note(f"building {scenario.label}: rotor {Path(scenario.rotor).stem}, {scenario.actuators}")
    plant, dp, controller, disturbance, noise = build(scenario)
    T_true = dp.tmatrix()
    family = CONTROLLERS[scenario.controller.name].hhc_family
    rho0 = _spectral_radius(controller, T_true) if family else None
    note(
        f"simulating {scenario.revolutions} revolutions x {dp.steps_per_rev} steps "
        f"(controller {scenario.controller.name})"
    )
    try:
        sim = simulate(
            dp,
            controller,
            revolutions=scenario.revolutions,
            disturbance=disturbance,
            noise=noise,
        )
    except ValueError as exc:
        raise ScenarioError(f"{scenario.source}: simulation failed: {exc}") from exc
    rho = _spectral_radius(controller, T_true) if family else None
    checks = getattr(controller, "discrete_checks", None) or {}
    rho_cl = checks.get(dp.dt, {}).get("spectral_radius") if isinstance(checks, dict) else None
    base = sim.summary()
    summary = {
        "scenario": scenario.source,
        "title": scenario.title,
        "rotor": scenario.rotor if scenario.rotor in BUILTIN_ROTORS else Path(scenario.rotor).stem,
        "mu": scenario.flight.mu,
        "actuators": scenario.actuators,
        "controller": scenario.controller.name,
        "harmonic": plant.harmonic,
        **base,
        "initial_spectral_radius": rho0,
        "predicted_spectral_radius": rho,
        "closed_loop_spectral_radius": rho_cl,
    }
    summary = _jsonable(summary)
    elapsed = time.perf_counter() - t0
    note(f"done in {elapsed:.2f} s")
    return RunResult(scenario, sim, summary, controller=controller, elapsed_s=elapsed)


def _jsonable(v):
    """Plain JSON types: numpy scalars -> Python, non-finite floats -> None."""
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_jsonable(x) for x in v]
    if isinstance(v, bool | np.bool_):
        return bool(v)
    if isinstance(v, int | np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        return _finite_or_none(v)
    return v

"""Scenarios: one description of a closed loop, read from a file, written back, varied.

A scenario names the rotor, the flight condition, the actuators, the disturbance and noise, the
controller and the simulation.  :func:`load_scenario` reads a TOML file (the format:
``docs/scenario-format.md``, generated from :mod:`hhc.studies.schema`), :func:`scenario_from_dict`
validates a dict, :meth:`Scenario.to_dict` / :meth:`Scenario.save` write one back (so that
``hhc run`` reproduces it exactly) and :meth:`Scenario.with_values` varies dotted keys through
the same validation, which is how :func:`hhc.compare` and :func:`hhc.sweep` build their grids.
:func:`build` turns a scenario into the plant, its discretization and the controller (through
the controller registry).

Every error is a :class:`~hhc.errors.ScenarioError` (a ``ValueError``) whose message names the
file, the section and key, and the allowed values.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import functools
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple, cast

from hhc import defaults
from hhc._files import read_toml, write_file
from hhc._toml import dumps as toml_dumps
from hhc.controllers.registry import BuildContext, build_controller, parse_options
from hhc.controllers.registry import entry as controller_entry
from hhc.core.disturbance import AirloadDisturbance, Disturbance, HubDisturbance, Noise
from hhc.core.intersample import min_steps_per_rev
from hhc.core.plant import (
    LOAD_LIMITS,
    SERVOFLAP_DEFAULT,
    SWASHPLATE_DEFAULT,
    Actuator,
    make_plant,
)
from hhc.errors import InputError, RotorInputError, ScenarioError
from hhc.models import BUILTIN_ROTORS, FlightCondition, build_model, load_rotor, rotor_structure
from hhc.models.properties import AERO_MODELS, Aerodynamics
from hhc.options import TOP, Table, format_value
from hhc.options import freeze as _freeze
from hhc.options import thaw as _thaw

from . import schema

__all__ = [
    "Built",
    "ControllerSpec",
    "Scenario",
    "build",
    "default_study",
    "design_of",
    "plant_of",
    "load_scenario",
    "rotor_key",
    "scenario_from_dict",
    "share_step_maps",
    "structure_of",
]


@dataclass(frozen=True)
class ControllerSpec:
    """A controller choice: a registry name and its options.

    Parameters
    ----------
    name : str
        A name of :data:`hhc.controllers.registry.CONTROLLERS`, or a user controller
        ``"package.module:Class"`` (:func:`hhc.controllers.registry.entry`).
    options : mapping or (key, value) pairs
        Validated by the registry entry, completed with its defaults and stored frozen (lists as
        tuples, tables as sorted pairs).
    design : str
        ``[controller] design``: ``"fixed"`` (the options as given) or ``"robust"`` (the run
        chooses ``alpha``, ``wu`` and ``settle_revs`` against a model set,
        :func:`hhc.studies.run.run_scenario`); ``"robust"`` only for the fixed-gain T-matrix
        HHC controllers (:data:`hhc.studies.schema.ROBUST_DESIGN_CONTROLLERS`).
    """

    name: str = "none"
    options: Any = ()
    design: str = "fixed"

    def __post_init__(self) -> None:
        controller_entry(self.name, "<spec>")  # an unknown name raises, naming the allowed
        given = self.options if isinstance(self.options, Mapping) else _thaw(tuple(self.options))
        if not isinstance(given, Mapping):
            given = dict(given)
        table = Table(
            {k: _thaw(_freeze(v)) for k, v in given.items() if v is not None},
            "controller",
            "<spec>",
        )
        opts = parse_options(self.name, table)
        table.finish()
        object.__setattr__(self, "options", _freeze(opts))
        _check_design(self.name, self.design, self.given(), "<spec>")

    def option(self, key: str, default=None):
        """The value of option ``key``.

        Parameters
        ----------
        key : str
            Option key of the controller (``docs/scenario-format.md``).
        default : object, optional
            Returned when the controller has no such option.

        Returns
        -------
        object
            The validated (frozen) value; ``None`` for an absent optional one.
        """
        return dict(self.options).get(key, default)

    @property
    def as_dict(self) -> dict:
        """The options as a dict (frozen values)."""
        return dict(self.options)

    def given(self) -> dict:
        """The options that differ from the entry's defaults (TOML-ready values)."""
        defaults_ = controller_entry(self.name).defaults
        return {k: _thaw(v) for k, v in self.options if v is not None and v != defaults_.get(k)}


#: the options ``design = "robust"`` chooses (a value given for one would be overridden)
ROBUST_DESIGN_KEYS = ("alpha", "wu", "settle_revs")


def _check_design(name: str, design: Any, given: Mapping[str, Any], source: str) -> None:
    """``[controller] design`` checked against the controller and the options given."""
    if design not in schema.CONTROLLER_DESIGNS:
        raise ScenarioError(
            f"{source}: [controller] design: {format_value(design)} is not allowed; allowed: "
            + ", ".join(repr(d) for d in schema.CONTROLLER_DESIGNS)
        )
    if design != "robust":
        return
    if name not in schema.ROBUST_DESIGN_CONTROLLERS:
        raise ScenarioError(
            f"{source}: [controller] design = 'robust' applies to the fixed-gain T-matrix HHC "
            f"controllers ({', '.join(schema.ROBUST_DESIGN_CONTROLLERS)}), not to {name!r}"
            + (
                " (it identifies its model as it runs: its gain is not fixed)"
                if name in ("hhc-rls", "hhc-kalman")
                else ""
            )
            + "; set design = 'fixed' or choose one of those controllers"
        )
    chosen = [k for k in ROBUST_DESIGN_KEYS if k in given]
    if chosen:
        raise ScenarioError(
            f"{source}: [controller] {chosen[0]} = {format_value(given[chosen[0]])} conflicts "
            "with design = 'robust', which chooses alpha, wu and settle_revs itself; remove "
            f"{chosen[0]} or set design = 'fixed'"
        )


# ----------------------------------------------------------------------------------------------
# the scenario
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Scenario:
    """A validated scenario (``docs/scenario-format.md`` for the keys and defaults).

    ``rotor`` is a built-in rotor name or an absolute rotor file path; ``source`` is the
    scenario file (or a label) that error messages name.  Build one with
    :func:`load_scenario`, :func:`scenario_from_dict`, :func:`default_study` or
    :meth:`with_values`.

    Parameters
    ----------
    rotor : str
        Built-in rotor name (``ch47-model``, ``h34``) or an absolute rotor file path
        (``[rotor] name``).
    revolutions : int
        Simulated revolutions, >= 1.
    source : str, optional
        The scenario file (or a label), named by error messages.
    title : str, optional
        One-line title (plots and tables).
    description : str, optional
        Free text.
    flaps : tuple of (float, float), optional
        Servoflap spans r/R replacing the rotor file's (``None``: the file's flaps).
    inflow : str, optional
        Inflow model: ``"dynamic"`` (Pitt-Peters), ``"quasi-static"`` or ``"off"``.
    flight : FlightCondition, optional
        Advance ratio, disk angle (degrees) and blade loading (default hover).
    plant_model : str, optional
        ``[plant] model``: ``"auto"`` (the periodic rotor for mu > 0, the LTI model in hover),
        ``"lti"`` or ``"periodic"``; :attr:`simulated_model` resolves it.
    design_model : str, optional
        ``[plant] design_model``: the model the controllers are designed on, ``"lti"`` or
        ``"periodic"``.
    actuators : str, optional
        The actuator set the controller commands: ``"swashplate"``, ``"servoflap"`` or
        ``"both"``.
    swashplate : Actuator, optional
        Swashplate servo (bandwidth per rev, damping, blade-frame limit and trim in degrees).
    servoflap : Actuator, optional
        Servoflap actuator, likewise.
    hub : HubDisturbance, optional
        Output-additive N/rev hub loads (g units; ``None``: none).
    airload : AirloadDisturbance, optional
        N/rev uniform angle-of-attack airload (degrees; ``None``: none).
    noise : Noise, optional
        Measurement noise on the sampled hub loads (g units; ``None``: none).
    controller : ControllerSpec, optional
        The controller: registry name and options (default ``none``).
    steps_per_rev : int, optional
        Samples per revolution (zero-order-held commands), > 2 (N + 1) when simulated.
    seed : int, optional
        Seed of the noise and the probing signal, >= 0.
    aerodynamics : tuple of (str, object), optional
        ``[aerodynamics]`` keys overriding the rotor file's (sorted pairs; empty: the file's).
    design_aero : str, optional
        ``[aerodynamics] design_model``: the section aerodynamics of the design model
        (``None``: the plant's).

    Raises
    ------
    ScenarioError
        If a field has the wrong type or is out of range (naming the section and key).
    """

    rotor: str
    revolutions: int
    source: str = "<scenario>"
    title: str = ""
    description: str = ""
    flaps: tuple[tuple[float, float], ...] | None = None
    inflow: str = "dynamic"
    flight: FlightCondition = field(default_factory=FlightCondition)
    plant_model: str = "auto"
    design_model: str = "lti"
    actuators: str = "servoflap"
    swashplate: Actuator = SWASHPLATE_DEFAULT
    servoflap: Actuator = SERVOFLAP_DEFAULT
    hub: HubDisturbance | None = None
    airload: AirloadDisturbance | None = None
    noise: Noise | None = None
    controller: ControllerSpec = field(default_factory=ControllerSpec)
    steps_per_rev: int = defaults.STEPS_PER_REV
    seed: int = 0
    aerodynamics: tuple = ()
    design_aero: str | None = None

    def __post_init__(self) -> None:
        src = self.source

        def bad(section, key, msg):
            raise ScenarioError(f"{src}: [{section}] {key}: {msg}")

        if not isinstance(self.rotor, str) or not self.rotor:
            bad("rotor", "name", "must be a non-empty string")
        for key, lo in (("revolutions", 1), ("steps_per_rev", 1), ("seed", 0)):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                bad(
                    "simulation",
                    key,
                    f"{key} = {v!r} is outside the allowed range: integer >= {lo}",
                )
        if self.actuators not in schema.ACTUATOR_CHOICES:
            bad(
                "actuators",
                "use",
                f"{self.actuators!r}; allowed: {', '.join(schema.ACTUATOR_CHOICES)}",
            )
        if self.plant_model not in schema.PLANT_MODELS:
            bad(
                "plant", "model", f"{self.plant_model!r}; allowed: {', '.join(schema.PLANT_MODELS)}"
            )
        if self.design_model not in schema.DESIGN_MODELS:
            bad(
                "plant",
                "design_model",
                f"{self.design_model!r}; allowed: {', '.join(schema.DESIGN_MODELS)}",
            )
        if self.design_model == "periodic" and self.controller.name == "lqg":
            bad(
                "plant",
                "design_model",
                "'periodic' applies to the T-matrix controllers; the LQG is designed on the LTI "
                "model (set design_model = 'lti')",
            )
        if self.inflow not in schema.INFLOW_CHOICES:
            bad("rotor", "inflow", f"{self.inflow!r}; allowed: {', '.join(schema.INFLOW_CHOICES)}")
        checks = (
            ("flight", self.flight, FlightCondition),
            ("actuators.swashplate", self.swashplate, Actuator),
            ("actuators.servoflap", self.servoflap, Actuator),
            ("controller", self.controller, ControllerSpec),
        )
        for section, value, cls in checks:
            if not isinstance(value, cls):
                bad(section, "value", f"must be a {cls.__name__}")
        optional: tuple[tuple[str, Any, type], ...] = (
            ("disturbance.hub", self.hub, HubDisturbance),
            ("disturbance.airload", self.airload, AirloadDisturbance),
            ("noise", self.noise, Noise),
        )
        for section, item, kind in optional:
            if item is not None and not isinstance(item, kind):
                bad(section, "value", f"must be a {kind.__name__} or None")
        for key in LOAD_LIMITS:  # the servoflap load limits
            v = getattr(self.servoflap, key)
            if v is not None and self.actuators == "swashplate":
                bad(
                    "actuators.servoflap",
                    key,
                    f"{key} = {v!r} limits the servoflap, but actuators.use = 'swashplate' has "
                    "none: remove the key or use 'servoflap' or 'both'",
                )
            hover = self.flight.mu == 0.0 and self.inflow != "quasi-static"
            if v is not None and key == "hinge_moment_limit_Nm" and not hover:
                bad(
                    "actuators.servoflap",
                    key,
                    f"{key} = {v!r} needs hover with dynamic inflow or none (flight.mu = "
                    f"{self.flight.mu:g}, rotor.inflow = {self.inflow!r}): the hinge moment's "
                    "N/rev transfer functions are those of the hover rotor",
                )
            if v is not None and self.controller.name != "allocation":
                bad(
                    "actuators.servoflap",
                    key,
                    f"{key} = {v!r} is held by the 'allocation' controller only (controller "
                    f"{self.controller.name!r} would ignore it): set [controller] name = "
                    "'allocation' or remove the key",
                )
        if self.flaps is not None:
            object.__setattr__(self, "flaps", tuple(tuple(map(float, f)) for f in self.flaps))
        aero = dict(self.aerodynamics)
        _wrap("aerodynamics", src, lambda: Aerodynamics().replace(**aero))
        object.__setattr__(self, "aerodynamics", tuple(sorted(aero.items())))
        if self.design_aero is not None and self.design_aero not in AERO_MODELS:
            bad(
                "aerodynamics",
                "design_model",
                f"{self.design_aero!r}; allowed: {', '.join(AERO_MODELS)}",
            )

    @property
    def label(self) -> str:
        """The title, or the file's stem."""
        return self.title or Path(self.source).stem

    @property
    def simulated_model(self) -> str:
        """The plant simulated, ``"lti"`` or ``"periodic"`` (``[plant] model``; ``"auto"`` is
        the periodic rotor in forward flight and the LTI model in hover, where they agree)."""
        if self.plant_model == "auto":
            return "periodic" if self.flight.mu > 0 else "lti"
        return self.plant_model

    # -- writing and varying -------------------------------------------------------------------
    def to_dict(self, *, complete: bool = False) -> dict:
        """The scenario as TOML tables (what :func:`scenario_from_dict` reads back).

        Parameters
        ----------
        complete : bool
            Write every key, defaults included (a file that reproduces the run even if a later
            version changes a default); otherwise only what differs from the defaults.

        Returns
        -------
        dict
        """

        def put(table: dict, options, values: Mapping):
            for opt in options:
                v = values.get(opt.key)
                if v is None:
                    continue
                if complete or v != opt.default:
                    table[opt.key] = _thaw(_freeze(v))
            return table

        fl = self.flight
        out: dict[str, Any] = put(
            {}, schema.TOP_OPTIONS, {"title": self.title, "description": self.description}
        )
        out["rotor"] = put(
            {"name": self.rotor},
            schema.ROTOR_OPTIONS[1:],
            {"flaps": self.flaps, "inflow": self.inflow},
        )
        flight = put(
            {},
            schema.FLIGHT_OPTIONS,
            {"mu": fl.mu, "alpha_d_deg": fl.alpha_d_deg, "ct_sigma": fl.ct_sigma},
        )
        if flight:
            out["flight"] = flight
        aero = put(
            {},
            schema.AERODYNAMICS_OPTIONS,
            dict(self.aerodynamics) | {"design_model": self.design_aero},
        )
        if aero:
            out["aerodynamics"] = aero
        plant = put(
            {},
            schema.PLANT_OPTIONS,
            {"model": self.plant_model, "design_model": self.design_model},
        )
        if plant:
            out["plant"] = plant
        act = put({}, schema.ACTUATOR_OPTIONS, {"use": self.actuators})
        for name, a, opts in (
            ("swashplate", self.swashplate, schema.SWASHPLATE_OPTIONS),
            ("servoflap", self.servoflap, schema.SERVOFLAP_OPTIONS),
        ):
            t = put({}, opts, dataclasses.asdict(a))
            if t:
                act[name] = t
        if act:
            out["actuators"] = act
        dist = {}
        for name, d, key, opts in (
            ("hub", self.hub, "amplitude_g", schema.HUB_OPTIONS),
            ("airload", self.airload, "amplitude_deg", schema.AIRLOAD_OPTIONS),
        ):
            if d is not None:
                values = dataclasses.asdict(d)
                values[key] = values.pop("amplitude")
                ph = values["phase_deg"]
                values["phase_deg"] = ph[0] if len(set(ph)) == 1 else ph
                dist[name] = put({key: list(values[key])}, opts[1:], values)
        if dist:
            out["disturbance"] = dist
        if self.noise is not None:
            std = self.noise.std_g
            noise = {"std_g": std[0] if len(set(std)) == 1 else list(std)}
            if complete or self.noise.seed != self.seed:
                noise["seed"] = self.noise.seed
            out["noise"] = noise
        ctl = dict(self.controller.as_dict) if complete else self.controller.given()
        if self.controller.name != "none" or complete:
            design = self.controller.design
            out["controller"] = (
                {"name": self.controller.name}
                | ({"design": design} if complete or design != "fixed" else {})
                | {k: _thaw(v) for k, v in ctl.items() if v is not None}
            )
        out["simulation"] = put(
            {"revolutions": self.revolutions},
            schema.SIMULATION_OPTIONS[1:],
            {"steps_per_rev": self.steps_per_rev, "seed": self.seed},
        )
        return out

    def to_toml(self, *, complete: bool = True) -> str:
        """The scenario as a TOML file (every key by default, see :meth:`to_dict`).

        Parameters
        ----------
        complete : bool
            Write every key, defaults included.

        Returns
        -------
        str
        """
        return toml_dumps(self.to_dict(complete=complete))

    def save(self, path: str | Path, *, complete: bool = True) -> Path:
        """Write :meth:`to_toml` to ``path``; ``hhc run path`` reproduces this scenario.

        Parameters
        ----------
        path : str or Path
            Destination file.
        complete : bool
            Write every key, defaults included.

        Returns
        -------
        Path
        """
        return write_file(path, self.to_toml(complete=complete))

    def with_values(self, values: Mapping[str, Any], *, source: str | None = None) -> Scenario:
        """A copy with dotted keys changed, validated like a file.

        Keys name a section and key (``"flight.mu"``, ``"controller.alpha"``,
        ``"actuators.servoflap.limit_deg"``, ``"disturbance.hub.amplitude_g"``) or a top-level
        key (``"title"``).  A value of ``None`` removes the key (its default applies).  Changing
        ``controller.name`` drops the options the new controller does not declare.

        Parameters
        ----------
        values : mapping
            Dotted key -> TOML value.
        source : str, optional
            Label for messages (default: this scenario's source).

        Returns
        -------
        Scenario
        """
        d = self.to_dict()
        old_name = self.controller.name
        for key, value in values.items():
            if not isinstance(key, str) or not key:
                raise ScenarioError(f"{self.source}: scenario keys are dotted strings; got {key!r}")
            parts = key.split(".")
            node = d
            for p in parts[:-1]:
                node = node.setdefault(p, {})
                if not isinstance(node, dict):
                    raise ScenarioError(f"{self.source}: {key}: {p!r} is not a table")
            if value is None:
                node.pop(parts[-1], None)
            else:
                node[parts[-1]] = _thaw(_freeze(value))
        ctl = d.get("controller")
        if ctl is not None and ctl.get("name", "none") != old_name:
            name = ctl.get("name", "none")
            try:
                declared = {o.key for o in controller_entry(name, self.source).options}
            except ScenarioError:
                declared = None  # an unknown name: scenario_from_dict reports it
            if declared is not None:
                explicit = {k.split(".", 1)[1] for k in values if k.startswith("controller.")}
                keep = declared | {"name"}
                if name in schema.ROBUST_DESIGN_CONTROLLERS:
                    keep.add("design")  # the other controllers have only 'fixed'
                d["controller"] = {k: v for k, v in ctl.items() if k in keep or k in explicit}
        return scenario_from_dict(d, self.source if source is None else source)


# ----------------------------------------------------------------------------------------------
# reading
# ----------------------------------------------------------------------------------------------
def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file (rotor paths are relative to it).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    Scenario
    """
    p = Path(path)
    source = str(path)
    data = read_toml(p, "scenario file", error=ScenarioError)
    return scenario_from_dict(data, source, base_dir=p.resolve().parent)


def _resolve_rotor(name: str, sec: Table, base_dir: Path) -> str:
    if name in BUILTIN_ROTORS:
        return name
    path = Path(name)
    if not path.is_absolute():
        path = base_dir / path
    if not path.exists():
        raise sec.error(
            "name",
            f"unknown rotor {name!r}: not a built-in ({', '.join(BUILTIN_ROTORS)}) and no rotor "
            f"file {path} (paths are relative to the scenario file)",
        )
    if not path.is_file():
        raise sec.error(
            "name", f"rotor {name!r}: {path} is not a regular file; give a rotor TOML file"
        )
    return str(path.resolve())


#: the largest growth of a disturbance over a run: (1 + growth_per_rev)^revolutions
_MAX_GROWTH = 1e3


@functools.lru_cache(maxsize=32)
def _rotor_props(rotor: str, stamp):
    return load_rotor(rotor)


def _check_against_rotor(rotor: str, rs: Table, flaps) -> int:
    """What the rotor decides, checked before any model is built: the rotor file itself and
    the servoflap spans on it.  Returns the blade count (the steps check needs it)."""
    try:
        props = _rotor_props(*rotor_key(rotor))
        if flaps is not None:
            props.with_servoflaps(flaps)
    except RotorInputError as exc:
        raise rs.error("flaps" if flaps is not None else "name", str(exc)) from exc
    return int(props.blades)


def _check_steps(
    N: int,
    sim: dict,
    ss: Table,
    controller: str,
    limited: bool,
    use: str,
    swash: Actuator,
    flap: Actuator,
) -> None:
    """The steps per revolution against what the scenario's controller and actuators need:
    every run resolves the blade's (N + 1)/rev content (``> 2 (N + 1)``); a limit-aware
    controller also needs each used servo's hold ripple below 1
    (:func:`hhc.core.intersample.min_steps_per_rev`).  The message names the real minimum."""
    steps = sim["steps_per_rev"]
    base = 2 * (N + 1) + 1
    why = (
        f"the {N}-bladed rotor's blade sees up to {N + 1}/rev, so it must be > 2 (N + 1) = "
        f"{base - 1}"
    )
    need = base
    if limited:
        servos = {"swashplate": swash, "servoflap": flap}
        used = tuple(servos) if use == "both" else (use,)
        per = {
            k: min_steps_per_rev(servos[k].bandwidth_per_rev, servos[k].damping, N) for k in used
        }
        worst = max(per, key=lambda k: per[k])
        if per[worst] > need:
            need = per[worst]
            a = servos[worst]
            why += (
                f", and controller {controller!r} bounds the blade between samples, which needs "
                f"the {worst} servo's hold ripple ({a.bandwidth_per_rev:g}/rev, damping "
                f"{a.damping:g}) below 1"
            )
    if steps < need:
        raise ss.error(
            "steps_per_rev",
            f"steps_per_rev = {steps} is too few: {why}; use steps_per_rev >= {need}",
        )


def _check_growth(dist, revolutions: int, sec: Table) -> None:
    g = dist.growth_per_rev
    if g > 0 and revolutions * math.log1p(g) > math.log(_MAX_GROWTH):
        factor = math.exp(min(revolutions * math.log1p(g), 700.0))
        raise sec.error(
            "growth_per_rev",
            f"growth_per_rev = {g:g} makes the disturbance grow by a factor (1 + {g:g})^"
            f"{revolutions} = {factor:.3g} over the run (at most {_MAX_GROWTH:g}: the linear "
            "model stands for small perturbations); it is the relative growth per revolution, "
            "0.01 for 1 %/rev",
        )


def _wrap(section: str, source: str, make):
    """Construct a model object, turning its input error into a ScenarioError naming the file."""
    try:
        return make()
    except ScenarioError:
        raise
    except InputError as exc:
        raise ScenarioError(f"{source}: [{section}] {exc}") from exc


def _read_section(sec: Table | None, options) -> dict:
    """The values of a section, which has no other key (the defaults if it is absent)."""
    if sec is None:
        return {o.key: o.default for o in options}
    values = sec.read_all(options)
    sec.finish()
    return values


def _actuator(sec: Table | None, options) -> Actuator:
    values = _read_section(sec, options)
    name = sec.name if sec is not None else "actuators"
    source = sec.source if sec is not None else ""
    return _wrap(name, source, lambda: Actuator(**values))


def _harmonic(sec: Table, options, amp_key: str, cls):
    values = sec.read_all(options)
    sec.finish()
    values["amplitude"] = values.pop(amp_key)
    return _wrap(sec.name, sec.source, lambda: cls(**values))


def scenario_from_dict(
    data: Mapping, source: str = "<scenario>", *, base_dir: str | Path | None = None
) -> Scenario:
    """Validate a scenario given as a dict (the parsed TOML).

    Parameters
    ----------
    data : mapping
        The scenario tables (``docs/scenario-format.md``).
    source : str
        The file name or label that error messages name.
    base_dir : str or Path, optional
        Directory against which a relative rotor path is resolved (default: the directory of
        ``source`` if it is a file, else the working directory).

    Returns
    -------
    Scenario
    """
    if base_dir is None:
        sp = Path(source)
        base_dir = sp.resolve().parent if sp.is_file() else Path.cwd()
    base_dir = Path(base_dir)
    if not isinstance(data, Mapping):
        raise ScenarioError(
            f"{source}: a scenario is a table of sections; got {format_value(data)}"
        )
    top = Table(dict(data), TOP, source)
    head = top.read_all(schema.TOP_OPTIONS)
    sections = {name: top.table(name) for name in schema.SECTIONS}
    unknown = [k for k in top.data if k not in top.allowed]
    if unknown:
        raise ScenarioError(
            f"{source}: unknown section or key '{unknown[0]}' at the top level; allowed: "
            f"title, description, {', '.join(f'[{s}]' for s in schema.SECTIONS)}"
        )
    for name, (_, _, required, _) in schema.SECTIONS.items():
        if required and sections[name] is None:
            raise ScenarioError(f"{source}: missing required section [{name}]")

    rs = cast(Table, sections["rotor"])  # a required section: present (checked above)
    rotor_v = rs.read_all(schema.ROTOR_OPTIONS)
    rotor = _resolve_rotor(rotor_v["name"], rs, base_dir)
    rs.finish()

    fv = _read_section(sections["flight"], schema.FLIGHT_OPTIONS)
    flight = _wrap("flight", source, lambda: FlightCondition(**fv))

    aero_v: dict = {}
    aes = sections["aerodynamics"]
    if aes is not None:
        aero_v = {
            k: v for k, v in aes.read_all(schema.AERODYNAMICS_OPTIONS).items() if v is not None
        }
        aes.finish()
    design_aero = aero_v.pop("design_model", None)

    pv = _read_section(sections["plant"], schema.PLANT_OPTIONS)

    use, swash, flap = "servoflap", SWASHPLATE_DEFAULT, SERVOFLAP_DEFAULT
    acs = sections["actuators"]
    if acs is not None:
        use = acs.read_all(schema.ACTUATOR_OPTIONS)["use"]
        swash = _actuator(acs.table("swashplate"), schema.SWASHPLATE_OPTIONS)
        flap = _actuator(acs.table("servoflap"), schema.SERVOFLAP_OPTIONS)
        acs.finish()

    hub = airload = None
    hs = als = None
    ds = sections["disturbance"]
    if ds is not None:
        hs, als = ds.table("hub"), ds.table("airload")
        ds.finish()
        if hs is not None:
            hub = _harmonic(hs, schema.HUB_OPTIONS, "amplitude_g", HubDisturbance)
        if als is not None:
            airload = _harmonic(als, schema.AIRLOAD_OPTIONS, "amplitude_deg", AirloadDisturbance)

    ss = cast(Table, sections["simulation"])  # required, as [rotor]
    sim = ss.read_all(schema.SIMULATION_OPTIONS)
    ss.finish()

    blades = _check_against_rotor(rotor, rs, rotor_v["flaps"])
    for sec, dist in ((hs, hub), (als, airload)):
        if dist is not None and sec is not None:
            _check_growth(dist, sim["revolutions"], sec)

    noise = None
    ns = sections["noise"]
    if ns is not None:
        nv = ns.read_all(schema.NOISE_OPTIONS)
        ns.finish()
        seed = sim["seed"] if nv["seed"] is None else nv["seed"]
        noise = _wrap("noise", source, lambda: Noise(std_g=nv["std_g"], seed=seed))

    spec = ControllerSpec()
    ctl = None
    cs = sections["controller"]
    if cs is not None:
        name = cs.read(schema.CONTROLLER_OPTIONS[0])
        design = cs.read(schema.CONTROLLER_OPTIONS[1])
        ctl = controller_entry(name, source, base_dir=base_dir)  # imports a user controller
        opts = parse_options(name, cs)
        cs.finish()
        spec = ControllerSpec(name, opts)
        _check_design(name, design, spec.given(), source)
        spec = dataclasses.replace(spec, design=design)
    ctl = controller_entry(spec.name) if ctl is None else ctl
    _check_steps(blades, sim, ss, spec.name, ctl.respects_limits, use, swash, flap)

    return Scenario(
        rotor=rotor,
        revolutions=sim["revolutions"],
        source=source,
        title=head["title"],
        description=head["description"],
        flaps=rotor_v["flaps"],
        inflow=rotor_v["inflow"],
        flight=flight,
        plant_model=pv["model"],
        design_model=pv["design_model"],
        actuators=use,
        swashplate=swash,
        servoflap=flap,
        hub=hub,
        airload=airload,
        noise=noise,
        controller=spec,
        steps_per_rev=sim["steps_per_rev"],
        seed=sim["seed"],
        aerodynamics=tuple(sorted(aero_v.items())),
        design_aero=design_aero,
    )


def default_study() -> Scenario:
    """The default study of ``hhc compare``, ``hhc demo`` and ``hhc sweep`` (:mod:`hhc.defaults`).

    The model CH-47 at the study advance ratio, servoflap, the default N/rev hub disturbance,
    the clipped fixed-gain HHC, the study's revolutions.

    Returns
    -------
    Scenario
    """
    return scenario_from_dict(
        {
            "title": "default study",
            "rotor": {"name": defaults.STUDY_ROTOR},
            "flight": {"mu": defaults.STUDY_MU},
            "actuators": {"use": "servoflap"},
            "disturbance": {
                "hub": {
                    "amplitude_g": list(defaults.HUB_DISTURBANCE_G),
                    "phase_deg": list(defaults.HUB_DISTURBANCE_PHASE_DEG),
                }
            },
            "controller": {"name": "hhc-clipped"},
            "simulation": {"revolutions": defaults.STUDY_REVOLUTIONS},
        },
        "default study",
    )


# ----------------------------------------------------------------------------------------------
# building
# ----------------------------------------------------------------------------------------------
class Built(NamedTuple):
    """What :func:`build` returns: the simulation objects of a scenario."""

    plant: Any
    discrete: Any
    controller: Any
    disturbance: Any
    noise: Any


def rotor_key(rotor: str) -> tuple:
    """The cache key of a scenario's rotor: its name, and for a rotor file the file's
    modification time and size (an edited file is read again).

    Parameters
    ----------
    rotor : str
        A built-in rotor name or a rotor file path.

    Returns
    -------
    tuple

    Raises
    ------
    OSError
        If the rotor file cannot be read.
    """
    if rotor in BUILTIN_ROTORS:
        return (rotor, None)
    st = Path(rotor).stat()
    return (rotor, (st.st_mtime_ns, st.st_size))


@functools.lru_cache(maxsize=16)
def structure_of(key: tuple):
    """The rotor structure (blade modes and integrals) of a :func:`rotor_key`, built once per
    process and rotor (a sweep's workers build it before their first case).

    Parameters
    ----------
    key : tuple
        From :func:`rotor_key`.

    Returns
    -------
    hhc.models.RotorStructure
    """
    return rotor_structure(load_rotor(key[0]))


@functools.lru_cache(maxsize=64)
def _rotor_model(rotor_key, flight, flaps, inflow, aero=()):
    """The LTI rotor model, shared by the plants of every actuator set (``aero``: the
    scenario's ``[aerodynamics]`` overrides as sorted pairs)."""
    flaps = None if flaps is None else [list(f) for f in flaps]
    st = structure_of(rotor_key).with_aerodynamics(**dict(aero))
    return build_model(st, flight, flaps=flaps, inflow=inflow)


#: whether the periodic plants of one rotor and flight condition share their flap-independent
#: step maps (:func:`share_step_maps`)
_SHARE_STEP_MAPS: contextvars.ContextVar[bool] = contextvars.ContextVar(
    "share_step_maps", default=False
)


@contextlib.contextmanager
def share_step_maps(enabled: bool = True) -> Iterator[None]:
    """Within the block, the periodic plants of one rotor, flight condition, inflow model,
    swashplate servo and step count share the part of their step maps that does not depend on
    the servoflap (:func:`hhc.core.discrete.shared_block`): what a sweep over flap spans uses.

    The shared part is taken from the plant with the rotor file's own flaps (built first, its
    maps its own full integration), so a case's maps depend neither on the order of the cases
    nor on which worker runs them; they equal the unshared maps to round-off, and the plants
    built inside the block are cached apart from those built outside it.

    Parameters
    ----------
    enabled : bool
        ``False`` turns the sharing off inside the block.
    """
    token = _SHARE_STEP_MAPS.set(bool(enabled))
    try:
        yield
    finally:
        _SHARE_STEP_MAPS.reset(token)


@functools.lru_cache(maxsize=64)
def _discrete_plant(
    rotor_key,
    flight,
    flaps,
    inflow,
    actuators,
    swashplate,
    servoflap,
    steps,
    model,
    share=False,
    aero=(),
):
    """The plant (LTI or periodic) and its discretization, shared by the scenarios that agree
    on them (a sweep or a comparison builds each once).

    Every actuator set of one rotor and flight condition shares the rotor model, and a plant
    with one actuator set and its discretization are cut out of those with both
    (:mod:`hhc.core.subsets`; the cut equals the set's own discretization to round-off): the
    periodic rotor is integrated once for all actuator sets, and the maps do not depend on
    which set was asked for first."""
    # the discretization and the periodic rotor are imported by the first build (~1 s): reading
    # and validating a scenario (``hhc init``, the format reference) does not need them
    from hhc.core.discrete import discretize, shared_block
    from hhc.core.periodic import PeriodicPlant

    if actuators != "both":
        from hhc.core.subsets import actuator_subset, subset_plant

        full, full_dp = _discrete_plant(
            rotor_key,
            flight,
            flaps,
            inflow,
            "both",
            swashplate,
            servoflap,
            steps,
            model,
            share,
            aero,
        )
        plant = subset_plant(full, actuators)
        return plant, actuator_subset(full_dp, plant)
    rotor = _rotor_model(rotor_key, flight, flaps, inflow, aero)
    plant = make_plant(rotor, actuators="both", swashplate=swashplate, servoflap=servoflap)
    if model != "periodic":
        return plant, discretize(plant, steps)
    plant = PeriodicPlant.of(plant)
    block = shared_block(plant) if share and flaps is not None else None
    if block is not None:
        # every flap span of this rotor, flight condition and swashplate servo shares the
        # rotor's and the swashplate's part of the step maps, taken from the plant with the
        # rotor file's flaps (built first: the same in every process and case order)
        layout = (tuple(block.states), tuple(block.inputs))
        block = _shared_block(rotor_key, flight, inflow, swashplate, servoflap, steps, layout, aero)
    return plant, discretize(plant, steps, shared=block)


@functools.lru_cache(maxsize=4)  # ~10 MB each; a sweep runs one family after the other
def _shared_block(rotor_key, flight, inflow, swashplate, servoflap, steps, layout, aero=()):
    """The flap-independent block of the periodic plants' step maps of one rotor, flight
    condition, inflow model, swashplate servo and step count
    (:func:`hhc.core.discrete.shared_block`), seeded by the plant with the rotor file's flaps
    and kept for every flap span a sweep asks for; None if that plant's layout differs."""
    from hhc.core.discrete import discretize, shared_block
    from hhc.core.periodic import PeriodicPlant
    from hhc.models.ltp import SharedBlock

    rotor = _rotor_model(rotor_key, flight, None, inflow, aero)
    lti = make_plant(rotor, actuators="both", swashplate=swashplate, servoflap=servoflap)
    canonical = PeriodicPlant.of(lti)
    block = shared_block(canonical)
    if block is None or (tuple(block.states), tuple(block.inputs)) != layout:
        return None
    block = SharedBlock(*layout)
    discretize(canonical, steps, shared=block)  # its own full maps; they seed the block
    block.seeding = False
    return block


def _plant(scenario: Scenario, model: str, aero: tuple | None = None):
    src = scenario.source
    aero = scenario.aerodynamics if aero is None else aero
    key = _wrap("rotor", src, lambda: rotor_key(scenario.rotor))
    try:
        return _discrete_plant(
            key,
            scenario.flight,
            scenario.flaps,
            scenario.inflow,
            scenario.actuators,
            scenario.swashplate,
            scenario.servoflap,
            scenario.steps_per_rev,
            model,
            _SHARE_STEP_MAPS.get(),
            aero,
        )
    except InputError as exc:
        raise ScenarioError(
            f"{src}: cannot build the plant from [rotor], [flight], [aerodynamics], [plant], "
            f"[actuators] and [simulation]: {exc}"
        ) from exc


def plant_of(scenario: Scenario):
    """The (cached) simulated plant and its discretization (``[plant] model``).

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    plant, discrete : hhc.core.plant.Plant or hhc.core.periodic.PeriodicPlant, DiscretePlant
    """
    return _plant(scenario, scenario.simulated_model)


def design_of(scenario: Scenario):
    """The (cached) plant the controllers are designed on (``[plant] design_model``).

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    plant : hhc.core.plant.Plant
        The LTI plant (actuators, limits, signal names; the LQG's design model).
    discrete : hhc.core.discrete.DiscretePlant
        The discretized design model, whose T-matrix and position map the T-matrix
        controllers use (the periodic plant's with ``design_model = "periodic"``).
    """
    aero = None
    if scenario.design_aero is not None:  # [aerodynamics] design_model
        aero = tuple(
            sorted((dict(scenario.aerodynamics) | {"model": scenario.design_aero}).items())
        )
    lti, dl = _plant(scenario, "lti", aero)
    if scenario.design_model == "periodic":
        return lti, _plant(scenario, "periodic", aero)[1]
    return lti, dl


def build(scenario: Scenario) -> Built:
    """Build the simulation objects of a scenario.

    Parameters
    ----------
    scenario : Scenario
        The scenario.

    Returns
    -------
    Built
        ``(plant, discrete, controller, disturbance, noise)``: the simulated plant
        (``[plant] model``), its discretization at ``steps_per_rev``, the controller (designed
        on ``[plant] design_model``) of ``[controller]`` (``None`` for ``"none"``), the
        :class:`~hhc.core.disturbance.Disturbance` and the noise (or ``None``).
    """

    if not isinstance(scenario, Scenario):
        raise ScenarioError(f"build needs a Scenario, got {type(scenario).__name__}")
    plant, dp = plant_of(scenario)
    design, dd = design_of(scenario)
    ctx = BuildContext(
        design, dd, dd.tmatrix(), scenario.seed, scenario.source, scenario.controller.name
    )
    controller = build_controller(scenario.controller.name, scenario.controller.as_dict, ctx)
    disturbance = Disturbance(hub=scenario.hub, airload=scenario.airload)
    return Built(plant, dp, controller, disturbance, scenario.noise)

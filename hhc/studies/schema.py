"""The scenario option schema: every key of a scenario file, declared once.

Each section is a tuple of :class:`hhc.options.Option` (kind, range, default, unit, doc).
:mod:`hhc.studies.scenario` validates files with it, the command line takes its defaults from
it (and from :mod:`hhc.defaults`, which it quotes), and :func:`reference_markdown` generates
the format reference ``docs/scenario-format.md`` (a test checks that the file is current;
regenerate it with ``make schema-doc``).  The
``[controller]`` keys come from the controller registry (:mod:`hhc.controllers.registry`).
"""

from __future__ import annotations

from hhc import defaults
from hhc.models.inflow import FLIGHT_OPTIONS
from hhc.models.properties import AERO_MODELS
from hhc.models.properties import AERODYNAMICS_OPTIONS as _ROTOR_AERODYNAMICS
from hhc.options import REQUIRED, Option
from hhc.options import reference_markdown as format_reference

__all__ = [
    "ACTUATOR_OPTIONS",
    "AERODYNAMICS_OPTIONS",
    "CONTROLLER_OPTIONS",
    "AIRLOAD_OPTIONS",
    "FLIGHT_OPTIONS",
    "PLANT_OPTIONS",
    "HUB_OPTIONS",
    "NOISE_OPTIONS",
    "ROTOR_OPTIONS",
    "SECTIONS",
    "SIMULATION_OPTIONS",
    "TOP_OPTIONS",
    "reference_markdown",
]

INFLOW_CHOICES = ("dynamic", "quasi-static", "off")
PLANT_MODELS = ("auto", "lti", "periodic")
DESIGN_MODELS = ("lti", "periodic")
ACTUATOR_CHOICES = ("swashplate", "servoflap", "both")
#: ``[controller] design``: the options as given, or chosen by the run against a model set
CONTROLLER_DESIGNS = ("fixed", "robust")
#: the fixed-gain T-matrix HHC controllers ``design = "robust"`` applies to (the identified
#: ones, hhc-rls and hhc-kalman, change their model as they run)
ROBUST_DESIGN_CONTROLLERS = ("hhc", "hhc-clipped", "allocation")

TOP_OPTIONS = (
    Option("title", "str", "", "a one-line title (plots and tables)"),
    Option("description", "str", "", "free text"),
)

ROTOR_OPTIONS = (
    Option(
        "name", "str", REQUIRED,
        "a built-in rotor (ch47-model, ch47-model-complete, h34) or the path of a rotor TOML "
        "file, relative to the scenario file",
    ),
    Option(
        "flaps", "spans", None, "servoflap spans [[r1, r2], ...] replacing the rotor file's",
        unit="r/R", default_doc="the rotor file's flaps",
    ),
    Option(
        "inflow", "str", "dynamic",
        "inflow model: Pitt-Peters dynamic inflow, quasi-static, or none",
        choices=INFLOW_CHOICES,
    ),
)  # fmt: skip

PLANT_OPTIONS = (
    Option(
        "model",
        "str",
        "auto",
        "the plant simulated: the blade-by-blade periodic rotor (the truth) or the thesis's LTI "
        "(constant-coefficient MBC) model",
        choices=PLANT_MODELS,
        default_doc="'auto': periodic for mu > 0, lti in hover (identical there)",
    ),
    Option(
        "design_model",
        "str",
        "lti",
        "the model the controllers are designed on (T-matrix and position map; the LQG is "
        "always designed on the LTI model)",
        choices=DESIGN_MODELS,
    ),
)

#: ``[aerodynamics]``: the rotor file's ``[aerodynamics]`` keys, each overriding the file's
#: value, and the aerodynamic model the controllers are designed on
AERODYNAMICS_OPTIONS = tuple(
    Option(
        o.key, o.kind, None, o.doc, choices=o.choices,
        default_doc=f"the rotor file's [aerodynamics] {o.key} (its default: {o.default_text()})",
    )
    for o in _ROTOR_AERODYNAMICS
) + (
    Option(
        "design_model", "str", None,
        "the section aerodynamics of the model the controllers are designed on (a design "
        "on one aerodynamic model run on the other); the LTI design model then has it",
        choices=AERO_MODELS, default_doc="the plant's (model above)",
    ),
)  # fmt: skip

ACTUATOR_OPTIONS = (
    Option(
        "use",
        "str",
        "servoflap",
        "the actuator set the controller commands",
        choices=ACTUATOR_CHOICES,
    ),
)


def actuator_options(bandwidth: float, damping: float, limit: float) -> tuple[Option, ...]:
    """The keys of ``[actuators.swashplate]`` / ``[actuators.servoflap]`` with their defaults."""
    return (
        Option(
            "bandwidth_per_rev", "float", bandwidth, "natural frequency of the second-order servo",
            unit="per rev", lo=0.0, lo_open=True,
        ),
        Option("damping", "float", damping, "damping ratio of the servo", lo=0.0, lo_open=True),
        Option(
            "limit_deg", "float", limit, "blade-frame deflection limit +-limit (trim included)",
            unit="deg", lo=0.0, lo_open=True,
        ),
        Option(
            "trim_deg", "floats", (0.0, 0.0, 0.0),
            "steady part (x_0, x_c, x_s) added to the blade deflection when limits are checked",
            unit="deg", length=3,
        ),
    )  # fmt: skip


SWASHPLATE_OPTIONS = actuator_options(
    defaults.SWASHPLATE_BANDWIDTH_PER_REV,
    defaults.SWASHPLATE_DAMPING,
    defaults.SWASHPLATE_LIMIT_DEG,
)
SERVOFLAP_OPTIONS = actuator_options(
    defaults.SERVOFLAP_BANDWIDTH_PER_REV, defaults.SERVOFLAP_DAMPING, defaults.SERVOFLAP_LIMIT_DEG
) + (
    Option(
        "hinge_moment_limit_Nm", "float", None,
        "hinge-moment limit +-limit per blade at every azimuth of the steady N/rev motion "
        "(aerodynamic + inertial + centrifugal, the actuators' trims included; the servo's "
        "acceleration ripple between samples is not bounded), held by the 'allocation' "
        "controller and the capacity; hover only",
        unit="N m", lo=0.0, lo_open=True, default_doc="no limit",
    ),
    Option(
        "flap_rate_limit_deg_s", "float", None,
        "flap-rate limit +-limit per blade at every instant (the servo's rate between "
        "samples included), held by the 'allocation' controller and the capacity",
        unit="deg/s", lo=0.0, lo_open=True, default_doc="no limit",
    ),
)  # fmt: skip


def _harmonic_options(amp_key: str, amp_doc: str, unit: str, amp_hi: float) -> tuple[Option, ...]:
    return (
        Option(amp_key, "floats", REQUIRED, amp_doc, unit=unit, length=3, lo=0.0, hi=amp_hi),
        Option("phase_deg", "three", 0.0, "phases (one for all three or three)", unit="deg"),
        Option(
            "growth_per_rev", "float", 0.0, "relative amplitude growth per revolution",
            lo=-1.0, lo_open=True,
        ),
        Option("phase_rate_deg_per_rev", "float", 0.0, "phase drift", unit="deg/rev"),
        Option(
            "step_rev", "int", None, "revolution of a step change", unit="rev", lo=0,
            default_doc="no step",
        ),
        Option(
            "step_scale", "float", 1.0,
            "amplitude factor of the step (at most 100: the amplitude bound's hundredfold)",
            lo=0.0, hi=100.0,
        ),
        Option("step_phase_deg", "float", 0.0, "phase change of the step", unit="deg"),
    )  # fmt: skip


#: the largest N/rev disturbance and noise [g]: 10 times the steady thrust (1 g = C_T0) is beyond
#: any rotor's vibratory loads (a few percent to tens of percent); 1e300 overflowed the run
MAX_HUB_G = 10.0
#: the largest N/rev angle-of-attack amplitude [deg]: past stall (about 12 deg) the model's
#: linear aerodynamics mean nothing; 30 deg is well beyond it
MAX_AIRLOAD_DEG = 30.0
HUB_OPTIONS = _harmonic_options(
    "amplitude_g",
    "N/rev hub-load amplitudes (CT, CM, CL): CT in C_T0, CM and CL in e C_T0; at most 10 g "
    "(ten times the steady thrust, beyond any rotor)",
    "g",
    MAX_HUB_G,
)
AIRLOAD_OPTIONS = _harmonic_options(
    "amplitude_deg",
    "N/rev uniform angle-of-attack amplitudes (alpha_0, alpha_c, alpha_s); at most 30 deg "
    "(past stall, about 12 deg, the linear aerodynamics mean nothing)",
    "deg",
    MAX_AIRLOAD_DEG,
)

NOISE_OPTIONS = (
    Option(
        "std_g", "three", 0.0,
        "white measurement noise std of CT, CM, CL (one or three); at most 10 g, as the "
        "disturbance",
        unit="g", lo=0.0, hi=MAX_HUB_G,
    ),
    Option("seed", "int", None, "noise seed", lo=0, default_doc="[simulation] seed"),
)  # fmt: skip

SIMULATION_OPTIONS = (
    Option("revolutions", "int", REQUIRED, "simulated revolutions", unit="rev", lo=1),
    Option(
        "steps_per_rev", "int", defaults.STEPS_PER_REV,
        "samples per revolution (zero-order-held commands); > 2 (N + 1), and for a "
        "limit-aware controller each used servo's hold ripple < 1 (10 for the default "
        "10/rev servoflap)", lo=1,
    ),
    Option("seed", "int", 0, "seed of the noise and the probing signal", lo=0),
)  # fmt: skip

CONTROLLER_OPTIONS = (
    Option("name", "str", "none", "a registered controller (below)"),
    Option(
        "design", "str", "fixed",
        # the grid and set of hhc.analysis.uncertainty.ROBUST_* (a test checks the text)
        "'fixed': alpha, wu and settle_revs as given; 'robust': the run chooses, of the grid "
        "alpha 0.1-0.6 x relative wu 0-1 x settle_revs 0-1, the design with the smallest "
        "control weight, then the fastest, that the certificate proves to converge over "
        "[controller.uncertainty] (if none is declared, per-element phase +-20 deg x gain "
        "0.9-1.1) around the simulated plant's T, and keeps the defaults, noting it, where "
        "none is (the summary's robust_design and robust_design_note); for hhc, hhc-clipped "
        "and allocation",
        choices=CONTROLLER_DESIGNS,
    ),
)  # fmt: skip

#: section -> (options, sub-tables {name: options}, required, description)
SECTIONS: dict[str, tuple[tuple[Option, ...], dict[str, tuple[Option, ...]], bool, str]] = {
    "rotor": (ROTOR_OPTIONS, {}, True, "the rotor model"),
    "flight": (FLIGHT_OPTIONS, {}, False, "the flight condition"),
    "plant": (
        PLANT_OPTIONS,
        {},
        False,
        "which rotor model is simulated and which the controllers are designed on",
    ),
    "aerodynamics": (
        AERODYNAMICS_OPTIONS,
        {},
        False,
        "the rotor model's section aerodynamics and inflow forcing (issue 22, "
        "docs/unsteady-aerodynamics.md), overriding the rotor file's [aerodynamics] "
        "(in the LTI model and in the periodic rotor alike)",
    ),
    "actuators": (
        ACTUATOR_OPTIONS,
        {"swashplate": SWASHPLATE_OPTIONS, "servoflap": SERVOFLAP_OPTIONS},
        False,
        "the actuators and their blade-frame limits (a table of an unused actuator is "
        "validated and ignored)",
    ),
    "disturbance": (
        (),
        {"hub": HUB_OPTIONS, "airload": AIRLOAD_OPTIONS},
        False,
        "N/rev disturbances (default none): output-additive hub loads and/or a uniform "
        "angle-of-attack airload that reaches the hub through the rotor",
    ),
    "noise": (
        NOISE_OPTIONS,
        {},
        False,
        "measurement noise on the sampled hub loads (default none)",
    ),
    "controller": (
        CONTROLLER_OPTIONS,
        {},
        False,
        "the controller; its other keys depend on the name",
    ),
    "simulation": (SIMULATION_OPTIONS, {}, True, "the simulation"),
}


def reference_markdown() -> str:
    """The scenario-format reference (the content of ``docs/scenario-format.md``)."""
    from hhc.controllers.registry import CONTROLLERS, UNCERTAINTY_OPTIONS

    sections: list[tuple[str, str, tuple[Option, ...]]] = [("## Top level", "", TOP_OPTIONS)]
    for name, (opts, subs, required, doc) in SECTIONS.items():
        heading = f"## [{name}]{' (required)' if required else ''}"
        sections.append((heading, doc[0].upper() + doc[1:] + ".", opts))
        sections += [(f"### [{name}.{sub}]", "", sub_opts) for sub, sub_opts in subs.items()]
    sections.append(("## Controllers", "", ()))
    for e in CONTROLLERS.values():
        sections.append((f"### `{e.name}`", e.description + ".", e.options))
    sections.append((
        "### [controller.uncertainty]",
        "A declared set of controller models around the simulated plant's T-matrix (the T-matrix "
        "HHC controllers: `hhc`, `hhc-clipped`, `hhc-rls`, `hhc-kalman`, `allocation`). `hhc "
        "run` reports `worst_radius_found` (a model of the set attains it), "
        "`guaranteed_radius` (valid for every model of the set) and "
        "`guaranteed_phase_tolerance_deg`, with notes where convergence is not guaranteed "
        "(naming `design = \"robust\"` where a design of its grid is certified); `hhc margins "
        "SCENARIO` bounds it for each actuator set. `[controller] design = \"robust\"` "
        "chooses the design against this set (per-element phase +-20 deg x gain 0.9-1.1 if "
        "none is declared).",
        UNCERTAINTY_OPTIONS,
    ))  # fmt: skip
    sections.append((
        "### User controllers: `package.module:Class`",
        "A subclass of `hhc.controllers.base.HarmonicController` or `SampledController`, "
        "imported on first use from the Python path or from a `module.py` (or package) beside "
        "the scenario file. Its keys are the class's `options` (a tuple of "
        "`hhc.options.Option`), validated like a built-in controller's; it builds itself in "
        "`from_context(context, options)`. `examples/user_controller.py` and "
        "`examples/pycontrol_design.py` are two.",
        (),
    ))  # fmt: skip
    return format_reference(
        "Scenario file format",
        "hhc/studies/schema.py",
        "A scenario is a TOML file describing one closed loop: rotor, flight condition, "
        "actuators, disturbance, noise, controller and simulation. `hhc run FILE` simulates "
        "it; `hhc compare` and `hhc sweep` are grids of scenarios (`hhc compare "
        "--save-scenarios DIR` writes them). Every key is optional unless marked required. "
        "Unknown keys and sections are rejected, naming the key, the section and the file. "
        "Angles are degrees, frequencies per rev, hub loads in g units (CT in C_T0 = sigma "
        "C_T/sigma, CM and CL in e C_T0).",
        sections,
    )

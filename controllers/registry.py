"""The controller registry: one name, one controller, everywhere.

Each :class:`ControllerEntry` declares its options (:class:`hhc.options.Option`: kind, range,
default, unit, doc) and a builder that turns validated options and a :class:`BuildContext`
(the plant the controller is designed on, its discretization and T-matrix) into the
controller.  Scenario files (``[controller] name = ...``), :func:`hhc.compare`,
:func:`hhc.sweep`, ``hhc demo`` and the command line all build controllers through
:func:`build_controller`, so a name means the same controller in each of them.

Registered controllers
----------------------
* ``none``: no control (the open-loop baseline)
* ``open-loop``: a fixed N/rev command ``u_deg``
* ``hhc``: fixed-gain T-matrix HHC, no limit handling
* ``hhc-clipped``: fixed-gain T-matrix HHC whose command is scaled down until its steady blade
  deflection fits the limit (a group over its limit held at it, the others re-optimised), or
  replaced by the cost's minimiser with the groups' blade amplitudes bounded where that costs
  less
* ``hhc-rls``: T-matrix HHC identified online by recursive least squares, with probing and
  (by default) the clipping of ``hhc-clipped`` minus the probe's margin
* ``hhc-kalman``: the same with a Kalman-filter identifier (Johnson 1982)
* ``allocation``: T-matrix HHC whose update is the convex flap-limited allocation
* ``lqg``: sampled-data LQG with an N/rev internal model

The four that respect the limits (``hhc-clipped``, ``hhc-rls``, ``hhc-kalman``,
``allocation``) hold them at every instant, not only in the steady N/rev harmonics: their
limiters bound the steady blade deflection between samples too (the groups' hold ripple), and a
:class:`~hhc.controllers.limiters.TransitionGovernor` shortens any update whose transient
(servo overshoot, the step between the old and the new command) could cross a limit.

User controllers
----------------
A scenario can also name its own controller class, ``[controller] name =
"package.module:Class"``: a subclass of :class:`hhc.controllers.base.HarmonicController` or
:class:`~hhc.controllers.base.SampledController` that declares its options in the class
attribute ``options`` (a tuple of :class:`hhc.options.Option`) and builds itself in the class
method ``from_context(context, options)`` (default ``cls(**options)``).  :func:`entry` imports
the module on first use (from the Python path, or a ``module.py`` / package beside the
scenario file) and makes a :class:`ControllerEntry` of the class, so its options are validated,
documented and defaulted like a built-in's and every study runs it by that name.

The T-matrix HHC variants share the options of :data:`HHC_OPTIONS`.  Their default timing and
relaxation (update every revolution, no settling, alpha = 0.5, no control weight on a square T)
is the robust design of :mod:`hhc.analysis.loop_design`: the exact sampled-data loop converges
for every uniform phase error of the model within +-40 deg and gain error within x0.9-1.1 on
both built-in rotors at mu = 0 to 0.3 (alpha = 1 diverges at +40 deg, x0.9).  The model T is the
discretized design plant's (``discretize(plant, K).tmatrix()``, what the sampled-data loop
realizes), optionally rotated by ``model_phase_deg`` and scaled by ``model_gain`` to study model
error.  Heavy dependencies (cvxpy, python-control) are imported by the builders that need them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import inspect
import math
import re
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hhc import defaults
from hhc.conventions import harmonic_vector_names
from hhc.errors import DesignError, HHCError, InputError, RunError, ScenarioError
from hhc.options import REQUIRED, Option, Table, did_you_mean, format_value, thaw

from .base import HarmonicController, OpenLoopInput, SampledController
from .identification import KalmanTIdentifier, ProbingSignal, RLSIdentifier
from .limiters import (
    ClippedHHCAllocator,
    TransitionGovernor,
    actuator_groups,
    group_envelopes,
    probe_margin,
)
from .tmatrix import HHCDesign, automatic_wu, rotate_phase

__all__ = [
    "CONTROLLERS",
    "HHC_OPTIONS",
    "BuildContext",
    "ControllerEntry",
    "UserController",
    "build_controller",
    "controller_names",
    "entry",
    "is_user_controller",
    "parse_options",
]


@dataclass(frozen=True)
class BuildContext:
    """What a builder designs on.

    Parameters
    ----------
    plant : hhc.core.plant.Plant
        The design plant (actuators, limits, groups).
    discrete : hhc.core.discrete.DiscretePlant
        Its discretization at the simulation's steps per revolution.
    T : numpy.ndarray
        Its sampled-data N/rev T-matrix, g per degree (the controllers' model).
    seed : int
        Seed for random signals (probing).
    source : str
        File or label for messages.
    name : str
        The controller's registry name, for messages.
    """

    plant: Any
    discrete: Any
    T: np.ndarray
    seed: int = 0
    source: str = "<scenario>"
    name: str = ""

    def error(self, message: str) -> ScenarioError:
        """An error naming the source and the controller.

        Parameters
        ----------
        message : str
            What is wrong and what to do.

        Returns
        -------
        ScenarioError
            ``"<source>: [controller] name = '<name>': <message>"``, for the caller to raise.
        """
        return ScenarioError(f"{self.source}: [controller] name = {self.name!r}: {message}")

    def position_map(self) -> np.ndarray:
        """The design plant's steady N/rev actuator-position map (2m, 2m): computed once per
        context (a builder asks for it for the governor and for the limiters), a copy each."""
        kept = self.__dict__.get("_position_map")
        if kept is None:
            kept = self.__dict__["_position_map"] = self.discrete.position_map()
        return kept.copy()


@dataclass(frozen=True)
class ControllerEntry:
    """One registered controller.

    Parameters
    ----------
    name : str
        Registry name.
    description : str
        One line.
    options : tuple of Option
        Declared options (``[controller]`` keys besides ``name``).
    build : callable
        ``build(context, options) -> controller`` (``None`` for no control).
    hhc_family : bool
        A T-matrix HHC (reports a loop spectral radius).
    respects_limits : bool
        Claims to keep the actuators within their limits (checked by the contract test).
    module : str, optional
        Module the builder imports (for a clear error when it cannot be imported).
    imports : tuple of str, optional
        Other modules the builder imports on first use (e.g. python-control): a sweep's worker
        imports them once, before its first case.
    """

    name: str
    description: str
    options: tuple[Option, ...]
    build: Callable[[BuildContext, dict], Any]
    hhc_family: bool = False
    respects_limits: bool = False
    module: str | None = None
    imports: tuple[str, ...] = ()

    def option(self, key: str) -> Option:
        """The declared option ``key``.

        Parameters
        ----------
        key : str
            Option key (a ``[controller]`` key).

        Returns
        -------
        Option

        Raises
        ------
        ScenarioError
            If the controller has no such option.
        """
        for o in self.options:
            if o.key == key:
                return o
        raise ScenarioError(f"controller {self.name!r} has no option {key!r}")

    @property
    def defaults(self) -> dict[str, Any]:
        """Defaults of the options (``None`` for absent/automatic ones)."""
        return {o.key: o.default for o in self.options if o.default is not REQUIRED}


# ----------------------------------------------------------------------------------------------
# options
# ----------------------------------------------------------------------------------------------
#: ``[controller] model_error`` choices: no drawn error, one factor for all of T, one per element
MODEL_ERRORS = ("none", "uniform", "per-element")
#: ``[controller.uncertainty] kind`` choices (:mod:`hhc.analysis.uncertainty` has the sets)
UNCERTAINTY_KINDS = ("uniform", "per-element", "norm")


def _gain_interval(v, fail):
    if not v[0] <= v[1]:
        raise fail(f"gain interval [{v[0]:g}, {v[1]:g}] must have g1 <= g2")
    return v


def _nested(v, depth: int) -> bool:
    """A rectangular nested list of numbers ``depth`` levels deep."""
    if depth == 0:
        return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    if not isinstance(v, list | tuple) or not v:
        return False
    if depth > 1 and len({len(x) if isinstance(x, list | tuple) else -1 for x in v}) != 1:
        return False
    return all(_nested(x, depth - 1) for x in v)


def _flat(v) -> list[float]:
    return [float(x) for y in v for x in _flat(y)] if isinstance(v, list | tuple) else [float(v)]


def _tupled(v):
    return tuple(_tupled(x) for x in v) if isinstance(v, list | tuple) else float(v)


def _set_phase(v, fail):
    if not (_nested(v, 0) or _nested(v, 2)):
        raise fail(
            f"phase_deg = {format_value(v)} must be a number or (per-element) one per element "
            "of T, p rows of m numbers [deg]"
        )
    bad = [x for x in _flat(v) if not 0.0 <= x < 180.0]
    if bad:
        raise fail(f"phase_deg = {bad[0]:g} is outside the allowed range [0, 180) deg")
    return _tupled(v)


def _set_gain(v, fail):
    if _nested(v, 1) and len(v) == 2:
        pairs = [v]
    elif _nested(v, 3):
        pairs = [pair for row in v for pair in row]
    else:
        raise fail(
            f"gain = {format_value(v)} must be a pair [g1, g2] or (per-element) one pair per "
            "element of T, p rows of m pairs"
        )
    for pair in pairs:
        if len(pair) != 2 or not 0.0 < pair[0] <= pair[1]:
            raise fail(f"gain = {format_value(pair)} must be a pair [g1, g2] with 0 < g1 <= g2")
    return _tupled(v)


#: the keys of ``[controller.uncertainty]``, a declared set of controller models
UNCERTAINTY_OPTIONS = (
    Option(
        "kind", "str", REQUIRED,
        "'uniform': T_hat = g e^(j phi) T for all of T; 'per-element': each complex element "
        "T_ij times its own g_ij e^(j phi_ij); 'norm': T = T_hat (I + Delta), ||Delta||_2 <= "
        "delta",
        choices=UNCERTAINTY_KINDS,
    ),
    Option(
        "phase_deg", "raw", None,
        "phase bound +-phase_deg (uniform, per-element): a number, or for per-element one per "
        "element as p rows (outputs) of m numbers (inputs)",
        unit="deg", check=_set_phase, default_doc="0",
    ),
    Option(
        "gain", "raw", None,
        "gain interval [g1, g2] (uniform, per-element), 0 < g1 <= g2, or for per-element one "
        "pair per element as p rows of m pairs",
        check=_set_gain, default_doc="[1, 1]",
    ),
    Option(
        "delta", "float", None, "bound of ||Delta||_2 (norm; required there)",
        lo=0.0, hi=1.0, lo_open=True, hi_open=True, default_doc="none",
    ),
)  # fmt: skip


def _uncertainty_table(v, fail):
    """``[controller.uncertainty]`` read against :data:`UNCERTAINTY_OPTIONS` (a dict)."""
    if isinstance(v, tuple) and all(isinstance(x, tuple) and len(x) == 2 for x in v):
        v = thaw(v)  # frozen by a ControllerSpec
    try:
        table = Table(v, "controller.uncertainty", "")
        out = table.read_all(UNCERTAINTY_OPTIONS)
        table.finish()
    except InputError as exc:
        raise fail(str(exc)) from exc
    given = [k for k in ("phase_deg", "gain", "delta") if out[k] is not None]
    if out["kind"] == "norm":
        if out["delta"] is None:
            raise fail("kind = 'norm' needs delta, the bound of ||Delta||_2 in (0, 1)")
        extra = [k for k in given if k != "delta"]
    else:
        if not given or given == ["delta"]:
            raise fail(f"kind = {out['kind']!r} needs phase_deg and/or gain")
        extra = [k for k in given if k == "delta"]
        if out["kind"] == "uniform":  # one phase and one gain pair for the whole T
            if isinstance(out["phase_deg"], tuple):
                extra.append("phase_deg per element")
            if out["gain"] is not None and isinstance(out["gain"][0], tuple):
                extra.append("gain per element")
    if extra:
        raise fail(f"{extra[0]} does not apply to kind = {out['kind']!r}")
    return {k: x for k, x in out.items() if x is not None}


def _hhc_options(**overrides) -> tuple[Option, ...]:
    """The options every T-matrix HHC variant has: the fields of :class:`HHCDesign`, with the
    defaults of :data:`hhc.defaults.HHC_DESIGN` and per-variant overrides."""
    d = defaults.HHC_DESIGN | overrides
    return (
        Option(
            "alpha", "float", d["alpha"], "relaxation: u <- u + alpha du* at each update",
            lo=0.0, hi=1.0, lo_open=True,
        ),
        Option(
            "update_every", "int", d["update_every"], "minimum revolutions between updates",
            unit="rev", lo=1,
        ),
        Option(
            "settle_revs", "int", d["settle_revs"],
            "revolutions discarded after each command change (the rotor settles)",
            unit="rev", lo=0,
        ),
        Option(
            "average", "bool", d["average"],
            "measure the mean of the settled revolutions since the last change",
        ),
        Option(
            "wz", "float_or_floats", d["wz"], "output weight Wz (scalar or 2p diagonal)",
            unit="1/g^2", lo=0.0, lo_open=True,
        ),
        Option(
            "wu", "float_or_floats", None, "control weight Wu (scalar or 2m diagonal)",
            unit="1/deg^2", lo=0.0,
            default_doc="auto: 0 when T has full column rank, else 1e-4 x mean eig(T'Wz T)",
        ),
        Option(
            "wdu", "float_or_floats", d["wdu"], "control-rate weight Wdu (scalar or 2m diagonal)",
            unit="1/deg^2", lo=0.0,
        ),
        Option(
            "model_phase_deg", "float", 0.0,
            "rotate every 2x2 block of the controller's model T by this phase (model error)",
            unit="deg", lo=-180.0, hi=180.0,
        ),
        Option(
            "model_gain", "float", 1.0,
            "scale the controller's model T by this factor (model error)", lo=0.0, lo_open=True,
        ),
        Option(
            "model_error", "str", "none",
            "start from one model drawn at random (seeded) from a set around the (rotated, "
            "scaled) model T; 'per-element' multiplies each complex element of T by its own "
            "g e^(j phi), 'uniform' the whole T by one",
            choices=MODEL_ERRORS,
        ),
        Option(
            "model_error_phase_deg", "float", 0.0,
            "phase bound of the drawn model error: each phi uniform in +-this",
            unit="deg", lo=0.0, hi=180.0, hi_open=True,
        ),
        Option(
            "model_error_gain", "floats", (1.0, 1.0),
            "gain interval [g1, g2] of the drawn model error: each g uniform in it",
            lo=0.0, lo_open=True, length=2, check=_gain_interval,
        ),
        Option(
            "model_error_seed", "int", None, "seed of the drawn model error", lo=0,
            default_doc="[simulation] seed",
        ),
        Option(
            "uncertainty", "raw", None,
            "a declared set of controller models, the table [controller.uncertainty] (its keys: "
            "docs/scenario-format.md); the run reports the worst loop radius found over it, a "
            "guaranteed bound and the guaranteed phase tolerance",
            check=_uncertainty_table, default_doc="none",
        ),
    )  # fmt: skip


HHC_OPTIONS = _hhc_options()


def _identified_options(**overrides) -> tuple[Option, ...]:
    d = {"probing_deg": 0.0, "clip": True} | overrides
    return (
        Option(
            "probing_deg", "float", d["probing_deg"],
            "probing amplitude added to every command entry", unit="deg", lo=0.0,
        ),
        Option(
            "probing_mode", "str", "random", "probing sequence", choices=("random", "rotate"),
        ),
        Option(
            "initial_T", "str", "model",
            "initial estimate: the model T, or s I (no phase knowledge)",
            choices=("model", "identity-scaled"),
        ),
        Option(
            "initial_T_scale", "float", None, "s of initial_T = 'identity-scaled'",
            unit="g/deg", lo=0.0, lo_open=True,
            default_doc="the RMS singular value of the model T",
        ),
        Option(
            "clip", "bool", d["clip"],
            "scale the command to the blade limits (reserving the probe's margin)",
        ),
    )  # fmt: skip


def _u_deg(v, fail):
    if isinstance(v, dict):
        for k, x in v.items():
            if not isinstance(x, int | float) or isinstance(x, bool) or not math.isfinite(x):
                raise fail(f"entry {k} = {format_value(x)} is not a finite number")
        return tuple(sorted((str(k), float(x)) for k, x in v.items()))
    ok = (
        isinstance(v, list | tuple)
        and v
        and all(
            isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) for x in v
        )
    )
    if not ok:
        raise fail(f"u_deg = {format_value(v)} must be a list of numbers or a table of them")
    return tuple(float(x) for x in v)


def _lqg_options() -> tuple[Option, ...]:
    d = defaults.LQG_DESIGN

    def weight(key, doc, unit, positive=True):
        return Option(key, "float_or_floats", d[key], doc, unit=unit, lo=0.0, lo_open=positive)

    return (
        weight("q_vib", "weight of the N/rev filter states, per output", ""),
        weight("r_u", "command weight, per input", "1/deg^2"),
        weight("process_noise", "disturbance-oscillator noise intensity, per output", "g^2/rad"),
        weight("measurement_noise", "measurement noise intensity, per output", "g^2 rad"),
        weight("input_noise", "fictitious input noise intensity, per input", "deg^2 rad", False),
        Option("q_state", "float", d["q_state"], "weight of the plant states", lo=0.0),
        Option("disturbance_damping", "float", d["disturbance_damping"],
               "damping ratio of the N/rev disturbance and internal models", lo=0.0, hi=0.1),
        Option("washout_per_rev", "float", d["washout_per_rev"],
               "DC washout corner (0: none)", unit="per rev", lo=0.0),
        Option("harmonic", "int", d["harmonic"], "internal-model harmonic", unit="per rev",
               lo=1, default_doc="the plant's N"),
        Option("on_unstable", "str", "raise",
               "an unstable sampled closed loop raises, or is recorded as an event",
               choices=("raise", "event")),
    )  # fmt: skip


# ----------------------------------------------------------------------------------------------
# builders
# ----------------------------------------------------------------------------------------------
def _build_none(ctx: BuildContext, opts: dict):
    return None


def _build_open_loop(ctx: BuildContext, opts: dict):
    names = harmonic_vector_names(list(ctx.plant.input_names), ctx.plant.harmonic)
    u = opts["u_deg"]
    if u and isinstance(u[0], tuple):  # a table of named harmonics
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


def _design(ctx: BuildContext, opts: dict) -> HHCDesign:
    """The :class:`HHCDesign` of the options (absolute weights; ``wu`` absent: the automatic
    rule :func:`~hhc.controllers.tmatrix.automatic_wu`)."""

    def value(v):
        return np.asarray(v, dtype=float) if isinstance(v, tuple) else float(v)

    n_out, n_in = ctx.T.shape
    wz, wdu = value(opts["wz"]), value(opts["wdu"])
    try:
        wu = automatic_wu(ctx.T, wz) if opts["wu"] is None else value(opts["wu"])
        if n_in > n_out and not (np.any(wu) or np.any(wdu)):
            raise ctx.error(
                f"this plant has more harmonic inputs (2m = {n_in}) than outputs (2p = {n_out}), "
                "so T'Wz T is singular; set wu or wdu > 0 (e.g. wu = 1e-4) to choose among the "
                "inputs"
            )
        timing = {k: opts[k] for k in ("alpha", "settle_revs", "update_every", "average")}
        design = HHCDesign(**timing, wz=wz, wu=wu, wdu=wdu, relative=False)
        design.weights(ctx.T).matrices(n_out, n_in)
    except ScenarioError:
        raise
    except ValueError as exc:
        raise ctx.error(
            f"weights wz/wu/wdu: {exc} (wz has 2p = {n_out}, wu and wdu 2m = {n_in})"
        ) from exc
    return design


def _model_T(ctx: BuildContext, opts: dict) -> np.ndarray:
    T = ctx.T if not opts["model_phase_deg"] else rotate_phase(ctx.T, opts["model_phase_deg"])
    return _drawn_model(ctx, opts, opts["model_gain"] * T)


def _drawn_model(ctx: BuildContext, opts: dict, T: np.ndarray) -> np.ndarray:
    """``T`` with the ``model_error`` drawn from its set: element ``(i, j)`` (the 2 x 2 block of
    output harmonic ``i`` and input harmonic ``j``) times ``g e^{j phi}`` as a right factor
    ``[[g cos phi, g sin phi], [-g sin phi, g cos phi]]`` (the rotation of ``rotate_phase``),
    ``phi`` uniform in +-phase, ``g`` uniform in [g1, g2]: the draw of
    :meth:`hhc.analysis.uncertainty.PerElementUncertainty.sample` (or ``UniformUncertainty``'s,
    one factor) with the same seed."""
    kind, phase = opts["model_error"], opts["model_error_phase_deg"]
    g1, g2 = opts["model_error_gain"]
    keys = ("model_error_phase_deg", "model_error_gain", "model_error_seed")
    if kind == "none":
        given = [
            k
            for k, neutral in zip(keys, (0.0, (1.0, 1.0), None), strict=True)
            if opts[k] != neutral
        ]
        if given:
            raise ctx.error(
                f"{given[0]} has no effect with model_error = 'none'; set model_error = "
                "'per-element' or 'uniform' to draw the controller's model from a set"
            )
        return T
    if phase == 0.0 and g1 == g2 == 1.0:
        raise ctx.error(
            f"model_error = {kind!r} draws nothing with model_error_phase_deg = 0 and "
            "model_error_gain = [1, 1]; give the set's phase bound and/or gain interval"
        )
    seed = ctx.seed if opts["model_error_seed"] is None else opts["model_error_seed"]
    rng = np.random.default_rng(seed)
    p, m = T.shape[0] // 2, T.shape[1] // 2
    k = p * m if kind == "per-element" else 1
    phi = np.radians(rng.uniform(-1.0, 1.0, (1, k))[0] * phase)
    g = g1 + rng.uniform(0.0, 1.0, (1, k))[0] * (g2 - g1)
    c = np.broadcast_to(g * np.exp(1j * phi), (p * m,)).reshape(p, m)
    out = np.empty_like(T)
    for i in range(p):
        for j in range(m):
            R = np.array([[c[i, j].real, c[i, j].imag], [-c[i, j].imag, c[i, j].real]])
            out[2 * i : 2 * i + 2, 2 * j : 2 * j + 2] = T[2 * i : 2 * i + 2, 2 * j : 2 * j + 2] @ R
    return out


def _governor(ctx: BuildContext):
    """The transition governor of the design plant: full limits, hold ripples and envelopes at
    the simulation's steps per revolution (:class:`~hhc.controllers.limiters.TransitionGovernor`).
    """
    K = ctx.discrete.steps_per_rev
    return TransitionGovernor(
        ctx.position_map(),
        actuator_groups(ctx.plant, steps_per_rev=K),
        ctx.plant.n_blades,
        ctx.plant.harmonic,
        group_envelopes(ctx.plant, K),
    )


def _groups(ctx: BuildContext, governor, *, rate_limit_deg=None, probe_deg: float = 0.0, P=None):
    """The limiters' groups: each limit less what the steady command must leave free -- the
    probe's worst case with its hold ripple, and what earlier transients leave
    (:meth:`~hhc.controllers.limiters.TransitionGovernor.remnant_deg` of ``governor``, the
    controller's own :func:`_governor`: the remnant does not depend on its state)."""
    groups = actuator_groups(
        ctx.plant, rate_limit_deg=rate_limit_deg, steps_per_rev=ctx.discrete.steps_per_rev
    )
    out = []
    for g in groups:
        margin = governor.remnant_deg(g)
        if probe_deg > 0:
            margin += (1.0 + g.ripple) * probe_margin(P, g.indices, probe_deg)
        out.append(dataclasses.replace(g, limit_deg=g.limit_deg - margin))
    return out


def _clipper(ctx: BuildContext, weights, governor, probe_deg: float = 0.0):
    P = ctx.position_map()
    groups = _groups(ctx, governor, probe_deg=probe_deg, P=P)
    return ClippedHHCAllocator(P, groups, weights, ctx.plant.n_blades, ctx.plant.harmonic)


def _build_hhc(ctx: BuildContext, opts: dict):
    return _design(ctx, opts).controller(_model_T(ctx, opts))


def _build_hhc_clipped(ctx: BuildContext, opts: dict):
    design = _design(ctx, opts)
    T_model = _model_T(ctx, opts)
    governor = _governor(ctx)
    return design.controller(
        T_model, allocator=_clipper(ctx, design.weights(ctx.T), governor), transition=governor
    )


def _initial_T(ctx: BuildContext, opts: dict) -> np.ndarray:
    T = _model_T(ctx, opts)
    if opts["initial_T"] == "model":
        return T
    scale = opts["initial_T_scale"]
    if scale is None:
        scale = float(np.sqrt(np.mean(np.linalg.svd(ctx.T, compute_uv=False) ** 2)))
    return scale * np.eye(*T.shape)


def _probing(ctx: BuildContext, opts: dict):
    if opts["probing_deg"] <= 0:
        return None
    return ProbingSignal(
        ctx.T.shape[1], opts["probing_deg"], mode=opts["probing_mode"], seed=ctx.seed
    )


def _identified(ctx: BuildContext, opts: dict, identifier):
    design = _design(ctx, opts)
    weights = design.weights(ctx.T)
    governor = _governor(ctx)
    allocator = _clipper(ctx, weights, governor, opts["probing_deg"]) if opts["clip"] else None
    return design.controller(
        _initial_T(ctx, opts),
        identifier=identifier,
        probing=_probing(ctx, opts),
        allocator=allocator,
        transition=governor,
    )


def _build_rls(ctx: BuildContext, opts: dict):
    T0 = _initial_T(ctx, opts)
    n_out, n_in = T0.shape
    ident = RLSIdentifier(
        n_out,
        n_in,
        forgetting=opts["forgetting"],
        initial_T=T0,
        p0=opts["p0"],
        model=opts["model"],
        max_trace=opts["max_trace"],
    )
    return _identified(ctx, opts, ident)


def _build_kalman(ctx: BuildContext, opts: dict):
    T0 = _initial_T(ctx, opts)
    n_out, n_in = T0.shape
    ident = KalmanTIdentifier(
        n_out, n_in, Q=opts["q"], R=opts["r"], P0=opts["p0"], initial_T=T0, model=opts["model"]
    )
    return _identified(ctx, opts, ident)


def _build_allocation(ctx: BuildContext, opts: dict):
    from hhc.controllers.allocation import PositionLimitedAllocator  # clarabel, scipy.sparse
    from hhc.controllers.loadlimits import actuator_load_limits  # imports the allocation

    design = _design(ctx, opts)
    P = ctx.position_map() if opts["limit_on"] == "position" else np.eye(ctx.T.shape[1])
    extra = {"n_azimuth": opts["n_azimuth"]} if opts["n_azimuth"] is not None else {}
    try:  # the servoflaps' hinge-moment and flap-rate limits, on the positions
        K = ctx.discrete.steps_per_rev  # the flap rate and hinge moment between samples too
        loads = (
            actuator_load_limits(ctx.plant, steps_per_rev=K)
            if opts["limit_on"] == "position"
            else []
        )
    except InputError as exc:
        raise ctx.error(str(exc)) from exc
    if not loads and any(
        getattr(g.actuator, k, None) is not None
        for g in ctx.plant.groups
        for k in ("hinge_moment_limit_Nm", "flap_rate_limit_deg_s")
    ):
        raise ctx.error("hinge-moment and flap-rate limits need limit_on = 'position'")
    governor = _governor(ctx)
    allocator = PositionLimitedAllocator(
        P,
        _groups(ctx, governor, rate_limit_deg=opts["rate_limit_deg"]),
        design.weights(ctx.T),
        ctx.plant.n_blades,
        ctx.plant.harmonic,
        n_outputs=ctx.T.shape[0],
        constraint=opts["constraint"],
        load_limits=loads,
        **extra,
    )
    return design.controller(_model_T(ctx, opts), allocator=allocator, transition=governor)


def _build_lqg(ctx: BuildContext, opts: dict):
    from hhc.controllers.lqg import LQGController  # scipy.optimize

    kw: dict[str, Any] = {
        k: (list(v) if isinstance(v, tuple) else v) for k, v in opts.items() if v is not None
    }
    controller = LQGController(ctx.plant, **kw)
    controller.discrete(ctx.discrete.dt)  # the sampled-loop check, reported at build time
    return controller


# ----------------------------------------------------------------------------------------------
# the registry
# ----------------------------------------------------------------------------------------------
_RLS_OPTIONS = (
    *_hhc_options(settle_revs=1),
    Option("forgetting", "float", 0.98, "RLS forgetting factor", lo=0.0, hi=1.0, lo_open=True),
    Option("p0", "float", 10.0, "initial covariance (confidence in the initial T)", lo=0.0,
           lo_open=True),
    Option("model", "str", "difference", "regression: dz = T du, or z = z0 + T u",
           choices=("difference", "global")),
    Option("max_trace", "float", None, "bound on the covariance trace (anti wind-up)", lo=0.0,
           lo_open=True, default_doc="no bound"),
    *_identified_options(probing_deg=0.02),
)  # fmt: skip

_KALMAN_OPTIONS = (
    *HHC_OPTIONS,
    Option("q", "float", 1e-6, "random-walk process noise of the T entries", lo=0.0),
    Option("r", "float", 1e-4, "measurement noise variance", unit="g^2", lo=0.0, lo_open=True),
    Option("p0", "float", 1.0, "initial covariance of the T entries", lo=0.0, lo_open=True),
    Option("model", "str", "difference", "regression: dz = T du, or z = z0 + T u",
           choices=("difference", "global")),
    *_identified_options(),
)  # fmt: skip

_ALLOCATION_OPTIONS = (
    *HHC_OPTIONS,
    Option("constraint", "str", "sampled",
           "blade limits at azimuth samples (tightened to guarantee the peak) or as cones",
           choices=("sampled", "cone")),
    Option("limit_on", "str", "position",
           "limit the actuator positions (their N/rev gain and lag) or the commands",
           choices=("position", "command")),
    Option("rate_limit_deg", "float", None, "bound on the blade deflection change per update",
           unit="deg", lo=0.0, lo_open=True, default_doc="no rate limit"),
    Option("n_azimuth", "int", None, "azimuth samples per revolution of the sampled form",
           lo=1, default_doc="12 (N + 1)"),
)  # fmt: skip

#: what the allocation imports on its first problem structure (cvxpy states the problem,
#: Clarabel solves it): a sweep's worker imports them once, before its first case
_ALLOCATION_IMPORTS = ("cvxpy", "clarabel")

#: name -> entry; a new controller is one entry.
CONTROLLERS: dict[str, ControllerEntry] = {
    e.name: e
    for e in (
        ControllerEntry("none", "no control (open-loop baseline)", (), _build_none),
        ControllerEntry(
            "open-loop",
            "fixed N/rev command u_deg",
            (
                Option(
                    "u_deg",
                    "raw",
                    REQUIRED,
                    "the 2m command harmonics in the order of docs/conventions.md "
                    "(eta_0_3c, eta_0_3s, ...), or a table of named ones (missing: 0)",
                    unit="deg",
                    check=_u_deg,
                ),
            ),
            _build_open_loop,
        ),  # fmt: skip
        ControllerEntry(
            "hhc",
            "fixed-gain T-matrix HHC, no limit handling",
            HHC_OPTIONS,
            _build_hhc,
            hhc_family=True,
            module="hhc.controllers.tmatrix",
        ),
        ControllerEntry(
            "hhc-clipped",
            "fixed-gain T-matrix HHC, command scaled to the blade limits",
            HHC_OPTIONS,
            _build_hhc_clipped,
            hhc_family=True,
            respects_limits=True,
            module="hhc.controllers.tmatrix",
            imports=_ALLOCATION_IMPORTS,  # a binding limit tries a joint allocation
        ),
        ControllerEntry(
            "hhc-rls",
            "T-matrix HHC identified online by recursive least squares, clipped",
            _RLS_OPTIONS,
            _build_rls,
            hhc_family=True,
            respects_limits=True,
            module="hhc.controllers.identification",
        ),
        ControllerEntry(
            "hhc-kalman",
            "T-matrix HHC identified online by a Kalman filter, clipped",
            _KALMAN_OPTIONS,
            _build_kalman,
            hhc_family=True,
            respects_limits=True,
            module="hhc.controllers.identification",
        ),
        ControllerEntry(
            "allocation",
            "T-matrix HHC with flap-limited convex allocation",
            _ALLOCATION_OPTIONS,
            _build_allocation,
            hhc_family=True,
            respects_limits=True,
            module="hhc.controllers.allocation",
            imports=_ALLOCATION_IMPORTS,
        ),
        ControllerEntry(
            "lqg",
            "sampled-data LQG with an N/rev internal model",
            _lqg_options(),
            _build_lqg,
            module="hhc.controllers.lqg",
            imports=("control",),
        ),
    )
}


def controller_names() -> tuple[str, ...]:
    """The registered names, in registry order."""
    return tuple(CONTROLLERS)


def is_user_controller(name: object) -> bool:
    """Whether ``name`` has the form of a user controller, ``"package.module:Class"``.

    Parameters
    ----------
    name : object
        A ``[controller] name``.

    Returns
    -------
    bool
    """
    return isinstance(name, str) and ":" in name


#: user controllers resolved so far: name -> entry
_USER: dict[str, ControllerEntry] = {}


def _import_module(module: str, base_dir):
    try:
        return _import_quietly(module)
    except ModuleNotFoundError as exc:
        top = module.split(".")[0]
        if exc.name != top or base_dir is None:
            raise
        d = Path(base_dir)
        if not ((d / f"{top}.py").is_file() or (d / top / "__init__.py").is_file()):
            raise
        sys.path.insert(0, str(d))
        try:
            return _import_quietly(module)
        finally:
            sys.path.remove(str(d))


def _import_quietly(module: str):
    """Import a user module with its prints sent to stderr (stdout carries ``--json``)."""
    with contextlib.redirect_stdout(sys.stderr):
        return importlib.import_module(module)


def _failure(exc: BaseException) -> str:
    """An exception of user code in one line: ``RuntimeError: message``."""
    text = str(exc).strip().splitlines()
    return type(exc).__name__ + (f": {text[0][:200]}" if text else "")


class UserController:
    """What every user controller is run as: the user's instance, each call guarded.

    An exception in ``reset``, ``initial_command`` or ``discrete``, or a result that is not
    numbers, fails the run with a :class:`~hhc.errors.RunError` naming the controller and the
    call.  An exception in ``update``, or a command that is not numbers, is a failed update (as
    a T-matrix HHC's failed solve): the command is held, the failure is recorded in
    :attr:`history` (the run's summary counts it in ``failed_updates``, and it is a warning)
    and the run goes on; a run in which every update failed is a
    :class:`~hhc.errors.RunError`.  What the user code prints goes to stderr (stdout carries
    ``--json``).  Other attributes are the user's instance's (:attr:`inner`).

    Parameters
    ----------
    inner : HarmonicController or SampledController
        The user's controller.
    name : str
        Its ``package.module:Class`` name, for messages.
    source : str, optional
        The scenario file, for messages.
    """

    #: whether the run's summary counts this controller's updates (harmonic ones)
    counts_updates = False

    def __init__(self, inner, name: str, source: str = "<controller>") -> None:
        self.inner = inner
        self.name = name
        self.label = f"{source}: the user controller {name!r}"
        self.history: list[dict[str, Any]] = []
        self._last: np.ndarray | None = None

    def __getattr__(self, attr: str):
        try:
            inner = self.__dict__["inner"]
        except KeyError:
            raise AttributeError(attr) from None
        return getattr(inner, attr)

    def _call(self, phase: str, *args):
        try:
            with contextlib.redirect_stdout(sys.stderr):
                return getattr(self.inner, phase)(*args)
        except HHCError:
            raise
        except Exception as exc:
            raise RunError(f"{self.label} failed in {phase}(): {_failure(exc)}") from exc

    def _numbers(self, value, phase: str) -> np.ndarray:
        try:
            return np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise RunError(
                f"{self.label}: {phase}() returned a {type(value).__name__}, not numbers"
            ) from None

    def reset(self) -> None:
        """The user's ``reset``, guarded; the update record is cleared."""
        self.history = []
        self._call("reset")


class _UserHarmonic(UserController, HarmonicController):
    counts_updates = True

    def initial_command(self):
        self._last = self._numbers(self._call("initial_command"), "initial_command")
        return self._last.copy()

    def update(self, rev, z):
        try:
            u = self._numbers(self._call("update", rev, z), "update")
        except RunError as exc:
            if self._last is None:  # the simulation asks for the initial command first
                raise
            # counted and noted by the run's summary (failed_updates), as a failed HHC solve
            why = str(exc).removeprefix(self.label).lstrip(": ")
            why = why.removeprefix("failed in update(): ")
            self.history.append({"rev": rev, "status": why})
            return self._last.copy()
        self.history.append({"rev": rev, "status": "optimal"})
        self._last = u
        return u.copy()


class _UserSampled(UserController, SampledController):
    def discrete(self, dt_psi):
        out = self._call("discrete", dt_psi)
        if not isinstance(out, tuple | list) or len(out) != 4:
            raise RunError(
                f"{self.label}: discrete() must return the four matrices "
                f"(Ak, Bk, Ck, Dk), not a {type(out).__name__}"
            )
        return tuple(self._numbers(M, "discrete") for M in out)


def _user_entry(name: str, source: str, base_dir) -> ControllerEntry:
    def fail(msg: str) -> ScenarioError:
        return ScenarioError(f"{source}: [controller] name = {name!r}: {msg}")

    module, _, cls_name = name.partition(":")
    dotted = r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*"
    if not re.fullmatch(dotted, module) or not re.fullmatch(r"[A-Za-z_]\w*", cls_name):
        raise fail("a user controller is named 'package.module:Class' (Python identifiers)")
    try:
        mod = _import_module(module, base_dir)
    except ImportError as exc:
        raise fail(
            f"cannot import module {module!r} ({exc}); put it on the Python path (PYTHONPATH) "
            "or beside the scenario file"
        ) from exc
    except SystemExit as exc:
        raise fail(
            f"importing module {module!r} called sys.exit({exc.code!r}); a controller module "
            "must not exit"
        ) from None
    except Exception as exc:
        raise fail(f"importing module {module!r} failed: {_failure(exc)}") from exc
    cls = getattr(mod, cls_name, None)
    if cls is None:
        raise fail(f"module {module!r} has no class {cls_name!r}")
    bases = (HarmonicController, SampledController)
    if not (isinstance(cls, type) and issubclass(cls, bases)):
        raise fail(
            f"{cls_name} must be a subclass of hhc.controllers.base.HarmonicController or "
            "SampledController"
        )
    if inspect.isabstract(cls):
        missing = ", ".join(sorted(getattr(cls, "__abstractmethods__", ())))
        raise fail(f"{cls_name} is abstract: define its methods {missing}")
    options = getattr(cls, "options", ())
    if not isinstance(options, tuple | list) or not all(isinstance(o, Option) for o in options):
        raise fail(f"{cls_name}.options must be a tuple of hhc.options.Option")
    keys = [o.key for o in options]
    if "name" in keys or len(set(keys)) != len(keys):
        raise fail(f"{cls_name}.options must have distinct keys other than 'name'; got {keys}")
    doc = (cls.__doc__ or "").strip().splitlines()
    description = doc[0].rstrip(".") if doc else f"user controller {name}"

    def build(ctx: BuildContext, opts: dict):
        try:
            with contextlib.redirect_stdout(sys.stderr):
                controller = cls.from_context(ctx, opts)
        except HHCError:
            raise
        except Exception as exc:
            raise ctx.error(
                f"building {cls_name} failed in from_context() / __init__(): {_failure(exc)}"
            ) from exc
        if not isinstance(controller, bases):
            raise ctx.error(
                f"{cls_name}.from_context returned a {type(controller).__name__}, not a "
                "HarmonicController or SampledController"
            )
        guard = _UserHarmonic if isinstance(controller, HarmonicController) else _UserSampled
        return guard(controller, name, ctx.source)

    return ControllerEntry(name, description, tuple(options), build, module=module)


def entry(name, source: str = "<controller>", *, base_dir=None) -> ControllerEntry:
    """The registry entry of a built-in name or a user controller ``"package.module:Class"``.

    Parameters
    ----------
    name : str
        A name of :data:`CONTROLLERS` or ``"package.module:Class"`` (module docstring).
    source : str, optional
        File or label for messages.
    base_dir : str or pathlib.Path, optional
        Folder (the scenario file's) searched for a user controller's module when it is not
        on the Python path.

    Returns
    -------
    ControllerEntry

    Raises
    ------
    ScenarioError
        If the name is unknown, or a user controller's module or class cannot be found or is
        not a controller.
    """
    if is_user_controller(name):
        if name not in _USER:
            _USER[name] = _user_entry(name, source, base_dir)
        return _USER[name]
    if not isinstance(name, str) or name not in CONTROLLERS:
        raise ScenarioError(
            f"{source}: [controller] name: unknown controller {format_value(name)}"
            f"{did_you_mean(name, CONTROLLERS)}; "
            f"allowed: {', '.join(CONTROLLERS)} or a user controller 'package.module:Class'"
        )
    return CONTROLLERS[name]


_entry = entry


def parse_options(name: str, table: Table) -> dict[str, Any]:
    """Read a controller's options from a ``[controller]`` table (declaring them as allowed).

    Parameters
    ----------
    name : str
        Registry name.
    table : hhc.options.Table
        The table (its ``name`` key is read by the caller).

    Returns
    -------
    dict
        Every declared option, defaults filled in (``None`` for absent/automatic ones).
    """
    return table.read_all(entry(name, table.source).options)


def build_controller(name: str, options: Mapping[str, Any] | None, context: BuildContext) -> Any:
    """Build the registered controller ``name`` with ``options`` on ``context``.

    Parameters
    ----------
    name : str
        Registry name.
    options : mapping, optional
        Option values (validated here against the entry's declaration; absent ones take the
        defaults).
    context : BuildContext
        The design plant.

    Returns
    -------
    object
        The controller (``None`` for ``"none"``).
    """
    entry_ = entry(name, context.source)
    given = {k: thaw(v) for k, v in dict(options or {}).items() if v is not None}
    table = Table(given, "controller", context.source)
    opts = table.read_all(entry_.options)
    table.finish()
    ctx = context if context.name == name else _with_name(context, name)
    try:
        return entry_.build(ctx, opts)
    except ImportError as exc:
        raise ctx.error(f"needs {entry_.module}, which cannot be imported: {exc}") from exc
    except ScenarioError:
        raise
    except DesignError as exc:
        raise DesignError(f"{context.source}: [controller] name = {name!r}: {exc}") from exc
    except InputError as exc:
        raise ctx.error(str(exc)) from exc


def _with_name(ctx: BuildContext, name: str) -> BuildContext:
    return dataclasses.replace(ctx, name=name)

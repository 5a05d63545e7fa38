"""Calibration of a rotor's uncertain blade properties to measured data.

Blade property tables are often proprietary or uncertain, while mode frequencies, a node
position, the Lock number and a few measured transfer-function points are known.  This module
fits declared properties of a start blade to such targets by bounded least squares on
log-ratios, from several starts, with a weak prior toward the start blade, and reports how well
the data determine the result: the residual of every target, the singular values of the
Jacobian (which parameter combinations the data fix), the parameter correlations and, on
request, an ensemble of fits that meet the targets equally well, with the spread they give for
declared prediction points.

Entry points: :func:`load_calibration` (config file -> :class:`CalibrationConfig`),
:func:`calibrate` (-> :class:`CalibrationResult` with ``as_dict()``, ``text()`` and
``write_rotor(path)``); the command line is ``hhc calibrate CONFIG.toml [--json]
[-o rotor.toml] [--ensemble K]`` (:mod:`hhc.cli.model`).

The config file format (TOML: the start blade, ``[[parameter]]``, ``[hold]``, ``[[target]]``,
``[[prediction]]``) is documented in :mod:`hhc.models.calibration_config`, which parses and
validates it.

Residuals and report
--------------------
Every target contributes ``weight * e / s``: e the log-ratio model/target (the difference for
nodes, the wrapped difference for phases) and s its tolerance as a log-ratio, so a residual of
magnitude <= 1 meets the target.  Parameters are mapped to box coordinates z in [0, 1] (in
log space for the log-scaled kinds), and the prior adds ``prior * (z - z_start)``.  The
Jacobian J of the target residuals in box coordinates is reported by its singular values
sigma and right singular vectors: moving along a vector by a fraction dz of the box changes
the targets by sigma dz tolerances, so a combination is *determined* when sigma >=
1 / :data:`DETERMINED_FRACTION`.  The linearized covariance (J^T J + prior^2)^-1 gives each
parameter's standard deviation in box widths and the correlations; a parameter whose standard
deviation exceeds :data:`DETERMINED_FRACTION` of its box is *set by the prior*, not by the data.

Errors: a bad config raises :class:`RotorInputError` naming the file, section, key and the
allowed values; a fit that does not meet its targets raises :class:`CalibrationError` (a
:class:`ModelError`) carrying the result, and no rotor file is written.
"""

from __future__ import annotations

import dataclasses
import datetime
import math
import time
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import cast

import numpy as np
import scipy.optimize

from hhc._files import parse_toml, write_text
from hhc._limits import check_memory
from hhc._validation import check_int
from hhc.errors import CalibrationError, ModelError, RotorInputError
from hhc.options import file_error

from .calibration_config import (  # re-exported: the config API is part of this one
    PARAMETER_KINDS,
    TARGET_KINDS,
    CalibrationConfig,
    Hold,
    Parameter,
    Prediction,
    Target,
    calibration_from_dict,
    load_calibration,
)
from .inflow import FlightCondition
from .modes import BladeModes, blade_modes
from .properties import (
    TABLE_NAMES,
    RotorProperties,
    SpanTable,
    nondimensional,
    rotor_file_text,
    rotor_from_dict,
)
from .statespace import OUTPUTS, RotorStructure, build_model, structure_from_modes

__all__ = [
    "DETERMINED_FRACTION",
    "ENSEMBLE_BAND",
    "PARAMETER_KINDS",
    "TARGET_KINDS",
    "CalibrationConfig",
    "CalibrationError",
    "CalibrationResult",
    "Hold",
    "Parameter",
    "Prediction",
    "Target",
    "TargetResult",
    "calibrate",
    "calibration_from_dict",
    "evaluate_targets",
    "load_calibration",
    "rotor_at",
    "rotor_toml",
]

#: A combination (parameter) counts as determined by the data when the targets, at their
#: tolerances, pin it to within this fraction of its plausible box.
DETERMINED_FRACTION = 0.25
#: Residual (in tolerances) given to a target the blade cannot produce at some parameter point
#: during the fit (a mode label or node that has disappeared).
PENALTY = 50.0
#: Ensemble members meet every target within this fraction of its tolerance (residuals inside
#: the band count zero), so they sample the blades that meet the targets, not one best fit.
ENSEMBLE_BAND = 0.8
#: Forward-difference step of the Jacobian, in box widths.
FD_STEP = 1e-3
#: Relative accuracy of the held mode frequency.
HOLD_RTOL = 1e-7


# -- the problem: parameters -> rotor -> residuals ----------------------------------------------
def _insert_stations(tab: SpanTable, extra) -> SpanTable:
    r = np.unique(np.concatenate([tab.stations, np.asarray(extra, dtype=float)]))
    # merge stations closer than 1e-9 (the file's own stations win)
    keep = np.concatenate([[True], np.diff(r) > 1e-9])
    r = r[keep]
    return SpanTable(tab.name, r, tab(r))


def _mode_index(modes: BladeModes, label: str) -> int | None:
    labels = modes.labels
    return labels.index(label) if label in labels else None


class _Budget(BaseException):
    """Raised inside the least-squares callbacks when the evaluation budget is spent (a
    control-flow signal, not an error: it must pass through scipy untouched)."""


@dataclass
class _Eval:
    z: np.ndarray
    props: RotorProperties
    structure: RotorStructure | None
    values: list  # per target: model value(s) or None
    data: np.ndarray  # weighted target residuals
    raw: np.ndarray  # unweighted target residuals
    predictions: list | None  # complex per prediction, filled on demand
    hold_scale: float


class _Problem:
    """Parameters -> rotor -> model -> residuals, with the caches and counters."""

    def __init__(self, cfg: CalibrationConfig, fixed: RotorProperties | None = None):
        if fixed is not None:  # the targets of a given rotor: no parameters, no hold
            cfg = dataclasses.replace(cfg, parameters=(), hold=None, start=fixed)
        self.cfg = cfg
        self.params = cfg.parameters
        self.n = len(self.params)
        self.evaluations = 0
        self.blade_solves = 0
        self.structures_reused = 0
        self.failures = 0
        self.last_failure = ""
        self.budget = math.inf
        self._cache: OrderedDict = OrderedDict()
        self._struct_cache: OrderedDict = OrderedDict()
        self._hold_scale = 1.0
        self._hold_elasticity = 1.0
        self.structural_mask = np.array([p.structural for p in self.params], dtype=bool)
        self._prepare_start()
        self._plan()
        self.z_start = np.array([p.to_box(p.start) for p in self.params])

    # -- set-up -------------------------------------------------------------------------------
    def _prepare_start(self) -> None:
        p0 = self.cfg.start
        tables = dict(p0.tables)
        extra: dict[str, list[float]] = {t: [] for t in TABLE_NAMES}
        for p in self.params:
            if p.region is not None:  # a radius of gyration needs the mass at its stations
                table, a, b = p.region
                extra["mass" if p.kind == "radius_of_gyration" else table] += [a, b]
        tables["mass"] = _insert_stations(tables["mass"], extra["mass"])
        # the radius of gyration sets I_cg = m (k c)^2 at every mass station of its span
        ms = tables["mass"].stations
        for p in self.params:
            if p.kind == "radius_of_gyration" and p.region is not None:
                _, a, b = p.region
                extra["torsional_inertia"] += list(ms[(ms >= a - 1e-9) & (ms <= b + 1e-9)])
        for t in TABLE_NAMES:
            if extra[t] and t != "mass":
                tables[t] = _insert_stations(tables[t], extra[t])
        self.base = p0.replace(tables=tables)
        self.stations = {t: tables[t].stations for t in TABLE_NAMES}
        self.base_values = {t: tables[t].values.copy() for t in TABLE_NAMES}
        self.chord_len = p0.chord * p0.radius
        self.masks: list[np.ndarray | None] = []
        for p in self.params:
            if p.region is None:
                self.masks.append(None)
                continue
            table, a, b = p.region
            r = self.stations[table]
            self.masks.append((r >= a - 1e-9) & (r <= b + 1e-9))

    def _plan(self) -> None:
        """Group the response targets, and separately the predictions (evaluated only for the
        fit and the ensemble members, not at every evaluation), into as few models as
        possible: one per flight condition and set of non-overlapping flap spans, each
        evaluated at its frequencies in one call."""
        targets = [("t", i, t) for i, t in enumerate(self.cfg.targets) if t.kind == "response"]
        preds = [("p", i, p) for i, p in enumerate(self.cfg.predictions)]
        self.models = self._pack(targets)
        self.pred_models = self._pack(preds)

    def _pack(self, items) -> list[dict]:
        default_spans = tuple(f.span for f in self.base.servoflaps)
        spans_of = {}
        for tag, i, it in items:
            span = it.flap_span
            if span is None and it.input.startswith("eta"):
                if not default_spans:
                    raise file_error(
                        RotorInputError,
                        self.cfg.source,
                        f"'{it.name}'",
                        f"input {it.input} needs a servoflap: the start blade has none; give "
                        "flap_span",
                    )
                span = default_spans[0]  # the rotor's (first) flap
            spans_of[(tag, i)] = span
        groups: dict = {}
        for tag, i, it in items:
            key = (it.mu, it.alpha_d_deg)
            span = spans_of[(tag, i)]
            groups.setdefault(key, [])
            if span is not None and span not in groups[key]:
                groups[key].append(span)
        models: list[dict] = []
        for key, spans in groups.items():
            packs: list[list] = []
            for span in sorted(spans):
                for pack in packs:
                    if all(span[0] >= s[1] - 1e-12 or span[1] <= s[0] + 1e-12 for s in pack):
                        pack.append(span)
                        break
                else:
                    packs.append([span])
            for pack in packs or [list(default_spans[:1])]:
                models.append({"flight": key, "spans": tuple(pack), "freqs": [], "items": []})
        for tag, i, it in items:
            key = (it.mu, it.alpha_d_deg)
            span = spans_of[(tag, i)]
            m = next(
                m for m in models if m["flight"] == key and (span is None or span in m["spans"])
            )
            if it.frequency not in m["freqs"]:
                m["freqs"].append(it.frequency)
            name = it.input
            if span is not None:
                tag_eta = "eta" if len(m["spans"]) == 1 else f"eta{m['spans'].index(span) + 1}"
                name = f"{tag_eta}_{it.input[-1]}"
            m["items"].append((tag, i, name))
        # validate every model's flap set on the start blade (inside the span, no overlap)
        for m in models:
            try:
                if not m["spans"]:
                    raise RotorInputError(f"{self.base.name}: the model needs a servoflap")
                self.base.with_servoflaps(m["spans"])
            except RotorInputError as exc:
                raise file_error(
                    RotorInputError, self.cfg.source, "[[target]]/[[prediction]]", str(exc)
                ) from exc
            m["freqs"] = np.array(sorted(m["freqs"]))
        return models

    # -- parameters -> rotor --------------------------------------------------------------------
    def physical(self, z: np.ndarray) -> np.ndarray:
        return np.array([p.from_box(float(v)) for p, v in zip(self.params, z, strict=True)])

    def rotor(self, z: np.ndarray) -> RotorProperties:
        """The rotor at box point z, before the hold."""
        x = self.physical(z)
        vals = {t: v.copy() for t, v in self.base_values.items()}
        scalars: dict = {}
        for p, v, mask in zip(self.params, x, self.masks, strict=True):
            if p.kind == "scale":
                vals[cast(str, p.table)][mask] *= v
            elif p.kind == "knot":
                vals[cast(str, p.table)][mask] = v
        for p, v, mask in zip(self.params, x, self.masks, strict=True):
            if p.kind == "radius_of_gyration":
                r = self.stations["torsional_inertia"][mask]
                m = np.interp(r, self.stations["mass"], vals["mass"])
                vals["torsional_inertia"][mask] = m * (v * self.chord_len) ** 2
            elif p.kind == "cg_offset":
                vals["cg_offset"][mask] = v * self.chord_len
            elif p.kind == "tip_loss":
                scalars["tip_loss"] = v
            elif p.kind == "pitch_link_stiffness":
                scalars["pitch_link_stiffness"] = v
        tables = {t: SpanTable(t, self.stations[t], vals[t]) for t in TABLE_NAMES}
        return self.base.replace(tables=tables, **scalars)

    def _with_hold(self, props: RotorProperties, scale: float) -> RotorProperties:
        h = self.cfg.hold
        if h is None:
            return props
        tables = dict(props.tables)
        tab = props.tables[h.table]
        tables[h.table] = SpanTable(h.table, tab.stations, tab.values * scale)
        return props.replace(tables=tables)

    def _solve(self, props: RotorProperties):
        self.blade_solves += 1
        blade = nondimensional(props)
        modes = blade_modes(blade, n_modes=self.cfg.n_modes, n_elements=self.cfg.n_elements)
        return blade, modes

    def _structure_for(self, props: RotorProperties):
        """(structure, hold scale) with the hold applied (secant iteration on the held
        mode's squared frequency, warm-started from the last evaluation)."""
        h = self.cfg.hold
        if h is None:
            blade, modes = self._solve(props)
            return structure_from_modes(props, blade, modes), 1.0
        target2 = h.frequency**2
        s = self._hold_scale
        prev = None
        for _ in range(30):
            held = self._with_hold(props, s)
            blade, modes = self._solve(held)
            k = _mode_index(modes, h.mode)
            if k is None:
                raise ModelError(
                    f"{self.cfg.source}: [hold]: mode '{h.mode}' not found among the "
                    f"{self.cfg.n_modes} lowest modes ({', '.join(modes.labels)}); raise "
                    "n_modes or hold another mode"
                )
            w2 = float(modes.frequencies[k] ** 2)
            if abs(math.sqrt(w2 / target2) - 1.0) < HOLD_RTOL:
                self._hold_scale = s
                return structure_from_modes(held, blade, modes), s
            if prev is not None and prev[0] != s and prev[1] != w2:
                # secant on log(w^2) against log(s); its slope (the elasticity, 1 when the
                # frequency^2 is proportional to the stiffness) warm-starts the next evaluation
                e = math.log(w2 / prev[1]) / math.log(s / prev[0])
                if e > 0:
                    self._hold_elasticity = e
            prev = (s, w2)
            s *= (target2 / w2) ** (1.0 / self._hold_elasticity)
        raise ModelError(
            f"{self.cfg.source}: [hold]: could not hold '{h.mode}' at {h.frequency:g}/rev by "
            f"scaling {h.table} (last {math.sqrt(w2):.5g}/rev at scale {s:.4g}); the other "
            "parameters may set the frequency (e.g. a soft pitch link): widen their bounds or "
            "drop the hold"
        )

    # -- residuals ------------------------------------------------------------------------------
    def evaluate(self, z: np.ndarray) -> _Eval:
        """Residuals at box point z: one model evaluation (counted against the budget), or the
        cached result of an earlier one at the same point."""
        z = np.clip(np.asarray(z, dtype=float), 0.0, 1.0)
        key = z.tobytes()
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        if self.evaluations >= self.budget:
            raise _Budget
        self.evaluations += 1
        props = self.rotor(z)
        skey = z[self.structural_mask].tobytes()
        if skey in self._struct_cache:
            self.structures_reused += 1
            blade, modes, scale = self._struct_cache[skey]
            if modes is None:  # a blade that could not be built (scale holds the reason)
                st = None
            else:
                st = structure_from_modes(self._with_hold(props, scale), blade, modes)
        else:
            try:
                st, scale = self._structure_for(props)
            except ModelError as exc:
                st, scale = None, str(exc)
            self._struct_cache[skey] = (st.blade, st.modes, scale) if st else (None, None, scale)
            if len(self._struct_cache) > 8:
                self._struct_cache.popitem(last=False)
        ev = self._residuals(z, st, scale) if st is not None else self._failed(z, props, scale)
        self._cache[key] = ev
        if len(self._cache) > 64:
            self._cache.popitem(last=False)
        return ev

    def responses(self, st: RotorStructure, models: list[dict]) -> dict:
        out = {}
        for m in models:
            flight = FlightCondition(mu=m["flight"][0], alpha_d_deg=m["flight"][1])
            model = build_model(st, flight, flaps=m["spans"])
            G = model.frequency_response(m["freqs"], method="solve")
            names = model.angle_input_names
            for tag, i, name in m["items"]:
                it = self.cfg.targets[i] if tag == "t" else self.cfg.predictions[i]
                f = int(np.searchsorted(m["freqs"], it.frequency))
                out[(tag, i)] = complex(G[f, OUTPUTS.index(it.output), names.index(name)])
        return out

    def _residuals(self, z, st: RotorStructure, scale: float) -> _Eval:
        resp = self.responses(st, self.models)
        md = st.modes
        values: list = []
        raw: list[float] = []
        weights: list[float] = []
        for i, t in enumerate(self.cfg.targets):
            # set for every kind but a response (which may give a phase only)
            value, tol = cast(float, t.value), cast(float, t.tolerance)
            if t.kind == "lock_number":
                v = st.props.lock_number
                values.append(v)
                raw.append(math.log(v / value) / math.log1p(tol))
            elif t.kind in ("frequency", "node"):
                k = _mode_index(md, cast(str, t.mode))
                if k is None:
                    values.append(None)
                    raw.append(PENALTY)
                elif t.kind == "frequency":
                    v = float(md.frequencies[k])
                    values.append(v)
                    raw.append(math.log(v / value) / math.log1p(tol))
                else:
                    nodes = md.nodes_r[k]
                    if nodes.size < t.node:
                        values.append(None)
                        raw.append(PENALTY)
                    else:
                        v = float(nodes[t.node - 1])
                        values.append(v)
                        raw.append((v - value) / tol)
            else:
                g = resp[("t", i)]
                values.append(g)
                if t.value is not None:
                    mag = abs(g)
                    raw.append(math.log(mag / value) / math.log1p(tol) if mag > 0 else -PENALTY)
                if t.phase_deg is not None:
                    d = _wrap(math.degrees(math.atan2(g.imag, g.real)) - t.phase_deg)
                    raw.append(d / cast(float, t.phase_tolerance_deg))
            weights += [t.weight] * t.n_residuals
        res = np.array(raw)
        return _Eval(
            z=z.copy(),
            props=st.props,
            structure=st,
            values=values,
            data=res * np.array(weights),
            raw=res,
            predictions=None,
            hold_scale=scale,
        )

    def _failed(self, z, props: RotorProperties, reason: str) -> _Eval:
        """A point where the blade cannot be built (e.g. the hold fails): every target gets
        the penalty residual, so the fit steps back."""
        self.failures += 1
        self.last_failure = reason
        m = sum(t.n_residuals for t in self.cfg.targets)
        raw = np.full(m, PENALTY)
        return _Eval(
            z=z.copy(),
            props=props,
            structure=None,
            values=[None] * len(self.cfg.targets),
            data=raw.copy(),
            raw=raw,
            predictions=[complex(math.nan, math.nan)] * len(self.cfg.predictions),
            hold_scale=math.nan,
        )

    def predictions(self, ev: _Eval) -> list[complex]:
        """The prediction points' responses at an evaluated point (computed once, on demand)."""
        if ev.predictions is None and ev.structure is None:
            ev.predictions = [complex(math.nan, math.nan)] * len(self.cfg.predictions)
        if ev.predictions is None and ev.structure is not None:
            resp = self.responses(ev.structure, self.pred_models)
            ev.predictions = [resp[("p", i)] for i in range(len(self.cfg.predictions))]
        return cast(list, ev.predictions)

    def prior_residual(self, z, center) -> np.ndarray:
        return self.cfg.prior * (np.asarray(z) - center)

    def cost(self, ev: _Eval, center=None) -> float:
        c = self.z_start if center is None else center
        return 0.5 * float(ev.data @ ev.data + np.sum(self.prior_residual(ev.z, c) ** 2))

    def jacobian(self, z: np.ndarray) -> np.ndarray:
        """Forward-difference Jacobian of the weighted target residuals in box units.

        A step that leaves the box, or crosses a change of the mode classification (a mode
        label moving to another mode where two modes veer, or a blade that cannot be built),
        is taken backward instead; when both sides cross, the column is zero (that parameter
        is locally not differentiable).  Aerodynamic columns come first, while the base
        structure is cached."""
        base = self.evaluate(z)
        J = np.zeros((base.data.size, self.n))
        order = sorted(range(self.n), key=lambda j: self.params[j].structural)
        for j in order:
            first = FD_STEP if z[j] + FD_STEP <= 1.0 else -FD_STEP
            for h in (first, -first):
                if not 0.0 <= z[j] + h <= 1.0:
                    continue
                zz = z.copy()
                zz[j] += h
                ev = self.evaluate(zz)
                if _same_branch(base, ev):
                    J[:, j] = (ev.data - base.data) / h
                    break
        return J


def _same_branch(a: _Eval, b: _Eval) -> bool:
    """Two evaluations on the same branch: both built, the same mode kinds in the same order
    (so every mode label names the same mode) and every target produced by both."""
    if a.structure is None or b.structure is None:
        return False
    if a.structure.modes.kinds != b.structure.modes.kinds:
        return False
    return all((x is None) == (y is None) for x, y in zip(a.values, b.values, strict=True))


def _wrap(deg: float) -> float:
    """Angle in (-180, 180] degrees."""
    d = (deg + 180.0) % 360.0 - 180.0
    return 180.0 if d == -180.0 else d


def _phase(g: complex) -> float:
    return _wrap(math.degrees(math.atan2(g.imag, g.real)))


# -- the fit ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Fit:
    z0: np.ndarray
    z: np.ndarray
    cost: float
    met: bool
    evaluations: int
    status: str


def _local_fit(
    prob: _Problem, z0: np.ndarray, center: np.ndarray, budget: int, *, band: float = 0.0
) -> _Fit:
    """Bounded trust-region least squares (scipy TRF) from z0, prior toward ``center``,
    within ``budget`` evaluations.  ``band`` > 0 turns the targets into a feasibility
    condition: a residual inside +-band (in tolerances) counts zero, beyond it only the excess
    counts, so the fit ends at the blade nearest ``center`` that meets the targets with that
    margin (the ensemble members)."""
    used0 = prob.evaluations
    prob.budget = prob.evaluations + budget
    best_local: list = [math.inf, z0.copy()]
    weights = np.array([t.weight for t in prob.cfg.targets for _ in range(t.n_residuals)])

    def data(ev):
        if band <= 0.0:
            return ev.data
        r = ev.raw
        return np.sign(r) * np.maximum(0.0, np.abs(r) - band) * weights

    def fun(z):
        ev = prob.evaluate(z)
        res = np.concatenate([data(ev), prob.prior_residual(ev.z, center)])
        c = 0.5 * float(res @ res)
        if c < best_local[0]:
            best_local[0], best_local[1] = c, np.clip(z, 0, 1).copy()
        return res

    def jac(z):
        z = np.clip(z, 0, 1)
        J = prob.jacobian(z)
        if band > 0.0:
            J = J * (np.abs(prob.evaluate(z).raw) > band)[:, None]
        return np.vstack([J, prob.cfg.prior * np.eye(prob.n)])

    status = "converged"
    try:
        sol = scipy.optimize.least_squares(
            fun,
            np.clip(z0, 0, 1),
            jac=jac,
            bounds=(0.0, 1.0),
            method="trf",
            x_scale=1.0,
            ftol=1e-5,
            xtol=1e-5,
            gtol=1e-8,
            max_nfev=10 * budget,
        )
        z = np.clip(sol.x, 0, 1)
        if sol.status == 0:
            status = "iteration limit"
    except _Budget:
        z = best_local[1]
        status = "budget spent"
    finally:
        prob.budget = math.inf
    ev = prob.evaluate(z)
    met = bool(np.all(np.abs(ev.raw) <= 1.0))
    res = np.concatenate([data(ev), prob.prior_residual(ev.z, center)])
    return _Fit(z0.copy(), z, 0.5 * float(res @ res), met, prob.evaluations - used0, status)


def _screen_points(n: int, count: int, seed: int, stream: int) -> np.ndarray:
    if count <= 0:
        return np.empty((0, n))
    from scipy.stats import qmc  # imported here: scipy.stats costs ~0.5 s at import

    sob = qmc.Sobol(d=n, scramble=True, seed=np.random.default_rng([seed, stream]))
    m = int(math.ceil(math.log2(max(count, 2))))
    return sob.random_base2(m)[:count]


# -- results ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TargetResult:
    """A target against the fitted model: ``model`` value(s), normalized ``residual`` (per
    residual entry, 1 = at the tolerance) and ``met``.

    Parameters
    ----------
    target : Target
        The config's target.
    model : float, complex or None
        The model's value: frequency [per rev], node r/R or Lock number, or the complex
        response [per deg] of a response target; ``None`` when the blade does not produce
        it (the mode or node is missing, or the blade could not be built).
    residual : tuple of float
        The unweighted residuals (magnitude, then phase, for a response): the log-ratio
        model/target over the tolerance's log-ratio (the difference over the tolerance for
        nodes and phases); magnitude <= 1 is within the tolerance.
    met : bool
        True when the model produces the value and every residual has magnitude <= 1.
    """

    target: Target
    model: float | complex | None
    residual: tuple[float, ...]
    met: bool

    def describe(self) -> str:
        """'model vs target (tolerance)', e.g. ``|G| 0.00218 vs 0.00218 (x1.1)``."""
        t, v = self.target, self.model
        if v is None:
            return "not produced by the fitted blade"
        if t.kind == "response":
            parts = []
            if t.value is not None:
                parts.append(
                    f"|G| {abs(v):.4g} vs {t.value:.4g} (x{1 + cast(float, t.tolerance):g})"
                )
            if t.phase_deg is not None:
                parts.append(
                    f"phase {_phase(v):.1f} vs {t.phase_deg:g} +-{t.phase_tolerance_deg:g} deg"
                )
            return "; ".join(parts)
        if t.kind == "node":
            return f"{v:.4f} vs {t.value:g} (+-{t.tolerance:g})"
        return f"{v:.4f} vs {t.value:g} (x{1 + cast(float, t.tolerance):g})"

    def as_dict(self) -> dict:
        t = self.target
        d = {"name": t.name, "kind": t.kind, "met": self.met, "residual": list(self.residual)}
        if t.kind == "response":
            g = self.model
            d.update(
                {
                    "input": t.input,
                    "output": t.output,
                    "frequency": t.frequency,
                    "mu": t.mu,
                    "flap_span": list(t.flap_span) if t.flap_span else None,
                    "target_magnitude": t.value,
                    "tolerance": t.tolerance,
                    "target_phase_deg": t.phase_deg,
                    "phase_tolerance_deg": t.phase_tolerance_deg,
                    "model_magnitude": None if g is None else _finite(abs(g)),
                    "model_phase_deg": None if g is None else _finite(_phase(g)),
                }
            )
        else:
            d.update({"target": t.value, "tolerance": t.tolerance, "model": self.model})
            if t.mode:
                d["mode"] = t.mode
        return d


@dataclass(frozen=True)
class CalibrationResult:
    """The calibrated rotor and its report.

    Attributes
    ----------
    config : CalibrationConfig
    rotor : RotorProperties
        The calibrated rotor (hold applied).
    values : (n,) ndarray
        Fitted parameter values (units of :data:`PARAMETER_KINDS`); ``z`` their box
        coordinates.
    z : (n,) ndarray
        Box coordinates in [0, 1] of the fitted parameters (see :meth:`Parameter.to_box`).
    targets : tuple of TargetResult
    predictions : list of complex
        Response of each declared prediction point (per degree).
    singular_values : (n,) ndarray
        Of the target Jacobian in box units (tolerances per box width), descending.
    combinations : (n, n) ndarray
        Right singular vectors, one per row, matching ``singular_values``.
    std_box : (n,) ndarray
        Linearized standard deviation of each parameter in box widths (targets at their
        tolerances, prior included).
    correlations : (n, n) ndarray
    fits : tuple
        The local fits (start box point, end point, cost, met, evaluations, status).
    ensemble : dict or None
        ``members`` (accepted fits: values, predictions), ``rejected`` count, and the
        spread (min, max, std) of every prediction point over the fit and the members.
    evaluations : dict
        Counts (model evaluations, blade eigen-solves, structures reused) and seconds.
    hold_scale : float
        Factor on the held table (``[hold] table``) after the parameters are applied, which
        keeps the held mode at its frequency; 1 without a hold.
    date : str
        Date of the calibration (ISO format, ``YYYY-MM-DD``).
    """

    config: CalibrationConfig
    rotor: RotorProperties
    z: np.ndarray
    values: np.ndarray
    targets: tuple[TargetResult, ...]
    predictions: tuple[complex, ...]
    singular_values: np.ndarray
    combinations: np.ndarray
    std_box: np.ndarray
    correlations: np.ndarray
    fits: tuple[_Fit, ...]
    ensemble: dict | None
    evaluations: dict
    hold_scale: float
    date: str

    @property
    def met(self) -> bool:
        """Every target within its tolerance."""
        return all(t.met for t in self.targets)

    @property
    def determined(self) -> np.ndarray:
        """Per parameter: True when the data (not the prior) set it (std below
        :data:`DETERMINED_FRACTION` of its box)."""
        return self.std_box <= DETERMINED_FRACTION

    @property
    def undetermined_combinations(self) -> list[dict]:
        """Combinations the targets do not fix: singular value below
        1 / :data:`DETERMINED_FRACTION` (unit-norm coefficients on the box coordinates)."""
        out = []
        names = [p.name for p in self.config.parameters]
        for s, v in zip(self.singular_values, self.combinations, strict=True):
            if s < 1.0 / DETERMINED_FRACTION:
                out.append({"singular_value": float(s), "combination": _combo(names, v)})
        return out

    def as_dict(self) -> dict:
        """JSON-ready report."""
        cfg = self.config
        names = [p.name for p in cfg.parameters]
        params = []
        for k, p in enumerate(cfg.parameters):
            params.append(
                {
                    "name": p.name,
                    "kind": p.kind,
                    "where": p.describe(),
                    "units": p.units,
                    "start": p.start,
                    "value": float(self.values[k]),
                    "bounds": [p.lower, p.upper],
                    "at_bound": bool(self.z[k] < 1e-3 or self.z[k] > 1 - 1e-3),
                    "std_box": _finite(self.std_box[k]),
                    "determined": bool(self.determined[k]),
                }
            )
        preds = []
        for k, pr in enumerate(cfg.predictions):
            g = self.predictions[k]
            d = {
                "name": pr.name,
                "input": pr.input,
                "output": pr.output,
                "frequency": pr.frequency,
                "mu": pr.mu,
                "flap_span": list(pr.flap_span) if pr.flap_span else None,
                "magnitude": _finite(abs(g)),
                "phase_deg": _finite(_phase(g)),
            }
            if self.ensemble:
                d["ensemble"] = self.ensemble["spread"][k]
            preds.append(d)
        ens = None
        if self.ensemble is not None:
            ens = {
                "requested": self.ensemble["requested"],
                "accepted": len(self.ensemble["members"]),
                "rejected": self.ensemble["rejected"],
                "members": [
                    {"values": dict(zip(names, m["values"], strict=True))}
                    for m in self.ensemble["members"]
                ],
                "parameter_range": self.ensemble["parameter_range"],
            }
        return {
            "config": cfg.file_name,
            "config_sha256": cfg.sha256,
            "date": self.date,
            "rotor": self.rotor.summary(),
            "met": self.met,
            "hold": (
                None
                if cfg.hold is None
                else {**dataclasses.asdict(cfg.hold), "scale": self.hold_scale}
            ),
            "parameters": params,
            "targets": [t.as_dict() for t in self.targets],
            "identifiability": {
                "singular_values": [float(s) for s in self.singular_values],
                "combinations": [_combo(names, v) for v in self.combinations],
                "determined_threshold": 1.0 / DETERMINED_FRACTION,
                "undetermined": self.undetermined_combinations,
                "correlations": [[_finite(c) for c in row] for row in self.correlations],
            },
            "predictions": preds,
            "ensemble": ens,
            "fits": [
                {
                    "start": [float(v) for v in f.z0],
                    "cost": f.cost,
                    "met": f.met,
                    "evaluations": f.evaluations,
                    "status": f.status,
                }
                for f in self.fits
            ],
            "evaluations": dict(self.evaluations),
        }

    def text(self) -> str:
        """Readable report."""
        cfg = self.config
        lines = [
            f"calibration {cfg.file_name} -> {self.rotor.name}: "
            + ("all targets met" if self.met else "TARGETS NOT MET"),
            "",
            "parameters (box = plausible bounds; std in box widths, targets at their tolerances;",
            "set by data: the targets pin it within a quarter of its box; set by PRIOR: other",
            "parameters can compensate, the prior toward the start holds it)",
            f"  {'name':<20} {'kind / where':<34} {'start':>10} {'value':>10}  "
            f"{'bounds':<21} {'std':>6}  set by",
        ]
        for k, p in enumerate(cfg.parameters):
            flag = "data" if self.determined[k] else "PRIOR (undetermined)"
            if self.z[k] < 1e-3 or self.z[k] > 1 - 1e-3:
                flag += ", at bound"
            bounds = f"[{p.lower:.4g}, {p.upper:.4g}]"
            lines.append(
                f"  {p.name:<20} {p.describe():<34} {p.start:>10.4g} {self.values[k]:>10.4g}  "
                f"{bounds:<21} {self.std_box[k]:>6.3f}  {flag}"
            )
        if cfg.hold is not None:
            lines.append(
                f"  hold: {cfg.hold.table} x {self.hold_scale:.5g} keeps {cfg.hold.mode} at "
                f"{cfg.hold.frequency:g}/rev"
            )
        lines += ["", "targets (residual 1 = at the tolerance)"]
        for tr in self.targets:
            t = tr.target
            res = ", ".join(f"{r:+.2f}" for r in tr.residual)
            mark = "ok " if tr.met else "NOT"
            lines.append(f"  {mark} {t.name:<44} {tr.describe()}  [{res}]")
        names = [p.name for p in cfg.parameters]
        lines += [
            "",
            "identifiability: singular values of the target Jacobian (tolerances per box width;"
            f" determined when >= {1 / DETERMINED_FRACTION:g})",
        ]
        for s, v in zip(self.singular_values, self.combinations, strict=True):
            combo = " ".join(f"{c:+.2f} {n}" for n, c in _combo(names, v).items())
            tag = "determined" if s >= 1 / DETERMINED_FRACTION else "UNDETERMINED"
            lines.append(f"  {s:10.3g}  {tag:<12}  {combo}")
        strong = []
        n = len(names)
        for i in range(n):
            for j in range(i + 1, n):
                c = self.correlations[i, j]
                if abs(c) >= 0.7:
                    strong.append(f"{names[i]}~{names[j]} {c:+.2f}")
        lines.append("  strong correlations (|r| >= 0.7): " + (", ".join(strong) or "none"))
        if cfg.predictions:
            lines += ["", "predictions (not fitted)"]
            for k, pr in enumerate(cfg.predictions):
                g = self.predictions[k]
                row = f"  {pr.name:<44} |G| {abs(g):.4g}  phase {_phase(g):7.1f}"
                if self.ensemble and self.ensemble["members"]:
                    sp = self.ensemble["spread"][k]
                    row += (
                        f"   ensemble |G| {sp['magnitude_min']:.4g}-{sp['magnitude_max']:.4g}"
                        f", phase {sp['phase_min_deg']:.1f} to {sp['phase_max_deg']:.1f}"
                    )
                lines.append(row)
        if self.ensemble is not None:
            e = self.ensemble
            lines += [
                "",
                f"ensemble: {len(e['members'])} of {e['requested']} fits from random prior "
                f"centres meet every target ({e['rejected']} rejected)",
            ]
            for name, rng in e["parameter_range"].items():
                lines.append(f"  {name:<16} {rng[0]:.4g} to {rng[1]:.4g}")
        ev = self.evaluations
        lines += [
            "",
            f"cost: {ev['evaluations']} model evaluations ({ev['blade_solves']} blade eigen-"
            f"solves, {ev['structures_reused']} structures reused), {ev['seconds']:.1f} s; "
            f"ensemble {ev.get('ensemble_evaluations', 0)} more",
        ]
        return "\n".join(lines)

    def write_rotor(self, path: str | Path) -> Path:
        """Write the calibrated rotor as a rotor TOML file (loadable by
        :func:`hhc.models.load_rotor`) whose header records the config, its SHA-256, the
        date, the parameters with their plausible bounds and the targets met.

        Parameters
        ----------
        path : str or Path
            Output file.

        Returns
        -------
        Path
            The written file.

        Raises
        ------
        CalibrationError
            When the fit does not meet its targets (no file is written).
        """
        if not self.met:
            raise CalibrationError(
                f"{self.config.source}: refusing to write {path}: targets not met", self
            )
        text = rotor_toml(self)
        check = rotor_from_dict(parse_toml(text, str(path), error=RotorInputError), str(path))
        _verify_written(self, check)
        return write_text(Path(path), text)


def _combo(names, v) -> dict:
    v = np.asarray(v, dtype=float)
    k = int(np.argmax(np.abs(v)))
    v = v if v[k] >= 0 else -v
    order = np.argsort(-np.abs(v))
    return {names[i]: round(float(v[i]), 3) for i in order if abs(v[i]) >= 0.05}


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


# -- writing the rotor file ----------------------------------------------------------------------
def rotor_toml(result: CalibrationResult) -> str:
    """The rotor-file text of a calibration result.

    Parameters
    ----------
    result : CalibrationResult

    Returns
    -------
    str
        Header comments (config name and SHA-256, date, the config's notes, the fitted
        parameters with their bounds, the targets met, the identifiability) and the rotor file
        of :func:`hhc.models.properties.rotor_file_text` (file units, 7 significant digits).
    """
    cfg = result.config
    out = [
        f"{cfg.name}: calibrated by hhc.models.calibrate on {result.date}.",
        f"Config: {cfg.file_name}",
        f"  sha256 {cfg.sha256 or 'n/a'}",
        f"Reproduce: hhc calibrate {cfg.file_name} -o <this file>",
        "",
    ]
    out += cfg.notes.strip().splitlines() + ([""] if cfg.notes.strip() else [])
    out.append("Fitted parameters: value [plausible bounds] units (start; std in box widths):")
    for k, par in enumerate(cfg.parameters):
        out.append(f"  {par.name} ({par.describe()})")
        out.append(
            f"      = {result.values[k]:.5g} [{par.lower:g}, {par.upper:g}] "
            f"{PARAMETER_KINDS[par.kind]['short']} (start {par.start:.4g}; "
            f"std {result.std_box[k]:.2g})"
        )
    if cfg.hold is not None:
        out.append(
            f"  {cfg.hold.table}: start table x {result.hold_scale:.5g} (holds {cfg.hold.mode} "
            f"at {cfg.hold.frequency:g}/rev)"
        )
    out.append("Targets met (model vs target, tolerance):")
    out += [f"  {tr.target.name}: {tr.describe()}" for tr in result.targets]
    names = [par.name for par in cfg.parameters]
    out += [
        "Identifiability: singular values of the target Jacobian (tolerances per box width;",
        f"determined when >= {1 / DETERMINED_FRACTION:g}) and their leading combinations:",
    ]
    for sv, v in zip(result.singular_values, result.combinations, strict=True):
        tag = "determined" if sv >= 1 / DETERMINED_FRACTION else "NOT determined"
        combo = _combo(names, v)
        lead = ", ".join(f"{c:+.2f} {n}" for n, c in list(combo.items())[:3])
        out.append(f"  {sv:9.3g} {tag}: {lead}")
    desc = (
        f"{cfg.name}, calibrated from {cfg.file_name} on {result.date}; "
        f"{len(result.targets)} targets met"
    )
    return rotor_file_text(result.rotor, header="\n".join(out), description=desc)


def _verify_written(result: CalibrationResult, props: RotorProperties) -> None:
    """The written (rounded) rotor must still meet every target."""
    missed = [tr.target.name for tr in evaluate_targets(result.config, props) if not tr.met]
    if missed:
        raise CalibrationError(
            f"{result.config.source}: the rounded rotor file misses target(s) {missed}; "
            "tighten the fit (the targets sit on their tolerances)",
            result,
        )


def rotor_at(config: CalibrationConfig, values: Sequence[float] | dict) -> RotorProperties:
    """The config's start blade with the parameters set to ``values`` (and the hold applied).

    Parameters
    ----------
    config : CalibrationConfig
    values : sequence of float (one per parameter, config order) or dict name -> value
        In the units of :data:`PARAMETER_KINDS`; missing names keep their start values.

    Returns
    -------
    RotorProperties

    Raises
    ------
    RotorInputError
        An unknown parameter name, a wrong count, or a value outside the parameter's bounds.
    """
    params = config.parameters
    if isinstance(values, dict):
        unknown = sorted(set(values) - {p.name for p in params})
        if unknown:
            raise RotorInputError(
                f"unknown parameter(s) {unknown}; allowed: {[p.name for p in params]}"
            )
        x = [float(values.get(p.name, p.start)) for p in params]
    else:
        x = [float(v) for v in values]
        if len(x) != len(params):
            raise RotorInputError(f"give {len(params)} parameter values; got {len(x)}")
    for p, v in zip(params, x, strict=True):
        if not p.lower <= v <= p.upper:
            raise RotorInputError(
                f"parameter {p.name} = {v:g} outside its bounds [{p.lower:g}, {p.upper:g}]"
            )
    prob = _Problem(config)
    z = np.array([p.to_box(v) for p, v in zip(params, x, strict=True)])
    ev = prob.evaluate(z)
    if ev.structure is None:
        raise ModelError(f"{config.source}: {prob.last_failure}")
    return ev.props


def evaluate_targets(config: CalibrationConfig, rotor: RotorProperties) -> list[TargetResult]:
    """The config's targets evaluated on a given rotor (no fit): one :class:`TargetResult`
    each.  Used to check a shipped rotor file against its config.

    Parameters
    ----------
    config : CalibrationConfig
    rotor : RotorProperties

    Returns
    -------
    list of TargetResult
    """
    ev = _Problem(config, fixed=rotor).evaluate(np.zeros(0))
    return _target_results(config, ev)


def _target_results(cfg: CalibrationConfig, ev: _Eval) -> list[TargetResult]:
    out, k = [], 0
    for t, v in zip(cfg.targets, ev.values, strict=True):
        r = tuple(float(x) for x in ev.raw[k : k + t.n_residuals])
        k += t.n_residuals
        out.append(TargetResult(t, v, r, bool(v is not None and all(abs(x) <= 1 for x in r))))
    return out


# -- the entry point ------------------------------------------------------------------------------
def calibrate(
    config: CalibrationConfig | str | Path,
    *,
    ensemble: int = 0,
    progress: Callable[[str], None] | None = None,
    strict: bool = True,
) -> CalibrationResult:
    """Fit the config's parameters to its targets and report how well they are determined.

    Procedure: the start blade and ``screen`` quasi-random (Sobol) points of the parameter box
    are evaluated; local bounded least-squares fits (scipy TRF, forward-difference Jacobian)
    run from the start and from the best ``starts - 1`` screened points, each with the prior
    toward the start blade; the fit of lowest cost is kept.  The whole calibration stays within
    ``max_evaluations`` model evaluations (each: the blade structure, or its reuse when only
    the tip loss changed, plus every model and response the targets need).

    Parameters
    ----------
    config : CalibrationConfig, or a config file path
    ensemble : int
        K > 0 adds K fits, each started at and regularized toward its own random point of the
        box (a randomized prior), with the targets as a feasibility condition (every residual
        within :data:`ENSEMBLE_BAND` of its tolerance counts zero): each member is the blade
        nearest its random point that meets the targets.  Those meeting every target form the
        ensemble whose spread is reported for the prediction points.
    progress : callable(str) or None
        Receives one line per stage (screening, each fit, the ensemble).
    strict : bool
        Raise :class:`CalibrationError` when the best fit misses a target (default); with
        False the result is returned with ``met = False``.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    RotorInputError
        A bad config (see :func:`load_calibration`).
    CalibrationError
        The best fit misses a target (``strict``); ``.result`` holds its report.
    """
    cfg = load_calibration(config) if isinstance(config, str | Path) else config
    ensemble = check_int("ensemble", ensemble, 0, error=RotorInputError)
    # each member keeps its parameters, values and predictions (~1 KiB with the dicts), its
    # centre an n-vector: refused before the centres are drawn
    check_memory(
        ensemble * (1024.0 + 24.0 * len(cfg.parameters)),
        f"an ensemble of {ensemble} members",
        "ask for fewer members (--ensemble K)",
    )
    say = progress or (lambda _msg: None)
    t0 = time.perf_counter()
    prob = _Problem(cfg)
    start_ev = prob.evaluate(prob.z_start)
    _check_start(prob, start_ev)
    say(
        f"start blade: cost {prob.cost(start_ev):.4g}, "
        f"{int(np.sum(np.abs(start_ev.raw) <= 1))}/{start_ev.raw.size} residuals within tolerance"
    )
    n = prob.n
    report_cost = n + 1
    screen = _screen_points(n, min(cfg.screen, max(0, cfg.max_evaluations // 4)), cfg.seed, 1)
    scored = []
    for z in screen:
        try:
            ev = prob.evaluate(z)
        except ModelError:
            continue
        scored.append((0.5 * float(ev.data @ ev.data), z))
    scored.sort(key=lambda s: s[0])
    starts = [prob.z_start] + [z for _, z in scored[: cfg.starts - 1]]
    say(f"screened {len(screen)} points; {len(starts)} local fits")
    fits = []
    for k, z0 in enumerate(starts):
        remaining = cfg.max_evaluations - prob.evaluations - report_cost
        budget = remaining // (len(starts) - k)
        if budget < n + 2:
            break
        fit = _local_fit(prob, z0, prob.z_start, budget)
        fits.append(fit)
        say(
            f"fit {k + 1}/{len(starts)}: cost {fit.cost:.4g}, "
            f"{'targets met' if fit.met else 'targets not met'}, {fit.evaluations} "
            f"evaluations ({fit.status})"
        )
    if not fits:
        raise CalibrationError(
            f"{cfg.source}: [calibration] max_evaluations = {cfg.max_evaluations} leaves no "
            f"budget for a fit of {n} parameters; raise it"
        )
    best = min(fits, key=lambda f: (not f.met, f.cost))
    ev = prob.evaluate(best.z)
    J = prob.jacobian(best.z)
    counts = {
        "evaluations": prob.evaluations,
        "blade_solves": prob.blade_solves,
        "structures_reused": prob.structures_reused,
        "failed_points": prob.failures,
        "seconds": time.perf_counter() - t0,
        "budget": cfg.max_evaluations,
    }
    ens = None
    if ensemble:
        ens = _ensemble(prob, ensemble, say)
        counts["ensemble_evaluations"] = prob.evaluations - counts["evaluations"]
        counts["ensemble_seconds"] = time.perf_counter() - t0 - counts["seconds"]
    result = _result(cfg, prob, best, ev, J, fits, ens, counts)
    if strict and not result.met:
        bad = [
            f"'{tr.target.name}' (residual {max(abs(r) for r in tr.residual):.2f})"
            for tr in result.targets
            if not tr.met
        ]
        raise CalibrationError(
            f"{cfg.source}: the calibration did not converge to its targets: {', '.join(bad)} "
            "outside tolerance (residual 1 = at the tolerance) after "
            f"{prob.evaluations} evaluations; add or free parameters, widen their bounds, "
            "relax the tolerances or raise [calibration] max_evaluations",
            result,
        )
    return result


def _check_start(prob: _Problem, ev: _Eval) -> None:
    """The start blade must be buildable and produce every target (a mode label, node or
    input it lacks is a config error)."""
    cfg = prob.cfg
    if ev.structure is None:
        raise ModelError(f"{cfg.source}: the start blade cannot be built: {prob.last_failure}")
    labels = ev.structure.modes.labels
    for i, (t, v) in enumerate(zip(cfg.targets, ev.values, strict=True)):
        if v is not None:
            continue
        where = f"[[target]] #{i + 1} ('{t.name}')"
        if t.mode not in labels:
            msg = (
                f"the start blade has no mode '{t.mode}' among its {cfg.n_modes} lowest "
                f"({', '.join(labels)}); raise [calibration] n_modes or pick one of those"
            )
        else:
            n = ev.structure.modes.nodes_r[labels.index(t.mode)].size
            msg = f"mode '{t.mode}' of the start blade has {n} node(s); node = {t.node} is not one"
        raise file_error(RotorInputError, cfg.source, where, msg)


def _ensemble(prob: _Problem, k: int, say) -> dict:
    cfg = prob.cfg
    centers = _screen_points(prob.n, k, cfg.seed, 2)
    members, rejected = [], 0
    for i, c in enumerate(centers):
        fit = _local_fit(prob, c, c, cfg.member_evaluations, band=ENSEMBLE_BAND)
        if fit.met:
            ev = prob.evaluate(fit.z)
            members.append(
                {
                    "z": fit.z,
                    "values": prob.physical(fit.z).tolist(),
                    "predictions": prob.predictions(ev),
                }
            )
        else:
            rejected += 1
        say(f"ensemble member {i + 1}/{k}: {'accepted' if fit.met else 'rejected'}")
    return {"requested": k, "members": members, "rejected": rejected}


def _result(cfg, prob, best, ev, J, fits, ens, counts) -> CalibrationResult:
    n = prob.n
    U, s, Vt = np.linalg.svd(J, full_matrices=False) if J.size else (None, np.zeros(0), None)
    if Vt is None or Vt.shape[0] < n:
        # fewer residuals than parameters: pad with null directions
        full_V = np.linalg.svd(np.vstack([J, np.zeros((n, n))]))[2]
        s = np.concatenate([s, np.zeros(n - s.size)])
        Vt = full_V
    # a zero prior leaves exact null directions singular: a tiny floor keeps them finite
    # (and flagged: their std is then ~1e6 box widths)
    H = J.T @ J + max(cfg.prior**2, 1e-12) * np.eye(n)
    C = np.linalg.inv(H)
    std = np.sqrt(np.diag(C))
    corr = C / np.outer(std, std)
    preds = tuple(prob.predictions(ev))
    if ens is not None:
        all_preds = [preds] + [tuple(m["predictions"]) for m in ens["members"]]
        spread = []
        for k in range(len(cfg.predictions)):
            mags = np.array([abs(p[k]) for p in all_preds])
            ph = np.array([_phase(p[k]) for p in all_preds])
            ref = ph[0]
            ph = ref + np.array([_wrap(v - ref) for v in ph])  # unwrap around the fit
            spread.append(
                {
                    "magnitude_min": float(mags.min()),
                    "magnitude_max": float(mags.max()),
                    "magnitude_std": float(mags.std()),
                    "phase_min_deg": float(ph.min()),
                    "phase_max_deg": float(ph.max()),
                    "phase_std_deg": float(ph.std()),
                    "n": int(mags.size),
                }
            )
        vals = np.array([prob.physical(best.z)] + [m["values"] for m in ens["members"]])
        ens = dict(ens)
        ens["spread"] = spread
        ens["parameter_range"] = {
            p.name: [float(vals[:, j].min()), float(vals[:, j].max())]
            for j, p in enumerate(cfg.parameters)
        }
    return CalibrationResult(
        config=cfg,
        rotor=ev.props.replace(name=cfg.name),
        z=best.z.copy(),
        values=prob.physical(best.z),
        targets=tuple(_target_results(cfg, ev)),
        predictions=preds,
        singular_values=s,
        combinations=Vt,
        std_box=std,
        correlations=corr,
        fits=tuple(fits),
        ensemble=ens,
        evaluations=counts,
        hold_scale=ev.hold_scale,
        date=datetime.date.today().isoformat(),
    )

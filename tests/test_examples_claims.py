"""Every example scenario runs, and the numbers its comments state are what it does (issue 21,
item 3).

Each test names the file and quotes the claim it checks.  The references are the claims
themselves (a comment's rounded number, checked to its last stated digit) and, where a claim
follows from physics or algebra, that independent calculation: the hover disturbance's
vibration index from its three amplitudes, the open-loop flap's blade-frame amplitude from the
second-order actuator at 3/rev, the open-loop hub-load change as the T-matrix column, the
resonant compensator's per-revolution factor exp(-gain/2 * 2 pi), and the leaky integrator's
fixed point leak / (gain + leak).  Variants a comment suggests ("set name = ... and delete the
... line") are made by editing the file's text exactly as it says.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import hhc
from hhc.analysis.identify import identification_history
from hhc.studies.scenario import plant_of

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SCENARIOS = sorted(p.name for p in EXAMPLES.glob("*.toml"))

_RUNS: dict[tuple, object] = {}


def _run(name: str, text_edits: tuple = (), tmp: Path | None = None):
    """Run an example (cached per file and edits); ``text_edits`` are (regex, replacement)
    applied to the file's text, the way a user edits it, written beside a copy."""
    key = (name, text_edits)
    if key not in _RUNS:
        path = EXAMPLES / name
        if text_edits:
            assert tmp is not None
            text = path.read_text()
            for pattern, repl in text_edits:
                text, n = re.subn(pattern, repl, text, flags=re.M)
                assert n == 1, f"{name}: the edit {pattern!r} matched {n} lines"
            path = tmp / f"{len(_RUNS)}_{name}"
            path.write_text(text)
        _RUNS[key] = hhc.run_scenario(hhc.load_scenario(path))
    return _RUNS[key]


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    return tmp_path_factory.mktemp("examples")


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_example_scenario_runs_within_its_limits(name, tmp):
    """Each example runs as shipped; none of them exceeds an actuator limit."""
    run = _run(name)
    assert run.summary["revolutions"] > 0
    assert all(v == 0 for v in run.summary["limit_violations"].values())


# -- forward_flight_allocation.toml ------------------------------------------------------------

FFA = "forward_flight_allocation.toml"
AS_HHC = ((r'^name = "allocation"', 'name = "hhc"'), (r"^constraint = .*\n", ""))
DOUBLED = ((r"^amplitude_g = \[0.12, 0.06, 0.06\]", "amplitude_g = [0.24, 0.12, 0.12]"),)


def test_forward_flight_allocation_within_authority(tmp):
    """ "cancelling it takes a 4.7 deg peak (trim included), so the limit never binds and the
    allocation reduces the vibration by 99.93 %, exactly as plain HHC does (set name = "hhc"
    below and delete the allocation-only `constraint` line: the same 99.93 % at the same
    4.7 deg)"."""
    alloc, plain = _run(FFA), _run(FFA, AS_HHC, tmp)
    for r in (alloc, plain):
        assert round(r.vibration_reduction_percent, 2) == 99.93
        assert round(r.peak_deflection_deg["servoflap"], 1) == 4.7
        assert r.limit_violations["servoflap"] == 0
    assert alloc.scenario.controller.name == "allocation"
    assert plain.scenario.controller.name == "hhc"
    # "exactly as": the limit never binds, so the two loops are the same to round-off
    assert math.isclose(
        alloc.final_vibration_g, plain.final_vibration_g, rel_tol=1e-6, abs_tol=1e-12
    )


def test_forward_flight_allocation_at_twice_the_disturbance(tmp):
    """ "The limit binds at twice this disturbance: cancelling would take about 9 deg, which
    plain HHC commands anyway (over the limit in 38 of the 40 revolutions, 99.93 %);
    "hhc-clipped" stays inside the limit by clipping its command (61 %); the allocation
    stays inside too and reduces the vibration the most (63 %)"."""
    clipped_edit = ((r'^name = "allocation"', 'name = "hhc-clipped"'), AS_HHC[1])
    plain = _run(FFA, DOUBLED + AS_HHC, tmp)
    clipped = _run(FFA, DOUBLED + clipped_edit, tmp)
    alloc = _run(FFA, DOUBLED, tmp)
    assert round(plain.peak_deflection_deg["servoflap"]) == 9
    assert plain.limit_violations["servoflap"] == 38 and plain.summary["revolutions"] == 40
    assert round(plain.vibration_reduction_percent, 2) == 99.93
    assert round(clipped.vibration_reduction_percent) == 61
    assert round(alloc.vibration_reduction_percent) == 63
    for r in (clipped, alloc):
        assert r.limit_violations["servoflap"] == 0
        assert r.peak_deflection_deg["servoflap"] <= 5.0
    assert alloc.vibration_reduction_percent > clipped.vibration_reduction_percent


# -- hover_servoflap_hhc.toml ------------------------------------------------------------------


def test_hover_servoflap_hhc():
    """ "0.04 g of thrust and 0.03 g of pitch and roll moment" (vibration index, the RMS of
    the three: sqrt(0.04^2 + 2 x 0.03^2)); "with alpha = 0.5 the quasi-static loop halves the
    error at every update (spectral radius 0.5); the exact loop ... has radius 0.516"."""
    r = _run("hover_servoflap_hhc.toml")
    assert math.isclose(r.baseline_vibration_g, math.sqrt(0.04**2 + 2 * 0.03**2), rel_tol=1e-9)
    assert math.isclose(r.summary["quasi_static_spectral_radius"], 0.5, abs_tol=1e-9)
    assert round(r.predicted_spectral_radius, 3) == 0.516


# -- identified_hhc_drift.toml and identified_hhc.py -------------------------------------------

DRIFT = "identified_hhc_drift.toml"


def test_identified_hhc_rejects_the_step_and_beats_the_global_model(tmp):
    """ "the controller rejects the step at revolution 100 (x 1.5 amplitude, +60 deg phase)
    within a few updates" and "(The global model ... does much worse here ...)"."""
    r = _run(DRIFT)
    v = r.simulation.vibration  # index k: revolution k + 1
    before = float(np.mean(v[90:100]))
    jump = float(np.max(v[100:102]))
    assert jump > 5 * before  # the step is seen ...
    assert float(np.mean(v[106:110])) < 2 * before  # ... and rejected within 3 updates
    glob = _run(DRIFT, ((r'^model = "difference".*$', 'model = "global"'),), tmp)
    assert glob.final_vibration_g > 3 * r.final_vibration_g


def test_identified_hhc_t_estimate_converges_within_about_25_revolutions():
    """identified_hhc.py: "The T estimate converges within about 25 revolutions": from an
    error above 100 % it reaches its plateau (within 1.5 x the median error of the updates
    from revolution 25 to the step) by revolution 25."""
    ident = identification_history(_run(DRIFT))
    revs, err = np.asarray(ident.revolutions), np.asarray(ident.relative_error)
    plateau = float(np.median(err[(revs >= 25) & (revs < 100)]))
    assert err[0] > 1.0
    assert err[revs <= 25][-1] < 1.5 * plateau
    assert err[revs <= 11][-1] > 3 * plateau  # not already converged long before


# -- open_loop.toml ----------------------------------------------------------------------------


def test_open_loop_flap_moves_the_hub_by_the_tmatrix_column():
    """ "the flap plays a fixed 1 deg 3/rev collective command (eta_0_3c) ... see how one
    harmonic input moves the hub loads (the columns of the T-matrix) and how the fixed-frame
    3/rev collective input appears as a 3/rev deflection in the blade frame"."""
    r = _run("open_loop.toml")
    sim = r.simulation
    _, dp = plant_of(r.scenario)
    T = dp.tmatrix()
    dz = sim.harmonics[-1] - sim.baseline_harmonics[-1]  # steady: 20 revolutions
    np.testing.assert_allclose(dz, T[:, 0], rtol=0, atol=1e-9 * np.abs(T[:, 0]).max())
    # every blade: a 3/rev deflection of 1 deg through the 10/rev, zeta 0.7 actuator
    act = r.scenario.actuators
    w = 10.0  # bandwidth_per_rev of the default servoflap actuator (hhc.core.plant)
    assert dp.plant.group("servoflap").actuator.bandwidth_per_rev == w
    zeta = dp.plant.group("servoflap").actuator.damping
    gain = abs(w**2 / (w**2 - 9 + 2j * zeta * w * 3))
    K = sim.steps_per_rev
    last = sim.blade_deflection["servoflap"][:, -K:]
    amp = np.abs(np.fft.rfft(last, axis=1)) * 2 / K
    assert act == "servoflap"
    # the zero-order hold of the 3/rev command at 64 steps: sinc(3 pi / 64) = 0.996
    np.testing.assert_allclose(amp[:, 3], gain, rtol=1e-2)
    assert np.all(np.delete(amp, 3, axis=1) < 1e-3 * amp[:, 3:4])


# -- pycontrol_resonant.toml -------------------------------------------------------------------


def test_pycontrol_resonant_converges_by_its_stated_factor():
    """ "gain = 0.3  # harmonics converge like exp(-0.15 psi): x 0.39 per revolution"."""
    r = _run("pycontrol_resonant.toml")
    gain = r.scenario.controller.option("gain")
    factor = math.exp(-gain / 2 * 2 * math.pi)
    assert round(factor, 2) == 0.39
    v = r.simulation.vibration
    ratios = v[2:12] / v[1:11]  # after the first revolution's actuator transient
    assert abs(float(np.median(ratios)) / factor - 1) < 0.03


# -- swashplate_lqg.toml -----------------------------------------------------------------------


def test_swashplate_lqg_rejects_the_3_rev_loads_exactly():
    """ "the LQG controller runs at every sample (64 per revolution) ... the 3/rev hub loads
    are rejected exactly whenever the sampled closed loop is stable"."""
    r = _run("swashplate_lqg.toml")
    assert r.summary["steps_per_rev"] == 64
    rho = r.summary["closed_loop_spectral_radius"]
    assert rho is not None and rho < 1.0
    assert r.final_vibration_g < 1e-12 * r.baseline_vibration_g


# -- user_controller.toml ----------------------------------------------------------------------


def test_user_controller_settles_at_its_fixed_point():
    """ "the vibration keeps leak / (gain + leak) = 1.96 % of the open loop (a 98.04 %
    reduction)"."""
    r = _run("user_controller.toml")
    opt = r.scenario.controller.option
    kept = opt("leak") / (opt("gain") + opt("leak"))
    assert round(100 * kept, 2) == 1.96
    assert round(r.vibration_reduction_percent, 2) == 98.04
    assert math.isclose(r.final_vibration_g / r.baseline_vibration_g, kept, rel_tol=1e-6)


# -- sweep_dask.py -----------------------------------------------------------------------------


def test_sweep_dask_flap_claims():
    """sweep_dask.py: "where it can cancel the disturbance (mu <= 0.1) it needs 1.7-1.8 times
    the deflection of the 0.6-0.8 R flap; from mu = 0.2 on ... the clipped HHC holds it at the
    limit" and "The 0.6-0.8 R flap cancels the disturbance at every mu (a residual below
    1e-5 % of the open loop after 30 revolutions); the 0.8-1.0 R flap, at its limit, leaves 0.7 % at
    mu = 0.2 and 15-24 % at mu = 0.3-0.4".  The same sweep, serially (rows identical on
    dask: tests/test_sweep.py)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("sweep_dask_example", EXAMPLES / "sweep_dask.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # defines BASE and GRID (the sweep runs under __main__)
    rows = hhc.sweep(module.BASE, module.GRID, workers=1, progress=False).rows
    by = {(r["mu"], r["flap_span"]): r for r in rows}
    limit = by[0.0, "0.6-0.8"]["limit_servoflap_deg"]
    assert limit == 5.0
    for mu in (0.0, 0.1):
        ratio = by[mu, "0.8-1.0"]["peak_servoflap_deg"] / by[mu, "0.6-0.8"]["peak_servoflap_deg"]
        assert 1.65 <= ratio < 1.85, (mu, ratio)
    for mu in (0.2, 0.3, 0.4):
        assert by[mu, "0.8-1.0"]["peak_servoflap_deg"] > 0.99 * limit
        assert by[mu, "0.8-1.0"]["peak_servoflap_deg"] <= limit
    for mu in module.GRID["mu"]:
        assert 100 - by[mu, "0.6-0.8"]["vibration_reduction_percent"] < 1e-5
    assert round(100 - by[0.2, "0.8-1.0"]["vibration_reduction_percent"], 1) == 0.7
    for mu in (0.3, 0.4):
        assert 15 <= round(100 - by[mu, "0.8-1.0"]["vibration_reduction_percent"]) <= 24


# -- model_tour.py -----------------------------------------------------------------------------


def test_model_tour_authority_map_claims():
    """model_tour.py: "The best centre sits just inboard of the first elastic flap mode's
    node and hardly moves with mu; root pitch, beside it, needs more degrees than the best
    flap for the same 0.1 g" (the example's own call, the default grid)."""
    from hhc.analysis.thrust import authority_map
    from hhc.models import rotor_structure

    amap = authority_map(rotor_structure("ch47-model"))
    best = np.asarray(amap.best_centres, dtype=float)
    step = float(np.min(np.diff(amap.flap_centres)))
    assert amap.node_r is not None
    assert np.all(best < amap.node_r) and np.all(amap.node_r - best <= 0.1)  # just inboard
    assert best.max() - best.min() <= step + 1e-12  # hardly moves: within one grid cell
    flap_deg, root_deg = amap.deg_for()
    cols = [int(np.argmin(np.abs(amap.flap_centres - b))) for b in best]
    at_best = np.array([flap_deg[i, c] for i, c in enumerate(cols)])
    assert np.all(np.asarray(root_deg) > at_best)

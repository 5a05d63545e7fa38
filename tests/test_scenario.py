"""Scenario files, ``hhc run`` and the simulation plots.

Physics checks first: an open-loop input equal to -T^-1 z0 (T of the discretized plant, z0 the
hub disturbance in g units) cancels the disturbance; fixed-gain HHC removes > 90 % of a 0.05 g
CT disturbance on the model CH-47 at mu = 0.2 within the servoflap's +-5 deg.  Then every
example runs, every controller of the registry builds, every invalid scenario raises a
ScenarioError naming the file and field (and ``hhc run`` turns it into exit code 2), and the
plot handles have the expected axes and lines.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import shutil
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from hhc.cli import build_parser, main
from hhc.controllers.registry import CONTROLLERS
from hhc.errors import ScenarioError
from hhc.studies.run import RunResult, run_scenario
from hhc.studies.run import summary_text as format_summary
from hhc.studies.scenario import Scenario, build, load_scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))
EXPECTED_EXAMPLES = {
    "hover_servoflap_hhc",
    "forward_flight_allocation",
    "swashplate_lqg",
    "identified_hhc_drift",
    "open_loop",
}
SUMMARY_KEYS = {
    "baseline_vibration_g",
    "final_vibration_g",
    "vibration_reduction_percent",
    "peak_deflection_deg",
    "limit_deg",
    "limit_violations",
    "revolutions",
    "controller",
    "converged_rev",
    "predicted_spectral_radius",
    "events",
}


def _require_controller(name: str) -> None:
    """Skip (with the reason) when the module a controller needs is not importable yet."""
    if ":" in name:  # a user controller beside the example: loading the scenario imports it
        return
    module = CONTROLLERS[name].module
    if module is None:
        return
    try:
        importlib.import_module(module)
    except ImportError as exc:
        pytest.skip(f"controller {name!r} needs {module}, not importable yet: {exc}")


def _controller_of(path: Path) -> str:
    with path.open("rb") as f:
        return tomllib.load(f).get("controller", {}).get("name", "none")


def _base(**controller) -> dict:
    """ch47-model, mu = 0.2, servoflap, 0.05 g CT hub disturbance, on the LTI plant the
    controllers are designed on (the loop algebra of these tests assumes the exact model;
    tests/test_truth.py runs the periodic rotor)."""
    d = {
        "rotor": {"name": "ch47-model"},
        "flight": {"mu": 0.2},
        "plant": {"model": "lti"},
        "actuators": {"use": "servoflap"},
        "disturbance": {"hub": {"amplitude_g": [0.05, 0.0, 0.0]}},
        "simulation": {"revolutions": 30},
    }
    if controller:
        d["controller"] = controller
    return d


# ----------------------------------------------------------------------------------------------
# physics
# ----------------------------------------------------------------------------------------------
def test_open_loop_inverse_cancels_disturbance():
    """u = -T^-1 z0 with T = discretize(plant).tmatrix() cancels the hub disturbance: the
    sampled-data loop realises exactly that T (ZOH commands, sampled outputs), so the residual
    is the actuator transient only, gone well before the final window."""
    d = _base()
    d["disturbance"]["hub"] = {"amplitude_g": [0.05, 0.02, 0.03], "phase_deg": [10, 120, -60]}
    plant, dp, _, dist, _ = build(scenario_from_dict(d, "cancel"))
    T = dp.tmatrix()
    z0 = dist.hub.coefficients(1)[0]  # g units, [CT_3c, CT_3s, CM_3c, ...]
    u = -np.linalg.solve(T, z0)
    d["controller"] = {"name": "open-loop", "u_deg": u.tolist()}
    res = run_scenario(scenario_from_dict(d, "cancel"))
    assert res.summary["vibration_reduction_percent"] > 99.9
    assert res.summary["final_vibration_g"] < 1e-3 * res.summary["baseline_vibration_g"]
    assert res.summary["controller"] == "open-loop"


def test_fixed_gain_hhc_reduces_ct_disturbance_mu02():
    res = run_scenario(scenario_from_dict(_base(name="hhc", alpha=0.5), "hhc-mu0.2"))
    s = res.summary
    assert s["vibration_reduction_percent"] > 90.0
    assert s["limit_violations"] == {"servoflap": 0}
    assert s["peak_deflection_deg"]["servoflap"] <= s["limit_deg"]["servoflap"]
    # the model is exact (T of the discretized plant): quasi-static rho = 1 - alpha; the exact
    # loop (one update per revolution, the rotor not settled) converges too
    assert s["quasi_static_spectral_radius"] == pytest.approx(0.5, abs=1e-9)
    assert 0.0 < s["predicted_spectral_radius"] < 1.0
    assert s["converged_rev"] is not None and s["converged_rev"] < 20


def test_model_phase_error_sets_spectral_radius():
    """Rotating the controller's model by phi gives rho = |1 - alpha e^{j phi}| (Wu = Wdu = 0),
    and the loop converges as predicted once each measurement is quasi-static: the dynamic
    inflow takes more than a revolution to settle, so two revolutions are skipped after every
    command change (with settle_revs = 0 this 40 deg error diverges)."""
    phi, alpha = 40.0, 1.0
    d = _base(name="hhc", alpha=alpha, model_phase_deg=phi, settle_revs=2)
    d["simulation"]["revolutions"] = 40
    res = run_scenario(scenario_from_dict(d, "phase"))
    expected = abs(1 - alpha * np.exp(1j * math.radians(phi)))
    assert res.summary["quasi_static_spectral_radius"] == pytest.approx(expected, rel=1e-9)
    assert res.summary["predicted_spectral_radius"] < 1.0  # the exact loop converges too
    assert res.summary["vibration_reduction_percent"] > 90.0


def test_allocation_respects_limit_when_authority_is_short():
    """A disturbance beyond the flap's authority (1.10x: the convex authority scale of this
    shape is 1.28 at 0.1 g CT on the calibrated blade, so 0.14 g): unconstrained HHC exceeds
    +-5 deg, the allocation controller stays within it (the limit is imposed on the actuator
    positions)."""
    _require_controller("allocation")
    d = _base()
    d["disturbance"]["hub"] = {"amplitude_g": [0.14, 0.07, 0.07], "phase_deg": [0, 45, 90]}
    d["simulation"]["revolutions"] = 25
    hhc = run_scenario(scenario_from_dict(dict(d, controller={"name": "hhc"}), "hhc"))
    assert hhc.summary["limit_violations"]["servoflap"] > 0
    alloc = run_scenario(
        scenario_from_dict(dict(d, controller={"name": "allocation", "alpha": 0.7}), "alloc")
    )
    s = alloc.summary
    assert s["limit_violations"] == {"servoflap": 0}
    assert 30.0 < s["vibration_reduction_percent"] < hhc.summary["vibration_reduction_percent"]


# ----------------------------------------------------------------------------------------------
# examples and registry
# ----------------------------------------------------------------------------------------------
def test_expected_examples_exist():
    assert EXPECTED_EXAMPLES <= {p.stem for p in EXAMPLES}


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(path):
    _require_controller(_controller_of(path))
    scenario = load_scenario(path)
    assert isinstance(scenario, Scenario)
    assert scenario.title, "examples carry a title"
    t0 = time.perf_counter()
    res = run_scenario(scenario)
    elapsed = time.perf_counter() - t0
    assert isinstance(res, RunResult)
    assert SUMMARY_KEYS <= set(res.summary)
    assert res.summary["revolutions"] == scenario.revolutions
    json.dumps(res.summary, allow_nan=False)  # plain JSON
    assert elapsed < 5.0, f"{path.name} took {elapsed:.2f} s (budget 5 s)"
    if scenario.controller.name != "open-loop":
        assert res.summary["vibration_reduction_percent"] > 50.0
        assert sum(res.summary["limit_violations"].values()) == 0


@pytest.mark.parametrize("name", sorted(CONTROLLERS), ids=sorted(CONTROLLERS))
def test_every_registered_controller_builds_and_runs(name):
    _require_controller(name)
    options = {"name": name}
    if name == "open-loop":
        options["u_deg"] = [0.1, 0.0, 0.0, 0.0, 0.0, 0.0]
    d = _base(**options)
    if name == "lqg":
        d["actuators"]["use"] = "swashplate"
    d["simulation"]["revolutions"] = 6
    sc = scenario_from_dict(d, f"registry-{name}")
    plant, dp, controller, dist, noise = build(sc)
    assert (controller is None) == (name == "none")
    assert dp.steps_per_rev == 64 and noise is None and dist.hub is not None
    res = run_scenario(sc)
    assert res.summary["controller"] == name
    has_rho = res.summary["predicted_spectral_radius"] is not None
    assert has_rho == CONTROLLERS[name].hhc_family
    rho_cl = res.summary["closed_loop_spectral_radius"]
    assert (rho_cl is not None) == (name == "lqg")
    if rho_cl is not None:
        assert rho_cl < 1.0


def test_identified_hhc_learns_from_identity_scaled_start():
    d = _base(
        name="hhc-rls",
        initial_T="identity-scaled",
        model="difference",
        forgetting=0.95,
        probing_deg=0.05,
        alpha=0.5,
        settle_revs=1,
    )
    d["simulation"]["revolutions"] = 80
    s = run_scenario(scenario_from_dict(d, "rls")).summary
    assert s["initial_spectral_radius"] > 1.0  # the initial guess alone would diverge
    assert s["predicted_spectral_radius"] < 1.0
    assert s["vibration_reduction_percent"] > 80.0


def test_kalman_identification_runs_with_noise():
    d = _base(name="hhc-kalman", probing_deg=0.05, alpha=0.5, settle_revs=1)
    d["noise"] = {"std_g": [0.001, 0.001, 0.001]}
    s = run_scenario(scenario_from_dict(d, "kalman")).summary
    assert s["vibration_reduction_percent"] > 80.0


def test_defaults_and_relative_rotor_path(tmp_path):
    rotor_dir = tmp_path / "rotors"
    rotor_dir.mkdir()
    shutil.copy(ROOT / "models" / "data" / "ch47-model.toml", rotor_dir / "my.toml")
    f = tmp_path / "s.toml"
    f.write_text('[rotor]\nname = "rotors/my.toml"\n[simulation]\nrevolutions = 3\n')
    sc = load_scenario(f)
    assert Path(sc.rotor) == (rotor_dir / "my.toml").resolve()
    assert sc.actuators == "servoflap" and sc.steps_per_rev == 64 and sc.seed == 0
    assert sc.controller.name == "none" and sc.hub is None and sc.noise is None
    assert sc.flight.mu == 0.0 and sc.servoflap.limit_deg == 5.0
    assert sc.swashplate.limit_deg == 3.0
    res = run_scenario(sc)
    assert res.summary["baseline_vibration_g"] == 0.0
    assert res.summary["predicted_spectral_radius"] is None


def test_scenario_is_frozen_and_revolutions_override_validated():
    sc = scenario_from_dict(_base(), "frozen")
    with pytest.raises(AttributeError):
        sc.revolutions = 5  # type: ignore[misc]
    assert sc.with_values({"simulation.revolutions": 7}).revolutions == 7
    with pytest.raises(ScenarioError, match="revolutions"):
        sc.with_values({"simulation.revolutions": 0})


def test_both_actuators_need_an_input_weight():
    """With both actuators T is wide (2m = 12 > 2p = 6): the default (automatic) Wu picks
    among the inputs; an explicit Wu = Wdu = 0 leaves T'Wz T singular and is refused."""
    d = _base(name="hhc", wu=0.0)
    d["actuators"]["use"] = "both"
    with pytest.raises(ScenarioError, match=r"2m = 12.*2p = 6.*set wu or wdu > 0"):
        build(scenario_from_dict(d, "both"))
    del d["controller"]["wu"]
    s = run_scenario(scenario_from_dict(d, "both")).summary
    assert s["vibration_reduction_percent"] > 90.0


def test_both_actuators_and_named_open_loop_input():
    d = _base(name="open-loop", u_deg={"theta_0_3c": 0.2, "eta_0_3s": -0.5})
    d["actuators"] = {"use": "both", "swashplate": {"limit_deg": 2.0}}
    res = run_scenario(scenario_from_dict(d, "both"))
    assert set(res.summary["peak_deflection_deg"]) == {"swashplate", "servoflap"}
    assert res.summary["limit_deg"] == {"swashplate": 2.0, "servoflap": 5.0}
    u = res.simulation.u_history[-1]
    assert u[0] == 0.2 and u[7] == -0.5 and np.count_nonzero(u) == 2


# ----------------------------------------------------------------------------------------------
# errors
# ----------------------------------------------------------------------------------------------
GOOD = """
[rotor]
name = "ch47-model"
[flight]
mu = 0.1
[actuators.servoflap]
limit_deg = 5.0
[disturbance.hub]
amplitude_g = [0.05, 0.0, 0.0]
[controller]
name = "hhc"
[simulation]
revolutions = 5
"""

BAD = {
    "unknown-key": (
        GOOD.replace('name = "hhc"', 'name = "hhc"\nalpah = 0.5'),
        r"unknown key 'alpah' in \[controller\].*allowed keys: .*alpha",
    ),
    "unknown-key-nested": (
        GOOD.replace("limit_deg = 5.0", "limit_deg = 5.0\nlimit = 4"),
        r"unknown key 'limit' in \[actuators.servoflap\]",
    ),
    "unknown-section": (GOOD + "\n[planet]\nx = 1\n", r"unknown section or key 'planet'"),
    "missing-rotor": (
        GOOD.replace('[rotor]\nname = "ch47-model"', ""),
        r"missing required section \[rotor\]",
    ),
    "missing-simulation": (
        GOOD.replace("[simulation]\nrevolutions = 5", ""),
        r"missing required section \[simulation\]",
    ),
    "missing-revolutions": (
        GOOD.replace("revolutions = 5", "seed = 1"),
        r"\[simulation\] missing required key 'revolutions'",
    ),
    "negative-revolutions": (
        GOOD.replace("revolutions = 5", "revolutions = -3"),
        r"\[simulation\] revolutions: revolutions = -3 is outside the allowed range.*>= 1",
    ),
    "float-revolutions": (
        GOOD.replace("revolutions = 5", "revolutions = 2.5"),
        r"\[simulation\] revolutions: 2.5 is not an integer",
    ),
    "zero-limit": (
        GOOD.replace("limit_deg = 5.0", "limit_deg = 0.0"),
        r"\[actuators.servoflap\] limit_deg: limit_deg = 0.0 is outside the allowed range > 0",
    ),
    "negative-limit": (
        GOOD.replace("limit_deg = 5.0", "limit_deg = -2"),
        r"\[actuators.servoflap\] limit_deg: .* > 0",
    ),
    "unknown-rotor": (
        GOOD.replace('"ch47-model"', '"ch48"'),
        r"\[rotor\] name: unknown rotor 'ch48': not a built-in "
        r"\(h34, ch47-model, ch47-model-complete\)",
    ),
    "unknown-controller": (
        GOOD.replace('name = "hhc"', 'name = "pid"'),
        r"\[controller\] name: unknown controller 'pid'; allowed: none, open-loop, hhc",
    ),
    "malformed-toml": (GOOD.replace("mu = 0.1", "mu = = 0.1"), r"not valid TOML"),
    "bad-choice": (
        GOOD.replace("[flight]", "[actuators]\nuse = 'rotor'\n[flight]"),
        r"\[actuators\] use: use = 'rotor' is not allowed; allowed: 'swashplate'",
    ),
    "mu-range": (
        GOOD.replace("mu = 0.1", "mu = 1.5"),
        r"\[flight\] mu: mu = 1.5 is outside the allowed range \[0, 1\]",
    ),
    "alpha-range": (
        GOOD.replace('name = "hhc"', 'name = "hhc"\nalpha = 0'),
        r"\[controller\] alpha: alpha = 0 is outside the allowed range \(0, 1\]",
    ),
    "amplitude-length": (
        GOOD.replace("[0.05, 0.0, 0.0]", "[0.05, 0.0]"),
        r"\[disturbance.hub\] amplitude_g: .* must be a list of 3 numbers",
    ),
    "u-deg-length": (
        GOOD.replace('name = "hhc"', 'name = "open-loop"\nu_deg = [1.0, 2.0]'),
        r"\[controller\] name = 'open-loop': u_deg has 2 values; .* 2m = 6",
    ),
    "weight-length": (
        GOOD.replace('name = "hhc"', 'name = "hhc"\nwz = [1.0, 1.0]'),
        r"\[controller\] name = 'hhc': weights wz/wu/wdu",
    ),
    "steps-too-few": (
        GOOD.replace("revolutions = 5", "revolutions = 5\nsteps_per_rev = 6"),
        r"\[simulation\].*steps_per_rev",
    ),
    "flap-span": (
        GOOD.replace('name = "ch47-model"', 'name = "ch47-model"\nflaps = [[0.8, 0.6]]'),
        r"\[rotor\] flaps: span \[0.8, 0.6\] is outside the allowed range",
    ),
}


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def _raise_for(path: Path) -> None:
    """Errors may come from reading (load_scenario) or, for plant-dependent sizes, building."""
    build(load_scenario(path))


def test_good_scenario_is_good(tmp_path):
    _raise_for(_write(tmp_path, "good", GOOD))


@pytest.mark.parametrize("case", sorted(BAD), ids=sorted(BAD))
def test_bad_scenario_raises(tmp_path, case):
    text, pattern = BAD[case]
    path = _write(tmp_path, case, text)
    with pytest.raises(ScenarioError, match=pattern) as info:
        _raise_for(path)
    assert str(path) in str(info.value), "the message names the file"
    assert isinstance(info.value, ValueError)


def test_missing_file_raises(tmp_path):
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path / "nope.toml")


def test_scenario_from_dict_rejects_unknown_key_naming_source():
    d = _base()
    d["noise"] = {"sigma": 0.1}
    with pytest.raises(ScenarioError, match=r"my-source: unknown key 'sigma' in \[noise\]"):
        scenario_from_dict(d, "my-source")


# ----------------------------------------------------------------------------------------------
# hhc run
# ----------------------------------------------------------------------------------------------
def _cli(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("case", sorted(BAD), ids=sorted(BAD))
def test_cmd_run_bad_scenario_exit_2(tmp_path, capsys, case):
    path = _write(tmp_path, case, BAD[case][0])
    code, out, err = _cli(["run", str(path)], capsys)
    assert code == 2
    assert err.startswith("hhc: error: ") or "\nhhc: error: " in err
    assert str(path) in err
    assert "Traceback" not in err and out == ""


def test_cmd_run_missing_file_and_bad_revolutions(tmp_path, capsys):
    code, _, err = _cli(["run", str(tmp_path / "missing.toml")], capsys)
    assert code == 2 and "hhc: error:" in err and "no such scenario file" in err
    good = _write(tmp_path, "good", GOOD)
    code, _, err = _cli(["run", str(good), "--revolutions", "0"], capsys)
    assert code == 2 and "hhc: error: --revolutions 0" in err


def test_cmd_run_text_json_and_plots(tmp_path, capsys):
    good = _write(tmp_path, "good", GOOD)
    code, out, err = _cli(["run", str(good), "--revolutions", "12"], capsys)
    assert code == 0
    for text in ("baseline", "final", "reduction", "servoflap", "limit", "violations", "rho"):
        assert text in out
    assert "12 revolutions" in out
    code, out, _ = _cli(["run", str(good), "--json", "--plot", str(tmp_path / "figs")], capsys)
    assert code == 0
    data = json.loads(out)
    assert SUMMARY_KEYS <= set(data) and data["revolutions"] == 5
    for name in ("run_time_history.png", "run_harmonics.png"):
        assert (tmp_path / "figs" / name).stat().st_size > 1000


def test_cmd_run_plot_dir_is_a_file(tmp_path, capsys):
    good = _write(tmp_path, "good", GOOD)
    code, _, err = _cli(["run", str(good), "--plot", str(good)], capsys)
    assert code == 2 and "hhc: error: --plot" in err


def test_run_parser_has_help_everywhere():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert any(ch.dest == "run" and ch.help for ch in sub._choices_actions)
    run = sub.choices["run"]
    for action in run._actions:
        assert action.help, f"option {action.dest} has no help text"


def test_format_summary_handles_missing_values():
    s = run_scenario(scenario_from_dict(_base(), "none")).summary
    text = format_summary(s)
    assert "controller none" in text and "rho" not in text


# ----------------------------------------------------------------------------------------------
# plots
# ----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def hhc_result() -> RunResult:
    return run_scenario(scenario_from_dict(_base(name="hhc", alpha=0.5), "plots"))


def test_time_history_plot_handle(hhc_result):
    from matplotlib.figure import Figure

    from hhc.plotting.simulation import time_history_plot

    h = time_history_plot(hhc_result)
    assert isinstance(h.figure, Figure)
    assert len(h.axes) == 3  # vibration, hub loads, one actuator
    assert len(h.vibration_lines) == 2 and len(h.load_lines) == 3
    assert len(h.deflection_lines) == 1 and len(h.limit_lines) == 2
    assert h.labels == ("closed loop (hhc)", "baseline", "CT", "CM", "CL", "servoflap, blade 1")
    assert sorted(line.get_ydata()[0] for line in h.limit_lines) == [-5.0, 5.0]
    sim = hhc_result.simulation
    # on its log axis the vibration is clipped at 1e-6 of the open loop (h.floor)
    assert h.floor == pytest.approx(1e-6 * sim.baseline.max(), rel=1e-12)
    np.testing.assert_allclose(h.vibration_lines[0].get_ydata(), np.maximum(sim.vibration, h.floor))
    # 30 revolutions: loads and deflection as per-revolution max and min (a gap between)
    R, flap = sim.revolutions, sim.blade_deflection["servoflap"][0]
    assert h.envelope and h.axes[-1].get_xlim() == (0.0, float(R))
    y = h.deflection_lines[0].get_ydata()
    np.testing.assert_allclose(y[:R], flap.reshape(R, -1).max(axis=1))
    np.testing.assert_allclose(y[R + 1 :], flap.reshape(R, -1).min(axis=1))
    zoom = time_history_plot(hhc_result, revolutions=(2, 5))
    assert not zoom.envelope and zoom.axes[-1].get_xlim() == (2.0, 5.0)
    K = sim.steps_per_rev
    np.testing.assert_allclose(zoom.deflection_lines[0].get_ydata(), flap[2 * K : 5 * K + 1])
    full = time_history_plot(hhc_result, envelope=False)
    np.testing.assert_allclose(full.deflection_lines[0].get_ydata(), flap)


def test_time_history_plot_both_actuators():
    from hhc.plotting.simulation import time_history_plot

    d = _base(name="hhc", wu=1e-4)
    d["actuators"]["use"] = "both"
    d["simulation"]["revolutions"] = 5
    h = time_history_plot(run_scenario(scenario_from_dict(d, "both")).simulation)
    assert len(h.axes) == 4 and len(h.deflection_lines) == 2 and len(h.limit_lines) == 4


def test_harmonic_bar_plot_handle(hhc_result):
    from hhc.plotting.simulation import harmonic_bar_plot

    h = harmonic_bar_plot(hhc_result)
    assert h.names == ("CT_3c", "CT_3s", "CM_3c", "CM_3s", "CL_3c", "CL_3s")
    assert len(h.bars) == 2 and all(len(b) == 6 for b in h.bars)
    assert [t.get_text() for t in h.axes[0].get_xticklabels()] == list(h.names)
    np.testing.assert_allclose(h.baseline, [0.05, 0, 0, 0, 0, 0], atol=1e-12)
    assert np.max(np.abs(h.final)) < 0.05 * 0.1
    assert h.bars[0][0].get_height() == pytest.approx(0.05)
    # log axis (default): magnitudes, negative components hatched, every final bar visible
    assert h.scale == "log" and h.axes[0].get_yscale() == "log"
    for bar, v in zip(h.bars[1], h.final, strict=True):
        assert bar.get_height() == pytest.approx(abs(v))
        assert (bar.get_hatch() == "////") == (v < 0)
    floor = h.axes[0].get_ylim()[0]
    below = sum(b.get_height() < floor for b in h.bars[1])
    marks = [ln for ln in h.axes[0].lines if ln.get_marker() == "v"]
    assert sum(ln.get_xdata().size for ln in marks) >= below  # each one marked at the floor
    lin = harmonic_bar_plot(hhc_result, scale="linear")
    assert lin.bars[1][0].get_height() == pytest.approx(h.final[0])


def test_plots_reject_other_objects():
    from hhc.plotting.simulation import time_history_plot

    with pytest.raises(TypeError, match="RunResult or SimulationResult"):
        time_history_plot({"a": 1})


def test_controller_spec_validates_and_completes_options():
    from hhc.studies.scenario import ControllerSpec

    spec = ControllerSpec("hhc", {"alpha": 0.5, "wz": [1, 2, 3, 4, 5, 6]})
    opts = spec.as_dict
    assert opts["alpha"] == 0.5 and opts["update_every"] == 1 and opts["wu"] is None
    assert opts["wz"] == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    assert ControllerSpec("hhc", spec.options) == spec  # idempotent, hashable
    hash(spec)
    with pytest.raises(ScenarioError, match=r"unknown key 'alpah' in \[controller\]"):
        ControllerSpec("hhc", {"alpah": 0.5})
    with pytest.raises(ScenarioError, match=r"unknown controller 'pid'"):
        ControllerSpec("pid")
    table = ControllerSpec("open-loop", {"u_deg": {"eta_0_3c": 1.0}})
    assert table.as_dict["u_deg"] == (("eta_0_3c", 1.0),)

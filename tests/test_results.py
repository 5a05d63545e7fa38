"""Results a user can keep: named columns, DataFrames, to_dict, save/load to .npz and JSON that
round-trip exactly, ``hhc run --save`` and ``hhc plot`` redrawing from the saved file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hhc.cli import main
from hhc.core.results import SimulationResult
from hhc.errors import InputError
from hhc.plotting.simulation import time_history_plot
from hhc.studies.comparison import ComparisonResult, compare
from hhc.studies.load import load_result
from hhc.studies.run import RunResult, run_scenario
from hhc.studies.scenario import default_study
from hhc.studies.sweeps import SweepResult, sweep

HOVER = {"flight.mu": 0.0, "simulation.revolutions": 6}


@pytest.fixture(scope="module")
def run():
    return run_scenario(default_study().with_values(HOVER))


def _same_simulation(a: SimulationResult, b: SimulationResult) -> None:
    for name in ("harmonics", "baseline_harmonics", "u_history", "vibration", "baseline"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for name in ("outputs", "commands", "positions"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for g in a.blade_deflection:
        np.testing.assert_array_equal(a.blade_deflection[g], b.blade_deflection[g])
    assert a.summary == b.summary
    assert a.harmonic_names == b.harmonic_names and a.limits == b.limits


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_simulation_round_trips_exactly(run, tmp_path, suffix):
    sim = run.simulation
    back = SimulationResult.load(sim.save(tmp_path / f"sim{suffix}"))
    _same_simulation(sim, back)
    assert back.to_dict() == sim.to_dict()
    json.dumps(sim.to_dict(), allow_nan=False)


def test_named_columns_are_the_histories(run):
    sim, pl = run.simulation, run.simulation.plant
    cols = sim.sample_columns()
    np.testing.assert_array_equal(cols["CT"], sim.outputs[:, 0])
    np.testing.assert_array_equal(cols["CM_g"], sim.outputs[:, 1] / pl.g_reference[1])
    for i, name in enumerate(pl.input_names):
        np.testing.assert_array_equal(cols[name], sim.commands[:, i])
        np.testing.assert_array_equal(cols[f"{name}_pos"], sim.positions[:, i])
    np.testing.assert_array_equal(cols["servoflap_blade2"], sim.blade_deflection["servoflap"][1])
    np.testing.assert_allclose(cols["time_s"], sim.psi / pl.omega)
    revs = sim.revolution_columns()
    np.testing.assert_array_equal(revs["CT_3s"], sim.harmonics[:, 1])
    np.testing.assert_array_equal(revs["eta_c_3c"], sim.u_history[:, 2])
    np.testing.assert_array_equal(revs["peak_servoflap_deg"], sim.peak_deflection["servoflap"])


def test_to_pandas(run):
    pd = pytest.importorskip("pandas")
    sim = run.simulation
    df = run.to_pandas()
    assert isinstance(df, pd.DataFrame) and df.index.name == "time_s"
    assert len(df) == sim.revolutions * sim.steps_per_rev
    np.testing.assert_array_equal(df["eta_s"].to_numpy(), sim.commands[:, 2])
    per_rev = sim.to_pandas("revolution")
    assert list(per_rev.index) == list(range(sim.revolutions))
    np.testing.assert_array_equal(per_rev["vibration_g"].to_numpy(), sim.vibration)
    with pytest.raises(InputError, match="per = 'rev'; allowed: 'sample', 'revolution'"):
        sim.to_pandas("rev")


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_run_round_trips_and_plots_the_same(run, tmp_path, suffix):
    back = RunResult.load(run.save(tmp_path / f"run{suffix}"))
    assert back.scenario.to_dict(complete=True) == run.scenario.to_dict(complete=True)
    assert back.summary == run.summary
    _same_simulation(run.simulation, back.simulation)
    h0, h1 = time_history_plot(run), time_history_plot(back)
    assert h1.labels == h0.labels
    for a, b in zip(h0.lines, h1.lines, strict=True):
        np.testing.assert_array_equal(a.get_ydata(), b.get_ydata())


def test_comparison_and_sweep_round_trip(tmp_path):
    pytest.importorskip("pandas")
    base = default_study().with_values(HOVER | {"simulation.revolutions": 10})
    cmp_ = compare(base, actuators=("servoflap",), controllers=("hhc", "lqg"), capacity=False)
    back = ComparisonResult.load(cmp_.save(tmp_path / "cmp.npz"))
    assert back.to_dict() == cmp_.to_dict() and back.summary == cmp_.summary
    for a, b in zip(cmp_.runs, back.runs, strict=True):
        _same_simulation(a.simulation, b.simulation)
    df = cmp_.to_pandas()
    assert list(df["controller"]) == ["hhc", "lqg"]
    assert list(df["peak_deflection_deg_servoflap"]) == [
        r.peak_deflection_deg["servoflap"] for r in cmp_.runs
    ]
    sw = sweep(base, {"alpha": [0.5, 1.0]}, workers=1, progress=False)
    for path in (sw.save(tmp_path / "sw.json"), sw.save(tmp_path / "sw.npz")):
        got = load_result(path)
        assert isinstance(got, SweepResult) and got.to_dict() == sw.to_dict()
    assert list(sw.to_pandas().columns) == sw.columns


def test_run_save_and_plot_commands(tmp_path, capsys):
    saved = tmp_path / "run.npz"
    assert main(["run", "examples/hover_servoflap_hhc.toml", "--revolutions", "5",
                 "--save", str(saved)]) == 0  # fmt: skip
    assert isinstance(load_result(saved), RunResult)
    assert main(["plot", str(saved), "--out", str(tmp_path / "figs")]) == 0
    assert {p.name for p in (tmp_path / "figs").iterdir()} == {
        "run_time_history.png",
        "run_harmonics.png",
        "manifest.json",
    }
    capsys.readouterr()
    assert main(["run", "examples/hover_servoflap_hhc.toml", "--save", "x.csv"]) == 2
    assert "give a .npz or .json file" in capsys.readouterr().err


def test_plot_into_the_runs_own_folder_keeps_its_manifest(tmp_path, capsys):
    """``hhc plot out/run.npz`` redraws into the run's folder: the run's manifest.json is left
    byte for byte, the redraw's record goes to plot_manifest.json, and neither the input nor
    the run's manifest is called a leftover of an earlier run (also on a second redraw)."""
    out = tmp_path / "out"
    assert main(["run", "examples/hover_servoflap_hhc.toml", "--revolutions", "3",
                 "--save", str(out / "run.npz"), "--plot", str(out)]) == 0  # fmt: skip
    manifest = (out / "manifest.json").read_bytes()
    assert "run.npz" in json.loads(manifest)["files"]
    capsys.readouterr()
    for _ in range(2):
        assert main(["plot", str(out / "run.npz")]) == 0
        err = capsys.readouterr().err
        assert "earlier run" not in err and "manifest.json (replaced" not in err
        assert (out / "manifest.json").read_bytes() == manifest
        plot = json.loads((out / "plot_manifest.json").read_text())
        assert plot["command"] == f"hhc plot {out / 'run.npz'}"
        assert plot["earlier_files"] == [] and "run_time_history.png" in plot["files"]
        assert plot["inputs"]["result"]["path"] == str(out / "run.npz")


def test_loading_what_is_not_a_result_says_so(run, tmp_path):
    other = tmp_path / "other.json"
    other.write_text('{"a": 1}')
    with pytest.raises(InputError, match="not a saved hhc result"):
        load_result(other)
    saved = run.save(tmp_path / "run.json")
    with pytest.raises(InputError, match="holds a RunResult, not a SimulationResult"):
        SimulationResult.load(saved)
    with pytest.raises(InputError, match="no such file"):
        load_result(tmp_path / "missing.npz")

"""Parameter sweeps: serial, process-parallel and dask give identical rows; files; progress."""

from __future__ import annotations

import csv
import json
import sys

import numpy as np
import pytest

from hhc.cli import main
from hhc.errors import RunError
from hhc.errors import ScenarioError as SweepError
from hhc.studies.scenario import default_study
from hhc.studies.sweeps import cases, parse_value, sweep

#: 4 quick cases (fixed-gain HHC, 20 revolutions, no capacity SOCP)
BASE = default_study().with_values({"controller.name": "hhc", "simulation.revolutions": 20})
GRID = {"mu": [0.1, 0.2], "flap_span": ["0.6-0.8", "0.8-1.0"]}


@pytest.fixture(scope="module")
def serial():
    return sweep(BASE, GRID, workers=1, progress=False)


def test_serial_rows(serial):
    rows = serial.rows
    assert serial.backend == "serial" and len(rows) == 4
    assert [(r["mu"], r["flap_span"]) for r in rows] == [
        (0.1, "0.6-0.8"),
        (0.1, "0.8-1.0"),
        (0.2, "0.6-0.8"),
        (0.2, "0.8-1.0"),
    ]
    assert [r["case"] for r in rows] == [0, 1, 2, 3]
    for r in rows:
        assert r["error"] is None
        assert r["actuators"] == "servoflap" and r["controller"] == "hhc"
        assert 0.0 < r["vibration_reduction_percent"] <= 100.0
        assert r["limit_servoflap_deg"] == 5.0
    # different flap spans are different rotors
    assert rows[0]["peak_servoflap_deg"] != rows[1]["peak_servoflap_deg"]


def test_process_parallel_rows_identical(serial, capfd):
    par = sweep(BASE, GRID, workers=2, progress=True)
    assert par.backend == "processes" and par.workers == 2
    assert par.rows == serial.rows
    err = capfd.readouterr().err
    assert "hhc sweep [" in err and "4/4 cases" in err


def test_dask_rows_identical(serial):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        res = sweep(BASE, GRID, dask_address=cluster.scheduler_address, progress=False)
    assert res.backend == "dask"
    assert res.rows == serial.rows


def test_dask_missing_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails
    with pytest.raises(SweepError, match=r"install hhc\[dask\]"):
        sweep(BASE, {"mu": [0.2]}, dask_address="tcp://127.0.0.1:1", progress=False)


def test_csv_and_json(serial, tmp_path):
    jp = serial.to_json(tmp_path / "s" / "sweep.json")
    cp = serial.to_csv(tmp_path / "s" / "sweep.csv")
    d = json.loads(jp.read_text())
    assert d["rows"] == [dict(r) for r in serial.rows]
    assert d["grid"] == {"mu": [0.1, 0.2], "flap_span": ["0.6-0.8", "0.8-1.0"]}
    with cp.open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 and list(rows[0]) == serial.columns
    assert float(rows[3]["vibration_reduction_percent"]) == pytest.approx(
        serial.rows[3]["vibration_reduction_percent"], rel=1e-12
    )
    assert rows[0]["error"] == ""


def test_progress_on_stderr(capsys):
    sweep(BASE, {"mu": [0.2]}, workers=1, progress=True)
    captured = capsys.readouterr()
    assert "hhc sweep [" in captured.err and "1/1 cases" in captured.err
    assert captured.out == ""


def test_sweep_plot_handle(serial):
    from hhc.plotting.study import sweep_plot

    h = sweep_plot(serial, x="mu")
    assert len(h.lines) == 2  # one per flap span
    assert set(h.labels) == {"flap_span = 0.6-0.8", "flap_span = 0.8-1.0"}
    h2 = sweep_plot(serial, x="flap_span", y="peak_servoflap_deg")
    assert len(h2.lines) == 2 and h2.y == "peak_servoflap_deg"
    with pytest.raises(SweepError, match="no column 'nope'"):
        sweep_plot(serial, x="mu", y="nope")


def test_sweep_plot_axes_are_readable(serial):
    """Readable labels with units, no offset notation on linear axes, and reductions that
    all exceed 99 % drawn as the residual on a log axis (a linear axis shows them all as
    100 with an offset label)."""
    from hhc.plotting.study import axis_label, sweep_plot

    assert axis_label("vibration_reduction_percent") == "vibration reduction [%]"
    assert axis_label("peak_servoflap_deg") == "peak servoflap deflection [deg]"
    assert axis_label("steady_peak_swashplate_deg") == "steady peak root pitch deflection [deg]"
    assert axis_label("controller.settle_revs") == "settle revs"
    h = sweep_plot(serial, x="mu")
    assert h.axes.get_xlabel() == axis_label("mu") and "_" not in h.axes.get_ylabel()
    rows = serial.rows
    if min(r["vibration_reduction_percent"] for r in rows) > 99:
        assert h.transform == "residual" and h.axes.get_yscale() == "log"
        ys = np.concatenate([ln.get_ydata() for ln in h.lines])
        expect = [100 * r["final_vibration_g"] / r["baseline_vibration_g"] for r in rows]
        np.testing.assert_allclose(sorted(ys), sorted(np.maximum(expect, 1e-15)))
    h2 = sweep_plot(serial, x="flap_span", y="peak_servoflap_deg")
    h2.figure.canvas.draw()
    assert h2.axes.yaxis.get_offset_text().get_text() == ""


def test_invalid_value_is_refused_before_running():
    with pytest.raises(SweepError, match=r"\[flight\] mu: mu = 1.5 is outside"):
        sweep(BASE, {"mu": [0.2, 1.5]}, workers=1, progress=False)


def test_failing_case_gives_an_error_row_with_keep_going():
    """An LQG with q_vib = 1e6 is stable in continuous time but its sampled loop is not
    (tests/test_lqg.py): that case fails at build time.  With keep_going its row carries the
    error and the other rows stay; without, the sweep raises."""
    base = BASE.with_values({"controller.name": "lqg", "actuators.use": "swashplate"})
    grid = {"controller.q_vib": [1.0, 1e6]}
    res = sweep(base, grid, workers=1, progress=False, keep_going=True)
    ok, bad = res.rows
    assert ok["error"] is None and ok["vibration_reduction_percent"] > 90
    assert bad["vibration_reduction_percent"] is None and "unstable" in bad["error"]
    assert "error" in res.table() and res.failures == [bad]
    with pytest.raises(RunError, match="sweep case 1 failed"):
        sweep(base, grid, workers=1, progress=False)


@pytest.mark.parametrize(
    "base, grid, match",
    [
        ({}, {"speed": [1]}, "unknown section or key 'speed'"),
        ({}, {"mu": ["fast"]}, "mu: 'fast' is not a number"),
        ({}, {"flap_span": ["0.8-0.6"]}, "flaps"),
        ({}, {"mu": []}, "empty"),
        ({}, {"mu": [0.1, 0.1]}, "duplicate"),
        ({}, {}, "at least one swept parameter"),
        ({"controller.name": "pid"}, {"mu": [0.2]}, "controller"),
    ],
    ids=["unknown", "value", "span", "empty", "duplicate", "no-grid", "controller"],
)
def test_sweep_errors(base, grid, match):
    with pytest.raises(SweepError, match=match):
        cases(default_study().with_values(base) if base else BASE, grid)


def test_parse_value_accepts_cli_strings():
    assert parse_value("mu", "0.2") == 0.2
    assert parse_value("revolutions", "40") == 40
    assert parse_value("flap_span", (0.8, 1.0)) == [[0.8, 1.0]]
    assert parse_value("flap_span", "0.8-1.0") == [[0.8, 1.0]]
    assert parse_value("controller.average", "false") is False
    assert parse_value("controller", "hhc") == "hhc"
    with pytest.raises(SweepError, match="workers|positive"):
        sweep(BASE, {"mu": [0.2]}, workers=0, progress=False)


# -- CLI -------------------------------------------------------------------------------------
def _run(argv):
    return main(argv)


def test_cli_sweep_files(tmp_path, capsys):
    code = _run(
        [
            "sweep",
            "--param",
            "mu",
            "0.1",
            "0.2",
            "--controller",
            "hhc",
            "--revolutions",
            "20",
            "--workers",
            "1",
            "--json",
            str(tmp_path / "s.json"),
            "--csv",
            str(tmp_path / "s.csv"),
            "--plot",
            str(tmp_path / "s.png"),
        ]
    )
    assert code == 0
    out = capsys.readouterr()
    assert "reduction %" in out.out and "hhc sweep [" in out.err
    assert len(json.loads((tmp_path / "s.json").read_text())["rows"]) == 2
    assert (tmp_path / "s.csv").read_text().startswith("case,mu,")
    assert (tmp_path / "s.png").stat().st_size > 0


@pytest.mark.parametrize(
    "argv, match",
    [
        (["sweep", "--param", "speed", "1"], "unknown section or key 'speed'"),
        (["sweep", "--param", "mu"], "needs at least one value"),
        (["sweep", "--param", "mu", "0.1", "--mu", "0.2"], "both swept"),
        (["sweep", "--param", "mu", "0.1", "--plot", "x.nope"], "cannot write"),
    ],
    ids=["unknown", "no-values", "swept-and-fixed", "plot-ext"],
)
def test_cli_sweep_user_errors(capsys, argv, match):
    assert _run(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("hhc: error:") and match in err

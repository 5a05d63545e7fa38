"""Parameter sweeps: serial, process-parallel and dask give identical rows; files; progress."""

from __future__ import annotations

import csv
import json
import sys

import numpy as np
import pytest

from hhc.cli import main
from hhc.errors import InputError, RunError
from hhc.errors import ScenarioError as SweepError
from hhc.studies.scenario import default_study
from hhc.studies.sweeps import cases, parse_value, sweep


@pytest.fixture(autouse=True)
def _release_workers():
    """Every test starts without the local workers and dask connections of the one before."""
    from hhc.studies.executors import shutdown_workers

    yield
    shutdown_workers()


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
    jp = serial.save(tmp_path / "s" / "sweep.json")
    cp = serial.to_csv(tmp_path / "s" / "sweep.csv")
    d = json.loads(jp.read_text())
    assert d["format"] == "hhc-result" and d["kind"] == "SweepResult"
    d = d["data"]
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
    assert h.axes[0].get_xlabel() == axis_label("mu") and "_" not in h.axes[0].get_ylabel()
    rows = serial.rows
    if min(r["vibration_reduction_percent"] for r in rows) > 99:
        assert h.transform == "residual" and h.axes[0].get_yscale() == "log"
        ys = np.concatenate([ln.get_ydata() for ln in h.lines])
        expect = [100 * r["final_vibration_g"] / r["baseline_vibration_g"] for r in rows]
        # clipped at 1e-6 of the open loop (1e-4 %): below it the vibration is cancelled
        np.testing.assert_allclose(sorted(ys), sorted(np.maximum(expect, 1e-4)))
    h2 = sweep_plot(serial, x="flap_span", y="peak_servoflap_deg")
    h2.figure.canvas.draw()
    assert h2.axes[0].yaxis.get_offset_text().get_text() == ""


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
    from hhc.studies.load import load_result

    assert len(load_result(tmp_path / "s.json").rows) == 2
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


def test_cli_sweep_exit_code_when_a_case_fails(capsys):
    """A failing case makes ``hhc sweep`` exit 1; --keep-going still prints every row first."""
    argv = ["sweep", "--param", "controller.q_vib", "1", "1e6", "--controller", "lqg"]
    argv += ["--actuators", "swashplate", "--revolutions", "20", "--workers", "1"]
    argv += ["--no-progress"]
    assert _run([*argv, "--keep-going"]) == 1
    out = capsys.readouterr()
    table = out.out.splitlines()
    assert len([ln for ln in table if ln.startswith(("1 ", "1000000.0 "))]) == 2
    assert "case 1: " in out.out and "unstable" in out.out
    assert "hhc: error: 1 of 2 sweep cases failed" in out.err
    assert _run(argv) == 1
    out = capsys.readouterr()
    assert out.out == "" and "hhc: error: sweep case 1 failed" in out.err


# -- local workers -----------------------------------------------------------------------------
def test_local_workers_are_kept_between_sweeps():
    """Workers start once (prepared: imports, rotor structures) and serve the next sweep with
    the same worker count; shutdown_workers() ends them."""
    import multiprocessing

    from hhc.studies.executors import shutdown_workers

    def children():
        return {p.pid for p in multiprocessing.active_children()}

    shutdown_workers()
    others = children()  # processes of anything else in this test session
    grid = {"mu": [0.1, 0.2, 0.3]}
    first = sweep(BASE, grid, workers=2, progress=False)
    pids = children() - others
    assert len(pids) == 2
    again = sweep(BASE, grid, workers=2, progress=False)
    assert children() - others == pids
    assert again.rows == first.rows
    shutdown_workers()
    assert not pids & children()


def test_cases_sharing_a_plant_run_together():
    """Cases that differ only in controller options or actuator set share their plant (an
    actuator set is cut out of the plant with both): one chunk (one worker, one build) per
    plant, split only to keep every worker busy."""
    from hhc.studies.executors import chunks

    grid = {"mu": [0.1, 0.2], "actuators": ["servoflap", "both"], "alpha": [0.3, 0.5, 0.7]}
    case_list, _ = cases(BASE, grid)
    tasks = [(sc, cells, i, False) for i, (sc, cells) in enumerate(case_list)]
    parts = chunks(tasks, 2)
    assert sorted(len(c) for c in parts) == [6, 6]
    for c in parts:
        assert len({t[0].flight.mu for t in c}) == 1
    assert sorted(t[2] for c in parts for t in c) == list(range(12))
    assert len(chunks(tasks, 4)) == 4  # 4 workers: chunks of at most 3


def _family_spread(parts) -> dict:
    """(mu, plant model) -> the chunks holding that family's cases; and per plant likewise."""
    fams: dict = {}
    plants: dict = {}
    for k, c in enumerate(parts):
        for sc, *_ in c:
            fams.setdefault((sc.flight.mu, sc.simulated_model), set()).add(k)
            plants.setdefault((sc.flight.mu, sc.flaps), set()).add(k)
    return {"families": fams, "plants": plants}


def test_chunks_cut_where_it_costs_nothing():
    """The 100-case sweep of benchmarks/bench_sweep.py (mu 0-0.4 x 10 flap spans x 2 actuator
    sets) on 2 workers: the four periodic families (flap spans sharing their flap-independent
    step maps) each stay on one worker whole, and the cut falls in the LTI family of hover,
    whose plants cost nothing to build twice; no plant is on both.  The chunks are the same
    whenever they are made."""
    from hhc.studies.executors import chunks

    base = BASE.with_values({"controller.name": "allocation"})
    spans = [f"{r:.2f}-{r + 0.2:.2f}" for r in np.arange(0.35, 0.801, 0.05)]
    grid = {"mu": [0.0, 0.1, 0.2, 0.3, 0.4], "flap_span": spans, "actuators": ["servoflap", "both"]}
    case_list, _ = cases(base, grid)
    tasks = [(sc, cells, i, False) for i, (sc, cells) in enumerate(case_list)]
    parts = chunks(tasks, 2)
    assert sorted(t[2] for c in parts for t in c) == list(range(100))
    spread = _family_spread(parts)
    on_both = [f for f, k in spread["families"].items() if len(k) > 1]
    assert on_both == [(0.0, "lti")]
    assert all(len(k) == 1 for k in spread["plants"].values())
    assert [len(c) for c in parts] == [50, 50]  # 2 x 38.5 + 10 case units each side
    assert [[t[2] for t in c] for c in chunks(tasks, 2)] == [[t[2] for t in c] for c in parts]


def test_chunks_cut_one_family_between_its_plants():
    """12 cases (3 periodic families of 2 flap spans x 2 actuator sets) on 2 workers: one
    family is cut, between its two plants, and its shared block is the only work built twice;
    on 3 workers each family is a chunk of its own."""
    from hhc.studies.executors import chunks

    grid = {"mu": [0.1, 0.2, 0.3], "flap_span": ["0.6-0.8", "0.8-1.0"],
            "actuators": ["servoflap", "both"]}  # fmt: skip
    case_list, _ = cases(BASE, grid)
    tasks = [(sc, cells, i, False) for i, (sc, cells) in enumerate(case_list)]
    spread = _family_spread(chunks(tasks, 2))
    assert [f for f, k in spread["families"].items() if len(k) > 1] == [(0.2, "periodic")]
    assert all(len(k) == 1 for k in spread["plants"].values())
    three = chunks(tasks, 3)
    assert [{t[0].flight.mu for t in c} for c in three] == [{0.1}, {0.2}, {0.3}]


# -- dask ----------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "address, match",
    [
        ("localhost", "no port"),
        ("tcp://localhost", "no port"),
        ("localhost:99999", "outside the allowed range 1-65535"),
        ("localhost:0", "outside the allowed range 1-65535"),
        ("localhost:http", "port 'http'"),
        ("ftp://localhost:8786", "unknown scheme 'ftp'"),
        ("bad host:8786", "not a host name"),
        ("", "give host:port or scheme://host:port"),
        (8786, "give host:port or scheme://host:port"),
    ],
    ids=["no-port", "scheme-no-port", "port-high", "port-zero", "port-name", "scheme", "host",
         "empty", "not-str"],
)  # fmt: skip
def test_dask_address_is_checked_before_connecting(address, match):
    with pytest.raises(InputError, match=match):
        sweep(BASE, {"mu": [0.2]}, dask_address=address, progress=False)


@pytest.mark.parametrize("timeout", [0, -1.0, float("nan"), float("inf"), "10", True])
def test_dask_timeout_is_checked(timeout):
    with pytest.raises(InputError, match="dask_timeout"):
        sweep(BASE, {"mu": [0.2]}, dask_address="tcp://127.0.0.1:1", dask_timeout=timeout)


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--dask", "localhost"], "dask address 'localhost': no port"),
        (["--dask-timeout", "5"], "--dask-timeout applies to a dask sweep"),
        (["--dask", "localhost:8786", "--dask-timeout", "0"], "--dask-timeout"),
    ],
    ids=["no-port", "timeout-alone", "timeout-zero"],
)
def test_cli_dask_user_errors(capsys, argv, match):
    assert _run(["sweep", "--param", "mu", "0.2", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hhc: error:") and match in err and len(err.splitlines()) == 1


def test_dask_without_workers_times_out():
    """A scheduler with no worker: the sweep fails after dask_timeout instead of waiting."""
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster:
        with pytest.raises(RunError, match=r"no live dask worker .* for 0.5 s \(2 sweep cases"):
            sweep(
                BASE,
                {"mu": [0.1, 0.2]},
                dask_address=cluster.scheduler_address,
                dask_timeout=0.5,
                progress=False,
            )


def _sweep_in_thread(**kwargs):
    import threading

    box: dict = {}

    def target():
        try:
            box["result"] = sweep(**kwargs)
        except Exception as exc:  # handed to the test
            box["error"] = exc

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    return thread, box


def _wait_for(predicate, seconds: float = 120.0) -> bool:
    import time

    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.01)
    return False


#: 6 slower cases (60 revolutions), so that a worker can be stopped while it runs one
SLOW = BASE.with_values({"simulation.revolutions": 60})
SLOW_GRID = {"mu": [0.1, 0.2, 0.3], "flap_span": ["0.6-0.8", "0.8-1.0"]}


def _processing(scheduler) -> list:
    return [ts for ts in list(scheduler.tasks.values()) if ts.state == "processing"]


def test_dask_worker_lost_mid_sweep_is_retried():
    """Killing a worker process while it runs a case: the scheduler reruns that case on a
    live worker and the sweep completes with the rows of a serial run."""
    import os
    import signal

    distributed = pytest.importorskip("dask.distributed")
    reference = sweep(SLOW, SLOW_GRID, workers=1, progress=False)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster, set_as_default=False) as client:
            pids = client.run(os.getpid)  # worker address -> pid
            thread, box = _sweep_in_thread(
                base=SLOW, grid=SLOW_GRID, dask_address=cluster.scheduler_address,
                progress=False,
            )  # fmt: skip
            sched = cluster.scheduler
            assert _wait_for(lambda: bool(_processing(sched)) or not thread.is_alive())
            running = _processing(sched)
            assert running, "the sweep ended before a case was seen running"
            os.kill(pids[running[0].processing_on.address], signal.SIGKILL)
            assert _wait_for(lambda: any(ts.suspicious for ts in list(sched.tasks.values())))
            thread.join(300)
    assert "error" not in box, box.get("error")
    assert box["result"].rows == reference.rows


def test_dask_all_workers_lost_mid_sweep_times_out():
    """When the last worker leaves mid-sweep, the sweep fails after dask_timeout."""
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        thread, box = _sweep_in_thread(
            base=SLOW, grid=SLOW_GRID, dask_address=cluster.scheduler_address,
            dask_timeout=1.0, progress=False,
        )  # fmt: skip
        assert _wait_for(lambda: bool(_processing(cluster.scheduler)) or not thread.is_alive())
        cluster.scale(0)
        thread.join(300)
    assert not thread.is_alive()
    assert isinstance(box.get("error"), RunError), box
    assert "no live dask worker" in str(box["error"])


def test_dask_workers_are_prepared_once():
    """A worker plugin prepares each worker before its first case; the same preparation is
    registered once however many sweeps use it."""
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        for _ in range(2):
            sweep(BASE, {"mu": [0.2]}, dask_address=cluster.scheduler_address, progress=False)
        plugins = [p for p in cluster.scheduler.worker_plugins if p.startswith("hhc-sweep")]
        with distributed.Client(cluster, set_as_default=False) as client:
            on_workers = client.run(lambda dask_worker: sorted(dask_worker.plugins))
    assert len(plugins) == 1
    assert all(plugins[0] in names for names in on_workers.values())


@pytest.mark.parametrize(
    "env, expected",
    [
        ({"MALLOC_TRIM_THRESHOLD_": "65536"}, "True"),
        ({"MALLOC_TRIM_THRESHOLD_": "65536", "MALLOC_MMAP_THRESHOLD_": "131072"}, "False"),
        ({}, "False"),
    ],
    ids=["dask-nanny", "user-threshold", "plain"],
)
def test_dask_workers_get_the_heap_back_only_under_the_nanny_default(env, expected):
    """Under dask's MALLOC_TRIM_THRESHOLD_ the worker plugin raises glibc's mmap threshold
    (fixed at 128 KiB once any threshold is set) to its dynamic maximum; an mmap threshold the
    environment chose, or a plain process, is left alone."""
    import os
    import subprocess

    pytest.importorskip("dask.distributed")
    if not sys.platform.startswith("linux"):
        pytest.skip("glibc only")
    base = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    code = "from hhc.studies.dask_executor import heap_for_arrays; print(heap_for_arrays())"
    out = subprocess.run(
        [sys.executable, "-c", code], env=base | env, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == expected


_HEAP_AFTER_FREE = """
import ctypes
from hhc.studies.dask_executor import heap_for_arrays
class Info(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in ("arena", "ordblks", "smblks", "hblks", "hblkhd",
                                               "usmblks", "fsmblks", "uordblks", "fordblks",
                                               "keepcost")]
libc = ctypes.CDLL("libc.so.6")
if not hasattr(libc, "mallinfo2"):  # glibc < 2.33
    raise SystemExit(print("n/a"))
libc.mallinfo2.restype = Info
libc.malloc.restype = ctypes.c_void_p
heap_for_arrays()
p = libc.malloc(8 * 2**20)
ctypes.memset(p, 1, 8 * 2**20)
grown = libc.mallinfo2().arena
libc.free(ctypes.c_void_p(p))
print("kept" if libc.mallinfo2().arena >= grown else "returned")
"""


@pytest.mark.parametrize(
    "trim, expected",
    [("65536", "kept"), ("131072", "returned")],
    ids=["dask-nanny-default", "user-trim-threshold"],
)
def test_dask_workers_keep_the_freed_heap_only_under_the_nanny_default(trim, expected):
    """Under dask's default MALLOC_TRIM_THRESHOLD_ (64 KiB) a worker handed the freed top of
    its heap back to the system after every case and paged it in again for the next; the
    plugin raises the trim threshold to glibc's dynamic maximum, so an 8 MiB block (on the
    heap: below the raised mmap threshold) stays in the heap once freed (glibc's mallinfo2).
    A trim threshold the user chose is left alone: the freed block goes back."""
    import os
    import subprocess

    pytest.importorskip("dask.distributed")
    if not sys.platform.startswith("linux"):
        pytest.skip("glibc only")
    base = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    out = subprocess.run(
        [sys.executable, "-c", _HEAP_AFTER_FREE],
        env=base | {"MALLOC_TRIM_THRESHOLD_": trim},
        capture_output=True,
        text=True,
        check=True,
    )
    if out.stdout.strip() == "n/a":
        pytest.skip("glibc without mallinfo2")
    assert out.stdout.strip() == expected

"""Issue 21, sizes and ranges that reached numpy or scipy: an ensemble of 1e9 members (refused
by its memory estimate), a prior of 1e300 (scipy's "array must not contain infs"), a
``max_evaluations`` documented as allowed but refused at run time, gain errors of 1e-300..1e300
(``LinAlgError``), ``HHC_MEMORY_BUDGET=1000TiB`` with a huge run (raw ``ArrayMemoryError``) and
a dask address that answers garbage (an exabyte allocation, then a traceback)."""

from __future__ import annotations

import socket
import threading
from pathlib import Path

import pytest

from hhc import _limits
from hhc.cli import main
from hhc.errors import ResourceLimitError, RotorInputError, RunError
from hhc.models.calibration_config import calibration_from_dict, minimum_evaluations

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "models" / "data" / "ch47-model.calibration.toml"
EXAMPLES = ROOT / "examples"
HOVER = (EXAMPLES / "hover_servoflap_hhc.toml").read_text()


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _one_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert "Traceback" not in err and lines[-1].startswith("hhc: error:"), err
    return lines[-1]


@pytest.fixture
def hover(tmp_path):
    path = tmp_path / "hover.toml"
    path.write_text(HOVER.replace("revolutions = 60", "revolutions = 6"))
    return path


def _config(tmp_path, **changes):
    text = CONFIG.read_text()
    for key, value in changes.items():
        lines = [x for x in text.splitlines() if x.startswith(f"{key} = ")]
        assert len(lines) == 1, key
        text = text.replace(lines[0], f"{key} = {value}")
    path = tmp_path / "cal.toml"
    path.write_text(text)
    return path


def test_an_ensemble_of_1e9_members_is_refused_by_its_memory_estimate(capsys, tmp_path):
    code, _, err = run(capsys, "calibrate", CONFIG, "--ensemble", 1_000_000_000)
    assert code == 2
    assert "an ensemble of 1000000000 members would need about 1.13 TiB" in _one_error(err)


def test_a_prior_of_1e300_is_refused_at_load(capsys, tmp_path):
    code, _, err = run(capsys, "calibrate", _config(tmp_path, prior="1e300"))
    assert code == 2
    assert "[calibration] prior: prior = 1e+300 is outside the allowed range [0, 1000]" in (
        _one_error(err)
    )


def test_minimum_evaluations_counts_what_the_first_fit_needs():
    """M - 1 (start) - min(screen, M // 4) - (n + 1) (report) left for min(starts, 1 + S) fits,
    the first of n + 2: by hand for n = 9, starts = 2, screen = 16 (the shipped config):
    M = 43 gives S = 10, (43 - 1 - 10 - 10) // 2 = 11 = n + 2; M = 42 gives 10."""
    assert minimum_evaluations(9, 2, 16) == 43
    assert minimum_evaluations(9, 3, 16) == 58  # (58 - 1 - 14 - 10) // 3 = 11
    assert minimum_evaluations(1, 1, 0) == 10  # the schema's floor


def test_max_evaluations_the_check_and_the_run_agree(capsys, tmp_path):
    """One below the minimum is refused when the config is read (exit 2, naming the minimum);
    the minimum itself runs a fit (the shipped targets are not met in 43 evaluations: the fit's
    own failure, exit 1, not 'leaves no budget')."""
    code, _, err = run(capsys, "calibrate", _config(tmp_path, max_evaluations=42))
    assert code == 2
    assert "max_evaluations: 42 is less than one fit of the 9 declared parameters" in err
    assert "give >= 43" in _one_error(err)
    code, _, err = run(capsys, "calibrate", _config(tmp_path, max_evaluations=43))
    line = _one_error(err)
    assert code == 1 and "did not converge" in line and "leaves no budget" not in line


def test_max_evaluations_ten_is_refused_with_the_minimum(tmp_path):
    import tomllib

    doc = tomllib.loads(_config(tmp_path, max_evaluations=10).read_text())
    with pytest.raises(RotorInputError, match=r"give >= 43"):
        calibration_from_dict(doc, "cal.toml", base_dir=CONFIG.parent)


@pytest.mark.parametrize(
    "extra", [[], ["--uncertainty", "uniform"], ["--uncertainty", "per-element"]]
)
def test_margins_gain_errors_of_1e300_are_refused(capsys, hover, extra):
    code, _, err = run(capsys, "margins", hover, "--gain", "1e-300", "1e300", *extra)
    assert code == 2
    assert "gain-error factors must lie within [1e-06, 1e+06]" in _one_error(err)


def test_margins_gain_errors_at_the_bounds_are_solved(capsys, hover):
    code, out, err = run(capsys, "margins", hover, "--gain", "1e-6", "1e6", "--json")
    assert code == 0, err


def test_the_memory_budget_is_capped_at_the_machine(capsys, hover, monkeypatch):
    """HHC_MEMORY_BUDGET=1000TiB let a run of 1e10 revolutions through the estimate to a raw
    ArrayMemoryError; the budget is now capped at the physical memory."""
    monkeypatch.setattr(_limits, "physical_memory", lambda: 16 * 2**30)
    monkeypatch.setenv("HHC_MEMORY_BUDGET", "1000TiB")
    assert _limits.memory_budget() == 16 * 2**30
    code, _, err = run(capsys, "run", hover, "--revolutions", 10_000_000_000)
    assert code == 2
    assert "more than this machine has (16 GiB: HHC_MEMORY_BUDGET=1000TiB is capped at it)" in (
        _one_error(err)
    )
    with pytest.raises(ResourceLimitError, match="more than this machine has"):
        _limits.check_memory(2**40, "a TiB", "less")


def test_a_memory_error_past_the_estimates_is_one_line(capsys, hover, monkeypatch):
    import hhc.studies.run

    def oom(*args, **kwargs):
        raise MemoryError("Unable to allocate 74.5 GiB for an array")

    monkeypatch.setattr(hhc.studies.run, "run_scenario", oom)
    code, _, err = run(capsys, "run", hover)
    assert code == 2
    assert _one_error(err) == (
        "hhc: error: out of memory (Unable to allocate 74.5 GiB for an array); ask for a "
        "smaller computation (fewer revolutions, cases or members)"
    )


@pytest.fixture
def garbage_server():
    """A TCP server that answers every connection with 0xff bytes (a length prefix of
    exabytes in dask's framing) and random data."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    stop = threading.Event()

    def serve():
        srv.settimeout(0.2)
        while not stop.is_set():
            try:
                conn, _ = srv.accept()
            except OSError:
                continue
            try:
                conn.sendall(b"\xff" * 64 + bytes(range(256)) * 16)
            except OSError:
                pass
            finally:
                conn.close()

    t = threading.Thread(target=serve, daemon=True)
    t.start()
    yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    stop.set()
    t.join(5)
    srv.close()


def test_a_dask_address_that_answers_garbage(capsys, hover, garbage_server):
    pytest.importorskip("dask.distributed")
    from hhc.studies.dask_executor import _identify

    with pytest.raises(RunError, match="does not answer as a dask scheduler"):
        _identify(garbage_server, 5)
    argv = ["sweep", "--scenario", hover, "--param", "alpha", "0.5", "--no-progress"]
    code, _, err = run(capsys, *argv, "--dask", garbage_server, "--dask-timeout", "5")
    assert code == 1
    assert f"the server at '{garbage_server}' does not answer as a dask scheduler" in (
        _one_error(err)
    )

"""Failures visible and outputs honest (issue 11), through ``hhc.cli.main`` in process: exit codes
(2 bad input, 1 a run that fails), destinations checked before any model is built, atomic
outputs with a manifest, notes on replaced files and on files of an earlier run, the memory
budget, overflow as an error, controllers whose updates fail, warnings never before an error.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from hhc.cli import main
from hhc.errors import InputError, ResourceLimitError, RunError, ScenarioError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
HOVER = (EXAMPLES / "hover_servoflap_hhc.toml").read_text()
ALLOC = (EXAMPLES / "forward_flight_allocation.toml").read_text()


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _never(*args, **kwargs):
    raise AssertionError("the model was built before the bad destination was found")


@pytest.fixture
def hover(tmp_path):
    path = tmp_path / "hover.toml"
    path.write_text(HOVER.replace("revolutions = 60", "revolutions = 6"))
    return path


# -- destinations before the work ------------------------------------------------------------
def test_unwritable_plot_folder_found_before_the_run(capsys, hover, monkeypatch):
    import hhc.studies.run

    monkeypatch.setattr(hhc.studies.run, "run_scenario", _never)
    code, _, err = run(capsys, "run", hover, "--plot", f"{hover}/sub")
    assert code == 2
    assert (
        err.strip() == f"hhc: error: --plot {hover}/sub: cannot write there: {hover} is not a "
        "folder; give a folder"
    )


def test_figure_under_a_file_names_the_file(capsys):
    """The message named 'File exists: /dev/null' before: it now says what is wrong."""
    code, _, err = run(capsys, "modes", "--rotor", "ch47-model", "--plot", "/dev/null/x.png")
    assert code == 2
    assert "/dev/null is not a folder" in err and err.count("\n") == 1


def test_sweep_outputs_checked_before_the_sweep(capsys, tmp_path, monkeypatch):
    import hhc.studies.sweeps

    monkeypatch.setattr(hhc.studies.sweeps, "sweep", _never)
    (tmp_path / "f").write_text("")
    code, _, err = run(capsys, "sweep", "--param", "mu", "0", "--csv", tmp_path / "f" / "x.csv")
    assert code == 2 and "is not a folder" in err
    code, _, err = run(capsys, "sweep", "--param", "mu", "0", "--json", tmp_path)
    assert code == 2 and "is a folder; give a file name" in err
    code, _, err = run(
        capsys, "sweep", "--param", "mu", "0", "--json", tmp_path / "a", "--csv", tmp_path / "a"
    )
    assert code == 2 and "the same file is given for two outputs" in err


# -- atomic outputs and the manifest ---------------------------------------------------------
def test_run_writes_a_manifest_and_notes_replacements(capsys, hover, tmp_path):
    out = tmp_path / "out"
    code, _, err = run(capsys, "run", hover, "--plot", out)
    assert code == 0 and "replaced" not in err
    names = sorted(p.name for p in out.iterdir())
    assert names == ["manifest.json", "run_harmonics.png", "run_time_history.png"]
    m = json.loads((out / "manifest.json").read_text())
    assert m["command"] == f"hhc run {hover} --plot {out}"
    assert m["files"] == ["run_harmonics.png", "run_time_history.png"]
    assert m["inputs"]["scenario"]["sha256"] and m["inputs"]["rotor"]["builtin"]
    assert m["version"] and m["time"].endswith("+00:00")
    # the same run again: each file replaced with a note, no scratch file left behind
    code, _, err = run(capsys, "run", hover, "--plot", out)
    assert code == 0
    assert err.count("(replaced the existing file)") == 2
    assert sorted(p.name for p in out.iterdir()) == names


def test_files_of_an_earlier_run_are_named(capsys, hover, tmp_path):
    """A folder that holds a file an earlier run wrote (listed in its manifest) and this run
    does not rewrite is never silently mixed: the note and the new manifest name it."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "run_blade_outputs.png").write_bytes(b"from a forward-flight run")
    (out / "manifest.json").write_text(json.dumps({"files": ["run_blade_outputs.png"]}))
    code, _, err = run(capsys, "run", hover, "--plot", out)
    assert code == 0
    assert f"note: {out} also holds run_blade_outputs.png from an earlier run" in err
    m = json.loads((out / "manifest.json").read_text())
    assert m["earlier_files"] == ["run_blade_outputs.png"]
    assert "run_blade_outputs.png" not in m["files"]


def test_a_failed_write_leaves_the_old_file(tmp_path):
    from hhc._files import atomic_path

    path = tmp_path / "x.json"
    path.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(path) as tmp:
        tmp.write_text("half")
        raise RuntimeError("the writer failed")
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["x.json"]


# -- exit codes of runs that fail -------------------------------------------------------------
def test_controller_that_never_commands_fails_the_run(capsys, tmp_path):
    """A trim beyond the limit makes every allocation infeasible: the command is never changed.
    The run used to report 0 % reduction and exit 0; it now fails naming the statuses."""
    path = tmp_path / "s.toml"
    path.write_text(
        ALLOC.replace("trim_deg = [0.5, 0.0, 0.0]", "trim_deg = [6.0, 0.0, 0.0]").replace(
            "revolutions = 40", "revolutions = 4"
        )
    )
    code, _, err = run(capsys, "run", path)
    assert code == 1
    assert "never produced a command: all 3 updates failed (infeasible x3)" in err


def test_no_update_due_is_bad_input(capsys, hover):
    text = hover.read_text().replace("settle_revs = 1 ", "settle_revs = 100 ")
    hover.write_text(text)
    code, _, err = run(capsys, "run", hover)
    assert code == 2 and "made no update in 6 revolutions (settle_revs = 100" in err


def test_summary_counts_updates(hover):
    from hhc.studies.run import run_scenario
    from hhc.studies.scenario import load_scenario

    s = run_scenario(load_scenario(hover)).summary
    # settle_revs = 1, update_every = 1: updates at revolutions 1, 3, 5 of 6
    assert (s["updates"], s["failed_updates"], s["failed_update_status"]) == (3, 0, None)


def test_sweep_with_a_failing_case_exits_1(capsys, tmp_path):
    """A case that fails at run time is a failed sweep (exit 1); --keep-going keeps the other
    rows (JSON written) and still exits 1."""
    argv = ["sweep", "--param", "settle_revs", "1", "1000", "--revolutions", "4"]
    argv += ["--workers", "1", "--no-progress"]
    code, _, err = run(capsys, *argv)
    assert code == 1 and "sweep case 1 failed" in err
    code, out, err = run(capsys, *argv, "--keep-going", "--json", tmp_path / "s.json")
    assert code == 1 and "1 of 2 sweep cases failed" in err
    from hhc.studies.load import load_result

    rows = load_result(tmp_path / "s.json").rows
    assert rows[0]["error"] is None and "made no update" in rows[1]["error"]


def test_overflow_is_a_run_error_naming_the_revolution():
    """A disturbance growing 11x per revolution overflows the squares of the vibration index
    after about 145 revolutions (11^145 ~ 1e151, squared 1e302, times the ~1e6 of g units);
    the API (which has no scenario's growth check) raises instead of returning NaN."""
    from hhc.core.disturbance import HubDisturbance
    from hhc.core.simulation import simulate
    from hhc.studies.scenario import default_study, plant_of

    _, dp = plant_of(default_study().with_values({"flight.mu": 0.0}))
    dist = HubDisturbance(amplitude=(0.05, 0.0, 0.0), growth_per_rev=10.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning escapes either
        with pytest.raises(RunError, match=r"overflowed: .* not finite from revolution \d+ of 400"):
            simulate(dp, None, revolutions=400, disturbance=dist)


def test_growth_typo_refused_up_front(tmp_path):
    """growth_per_rev is relative per revolution: 10 (a typo for 0.10) would grow the
    disturbance 11^60 = 3e62 times; refused when the growth over the run exceeds 1000x."""
    from hhc.studies.scenario import load_scenario

    path = tmp_path / "s.toml"
    phase = "phase_deg = [0.0, 60.0, -30.0]"
    path.write_text(HOVER.replace(phase, "growth_per_rev = 10"))
    with pytest.raises(ScenarioError, match=r"growth_per_rev = 10 makes the disturbance grow"):
        load_scenario(path)
    path.write_text(HOVER.replace(phase, "growth_per_rev = 0.1"))  # 1.1^60 = 304
    assert load_scenario(path).revolutions == 60
    path.write_text(path.read_text().replace("revolutions = 60", "revolutions = 80"))
    with pytest.raises(ScenarioError, match=r"\(1 \+ 0.1\)\^80 = 2.05e\+03"):  # 1.1^80
        load_scenario(path)


# -- the memory budget -----------------------------------------------------------------------
def test_memory_budget_refuses_before_allocating(capsys, monkeypatch, hover):
    code, _, err = run(capsys, "run", hover, "--revolutions", 10**9)
    assert code == 2
    assert "a simulation of 1000000000 revolutions x 64 steps would need about" in err
    assert "more than the budget of 2 GiB" in err and "HHC_MEMORY_BUDGET" in err
    code, _, err = run(capsys, "modes", "--rotor", "ch47-model", "--elements", 100_000)
    assert code == 2 and "a finite-element mesh of 100000 elements" in err


def test_memory_budget_environment_variable(monkeypatch):
    from hhc import _limits
    from hhc._limits import check_memory, memory_budget

    monkeypatch.setattr(_limits, "physical_memory", lambda: 2**40)  # the cap: test_hostile_limits
    monkeypatch.setenv("HHC_MEMORY_BUDGET", "8GiB")
    assert memory_budget() == 8 * 2**30
    check_memory(4 * 2**30, "four GiB", "less")
    monkeypatch.setenv("HHC_MEMORY_BUDGET", "1.5e6")
    assert memory_budget() == 1_500_000
    with pytest.raises(ResourceLimitError, match=r"four GiB would need about 4 GiB .* 1.43 MiB"):
        check_memory(4 * 2**30, "four GiB", "less")
    for bad in ("lots", "-1GB", "0", "8 parsecs"):
        monkeypatch.setenv("HHC_MEMORY_BUDGET", bad)
        with pytest.raises(InputError, match="is not a memory size"):
            memory_budget()


def test_allocator_and_discretization_sizes_checked():
    from hhc.controllers.allocation import FlapLimitedAllocator
    from hhc.controllers.limiters import ActuatorGroup
    from hhc.core.discrete import discretize
    from hhc.studies.scenario import default_study, plant_of

    with pytest.raises(ResourceLimitError, match="an allocator with 100000000 azimuth samples"):
        FlapLimitedAllocator(
            (6, 6),
            [ActuatorGroup("flap", (0, 1, 2, 3, 4, 5), 5.0)],
            (1.0, 0.0, 0.0),
            3,
            3,
            n_azimuth=10**8,
        )
    plant, _ = plant_of(default_study().with_values({"flight.mu": 0.0}))
    with pytest.raises(ResourceLimitError, match="lifted maps of 100000000 steps"):
        discretize(plant, 10**8)


# -- warnings ------------------------------------------------------------------------------
def test_warnings_become_notes_and_never_precede_an_error(capsys, monkeypatch):
    import hhc.models

    real = hhc.models.blade_modes

    def warn_then(fail):
        def f(*a, **k):
            warnings.warn("ill-conditioned eigenproblem", RuntimeWarning, stacklevel=1)
            np.float64(1.0) / np.float64(0.0)  # a numpy RuntimeWarning too
            if fail:
                raise InputError("n_modes is too large")
            return real(*a, **k)

        return f

    monkeypatch.setattr(hhc.models, "blade_modes", warn_then(True))
    code, _, err = run(capsys, "modes", "--rotor", "ch47-model")
    assert code == 2 and err == "hhc: error: n_modes is too large\n"
    monkeypatch.setattr(hhc.models, "blade_modes", warn_then(False))
    code, _, err = run(capsys, "modes", "--rotor", "ch47-model")
    assert code == 0
    assert err.splitlines() == [
        "note: RuntimeWarning: ill-conditioned eigenproblem",
        "note: RuntimeWarning: divide by zero encountered in scalar divide",
    ]

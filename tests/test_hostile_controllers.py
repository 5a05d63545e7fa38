"""Issue 21, user controllers (``[controller] name = "module:Class"``) that misbehave: every
failure is one clean error line naming the controller and the call (``import``,
``from_context() / __init__()``, ``reset()``, ``initial_command()``, ``update()``,
``discrete()``); a single failing update is a held command, a warning and a count in the
summary (as the README says); ``sys.exit`` at import cannot end the command with exit code 0;
a module that prints cannot break ``--json``; ``compare --controllers module:Class`` runs."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest

from hhc.cli import main
from hhc.errors import RunError, ScenarioError
from hhc.studies.run import run_scenario
from hhc.studies.scenario import load_scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
HOVER = (EXAMPLES / "hover_servoflap_hhc.toml").read_text()

MODULE = '''
import sys
import numpy as np
from hhc.controllers.base import HarmonicController, SampledController

PHASE = "{phase}"
if PHASE == "import":
    raise RuntimeError("boom at import")
if PHASE == "exit":
    sys.exit(0)
print("hello from the module")  # stdout: must not reach --json


class C(HarmonicController):
    """A controller failing where PHASE says."""

    options = ()

    def __init__(self, T):
        if PHASE == "init":
            raise RuntimeError("boom in init")
        self.T, self.calls = T, 0

    @classmethod
    def from_context(cls, context, options):
        return cls(context.T)

    def reset(self):
        print("reset")
        if PHASE == "reset":
            raise RuntimeError("boom in reset")

    def initial_command(self):
        if PHASE == "initial":
            raise ValueError("boom in initial")
        return np.zeros(self.T.shape[1])

    def update(self, rev, z):
        self.calls += 1
        if PHASE == "update":
            raise RuntimeError("boom in update")
        if PHASE == "once" and rev == 2:
            raise ZeroDivisionError("boom once")
        if PHASE == "string":
            return "abc"
        return -0.5 * np.linalg.lstsq(self.T, z, rcond=None)[0]


class S(SampledController):
    """A sampled controller failing in discrete."""

    options = ()

    def reset(self):
        pass

    def discrete(self, dt_psi):
        if PHASE == "discrete":
            raise RuntimeError("boom in discrete")
        return "not matrices"


class Abstract(HarmonicController):
    options = ()
'''


def _scenario(tmp_path: Path, phase: str, cls: str = "C", revolutions: int = 6) -> Path:
    (tmp_path / f"mod_{phase}.py").write_text(textwrap.dedent(MODULE.format(phase=phase)))
    path = tmp_path / "s.toml"
    head = HOVER.split("[controller]")[0]
    path.write_text(
        f'{head}[controller]\nname = "mod_{phase}:{cls}"\n[simulation]\n'
        f"revolutions = {revolutions}\n"
    )
    return path


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(
    "phase, cls, code, message",
    [
        ("import", "C", 2, r"importing module 'mod_import' failed: RuntimeError: boom at import"),
        ("exit", "C", 2, r"importing module 'mod_exit' called sys.exit\(0\); a controller module"),
        ("init", "C", 2, r"building C failed in from_context\(\) / __init__\(\): RuntimeError"),
        ("abstract", "Abstract", 2, r"Abstract is abstract: define its methods initial_command, "
         r"reset, update"),
        ("reset", "C", 1, r"the user controller 'mod_reset:C' failed in reset\(\): RuntimeError"),
        ("initial", "C", 1, r"'mod_initial:C' failed in initial_command\(\): ValueError: boom"),
        ("update", "C", 1, r"the controller 'mod_update:C' never produced a command: all 6 "
         r"updates failed \(RuntimeError: boom in update x6\)"),
        ("string", "C", 1, r"all 6 updates failed \(.*update\(\) returned a str, not numbers x6\)"),
        ("discrete", "S", 1, r"'mod_discrete:S' failed in discrete\(\): RuntimeError: boom"),
        ("matrices", "S", 1, r"'mod_matrices:S': discrete\(\) must return the four matrices "
         r"\(Ak, Bk, Ck, Dk\), not a str"),
    ],
    ids=["import", "sys-exit", "init", "abstract", "reset", "initial-command", "every-update",
         "string-command", "discrete", "discrete-not-matrices"],
)  # fmt: skip
def test_a_failing_user_controller_is_one_clean_error(capsys, tmp_path, phase, cls, code, message):
    import re

    path = _scenario(tmp_path, phase, cls)
    got, out, err = run(capsys, "run", path)
    lines = err.strip().splitlines()
    assert got == code, err
    assert "Traceback" not in err
    assert lines[-1].startswith(f"hhc: error: {path}"), lines[-1]
    assert re.search(message, lines[-1]), lines[-1]
    assert out == ""
    expected = ScenarioError if code == 2 else RunError
    with pytest.raises(expected, match=message):
        run_scenario(load_scenario(path))


def test_a_single_failing_update_is_a_counted_warning(capsys, tmp_path):
    """As the README says: held command, a warning on stderr, ``failed_updates`` = 1 of 12."""
    path = _scenario(tmp_path, "once", revolutions=12)
    code, out, err = run(capsys, "run", path, "--json")
    assert code == 0, err
    summary = json.loads(out)  # the module's prints went to stderr
    assert summary["updates"] == 12 and summary["failed_updates"] == 1
    assert summary["failed_update_status"] == "ZeroDivisionError: boom once x1"
    warning = [x for x in err.splitlines() if "updates of the controller" in x]
    assert warning == [
        "warning: 1 of 12 updates of the controller 'mod_once:C' failed (ZeroDivisionError: "
        "boom once x1); the command was held at those updates"
    ]
    assert "hello from the module" in err and "reset" in err


def test_a_module_that_prints_keeps_json_clean(capsys, tmp_path):
    path = _scenario(tmp_path, "quiet")
    code, out, err = run(capsys, "run", path, "--json")
    assert code == 0, err
    assert json.loads(out)["controller"] == "mod_quiet:C"
    assert "hello from the module" in err


def test_sys_exit_at_import_does_not_exit_the_process(tmp_path):
    """In a fresh process (the module cache of this one holds the other modules)."""
    import subprocess
    import sys

    path = _scenario(tmp_path, "exit")
    p = subprocess.run(
        [sys.executable, "-m", "hhc", "run", str(path)], capture_output=True, text=True
    )
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert "called sys.exit(0)" in p.stderr.strip().splitlines()[-1]


def test_compare_runs_a_user_controller(capsys, tmp_path, monkeypatch):
    """The README lists user controllers for compare (the module on the Python path).

    The law u <- -0.5 T^+ z on the exact hover T (z = z0 + T u) iterates u <- -0.5 (u* + u),
    u* = T^+ z0: its fixed point is u = -u*/3, so z -> 2/3 z0, a reduction of 100/3 %, reached
    with the error halving every revolution (0.5^9 of the first after 10 revolutions: the
    reduction within 0.05 %)."""
    path = _scenario(tmp_path, "quiet", revolutions=10)
    path.write_text(path.read_text().replace('"mod_quiet:C"', '"hhc"'))
    monkeypatch.syspath_prepend(str(tmp_path))
    code, out, err = run(capsys, "compare", "--scenario", path, "--actuators", "servoflap",
                         "--controllers", "mod_quiet:C", "hhc", "--json")  # fmt: skip
    assert code == 0, err
    runs = json.loads(out)["runs"]
    assert [r["controller"] for r in runs] == ["mod_quiet:C", "hhc"]
    assert runs[0]["vibration_reduction_percent"] == pytest.approx(100 / 3, abs=0.05)
    code, _, err = run(capsys, "compare", "--scenario", path, "--controllers", "hhc-clipd")
    assert code == 2 and "or a user controller 'package.module:Class'" in err


@pytest.mark.parametrize("scale", [1e200, 1e300])
def test_a_huge_tmatrix_through_the_python_api_is_an_input_error(scale):
    """A finite but huge T-matrix (T' T overflows) is refused by the controller's own check
    with the bound named, not passed on to the eigenvalue solver (LinAlgError before)."""
    import numpy as np

    from hhc.controllers import TMatrixController
    from hhc.errors import InputError

    T = scale * (np.ones((6, 6)) + np.eye(6))
    with pytest.raises(InputError, match=r"T entries must be at most 1e\+100 in magnitude"):
        TMatrixController(T=T)

"""User controllers by name, ``[controller] name = "package.module:Class"``: imported lazily,
options validated by the class's declaration, clear errors for every way the name can be wrong.
(The example user controllers also run through the registry contract suite,
tests/test_registry.py.)"""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from hhc.errors import ScenarioError
from hhc.studies.run import run_scenario
from hhc.studies.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]

MODULE = '''
import numpy as np
from hhc.controllers.base import HarmonicController
from hhc.options import Option


class Hold(HarmonicController):
    """Holds a fixed fraction of the least-squares cancelling command."""

    options = (Option("fraction", "float", 0.5, "share of the cancelling command", lo=0.0,
                      hi=1.0),)

    def __init__(self, T, fraction):
        self.pinv, self.fraction, self.events = np.linalg.pinv(T), fraction, []
        self.u = np.zeros(T.shape[1])

    @classmethod
    def from_context(cls, context, options):
        return cls(context.T, options["fraction"])

    def reset(self):
        self.u[:], self.events = 0.0, []

    def initial_command(self):
        return self.u.copy()

    def update(self, rev, z):
        if rev == 0:  # z of revolution 0 is the open-loop response
            self.u = -self.fraction * (self.pinv @ z)
        return self.u.copy()


class NotAController:
    options = ()
'''


def _scenario(tmp_path: Path, controller: str) -> Path:
    (tmp_path / "mycontrol.py").write_text(textwrap.dedent(MODULE))
    path = tmp_path / "s.toml"
    path.write_text(
        textwrap.dedent(
            f"""
            [rotor]
            name = "ch47-model"
            [disturbance.hub]
            amplitude_g = [0.04, 0.0, 0.0]
            [controller]
            {controller}
            [simulation]
            revolutions = 6
            """
        )
    )
    return path


def test_a_user_controller_runs_beside_its_scenario(tmp_path):
    """The module beside the scenario file is found; the declared option is read; the law
    (half the cancelling command, once) halves the steady N/rev thrust in hover, where the
    sampled-data T-matrix is exact."""
    path = _scenario(tmp_path, 'name = "mycontrol:Hold"\nfraction = 0.5')
    res = run_scenario(load_scenario(path))
    assert res.summary["controller"] == "mycontrol:Hold"
    assert res.summary["vibration_reduction_percent"] == pytest.approx(50.0, abs=0.5)
    again = load_scenario(path).to_dict()
    assert again["controller"] == {"name": "mycontrol:Hold"}  # 0.5 is the declared default


@pytest.mark.parametrize(
    "controller, message",
    [
        ('name = "mycontrol:Hold"\nfraction = 2.0', r"\[controller\] fraction"),
        ('name = "mycontrol:Hold"\nfractoin = 0.5', r"unknown key 'fractoin' in \[controller\]"),
        ('name = "nomodule_xyz:Hold"', "cannot import module 'nomodule_xyz'"),
        ('name = "mycontrol:Missing"', "module 'mycontrol' has no class 'Missing'"),
        ('name = "mycontrol:NotAController"', "must be a subclass of"),
        ('name = "my-control:Hold"', "'package.module:Class' \\(Python identifiers\\)"),
    ],
    ids=["out-of-range", "unknown-key", "no-module", "no-class", "not-a-controller", "bad-name"],
)
def test_user_controller_errors_name_the_file_and_the_problem(tmp_path, controller, message):
    path = _scenario(tmp_path, controller)
    with pytest.raises(ScenarioError, match=message) as exc:
        load_scenario(path)
    assert str(path) in str(exc.value)


def test_example_user_controller_scenario_runs():
    res = run_scenario(load_scenario(ROOT / "examples" / "user_controller.toml"))
    assert res.summary["vibration_reduction_percent"] > 90.0

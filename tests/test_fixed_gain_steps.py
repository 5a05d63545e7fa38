"""Sample rates (issue 18, item 5): the scenario's ``steps_per_rev`` message names the real
minimum for its controller and actuators.

Every run needs ``K > 2 (N + 1)`` (the blade sees up to (N + 1)/rev); a controller that bounds
the blade between samples (``respects_limits`` in the registry) also needs each used servo's
hold ripple below 1.  The minimum is computed here from the hold envelope itself, stepping K
up from ``2 (N + 1) + 1``, independently of :func:`hhc.core.intersample.min_steps_per_rev`.
"""

from __future__ import annotations

import pytest

from hhc.controllers.registry import controller_names
from hhc.controllers.registry import entry as controller_entry
from hhc.core.intersample import hold_envelope
from hhc.errors import ScenarioError
from hhc.studies.scenario import default_study

N = 3  # the default study's model CH-47 is 3-bladed
SERVOS = {"swashplate": (8.0, 0.7), "servoflap": (10.0, 0.7)}  # hhc.defaults


def _need(name: str, use: str, servos: dict) -> int:
    need = 2 * (N + 1) + 1
    if controller_entry(name).respects_limits:
        for k in tuple(servos) if use == "both" else (use,):
            K = 2 * (N + 1) + 1
            while hold_envelope(*servos[k], N, K).ripple >= 1.0:
                K += 1
            need = max(need, K)
    return need


def _study(name: str, use: str, steps: int, extra: dict | None = None):
    values = {
        "controller.name": name,
        "actuators.use": use,
        "simulation.steps_per_rev": steps,
        **(extra or {}),
    }
    if name == "open-loop":
        values["controller.u_deg"] = [0.0] * (6 if use != "both" else 12)
    return default_study().with_values(values)


@pytest.mark.parametrize("use", ["swashplate", "servoflap", "both"])
@pytest.mark.parametrize("name", controller_names())
def test_steps_message_names_the_minimum_of_the_controller_and_actuators(name, use):
    """Below the minimum the scenario is refused naming it (never the limiter's internal
    ripple range); at the minimum it is accepted."""
    need = _need(name, use, SERVOS)
    limited = controller_entry(name).respects_limits
    assert need == (10 if limited and use != "swashplate" else 9)
    for steps in sorted({8, need - 1}):
        with pytest.raises(ScenarioError, match="steps_per_rev") as err:
            _study(name, use, steps)
        msg = str(err.value)
        assert f"steps_per_rev = {steps} is too few" in msg
        assert f"use steps_per_rev >= {need}" in msg
        assert "ripple = " not in msg
        if need > 9:
            assert f"controller {name!r}" in msg and "servoflap servo" in msg
    _study(name, use, need)  # accepted


def test_a_fast_swashplate_servo_sets_the_minimum_on_both():
    """With a 20/rev swashplate servo (its held step overshoots more between samples) the
    limit-aware controllers need more steps than the servoflap's 10: the message names the
    swashplate and its own minimum."""
    slow = {"swashplate": (20.0, 0.7), "servoflap": (10.0, 0.7)}
    need = _need("allocation", "both", slow)
    assert need > 10
    extra = {"actuators.swashplate.bandwidth_per_rev": 20.0}
    with pytest.raises(ScenarioError, match=f"use steps_per_rev >= {need}") as err:
        _study("allocation", "both", need - 1, extra)
    assert "the swashplate servo's hold ripple (20/rev, damping 0.7)" in str(err.value)
    _study("allocation", "both", need, extra)
    _study("hhc", "both", 9, extra)  # no limiter: the blade's 4/rev alone

"""Sample rates (issue 18, item 5): ``steps_per_rev`` is validated against what each
controller and limiter needs, and a run whose limiter held the command below its limit says so
in its summary (``held_below_limit_deg``, ``limiter_note``) and by how much."""

from __future__ import annotations

import pytest

from hhc.controllers.limiters import AT_BOUND, NOTE_HEADROOM, group_envelopes
from hhc.core.intersample import hold_envelope, min_steps_per_rev
from hhc.core.plant import make_plant
from hhc.errors import InputError, ScenarioError
from hhc.models import FlightCondition
from hhc.studies.run import run_scenario, summary_text
from hhc.studies.scenario import build, default_study

LIMITED = ("hhc-clipped", "hhc-rls", "hhc-kalman", "allocation")


def _run(name: str, steps: int, revolutions: int = 30, **values):
    sc = default_study().with_values(
        {
            "controller.name": name,
            "simulation.steps_per_rev": steps,
            "simulation.revolutions": revolutions,
            **values,
        }
    )
    return run_scenario(sc, details=False).summary


@pytest.mark.parametrize("name", ["hhc-clipped", "allocation"])
def test_a_limiter_that_holds_the_command_far_below_its_limit_is_noted(name):
    """At 12 steps per revolution the servoflap's hold ripple is 0.60 of the command and the
    transition governor's bound of each step's transient is far above the blade's motion: the
    limit-aware controllers end far below the 5 deg limit (the issue: ~50 % reduction, peaks
    of ~1.7 deg) while plain HHC reaches 100 %.  The summary says which group was held, by
    the limit less the run's own peak (to round-off), and the note gives that headroom and
    names the limiter that held it."""
    s = _run(name, 12)
    held = s["held_below_limit_deg"]
    assert set(held) == {"servoflap"}
    head = s["limit_deg"]["servoflap"] - s["peak_deflection_deg"]["servoflap"]
    assert held["servoflap"] == pytest.approx(head, rel=1e-12)
    assert held["servoflap"] > NOTE_HEADROOM * s["limit_deg"]["servoflap"]
    note = s["limiter_note"]
    assert note.startswith("servoflap: a limiter held the command ")
    assert f"{held['servoflap']:.3g} deg below the 5 deg limit" in note
    assert "transition governor" in note and "12 steps per revolution" in note
    assert "note       servoflap: a limiter held" in summary_text(s)
    plain = _run("hhc", 12)
    assert plain["held_below_limit_deg"] is None and plain["limiter_note"] is None
    assert plain["vibration_reduction_percent"] > s["vibration_reduction_percent"] + 20.0


def test_no_note_where_nothing_held_the_command_and_none_at_a_tight_bound():
    """At 64 steps the default study is within the limits (nothing held: ``{}``, no note).
    With a 1 deg limit the clipper holds the command at its bound, but the bound is tight
    (hold ripple 0.003 at 64 steps): the group is reported held, its headroom the limit less
    the peak, below 5 % of the limit, so no note."""
    s = _run("hhc-clipped", 64)
    assert s["held_below_limit_deg"] == {} and s["limiter_note"] is None
    t = _run("hhc-clipped", 64, **{"actuators.servoflap.limit_deg": 1.0})
    head = t["held_below_limit_deg"]["servoflap"]
    assert head == pytest.approx(1.0 - t["peak_deflection_deg"]["servoflap"], rel=1e-12)
    assert 0.0 <= head < NOTE_HEADROOM * 1.0
    assert t["limiter_note"] is None
    assert t["vibration_reduction_percent"] < 90.0  # the limit binds
    assert 0.0 < AT_BOUND < 1.0


@pytest.mark.parametrize("name", LIMITED)
@pytest.mark.parametrize("steps", [9, 8, 3])
def test_too_few_steps_for_a_limiter_is_an_input_error_naming_the_minimum(name, steps):
    """Below what the limiters need (the hold ripple of the 10/rev servoflap is 1.07 at 9
    steps; at 8 and fewer the blade's 4/rev is not resolved) every limit-aware controller is
    refused naming the fewest steps that work, computed here from the servo's hold envelope:
    the first K > 2 (N + 1) with a ripple below 1."""
    need = next(K for K in range(9, 64) if hold_envelope(10.0, 0.7, 3, K).ripple < 1.0)
    assert need == min_steps_per_rev(10.0, 0.7, 3) == 10
    with pytest.raises((InputError, ScenarioError), match=r"steps_per_rev") as err:
        # the scenario refuses K <= 2 (N + 1) when it is read, the limiters a ripple >= 1
        # when the controller is built
        build(
            default_study().with_values(
                {"controller.name": name, "simulation.steps_per_rev": steps}
            )
        )
    msg = str(err.value)
    # the real minimum of a limit-aware controller, also where 2 (N + 1) = 8 is not resolved
    assert f"use steps_per_rev >= {need}" in msg
    if steps <= 8:
        assert "must be > 2 (N + 1) = 8" in msg
    assert "ripple = " not in msg  # never the internal range message of ActuatorGroup


@pytest.mark.parametrize(
    "value, match",
    [(True, "integer"), (12.5, "integer"), ("12", "integer"), (-4, r"allowed range: integer >= 1")],
    ids=["bool", "float", "str", "negative"],
)
def test_hostile_steps_per_rev_in_a_scenario(value, match):
    """Non-integer or negative step counts are refused by the scenario, naming the key."""
    with pytest.raises(ScenarioError, match="steps_per_rev") as err:
        default_study().with_values({"simulation.steps_per_rev": value})
    assert err.match(match)


@pytest.mark.parametrize("steps", [8, True, 12.0])
def test_group_envelopes_refuses_bad_step_counts_naming_the_minimum(steps):
    """The limiter's own entry (not only the scenario) gives a clear error: an integer above
    2 (N + 1), and the fewest that give every servo a hold ripple below 1."""
    plant = make_plant("ch47-model", FlightCondition(0.2), actuators="both")
    with pytest.raises(InputError, match="steps_per_rev") as err:
        group_envelopes(plant, steps)
    if steps == 8:
        assert err.match(r"use steps_per_rev >= 10")
    else:
        assert err.match("must be an integer")

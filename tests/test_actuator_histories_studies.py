"""Actuator loads in the studies (issue 19, item 4): ``hhc run``, ``hhc compare`` and
``hhc sweep`` report, per actuator group, the peak hinge moment / pitch-link moment, the
actuator power and the centrifugal load at the achieved reduction, and the comparison table
prints them beside the degrees.

The numbers themselves are checked against the harmonic loads in
``tests/test_actuator_histories.py``; here: that every study reports the summary's values
(the same numbers in the table, the sweep row and the text), per group, for each actuator set.
"""

from __future__ import annotations

import numpy as np
import pytest

from hhc.studies.comparison import compare, table
from hhc.studies.run import run_scenario, summary_text
from hhc.studies.scenario import default_study
from hhc.studies.sweeps import sweep

REVS = 12
GROUPS = {
    "swashplate": {"swashplate"},
    "servoflap": {"servoflap"},
    "both": {"swashplate", "servoflap"},
}


@pytest.fixture(scope="module")
def result():
    base = default_study().with_values({"simulation.revolutions": REVS})
    return compare(base, controllers=("hhc-clipped",), capacity=False)


def test_compare_reports_loads_per_actuator_group(result):
    for r in result.runs:
        s = r.summary
        groups = GROUPS[r.actuators]
        assert set(s["actuator_power_W"]) == groups
        assert set(s["peak_actuator_power_W"]) == groups
        flaps = groups - {"swashplate"}
        assert set(s["peak_hinge_moment_Nm"]) == flaps
        assert set(s["servoflap_centrifugal_g"]) == flaps
        # the pitch link carries the root torsion in every run (held without the swashplate)
        assert s["peak_pitch_moment_Nm"]["swashplate"] > 0
        for g in groups:
            assert 0 < s["actuator_power_W"][g] <= s["peak_actuator_power_W"][g]
        # the summary is the last 10 % of the run (one revolution here) of the histories
        loads = r.simulation.actuator_loads(REVS - 1)
        assert s["peak_pitch_moment_Nm"]["swashplate"] == pytest.approx(
            np.max(np.abs(loads.pitch_link_moment)), rel=1e-12
        )


def test_compare_table_prints_the_load_columns(result):
    text = table(result)
    assert "moment [Nm]" in text and "power [W]" in text
    both = result.run("both", "hhc-clipped").summary
    line = next(x for x in text.splitlines() if x.startswith("both"))
    assert f"pitch {both['peak_pitch_moment_Nm']['swashplate']:.3g}" in line
    assert f"flap {both['peak_hinge_moment_Nm']['servoflap']:.3g}" in line
    assert f"flap {both['actuator_power_W']['servoflap']:.3g}" in line
    cols = result.columns()
    assert cols["actuator_power_W_servoflap"][-1] == both["actuator_power_W"]["servoflap"]


def test_run_text_and_sweep_rows_carry_the_loads():
    sc = default_study().with_values({"simulation.revolutions": REVS, "actuators.use": "both"})
    res = run_scenario(sc)
    s = res.summary
    text = summary_text(s)
    assert "hinge, centrifugal" in text and "pitch link" in text
    assert f"{s['actuator_power_W']['servoflap']:.4g}" in text
    out = sweep(
        default_study().with_values({"simulation.revolutions": REVS}),
        {"actuators": ["servoflap", "both"]},
        workers=1,
        progress=False,
    )
    row = out.rows[-1]
    assert row["actuators"] == "both"
    assert row["actuator_power_servoflap_W"] == pytest.approx(s["actuator_power_W"]["servoflap"])
    assert row["peak_hinge_moment_servoflap_Nm"] == pytest.approx(
        s["peak_hinge_moment_Nm"]["servoflap"]
    )
    assert row["peak_pitch_moment_Nm"] == pytest.approx(s["peak_pitch_moment_Nm"]["swashplate"])
    assert row["centrifugal_servoflap_g"] == s["servoflap_centrifugal_g"]["servoflap"]
    assert "actuator_power_swashplate_W" not in out.rows[0]

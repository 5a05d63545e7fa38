"""Actuator loads in the studies (issue 19, item 4): ``hhc run``, ``hhc compare`` and
``hhc sweep`` report, per actuator group, the peak hinge moment / pitch-link moment, the
actuator power and the centrifugal load at the achieved reduction, and the comparison table
prints them beside the degrees.

The numbers themselves are checked against the harmonic loads in
``tests/test_actuator_histories.py``; here: that every study reports the summary's values
(the same numbers in the table, the sweep row and the text), per group, for each actuator set.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hhc.errors import InputError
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


def test_power_plot_handle(result, tmp_path):
    """The figure: one marker per run at its total actuator power per blade (the summary's,
    summed over the set's groups) and its residual vibration; styles per controller and set."""
    from hhc.plotting.loads import power_plot
    from hhc.plotting.study import write_plots
    from hhc.plotting.style import actuator_style, controller_style

    h = power_plot(result)
    assert len(h.axes) == 1 and len(h.lines) == len(result.runs)
    assert set(h.labels) == {f"{r.actuators}/{r.controller}" for r in result.runs}
    for r, ln in zip(result.runs, h.lines, strict=True):
        total = sum(r.summary["actuator_power_W"].values())
        assert ln.get_xdata()[0] == h.power_W[ln.get_label()] == total
        assert ln.get_marker() == actuator_style(r.actuators).marker
        assert ln.get_markerfacecolor() == controller_style(r.controller).color
        y = ln.get_ydata()[0]
        if h.transform == "residual":
            s = r.summary
            residual = 100 * s["final_vibration_g"] / s["baseline_vibration_g"]
            assert y == pytest.approx(max(residual, 1e-4))  # the floor: 1e-6 of the open loop
            assert h.axes[0].get_ylim()[0] == pytest.approx(1e-4)
        else:
            assert y == r.vibration_reduction_percent
    assert h.axes[0].get_xscale() == "log"
    peak = power_plot(result, statistic="peak")
    assert all(
        peak.power_W[f"{r.actuators}/{r.controller}"]
        == sum(r.summary["peak_actuator_power_W"].values())
        for r in result.runs
    )
    with pytest.raises(InputError, match="statistic = 'median'"):
        power_plot(result, statistic="median")
    paths = write_plots(result, tmp_path)
    assert paths["power"].name == "compare_power.png" and paths["power"].stat().st_size > 0


def test_power_plot_of_a_comparison_without_loads(result, tmp_path):
    """A comparison saved before the loads were reported: no power figure, a clear error."""
    from hhc.plotting.loads import power_plot
    from hhc.plotting.study import write_plots

    old = dataclasses.replace(
        result,
        runs=tuple(
            dataclasses.replace(
                r, summary={k: v for k, v in r.summary.items() if k != "actuator_power_W"}
            )
            for r in result.runs
        ),
    )
    with pytest.raises(InputError, match="no run of this comparison has actuator loads"):
        power_plot(old)
    assert sorted(write_plots(old, tmp_path)) == ["deflection", "harmonics", "vibration"]

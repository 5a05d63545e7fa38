"""Closed-loop comparison: vibration reduction, limits, authority, JSON, table, plots, CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.signal

from hhc import defaults
from hhc.cli import main
from hhc.controllers.allocation import PositionLimitedAllocator
from hhc.controllers.limiters import (
    ClippedHHCAllocator,
    actuator_groups,
    default_weights,
)
from hhc.core.bladeframe import peak_blade_deflection
from hhc.core.discrete import discretize
from hhc.core.disturbance import HubDisturbance
from hhc.core.plant import make_plant
from hhc.errors import ScenarioError
from hhc.models import FlightCondition, build_model, rotor_structure
from hhc.studies.comparison import ACTUATORS, compare, table
from hhc.studies.comparison import COMPARE_CONTROLLERS as CONTROLLERS
from hhc.studies.scenario import default_study

DEFAULT_DISTURBANCE = HubDisturbance(
    amplitude=defaults.HUB_DISTURBANCE_G, phase_deg=defaults.HUB_DISTURBANCE_PHASE_DEG
)

REVS = 40  # HHC converges in < 10 revolutions; 40 leave a clean final window


def position_map(dp):
    return dp.position_map()


def _study(disturbance: HubDisturbance | None = None, **values):
    """The default study (model CH-47, mu = 0.2) over REVS revolutions, with scenario keys."""
    v = {"simulation.revolutions": REVS} | values
    if disturbance is not None:
        v["disturbance.hub.amplitude_g"] = list(disturbance.amplitude)
        v["disturbance.hub.phase_deg"] = list(disturbance.phase_deg)
    return default_study().with_values(v)


@pytest.fixture(scope="module")
def structure():
    return rotor_structure("ch47-model")


@pytest.fixture(scope="module")
def default_result():
    """All actuator sets x controllers on the default disturbance (model CH-47, mu = 0.2)."""
    return compare(_study())


@pytest.fixture(scope="module")
def servoflap_dp(structure):
    plant = make_plant(build_model(structure, FlightCondition(0.2)), actuators="servoflap")
    return discretize(plant, 64)


def _steady_peaks(run, dp_P):
    """Continuous-azimuth peak of the final command's steady position harmonics per group."""
    pl = run.simulation.plant
    v = dp_P @ run.simulation.u_history[-1]
    out = {}
    for g in pl.groups:
        idx = [2 * i + k for i in g.index for k in (0, 1)]
        out[g.name] = float(peak_blade_deflection(v[idx], pl.n_blades, pl.harmonic))
    return out


# -- physics: vibration reduction and limits -------------------------------------------------
def test_hhc_servoflap_reaches_shaw_level(default_result):
    """Shaw, Albion, Hanker and Teal (1989), model CH-47 wind-tunnel HHC: about 90 % reduction
    of the 3/rev hub loads.  The T-matrix HHC with the servoflap, on a disturbance it can
    cancel within +-5 deg, reduces the N/rev vibration index by >= 90 % without exceeding the
    limit in any revolution."""
    run = default_result.run("servoflap", "hhc-clipped")
    assert run.vibration_reduction_percent >= 90.0
    assert run.limit_violations == {"servoflap": 0}
    assert run.peak_deflection_deg["servoflap"] <= 5.0
    assert run.converged_rev is not None and run.converged_rev <= 15


def test_default_disturbance_within_every_limit(default_result):
    """The default disturbance is cancellable by each actuator set: every fixed-model HHC
    variant and the LQG reach >= 99 % with no violation, the online-identified HHC >= 90 %
    (its persistent 0.02 deg probing input costs ~0.02 deg x ~0.03 g/deg x sqrt(6) ~ 1.5e-3 g of
    the 0.057 g baseline, plus identification transients), and the servoflap's steady command
    is the exact cancelling command -T^-1 z0 of the discretized plant, 2.13 deg peak (43 % of its
    +-5 deg; computed from T, the same calculation gives the earlier blade's documented 3.56)."""
    for run in default_result.runs:
        floor = 90.0 if run.controller == "hhc-rls" else 99.0
        assert run.vibration_reduction_percent >= floor, (run.actuator, run.controller)
        assert run.total_violations == 0, (run.actuator, run.controller)
    steady = default_result.run("servoflap", "allocation").steady_peak_deg["servoflap"]
    assert 1.8 <= steady <= 2.4
    assert default_result.run("both", "allocation").limit_deg == {
        "swashplate": 3.0,
        "servoflap": 5.0,
    }


def test_allocation_respects_limit_on_too_large_disturbance(structure, servoflap_dp):
    """3.3 x the default disturbance is 1.23x the servoflap's disturbance capacity (capacity
    scale of the default shape 2.68 on the calibrated blade; 2 x was 1.23x on the earlier one).
    The convex allocation stays within +-5 deg on every blade at every simulated azimuth and in
    its steady command harmonics (continuous azimuth), uses the limit, and reduces the vibration
    at least as much as the naively clipped fixed-gain HHC; the unconstrained LQG violates the
    limit."""
    big = HubDisturbance(amplitude=tuple(3.3 * a for a in DEFAULT_DISTURBANCE.amplitude))
    res = compare(_study(big), actuators=("servoflap",))
    alloc, clip, lqg = (res.run("servoflap", c) for c in ("allocation", "hhc-clipped", "lqg"))
    lim = 5.0
    d = alloc.simulation.blade_deflection["servoflap"]  # (blades, samples)
    assert d.shape == (3, REVS * 64)
    assert np.max(np.abs(d)) <= lim * (1 + 1e-9)
    assert alloc.limit_violations == {"servoflap": 0}
    P = position_map(servoflap_dp)
    steady = _steady_peaks(alloc, P)["servoflap"]
    assert steady <= lim * (1 + 1e-9)
    assert steady >= 0.95 * lim  # the limit is active: the whole authority is used
    # as far as the limit allows: below the 90 % that 1.23x the authority cannot reach, and
    # at least what the clipped HHC gets (which keeps the unconstrained direction)
    assert 50.0 < alloc.vibration_reduction_percent < 90.0
    assert alloc.vibration_reduction_percent >= clip.vibration_reduction_percent - 0.5
    # the clipped HHC either violates or does clearly worse (measured: 71 % vs 75 %)
    assert clip.limit_violations["servoflap"] > 0 or (
        clip.vibration_reduction_percent < alloc.vibration_reduction_percent - 1.0
    )
    assert clip.clipped_updates > 0
    assert lqg.limit_violations["servoflap"] > 0


def test_allocation_fixed_point_is_the_constrained_optimum(structure, servoflap_dp):
    """In steady state the allocation loop sits at the one-shot constrained optimum: the final
    vibration equals ||z0 + T u*|| with u* the allocator's solution from u = 0 for the steady
    disturbance z0 (exact T: the LTI plant the allocator is designed on is simulated, so the
    loop's fixed point is the QP minimiser; the limits with the servo's hold ripple at 64
    steps per revolution, as the registry's allocation has them; the transition governor only
    shortens steps, which vanish at the fixed point)."""
    big = HubDisturbance(amplitude=tuple(3.3 * a for a in DEFAULT_DISTURBANCE.amplitude))
    res = compare(
        _study(big, **{"plant.model": "lti"}),
        actuators=("servoflap",),
        controllers=("allocation",),
        capacity=False,
    )
    dp = servoflap_dp
    T = dp.tmatrix()
    groups = actuator_groups(dp.plant, steps_per_rev=dp.steps_per_rev)
    alloc = PositionLimitedAllocator(position_map(dp), groups, default_weights(T), 3, 3)
    z0 = big.coefficients(1)[0]
    du, status = alloc.solve(z0, np.zeros(6), T)
    assert status == "optimal"
    expected = float(np.linalg.norm(z0 + T @ du))
    final = res.runs[0].final_vibration_g
    assert final == pytest.approx(expected, rel=1e-4)


def test_clipper_scales_to_the_limit(servoflap_dp):
    """ClippedHHCAllocator: an over-limit command is scaled (same direction) so that its steady
    position peak equals the limit; a command within the limit is untouched."""
    dp = servoflap_dp
    P = position_map(dp)
    clip = ClippedHHCAllocator(P, actuator_groups(dp.plant), default_weights(dp.tmatrix()), 3, 3)
    u = np.array([4.0, -1.0, 2.0, 3.0, -2.5, 1.5])
    c = clip.clip(u)
    assert clip.blade_peaks(c)["servoflap"] == pytest.approx(5.0, rel=1e-9)
    assert c / np.linalg.norm(c) == pytest.approx(u / np.linalg.norm(u), abs=1e-12)
    small = 0.1 * u
    assert np.array_equal(clip.clip(small), small)


@pytest.mark.parametrize("steps", [None, 64], ids=["no-ripple", "hold-ripple"])
def test_clipper_decides_by_the_exact_peak(servoflap_dp, steps):
    """The clipper's quick amplitude bound only skips commands that are within the limit: over
    random commands around the limit, a command is untouched exactly when its exact steady
    peak (trim included) plus the hold ripple is within the limit, and scaled otherwise."""
    from hhc.controllers.limiters import amplitude_sum

    dp = servoflap_dp
    P = position_map(dp)
    groups = actuator_groups(dp.plant, steps_per_rev=steps)
    rip = groups[0].ripple
    assert (rip > 0) == (steps is not None)
    clip = ClippedHHCAllocator(P, groups, default_weights(dp.tmatrix()), 3, 3)
    rng = np.random.default_rng(8)
    kept = scaled = 0
    for _ in range(200):
        u = rng.normal(size=6)
        u *= rng.uniform(0.5, 1.5) * 5.0 / clip.blade_peaks(u)["servoflap"]
        need = clip.blade_peaks(u)["servoflap"] + rip * float(amplitude_sum(P @ u))
        c = clip.clip(u)
        if need <= 5.0:
            assert np.array_equal(c, u)
            kept += 1
        else:
            got = clip.blade_peaks(c)["servoflap"] + rip * float(amplitude_sum(P @ c))
            assert got == pytest.approx(5.0, rel=1e-9)
            scaled += 1
    assert kept > 20 and scaled > 20


def test_position_map_matches_zoh_actuator():
    """P's 2x2 blocks are the ZOH-discretized 10/rev, zeta 0.7 servo at z = exp(j N h)
    (scipy.signal.cont2discrete, independent of the lifted maps), in the block form
    [[g_r, g_i], [-g_i, g_r]] of docs/conventions.md; no coupling between channels."""
    rotor = rotor_structure("ch47-model")
    dp = discretize(make_plant(build_model(rotor, FlightCondition(0.2)), actuators="servoflap"))
    P = position_map(dp)
    w, z = 10.0, 0.7
    h = dp.dt
    num, den, _ = scipy.signal.cont2discrete(([w**2], [1.0, 2 * z * w, w**2]), h, method="zoh")
    zz = np.exp(1j * 3 * h)
    g = np.polyval(np.ravel(num), zz) / np.polyval(den, zz)
    block = np.array([[g.real, g.imag], [-g.imag, g.real]])
    for i in range(3):
        assert P[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] == pytest.approx(block, abs=1e-9)
    off = P.copy()
    for i in range(3):
        off[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = 0.0
    assert np.max(np.abs(off)) < 1e-12


# -- authority --------------------------------------------------------------------------------
def test_authority_positive_and_superadditive(default_result):
    """Every actuator set has positive authority, and the combined set has at least the sum of
    the two alone: if u1 (pitch) reduces s1 z and u2 (flap) reduces s2 z by 90 %, then
    (u1, u2), within both limits, leaves a residual <= 0.1 (s1 + s2) |z| for (s1 + s2) z
    (triangle inequality), so the convex optimum for 'both' is >= s1 + s2.  (Measured at
    mu = 0.2 on the periodic plant, with the hold ripple: pitch 0.071 g at +-3 deg, flap 0.135 g
    at +-5 deg, both 0.240 g.)"""
    a = default_result.capacity_g
    assert set(a) == set(ACTUATORS)
    assert all(v > 0 for v in a.values())
    assert a["both"] >= (a["swashplate"] + a["servoflap"]) * (1 - 1e-6)
    # g of CT = scale x the disturbance's CT amplitude
    s = default_result.capacity_scale
    assert a["servoflap"] == pytest.approx(s["servoflap"] * DEFAULT_DISTURBANCE.amplitude[0])


@pytest.mark.parametrize("factor, reachable", [(0.9, True), (1.2, False)], ids=["0.9x", "1.2x"])
def test_authority_consistent_with_closed_loop(structure, default_result, factor, reachable):
    """A disturbance of 0.9x the servoflap's authority is reduced >= 90 % within the limits by
    the allocation loop; 1.2x is not (still within the limits)."""
    s = default_result.capacity_scale["servoflap"] * factor
    d = HubDisturbance(amplitude=tuple(s * a for a in DEFAULT_DISTURBANCE.amplitude))
    res = compare(_study(d), actuators=("servoflap",), controllers=("allocation",), capacity=False)
    run = res.runs[0]
    assert run.limit_violations == {"servoflap": 0}
    assert (run.vibration_reduction_percent >= 90.0) is reachable


# -- results, table, JSON --------------------------------------------------------------------
def test_runs_cover_actuators_x_controllers(default_result):
    assert [(r.actuators, r.controller) for r in default_result.runs] == [
        (a, c) for a in ACTUATORS for c in CONTROLLERS
    ]
    hhc = default_result.run("servoflap", "hhc-clipped")
    assert hhc.predicted_spectral_radius is not None and hhc.predicted_spectral_radius < 1
    assert default_result.run("servoflap", "lqg").predicted_spectral_radius is None
    with pytest.raises(ScenarioError, match="no run"):
        default_result.run("servoflap", "pid")


def test_json_keys(default_result):
    d = json.loads(json.dumps(default_result.summary, allow_nan=False))
    assert {"runs", "capacity_g", "disturbance", "rotor", "flight"} <= set(d)
    keys = {
        "actuators",
        "controller",
        "vibration_reduction_percent",
        "peak_deflection_deg",
        "steady_peak_deg",
        "limit_deg",
        "limit_violations",
        "converged_rev",
        "baseline_vibration_g",
        "final_vibration_g",
        "predicted_spectral_radius",
    }
    assert len(d["runs"]) == 3 * len(CONTROLLERS)
    for run in d["runs"]:
        assert keys <= set(run)
    assert d["disturbance"]["amplitude_g"] == {"CT": 0.05, "CM": 0.02, "CL": 0.02}
    assert d["flight"]["mu"] == 0.2
    assert d["rotor"]["name"] == "model CH-47"
    assert set(d["capacity_g"]) == set(ACTUATORS)


def test_table_lists_every_run(default_result):
    text = table(default_result)
    assert "reduction %" in text and "violations" in text and "capacity" in text
    lines = text.splitlines()
    for a in ACTUATORS:
        for c in CONTROLLERS:
            assert any(ln.split()[:2] == [a, c] for ln in lines), (a, c)


@pytest.mark.parametrize(
    "kwargs, values, match",
    [
        ({"controllers": ("pid",)}, {}, "controller 'pid' unknown"),
        ({"actuators": ("rotor",)}, {}, "actuator 'rotor' unknown"),
        ({}, {"simulation.revolutions": 3}, "revolutions"),
        ({}, {"actuators.servoflap.limit_deg": -1.0}, "limit_deg"),
        ({}, {"disturbance.hub.amplitude_g": [0.0, 0.0, 0.0]}, "non-zero hub disturbance"),
        ({}, {"disturbance.hub": None}, "non-zero hub disturbance"),
    ],
    ids=["controller", "actuator", "revolutions", "limit", "zero-disturbance", "none"],
)
def test_compare_errors(kwargs, values, match):
    with pytest.raises(ScenarioError, match=match):
        compare(default_study().with_values(values), **kwargs)


# -- plots -----------------------------------------------------------------------------------
def test_plot_handles(default_result, tmp_path):
    from hhc.plotting.study import deflection_plot, harmonics_plot, vibration_plot, write_plots

    v = vibration_plot(default_result)
    assert len(v.axes) == 3 and len(v.lines) == 3 * len(CONTROLLERS)
    assert len(v.reference_lines) == 3
    assert "servoflap/allocation" in v.labels
    d = deflection_plot(default_result)
    assert len(d.axes) == 4  # pitch, flap, both: pitch and flap
    assert len(d.lines) == 4 * len(CONTROLLERS) and len(d.reference_lines) == 8
    assert {ln.get_ydata()[0] for ln in d.reference_lines} == {3.0, -3.0, 5.0, -5.0}
    h = harmonics_plot(default_result)
    assert len(h.axes) == 3 and len(h.bars) == 3 * (1 + len(CONTROLLERS))  # baseline + each
    assert all(len(b) == 6 for b in h.bars)
    paths = write_plots(default_result, tmp_path / "plots")
    assert sorted(paths) == ["deflection", "harmonics", "power", "vibration"]
    assert all(p.stat().st_size > 0 for p in paths.values())


def test_plot_styles_are_fixed_per_controller(default_result):
    """One colour and line style per controller, the same in every panel and figure, and no
    two controllers alike."""
    from hhc.plotting.study import deflection_plot, harmonics_plot, vibration_plot
    from hhc.plotting.style import controller_style

    seen: dict[str, tuple] = {}
    for handle in (vibration_plot(default_result), deflection_plot(default_result)):
        for line in handle.lines:
            name = line.get_label().split("/")[1]
            look = (line.get_color(), line.get_linestyle())
            assert seen.setdefault(name, look) == look, name
            assert line.get_color() == controller_style(name).color
    assert len(seen) == len(CONTROLLERS)
    assert len({controller_style(n).color for n in seen}) == len(seen)
    h = harmonics_plot(default_result)
    for bc, label in zip(h.bars, h.labels, strict=True):
        name = label.split("/")[1]
        if name != "baseline":
            assert bc.patches[0].get_facecolor()[:3] == pytest.approx(
                matplotlib_rgb(controller_style(name).color)
            )


def matplotlib_rgb(color):
    from matplotlib.colors import to_rgb

    return to_rgb(color)


def test_plot_legends_outside_the_panels(default_result):
    from hhc.plotting.study import deflection_plot, harmonics_plot, vibration_plot

    for handle in (vibration_plot(default_result), deflection_plot(default_result)):
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        renderer = FigureCanvasAgg(handle.figure).get_renderer()
        box = handle.legend.get_window_extent(renderer)
        for ax in handle.axes:
            assert box.x0 >= ax.get_window_extent(renderer).x1  # right of every panel
            assert ax.get_legend() is None
    h = harmonics_plot(default_result)
    assert all(ax.get_legend() is None for ax in h.axes) and h.figure.legends


def test_deflection_plot_full_run_envelope_and_zoom(default_result):
    """The whole run by default, as one per-revolution envelope line per run (maxima, a gap,
    minima); a zoom shows every sample of the window."""
    from hhc.errors import InputError
    from hhc.plotting.study import deflection_plot

    run = default_result.runs[0]
    sim = run.simulation
    d = deflection_plot(default_result)
    assert d.axes[0].get_xlim() == (0.0, float(sim.revolutions))
    y = d.lines[0].get_ydata()
    R = sim.revolutions
    assert y.size == 2 * R + 1 and np.isnan(y[R])
    g = next(iter(run.limit_deg))
    per_rev = sim.blade_deflection[g][0].reshape(R, -1)
    np.testing.assert_allclose(y[:R], per_rev.max(axis=1))
    np.testing.assert_allclose(y[R + 1 :], per_rev.min(axis=1))
    z = deflection_plot(default_result, revolutions=(0, 4))
    assert z.axes[0].get_xlim() == (0.0, 4.0)
    assert z.lines[0].get_xdata().size == 4 * sim.steps_per_rev + 1
    assert len(set(d.titles)) == len(d.titles)  # one title per panel, none repeated
    assert not any("servoflap: servoflap" in t for t in d.titles)
    with pytest.raises(InputError, match="last must exceed first"):
        deflection_plot(default_result, revolutions=(5, 2))


def test_harmonics_plot_log_scale_shows_every_controller(default_result):
    """On the (default) log scale a controller's residual at round-off is still marked: every
    series has a bar above the floor or a marker at it, in every panel."""
    from hhc.errors import InputError
    from hhc.plotting.study import harmonics_plot

    h = harmonics_plot(default_result)
    assert h.scale == "log" and h.axes[0].get_yscale() == "log"
    floor = h.axes[0].get_ylim()[0]
    for ax in h.axes:
        markers = [ln for ln in ax.lines if ln.get_marker() == "v"]
        marked = {ln.get_label().split("/")[1].split(" ")[0] for ln in markers}
        for bc, label in zip(h.bars, h.labels, strict=True):
            if bc.patches[0].axes is not ax:
                continue
            name = label.split("/")[1]
            assert max(p.get_height() for p in bc) > floor or name in marked, name
    assert harmonics_plot(default_result, scale="symlog").axes[0].get_yscale() == "symlog"
    with pytest.raises(InputError, match="scale"):
        harmonics_plot(default_result, scale="loglog")


# -- CLI -------------------------------------------------------------------------------------
def _run(argv):
    return main(argv)


def test_cli_compare_json(capsys):
    code = _run(
        [
            "compare",
            "--actuators",
            "servoflap",
            "--controllers",
            "hhc-clipped",
            "allocation",
            "--revolutions",
            "20",
            "--disturbance",
            "0.04",
            "0.01",
            "0.01",
            "--phase-deg",
            "30",
            "--json",
        ]
    )
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    assert [r["controller"] for r in d["runs"]] == ["hhc-clipped", "allocation"]
    assert d["disturbance"]["amplitude_g"]["CT"] == 0.04
    assert d["disturbance"]["phase_deg"] == {"CT": 30.0, "CM": 30.0, "CL": 30.0}
    assert d["runs"][0]["vibration_reduction_percent"] > 90


@pytest.mark.parametrize(
    "argv, match",
    [
        (["compare", "--mu", "-1"], "mu"),
        (["compare", "--controllers", "pid"], "controller 'pid' unknown"),
        (["compare", "--phase-deg", "1", "2"], "--phase-deg"),
        (["compare", "--disturbance", "-0.1", "0", "0"], "amplitude_g = -0.1 is outside"),
        (["compare", "--revolutions", "3"], "revolutions"),
    ],
    ids=["mu", "controller", "phase", "amplitude", "revolutions"],
)
def test_cli_compare_user_errors(capsys, argv, match):
    assert _run(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("hhc: error:") and match in err


def test_cli_demo_writes_outputs(monkeypatch, default_result, tmp_path, capsys):
    """``demo`` prints the table and writes the three plots, demo.json and the manifest, names
    of its own (the comparison itself is the module fixture, so the test checks the command's
    outputs)."""
    import hhc.studies.comparison

    monkeypatch.setattr(hhc.studies.comparison, "compare", lambda *a, **k: default_result)
    assert _run(["demo", "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "servoflap" in out and "capacity" in out
    files = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert files == [
        "demo.json",
        "demo_deflection.png",
        "demo_harmonics.png",
        "demo_power.png",
        "demo_vibration.png",
        "manifest.json",
    ]
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["command"] == f"hhc demo --out {tmp_path / 'out'}"
    assert manifest["files"] == files[:5] and manifest["earlier_files"] == []
    d = json.loads((tmp_path / "out" / "demo.json").read_text())
    assert len(d["runs"]) == 3 * len(CONTROLLERS) and all(
        math.isfinite(r["vibration_reduction_percent"]) for r in d["runs"]
    )
    # demo.json is the saved comparison: hhc.load_result reads it back exactly, hhc plot redraws
    from hhc.studies.load import load_result

    assert d["format"] == "hhc-result" and d["kind"] == "ComparisonResult"
    assert d["runs"] == default_result.summary["runs"]
    back = load_result(tmp_path / "out" / "demo.json")
    assert back.to_dict() == default_result.to_dict()
    assert _run(["plot", str(tmp_path / "out" / "demo.json"), "--out", str(tmp_path / "re")]) == 0
    assert sorted(p.name for p in (tmp_path / "re").iterdir()) == [
        "compare_deflection.png",
        "compare_harmonics.png",
        "compare_power.png",
        "compare_vibration.png",
        "manifest.json",
    ]

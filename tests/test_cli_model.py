"""Tests for hhc.analysis.thrust, hhc.plotting.model and the model commands of the ``hhc`` CLI.

Physics checks first (authority against the model and against blade-element momentum theory,
aileron reversal), then the API, the plots (handles, not pixels) and the CLI run in-process.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from hhc.analysis.thrust import ThrustAuthority as AuthorityResult
from hhc.analysis.thrust import bode_data, span_label
from hhc.analysis.thrust import thrust_authority as authority
from hhc.analysis.thrust import thrust_authority_sweep as authority_sweep
from hhc.cli import main
from hhc.models import (
    BUILTIN_ROTORS,
    FlightCondition,
    RotorInputError,
    blade_modes,
    build_model,
    load_rotor,
    nondimensional,
    rotor_structure,
)
from hhc.plotting.model import bode_plot, mode_shape_plot

ROTOR = "ch47-model"
MUS = (0.0, 0.2, 0.4)
SPANS = ((0.4, 0.6), (0.6, 0.8), (0.8, 1.0))
CASE_KEYS = {
    "root_pitch_per_deg",
    "servoflap_per_deg",
    "root_pitch_phase_deg",
    "servoflap_phase_deg",
    "root_pitch_deg_for_0p1g",
    "servoflap_deg_for_0p1g",
    "harmonic",
    "flap_span",
    "rotor",
    "flight",
    # actuator loads for 0.1 g (issue 19; tests/test_authority_actuators.py)
    "servoflap_hinge_moment_for_0p1g_Nm",
    "servoflap_power_for_0p1g_W",
    "servoflap_mean_power_for_0p1g_W",
    "servoflap_peak_power_for_0p1g_W",
    "servoflap_centrifugal_g",
    "root_pitch_moment_for_0p1g_Nm",
    "root_pitch_power_for_0p1g_W",
    "root_pitch_mean_power_for_0p1g_W",
    "actuator_note",
}
ROTOR_KEYS = {
    "blades",
    "solidity",
    "lift_slope",
    "root_cutout",
    "tip_loss",
    "ct_sigma",
    "lock_number",
}


@pytest.fixture(scope="module")
def ch47():
    return rotor_structure(ROTOR)


def run(capsys, *argv):
    """main(argv) in-process: (exit code, stdout, stderr)."""
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# -- physics -------------------------------------------------------------------------------
def test_static_hover_authority_equals_model_G_theta(ch47):
    """H = 0 in hover: the authority is the model's G_theta_r0(0) and G_eta0(0) (Eq. 3.1)."""
    res = authority(ch47, 0.0, harmonic=0)
    model = build_model(ch47, FlightCondition(0.0))
    g_theta = model.G_theta([0.0])[0]
    g_eta = model.G_eta([0.0])[0]
    assert res.root_pitch_per_deg == pytest.approx(abs(g_theta), rel=1e-10)
    assert res.servoflap_per_deg == pytest.approx(abs(g_eta), rel=1e-10)
    assert res.root_pitch_phase_deg == pytest.approx(0.0, abs=1e-9)


def test_static_hover_root_pitch_matches_blade_element_momentum(ch47):
    """Independent reference: hover blade-element momentum theory with uniform inflow.

    C_T = (sigma a / 2) [theta (B^3 - r_c^3)/3 - lambda (B^2 - r_c^2)/2] and
    lambda = sqrt(C_T / 2) (d lambda = d C_T / (4 lambda)) give
    d(C_T/sigma)/d theta = (a/6)(B^3 - r_c^3) / (1 + sigma a (B^2 - r_c^2) / (16 lambda)).
    With the rigid pitch link the exact static solution has no elastic twist (the stiffness
    has no flap-torsion term and the lift acts at the pitch axis).  The calibrated blade's cg
    lies off the pitch axis, which couples its in-vacuo modes through the mass matrix, so the
    static response in the model's 9 modes carries a spurious twist (modal truncation, which
    vanishes as modes are added: test_rotor_physics.test_hover_dc_thrust_equals_bemt);
    measured 1.4e-4; rtol 1e-3.
    """
    p = ch47.props
    sa, B, rc = p.solidity * p.lift_slope, p.tip_loss, p.root_cutout
    lam = math.sqrt(p.solidity * p.ct_sigma / 2)
    dct_dtheta = (sa / 6) * (B**3 - rc**3) / (1 + sa * (B**2 - rc**2) / (16 * lam))
    expected = dct_dtheta / p.solidity * math.pi / 180
    assert authority(ch47, 0.0, harmonic=0).root_pitch_per_deg == pytest.approx(expected, rel=1e-3)


def test_servoflap_aileron_reversal_ch47_hover(ch47):
    """Model CH-47 (torsion 4.5/rev): a trailing-edge-down flap twists the blade nose down and
    lowers thrust.  Static: exactly 180 deg.  At 3/rev (below the first torsion frequency)
    the reversal persists; measured -159.9 deg, assert |phase| > 90 deg (Re G < 0)."""
    static = authority(ch47, 0.0, harmonic=0)
    assert static.servoflap_phase_deg == pytest.approx(180.0, abs=1e-6)
    at_3 = authority(ch47, 0.0)
    assert at_3.harmonic == 3.0
    assert abs(at_3.servoflap_phase_deg) > 90.0
    assert at_3.servoflap.real < 0.0


def test_h34_static_servoflap_not_reversed():
    """Thesis Sec. 3 (model-targets.md): in hover at DC the H-34 blade (torsion 7.65/rev) is too
    stiff torsionally for reversal: the static servoflap thrust is in phase with the flap."""
    res = authority("h34", 0.0, harmonic=0)
    assert res.servoflap.real > 0.0
    assert abs(res.servoflap_phase_deg) < 1e-6


def test_deg_for_0p1g_definition(ch47):
    """0.1 g = Delta C_T/sigma of 0.1 x the nominal 0.1 = 0.01: deg = 0.01 / |G|."""
    res = authority(ch47, 0.2, flap_span=(0.6, 0.8))
    assert res.ct_sigma == 0.1
    assert res.root_pitch_deg_for_0p1g == pytest.approx(0.01 / res.root_pitch_per_deg, rel=1e-12)
    assert res.servoflap_deg_for_0p1g == pytest.approx(0.01 / res.servoflap_per_deg, rel=1e-12)


def test_authority_matches_full_frequency_response(ch47):
    """The single-point direct solve equals the modal frequency response at N/rev."""
    res = authority(ch47, 0.4, flap_span=(0.8, 1.0))
    model = build_model(ch47, FlightCondition(0.4), flaps=[(0.8, 1.0)])
    G = model.frequency_response([3.0])[0]
    assert res.root_pitch == pytest.approx(G[3, 0], rel=1e-9)
    assert res.servoflap == pytest.approx(G[3, 3], rel=1e-9)


# -- API -----------------------------------------------------------------------------------
def test_sweep_equals_single_cases(ch47):
    results = authority_sweep(ROTOR, MUS, SPANS)
    assert len(results) == 9
    assert all(isinstance(r, AuthorityResult) for r in results)
    for r, (mu, span) in zip(results, [(m, s) for m in MUS for s in SPANS], strict=True):
        single = authority(ch47, mu, flap_span=span)
        assert r.mu == mu and r.flap_span == span
        assert r.as_dict() == single.as_dict()


def test_as_dict_keys_and_json(ch47):
    d = authority(ch47, 0.2).as_dict()
    assert set(d) == CASE_KEYS
    assert ROTOR_KEYS <= set(d["rotor"])
    assert {"mu", "alpha_d_deg", "lambda_i", "lambda"} <= set(d["flight"])
    assert d["harmonic"] == 3 and isinstance(d["harmonic"], int)
    assert d["flap_span"] == [0.6, 0.8]
    assert json.loads(json.dumps(d, allow_nan=False)) == d


def test_authority_result_is_frozen(ch47):
    res = authority(ch47, 0.0)
    with pytest.raises(AttributeError):
        res.harmonic = 4.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mu": -1.0}, "mu"),
        ({"mu": 0.0, "harmonic": -1}, "harmonic"),
        ({"mu": 0.0, "harmonic": math.nan}, "harmonic"),
        ({"mu": 0.0, "flap_span": (0.9, 1.1)}, "servoflap span"),
        ({"mu": 0.0, "flap_span": (0.8, 0.6)}, "outboard"),
        ({"mu": 0.0, "flap_span": (0.6,)}, "flap span"),
    ],
    ids=["negative-mu", "negative-harmonic", "nan-harmonic", "past-tip", "reversed", "short"],
)
def test_authority_errors(ch47, kwargs, match):
    mu = kwargs.pop("mu")
    with pytest.raises(RotorInputError, match=match):
        authority(ch47, mu, **kwargs)


def test_bode_data_labels_and_shape(ch47):
    w = np.logspace(-1, 1, 50)
    by_mu = bode_data(ch47, input="root-pitch", mus=MUS, omega=w)
    assert by_mu.labels == ("mu = 0", "mu = 0.2", "mu = 0.4")
    assert by_mu.response.shape == (3, 50)
    by_span = bode_data(ch47, input="servoflap", flap_spans=SPANS, omega=w)
    assert by_span.labels == tuple(f"flap {span_label(s)}" for s in SPANS)
    assert by_span.labels[-1] == "flap 0.8-1.0"
    model = build_model(ch47, FlightCondition(0.0), flaps=[(0.4, 0.6)])
    np.testing.assert_allclose(by_span.response[0], model.G_eta(w), rtol=1e-12)
    default = bode_data(ch47)
    assert default.omega_per_rev.size == 400
    assert default.omega_per_rev[0] == pytest.approx(0.1)
    assert default.omega_per_rev[-1] == pytest.approx(10**1.3)


def test_bode_data_rejects_unknown_input(ch47):
    with pytest.raises(RotorInputError, match="input"):
        bode_data(ch47, input="swashplate")


# -- plots (handles, not pixels) -----------------------------------------------------------
def test_bode_plot_handle(ch47, tmp_path):
    data = bode_data(ch47, input="servoflap", mus=MUS, omega=np.logspace(-1, 1.3, 60))
    h = bode_plot(data)
    assert len(h.axes) == 2
    assert len(h.lines) == len(h.phase_lines) == 3
    assert h.labels == data.labels
    assert h.axes[0].get_xscale() == "log" and h.axes[0].get_yscale() == "log"
    assert [t.get_text() for t in h.legend.get_texts()] == list(data.labels)
    assert h.axes[0].get_legend() is None  # the legend sits outside the data
    assert all(line.get_xdata()[0] == 3 for line in h.nrev_lines)
    h.figure.savefig(tmp_path / "b.png")
    assert (tmp_path / "b.png").stat().st_size > 0


def test_mode_shape_plot_handle(ch47):
    modes = ch47.modes
    h = mode_shape_plot(modes, "model CH-47")
    assert len(h.lines) == modes.n_modes
    assert h.labels[0] == f"1: {modes.frequencies[0]:.3f}/rev rigid-flap"
    assert all(modes.kinds[k] in h.labels[k] for k in range(modes.n_modes))
    assert len(h.node_markers) == sum(1 for n in modes.nodes_r if len(n))
    # each mode on the panel of its kind: no flat zero lines of the other family
    flap_ax, torsion_ax = h.axes[0], h.axes[1]
    for k, line in enumerate(h.lines):
        assert line.axes is (torsion_ax if modes.kinds[k] == "torsion" else flap_ax)
    for line in (*h.lines, *h.coupled_lines):
        assert np.max(np.abs(line.get_ydata())) > 1e-6


def test_mode_shape_plot_without_coupling_has_one_row():
    """The H-34 blade has no cg offset: its modes carry no motion of the other kind, so the
    figure has only the two dominant-motion panels."""
    h = mode_shape_plot(rotor_structure("h34").modes, "H-34")
    assert len(h.axes) == 2 and h.coupled_lines == ()


# -- CLI -----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "cmd",
    [
        [],
        ["modes"],
        ["authority"],
        ["bode"],
        ["run"],
        ["model-tour"],
        ["compare"],
        ["demo"],
        ["sweep"],
    ],
    ids=str,
)
def test_help_exits_zero(capsys, cmd):
    code, out, _ = run(capsys, *cmd, "--help")
    assert code == 0
    assert out.startswith("usage: hhc")


def test_help_in_subprocess_is_light():
    """``hhc --help`` works in a fresh interpreter and imports no numpy/matplotlib (startup)."""
    code = (
        "import hhc.cli, sys\n"
        "rc = hhc.cli.main(['--help'])\n"
        "heavy = [m for m in ('numpy', 'scipy', 'matplotlib') if m in sys.modules]\n"
        "print('HEAVY', heavy)\n"
        "sys.exit(rc)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "usage: hhc" in proc.stdout
    assert "HEAVY []" in proc.stdout


def test_modes_json(capsys):
    code, out, _ = run(capsys, "modes", "--rotor", ROTOR, "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data) == {"rotor", "modes"}
    assert ROTOR_KEYS <= set(data["rotor"])
    modes = blade_modes(nondimensional(load_rotor(ROTOR)), n_modes=9, n_elements=40)
    assert len(data["modes"]) == 9
    for row, ref in zip(data["modes"], modes.table(), strict=True):
        assert {"index", "frequency_per_rev", "kind", "nodes_r"} <= set(row)
        assert isinstance(row["index"], int) and isinstance(row["frequency_per_rev"], float)
        assert row["kind"] in ("rigid-flap", "flap", "torsion")
        assert row["frequency_per_rev"] == ref["frequency_per_rev"]
        assert row["nodes_r"] == ref["nodes_r"]


def test_modes_table_and_plot(capsys, tmp_path):
    png = tmp_path / "modes.png"
    code, out, err = run(capsys, "modes", "--rotor", ROTOR, "--n-modes", "5", "--plot", str(png))
    assert code == 0
    assert "rigid-flap" in out and "torsion" in out
    assert len([line for line in out.splitlines() if line.strip()[:1].isdigit()]) == 5
    assert png.stat().st_size > 0
    assert "wrote" in err


@pytest.mark.parametrize("rotor", sorted(BUILTIN_ROTORS), ids=str)
def test_authority_json_equals_api(capsys, rotor):
    code, out, _ = run(
        capsys, "authority", "--rotor", rotor, "--mu", "0.2", "--flap-span", "0.6", "0.8", "--json"
    )
    assert code == 0
    data = json.loads(out)
    assert set(data) == CASE_KEYS
    assert data == authority(rotor, 0.2, flap_span=(0.6, 0.8)).as_dict()
    assert isinstance(data["root_pitch_per_deg"], float)


def test_authority_harmonic_and_alpha(capsys):
    code, out, _ = run(
        capsys,
        "authority",
        "--rotor",
        ROTOR,
        "--mu",
        "0.1",
        "--alpha-deg",
        "-5",
        "--harmonic",
        "0",
        "--json",
    )
    assert code == 0
    data = json.loads(out)
    assert data["harmonic"] == 0
    assert data["flight"]["alpha_d_deg"] == -5.0
    assert data == authority(ROTOR, 0.1, alpha_deg=-5.0, harmonic=0).as_dict()


def test_authority_sweep_table(capsys):
    argv = ["authority", "--rotor", ROTOR, "--sweep", "--mu", "0", "0.2", "0.4"]
    for span in SPANS:
        argv += ["--flap-span", *map(str, span)]
    code, out, _ = run(capsys, *argv)
    assert code == 0
    authority_part, actuator_part = out.split("actuator loads for 0.1 g")
    for part in (authority_part, actuator_part):  # one row per case in each table
        rows = [line for line in part.splitlines() if line.strip()[:1].isdigit()]
        assert len(rows) == 9
    assert "0.8-1.0" in out
    code, out, _ = run(capsys, *argv, "--json")
    data = json.loads(out)
    assert set(data) == {"rotor", "cases"}
    assert len(data["cases"]) == 9
    ref = authority_sweep(ROTOR, MUS, SPANS)
    assert data["cases"] == [r.as_dict() for r in ref]


def test_bode_writes_png_and_json(capsys, tmp_path):
    png = tmp_path / "sub" / "bode.png"
    code, out, err = run(
        capsys,
        "bode",
        "--rotor",
        ROTOR,
        "--input",
        "servoflap",
        "--mu",
        "0",
        "0.2",
        "0.4",
        "-o",
        str(png),
        "--json",
    )
    assert code == 0
    assert png.stat().st_size > 0
    data = json.loads(out)
    assert [c["label"] for c in data["cases"]] == ["mu = 0", "mu = 0.2", "mu = 0.4"]
    assert len(data["omega_per_rev"]) == 400
    ref = bode_data(ROTOR, input="servoflap", mus=MUS)
    np.testing.assert_array_equal(data["cases"][1]["magnitude_per_deg"], ref.magnitude[1])
    assert data["plot"] == str(png)


def test_bode_flap_spans_text(capsys, tmp_path):
    png = tmp_path / "b.png"
    argv = ["bode", "--rotor", ROTOR, "--input", "servoflap", "-o", str(png)]
    for span in SPANS:
        argv += ["--flap-span", *map(str, span)]
    code, out, _ = run(capsys, *argv)
    assert code == 0
    assert all(f"flap {span_label(s)}" in out for s in SPANS)


def test_demo_writes_outputs(capsys, tmp_path):
    code, out, err = run(capsys, "model-tour", "--out", str(tmp_path))
    assert code == 0
    for name in ("tour_bode_root_pitch.png", "tour_bode_servoflap.png", "tour_modes.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert "rigid-flap" in out
    # 9 modes, 9 authority cases and their 9 actuator-load rows
    assert len([line for line in out.splitlines() if line.strip()[:1].isdigit()]) == 9 + 9 + 9


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["modes", "--rotor", "no-such-rotor"], "unknown rotor"),
        (["authority", "--rotor", "no-such.toml", "--mu", "0"], "unknown rotor"),
        (["authority", "--rotor", ROTOR, "--mu", "-1"], "mu"),
        (["authority", "--rotor", ROTOR, "--mu", "0", "--flap-span", "0.9", "1.1"], "flap span"),
        (["authority", "--rotor", ROTOR, "--mu", "0", "--harmonic", "-1"], "harmonic"),
        (["authority", "--rotor", ROTOR, "--mu", "abc"], "invalid float"),
        (["authority", "--rotor", ROTOR, "--mu", "0", "0.2"], "--sweep"),
        (["authority", "--mu", "0"], "--rotor"),
        (["bode", "--rotor", ROTOR, "--mu", "-1", "--json"], "mu"),
        (["bode", "--rotor", ROTOR, "--input", "cyclic", "--json"], "invalid choice"),
        (["bode", "--rotor", ROTOR], "nothing to do"),
        (["bode", "--rotor", ROTOR, "-o", "plot.xyz"], "figure file"),
        (["modes", "--rotor", ROTOR, "--n-modes", "0"], "n_modes"),
        (["nonsense"], "invalid choice"),
        ([], "required"),
    ],
    ids=[
        "unknown-rotor",
        "missing-file",
        "negative-mu",
        "flap-past-tip",
        "negative-harmonic",
        "bad-float",
        "several-mu",
        "no-rotor",
        "bode-negative-mu",
        "bode-bad-input",
        "bode-no-output",
        "bode-bad-extension",
        "zero-modes",
        "unknown-command",
        "no-command",
    ],
)
def test_user_errors_exit_2(capsys, tmp_path, monkeypatch, argv, match):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert "hhc: error:" in err
    assert match in err
    assert "Traceback" not in err
    assert out == ""


def test_bad_rotor_file_is_a_user_error(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('units = "ft-slug-s"\n[rotor]\nblades = 2\n')
    code, _, err = run(capsys, "modes", "--rotor", str(bad))
    assert code == 2
    assert err.startswith("hhc: error:") and "bad.toml" in err


def test_cli_authority_map(capsys, tmp_path):
    out = tmp_path / "map.png"
    code = main(
        ["authority", "--rotor", ROTOR, "--mu", "0", "0.4", "--map", "--plot", str(out), "--json"]
    )
    assert code == 0 and out.stat().st_size > 0
    d = json.loads(capsys.readouterr().out)
    assert d["mus"] == [0.0, 0.4] and d["flap_length"] == 0.2
    assert len(d["servoflap_per_deg"][0]) == len(d["flap_centres"])
    assert main(["authority", "--rotor", ROTOR, "--mu", "0", "--plot", str(out)]) == 2
    assert "go with --map" in capsys.readouterr().err

"""``hhc lti-error``: the LTI model against the periodic rotor, and what it means for HHC."""

from __future__ import annotations

import json

from hhc.cli import main


def test_lti_error_json(capsys):
    """In hover the LTI and periodic T are identical (time-invariant rotor), so an HHC
    designed on the LTI T with alpha = 1 converges in one update on the periodic rotor
    (rho = 0 to round-off); in forward flight the model error makes rho > 0 and growing."""
    code = main(["lti-error", "--rotor", "ch47-model", "--mu", "0", "0.2", "0.4", "--json"])
    out = capsys.readouterr().out
    assert code == 0
    cases = json.loads(out)["cases"]
    assert [c["mu"] for c in cases] == [0.0, 0.2, 0.4]
    rho = [c["hhc_spectral_radius"]["servoflap"] for c in cases]
    assert rho[0] < 1e-9
    assert 0 < rho[1] < rho[2] < 1
    assert cases[0]["rel_frobenius"] < 1e-10 < cases[1]["rel_frobenius"] < cases[2]["rel_frobenius"]


def test_lti_error_table_and_bad_input(capsys):
    assert main(["lti-error", "--rotor", "ch47-model", "--mu", "0.1"]) == 0
    assert "rho sw" in capsys.readouterr().out
    assert main(["lti-error", "--rotor", "ch47-model", "--mu", "-0.1"]) == 2
    assert "hhc: error:" in capsys.readouterr().err

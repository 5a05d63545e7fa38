"""Issue 21, update intervals of 1e9 revolutions: the loop analysis lifted one matrix product
per revolution of the interval, so ``update_every`` or ``settle_revs`` = 1e9 passed the schema
and hung ``run``, ``margins`` and ``sweep``.  Intervals longer than ``LOOP_LIFT_MAX`` are now
lifted by binary doubling (O(log D) products); the doubling is checked here against the
revolution-by-revolution recursion, and the commands finish in seconds with the physical
answer: after a settling that long the rotor has settled completely, so the loop radius is the
quasi-static 1 - alpha."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

import hhc.analysis.loop as loop
from hhc.cli import main
from hhc.studies.scenario import load_scenario, plant_of

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
HOVER = (EXAMPLES / "hover_servoflap_hhc.toml").read_text()


@pytest.fixture(scope="module")
def dp(tmp_path_factory):
    path = tmp_path_factory.mktemp("loop") / "hover.toml"
    path.write_text(HOVER)
    return plant_of(load_scenario(path))[1]


@pytest.mark.parametrize(
    "settle, every, average",
    [(0, 100, False), (10, 70, True), (99, 1, False), (5, 100, True), (3, 5, True), (0, 2, True)],
)
def test_doubling_matches_the_recursion(dp, monkeypatch, settle, every, average):
    """Both evaluate the same sums of Phi^j; the doubling's round-off is that of ~2 log2 D
    products of matrices of spectral radius < 1 (measured <= 1.2e-14 relative)."""
    monkeypatch.setattr(loop, "LOOP_LIFT_MAX", 10**6)
    ref = loop.lift_plant(dp, settle_revs=settle, update_every=every, average=average)
    monkeypatch.setattr(loop, "LOOP_LIFT_MAX", 0)
    new = loop.lift_plant(dp, settle_revs=settle, update_every=every, average=average)
    for name in ("A", "B", "Cx", "Cu"):
        a, b = getattr(ref, name), getattr(new, name)
        assert np.max(np.abs(a - b)) <= 1e-13 * np.max(np.abs(a)), name


def test_the_doubled_sums_against_closed_forms():
    """G_k = (I - Phi)^-1 (I - Phi^k), H_k = (I - Phi)^-1 (k I - G_k) for a diagonal Phi."""
    lam = np.array([0.9, -0.5, 0.3])
    Phi = np.diag(lam)
    for k in (1, 2, 7, 64, 1000):
        P, G, H = loop._sums(Phi, k)
        g = (1 - lam**k) / (1 - lam)
        np.testing.assert_allclose(np.diag(P), lam**k, rtol=1e-12, atol=1e-300)
        np.testing.assert_allclose(np.diag(G), g, rtol=1e-12)
        np.testing.assert_allclose(np.diag(H), (k - g) / (1 - lam), rtol=1e-12)


def _scenario(tmp_path, key):
    path = tmp_path / f"{key}.toml"
    text = HOVER.replace("revolutions = 60", "revolutions = 6")
    path.write_text(text.replace(f"{key} = 1 ", f"{key} = 1000000000 "))
    assert "1000000000" in path.read_text()
    return path


@pytest.mark.parametrize("key", ["update_every", "settle_revs"])
def test_margins_of_a_1e9_interval_finish_with_the_quasi_static_radius(capsys, tmp_path, key):
    path = _scenario(tmp_path, key)
    t0 = time.perf_counter()
    code = main(["margins", str(path), "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert time.perf_counter() - t0 < 60
    (res,) = json.loads(out)["results"]
    radius = res.get("loop_radius", res.get("radius"))
    assert radius == pytest.approx(0.5, abs=1e-9)  # 1 - alpha, alpha = 0.5


def test_run_and_sweep_of_a_1e9_interval_finish(capsys, tmp_path):
    """update_every = 1e9: one update (the first) in 6 revolutions, a success; settle_revs =
    1e9: no update is ever due, the documented bad-input error (exit 2; a sweep case that fails
    is exit 1)."""
    code = main(["run", str(_scenario(tmp_path, "update_every")), "--json"])
    out, err = capsys.readouterr()
    assert code == 0 and json.loads(out)["updates"] == 1, err
    code = main(["run", str(_scenario(tmp_path, "settle_revs"))])
    _, err = capsys.readouterr()
    assert code == 2 and "made no update in 6 revolutions" in err
    argv = ["sweep", "--scenario", str(_scenario(tmp_path, "update_every")), "--workers", "1"]
    code = main([*argv, "--param", "settle_revs", "0", "1000000000", "--no-progress"])
    out, err = capsys.readouterr()
    assert code == 1 and "Traceback" not in err
    assert "settle_revs = 1000000000" in err.strip().splitlines()[-1]

"""
Periodic truth: an HHC designed on the LTI model, run on the periodic rotor
===========================================================================

The blade-by-blade periodic rotor as the truth plant for controllers designed on the
constant-coefficient (LTI) model.

Run:  ``python examples/periodic_truth.py [OUTDIR]``

For the model CH-47 at mu = 0.1, 0.2, 0.3 and the H-34 at mu = 0.2, 0.4, per actuator
(swashplate, servoflap), on the sampled loop (64 steps/rev, zero-order hold, g units):

* ``dT``: ||T_periodic - T_LTI||_F / ||T_LTI||_F of the N/rev T-matrices, and the worst 2x2
  block (output/input channel) relative error;
* ``rho_qs``: spectral radius of the fixed-gain HHC (alpha = 1, Wz = I, Wu = 0) designed on the
  LTI T, on the periodic T (quasi-static update map, :func:`hhc.controllers.tmatrix.update_map`);
* ``rho(s)``: the exact lifted loop's per-update radius with the controller waiting ``s``
  settling revolutions before each update (:func:`hhc.analysis.loop.loop_spectral_radius`), and
  ``obs(s)``: the per-update rate of the vibration index observed in simulation (60 updates
  against a 3/rev hub disturbance of 0.05 g CT, 0.02 g CM and CL);
* the final vibration reduction [%] with s = 0.

Then the H-34 servoflap at mu = 0.4 (rho_qs > 1) with the candidate fixes, whose vibration
index per revolution is drawn to ``OUTDIR/periodic_truth_fixes.png`` (default ``out/``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from hhc.analysis.loop import loop_spectral_radius
from hhc.controllers.identification import RLSIdentifier
from hhc.controllers.tmatrix import HHCWeights, TMatrixController, update_map
from hhc.core.discrete import discretize
from hhc.core.disturbance import HubDisturbance
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import make_plant
from hhc.core.simulation import simulate
from hhc.models import FlightCondition, rotor_structure

CASES = (("ch47-model", 0.1), ("ch47-model", 0.2), ("ch47-model", 0.3), ("h34", 0.2), ("h34", 0.4))
ACTUATORS = ("swashplate", "servoflap")
WEIGHTS = HHCWeights(1.0, 0.0, 0.0)
DIST = HubDisturbance(amplitude=(0.05, 0.02, 0.02))
UPDATES = 60
OUTPUTS, INPUTS = ("CT", "CM", "CL"), ("x0", "xc", "xs")


def per_update_rate(ctl, res) -> float:
    """Asymptotic per-update growth of the vibration index (log-linear fit over the second half
    of the updates that are above round-off)."""
    revs = np.array([h["rev"] for h in ctl.history])
    v = res.vibration[revs]
    keep = np.nonzero(v > 1e-9 * v.max())[0]
    keep = keep[keep.size // 2 :]
    if keep.size < 3:
        return float("nan")
    return float(np.exp(np.polyfit(keep, np.log(v[keep]), 1)[0]))


def run_hhc(dp, T_hat, *, alpha=1.0, settle=0, identifier=None, probing=None):
    ctl = TMatrixController(
        T_hat,
        weights=WEIGHTS,
        alpha=alpha,
        settle_revs=settle,
        identifier=identifier,
        probing=probing,
    )
    res = simulate(dp, ctl, revolutions=UPDATES * (settle + 1), disturbance=DIST)
    return ctl, res


def worst_block(Tp, Tl) -> tuple[str, float]:
    """Output/input channel with the largest relative error of its 2x2 block (channels that
    vanish in the LTI model skipped)."""
    worst = (0.0, "")
    for i in range(3):
        for j in range(3):
            b = (slice(2 * i, 2 * i + 2), slice(2 * j, 2 * j + 2))
            ref = np.linalg.norm(Tl[b])
            if ref > 1e-8 * np.linalg.norm(Tl[2 * i : 2 * i + 2]):
                err = float(np.linalg.norm(Tp[b] - Tl[b]) / ref)
                worst = max(worst, (err, f"{OUTPUTS[i]}/{INPUTS[j]}"))
    return worst[1], worst[0]


def main() -> dict:
    head = (
        f"{'rotor':<11}{'mu':>4} {'actuator':<10} {'dT':>7} {'worst block':>15} {'rho_qs':>7} "
        f"{'rho(0)':>7} {'obs(0)':>7} {'rho(2)':>7} {'obs(2)':>7} {'red.%':>7}"
    )
    print(head)
    plants = {}
    for name, mu in CASES:
        st = rotor_structure(name)
        for act in ACTUATORS:
            pp = PeriodicPlant.of(make_plant(st, FlightCondition(mu), actuators=act))
            dp, dl = discretize(pp, 64), discretize(pp.lti, 64)
            plants[(name, mu, act)] = (dp, dl)
            Tp, Tl = dp.tmatrix(), dl.tmatrix()
            chan, wb = worst_block(Tp, Tl)
            _, rho_qs = update_map(Tp, Tl, WEIGHTS, 1.0)
            dT = np.linalg.norm(Tp - Tl) / np.linalg.norm(Tl)
            row = f"{name:<11}{mu:>4.1f} {act:<10} {dT:7.4f}"
            row += f" {chan:>8} {wb:6.3f} {rho_qs:7.4f}"
            reduction = None
            for settle in (0, 2):
                ctl, res = run_hhc(dp, Tl, settle=settle)
                rho = loop_spectral_radius(dp, ctl)
                row += f" {rho:7.4f} {per_update_rate(ctl, res):7.4f}"
                if settle == 0:
                    reduction = res.reduction_percent()
            print(row + f" {reduction:7.2f}")

    print("\nH-34, mu = 0.4, servoflap: fixes (per-update radius, observed rate, final reduction)")
    dp, dl = plants[("h34", 0.4, "servoflap")]
    Tp, Tl = dp.tmatrix(), dl.tmatrix()
    print(f"{'controller':<46} {'rho_qs':>7} {'rho':>7} {'obs':>7} {'red.%':>8}")
    fixes = {}  # label -> the run, drawn below
    for label, T_hat, alpha, settle in (
        ("LTI T, alpha 1, update every rev", Tl, 1.0, 0),
        ("LTI T, alpha 1, settle 2 revs", Tl, 1.0, 2),
        ("LTI T, alpha 0.5, settle 2 revs", Tl, 0.5, 2),
        ("LTI T, alpha 0.5, update every rev", Tl, 0.5, 0),
        ("periodic T, alpha 1, settle 2 revs", Tp, 1.0, 2),
        ("periodic T, alpha 1, update every rev", Tp, 1.0, 0),
    ):
        _, rho_qs = update_map(Tp, T_hat, WEIGHTS, alpha)
        ctl, res = run_hhc(dp, T_hat, alpha=alpha, settle=settle)
        rho = loop_spectral_radius(dp, ctl)
        fixes[f"{label} (rho {rho:.2f})"] = res
        print(
            f"{label:<46} {rho_qs:7.4f} {rho:7.4f} {per_update_rate(ctl, res):7.4f} "
            f"{res.reduction_percent():8.2f}"
        )
    ident = RLSIdentifier(6, 6, forgetting=0.98, initial_T=Tl, model="difference", p0=10.0)
    ctl, res = run_hhc(dp, Tl, settle=2, identifier=ident, probing=0.02)
    T_id = ctl.T_hat
    _, rho_id = update_map(Tp, T_id, WEIGHTS, 1.0)
    print(
        f"{'LTI T + RLS identification, 0.02 deg probing':<46} {'':>7} {'':>7} "
        f"{per_update_rate(ctl, res):7.4f} {res.reduction_percent():8.2f}"
    )
    print(
        f"  identified T: ||T_id - T_periodic|| / ||T_periodic|| = "
        f"{np.linalg.norm(T_id - Tp) / np.linalg.norm(Tp):.2e}, quasi-static radius of its "
        f"gain on the periodic T {rho_id:.4f}"
    )
    fixes["LTI T + RLS, settle 2 revs"] = res
    return fixes


def plot_fixes(fixes: dict, path: Path | None = None):
    """The vibration index per revolution of each H-34 (mu = 0.4, servoflap) candidate fix,
    relative to the first revolution's; written to ``path`` if given."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 4.2), layout="constrained")
    ax = fig.subplots()
    for (label, res), style in zip(
        fixes.items(), ("-", "--", "-.", ":", "-", "--", "-."), strict=True
    ):
        v = np.asarray(res.vibration)
        ax.semilogy(np.arange(v.size), np.maximum(v / v[0], 1e-6), style, label=label)
    ax.set_ylim(1e-6, None)
    ax.set_xlabel("revolution")
    ax.set_ylabel("vibration index / first revolution's\n(floor 1e-6)")
    ax.set_title(
        "H-34, mu = 0.4, servoflap: an HHC designed on the LTI model on the periodic rotor",
        fontsize="medium",
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    if path:
        fig.savefig(path, dpi=120)
    return fig


if __name__ == "__main__":
    OUT = Path(sys.argv[1] if len(sys.argv) > 1 else "out")
    OUT.mkdir(parents=True, exist_ok=True)
    plot_fixes(main(), OUT / "periodic_truth_fixes.png")

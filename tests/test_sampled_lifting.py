"""The sampled (LQG) loop lifted per revolution against a step-by-step reference.

:func:`hhc.core.simulation.simulate` closes a sampled controller's loop at every sample but
propagates it a revolution at a time (the controller is LTI, so the closed loop is: its step
maps repeat every revolution).  The reference here is the plain recursion, written
independently: at every sample the free output, the algebraic loop through the plant and
controller feedthroughs, the command, then one step of plant and controller.  Both must give
the same samples to round-off (1e-9 of the signal's size: the lifted path forms powers of the
closed-loop map over up to one revolution, 64 steps, whose round-off is ~1e-13 relative for
a stable loop) on the LTI and on the periodic plant, with airload and hub disturbances
changing during the run and with measurement noise.
"""

from __future__ import annotations

import numpy as np
import pytest

from hhc.controllers.base import SampledController
from hhc.controllers.lqg import LQGController, LQGDesign
from hhc.core.discrete import discretize
from hhc.core.disturbance import AirloadDisturbance, Disturbance, HubDisturbance, Noise
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import make_plant
from hhc.core.simulation import simulate
from hhc.models import FlightCondition

K = 32  # samples per revolution
REVS = 12


def step_reference(dp, ctl, disturbance, noise, revolutions):
    """Samples (outputs, commands, positions) of the loop closed at every step."""
    pl = dp.plant
    p = 3
    Ak, Bk, Ck, Dk = ctl.discrete(dp.dt)
    Phi, Gam, C, D = dp.step_matrices()
    g = pl.g_reference
    N = pl.harmonic
    psi = dp.dt * np.arange(K)
    hub = disturbance.hub.coefficients(revolutions) * np.repeat(g, 2)[None, :]
    air = disturbance.airload.coefficients(revolutions)
    rng = np.random.default_rng(noise.seed)
    w = rng.standard_normal((revolutions, K, p)) * (np.asarray(noise.std_g) * g)
    x, xi = np.zeros(pl.n_states), np.zeros(Ak.shape[0])
    Y, V, P = [], [], []
    for r in range(revolutions):
        for j in range(K):
            hub_j = hub[r, 0::2] * np.cos(N * psi[j]) + hub[r, 1::2] * np.sin(N * psi[j])
            y_free = C[j] @ x + dp.D_air[j] @ air[r] + hub_j + w[r, j]
            # y = y_free + D v, v = Ck xi + Dk y / g  ->  solve for y
            M = np.eye(p) - D[j] @ (Dk / g[None, :])
            y = np.linalg.solve(M, y_free + D[j] @ (Ck @ xi))
            v = Ck @ xi + Dk @ (y / g)
            Y.append(y)
            V.append(v)
            P.append(pl.C_pos @ x)
            x = Phi[j] @ x + Gam[j] @ v + dp.G_air[j] @ air[r]
            xi = Ak @ xi + Bk @ (y / g)
    return np.array(Y), np.array(V), np.array(P)


@pytest.fixture(scope="module")
def plants():
    fl = FlightCondition(0.2)
    lti = make_plant("ch47-model", fl, actuators="servoflap")
    per = PeriodicPlant.of(make_plant("ch47-model", fl, actuators="servoflap"))
    ctl = LQGController.from_design(lti, LQGDesign())
    return {"lti": discretize(lti, K), "periodic": discretize(per, K)}, ctl


DISTURBANCE = Disturbance(
    hub=HubDisturbance(
        amplitude=(0.05, 0.02, 0.03), phase_deg=(10.0, 70.0, -40.0), step_rev=5, step_scale=1.5
    ),
    airload=AirloadDisturbance(amplitude=(0.2, 0.1, 0.05), phase_deg=(0.0, 30.0, 60.0)),
)


@pytest.mark.parametrize("model", ["lti", "periodic"])
@pytest.mark.parametrize("std", [0.0, 0.01], ids=["clean", "noise"])
def test_lifted_sampled_loop_equals_step_recursion(plants, model, std):
    dps, ctl = plants
    dp = dps[model]
    noise = Noise(std_g=(std, std, std), seed=3)
    res = simulate(dp, ctl, revolutions=REVS, disturbance=DISTURBANCE, noise=noise)
    Y, V, P = step_reference(dp, ctl, DISTURBANCE, noise, REVS)
    for got, ref in ((res.outputs, Y), (res.commands, V), (res.positions, P)):
        assert np.abs(got - ref).max() <= 1e-9 * np.abs(ref).max()
    # the harmonics the controller is judged on are those of the reference samples
    g = dp.plant.g_reference
    ref_h = (Y.reshape(REVS, K * 3) @ dp.analyzer.T) / np.repeat(g, 2)[None, :]
    assert np.abs(res.harmonics - ref_h).max() <= 1e-9 * np.abs(ref_h).max()


class _FeedthroughController(SampledController):
    """A small stable LTI compensator with a direct feedthrough Dk != 0 (an LQG has none):
    the algebraic loop through the plant's and the controller's feedthroughs is exercised."""

    def __init__(self, m: int, p: int = 3, nk: int = 4, seed: int = 1):
        rng = np.random.default_rng(seed)
        A = rng.standard_normal((nk, nk))
        self._A = 0.6 * A / np.abs(np.linalg.eigvals(A)).max()
        self._B = 0.1 * rng.standard_normal((nk, p))
        self._C = 0.1 * rng.standard_normal((m, nk))
        self._D = 0.05 * rng.standard_normal((m, p))
        self.events = []

    def reset(self) -> None:
        pass

    def discrete(self, dt_psi):
        return self._A, self._B, self._C, self._D


@pytest.mark.parametrize("model", ["lti", "periodic"])
def test_lifted_loop_with_controller_feedthrough(model):
    """Swashplate: the plant has a direct feedthrough too (pitch acceleration loads the hub
    when the section cg is off the pitch axis), so the algebraic loop is not trivial."""
    fl = FlightCondition(0.2)
    if model == "lti":
        dp = discretize(make_plant("ch47-model", fl, actuators="swashplate"), K)
    else:
        dp = discretize(PeriodicPlant.of(make_plant("ch47-model", fl, actuators="swashplate")), K)
    assert np.abs(dp.step_matrices()[3]).max() > 0
    ctl = _FeedthroughController(dp.plant.n_inputs)
    noise = Noise(std_g=(0.01, 0.01, 0.01), seed=5)
    res = simulate(dp, ctl, revolutions=REVS, disturbance=DISTURBANCE, noise=noise)
    Y, V, P = step_reference(dp, ctl, DISTURBANCE, noise, REVS)
    for got, ref in ((res.outputs, Y), (res.commands, V), (res.positions, P)):
        assert np.abs(got - ref).max() <= 1e-9 * np.abs(ref).max()

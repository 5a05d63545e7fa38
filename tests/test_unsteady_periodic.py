"""The unsteady section aerodynamics in the periodic (blade-by-blade) rotor (issue 22 item 1).

``[aerodynamics] model = "unsteady"`` in :func:`hhc.models.periodic.periodic_rotor` and the
first-order :func:`hhc.models.ltp.ltp_rotor`: every blade carries the apparent mass, the pitch-
and flap-rate terms and its own lag states of the lift deficiency (per pole and aerodynamic
station, driven by that blade's circulatory downwash), as the LTI (MBC) model does in multi-
blade coordinates (docs/unsteady-aerodynamics.md).  The checks:

* hover, where the MBC transformation drops nothing: the periodic rotor's N/rev T-matrix is the
  LTI model's to round-off, and its Floquet multipliers are exp(2 pi s) of the LTI eigenvalues
  (plus, for the four-bladed H-34, the reactionless blade motion the MBC model drops);
* forward flight without the deficiency: the blade-by-blade equations restricted to the MBC
  ansatz (the App. B procedure, ``tests/reference/periodic_checks.py``) are the LTI model's
  (this checks the apparent-mass and rate terms with their mu-dependent coefficients);
* the first-order form with the lag states against harmonic balance behind the actuators
  (an independent solver of the same equations), and Floquet stability of both built-in rotors
  at mu = 0.2 and 0.4.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from hhc.analysis.lti_error import lti_error
from hhc.controllers.tmatrix import HHCWeights, TMatrixController
from hhc.core.discrete import discretize
from hhc.core.disturbance import AirloadDisturbance, Disturbance, HubDisturbance
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import make_plant
from hhc.core.simulation import simulate
from hhc.models import FlightCondition, build_model, rotor_structure
from hhc.models.ltp import floquet_multipliers, ltp_rotor
from hhc.models.periodic import periodic_rotor, periodic_tmatrix
from hhc.models.unsteady import DEFICIENCIES, JONES, FiniteStateDeficiency
from hhc.models.unsteady_rotor import aero_stations

sys.path.insert(0, str(Path(__file__).parent))
from reference.periodic_checks import mbc_truncated_response  # noqa: E402

ROTORS = ("ch47-model", "h34")
OPTIONS = {
    "apparent-mass": {"model": "unsteady", "lift_deficiency": False},
    "jones": {"model": "unsteady"},
    "fit4": {"model": "unsteady", "deficiency": "fit4"},
    "disk-moments": {"model": "unsteady", "inflow_forcing": "disk-moments"},
}


@pytest.fixture(scope="module")
def structures():
    return {name: rotor_structure(name) for name in ROTORS}


def _match(expected, got) -> float:
    """Largest distance after pairing every expected multiplier with its nearest unused one."""
    got = list(got)
    worst = 0.0
    for z in sorted(expected, key=abs, reverse=True):
        i = int(np.argmin(np.abs(np.asarray(got) - z)))
        worst = max(worst, abs(got.pop(i) - z))
    return worst


def _stations(st) -> int:
    p = st.props
    edges = [x for f in p.servoflaps for x in f.span]
    return aero_stations(p.root_cutout, p.tip_loss, edges, 4)[0].size


# -- hover: the periodic rotor is the LTI model ----------------------------------------------
@pytest.mark.parametrize("opts", list(OPTIONS), ids=list(OPTIONS))
@pytest.mark.parametrize("name", ROTORS)
def test_hover_tmatrix_equals_the_lti_unsteady_model(structures, name, opts):
    """In hover the N/rev periodic couplings vanish, so the blade-by-blade T-matrix equals the
    LTI unsteady model's to round-off (1e-14 measured; 1e-12 taken), with and without the lag
    states, for both finite-state deficiencies and both inflow forcings."""
    st = structures[name].with_aerodynamics(**OPTIONS[opts])
    row = lti_error(st, [0.0])[0]
    assert row["rel_frobenius"] < 1e-12


@pytest.mark.parametrize("inflow", ["dynamic", "off"])
@pytest.mark.parametrize("name", ROTORS)
def test_floquet_multipliers_in_hover_are_the_lti_eigenvalues(structures, name, inflow):
    """Hover: the Floquet multipliers of the first-order periodic rotor with its lag states
    are exp(2 pi s) of the LTI unsteady model's eigenvalues s (1e-13 measured; 1e-10 taken);
    the four-bladed H-34 adds its reactionless (differential) motion, which the MBC model
    drops: each blade as the isolated blade without inflow, the constant-coefficient system of
    one blade's rows (modal amplitudes, rates and lag states) of the hover equations."""
    st = structures[name].with_aerodynamics(model="unsteady")
    rotor = ltp_rotor(st, FlightCondition(0.0), inflow=inflow)
    fr = floquet_multipliers(rotor)
    expected = list(np.exp(2 * np.pi * build_model(st, 0.0, inflow=inflow).eigenvalues()))
    if st.props.blades == 4:
        s = rotor.system
        nm = s.n_modes
        idx = np.r_[s.blade_slice(0), np.arange(s.n_x)[s.lag_slice(0)]]
        P0, P1, P2 = (s.P[d].terms[0][np.ix_(idx, idx)].real for d in range(3))
        ng = idx.size - nm
        Mi = np.linalg.inv(P2[:nm, :nm])
        A = np.zeros((2 * nm + ng, 2 * nm + ng))
        A[:nm, nm : 2 * nm] = np.eye(nm)
        A[nm : 2 * nm, :nm] = -Mi @ P0[:nm, :nm]
        A[nm : 2 * nm, nm : 2 * nm] = -Mi @ P1[:nm, :nm]
        A[nm : 2 * nm, 2 * nm :] = -Mi @ P0[:nm, nm:]
        A[2 * nm :, :nm] = -P0[nm:, :nm]
        A[2 * nm :, nm : 2 * nm] = -P1[nm:, :nm]
        A[2 * nm :, 2 * nm :] = -P0[nm:, nm:]
        assert np.allclose(P1[nm:, nm:], np.eye(ng), rtol=0, atol=0)
        expected += list(np.exp(2 * np.pi * np.linalg.eigvals(A)))
    assert len(expected) == fr.multipliers.size
    assert _match(expected, fr.multipliers) < 1e-10


def test_hover_time_histories_equal_the_lti_plant(structures):
    """Hover, model CH-47 with the lag states: the sampled periodic plant and the LTI plant
    give the same closed-loop time histories (1e-9 of their size, as the quasi-steady check
    in tests/test_periodic_plant.py) under a hub and an airload disturbance; the airload (a
    uniform angle of attack, circulatory) takes the lift deficiency in both."""
    st = structures["ch47-model"].with_aerodynamics(model="unsteady")
    pp = PeriodicPlant.of(make_plant(st, FlightCondition(0.0)))
    dp, dl = discretize(pp, 64), discretize(pp.lti, 64)
    dist = Disturbance(
        hub=HubDisturbance(amplitude=(0.05, 0.02, 0.02), phase_deg=(0.0, 20.0, 40.0)),
        airload=AirloadDisturbance(amplitude=(0.1, 0.05, 0.05), phase_deg=(0.0, 30.0, 60.0)),
    )
    weights = HHCWeights(1.0, 1e-3, 0.0)
    a = simulate(
        dp,
        TMatrixController(dl.tmatrix(), weights=weights, alpha=0.5),
        revolutions=6,
        disturbance=dist,
    )
    b = simulate(
        dl,
        TMatrixController(dl.tmatrix(), weights=weights, alpha=0.5),
        revolutions=6,
        disturbance=dist,
    )
    for key in ("outputs", "positions", "commands"):
        x, y = getattr(a, key), getattr(b, key)
        assert np.abs(x - y).max() < 1e-9 * np.abs(y).max(), key


# -- forward flight ----------------------------------------------------------------------------
@pytest.mark.parametrize("mu", [0.2, 0.4])
@pytest.mark.parametrize("name", ROTORS)
def test_mbc_restriction_equals_the_lti_apparent_mass_model(structures, name, mu):
    """Without the lag states (lift_deficiency = false) the blade-by-blade equations restricted
    to the MBC ansatz are the LTI model (1e-13 measured; 1e-10 per output row taken): the
    apparent mass, the pitch-rate lift and the flap's rate and acceleration terms have the same
    mu-dependent coefficients in both."""
    st = structures[name].with_aerodynamics(**OPTIONS["apparent-mass"])
    fl = FlightCondition(mu)
    G = mbc_truncated_response(st, fl)
    G_lti = build_model(st, fl).frequency_response([st.props.blades])[0, :3, :]
    for i in range(3):
        assert np.abs(G[i] - G_lti[i]).max() < 1e-10 * np.abs(G_lti[i]).max()


@pytest.mark.parametrize("mu", [0.2, 0.4])
@pytest.mark.parametrize("name", ROTORS)
def test_fast_lag_limit_in_forward_flight_is_the_model_without_deficiency(structures, name, mu):
    """Blade by blade nothing is truncated, so lag states far faster than the rotor (Jones'
    poles times s) follow Q and the periodic rotor tends to the one with C = 1 (apparent mass
    and rate terms, no lag states) in forward flight, at first order in 1/s: err(1e6) about a
    tenth of err(1e5) (measured 0.100 and 0.106; 1/5 taken), err(1e6) < 1e-5 (measured 2e-6,
    3e-7).  With Jones' own poles the two differ by 20-73 % of the largest entry, so the check
    sees the lag states.  (The LTI model's MBC lag states hold this limit too, by its
    construction; docs/unsteady-aerodynamics.md.)  Fixed truncation K = N + 20: the automatic
    one stalls at 1e-9 on the stiff lag states."""
    st = structures[name].with_aerodynamics(model="unsteady")
    fl = FlightCondition(mu)
    K = st.props.blades + 20
    T0 = periodic_tmatrix(st.with_aerodynamics(**OPTIONS["apparent-mass"]), fl, n_harmonics=K)
    errs = []
    for s in (1e5, 1e6):
        fast = FiniteStateDeficiency(A=JONES.A, b=tuple(s * b for b in JONES.b), name="fast")
        T = periodic_tmatrix(periodic_rotor(st, fl, deficiency=fast), n_harmonics=K)
        errs.append(np.abs(T - T0).max() / np.abs(T0).max())
    assert errs[1] < errs[0] / 5
    assert errs[1] < 1e-5
    T_jones = periodic_tmatrix(st, fl, n_harmonics=K)
    assert np.abs(T_jones - T0).max() > 0.1 * np.abs(T0).max()


@pytest.mark.parametrize(("mu", "inflow"), [(0.3, "dynamic"), (0.3, "off")])
def test_first_order_form_equals_harmonic_balance(structures, mu, inflow):
    """The first-order periodic plant with the lag states (transition maps, continuous
    commands) has the N/rev T-matrix of harmonic balance on the second-order equations behind
    the actuators (1e-8, as tests/test_periodic_plant.py for the quasi-steady rotor)."""
    st = structures["ch47-model"].with_aerodynamics(model="unsteady")
    pp = PeriodicPlant.of(make_plant(st, FlightCondition(mu), inflow=inflow))
    assert pp.rotor.n_lag > 0
    dp = discretize(pp, 64, exact_commands=True)
    T_hb = periodic_tmatrix(pp.rotor.system)
    cols = np.concatenate([np.r_[2 * c.start : 2 * c.stop] for c, _ in pp.info["channels"]])
    T_ref = T_hb[:, cols] @ pp.actuator_tmatrix() / np.repeat(pp.g_reference, 2)[:, None]
    T = dp.tmatrix(hold="exact")
    assert np.linalg.norm(T - T_ref) < 1e-8 * np.linalg.norm(T_ref)


@pytest.mark.parametrize("opts", ["jones", "apparent-mass"])
@pytest.mark.parametrize("mu", [0.2, 0.4])
@pytest.mark.parametrize("name", ROTORS)
def test_forward_flight_is_stable(structures, name, mu, opts):
    """Floquet multipliers of the unsteady periodic rotor inside the unit circle (largest
    0.29 on the model CH-47, 0.08 on the H-34 measured)."""
    st = structures[name].with_aerodynamics(**OPTIONS[opts])
    fr = floquet_multipliers(st, FlightCondition(mu))
    assert np.abs(fr.multipliers).max() < 0.5


# -- the lag-state layout ---------------------------------------------------------------------
@pytest.mark.parametrize("name", ROTORS)
def test_lag_state_layout(structures, name):
    """Per blade, pole-major, one lag state per pole and aerodynamic station after the inflow
    (x = [a_0 .. a_{N-1}, lambda, x_0 .. x_{N-1}]); with lift_deficiency = false there are
    none and the state is the quasi-steady rotor's."""
    base = structures[name]
    N, nm = base.props.blades, base.n_modes
    P = _stations(base)
    qs = ltp_rotor(base, FlightCondition(0.2))
    am = ltp_rotor(base.with_aerodynamics(**OPTIONS["apparent-mass"]), FlightCondition(0.2))
    assert am.n_lag == 0 and am.system.n_lag == 0
    assert am.n_states == qs.n_states == 2 * N * nm + 3
    assert am.state_names == qs.state_names
    for opts in ("jones", "fit4"):
        st = base.with_aerodynamics(**OPTIONS[opts])
        sysm = periodic_rotor(st, FlightCondition(0.2))
        n_poles = DEFICIENCIES[st.aerodynamics.deficiency].n_states
        assert sysm.n_lag == n_poles * P
        assert sysm.n_x == N * nm + 3 + N * n_poles * P
        assert sysm.lag_slice(N - 1).stop == sysm.n_x
        rotor = ltp_rotor(st, FlightCondition(0.2), system=sysm)
        names = rotor.state_names
        assert len(names) == rotor.n_states == 2 * N * nm + 3 + N * n_poles * P
        assert names[2 * N * nm + 3] == "x1_1_b0" and names[-1] == f"x{n_poles}_{P}_b{N - 1}"
        # the blade permutation moves every blade's lag states with its modal states
        perm = rotor.blade_permutation()
        start = 2 * N * nm + 3
        assert perm[start] == start + sysm.n_lag
        assert sorted(perm) == list(range(rotor.n_states))

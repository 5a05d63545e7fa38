"""The lift deficiency in the LTI rotor (prototype of issue 22's integration).

Hover collective against an independent frequency-domain solution with C(k(r)) in every lift
integral (tests/reference/hover_collective.py), limits (zero frequency, infinitely fast lag),
stability of both built-in rotors at mu 0-0.4, station convergence and build time.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from hhc.errors import RotorInputError
from hhc.models.inflow import FlightCondition
from hhc.models.integrals import span_quadrature
from hhc.models.statespace import build_model, rotor_structure
from hhc.models.unsteady import JONES, FiniteStateDeficiency
from hhc.models.unsteady_rotor import aero_stations, with_lift_deficiency

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference.hover_collective import hover_collective_response  # noqa: E402

ROTORS = ["ch47-model", "h34"]


@pytest.fixture(scope="module", params=ROTORS)
def structure(request):
    return rotor_structure(request.param)


def _reference_kwargs(st):
    p, f = st.props, st.props.servoflaps[0]
    segs = [(p.root_cutout, f.span[0]), (f.span[0], min(f.span[1], p.tip_loss))]
    if f.span[1] < p.tip_loss:
        segs.append((f.span[1], p.tip_loss))
    rr, ww = zip(*[span_quadrature(st.modes.stations, a, b) for a, b in segs], strict=True)
    r, w = np.concatenate(rr), np.concatenate(ww)
    W, _, T = st.modes.evaluate(r)
    fi = st.flap(f.span, f.lift, f.moment)
    return dict(
        r=r,
        weights=w,
        W=W,
        T=T,
        in_flap=(r > f.span[0]) & (r < f.span[1]),
        nbar=f.lift,
        lock=st.lock,
        sigma_a=st.sigma_a,
        chord=p.chord,
        M_LL=st.modes.M_LL,
        K_LL=st.modes.K_LL,
        M_L0=st.modes.M_L0,
        M1=st.aero.M[1],
        N1=st.aero.N[1],
        L2=fi.L[2],
        m_a=st.structural.m_a,
        m_theta_r=st.structural.m_theta_r,
    )


def test_reference_reproduces_the_quasi_steady_model(structure):
    """With C = 1 the hover-collective reference equals build_model (inflow off) to 1e-12:
    it is the same physics solved another way."""
    kw = _reference_kwargs(structure)
    model = build_model(structure, FlightCondition(0.0), inflow="off")
    for w in (0.0, 1.0, float(structure.props.blades)):
        G = model.frequency_response([w], per_degree=False)[0]
        ref = hover_collective_response(w, np.ones_like, **kw)
        assert G[0, 0] == pytest.approx(ref[0], rel=1e-12, abs=1e-15)
        assert G[0, 3] == pytest.approx(ref[1], rel=1e-12, abs=1e-15)


def test_hover_collective_equals_span_varying_deficiency(structure):
    """In hover every station of the collective sees k = omega c / (2 r): the lag-state model
    equals the frequency-domain solution with Jones' C(k(r)) in every lift integral, to the
    station quadrature of the deficit (4 points per segment: 2e-4; 8 points: closer)."""
    kw = _reference_kwargs(structure)
    model = build_model(structure, FlightCondition(0.0), inflow="off")
    errors = {}
    for n in (4, 8):
        u = with_lift_deficiency(model, stations_per_segment=n)
        err = 0.0
        for w in (1.0, float(structure.props.blades)):
            G = u.frequency_response([w], per_degree=False)[0]
            ref = hover_collective_response(w, JONES, **kw)
            err = max(err, abs(G[0, 0] / ref[0] - 1), abs(G[0, 3] / ref[1] - 1))
        errors[n] = err
    assert errors[4] < 2e-4
    assert errors[8] < errors[4]
    # and the deficiency is not negligible there
    ref_qs = hover_collective_response(3.0, np.ones_like, **kw)
    ref_un = hover_collective_response(3.0, JONES, **kw)
    assert abs(ref_un[1] / ref_qs[1] - 1) > 0.01


@pytest.mark.parametrize("inflow", ["dynamic", "off"])
def test_zero_frequency_collective_in_hover_is_the_quasi_steady_model(structure, inflow):
    """The collective at zero frequency in hover is steady on the blade: unchanged to 1e-12
    (the cyclic steady state is 1/rev on the blade and changes, as it physically should)."""
    model = build_model(structure, FlightCondition(0.0), inflow=inflow)
    u = with_lift_deficiency(model)
    G0, G1 = model.frequency_response([0.0])[0], u.frequency_response([0.0])[0]
    for j in (0, 3):  # theta_0, eta_0
        assert G1[0, j] == pytest.approx(G0[0, j], rel=1e-12)


@pytest.mark.parametrize("mu", [0.0, 0.2])
def test_infinitely_fast_lag_is_the_quasi_steady_model(structure, mu):
    """Poles 1e7 times Jones' (the k -> 0 limit at every frequency) give the quasi-steady model
    to the lag's residual, omega / pole: bounded by 4/rev over the slowest scaled pole rate
    2 b_min 1e7 r_c / cbar (1-2e-6 on these rotors; measured 7e-9 to 3e-8, falling as 1/scale
    from 1e6 to 1e8).  Faster poles (1e9) reach round-off, eps x pole rate ~ 1e-8."""
    model = build_model(structure, FlightCondition(mu))
    fast = FiniteStateDeficiency(A=JONES.A, b=tuple(1e7 * b for b in JONES.b), name="fast")
    u = with_lift_deficiency(model, deficiency=fast)
    w = [0.0, 1.0, 3.0, 4.0]
    G0, G1 = model.frequency_response(w), u.frequency_response(w)
    p = structure.props
    residual = max(w) / (2 * min(fast.b) * p.root_cutout / p.chord)
    assert np.max(np.abs(G1 - G0)) < residual * np.max(np.abs(G0))


@pytest.mark.parametrize("mu", [0.0, 0.2, 0.4])
def test_both_rotors_stay_stable(structure, mu):
    """All eigenvalues of the unsteady LTI rotor in the left half plane (mu 0-0.4)."""
    u = with_lift_deficiency(build_model(structure, FlightCondition(mu)))
    assert np.max(u.eigenvalues().real) < -0.05


def test_state_count(structure):
    """6 P lag states (Jones, P stations), inserted before the root-pitch states (the build
    time against the quasi-steady model is a benchmark: benchmarks/bench_unsteady.py)."""
    flight = FlightCondition(0.2)
    model = build_model(structure, flight)
    u = with_lift_deficiency(model)
    p = structure.props
    r, _ = aero_stations(p.root_cutout, p.tip_loss, [x for f in p.servoflaps for x in f.span], 4)
    assert u.A.shape[0] == model.A.shape[0] + 6 * r.size
    assert u.state_names[-6:] == model.state_names[-6:]


def test_bad_options_are_refused(structure):
    model = build_model(structure, FlightCondition(0.0), inflow="quasi-static")
    with pytest.raises(RotorInputError, match="inflow model 'quasi-static'"):
        with_lift_deficiency(model)
    with pytest.raises(RotorInputError, match="inflow_forcing"):
        with_lift_deficiency(build_model(structure), inflow_forcing="hub")
    with pytest.raises(RotorInputError, match="stations_per_segment"):
        with_lift_deficiency(build_model(structure), stations_per_segment=0)

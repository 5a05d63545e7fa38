"""The ``[aerodynamics]`` options of issue 22 in the rotor model: the LTI and periodic rotors.

``model = "unsteady"`` (the finite-state lift deficiency with aerodynamic lag states) and
``inflow_forcing = "disk-moments"`` (Pitt-Peters driven by the disk's aerodynamic moments),
declared once (``hhc.models.properties.AERODYNAMICS_OPTIONS``), read from rotor files and
carried by the rotor structure into ``build_model`` and ``periodic_rotor``.

Checks: the k -> 0 limit of the unsteady model is the quasi-steady model (first order in the
reduced frequency, exactly at zero frequency for the hover collective); every option keeps
both built-in rotors stable at mu 0-0.4 (LTI eigenvalues, Floquet multipliers of the periodic
rotor); in hover the disk-moment forcing gives the Pitt-Peters (momentum-theory) cyclic inflow
for the disk moment of an independent blade-element summation; the periodic rotor's disk
forcing equals the LTI model's where they must agree (hover; the MBC ansatz in forward flight);
the defaults are the thesis's model bit for bit; errors name the key and the allowed values.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from hhc.analysis.lti_error import lti_tmatrix
from hhc.errors import RotorInputError
from hhc.models import FlightCondition, build_model, load_rotor, rotor_structure
from hhc.models.inflow_forcing import with_disk_moment_forcing
from hhc.models.integrals import span_quadrature
from hhc.models.ltp import floquet_multipliers
from hhc.models.periodic import periodic_rotor, periodic_tmatrix
from hhc.models.properties import (
    AERO_MODELS,
    AERODYNAMICS_OPTIONS,
    INFLOW_FORCINGS,
    Aerodynamics,
    rotor_file_text,
)
from hhc.models.unsteady import DEFICIENCIES, JONES, FiniteStateDeficiency, theodorsen_functions
from hhc.models.unsteady_rotor import with_lift_deficiency

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference.hover_theodorsen import hover_theodorsen_response  # noqa: E402
from reference.momentum_inflow import blade_element_loads, local_momentum_gains  # noqa: E402
from reference.periodic_checks import mbc_truncated_response  # noqa: E402

ROTORS = ["ch47-model", "h34"]
#: every option set of the LTI model
OPTION_SETS = [
    Aerodynamics(model=m, deficiency=d, inflow_forcing=f)
    for m in AERO_MODELS
    for d in (DEFICIENCIES if m == "unsteady" else ["jones"])
    for f in INFLOW_FORCINGS
] + [
    Aerodynamics(model="unsteady", lift_deficiency=False, inflow_forcing=f) for f in INFLOW_FORCINGS
]
OPTION_IDS = [a.label().replace(" ", "") for a in OPTION_SETS]


@pytest.fixture(scope="module", params=ROTORS)
def structure(request):
    return rotor_structure(request.param)


# -- the defaults are the thesis's model ------------------------------------------------------
def test_default_options_are_the_thesis_model(structure):
    """The built-in rotors have no [aerodynamics] table: the defaults, and build_model with
    them explicitly is the same model (bitwise)."""
    assert structure.aerodynamics == Aerodynamics()
    assert structure.aerodynamics.is_default
    a = build_model(structure, FlightCondition(0.2))
    b = build_model(structure, FlightCondition(0.2), aerodynamics=Aerodynamics())
    for m in "ABCD":
        assert np.array_equal(getattr(a, m), getattr(b, m))
    assert structure.with_aerodynamics() is structure
    assert "aerodynamics" not in a.summary()


def test_built_disk_forcing_equals_the_post_hoc_transform(structure):
    """build_model's disk forcing is with_disk_moment_forcing of the quasi-steady model (the
    prototype, checked against blade-element sums in tests/test_inflow_forcing.py)."""
    fl = FlightCondition(0.3)
    qs = build_model(structure, fl)
    disk = build_model(structure.with_aerodynamics(inflow_forcing="disk-moments"), fl)
    ref = with_disk_moment_forcing(qs)
    for m in "AB":
        np.testing.assert_allclose(getattr(disk, m), getattr(ref, m), atol=1e-13, rtol=0)
    us = build_model(structure.with_aerodynamics(model="unsteady"), fl)
    assert us.aerodynamics.unsteady and us.structure.aerodynamics.unsteady
    assert us.summary()["aerodynamics"]["model"] == "unsteady"
    assert us.A.shape[0] > qs.A.shape[0]  # the lag states


def _theodorsen_kwargs(st):
    p, f = st.props, st.props.servoflaps[0]
    segs = [(p.root_cutout, f.span[0]), (f.span[0], min(f.span[1], p.tip_loss))]
    if f.span[1] < p.tip_loss:
        segs.append((f.span[1], p.tip_loss))
    rr, ww = zip(*[span_quadrature(st.modes.stations, a, b) for a, b in segs], strict=True)
    r, w = np.concatenate(rr), np.concatenate(ww)
    W, _, T = st.modes.evaluate(r)
    return dict(
        r=r,
        weights=w,
        W=W,
        T=T,
        in_flap=(r > f.span[0]) & (r < f.span[1]),
        nbar=f.lift,
        pbar=f.moment,
        lock=st.lock,
        sigma_a=st.sigma_a,
        chord=p.chord,
        lift_slope=p.lift_slope,
        M_LL=st.modes.M_LL,
        K_LL=st.modes.K_LL,
        M_L0=st.modes.M_L0,
        m_a=st.structural.m_a,
        m_theta_r=st.structural.m_theta_r,
    )


def _flap_t(st):
    t = theodorsen_functions(1 - 2 * st.props.servoflaps[0].chord_fraction, -0.5)
    return {"c": t.c, "T1": t.T1, "T4": t.T4, "T7": t.T7, "T8": t.T8, "T11": t.T11}


def test_hover_collective_against_theodorsen(structure):
    """Hover collective, inflow off, against tests/reference/hover_theodorsen.py: Theodorsen's
    blade loads (apparent mass at mid-chord, the pi rho b^2 U alpha' lift, the three-quarter-
    chord pitch rate in the circulatory downwash) solved in the frequency domain.

    lift_deficiency = false (C = 1): equal to 1e-11 (measured 1.4e-13: same integrals, other
    route); with Jones' deficiency: to the station quadrature of the lag states, 3e-4
    (measured 1.2e-4).  The quasi-steady model is the reference with those terms off (1e-12).
    And the terms matter at 3/rev: 10-53 % on the thrust per collective input."""
    kw = _theodorsen_kwargs(structure)
    fl = FlightCondition(0.0)
    qs = build_model(structure, fl, inflow="off")
    am = build_model(
        structure.with_aerodynamics(model="unsteady", lift_deficiency=False), fl, inflow="off"
    )
    us = build_model(structure.with_aerodynamics(model="unsteady"), fl, inflow="off")
    for w in (0.0, 1.0, 3.0, 4.0):
        for model, kind, C, tol in (
            (qs, False, np.ones_like, 1e-12),
            (am, True, np.ones_like, 1e-11),
            (us, True, JONES, 3e-4),
        ):
            G = model.frequency_response([w], per_degree=False)[0]
            ref = hover_theodorsen_response(
                w, C, apparent_mass=kind, flap_t=_flap_t(structure), **kw
            )
            assert G[0, 0] == pytest.approx(ref[0], rel=tol, abs=1e-15), (w, kind)
            assert G[0, 3] == pytest.approx(ref[1], rel=tol, abs=1e-15), (w, kind)
    ref_qs = hover_theodorsen_response(3.0, np.ones_like, apparent_mass=False, **kw)
    ref_am = hover_theodorsen_response(3.0, np.ones_like, flap_t=_flap_t(structure), **kw)
    assert abs(ref_am[0] / ref_qs[0] - 1) > 0.05 and abs(ref_am[1] / ref_qs[1] - 1) > 0.05


@pytest.mark.parametrize("lift_deficiency", [True, False])
def test_unsteady_model_tends_to_quasi_steady_at_first_order(structure, lift_deficiency):
    """The whole unsteady model (apparent mass, pitch-rate lift, deficiency) in hover: the
    collective at frequency omega sees k = omega c / 2r on every blade, and its difference from
    the quasi-steady model is first order in k: err / omega constant to 2 % from omega = 1e-2
    to 1e-4 per rev (the next term is O(omega^2)), exactly zero at omega = 0 (1e-12)."""
    fl = FlightCondition(0.0)
    qs = build_model(structure, fl)
    us = build_model(
        structure.with_aerodynamics(model="unsteady", lift_deficiency=lift_deficiency), fl
    )
    ws = np.array([1e-2, 1e-3, 1e-4])
    G0, G1 = qs.frequency_response(ws), us.frequency_response(ws)
    for j in (0, 3):  # theta_0, eta_0 -> C_T
        err = np.abs(G1[:, 0, j] / G0[:, 0, j] - 1)
        np.testing.assert_allclose(err / ws, err[-1] / ws[-1], rtol=0.02)
    Z0, Z1 = qs.frequency_response([0.0])[0], us.frequency_response([0.0])[0]
    for j in (0, 3):
        assert Z1[0, j] == pytest.approx(Z0[0, j], rel=1e-12)


# -- the k -> 0 limit --------------------------------------------------------------------------
@pytest.mark.parametrize("mu", [0.0, 0.2, 0.4])
def test_k_to_zero_is_the_quasi_steady_model(structure, mu):
    """The lift deficiency's k -> 0 limit: the reduced frequency of a lag state is k / b_i, so
    scaling Jones' poles by s is the model at k / s.  As s grows the deficiency model tends
    to the quasi-steady one in every channel (thrust, pitch and roll moment per root pitch
    and servoflap, 0-4/rev) at first order,
    err(s) ~ c / s: err x s constant to 2 % from s = 1e3 to 1e5 (measured 0.3 %; the next
    term is O(1/s^2)), and err(1e5) < 1e-4 (measured 1e-6 to 1e-5)."""
    fl = FlightCondition(mu)
    qs = build_model(structure, fl)
    w = [0.0, 1.0, 3.0, 4.0]
    G0 = qs.frequency_response(w)
    errs = []
    for s in (1e3, 1e4, 1e5):
        fast = FiniteStateDeficiency(JONES.A, tuple(s * b for b in JONES.b), name="scaled")
        G = with_lift_deficiency(qs, deficiency=fast).frequency_response(w)
        # per output row (C_M, C_L are ~e times C_T)
        errs.append(
            max(np.abs(G[:, i] - G0[:, i]).max() / np.abs(G0[:, i]).max() for i in range(4))
        )
    scaled = np.array(errs) * np.array([1e3, 1e4, 1e5])
    np.testing.assert_allclose(scaled, scaled[-1], rtol=0.02)
    assert errs[-1] < 1e-4


@pytest.mark.parametrize("forcing", INFLOW_FORCINGS)
@pytest.mark.parametrize("deficiency", sorted(DEFICIENCIES))
def test_zero_frequency_hover_collective_is_unchanged(structure, forcing, deficiency):
    """In hover the collective at zero frequency is steady on every blade (k = 0 exactly): the
    lag states settle to Q and the thrust per theta_0 and eta_0 is the quasi-steady model's to
    1e-12 (measured 4e-14), with either deficiency and forcing.  The cyclic zero-frequency
    response is 1/rev on the blade (k = c / 2r) and does change (5-10 %)."""
    ref = build_model(structure.with_aerodynamics(inflow_forcing=forcing), FlightCondition(0.0))
    us = build_model(
        structure.with_aerodynamics(
            model="unsteady", deficiency=deficiency, inflow_forcing=forcing
        ),
        FlightCondition(0.0),
    )
    G0, G1 = ref.frequency_response([0.0])[0], us.frequency_response([0.0])[0]
    for j in (0, 3):  # theta_0, eta_0
        assert G1[0, j] == pytest.approx(G0[0, j], rel=1e-12)
    assert abs(G1[1, 4] / G0[1, 4] - 1) > 0.01  # C_M per eta_c


# -- stability -----------------------------------------------------------------------------------
@pytest.mark.parametrize("aero", OPTION_SETS, ids=OPTION_IDS)
@pytest.mark.parametrize("inflow", ["dynamic", "off"])
def test_every_option_keeps_the_lti_rotor_stable(structure, aero, inflow):
    """All eigenvalues of the LTI rotor in the left half plane, mu 0-0.4, every option set.

    Bound: -0.05 per rev (the quasi-steady model's least damped mode is at -0.27 to -0.33),
    or, for a lag pole slower than that, 0.9 x the slowest lag state's own decay rate
    2 b_min r_c / c (FIT4's b = 0.006 at the root cutout: 0.027 per rev on the model CH-47,
    whose least damped mode is then a wake mode at -0.031)."""
    st = structure.with_aerodynamics(aero)
    p = st.props
    bound = 0.05
    if aero.unsteady:
        slowest = 2 * min(DEFICIENCIES[aero.deficiency].b) * p.root_cutout / p.chord
        bound = min(bound, 0.9 * slowest)
    for mu in (0.0, 0.1, 0.2, 0.3, 0.4):
        model = build_model(st, FlightCondition(mu), inflow=inflow)
        assert np.max(model.eigenvalues().real) < -bound, mu


@pytest.mark.parametrize("mu", [0.0, 0.2, 0.4])
def test_disk_forcing_keeps_the_periodic_rotor_stable(structure, mu):
    """Floquet multipliers of the blade-by-blade rotor with the disk-moment forcing inside the
    unit circle, with margin: |multiplier| < 0.5, i.e. every mode damped by more than
    ln 2 / 2 pi = 0.11 per rev (measured: largest 0.13-0.22, against 0.06-0.09 with the
    hub-reaction forcing; the stronger cyclic inflow feedback lowers the least damping)."""
    disk = floquet_multipliers(
        structure.with_aerodynamics(inflow_forcing="disk-moments"), FlightCondition(mu)
    )
    assert np.abs(disk.multipliers).max() < 0.5


# -- the disk-moment forcing against Pitt-Peters' closed form ----------------------------------
def _disk_moments(st, model, x, u):
    """[C_T, C_M, C_L] of the disk loading of an MBC steady state by blade-element summation
    over the blades at 48 azimuths (the hover lift of the thesis's Eqs. 2.34-2.36), with
    tests/reference/momentum_inflow.blade_element_loads; independent of the Gamma matrices."""
    p = st.props
    nm, N = st.n_modes, p.blades
    a = x[: 3 * nm].reshape(3, nm)
    ad = x[3 * nm : 6 * nm].reshape(3, nm)
    lam = x[6 * nm : 6 * nm + 3]
    th, eta = u[:3], u[3:6]
    flap = p.servoflaps[0]
    lo, hi = p.root_cutout, p.tip_loss
    f1, f2 = flap.span[0], min(flap.span[1], hi)
    nodes = st.modes.stations
    breaks = np.unique(np.concatenate([[lo, hi, f1, f2], nodes[(nodes > lo) & (nodes < hi)]]))
    xg, wg = np.polynomial.legendre.leggauss(6)
    r = np.concatenate(
        [
            0.5 * (b - a_) * xg + 0.5 * (b + a_)
            for a_, b in zip(breaks[:-1], breaks[1:], strict=True)
        ]
    )
    w = np.concatenate([0.5 * (b - a_) * wg for a_, b in zip(breaks[:-1], breaks[1:], strict=True)])
    W, S, T = st.modes.evaluate(r)
    in_flap = (r > f1) & (r < f2)
    out = np.zeros(3)
    n_psi = 48
    for psi in 2 * math.pi * np.arange(n_psi) / n_psi:
        psq = psi + 2 * math.pi * np.arange(N) / N
        lift = np.zeros((N, r.size))
        for q, pq in enumerate(psq):
            c, s = math.cos(pq), math.sin(pq)
            aq = a[0] + a[1] * c + a[2] * s
            adq = ad[0] + (ad[1] + a[2]) * c + (ad[2] - a[1]) * s
            alpha = th[0] + th[1] * c + th[2] * s + T @ aq
            uP = lam[0] + r * (lam[1] * c + lam[2] * s) + W @ adq  # hover: u_T = r
            etq = eta[0] + eta[1] * c + eta[2] * s
            lift[q] = (
                st.sigma_a / N * 0.5 * (r**2 * alpha - r * uP + flap.lift * r**2 * etq * in_flap)
            )
        out += blade_element_loads(r, w, lift, psq, p.hinge_offset)[1]
    return out / n_psi


def test_hover_disk_forcing_gives_the_momentum_theory_cyclic_inflow(structure):
    """In hover with the disk-moment forcing the steady cyclic inflow per disk moment is
    Pitt-Peters' closed form, momentum theory's dlambda_c/dC_M = -1/lambda_i and
    dlambda_s/dC_L = 1/lambda_i (tests/reference/momentum_inflow.local_momentum_gains), with
    C_M, C_L the disk's aerodynamic moments of the steady blade loading summed blade by blade
    (1e-9 relative: quadrature of smooth mode shapes)."""
    st = structure.with_aerodynamics(inflow_forcing="disk-moments")
    model = build_model(st, FlightCondition(0.0))
    lam_i = model.inflow.lambda_i
    gains = local_momentum_gains(lam_i)
    assert gains[1, 1] == pytest.approx(-1 / lam_i, rel=1e-12)
    assert gains[2, 2] == pytest.approx(1 / lam_i, rel=1e-12)
    A, (B0, _, _), _, _ = model.angle_form()
    for j in (1, 2, 4, 5):  # theta_c, theta_s, eta_c, eta_s: steady cyclic inputs
        u = np.zeros(B0.shape[1])
        u[j] = math.radians(1.0)
        x = -np.linalg.solve(A, B0 @ u)
        loads = _disk_moments(st, model, x, u)
        lam = x[6 * st.n_modes : 6 * st.n_modes + 3]
        np.testing.assert_allclose(lam[1:], (gains @ loads)[1:], rtol=1e-9)
        assert lam[1] == pytest.approx(-loads[1] / lam_i, rel=1e-9)
        assert lam[2] == pytest.approx(loads[2] / lam_i, rel=1e-9)


# -- the periodic rotor's disk forcing ------------------------------------------------------------
def test_periodic_disk_forcing_equals_lti_in_hover(structure):
    """In hover the periodic rotor is the LTI model (tests/test_periodic.py); with the disk
    forcing too (1e-12 relative: the harmonic balance's round-off; measured 8e-15)."""
    st = structure.with_aerodynamics(inflow_forcing="disk-moments")
    T = periodic_tmatrix(st, FlightCondition(0.0))
    T_lti = lti_tmatrix(st, FlightCondition(0.0))
    assert np.linalg.norm(T - T_lti) < 1e-12 * np.linalg.norm(T_lti)
    T_hub = lti_tmatrix(structure, FlightCondition(0.0))
    assert np.linalg.norm(T_lti - T_hub) > 1e-3 * np.linalg.norm(T_hub)


@pytest.mark.parametrize("mu", [0.2, 0.4])
def test_periodic_disk_forcing_mbc_ansatz_is_the_lti_model(structure, mu):
    """The blade-by-blade equations with the disk forcing restricted to the MBC ansatz equal
    the LTI model with the disk forcing (the App. B procedure, 1e-10 per output row): the
    periodic rotor's disk brackets and mbc's disk Gammas are the same forcing."""
    st = structure.with_aerodynamics(inflow_forcing="disk-moments")
    fl = FlightCondition(mu)
    G = mbc_truncated_response(st, fl)
    G_lti = build_model(st, fl).frequency_response([st.props.blades])[0, :3, :]
    for i in range(3):
        assert np.abs(G[i] - G_lti[i]).max() < 1e-10 * np.abs(G_lti[i]).max()


def test_periodic_rotor_refuses_unsteady_aerodynamics_with_quasi_static_inflow(structure):
    """As build_model: the lag states cannot be closed with a quasi-static inflow."""
    with pytest.raises(RotorInputError, match="inflow 'dynamic' or 'off'"):
        periodic_rotor(
            structure.with_aerodynamics(model="unsteady"),
            FlightCondition(0.2),
            inflow="quasi-static",
        )


# -- options, files, errors ------------------------------------------------------------------
def test_refused_combinations(structure):
    with pytest.raises(RotorInputError, match="inflow 'dynamic' or 'off'"):
        build_model(structure.with_aerodynamics(model="unsteady"), inflow="quasi-static")
    # the quasi-static inflow takes the disk forcing (it closes the same C_aero algebraically)
    m = build_model(
        structure.with_aerodynamics(inflow_forcing="disk-moments"), inflow="quasi-static"
    )
    assert np.max(m.eigenvalues().real) < 0


@pytest.mark.parametrize(
    ("changes", "pattern"),
    [
        ({"model": "viscous"}, "model.*'quasi-steady', 'unsteady'"),
        ({"inflow_forcing": "hub"}, "inflow_forcing.*'hub-reactions', 'disk-moments'"),
        ({"deficiency": "sears"}, "deficiency.*'jones', 'fit4'"),
        ({"lift_deficiency": "yes"}, "lift_deficiency"),
        ({"colour": 1}, "unknown \\[aerodynamics\\] key 'colour'"),
    ],
)
def test_bad_options_name_the_key(structure, changes, pattern):
    with pytest.raises(RotorInputError, match=pattern):
        structure.with_aerodynamics(**changes)


def test_rotor_file_aerodynamics_table(tmp_path):
    """A rotor file's [aerodynamics] table reaches the model; it is written back (only the
    non-default keys) and read again; unknown keys name the file and the table."""
    props = load_rotor("ch47-model")
    changed = props.replace(aerodynamics=Aerodynamics(model="unsteady", deficiency="fit4"))
    text = rotor_file_text(changed)
    assert '[aerodynamics]\nmodel = "unsteady"\ndeficiency = "fit4"\n' in text
    assert "[aerodynamics]" not in rotor_file_text(props)
    path = tmp_path / "rotor.toml"
    path.write_text(text)
    again = load_rotor(path)
    assert again.aerodynamics == changed.aerodynamics
    model = build_model(again, FlightCondition(0.0), n_modes=5, n_elements=20)
    assert any(n.startswith("x4_") for n in model.state_names)  # FIT4: four lag poles
    path.write_text(text.replace('deficiency = "fit4"', 'deficiency = "fit4"\ncolour = 1'))
    with pytest.raises(RotorInputError, match=f"{path}.*colour.*aerodynamics"):
        load_rotor(path)
    path.write_text(text.replace('"fit4"', '"fit9"'))
    with pytest.raises(RotorInputError, match="deficiency.*'jones', 'fit4'"):
        load_rotor(path)


def test_options_are_declared_once():
    """The dataclass fields are the declared keys with the declared defaults."""
    default = Aerodynamics()
    assert [o.key for o in AERODYNAMICS_OPTIONS] == list(default.as_dict())
    for o in AERODYNAMICS_OPTIONS:
        assert getattr(default, o.key) == o.default


def test_flap_rate_terms_need_the_angle_form(structure):
    """The unsteady flap's rate and acceleration terms live in the angle form (B1, B2 flap
    columns): the thesis form (flap angle inputs) refuses with a clear error, and a plant built
    on the model (its actuators supply the flap rate) has the model's frequency response."""
    from hhc.core.plant import make_plant
    from hhc.errors import ModelError

    model = build_model(structure.with_aerodynamics(model="unsteady"), FlightCondition(0.2))
    with pytest.raises(ModelError, match="angle_form"):
        model.state_space()
    _, (_, B1, B2), _, _ = model.angle_form()
    assert np.abs(B1[:, 3:]).max() > 0 and np.abs(B2[:, 3:]).max() > 0
    plant = make_plant(model, actuators="servoflap")
    assert plant.is_stable()

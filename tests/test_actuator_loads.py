"""Actuator loads and power (hhc.models.actuator_loads): power balance of a harmonic load,
pitch-link force summation against the modal internal moment, the propeller moment of a rigid
blade, the flap's inertial and centrifugal hinge moment, SI units."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.integrate

from hhc.analysis.thrust import thrust_authority
from hhc.errors import RotorInputError
from hhc.models import FlightCondition, build_model, load_rotor, nondimensional, rotor_structure
from hhc.models.actuator_loads import (
    G0,
    FlapMass,
    actuator_authority,
    default_flap_mass,
    harmonic_power,
    harmonic_time_history,
    pitch_link_history,
    pitch_link_loads,
    pitch_link_moment,
    power_stats,
    servoflap_hinge_moment,
    servoflap_history,
    servoflap_loads,
)
from hhc.models.blade_motion import (
    BladeMotion,
    blade_harmonics,
    blade_response,
    blade_response_in_vacuo,
    combine_harmonics,
)
from hhc.models.fem import constrained_blade
from hhc.models.flap_aero import flap_section_aero
from hhc.models.properties import SpanTable

ROTORS = ("ch47-model", "h34")
INPUTS = ("theta_0", "eta_0")


@pytest.fixture(scope="module", params=ROTORS)
def model(request):
    return build_model(request.param)


@pytest.fixture(scope="module")
def structures():
    return {name: rotor_structure(name) for name in ROTORS}


def _free_dofs(name: str) -> int:
    return constrained_blade(nondimensional(load_rotor(name))).K.shape[0]


# -- power of a harmonic load ------------------------------------------------------------------
def _sampled(moment, angle, omega, n=20000):
    """Power statistics from the time histories on a fine grid over one period."""
    t = np.linspace(0.0, 2 * math.pi / omega, n, endpoint=False)
    m = harmonic_time_history(moment, omega, t)
    rate = harmonic_time_history(1j * omega * np.asarray(angle), omega, t)
    p = m * rate
    return p.mean(axis=-1), np.abs(p).mean(axis=-1), np.abs(p).max(axis=-1)


def test_power_of_harmonics_matches_the_time_history():
    """P = M(t) x_dot(t) sampled over a period: its mean is 1/2 w Im(M x*) to round-off (the
    uniform grid integrates a trigonometric polynomial of degree 2 exactly), its mean absolute
    value the closed form to the grid's 1e-7, its peak to the grid spacing (second order)."""
    rng = np.random.default_rng(19)
    M = rng.normal(size=6) + 1j * rng.normal(size=6)
    x = rng.normal(size=6) + 1j * rng.normal(size=6)
    w = 2 * math.pi * 3 * 22.0
    ps = harmonic_power(M, x, w)
    mean, mean_abs, peak = _sampled(M, x, w)
    np.testing.assert_allclose(ps.mean, mean, rtol=1e-9, atol=1e-9 * np.max(np.abs(mean)))
    np.testing.assert_allclose(ps.mean_abs, mean_abs, rtol=1e-6)
    np.testing.assert_allclose(ps.peak, peak, rtol=1e-6)


def test_a_damper_absorbs_and_a_spring_does_not():
    """M = c x_dot (a damper) takes 1/2 c w^2 |x|^2 on average; M = k x (a spring and an
    inertia, k - m w^2) takes none, and its mean absolute power is 2/pi of its peak."""
    x, w, c, k = 0.03 + 0.01j, 40.0, 2.5, 7.0
    damper = harmonic_power(1j * w * c * x, x, w)
    assert damper.mean == pytest.approx(0.5 * c * w**2 * abs(x) ** 2, rel=1e-14)
    spring = harmonic_power(k * x, x, w)
    assert abs(spring.mean) < 1e-15 * spring.peak
    assert spring.mean_abs == pytest.approx(2 / math.pi * spring.peak, rel=1e-14)


def test_servoflap_mean_power_equals_the_work_rate_of_the_hinge_moment(model):
    """In the model's steady N/rev response: mean actuator power = 1/2 omega Im(H eta*) of the
    harmonics, and equal to the time-averaged H(t) eta_dot(t), to 1e-9."""
    n = model.structure.props.blades
    loads = servoflap_loads(blade_response(model, "eta_0", [float(n)]))
    w = n * model.structure.props.omega
    H, eta = loads.hinge_moment[0], loads.eta[0]
    assert loads.power.mean[0] == pytest.approx(0.5 * w * np.imag(H * np.conj(eta)), rel=1e-12)
    mean, _, _ = _sampled(H, eta, w)
    assert loads.power.mean[0] == pytest.approx(mean, rel=1e-9)
    assert loads.flap_rate[0] == pytest.approx(1j * w * eta, rel=1e-14)
    np.testing.assert_allclose(
        loads.hinge_moment, loads.aerodynamic + loads.inertial + loads.centrifugal, rtol=1e-14
    )


@pytest.mark.parametrize("rotor", ROTORS)
def test_flap_without_air_or_damping_draws_no_mean_power(structures, rotor):
    """In vacuo the blade's modal equations are undamped: driven in phase (real amplitudes of
    root pitch and flap) nothing lags, and the flap actuator, with no aerodynamic hinge moment,
    does no net work.  The same flap with the air on does work (the test can fail)."""
    st = structures[rotor]
    n = float(st.props.blades)
    resp = blade_response_in_vacuo(st, [n], theta_r=0.01, eta=[0.02])
    loads = servoflap_loads(resp)
    assert np.all(loads.aerodynamic == 0)
    assert abs(loads.power.mean[0]) < 1e-12 * loads.power.peak[0]
    assert loads.power.peak[0] > 0
    in_air = servoflap_loads(blade_response(build_model(st), "eta_0", [n]))
    assert abs(in_air.power.mean[0]) > 1e-3 * in_air.power.peak[0]


def test_flap_propeller_moment_frequency(structures):
    """A flap on a blade at rest in vacuo, free about its hinge, oscillates at
    omega_n^2 = Omega^2 (1 + x_hp S_f / I_f) (the propeller moment is its only spring; 1/rev
    for a hinge on the pitch axis, as for a rigid blade pitching freely, Johnson, Helicopter
    Theory, Sec. 9.4): the actuator needs no moment there, and Omega^2 (I_f + x_hp S_f) eta
    per unit span statically."""
    st = structures["ch47-model"]
    props = st.props
    flap = props.servoflaps[0]
    mass = default_flap_mass(props, flap)
    c = props.chord * props.radius * 0.3048
    x_hp = (1 - flap.chord_fraction - 0.25) * c
    span = (flap.outer - flap.inner) * props.radius * 0.3048
    wn = math.sqrt(1 + x_hp * mass.static_moment / mass.inertia)
    at_rest = servoflap_loads(blade_response_in_vacuo(st, [0.0, wn], eta=[0.01]))
    static = props.omega**2 * (mass.inertia + x_hp * mass.static_moment) * 0.01 * span
    assert at_rest.hinge_moment[0] == pytest.approx(static, rel=1e-12)
    assert abs(at_rest.hinge_moment[1]) < 1e-12 * abs(static)


def test_default_flap_mass_is_a_uniform_plate():
    """A uniform plate of chord c_f hinged at its edge: S = m c_f / 2, I = m c_f^2 / 3, with
    the chord share of the blade's mean section mass over the flap span (H-34: uniform mass
    over 0.6-0.8 R)."""
    props = load_rotor("h34")
    flap = props.servoflaps[0]
    fm = default_flap_mass(props, flap)
    c_f = flap.chord_fraction * props.chord * props.radius * 0.3048
    tab = props.tables["mass"]
    r = np.linspace(flap.inner, flap.outer, 20001)
    mean_mass = (
        scipy.integrate.trapezoid(tab(r), r) / (flap.outer - flap.inner) * 14.593902937 / 0.3048
    )
    assert fm.mass == pytest.approx(flap.chord_fraction * mean_mass, rel=1e-8)
    assert fm.static_moment == pytest.approx(fm.mass * c_f / 2, rel=1e-14)
    assert fm.inertia == pytest.approx(fm.mass * c_f**2 / 3, rel=1e-14)
    half = default_flap_mass(props, flap, mass_fraction=0.1)
    assert half.mass == pytest.approx(0.5 * fm.mass, rel=1e-14)


def test_centrifugal_load_at_the_flap():
    """Omega^2 r / g: the H-34 at its file's rotor speed, flap 0.6-0.8 R: hundreds of g
    (thesis Sec. 1.2)."""
    m = build_model("h34")
    props = m.structure.props
    loads = servoflap_loads(blade_response(m, "eta_0", [4.0]))
    R = props.radius * 0.3048
    assert loads.centrifugal_g_mid == pytest.approx(props.omega**2 * 0.7 * R / G0, rel=1e-14)
    assert loads.centrifugal_g_outer == pytest.approx(props.omega**2 * 0.8 * R / G0, rel=1e-14)
    assert 100 < loads.centrifugal_g_mid < 1000


# -- pitch link --------------------------------------------------------------------------------
@pytest.mark.parametrize("inp", INPUTS)
@pytest.mark.parametrize("rotor", ROTORS)
def test_pitch_link_methods_agree_in_the_complete_modal_basis(rotor, inp):
    """With every finite-element mode kept, force summation and the modal internal moment
    (the root reaction of the modal displacement) are the same number: the finite element's
    own equilibrium, to round-off (1e-9)."""
    m = build_model(rotor_structure(rotor, n_modes=_free_dofs(rotor)))
    n = float(m.structure.props.blades)
    pl = pitch_link_loads(blade_response(m, inp, [0.0, 1.0, n]))
    # (a static root pitch loads no torsion: lift acts on the pitch axis; atol for that zero)
    scale = np.max(np.abs(pl.force_summation))
    np.testing.assert_allclose(pl.modal, pl.force_summation, rtol=1e-9, atol=1e-12 * scale)


@pytest.mark.parametrize("inp", INPUTS)
@pytest.mark.parametrize("rotor", ROTORS)
def test_pitch_link_methods_converge_as_modes_are_added(rotor, inp):
    """At N/rev the modal internal moment approaches the force summation as modes are added,
    within 1 % at 40 modes (measured 0.02-0.16 %).  At the default 9 modes the mode
    displacement method is still 1-13 % off (model CH-47, 3 torsion modes among 9: 8 % root
    pitch, 13 % servoflap; H-34: 6 %, 1 %): its root torque needs the twist gradient, which
    the truncated modes resolve slowly.  The force summation (mode acceleration) is already
    within 2 % of its complete-basis value at 9 modes (measured 1.4 % worst, model CH-47
    servoflap)."""
    complete = build_model(rotor_structure(rotor, n_modes=_free_dofs(rotor)))
    n = float(complete.structure.props.blades)
    exact = pitch_link_loads(blade_response(complete, inp, [n])).force_summation[0]
    errors = []
    for nm in (9, 20, 40):
        pl = pitch_link_loads(blade_response(build_model(rotor, n_modes=nm), inp, [n]))
        errors.append(abs(pl.modal[0] - pl.force_summation[0]) / abs(pl.force_summation[0]))
        if nm == 9:
            assert abs(pl.force_summation[0] - exact) < 0.02 * abs(exact)
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.01


@pytest.mark.parametrize("rotor", ROTORS)
def test_static_collective_in_vacuo_is_the_propeller_moment(structures, rotor):
    """Collective pitch theta_0 held statically in vacuo: the link holds the propeller moment
    of the rigid blade, Omega^2 theta_0 int_e^R (I_cg + m x_cg^2) dr, computed here from the
    rotor file's tables (Simpson on each table interval: exact for the cubic m x_cg^2)."""
    st = structures[rotor]
    props = st.props
    theta0 = math.radians(8.0)
    pl = pitch_link_loads(blade_response_in_vacuo(st, [0.0], theta_r=theta0))
    t = props.tables
    edges = np.unique(np.concatenate([t[k].stations for k in ("mass", "torsional_inertia",
                                                              "cg_offset")]))  # fmt: skip
    a, b = edges[:-1], edges[1:]
    r = np.stack([a, 0.5 * (a + b), b])

    def f(x):
        return t["torsional_inertia"](x) + t["mass"](x) * t["cg_offset"](x) ** 2

    integral = np.sum((b - a) / 6 * (f(r[0]) + 4 * f(r[1]) + f(r[2]))) * props.radius
    si = 14.593902937 * 0.3048**2  # slug ft^2 -> kg m^2
    closed = props.omega**2 * theta0 * integral * si
    assert pl.moment[0] == pytest.approx(closed, rel=1e-10)
    assert pl.force_summation[0] == 0 and pl.modal[0] == 0
    assert pl.power.mean[0] == 0


def test_pitch_power_is_the_link_torque_times_the_pitch_rate(model):
    n = float(model.structure.props.blades)
    pl = pitch_link_loads(blade_response(model, "theta_0", [n]))
    w = n * model.structure.props.omega
    mean, mean_abs, _ = _sampled(pl.moment[0], pl.theta_r[0], w)
    assert pl.power.mean[0] == pytest.approx(mean, rel=1e-9)
    assert pl.power.mean_abs[0] == pytest.approx(mean_abs, rel=1e-6)
    # a rigid link under a servoflap input does not move: it carries load but no power
    fl = pitch_link_loads(blade_response(model, "eta_0", [n]))
    assert abs(fl.moment[0]) > 0 and fl.power.peak[0] == 0


# -- units -------------------------------------------------------------------------------------
def _metric(props):
    """The same rotor written in m-kg-s (conversion factors of NIST SP 811)."""
    ft, slug, lbf = 0.3048, 14.593902937, 4.4482216152605
    factor = {
        "mass": slug / ft,
        "torsional_inertia": slug * ft,
        "EI": lbf * ft**2,
        "GJ": lbf * ft**2,
        "cg_offset": ft,
    }
    tables = {
        k: SpanTable(k, v.stations.copy(), v.values * factor[k]) for k, v in props.tables.items()
    }
    return dataclasses.replace(
        props,
        units="m-kg-s",
        radius=props.radius * ft,
        air_density=props.air_density * slug / ft**3,
        tables=tables,
    )


def test_loads_are_si_whatever_the_file_units():
    """The model CH-47 written in m-kg-s gives the same SI loads as its ft-slug-s file."""
    props = load_rotor("ch47-model")
    a = build_model(props)
    b = build_model(_metric(props))
    for inp in INPUTS:
        ra, rb = blade_response(a, inp, [3.0]), blade_response(b, inp, [3.0])
        np.testing.assert_allclose(
            servoflap_loads(rb).hinge_moment, servoflap_loads(ra).hinge_moment, rtol=1e-9
        )
        np.testing.assert_allclose(
            pitch_link_loads(rb).moment, pitch_link_loads(ra).moment, rtol=1e-9
        )


# -- authority ---------------------------------------------------------------------------------
def test_authority_loads_are_those_of_the_0p1g_amplitude(model):
    """The amplitudes are those of ``hhc authority`` (Delta C_T/sigma = 0.1 x nominal); the
    loads are the per-degree loads times them, the power the per-degree power times their
    square."""
    props = model.structure.props
    n = props.blades
    out = actuator_authority(model)
    ref = thrust_authority(model.structure, 0.0)
    assert out["servoflap_deg_for_0p1g"] == pytest.approx(ref.servoflap_deg_for_0p1g, rel=1e-9)
    assert out["root_pitch_deg_for_0p1g"] == pytest.approx(ref.root_pitch_deg_for_0p1g, rel=1e-9)
    per_deg = servoflap_loads(blade_response(model, "eta_0", [float(n)]))
    d = out["servoflap_deg_for_0p1g"]
    assert out["servoflap_hinge_moment_for_0p1g_Nm"] == pytest.approx(
        d * abs(per_deg.hinge_moment[0]), rel=1e-12
    )
    assert out["servoflap_power_for_0p1g_W"] == pytest.approx(
        d**2 * per_deg.power.mean_abs[0], rel=1e-12
    )
    pitch = pitch_link_loads(blade_response(model, "theta_0", [float(n)]))
    d = out["root_pitch_deg_for_0p1g"]
    assert out["root_pitch_moment_for_0p1g_Nm"] == pytest.approx(
        d * abs(pitch.moment[0]), rel=1e-12
    )
    assert out["root_pitch_power_for_0p1g_W"] == pytest.approx(
        d**2 * pitch.power.mean_abs[0], rel=1e-12
    )
    assert out["servoflap_centrifugal_g"] == per_deg.centrifugal_g_mid


# -- errors ------------------------------------------------------------------------------------
def test_forward_flight_is_refused():
    m = build_model("ch47-model", FlightCondition(mu=0.2))
    with pytest.raises(RotorInputError, match="hover"):
        blade_response(m, "eta_0", [3.0])


def test_quasi_static_inflow_is_refused():
    m = build_model("ch47-model", inflow="quasi-static")
    with pytest.raises(RotorInputError, match="inflow"):
        blade_response(m, "eta_0", [3.0])


@pytest.mark.parametrize(
    ("inp", "match"), [("eta_c", "collective"), ("theta_s", "collective"), ("CT", "angle input")]
)
def test_non_collective_input_is_refused(model, inp, match):
    with pytest.raises(RotorInputError, match=match):
        blade_response(model, inp, [3.0])
    if inp == "CT":
        with pytest.raises(RotorInputError, match=match):
            blade_harmonics(model, inp, 3.0)


def test_bad_frequency_and_flap_index_are_refused(model):
    with pytest.raises(RotorInputError, match="omega_per_rev"):
        blade_response(model, "eta_0", [-1.0])
    resp = blade_response(model, "eta_0", [3.0])
    with pytest.raises(RotorInputError, match="flap"):
        servoflap_loads(resp, 1)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mass": -1.0, "static_moment": 0.0, "inertia": 0.0}, "mass"),
        ({"mass": 1.0, "static_moment": 1.0, "inertia": 0.5}, "inertia"),
        ({"mass": 0.0, "static_moment": 0.1, "inertia": 0.1}, "massless"),
        ({"mass": float("inf"), "static_moment": 0.0, "inertia": 0.0}, "mass"),
    ],
)
def test_bad_flap_mass_is_refused(kwargs, match):
    with pytest.raises(RotorInputError, match=match):
        FlapMass(**kwargs)


def test_bad_mass_fraction_is_refused():
    props = load_rotor("h34")
    with pytest.raises(RotorInputError, match="mass_fraction"):
        default_flap_mass(props, props.servoflaps[0], mass_fraction=1.5)


# -- time histories and the section aerodynamics -----------------------------------------------
def _sampled_motion(response, psi):
    """The real time history Re(X exp(i omega psi)) of a one-frequency BladeResponse."""
    h = response.motion()
    e = np.exp(1j * response.omega[0] * psi)

    def hist(x):
        x = np.asarray(x)[0]
        return np.real(np.multiply.outer(e, x)) if x.ndim else np.real(x * e)

    return BladeMotion(
        structure=h.structure,
        flaps=h.flaps,
        **{
            name: hist(getattr(h, name))
            for name in (
                "modal",
                "modal_rate",
                "modal_acc",
                "theta_r",
                "theta_r_rate",
                "theta_r_acc",
                "eta",
                "eta_rate",
                "eta_acc",
                "inflow",
            )
        },  # fmt: skip
    )


def test_time_histories_reproduce_the_harmonic_loads(model):
    """The loads of the sampled motion are the sampled harmonic loads (the load operators are
    linear and real), and the sampled power's statistics are the closed forms."""
    n = model.structure.props.blades
    om = model.structure.props.omega
    resp = blade_response(model, "eta_0", [float(n)])
    psi = np.linspace(0.0, 2 * math.pi / n, 4000, endpoint=False)
    motion = _sampled_motion(resp, psi)
    sl = servoflap_loads(resp)
    h = servoflap_hinge_moment(motion)
    expect = harmonic_time_history(sl.hinge_moment[0], n, psi)
    np.testing.assert_allclose(h["total"], expect, atol=1e-12 * np.max(np.abs(expect)))
    pl = pitch_link_loads(resp)
    t = pitch_link_moment(motion)
    for key, amp in (("total", pl.moment), ("modal", pl.modal)):
        ref = harmonic_time_history(amp[0], n, psi)
        np.testing.assert_allclose(t[key], ref, atol=1e-12 * np.max(np.abs(ref)))
    p = power_stats(h["total"] * motion.eta_rate[:, 0] * om)
    assert p.mean == pytest.approx(sl.power.mean[0], rel=1e-9)
    assert p.mean_abs == pytest.approx(sl.power.mean_abs[0], rel=1e-6)
    assert p.peak == pytest.approx(sl.power.peak[0], rel=1e-5)


def _flap_only(st, eta, eta_rate=0.0, eta_acc=0.0, *, mu=0.0, azimuth=None):
    """A blade held still (no elastic motion, root pitch or inflow) with its flap moving."""
    k = 1
    nm = st.n_modes
    z = np.zeros(k, complex)
    return BladeMotion(
        structure=st,
        flaps=st.props.servoflaps,
        modal=np.zeros((k, nm), complex),
        modal_rate=np.zeros((k, nm), complex),
        modal_acc=np.zeros((k, nm), complex),
        theta_r=z,
        theta_r_rate=z,
        theta_r_acc=z,
        eta=np.full((k, 1), eta, complex),
        eta_rate=np.full((k, 1), eta_rate, complex),
        eta_acc=np.full((k, 1), eta_acc, complex),
        inflow=z,
        mu=mu,
        azimuth=azimuth,
    )


@pytest.mark.parametrize("rotor", ROTORS)
def test_aerodynamic_hinge_moment_of_a_flap_on_a_still_blade(structures, rotor):
    """A flap oscillating at omega on a blade held still: per unit span
    H_aero = 1/2 rho (Omega r R)^2 c^2 [c_h_eta + i omega cbar/(2 r) c_h_eta_dot
    - omega^2 (cbar/(2 r))^2 c_h_eta_ddot] eta, integrated here in closed form over
    r1 .. min(r2, B): int r^2, int r, int 1."""
    st = structures[rotor]
    props = st.props
    fl = props.servoflaps[0]
    w = float(props.blades)
    eta = 0.02
    h = servoflap_hinge_moment(_flap_only(st, eta, 1j * w * eta, -(w**2) * eta))
    aero = flap_section_aero(fl.chord_fraction)
    ft, slug = 0.3048, 14.593902937
    R, rho, cb = props.radius * ft, props.air_density * slug / ft**3, props.chord
    a, b = fl.inner, min(fl.outer, props.tip_loss)
    i2, i1, i0 = (b**3 - a**3) / 3, (b**2 - a**2) / 2, b - a
    ch = (
        aero.hinge_eta * i2
        + 1j * w * cb / 2 * aero.damping[2, 1] * i1
        - w**2 * (cb / 2) ** 2 * aero.inertia[2, 1] * i0
    )
    closed = 0.5 * rho * (props.omega * R) ** 2 * (cb * R) ** 2 * R * ch * eta
    assert -h["aerodynamic"][0] == pytest.approx(closed, rel=1e-12)


def test_forward_flight_section_speed(structures):
    """At psi = 90 deg the advancing blade's flap sees u_T = r + mu: the static aerodynamic
    hinge moment integrates (r + mu)^2 over the flap span."""
    st = structures["h34"]
    props = st.props
    fl = props.servoflaps[0]
    mu = 0.3
    hover = servoflap_hinge_moment(_flap_only(st, 0.01))["aerodynamic"][0]
    fwd = servoflap_hinge_moment(_flap_only(st, 0.01, mu=mu, azimuth=np.array([math.pi / 2])))
    a, b = fl.inner, min(fl.outer, props.tip_loss)
    ratio = ((b + mu) ** 3 - (a + mu) ** 3) / (b**3 - a**3)
    assert fwd["aerodynamic"][0] == pytest.approx(ratio * hover, rel=1e-12)


def test_forward_flight_motion_needs_the_azimuth(structures):
    with pytest.raises(RotorInputError, match="azimuth"):
        _flap_only(structures["h34"], 0.01, mu=0.2)


def test_inertial_hinge_moment_of_a_rigid_blade_flapping_and_pitching(structures):
    """The H-34 blade is rigid in flap (EI x 1e6) with its cg on the pitch axis: its rigid
    flap mode is w = (r - e)/(1 - e) (tip 1) with no twist.  Accelerating that mode by a_ddot
    and the root pitch by theta_ddot, the flap actuator must supply
    I_f theta_ddot + S_f (x_hp theta_ddot - w_ddot) per span, Omega^2 in each, integrated in
    closed form over the flap span (w linear in r)."""
    st = structures["h34"]
    props = st.props
    assert st.modes.kinds[0] == "rigid-flap"
    fl = props.servoflaps[0]
    nm = st.n_modes
    e = props.hinge_offset
    a_acc, th_acc = 0.3, 0.05
    z = np.zeros((1, nm))
    modal_acc = z.copy()
    modal_acc[0, 0] = a_acc
    motion = BladeMotion(
        structure=st,
        flaps=props.servoflaps,
        modal=z,
        modal_rate=z,
        modal_acc=modal_acc,
        theta_r=np.zeros(1),
        theta_r_rate=np.zeros(1),
        theta_r_acc=np.array([th_acc]),
        eta=np.zeros((1, 1)),
        eta_rate=np.zeros((1, 1)),
        eta_acc=np.zeros((1, 1)),
        inflow=np.zeros(1),
        aerodynamic=False,
    )
    h = servoflap_hinge_moment(motion)
    mass = default_flap_mass(props, fl)
    R = props.radius * 0.3048
    c = props.chord * R
    x_hp = (1 - fl.chord_fraction - 0.25) * c
    om2 = props.omega**2
    span = (fl.outer - fl.inner) * R
    w_mean = ((fl.outer + fl.inner) / 2 - e) / (1 - e)  # mean of the linear mode over the span
    expect = om2 * (
        (mass.inertia + x_hp * mass.static_moment) * th_acc * span
        - mass.static_moment * R * a_acc * w_mean * span
    )
    assert h["inertial"][0] == pytest.approx(expect, rel=1e-5)
    assert h["centrifugal"][0] == 0 and h["aerodynamic"][0] == 0


# -- cyclic inputs: the blade's rotating-frame harmonics ---------------------------------------
@pytest.fixture(scope="module", params=ROTORS)
def no_inflow(request):
    return build_model(request.param, inflow="off")


@pytest.mark.parametrize("kind", ["theta", "eta"])
def test_cyclic_input_is_collective_motion_at_the_side_frequencies(no_inflow, kind):
    """Without inflow every blade in hover is the same isolated blade, so a cyclic input
    x_c cos psi_q e^{i w psi} is, in the rotating frame, half an input at (w + 1)/rev and half
    at (w - 1)/rev: the MBC model's cyclic response (its Coriolis-like MBC terms included) must
    equal the blade's collective response at the side frequencies.  Sine inputs carry -i/2
    and +i/2, blade q the phases e^{+-2 pi i q / N}; a static cyclic (w = 0) is a 1/rev input."""
    m = no_inflow
    nb = m.structure.props.blades
    w = float(nb)
    col = blade_response(m, f"{kind}_0", [w + 1.0, w - 1.0, 1.0])
    for axis, factors in (("c", (0.5, 0.5)), ("s", (-0.5j, 0.5j))):
        for q in (0, 1):
            ph = np.exp(2j * np.pi * q / nb)
            comps = blade_harmonics(m, f"{kind}_{axis}", w, blade=q)
            assert [c.omega[0] for c in comps] == [w - 1.0, w + 1.0]
            up, down = comps[1], comps[0]
            scale = max(np.max(np.abs(col.modal[0])), 1e-300)
            np.testing.assert_allclose(
                up.modal[0], factors[0] * ph * col.modal[0], atol=1e-10 * scale
            )
            np.testing.assert_allclose(
                down.modal[0], factors[1] / ph * col.modal[1], atol=1e-10 * scale
            )
    static = blade_harmonics(m, f"{kind}_c", 0.0)
    assert len(static) == 1 and static[0].omega[0] == 1.0
    np.testing.assert_allclose(static[0].modal[0], col.modal[2], rtol=1e-9)


def test_blade_histories_rebuild_the_collective_coordinate(model):
    """In hover collective and cyclic coordinates decouple, so a cyclic input moves no
    collective coordinate: the N-blade mean of the blades' pitch-link moment histories (their
    collective part) vanishes, while each blade's is not zero.  For a collective input the
    history is the single harmonic of pitch_link_loads."""
    nb = model.structure.props.blades
    w = float(nb)
    psi = np.linspace(0.0, 2 * math.pi, 3601)
    per_blade = [
        pitch_link_history(blade_harmonics(model, "theta_c", w, blade=q), psi) for q in range(nb)
    ]
    mean = np.mean([h["moment"] for h in per_blade], axis=0)
    assert np.max(np.abs(mean)) < 1e-10 * np.max(np.abs(per_blade[0]["moment"]))
    one = pitch_link_history(blade_harmonics(model, "theta_0", w), psi)
    ref = harmonic_time_history(pitch_link_loads(blade_response(model, "theta_0", [w])).moment[0],
                                w, psi)  # fmt: skip
    np.testing.assert_allclose(one["moment"], ref, atol=1e-12 * np.max(np.abs(ref)))


def test_servoflap_history_power_of_a_cyclic_input(model):
    """Mean power over a revolution of the multi-harmonic blade history is the sum of the
    components' 1/2 nu Omega Im(H eta*) (distinct frequencies do no work on each other)."""
    nb = model.structure.props.blades
    comps = blade_harmonics(model, "eta_s", float(nb))
    psi = np.linspace(0.0, 2 * math.pi, 20000, endpoint=False)
    hist = servoflap_history(comps, psi)
    expect = sum(servoflap_loads(c).power.mean[0] for c in comps)
    stats = power_stats(hist["power"])
    assert stats.mean == pytest.approx(expect, rel=1e-9, abs=1e-12 * stats.peak)
    assert stats.peak > 0


def test_superposed_inputs_give_the_summed_histories(model):
    """A flap schedule x_Nc cos N psi + x_Ns sin N psi on the collective and both cyclics at
    once: the history of the combined harmonics is the sum of the single-input histories, and
    a sine input on the collective is its cosine input a quarter period (pi / 2N) later (the
    blade frame is time-invariant in hover for a collective input)."""
    nb = model.structure.props.blades
    w = float(nb)
    psi = np.linspace(0.0, 2 * math.pi, 721)
    u = {"eta_0": (0.5, -0.2), "eta_c": (0.3, 0.1), "eta_s": (-0.4, 0.25)}  # (x_Nc, x_Ns) deg
    groups = {name: blade_harmonics(model, name, w) for name in u}
    scaled = {
        name: tuple(c.scaled(xc - 1j * xs) for c in groups[name]) for name, (xc, xs) in u.items()
    }
    total = combine_harmonics(*scaled.values())
    assert len(total) == 3  # (N-1), N and (N+1)/rev
    got = servoflap_history(total, psi)["hinge_moment"]
    expect = sum(servoflap_history(g, psi)["hinge_moment"] for g in scaled.values())
    np.testing.assert_allclose(got, expect, atol=1e-12 * np.max(np.abs(expect)))
    g0 = groups["eta_0"]
    h_sin = servoflap_history(tuple(c.scaled(-1j) for c in g0), psi)["hinge_moment"]
    h_cos_later = servoflap_history(g0, psi - math.pi / (2 * w))["hinge_moment"]
    np.testing.assert_allclose(h_sin, h_cos_later, atol=1e-12 * np.max(np.abs(h_sin)))


@pytest.mark.parametrize("rotor", ROTORS)
def test_section_motion_is_the_modal_sum_at_the_stations(structures, rotor):
    """BladeMotion.section forms each entry when first read; every entry, in any reading
    order, is the direct modal sum at the stations (modes.evaluate: w = a W', theta = a T' +
    theta_r, u_T = r + mu sin psi, u_P = lambda + r lambda_r + w_dot + mu cos psi w', thesis
    Eqs. 2.25-2.27), to the bit, on a random forward-flight motion."""
    st = structures[rotor]
    rng = np.random.default_rng(5)
    k, nm, nf = 7, st.n_modes, len(st.props.servoflaps)

    def rnd(*shape):
        return rng.standard_normal((k, *shape))

    motion = BladeMotion(
        structure=st,
        flaps=st.props.servoflaps,
        modal=rnd(nm), modal_rate=rnd(nm), modal_acc=rnd(nm),
        theta_r=rnd(), theta_r_rate=rnd(), theta_r_acc=rnd(),
        eta=rnd(nf), eta_rate=rnd(nf), eta_acc=rnd(nf),
        inflow=rnd(), inflow_r=rnd(), mu=0.3, azimuth=rng.uniform(0, 2 * math.pi, k),
    )  # fmt: skip
    r = np.linspace(st.props.root_cutout, 1.0, 11)
    W, S, T = st.modes.evaluate(r)
    psi = motion.azimuth[:, None]
    w_rate = motion.modal_rate @ W.T
    slope = motion.modal @ S.T
    direct = {
        "w": motion.modal @ W.T,
        "w_rate": w_rate,
        "w_acc": motion.modal_acc @ W.T,
        "slope": slope,
        "theta": motion.modal @ T.T + motion.theta_r[:, None],
        "theta_rate": motion.modal_rate @ T.T + motion.theta_r_rate[:, None],
        "theta_acc": motion.modal_acc @ T.T + motion.theta_r_acc[:, None],
        "u_T": r[None, :] + 0.3 * np.sin(psi),
        "u_P": motion.inflow[:, None] + w_rate + motion.inflow_r[:, None] * r[None, :]
        + 0.3 * np.cos(psi) * slope,
    }  # fmt: skip
    for order in (list(direct), list(reversed(direct))):
        sec = motion.section(r)
        for name in order:
            np.testing.assert_array_equal(sec[name], direct[name])
        assert sorted(sec) == sorted(direct)
    with pytest.raises(KeyError):
        motion.section(r)["lift"]

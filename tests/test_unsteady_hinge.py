"""The unsteady servoflap hinge moment in the load functions (issue 22 item 1).

With ``[aerodynamics] model = "unsteady"`` the hinge moment of a harmonic blade motion is
Theodorsen's, circulatory (with the rotor's finite-state C(k)) and non-circulatory.  Checks:

* the quasi-steady hinge moment of hhc.models.actuator_loads is Theodorsen's with C = 1 (the
  ``"apparent-mass"`` section model of hhc.models.unsteady, thin airfoil) to round-off, for
  flap, pitch and downwash harmonics at 0-10/rev: the quasi-steady path is the section model's
  own C = 1 limit, and adding (C - 1) x circulatory is Theodorsen's whole hinge moment;
* the unsteady hinge moment against the section model (``section_model(...,
  model="unsteady", speed=U, semichord=b).motion_response(w)``) integrated over the flap span
  by an independent Gauss-Legendre rule, at k = 0.1, 0.3 and 1 at the flap's mid-span;
* the quasi-steady rotor unchanged to 1e-12 (the frequency is ignored), the unsteady one equal
  to the quasi-steady one as k -> 0 (C(0) = 1) and without the lift deficiency;
* ``hhc authority --aero unsteady`` prints the unsteady hover loads.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from hhc.analysis.thrust import thrust_authority
from hhc.cli import main
from hhc.core.plant import make_plant
from hhc.models import rotor_structure
from hhc.models.actuator_loads import (
    SI_SCALE,
    hinge_moment_map,
    servoflap_hinge_moment,
)
from hhc.models.blade_motion import blade_harmonics
from hhc.models.unsteady import DEFICIENCIES, SectionAirfoil, section_model

ROTORS = ("ch47-model", "h34")
COLUMNS = ("eta", "theta", "downwash")


@pytest.fixture(scope="module", params=ROTORS)
def rotor(request):
    """A rotor's hover model (quasi-steady), its flap and a template harmonic motion."""
    plant = make_plant(request.param, actuators="servoflap")
    model = plant.model
    motion = blade_harmonics(model, "eta_0", 3.0, blade=0)[0].motion()
    return model, motion


def _unit_motion(motion, column: str, w: float, structure=None):
    """A harmonic motion at w/rev of one unit input, the blade otherwise at rest: the flap
    (eta), the root pitch (theta, the section pitch at the flap) or a uniform inflow (the
    downwash lambda, no apparent mass)."""
    z = {k: np.zeros_like(getattr(motion, k)) for k in ("modal", "theta_r", "eta", "inflow")}
    one = {k: np.ones_like(v) for k, v in z.items()}
    d = dict(
        modal=z["modal"], modal_rate=z["modal"], modal_acc=z["modal"],
        theta_r=z["theta_r"], theta_r_rate=z["theta_r"], theta_r_acc=z["theta_r"],
        eta=z["eta"], eta_rate=z["eta"], eta_acc=z["eta"],
        inflow=z["inflow"], inflow_r=z["inflow"],
    )  # fmt: skip
    s, a = 1j * w, -(w**2)
    if column == "eta":
        d.update(eta=one["eta"], eta_rate=s * one["eta"], eta_acc=a * one["eta"])
    elif column == "theta":
        d.update(theta_r=one["theta_r"], theta_r_rate=s * one["theta_r"])
        d.update(theta_r_acc=a * one["theta_r"])
    else:
        d.update(inflow=one["inflow"])
    if structure is not None:
        d["structure"] = structure
    return dataclasses.replace(motion, **d)


def _section_reference(motion, column: str, w: float, kind: str, deficiency="jones"):
    """-int H dr of the thin-airfoil section model over the flap span clipped at B [N m], by
    a 40-point Gauss-Legendre rule of this test: Theodorsen's variables in radius units and
    psi time (U = r in hover, b = cbar / 2, rho = 1, loads per rho (Omega R)^2 R^2); plunge
    h = -w, so a downwash lambda is h' = -lambda."""
    st = motion.structure
    props = st.props
    fl = motion.flaps[0]
    s = SI_SCALE[props.units]
    R = props.radius * s["length"]
    rho = props.air_density * s["mass"] / s["length"] ** 3
    lo, hi = fl.inner, min(fl.outer, props.tip_loss)
    x, wq = np.polynomial.legendre.leggauss(40)
    r = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
    wq = 0.5 * (hi - lo) * wq
    af = SectionAirfoil(pitch_axis=-0.5, flap_chord_fraction=fl.chord_fraction)
    total = 0.0
    for ri, wi in zip(r, wq, strict=True):
        sec = section_model(
            af,
            model=kind,
            deficiency=DEFICIENCIES[deficiency],
            speed=float(ri),
            semichord=0.5 * props.chord,
        )
        if column == "downwash":
            h = sec.transfer([w])[0, 2, 1] * -1.0  # H per unit h', h' = -lambda
        else:
            h = sec.motion_response([w])[0, 2, {"theta": 1, "eta": 2}[column]]
        total += wi * fl.effectiveness ** (column == "eta") * h
    return -total * rho * (props.omega * R) ** 2 * R**2 * R


@pytest.mark.parametrize("w", [0.0, 1.0, 3.0, 10.0])
@pytest.mark.parametrize("column", COLUMNS)
def test_the_quasi_steady_hinge_moment_is_theodorsen_with_C_equal_1(rotor, column, w):
    """Round-off agreement (1e-12) with the apparent-mass section model (C = 1)."""
    _, motion = rotor
    got = servoflap_hinge_moment(_unit_motion(motion, column, w))["aerodynamic"][0]
    ref = _section_reference(motion, column, w, "apparent-mass")
    assert got == pytest.approx(ref, rel=1e-12, abs=1e-12 * abs(ref))


@pytest.mark.parametrize("k", [0.1, 0.3, 1.0])
@pytest.mark.parametrize("column", COLUMNS)
def test_the_unsteady_hinge_moment_is_the_section_model(rotor, column, k):
    """The unsteady rotor's hinge moment at the frequency that makes k = w b / U = 0.1, 0.3, 1
    at the flap's mid-span equals the section model's ``"unsteady"`` (Jones' C) over the span
    to 1e-10 (the same section expressions; two quadratures of a smooth integrand, 40 Gauss
    points of this test against the model's span quadrature); the circulatory lag moves it away from
    the quasi-steady value (>1 % at k = 0.3 and 1: the check is not vacuous)."""
    _, motion = rotor
    props = motion.structure.props
    fl = motion.flaps[0]
    mid = 0.5 * (fl.inner + min(fl.outer, props.tip_loss))
    w = k * mid / (0.5 * props.chord)
    st = motion.structure.with_aerodynamics(model="unsteady")
    m = _unit_motion(motion, column, w, structure=st)
    got = servoflap_hinge_moment(m, omega=w)["aerodynamic"][0]
    ref = _section_reference(motion, column, w, "unsteady")
    assert got == pytest.approx(ref, rel=1e-10)
    qs = servoflap_hinge_moment(_unit_motion(motion, column, w))["aerodynamic"][0]
    if k >= 0.3 and column != "eta":  # the flap's own hinge moment is mostly non-circulatory
        assert abs(got - qs) > 1e-2 * abs(qs)
    if column == "eta":
        assert abs(got - qs) > 1e-4 * abs(qs)


def test_the_unsteady_hinge_moment_limits(rotor):
    """C(0) = 1: at w -> 0 the unsteady hinge moment tends to the quasi-steady one (1e-5 at
    w = 1e-6/rev); without the lift deficiency (apparent mass) it is the quasi-steady one to
    round-off; a quasi-steady rotor ignores the frequency (bit for bit)."""
    _, motion = rotor
    st = motion.structure.with_aerodynamics(model="unsteady")
    am = motion.structure.with_aerodynamics(model="unsteady", lift_deficiency=False)
    for column in COLUMNS:
        qs = servoflap_hinge_moment(_unit_motion(motion, column, 3.0))["aerodynamic"][0]
        low_qs = servoflap_hinge_moment(_unit_motion(motion, column, 1e-6))["aerodynamic"][0]
        low = servoflap_hinge_moment(_unit_motion(motion, column, 1e-6, structure=st), omega=1e-6)[
            "aerodynamic"
        ][0]
        assert low == pytest.approx(low_qs, rel=1e-5)
        no_c = servoflap_hinge_moment(_unit_motion(motion, column, 3.0, structure=am), omega=3.0)
        assert no_c["aerodynamic"][0] == pytest.approx(qs, rel=1e-12)
        with_w = servoflap_hinge_moment(_unit_motion(motion, column, 3.0), omega=3.0)
        assert with_w["aerodynamic"][0] == qs


def test_the_quasi_steady_map_is_unchanged(rotor):
    """The quasi-steady hinge-moment map (which now passes each harmonic's frequency) equals
    the hinge moment of each blade harmonic without it, to 1e-12, for root pitch and flap."""
    model, _ = rotor
    n = model.structure.props.blades
    hm = hinge_moment_map(model, ("theta_0", "eta_0"))
    for i, name in enumerate(("theta_0", "eta_0")):
        (comp,) = blade_harmonics(model, name, float(n), blade=0)
        h = servoflap_hinge_moment(comp.motion())["total"][0]
        f = list(hm.frequencies).index(float(comp.omega[0]))
        assert hm.coefficients[0, f, 2 * i] == pytest.approx(h, rel=1e-12)


def test_authority_prints_unsteady_hover_loads(capsys):
    """``hhc authority --aero unsteady --json``: the servoflap hinge moment for 0.1 g is the
    unsteady rotor's (thrust_authority of the unsteady structure) and differs from the
    quasi-steady rotor's, whose value is unchanged."""
    assert main(["authority", "--rotor", "h34", "--mu", "0", "--aero", "unsteady", "--json"]) == 0
    us = json.loads(capsys.readouterr().out)
    assert main(["authority", "--rotor", "h34", "--mu", "0", "--json"]) == 0
    qs = json.loads(capsys.readouterr().out)
    key = "servoflap_hinge_moment_for_0p1g_Nm"
    st = rotor_structure("h34").with_aerodynamics(model="unsteady")
    ref = thrust_authority(st, 0.0).as_dict()[key]
    assert us[key] == pytest.approx(ref, rel=1e-12)
    assert abs(us[key] - qs[key]) > 0.05 * qs[key]

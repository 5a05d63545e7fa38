"""The built-in rotors against the thesis targets (../shared/reference/model-targets.md, thesis
Table 3.1 and Sec. 3 text), and their stability.

Targets are the thesis's numbers, not the model's: model CH-47 elastic flap 2.4, 4.7, 7.9/rev and
first torsion 4.5/rev (3 %: the thesis quotes two significant figures, 'near'), first elastic
flap node near 0.75 R (0.03), Lock number 10.10 and solidity 0.0849 (0.5 %: Table 3.1 prints
four digits); H-34 first torsion 7.65/rev (1 %), Lock number 8.11, solidity 0.0621 (0.5 %),
rigid flapping.  Lock number and solidity are recomputed here from the file's data (rho a c R^4 /
int_e^R m r^2 dr by exact integration of the piecewise-linear mass; N c / (pi R)).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hhc.models import BUILTIN_ROTORS, FlightCondition, build_model, load_rotor, rotor_structure

TARGETS = {
    "ch47-model": {
        "lock": 10.10,
        "solidity": 0.0849,
        "blades": 3,
        "torsion": 4.50,
        "torsion_tol": 0.03,
        "elastic_flap": (2.4, 4.7, 7.9),
        "node": 0.75,
    },
    # the same rotor refitted with the complete torsion equation: the same thesis targets
    "ch47-model-complete": {
        "lock": 10.10,
        "solidity": 0.0849,
        "blades": 3,
        "torsion": 4.50,
        "torsion_tol": 0.03,
        "elastic_flap": (2.4, 4.7, 7.9),
        "node": 0.75,
    },
    "h34": {
        "lock": 8.11,
        "solidity": 0.0621,
        "blades": 4,
        "torsion": 7.65,
        "torsion_tol": 0.01,
        "elastic_flap": (),
        "node": None,
    },
}
ROTORS = sorted(BUILTIN_ROTORS)
GX, GW = np.polynomial.legendre.leggauss(20)


@pytest.fixture(scope="module", params=ROTORS, ids=ROTORS)
def rotor(request):
    name = request.param
    props = load_rotor(name)
    return name, props, rotor_structure(props, n_modes=9, n_elements=40)


def test_every_builtin_has_targets():
    assert set(TARGETS) == set(BUILTIN_ROTORS)


def piecewise_integral(tab, f, a, b):
    """int_a^b tab(r) f(r) dr for a piecewise-linear table, Gauss per interval (exact for
    polynomial f of degree < 39)."""
    pts = np.unique(np.concatenate([[a, b], tab.stations]))
    pts = pts[(pts >= a) & (pts <= b)]
    total = 0.0
    for lo, hi in zip(pts[:-1], pts[1:], strict=True):
        r = lo + (hi - lo) * 0.5 * (GX + 1)
        total += np.sum(0.5 * (hi - lo) * GW * np.interp(r, tab.stations, tab.values) * f(r))
    return total


def test_lock_number_and_solidity(rotor):
    """gamma = rho a c R^4 / I_b with I_b = int_e^R m r^2 dr (App. A.2, the model's definition),
    within 0.5 % of Table 3.1 (measured 10.1000 and 8.1102); sigma = N c / (pi R) within 0.5 %
    (measured 0.08489, 0.06215); the model's own properties agree with the recomputation (1e-12)."""
    name, p, _ = rotor
    t = TARGETS[name]
    R = p.radius
    mass = p.tables["mass"]
    Ib = piecewise_integral(mass, lambda r: (r * R) ** 2, p.hinge_offset, 1.0) * R
    gamma = p.air_density * p.lift_slope * p.chord * R * R**4 / Ib
    sigma = p.blades * p.chord / math.pi
    assert p.blades == t["blades"]
    assert abs(gamma / t["lock"] - 1) < 5e-3, gamma
    assert abs(sigma / t["solidity"] - 1) < 5e-3, sigma
    assert abs(p.lock_number / gamma - 1) < 1e-12
    assert abs(p.solidity / sigma - 1) < 1e-12


def test_first_torsion_frequency(rotor):
    """First torsion mode (rigid pitch link): CH-47 4.50/rev within 3 % (measured 4.49997), H-34
    7.65/rev within 1 % (measured 7.6501)."""
    name, _, st = rotor
    t = TARGETS[name]
    md = st.modes
    tors = md.frequencies[[k == "torsion" for k in md.kinds]]
    assert abs(tors[0] / t["torsion"] - 1) < t["torsion_tol"], tors[0]


def test_elastic_flap_frequencies_and_node(rotor):
    """Model CH-47: the first three elastic flap modes at 2.4, 4.7, 7.9/rev within 3 % (measured
    2.4381, 4.7333, 7.8225) and the node of the first elastic mode within 0.03 of 0.75 R
    (measured 0.736).  H-34 ('rigid flapping', EI x 1e6): no elastic flap mode among the nine
    lowest modes (they are the rigid flap and torsion), i.e. the first elastic flap lies above
    the ninth torsion mode (~105/rev)."""
    name, _, st = rotor
    t = TARGETS[name]
    md = st.modes
    assert md.kinds[0] == "rigid-flap"
    elastic = [k for k, kind in enumerate(md.kinds) if kind == "flap"]
    if not t["elastic_flap"]:
        assert elastic == []
        return
    freqs = md.frequencies[elastic][: len(t["elastic_flap"])]
    np.testing.assert_allclose(freqs, t["elastic_flap"], rtol=0.03)
    first = md.nodes_r[elastic[0]]
    assert first.size == 1
    assert abs(first[0] - t["node"]) < 0.03, first


def test_h34_rigid_flap_equals_rigid_blade_value():
    """H-34 is meant to flap rigidly: its first mode must equal the rigid-blade frequency of its
    own mass table, nu^2 = int m r (r - e) / int m (r - e)^2 (Rayleigh quotient of w = r - e),
    within 5e-5 (measured 1.027976 vs 1.027968, 7.6e-6: EI 3.2e4 leaves an elastic deficit of
    ~1e-10, the rest is round-off).  The original eigh(K, M) solve gave 1.0285 or 1.0223
    depending on n_modes (errors 5e-4 to 6e-3), which this test catches."""
    p = load_rotor("h34")
    e = p.hinge_offset
    mass = p.tables["mass"]
    num = piecewise_integral(mass, lambda r: r * (r - e), e, 1.0)
    den = piecewise_integral(mass, lambda r: (r - e) ** 2, e, 1.0)
    rigid = math.sqrt(num / den)
    for n_modes in (2, 9):
        nu = rotor_structure(p, n_modes=n_modes, n_elements=40).modes.frequencies[0]
        assert abs(nu / rigid - 1) < 5e-5, (n_modes, nu, rigid)


@pytest.mark.parametrize("mu", [0.0, 0.2, 0.4])
@pytest.mark.parametrize("inflow", ["dynamic", "quasi-static", "off"])
def test_stable(rotor, mu, inflow):
    """All eigenvalues of the closed-inflow-loop model (root-pitch double integrator excluded) in
    the open left half plane, hover and edgewise flight mu = 0.2, 0.4 (measured max real part
    -0.31 CH-47, -0.38 H-34, dynamic inflow).  Margin 1e-3 so that a marginal mode (e.g. an
    undamped torsion mode) fails."""
    _, _, st = rotor
    ev = build_model(st, FlightCondition(mu=mu), inflow=inflow).eigenvalues()
    assert np.all(np.isfinite(ev))
    assert ev.real.max() < -1e-3, ev[np.argmax(ev.real)]

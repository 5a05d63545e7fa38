"""The periodic rotor's flap-independent part, assembled once per rotor, flight condition and
inflow model (:func:`hhc.models.periodic._with_flaps`), against the direct assembly of every
term with the flaps (:func:`hhc.models.periodic._assemble`): the same matrices to the bit."""

from __future__ import annotations

import numpy as np
import pytest

from hhc.models import FlightCondition, rotor_structure
from hhc.models.periodic import _assemble, flap_properties, periodic_rotor


def _direct(st, flight, flaps, inflow):
    props = st.props
    mf = st.model_flaps(flaps)
    fprops = props if flaps is None else flap_properties(props, [s for s, _ in mf])
    return _assemble(st, flight, [fi for _, fi in mf], fprops, inflow, None)


def _same_poly(a, b, what):
    assert a.shape == b.shape, what
    assert sorted(a.terms) == sorted(b.terms), what
    for j in a.terms:
        assert np.array_equal(a.terms[j], b.terms[j]), f"{what}[{j}]"


@pytest.mark.parametrize("inflow", ["dynamic", "quasi-static", "off"])
@pytest.mark.parametrize(
    "flaps", [None, [(0.6, 0.8)], [(0.35, 0.55), (0.7, 0.9)]], ids=["file", "one", "two"]
)
@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_shared_rotor_part_equals_the_direct_assembly(mu, flaps, inflow):
    st = rotor_structure("ch47-model")
    fl = FlightCondition(mu=mu)
    fast, ref = periodic_rotor(st, fl, flaps=flaps, inflow=inflow), _direct(st, fl, flaps, inflow)
    for name in ("n_blades", "n_modes", "n_flaps", "mu", "input_names", "inflow_model", "n_lag"):
        assert getattr(fast, name) == getattr(ref, name), name
    for name in ("P", "Q", "O", "V"):
        for d, (a, b) in enumerate(zip(getattr(fast, name), getattr(ref, name), strict=True)):
            _same_poly(a, b, f"{name}[{d}]")
    _same_poly(fast.Mw, ref.Mw, "Mw")
    # a second rotor of the same flight condition gets its own copies of the shared part
    again = periodic_rotor(st, fl, flaps=flaps, inflow=inflow)
    assert again.P[0].terms[0] is not fast.P[0].terms[0]
    np.testing.assert_array_equal(again.P[0].terms[0], fast.P[0].terms[0])


@pytest.mark.parametrize("changes", [{"model": "unsteady"}, {"inflow_forcing": "disk-moments"}])
def test_the_other_aerodynamics_take_the_direct_path(changes):
    """The unsteady model's lag states and the disk-moment forcing depend on the flaps'
    stations: assembled whole, as before."""
    st = rotor_structure("ch47-model").with_aerodynamics(**changes)
    fl = FlightCondition(mu=0.2)
    fast, ref = periodic_rotor(st, fl, flaps=[(0.6, 0.8)]), _direct(st, fl, [(0.6, 0.8)], "dynamic")
    for name in ("P", "Q", "O", "V"):
        for d, (a, b) in enumerate(zip(getattr(fast, name), getattr(ref, name), strict=True)):
            _same_poly(a, b, f"{name}[{d}]")

"""build_model's flap-independent terms, kept per rotor structure and advance ratio
(:func:`hhc.models.statespace._blade_terms`): a model built after others of the same rotor
and flight condition equals the one built from scratch, to the bit."""

from __future__ import annotations

import numpy as np
import pytest

from hhc.models import FlightCondition, build_model, rotor_structure, statespace


def _fresh(st, flight, **kw):
    statespace._BLADE_TERMS._items.clear()
    return build_model(st, flight, **kw)


AEROS = {
    "thesis": {},
    "unsteady": {"model": "unsteady"},
    "disk": {"inflow_forcing": "disk-moments"},
}
# every combination build_model accepts (the unsteady lag states need a dynamic or no inflow)
CASES = [
    (a, i)
    for a in AEROS
    for i in ("dynamic", "quasi-static", "off")
    if not (a == "unsteady" and i == "quasi-static")
]


@pytest.mark.parametrize(("aero", "inflow"), CASES, ids=[f"{a}-{i}" for a, i in CASES])
def test_shared_blade_terms_equal_a_fresh_build(aero, inflow):
    aero = AEROS[aero]
    st = rotor_structure("ch47-model").with_aerodynamics(**aero)
    fl = FlightCondition(mu=0.25)
    spans = [[(0.6, 0.8)], [(0.4, 0.55), (0.7, 0.9)], None]
    for s in spans:  # the memo filled by the other spans first
        build_model(st, fl, flaps=s, inflow=inflow)
    shared = [build_model(st, fl, flaps=s, inflow=inflow) for s in spans]
    assert statespace._BLADE_TERMS._items  # the terms were kept
    for s, m in zip(spans, shared, strict=True):
        ref = _fresh(st, fl, flaps=s, inflow=inflow)
        for name in ("A", "B", "C", "D"):
            assert np.array_equal(getattr(m, name), getattr(ref, name)), name
        assert m.parts.keys() == ref.parts.keys()
        for k in m.parts:
            assert np.array_equal(m.parts[k], ref.parts[k]), k


def test_another_advance_ratio_is_not_shared():
    st = rotor_structure("ch47-model")
    a = build_model(st, FlightCondition(mu=0.1))
    b = build_model(st, FlightCondition(mu=0.3))
    ref = _fresh(st, FlightCondition(mu=0.3))
    assert not np.array_equal(a.A, b.A)
    assert np.array_equal(b.A, ref.A)

"""The trusted copy of :meth:`RotorProperties.with_servoflaps` (only the flap checks rerun)
against the full validation of ``dataclasses.replace``: the same rotor, field by field, and
the same first error for every hostile span."""

from __future__ import annotations

import dataclasses
import math

import pytest

from hhc.errors import RotorInputError
from hhc.models import BUILTIN_ROTORS, load_rotor
from hhc.models.properties import RotorProperties

SPANS = [
    [(0.6, 0.8)],
    [(0.35, 0.55)],
    [(0.45, 0.6), (0.7, 0.9)],
    [(0.8, 0.99)],
]
HOSTILE = {
    "inboard of the root cutout": [(0.05, 0.3)],
    "past the tip": [(0.9, 1.1)],
    "outboard of B": [(0.985, 1.0)],
    "half past B": [(0.96, 1.0)],
    "overlap": [(0.5, 0.7), (0.6, 0.8)],
    "reversed": [(0.8, 0.6)],
    "nan": [(math.nan, 0.8)],
    "inf": [(0.6, math.inf)],
}


def _full(props: RotorProperties, spans) -> RotorProperties:
    """The direct path: every check of ``__post_init__`` on the copy."""
    proto = props.servoflaps[0]
    flaps = tuple(dataclasses.replace(proto, inner=float(a), outer=float(b)) for a, b in spans)
    return dataclasses.replace(props, servoflaps=flaps)


def _same(a: RotorProperties, b: RotorProperties) -> None:
    for f in dataclasses.fields(RotorProperties):
        x, y = getattr(a, f.name), getattr(b, f.name)
        assert x is y or x == y, f.name


@pytest.mark.parametrize("rotor", list(BUILTIN_ROTORS))
@pytest.mark.parametrize("spans", SPANS, ids=str)
def test_trusted_copy_equals_the_validated_one(rotor, spans):
    props = load_rotor(rotor)
    fast = props.with_servoflaps(spans)
    _same(fast, _full(props, spans))
    assert type(fast) is RotorProperties
    assert fast.implausibilities() == _full(props, spans).implausibilities()
    # a copy of a copy is a copy of the original
    _same(fast.with_servoflaps(SPANS[0]), _full(props, SPANS[0]))


def _outcome(f, props, spans):
    try:
        return f(props, spans)
    except RotorInputError as exc:
        return f"{type(exc).__name__}: {exc}"


@pytest.mark.parametrize("rotor", list(BUILTIN_ROTORS))
@pytest.mark.parametrize("spans", list(HOSTILE.values()), ids=list(HOSTILE))
def test_hostile_spans_get_the_full_paths_error(rotor, spans):
    props = load_rotor(rotor)
    full = _outcome(_full, props, spans)
    fast = _outcome(RotorProperties.with_servoflaps, props, spans)
    if isinstance(full, str):
        assert fast == full
    else:  # a span one rotor accepts (h34's tip loss is at the tip)
        _same(fast, full)
    if rotor == "ch47-model":  # B = 0.979: every hostile span is refused there
        assert isinstance(full, str)


def test_allow_implausible_is_carried_over():
    """A flap half outboard of B is refused unless the rotor allows implausible values, on
    both paths."""
    props = load_rotor("ch47-model").replace(allow_implausible=True)
    spans = HOSTILE["half past B"]
    _same(props.with_servoflaps(spans), _full(props, spans))


def test_a_subclass_takes_the_full_path():
    @dataclasses.dataclass(frozen=True)
    class Checked(RotorProperties):
        def __post_init__(self) -> None:
            super().__post_init__()
            if self.servoflaps and self.servoflaps[0].inner < 0.5:
                raise RotorInputError("servoflap inner edge: this subclass wants r/R >= 0.5")

    base = load_rotor("ch47-model")
    sub = Checked(**{f.name: getattr(base, f.name) for f in dataclasses.fields(base)})
    with pytest.raises(RotorInputError, match="subclass"):
        sub.with_servoflaps([(0.4, 0.6)])
    assert type(sub.with_servoflaps([(0.6, 0.8)])) is Checked

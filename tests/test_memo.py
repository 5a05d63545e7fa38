"""``hhc._memo.ObjectMemo``: the one per-object memo behind the intersample actuator blocks,
the actuator-load maps and the sample-azimuth matrices."""

from __future__ import annotations

import gc

import numpy as np

from hhc._memo import AzimuthMemo, ObjectMemo


class _Owner:
    pass


def test_kept_while_the_owner_lives_and_dropped_with_it():
    memo = ObjectMemo(None)
    calls = []
    a = _Owner()
    assert memo.get(a, "k", lambda: calls.append(1) or "x") == "x"
    assert memo.get(a, "k", lambda: calls.append(1) or "y") == "x"  # kept
    assert memo.get(a, "other", lambda: "z") == "z"  # per key
    assert len(calls) == 1 and len(memo._items) == 2
    del a
    gc.collect()
    assert memo._items == {}  # the owner's entries went with it


def test_least_recently_used_dropped_first_and_unreferable_owners_not_kept():
    memo = ObjectMemo(2)
    owners = [_Owner() for _ in range(3)]
    for i, o in enumerate(owners[:2]):
        memo.get(o, None, lambda i=i: i)
    memo.get(owners[0], None, lambda: "recomputed")  # a hit: owners[0] most recent
    memo.get(owners[2], None, lambda: 2)  # drops owners[1]
    assert memo.get(owners[0], None, lambda: "recomputed") == 0
    assert memo.get(owners[1], None, lambda: "recomputed") == "recomputed"
    assert memo.get(3, None, lambda: "int") == "int"  # an int is not weakly referable
    assert all(k[0] != id(3) for k in memo._items)


def test_azimuth_memo_returns_read_only_arrays_by_value_of_the_azimuths():
    from dataclasses import dataclass

    @dataclass
    class Value:
        A: np.ndarray

    memo = AzimuthMemo(4)
    o = _Owner()
    psi = np.linspace(0.0, 1.0, 5)
    v = memo.get(o, psi, lambda: Value(np.ones(3)))
    assert not v.A.flags.writeable
    assert memo.get(o, psi.copy(), lambda: Value(np.zeros(3))) is v  # equal azimuths
    assert memo.get(o, psi + 0.5, lambda: Value(np.zeros(3))) is not v

"""The commands' results are the stored ones (``tests/reference/golden.py``): a restructuring
changes no number beyond round-off.

The stored summaries were taken from the release before the "one home per concept" restructuring
(every example scenario, ``hhc compare``, ``hhc margins``, a 4-case sweep, ``authority``,
``lti-error``, ``modes`` and ``bode``), with the library versions stored beside them.

Tolerance, with those versions: 1e-12 relative plus 1e-14 absolute, round-off of a reordered
floating-point sum over a 60-revolution simulation, far below any physical change.  With other
versions (``make test-min``'s numpy 1.26 / scipy 1.11 and their LAPACK) the same code differs by
up to 5e-7 relative (measured: the H-34's hover servoflap degrees per 0.1 g, 16.759241 against
16.759237, from its blade eigenproblem with cond(K) ~ 1e14); there the test holds 1e-5 relative,
20 x that, still far below any change of the physics or of a controller.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.reference import golden


@pytest.fixture(scope="module")
def now(tmp_path_factory):
    """Every command run in a fresh interpreter, so that each builds its own plants inside the
    toolbox's one-thread BLAS limit: in one process the caches hold plants other tests built,
    which a plain ``pytest`` (no OMP_NUM_THREADS=1, unlike ``make test``) builds with threaded
    BLAS, whose round-off moved three results by 3e-14, beyond the 1e-14 absolute tolerance."""
    out = tmp_path_factory.mktemp("golden") / "now.json"
    code = (
        "import json, sys; from tests.reference import golden; "
        "open(sys.argv[1], 'w').write(json.dumps(golden.current()))"
    )
    subprocess.run([sys.executable, "-c", code, str(out)], cwd=golden.ROOT, check=True)
    return json.loads(out.read_text())


STORED = json.loads(golden.STORE.read_text())
STORED_ENVIRONMENT = STORED.pop(golden.ENVIRONMENT)
SAME_ENVIRONMENT = golden.environment() == STORED_ENVIRONMENT
RTOL, ATOL = (1e-12, 1e-14) if SAME_ENVIRONMENT else (1e-5, 1e-12)


def added_columns_allowed(new, old):
    """A sweep's ``columns`` list may gain names, as its rows gain fields (issue 19 added the
    actuator loads): the stored columns must still be there in their order."""
    if isinstance(new, dict) and isinstance(old, dict) and isinstance(old.get("columns"), list):
        return {**new, "columns": [c for c in new.get("columns", []) if c in old["columns"]]}
    return new


@pytest.mark.parametrize("name", sorted(STORED))
def test_result_unchanged(now, name):
    assert name in now
    new = added_columns_allowed(now[name], STORED[name])
    diffs = golden.differences(new, STORED[name], rtol=RTOL, atol=ATOL)
    assert not diffs, "\n".join(diffs[:20])


def test_differences_detects_a_change():
    old = {"a": 1.0, "b": [1.0, 2.0], "c": "x"}
    assert golden.differences(old, old) == []
    assert golden.differences({"a": 1.0 + 1e-9, "b": [1.0, 2.0], "c": "x"}, old)
    assert golden.differences({"a": 1.0, "b": [1.0], "c": "x"}, old)
    assert golden.differences({"a": 1.0, "b": [1.0, 2.0], "c": "y"}, old)
    assert golden.differences({"b": [1.0, 2.0], "c": "x"}, old)
    # a sweep may gain columns, not lose or reorder them
    old = {"columns": ["a", "b"]}
    assert not golden.differences(added_columns_allowed({"columns": ["a", "x", "b"]}, old), old)
    assert golden.differences(added_columns_allowed({"columns": ["b", "a"]}, old), old)
    assert golden.differences(added_columns_allowed({"columns": ["a"]}, old), old)

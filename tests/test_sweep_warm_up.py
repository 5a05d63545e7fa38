"""A sweep worker's preparation imports what its cases import on their first update.

A worker that imports cvxpy inside its first allocation case pays ~1-2 s there, inside the
timed sweep (seen on a dask cluster, where a worker the preparing sweep did not reach imported
cvxpy in the next sweep's first chunk).  The preparation is checked in a fresh interpreter:
the test process has long imported everything.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from hhc.studies.executors import warm_spec
from hhc.studies.scenario import default_study


@pytest.mark.parametrize("name", ["allocation", "hhc-clipped"])
def test_warm_spec_names_the_solver_stack(name):
    spec = warm_spec([default_study().with_values({"controller.name": name})])
    assert {"cvxpy", "clarabel"} <= set(spec.modules)


def test_warm_up_imports_cvxpy_in_a_fresh_process():
    code = (
        "import sys\n"
        "from hhc.studies.executors import _warm_up, warm_spec\n"
        "from hhc.studies.scenario import default_study\n"
        "sc = default_study().with_values({'controller.name': 'allocation'})\n"
        "assert 'cvxpy' not in sys.modules\n"
        "_warm_up(warm_spec([sc]))\n"
        "print('cvxpy' in sys.modules)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert out.stdout.strip() == "True"

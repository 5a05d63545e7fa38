"""BLAS threads: the toolbox's entry points run on one BLAS thread unless the caller chose
(``hhc/_threads.py``).  Checked through threadpoolctl's own report of the pools."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy  # noqa: F401  (its BLAS loaded, to be seen by threadpoolctl)
import pytest
import scipy.linalg  # noqa: F401
from threadpoolctl import threadpool_info, threadpool_limits

from hhc import _threads
from hhc.errors import InputError

CORES = _threads._cores()


def blas_threads_now() -> int:
    return max(d["num_threads"] for d in threadpool_info() if d["user_api"] == "blas")


@pytest.fixture
def clean_env(monkeypatch):
    """No thread variable set, as in a plain shell (make test sets them)."""
    for name in (*_threads.THREAD_VARIABLES, _threads.OVERRIDE):
        monkeypatch.delenv(name, raising=False)


@pytest.fixture
def default_pools(clean_env):
    """The pools at their default size (every core), as a plain shell's process has them."""
    with threadpool_limits(limits=CORES, user_api="blas"):
        yield


@pytest.mark.skipif(CORES < 2, reason="one core: there is nothing to limit")
def test_default_pools_are_limited_to_one_inside(default_pools):
    assert blas_threads_now() == CORES
    with _threads.blas_threads():
        assert blas_threads_now() == 1
        with _threads.blas_threads():  # nested entry points limit once
            assert blas_threads_now() == 1
        assert blas_threads_now() == 1
    assert blas_threads_now() == CORES  # restored on exit


@pytest.mark.skipif(CORES < 2, reason="one core: there is nothing to limit")
def test_a_thread_variable_is_the_users_choice(default_pools, monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", str(CORES))
    with _threads.blas_threads():
        assert blas_threads_now() == CORES


@pytest.mark.skipif(CORES < 3, reason="needs a limit between one thread and every core")
def test_a_callers_threadpool_limit_is_kept(clean_env):
    with threadpool_limits(limits=2, user_api="blas"), _threads.blas_threads():
        assert blas_threads_now() == 2


@pytest.mark.skipif(CORES < 2, reason="one core: there is nothing to limit")
def test_override_variable(default_pools, monkeypatch):
    monkeypatch.setenv(_threads.OVERRIDE, "keep")
    with _threads.blas_threads():
        assert blas_threads_now() == CORES
    monkeypatch.setenv(_threads.OVERRIDE, "2")
    with threadpool_limits(limits=1, user_api="blas"), _threads.blas_threads():
        assert blas_threads_now() == 2  # explicit: imposed even over a smaller pool


@pytest.mark.parametrize("bad", ["0", "-1", "two", "1.5"])
def test_override_variable_bad_value(clean_env, monkeypatch, bad):
    monkeypatch.setenv(_threads.OVERRIDE, bad)
    with pytest.raises(InputError, match=f"{_threads.OVERRIDE} = '{bad}'.*positive integer"):
        with _threads.blas_threads():
            pass


def test_decorated_function_runs_limited(default_pools):
    @_threads.single_threaded
    def inner(x):
        """doc"""
        return x, blas_threads_now()

    assert inner(3) == (3, 1)
    assert inner.__doc__ == "doc"


def _fresh(code: str, **env: str) -> str:
    base = {k: v for k, v in os.environ.items() if k not in (*_threads.THREAD_VARIABLES,)}
    base.update(env)
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=base, check=True
    )
    return proc.stdout.strip()


@pytest.mark.skipif(CORES < 2, reason="one core: there is nothing to limit")
def test_fresh_process_sets_the_variables_before_numpy_loads():
    code = (
        "from hhc import _threads; _threads.limit_process_threads()\n"
        "import numpy, os; from threadpoolctl import threadpool_info\n"
        "print(os.environ['OPENBLAS_NUM_THREADS'],"
        " max(d['num_threads'] for d in threadpool_info()))\n"
    )
    assert _fresh(code) == "1 1"
    # a user's variable is kept, and so are the pools it gives
    assert _fresh(code, OPENBLAS_NUM_THREADS="2") == "2 2"


THREAD_PROBE = '''
"""A user controller that records the BLAS pool sizes seen inside the toolbox's run."""
import json, os
import numpy as np
from threadpoolctl import threadpool_info
from hhc.controllers.base import HarmonicController


class Probe(HarmonicController):
    options = ()

    def __init__(self, T):
        self.T = np.asarray(T, dtype=float)
        self.reset()

    @classmethod
    def from_context(cls, context, options):
        return cls(context.T)

    def reset(self):
        self.u = np.zeros(self.T.shape[1])
        self.events = []

    def initial_command(self):
        return self.u.copy()

    def update(self, rev, z):
        seen = [d["num_threads"] for d in threadpool_info() if d["user_api"] == "blas"]
        with open(os.environ["PROBE_OUT"], "w") as f:
            json.dump(seen, f)
        return self.u.copy()
'''

PROBE_SCENARIO = """
[rotor]
name = "ch47-model"
[flight]
mu = 0.0
[actuators]
use = "servoflap"
[disturbance.hub]
amplitude_g = [0.04, 0.03, 0.03]
[controller]
name = "thread_probe:Probe"
[simulation]
revolutions = 3
"""


def _probe_run(tmp_path, *, entry: str, **env: str) -> list[int]:
    (tmp_path / "thread_probe.py").write_text(THREAD_PROBE)
    (tmp_path / "probe.toml").write_text(PROBE_SCENARIO)
    out = tmp_path / "seen.json"
    base = {k: v for k, v in os.environ.items() if k not in _threads.THREAD_VARIABLES}
    base.update(env, PROBE_OUT=str(out), PYTHONPATH=str(tmp_path), MPLBACKEND="Agg")
    if entry == "cli":
        argv = [sys.executable, "-m", "hhc", "run", "probe.toml", "--json"]
    else:  # the Python entry point, in a process whose BLAS pools have their default size
        code = "import numpy, hhc; hhc.run_scenario(hhc.load_scenario('probe.toml'))"
        argv = [sys.executable, "-c", code]
    subprocess.run(argv, capture_output=True, text=True, env=base, cwd=tmp_path, check=True)
    import json

    return json.loads(out.read_text())


@pytest.mark.skipif(CORES < 2, reason="one core: there is nothing to limit")
@pytest.mark.parametrize("entry", ["cli", "python"])
def test_inside_a_command_blas_runs_one_thread(tmp_path, entry):
    """A plain shell (no thread variable): inside ``hhc run`` and inside ``hhc.run_scenario``
    every BLAS pool has one thread; a user's ``OPENBLAS_NUM_THREADS`` is kept."""
    assert set(_probe_run(tmp_path, entry=entry)) == {1}
    assert set(_probe_run(tmp_path, entry=entry, OPENBLAS_NUM_THREADS="2")) == {2}

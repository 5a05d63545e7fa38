"""BLAS threads: the toolbox's small-matrix work runs on one thread unless the caller chose.

The matrices of a rotor model are small (tens of states): a threaded BLAS only adds start-up
and contention (on a loaded 2-core machine ``hhc.compare()`` ran 6-8 x slower with the default
thread pools than with one thread).  So the command line and the Python entry points
(:func:`hhc.compare`, :func:`hhc.sweep`, :func:`hhc.run_scenario`, :func:`hhc.simulate`) run
with one BLAS thread, *unless the caller has made a choice*:

- one of the thread variables (``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``,
  ``MKL_NUM_THREADS``, ``BLIS_NUM_THREADS``, ``VECLIB_MAXIMUM_THREADS``) is set: it is kept;
- the caller has limited the BLAS pools already (a ``threadpoolctl.threadpool_limits`` context,
  or the library's own call), seen as fewer threads than the machine's cores: it is kept;
- ``HHC_BLAS_THREADS`` is set to a positive integer (or ``"keep"``): that many threads (or the
  pools as they are) are used.

Two mechanisms, one rule.  A fresh ``hhc`` process sets the thread variables (before numpy
loads its BLAS, at no cost; sweep worker processes inherit them); inside Python, where BLAS is
loaded already, the entry points enter :func:`blas_threads` (threadpoolctl, a controller built
once and reused: ~10 us per entry).  Nested entries (``compare`` -> ``simulate``) limit once.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import threading
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

from hhc.errors import InputError

__all__ = [
    "THREAD_VARIABLES",
    "blas_threads",
    "limit_process_threads",
    "limit_worker_threads",
    "single_threaded",
]

#: environment variables through which a user sets the BLAS / OpenMP thread count
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
)
#: the toolbox's own override: a positive integer, or "keep" (never limit)
OVERRIDE = "HHC_BLAS_THREADS"

F = TypeVar("F", bound=Callable[..., Any])

_state = threading.local()
_controller: Any = None


def _requested() -> int | None:
    """The thread count to impose: ``None`` when the caller's choice is kept."""
    raw = os.environ.get(OVERRIDE, "").strip()
    if raw:
        if raw.lower() == "keep":
            return None
        try:
            n = int(raw)
        except ValueError:
            n = 0
        if n < 1:
            raise InputError(f"{OVERRIDE} = {raw!r}: must be a positive integer or 'keep'")
        return n
    if any(os.environ.get(v, "").strip() for v in THREAD_VARIABLES):
        return None
    return 1


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def limit_process_threads() -> None:
    """In a fresh process (numpy not yet imported), set the thread variables to the toolbox's
    count so that every BLAS loaded later, and every child process, starts with it.  Does
    nothing when the caller chose a count, or when numpy is loaded already (then
    :func:`blas_threads` does the job)."""
    n = _requested()
    if n is None or "numpy" in sys.modules:
        return
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[name] = str(n)


def _blas_pools() -> Any:
    global _controller
    if _controller is None:
        import numpy  # noqa: F401  (its BLAS must be loaded to be found)
        import scipy.linalg  # noqa: F401  (scipy ships its own OpenBLAS)
        from threadpoolctl import ThreadpoolController

        _controller = ThreadpoolController().select(user_api="blas")
    return _controller


def _should_limit(pools: Any, n: int) -> bool:
    current = max((lib.num_threads for lib in pools.lib_controllers), default=n)
    explicit = bool(os.environ.get(OVERRIDE, "").strip())
    # pools below the machine's cores were limited by the caller: theirs is the choice
    return bool(current != n and (explicit or current >= _cores()))


def limit_worker_threads() -> None:
    """In a worker process (a sweep's local or dask worker, BLAS loaded already): limit the
    BLAS pools for the rest of the process, by the rules of :func:`blas_threads`."""
    n = _requested()
    if n is not None and _should_limit(_blas_pools(), n):
        _blas_pools().limit(limits=n)  # kept: the limiter is not undone


@contextlib.contextmanager
def blas_threads() -> Iterator[None]:
    """Run the block with the toolbox's BLAS thread count (one by default), unless the caller
    chose one (see the module's rules).  Re-entrant: only the outermost entry acts."""
    if getattr(_state, "depth", 0):
        _state.depth += 1
        try:
            yield
        finally:
            _state.depth -= 1
        return
    n = _requested()
    limiter: contextlib.AbstractContextManager[Any] = contextlib.nullcontext()
    if n is not None and _should_limit(_blas_pools(), n):
        limiter = _blas_pools().limit(limits=n)
    _state.depth = 1
    try:
        with limiter:
            yield
    finally:
        _state.depth = 0


def single_threaded(func: F) -> F:
    """Decorate an entry point so that it runs inside :func:`blas_threads`.

    Parameters
    ----------
    func : callable
        The entry point.

    Returns
    -------
    callable
        ``func`` with the same signature and docstring.
    """

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with blas_threads():
            return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]  # functools.wraps keeps the signature

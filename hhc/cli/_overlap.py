"""Two independent pieces of a command's output written at once: one in a forked child.

``hhc demo`` ends with two pieces of work that share nothing but the finished comparison:
drawing its four figures and writing its ``demo.json`` (5 x 10^5 numbers through ``json``'s
float ``repr``).  Each takes about half a second of one core; :func:`overlapped` runs the
second in a child process made by ``fork`` (the child gets the comparison as it is in memory,
nothing is copied or pickled) while this process runs the first, and returns when both are
done.  Both write files by name, so what they write is what the serial path writes (a test
checks it byte for byte).

The child never outlives the call: it reports its outcome through a pipe and ends with
``os._exit`` (no interpreter teardown, no ``atexit`` handlers of the parent run twice).  An
exception in the child is raised in the parent as the same exception (its class and
message; a :class:`~hhc.errors.RunError` naming the work when it cannot be sent), and warnings
raised in the child are raised again in the parent, so the command reports them as in the
serial path.  If the parent's own work fails, the child is stopped and the parent's error
propagates.

The work is serial (the second piece after the first, in this process) where ``fork`` is not
available (Windows), only one CPU is usable (``os.sched_getaffinity``: a second process could
only take turns with this one) or the process runs other threads (see :func:`can_overlap`).
"""

from __future__ import annotations

import os
import pickle
import signal
import sys
import warnings
from collections.abc import Callable
from typing import TypeVar

from hhc.errors import RunError

__all__ = ["can_overlap", "overlapped"]

T = TypeVar("T")


def can_overlap() -> bool:
    """Whether :func:`overlapped` forks: ``os.fork`` exists, two CPUs are usable and this
    process runs one thread (a thread holding a lock at the fork would leave it locked in
    the child: a process with threads, e.g. a session running dask, works serially).

    Returns
    -------
    bool
    """
    if not hasattr(os, "fork") or _threads() > 1:
        return False
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # no affinity call (macOS): the CPU count
        usable = os.cpu_count() or 1
    return usable >= 2


def _threads() -> int:
    """The threads of this process: the operating system's count (BLAS and extension threads
    too) where it is readable, else Python's."""
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        import threading

        return threading.active_count()


def overlapped(here: Callable[[], T], beside: Callable[[], object], *, what: str) -> T:
    """Run ``beside()`` in a forked child while ``here()`` runs in this process.

    Parameters
    ----------
    here : callable
        The work of this process; its value is returned.
    beside : callable
        The work of the child; its value is dropped (it must leave its result in files).
    what : str
        What ``beside`` does, for messages (``"writing demo.json"``).

    Returns
    -------
    object
        The value of ``here()``, once ``beside()`` has finished too.

    Raises
    ------
    Exception
        The exception of ``here()``, or else the exception of ``beside()`` (the same class and
        message), or :class:`~hhc.errors.RunError` if the child ended without reporting.
    """
    if not can_overlap():
        value = here()
        beside()
        return value
    read_fd, write_fd = os.pipe()
    sys.stdout.flush()  # nothing buffered now is written twice (once by the child's copy)
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # the child: run, report, end without the interpreter's teardown
        os.close(read_fd)
        _child(beside, write_fd, what)
    os.close(write_fd)
    try:
        value = here()
    except BaseException:
        _stop(pid)
        os.close(read_fd)
        raise
    report = _read_all(read_fd)
    _, status = os.waitpid(pid, 0)
    _raise_from(report, status, what)
    return value


def _child(beside: Callable[[], object], fd: int, what: str) -> None:
    """The child's side of :func:`overlapped` (never returns)."""
    code = 0
    try:
        # the old objects are the parent's: new garbage only, no full passes (os._exit ends)
        import gc

        gc.freeze()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            try:
                beside()
                error: BaseException | None = None
            except BaseException as exc:  # reported to the parent, whatever it is
                error, code = exc, 1
        notes = [(w.category, str(w.message)) for w in caught]
        try:
            data = pickle.dumps((error, notes))
            pickle.loads(data)  # the parent must be able to read it back
        except Exception:  # an exception that cannot be pickled: its words
            text = f"{what} failed: {type(error).__name__}: {error}"
            data = pickle.dumps((RunError(text), notes))
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        sys.stdout.flush()
        sys.stderr.flush()
    except BaseException:
        code = 2
    finally:
        os._exit(code)


def _read_all(fd: int) -> bytes:
    with os.fdopen(fd, "rb") as f:
        return f.read()


def _stop(pid: int) -> None:
    """End the child (this process's work failed: its output is not wanted)."""
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    os.waitpid(pid, 0)


def _raise_from(report: bytes, status: int, what: str) -> None:
    """Raise the child's exception and warnings, or an error if it ended unreported."""
    try:
        error, notes = pickle.loads(report)
    except Exception:
        if os.WIFSIGNALED(status):
            how = f"was ended by signal {os.WTERMSIG(status)}"
        else:
            how = f"ended with exit code {os.waitstatus_to_exitcode(status)} without a report"
        raise RunError(f"{what}: the process doing it {how}") from None
    for category, message in notes:
        warnings.warn(message, category, stacklevel=3)
    if error is not None:
        raise error

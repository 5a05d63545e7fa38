"""Where sweep cases run: serially in this process, on local worker processes or on dask.

:func:`run_tasks` takes a picklable top-level function and its tasks (argument tuples) and
returns one result per task; :mod:`hhc.studies.sweeps` hands it :func:`~hhc.studies.sweeps.run_case`
and the cases of a grid.  What the tasks share is built once: tasks whose scenarios agree on
the rotor, flight condition, flaps, inflow, actuator settings and steps per revolution go to
one worker, so it builds their rotor structure and discretized plants once: each worker gets
one chunk (:func:`chunks`), cut by a cost model measured per case, periodic plant and shared
block so that the chunks cost alike and the cuts duplicate least work.  A worker is prepared
once, before its first task (the modules
the cases' controllers import, e.g. python-control for the LQG, and the rotor structures).
Local workers are forked from this process after it has prepared itself (Linux), and kept for
the next sweep with the same number of workers (:func:`shutdown_workers` releases them); on
dask (:mod:`hhc.studies.dask_executor`, imported only for a dask address) a worker plugin prepares
every worker, also one that joins or is restarted later.  A dask address is checked before
connecting.
"""

from __future__ import annotations

import functools
import math
import os
import re
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from hhc import defaults
from hhc._lazy import optional_import
from hhc._threads import limit_worker_threads
from hhc._validation import check_int, check_real
from hhc.controllers.registry import entry as controller_entry
from hhc.errors import HHCError, InputError, RunError, ScenarioError

from .scenario import Scenario, rotor_key, share_step_maps, structure_of

__all__ = ["DASK_SCHEMES", "WarmUp", "chunks", "run_tasks", "shutdown_workers", "warm_spec"]

#: modules every case imports (a worker imports them once, before its first case)
_CASE_MODULES = (
    "hhc.studies.run",
    "hhc.core.simulation",
    "hhc.core.periodic",
    "hhc.core.steady",
    "hhc.core.bladeframe",
    "hhc.analysis.loop",
    "hhc.analysis.robustness",
    "hhc.controllers.registry",
    "hhc.controllers.limiters",
)


class _Progress:
    """A text progress bar on stderr (``\\r``-updated on a terminal, one line per case
    otherwise)."""

    def __init__(self, total: int, enabled: bool, label: str, stream=None) -> None:
        self.total, self.enabled, self.label = total, enabled, label
        self.stream = sys.stderr if stream is None else stream
        self.done = 0
        self.t0 = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        if enabled:
            self._draw()

    def _draw(self) -> None:
        width = 30
        n = int(round(width * self.done / max(self.total, 1)))
        bar = "#" * n + "." * (width - n)
        msg = (
            f"hhc sweep [{bar}] {self.done}/{self.total} cases ({self.label}) "
            f"{time.perf_counter() - self.t0:.1f} s"
        )
        end = "" if self.tty and self.done < self.total else "\n"
        self.stream.write(("\r" if self.tty else "") + msg + end)
        self.stream.flush()

    def step(self) -> None:
        self.done += 1
        if self.enabled:
            self._draw()


#: schemes of a dask scheduler address (``inproc://`` is an in-process scheduler's)
DASK_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")
_HOST = re.compile(r"^(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9]([A-Za-z0-9.-]*[A-Za-z0-9])?)$")


def _dask_address(address) -> str:
    """The scheduler address checked (``host:port`` or ``scheme://host:port``), with its scheme.

    Checked before anything connects, so that a typo is a one-line input error rather than a
    connection attempt that times out.
    """
    forms = (
        "give host:port or scheme://host:port (scheme "
        f"{', '.join(DASK_SCHEMES[:-1])}; port 1-65535), e.g. tcp://127.0.0.1:8786"
    )
    if not isinstance(address, str) or not address.strip():
        raise InputError(f"dask address (--dask / dask_address) {address!r}: {forms}")
    addr = address.strip()
    scheme, sep, rest = addr.partition("://")
    if not sep:
        scheme, rest = "tcp", addr
    if scheme not in DASK_SCHEMES:
        raise InputError(
            f"dask address {address!r}: unknown scheme {scheme!r}; allowed: "
            f"{', '.join(DASK_SCHEMES)}"
        )
    if scheme == "inproc":  # inproc://<ip>/<pid>/<n>, as a LocalCluster(processes=False) gives
        if not rest:
            raise InputError(f"dask address {address!r}: an inproc address names the scheduler")
        return addr
    host, colon, port = rest.rpartition(":")
    if not colon or not host:
        raise InputError(f"dask address {address!r}: no port; {forms}")
    if not _HOST.match(host):
        raise InputError(f"dask address {address!r}: {host!r} is not a host name or IP; {forms}")
    if not port.isdigit() or not 1 <= int(port) <= 65535:
        raise InputError(
            f"dask address {address!r}: port {port!r} is outside the allowed range 1-65535"
        )
    return f"{scheme}://{host}:{int(port)}"


@dataclass(frozen=True)
class WarmUp:
    """What a worker prepares once, before its first case: the modules the cases import
    (the controllers' builders and their heavy dependencies, e.g. python-control for the LQG)
    and the rotor structures (blade modes and integrals).

    Parameters
    ----------
    modules : tuple of str
        Modules to import.
    rotors : tuple
        Rotor keys (:func:`hhc.studies.scenario.rotor_key`) whose structures to build.
    """

    modules: tuple[str, ...]
    rotors: tuple


def warm_spec(scenarios: Sequence[Scenario], extra_modules: Sequence[str] = ()) -> WarmUp:
    """The preparation of a worker that runs ``scenarios``.

    Parameters
    ----------
    scenarios : sequence of Scenario
        The cases' scenarios (validated).
    extra_modules : sequence of str, optional
        Further modules the cases import (e.g. ``hhc.analysis.capacity``).

    Returns
    -------
    WarmUp
    """
    modules = list(_CASE_MODULES)
    rotors = []
    for sc in scenarios:
        entry = controller_entry(sc.controller.name, sc.source)  # validated with the scenario
        for m in (entry.module, *entry.imports):
            if m and m not in modules:
                modules.append(m)
        try:
            key = rotor_key(sc.rotor)
        except OSError:
            continue  # a rotor file gone since validation: its cases report it
        if key not in rotors:
            rotors.append(key)
    modules += [m for m in extra_modules if m not in modules]
    return WarmUp(tuple(modules), tuple(rotors))


def _warm_up(spec: WarmUp) -> None:
    """Import the modules and build the rotor structures of ``spec`` (once per process).

    A worker calls it before its first case; a failure here (a missing optional dependency,
    a bad rotor file) is left for the case that needs it to report.
    """
    import importlib

    for m in spec.modules:
        try:
            importlib.import_module(m)
        except ImportError:
            pass
    for key in spec.rotors:
        try:
            structure_of(key)
        except HHCError:
            pass


def _warm_worker(spec: WarmUp) -> None:
    """A worker process's preparation: :func:`_warm_up`, then one BLAS thread for the rest of
    the process (unless the user chose a count: :mod:`hhc._threads`)."""
    _warm_up(spec)
    limit_worker_threads()


def _family_key(scenario: Scenario) -> tuple:
    """Cases with equal keys differ at most in their flaps and actuator set: their periodic
    plants share the flap-independent step maps (:func:`share_step_maps`)."""
    sc = scenario
    return (
        sc.rotor,
        sc.flight,
        sc.inflow,
        sc.swashplate,
        sc.servoflap,
        sc.steps_per_rev,
        sc.simulated_model,
        sc.design_model,
    )


def _share_key(scenario: Scenario) -> tuple:
    """Cases with equal keys (a family's with the same flaps) share the rotor structure and the
    discretized plants (every actuator set is cut out of the plant with both), so one worker
    runs them one after the other and builds those once."""
    return (*_family_key(scenario), scenario.flaps)


def shares_maps(tasks: Sequence[tuple]) -> bool:
    """Whether the periodic plants of the tasks should share their flap-independent step maps:
    some cases of one rotor and flight condition differ in their flaps (a sweep over flap
    spans).  The same answer for every chunking, so every worker runs a case the same way."""
    flaps: dict[tuple, set] = {}
    for task in tasks:
        flaps.setdefault(_family_key(task[0]), set()).add(task[0].flaps)
    return any(len(f) > 1 for f in flaps.values())


#: the estimated CPU cost of a sweep's work, in units of one case's simulation (the cost model
#: of :func:`chunks`), fit from the per-case CPU times of ``benchmarks/sweep_account.py`` on the
#: 100-case sweep (allocation, 60 revolutions x 64 steps): a case simulated on a plant built
#: before costs ~0.031 s whatever the plant (LTI or periodic); the first case of a periodic
#: plant also discretizes it, ~0.054 s more (the flap's part, the family's shared block given);
#: the first case of a family also seeds the shared block (the rotor's full maps), ~0.075 s
#: more; an LTI plant's discretization is lost in the noise (< 0.001 s)
_CASE_COST = 1.0
_PERIODIC_PLANT_COST = 1.7
_SHARED_BLOCK_COST = 2.4


@dataclass
class _Family:
    """The cases of one family (:func:`_family_key`) as pieces of at most one plant's cases,
    and what a chunk that holds any of them pays once: the shared block."""

    pieces: list  # [(share key, [task, ...]), ...] in case order
    periodic: bool
    block: float  # the shared block's cost (0: none, or not shared)
    plant: float  # each plant's cost

    def cost(self, pieces) -> float:
        """Cost of running ``pieces`` (of this family) on one worker."""
        if not pieces:
            return 0.0
        plants = {key for key, _ in pieces}
        return self.block + self.plant * len(plants) + _CASE_COST * sum(len(t) for _, t in pieces)


def _families(tasks: Sequence[tuple], parts: int) -> list[_Family]:
    share = shares_maps(tasks)
    groups: dict[tuple, list[tuple]] = {}
    for task in tasks:
        groups.setdefault(_share_key(task[0]), []).append(task)
    fams: dict[tuple, list] = {}
    for key, g in groups.items():
        fams.setdefault(_family_key(g[0][0]), []).append((key, g))
    size = max(1, math.ceil(len(tasks) / max(parts, 1)))
    out = []
    for members in fams.values():
        periodic = members[0][1][0][0].simulated_model == "periodic"
        block = _SHARED_BLOCK_COST if periodic and share else 0.0
        plant = (
            0.0 if not periodic else _PERIODIC_PLANT_COST + (0.0 if share else _SHARED_BLOCK_COST)
        )
        pieces = [(key, g[k : k + size]) for key, g in members for k in range(0, len(g), size)]
        out.append(_Family(pieces, periodic, block, plant))
    return out


def chunks(tasks: Sequence[tuple], parts: int) -> list[list[tuple]]:
    """The tasks (argument tuples whose first entry is the case's scenario) in at most
    ``parts`` chunks of about equal estimated cost, cut where a cut duplicates least work.

    Cases of one family (the flap spans of one rotor and flight condition, which share the
    flap-independent step maps: :func:`shares_maps`) and of one plant within it (its actuator
    sets) go to one chunk where the balance allows.  The cost of a chunk is estimated from
    the measured costs of a case, of a periodic plant and of a family's shared block, so a
    family cut between two chunks counts its shared block twice, and a plant cut counts twice
    (``_CASE_COST``, ``_PERIODIC_PLANT_COST``, ``_SHARED_BLOCK_COST``).  A chunk takes whole
    families (those that cost something to cut first, in case order) while they fit in an
    equal share of the cost left, then fills up with the pieces of the families that cost
    nothing to cut (the LTI plants' in hover), and cuts one family only where those run out;
    a plant's cases are split only into pieces of at most ``ceil(tasks / parts)``.  The
    result depends only on the tasks (the same chunks in every run and on every executor).

    Parameters
    ----------
    tasks : sequence of tuple
        ``(scenario, ...)`` per task, in case order.
    parts : int
        The number of chunks to aim for (the number of workers).

    Returns
    -------
    list of list of tuple
    """
    parts = max(parts, 1)
    fams = _families(tasks, parts)
    if parts == 1:
        return [[t for f in fams for _, piece in f.pieces for t in piece]]
    # the families that cost something to cut (a shared block, or periodic plants), in case
    # order, and those that cost nothing, kept to fill each chunk up to its share
    queue = [(f, p) for f in fams if f.block or f.plant for p in f.pieces]
    free = [(f, p) for f in fams if not (f.block or f.plant) for p in f.pieces]
    out: list[list[tuple]] = []
    while (queue or free) and len(out) < parts - 1:
        share = _Chunk(queue + free).cost / (parts - len(out))
        chunk = _Chunk()
        # whole families while they fit, then the free pieces, then the next family's pieces,
        # each while its middle fits
        while queue:
            whole = [item for item in queue if item[0] is queue[0][0]]
            if chunk.cost + _Chunk(whole).cost > share:
                break
            chunk.take(whole)
            del queue[: len(whole)]
        while free and (chunk.fits(free[0], share) or not (chunk.items or queue)):
            chunk.take([free.pop(0)])
        while queue and (chunk.fits(queue[0], share) or not chunk.items):
            chunk.take([queue.pop(0)])
        out.append(chunk.tasks())
    rest = _Chunk(queue + free).tasks()
    if rest:
        out.append(rest)
    return out


class _Chunk:
    """The pieces of one chunk, by family, and their estimated cost."""

    def __init__(self, items=()) -> None:
        self.items: dict[int, tuple[_Family, list]] = {}  # id(family) -> (family, pieces)
        self.cost = 0.0
        self.take(items)

    def added(self, item) -> float:
        f, piece = item
        now = self.items.get(id(f), (f, []))[1]
        return f.cost([*now, piece]) - f.cost(now)

    def fits(self, item, share: float) -> bool:
        """Whether the middle of ``item`` lies within ``share``."""
        return self.cost + 0.5 * self.added(item) <= share

    def take(self, items) -> None:
        for item in items:
            self.cost += self.added(item)
            self.items.setdefault(id(item[0]), (item[0], []))[1].append(item[1])

    def tasks(self) -> list[tuple]:
        return [t for _, pieces in self.items.values() for _, piece in pieces for t in piece]


def _run_chunk(run: Callable, chunk: Sequence[tuple], share: bool = False) -> list:
    """``run(*task)`` for each task of ``chunk``, in order: what a worker executes (sharing
    the periodic plants' flap-independent step maps if ``share``, :func:`shares_maps`)."""
    with share_step_maps(share):
        return [run(*task) for task in chunk]


# -- local processes -------------------------------------------------------------------------
_POOL: list = []  # [(executor, workers)]: the pool kept between sweeps (at most one)


def shutdown_workers() -> None:
    """Stop the local worker processes, and close the dask connections, that sweeps keep.

    A sweep with ``workers > 1`` starts its processes once (each imports the modules and builds
    the rotor structures the cases need) and keeps them for the next sweep with the same number
    of workers, and a dask sweep keeps its connection to the scheduler; this releases both
    (they also end with the interpreter).  Dask workers are the cluster's, not the sweep's:
    they stay.
    """
    while _POOL:
        pool, _ = _POOL.pop()
        pool.shutdown(wait=True, cancel_futures=True)
    # the dask executor is only imported by a dask sweep
    dask_runner = sys.modules.get(f"{__package__}.dask_executor")
    if dask_runner is not None:
        dask_runner.close_clients()


def _local_pool(workers: int, spec: WarmUp):
    """The kept pool of ``workers`` processes, or a new one whose workers are prepared once.

    With the ``fork`` start method (Linux) the workers start from this process after it has
    imported and built what ``spec`` lists, so they inherit it instead of each paying the
    imports (~1.4 s for cvxpy and python-control); with ``spawn`` each worker prepares itself
    once in its initializer.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    if _POOL and _POOL[0][1] == workers:
        return _POOL[0][0]
    shutdown_workers()
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_warm_worker, initargs=(spec,))
    if multiprocessing.get_start_method(allow_none=False) == "fork":
        import gc

        _warm_up(spec)
        # fork now (the first task starts every worker), with this process's objects frozen:
        # the workers' garbage collections then skip them instead of touching (and so
        # copying) every inherited page
        gc.freeze()
        try:
            pool.submit(int).result()
        finally:
            gc.unfreeze()
    _POOL.append((pool, workers))
    return pool


def _run_processes(run, parts, workers: int, spec: WarmUp, bar) -> list:
    from concurrent.futures import as_completed
    from concurrent.futures.process import BrokenProcessPool

    # the platform's default start method (fork on Linux; spawn on macOS and Windows, where a
    # script must guard its entry point).  The workers keep the caller's BLAS threading, so that
    # their rows are bit-identical to a serial run (another thread count changes the last bits
    # of some LAPACK results).
    pool = _local_pool(workers, spec)
    out: list = []
    futs = []
    try:
        share = shares_maps([t for c in parts for t in c])
        futs = [pool.submit(_run_chunk, run, c, share) for c in parts]
        for f in as_completed(futs):
            for item in f.result():
                out.append(item)
                bar.step()
    except BrokenProcessPool as exc:
        _POOL.clear()
        raise RunError(
            "a worker process died; if you call sweep() from a script, guard it with "
            "'if __name__ == \"__main__\":' (or pass workers=1 to run serially)"
        ) from exc
    except BaseException:
        for f in futs:
            f.cancel()
        raise
    return out


def run_tasks(
    run: Callable,
    tasks: Sequence[tuple],
    spec: WarmUp,
    *,
    workers: int | None = None,
    dask: str | None = None,
    dask_timeout: float = defaults.DASK_TIMEOUT_S,
    progress: bool = True,
    stop: Callable[[Any], bool] | None = None,
) -> tuple[list, str, int | None]:
    """``run(*task)`` for every task, serially, on local processes or on dask.

    Parameters
    ----------
    run : callable
        A picklable top-level function.
    tasks : sequence of tuple
        Its argument tuples, each starting with the case's :class:`Scenario` (:func:`chunks`).
    spec : WarmUp
        The workers' preparation (:func:`warm_spec`).
    workers : int, optional
        Processes on this machine (default ``os.cpu_count()``); ``1`` runs the tasks serially
        in this process.  Ignored with ``dask``.
    dask : str, optional
        The ``dask.distributed`` scheduler's address, ``host:port`` or ``scheme://host:port``.
    dask_timeout : float
        Seconds to wait for the scheduler, and for a live worker whenever there is none.
    progress : bool
        Draw a text progress bar on stderr.
    stop : callable, optional
        A serial run stops after the first result for which ``stop(result)`` is true.

    Returns
    -------
    results : list
        In completion order.
    backend : str
        ``'serial'``, ``'processes'`` or ``'dask'``.
    workers : int or None
        Processes used (``None`` on dask).

    Raises
    ------
    InputError
        If ``workers``, ``dask`` or ``dask_timeout`` is malformed.
    ScenarioError
        If dask is asked for but not installed.
    RunError
        If a worker process dies, or the dask scheduler cannot be reached or has no live
        worker for ``dask_timeout`` seconds.
    """
    if dask is not None:
        address = _dask_address(dask)
        timeout = check_real("dask_timeout (--dask-timeout)", dask_timeout, lo=0.0, lo_open=True)
        optional_import("dask.distributed", "--dask / dask_address", "dask", error=ScenarioError)
        from . import dask_executor  # imports dask.distributed

        bar = _Progress(len(tasks), progress, f"dask {address}")
        out = dask_executor.run_chunks(
            functools.partial(chunks, tasks),
            functools.partial(_run_chunk, run, share=shares_maps(tasks)),
            functools.partial(_warm_worker, spec),
            repr(spec),
            address,
            timeout,
            bar,
        )
        return out, "dask", None
    n = (
        max(1, os.cpu_count() or 1)
        if workers is None
        else check_int("workers", workers, 1, error=ScenarioError)
    )
    n = min(n, len(tasks))
    if n <= 1:
        bar = _Progress(len(tasks), progress, "serial")
        out = []
        with share_step_maps(shares_maps(tasks)):
            for chunk in chunks(tasks, 1):
                for task in chunk:
                    out.append(run(*task))
                    bar.step()
                    if stop is not None and stop(out[-1]):
                        return out, "serial", 1
        return out, "serial", 1
    bar = _Progress(len(tasks), progress, f"{n} processes")
    return _run_processes(run, chunks(tasks, n), n, spec, bar), "processes", n

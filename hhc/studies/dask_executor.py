"""Sweep cases on a ``dask.distributed`` cluster (imported only when a sweep has a dask address).

The cases go out in the chunks of :func:`hhc.studies.executors.chunks` (cases that share a
plant run on one worker), after a worker plugin has prepared every worker once (imports, rotor
structures; workers that join later, or that a nanny restarts, prepare themselves on start).
:func:`hhc.studies.executors.run_tasks` hands this module the chunking, the task and the
preparation as functions, so that it knows nothing of sweeps.
The plugin also undoes a slowdown of dask's nanny defaults (:func:`heap_for_arrays`), and
freezes what the preparation built for the garbage collector.  A
worker lost mid-sweep is not an error: the scheduler reruns its chunks on the others (up to
its ``allowed-failures``).  A cluster without a live worker is: after ``timeout`` seconds with
none the sweep stops with a :class:`~hhc.errors.RunError` instead of waiting forever.

A worker's statistical profiler (on by default: a stack sample every 10 ms, for the
dashboard) makes a case ~25 % slower in CPU time than in a plain process; a cluster for sweeps
can be started without it (``distributed.worker.profile.enabled: false`` in the dask
configuration, as ``benchmarks/bench_sweep.py`` does).  It is the cluster's, and left as is.

The connection lives no longer than the cluster can be relied on: a sweep uses the user's own
``Client`` when one is connected to the same scheduler in this process (the default client of
``with Client(cluster):``, whose lifetime is the user's: it is never closed here), and
otherwise opens a client of its own that it closes when the sweep ends (~0.1 s to connect).
A client kept between sweeps would outlive a cluster the user closes and log reconnect errors
for a minute afterwards in a long-lived session (a notebook, ``make docs``).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import threading
import time
from collections.abc import Callable

from dask.distributed import Client, KilledWorker, WorkerPlugin, default_client
from distributed.comm import normalize_address

from hhc.errors import RunError

__all__ = ["WarmUpPlugin", "close_clients", "heap_for_arrays", "run_chunks", "user_client"]

#: seconds between checks for live workers while no chunk finishes
CHECK_S = 0.5

#: scheduler address -> the client a running sweep opened (closed when the sweep ends)
_CLIENTS: dict[str, Client] = {}


def close_clients() -> None:
    """Close the scheduler connections that running sweeps opened (none once they end: a
    sweep closes its own client, and never the user's)."""
    while _CLIENTS:
        _, client = _CLIENTS.popitem()
        client.close()


class WarmUpPlugin(WorkerPlugin):
    """Prepares a worker once for a sweep's cases (imports, rotor structures).

    Parameters
    ----------
    prepare : callable
        ``prepare()`` prepares the process (picklable: it is sent to the workers).
    key : str
        What ``prepare`` prepares, as text: it names the plugin, so that registering the same
        preparation again does not rerun it.
    """

    idempotent = True

    def __init__(self, prepare: Callable[[], None], key: str) -> None:
        self.prepare = prepare
        digest = hashlib.sha1(key.encode()).hexdigest()[:12]
        self.name = f"hhc-sweep-warm-up-{digest}"

    def setup(self, worker) -> None:
        """Prepare ``worker`` (called once per worker process).

        Parameters
        ----------
        worker : distributed.Worker
            The worker (unused: the preparation is per process).
        """
        import gc

        heap_for_arrays()
        self.prepare()
        # what the preparation built lives as long as the worker: later garbage collections
        # skip it (as a local worker's, forked from a frozen parent) instead of walking it
        gc.freeze()


#: glibc's mallopt parameters of the mmap and trim thresholds, the largest mmap threshold its
#: dynamic rule uses and the trim threshold that rule pairs with it (twice the mmap threshold)
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_MMAP_THRESHOLD_MAX = 32 * 2**20
_TRIM_THRESHOLD_MAX = 2 * _MMAP_THRESHOLD_MAX
#: the trim threshold dask's nanny sets by default (``distributed.nanny.pre-spawn-environ``)
_DASK_TRIM_THRESHOLD = "65536"


def heap_for_arrays() -> bool:
    """Let glibc keep serving a dask worker's arrays from the heap, as in a plain process.

    Dask's nanny starts workers with ``MALLOC_TRIM_THRESHOLD_=65536``; setting any malloc
    threshold switches off glibc's dynamic thresholds.  The mmap threshold then stays at
    128 KiB, so every larger array (the plants' maps are several MiB) is freshly mapped and
    paged in (a sweep case ran ~35 % slower than in a plain process), and the 64 KiB trim
    threshold hands the freed top of the heap back to the system after every case, to be
    paged in again by the next (~17 % more CPU time per case in a worker's thread,
    ``benchmarks/sweep_account.py``).  Both are set to the values glibc's dynamic rule
    reaches (32 MiB and 64 MiB): the plain process's speed.  Nothing changes where the
    environment chose an mmap threshold, where no threshold was fixed, or off glibc; a trim
    threshold other than dask's default is left as chosen.

    Returns
    -------
    bool
        Whether the thresholds were set.
    """
    trim = os.environ.get("MALLOC_TRIM_THRESHOLD_")
    if trim is None or "MALLOC_MMAP_THRESHOLD_" in os.environ:
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
        done = bool(libc.mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD_MAX))
        if trim.strip() == _DASK_TRIM_THRESHOLD:
            done = bool(libc.mallopt(_M_TRIM_THRESHOLD, _TRIM_THRESHOLD_MAX)) and done
        return done
    except (OSError, AttributeError):
        return False


def _same_address(a: str, b: str) -> bool:
    try:
        return bool(normalize_address(a) == normalize_address(b))
    except (ValueError, TypeError):
        return False


def user_client(address: str) -> Client | None:
    """The user's running default ``Client`` if it is connected to ``address``, else None.

    Parameters
    ----------
    address : str
        The scheduler address of the sweep.

    Returns
    -------
    distributed.Client or None
    """
    try:
        client = default_client()
    except ValueError:  # no default client in this process
        return None
    scheduler = getattr(client, "scheduler", None)
    theirs = getattr(scheduler, "address", None)
    if client.status != "running" or not isinstance(theirs, str):
        return None
    return client if _same_address(theirs, address) else None


def _connect(address: str, timeout: float) -> tuple[Client, bool]:
    """A client of the scheduler at ``address`` and whether this sweep owns it (closes it)."""
    client = user_client(address)
    if client is not None:
        return client, False
    _identify(address, timeout)
    try:
        client = Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise RunError(
            f"cannot connect to the dask scheduler at {address!r} within {timeout:g} s: {exc}; "
            "check the address (dask scheduler prints it) or give a longer --dask-timeout"
        ) from exc
    except Exception as exc:  # an address that answers, but not as a dask scheduler
        raise RunError(
            f"the server at {address!r} does not answer as a dask scheduler "
            f"({type(exc).__name__}: {exc}); check the address (dask scheduler prints it)"
        ) from None
    _CLIENTS[address] = client
    return client, True


def _release(address: str, client: Client, owned: bool) -> None:
    if owned:
        _CLIENTS.pop(address, None)
        client.close()


def _identify(address: str, timeout: float) -> None:
    """Ask the server at ``address`` who it is, on a bare connection, before a ``Client`` is
    made: a server that answers garbage (a length prefix of exabytes) fails here with one
    clean error, and leaves no half-built ``Client`` whose finalizer blocks and prints a
    traceback.  Run in a thread of its own (the caller may be inside an event loop, Jupyter)."""
    import asyncio
    import concurrent.futures

    from distributed.comm import connect

    async def ask():
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity"})
            return await asyncio.wait_for(comm.read(), timeout)
        finally:
            comm.abort()

    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        try:
            reply = pool.submit(asyncio.run, ask()).result()
        except (OSError, TimeoutError) as exc:
            raise RunError(
                f"cannot connect to the dask scheduler at {address!r} within {timeout:g} s: "
                f"{exc}; check the address (dask scheduler prints it) or give a longer "
                "--dask-timeout"
            ) from None
        except Exception as exc:  # it answers, but not in dask's protocol
            raise RunError(
                f"the server at {address!r} does not answer as a dask scheduler "
                f"({type(exc).__name__}: {exc}); check the address (dask scheduler prints it)"
            ) from None
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        kind = reply.get("type") if isinstance(reply, dict) else type(reply).__name__
        raise RunError(
            f"the server at {address!r} is not a dask scheduler (it says it is a {kind!r}); "
            "give the scheduler's address (dask scheduler prints it)"
        )


def _n_workers(client: Client) -> int:
    return len(client.nthreads())  # worker address -> threads, of every live worker


def _no_workers(address: str, timeout: float, left: int) -> RunError:
    return RunError(
        f"no live dask worker at {address} for {timeout:g} s ({left} sweep cases not run): "
        f"start workers ('dask worker {address}') or give a longer --dask-timeout / "
        "dask_timeout"
    )


def run_chunks(
    make_chunks: Callable[[int], list],
    task: Callable[[list], list],
    prepare: Callable[[], None],
    key: str,
    address: str,
    timeout: float,
    bar,
) -> list:
    """Run chunks of cases on the scheduler at ``address``; the results in completion order.

    Parameters
    ----------
    make_chunks : callable
        ``make_chunks(parts)``: the chunks of cases, for ``parts`` chunks (one per worker).
    task : callable
        ``task(chunk)``: a chunk's results (a list; picklable).
    prepare : callable
        ``prepare()`` prepares a worker once (:class:`WarmUpPlugin`).
    key : str
        What ``prepare`` prepares, as text (names the plugin).
    address : str
        The scheduler address (checked).
    timeout : float
        Seconds to wait for the scheduler, and for a live worker whenever there is none.
    bar : object
        Progress bar (``step()`` per result).

    Returns
    -------
    list

    Raises
    ------
    RunError
        If the scheduler cannot be reached, no worker is alive for ``timeout`` seconds, or a
        chunk killed every worker it ran on.
    """
    client, owned = _connect(address, timeout)
    futures = []
    try:
        try:
            client.wait_for_workers(1, timeout=timeout)
        except TimeoutError as exc:
            raise _no_workers(address, timeout, sum(map(len, make_chunks(1)))) from exc
        client.register_plugin(WarmUpPlugin(prepare, key))
        chunks = make_chunks(max(_n_workers(client), 1))
        futures = client.map(task, chunks, pure=False)
        size = {f.key: len(c) for f, c in zip(futures, chunks, strict=True)}
        rows: list = []
        pending = list(futures)
        finished = threading.Event()  # set when a chunk finishes
        for f in futures:
            f.add_done_callback(lambda _: finished.set())
        alone_since = None  # since when the cluster has been seen without workers
        while pending:
            # sleep until a chunk finishes, or CHECK_S passes without one (then look for live
            # workers): waiting costs this process no CPU time while the chunks run
            finished.wait(CHECK_S)
            finished.clear()
            done: list = []  # in submission order
            waiting: list = []
            for f in pending:
                (done if f.done() else waiting).append(f)
            pending = waiting
            for f in done:
                try:
                    chunk_rows = f.result()
                except KilledWorker as exc:
                    raise RunError(
                        f"{size[f.key]} sweep case(s) killed every dask worker that ran them "
                        f"({exc}); run one with workers=1 to see why"
                    ) from exc
                for row in chunk_rows:
                    rows.append(row)
                    bar.step()
            if done or _n_workers(client) > 0:
                alone_since = None
                continue
            now = time.monotonic()
            alone_since = now if alone_since is None else alone_since
            if now - alone_since >= timeout:
                cases_left = sum(size[f.key] for f in pending)
                raise _no_workers(address, timeout, cases_left)
        return rows
    except BaseException:  # a failed sweep leaves no work behind
        if futures and client.status == "running":
            client.cancel(futures)
        raise
    finally:  # ... and no connection of its own (the user's client stays theirs)
        _release(address, client, owned)

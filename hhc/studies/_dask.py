"""Sweep cases on a ``dask.distributed`` cluster (imported only when a sweep has a dask address).

The cases go out in the chunks of :func:`hhc.studies.sweeps._chunks` (cases that share a plant
run on one worker), after a worker plugin has prepared every worker once (imports, rotor
structures; workers that join later, or that a nanny restarts, prepare themselves on start).
A worker lost mid-sweep is not an error: the scheduler reruns its chunks on the others (up to
its ``allowed-failures``).  A cluster without a live worker is: after ``timeout`` seconds with
none the sweep stops with a :class:`~hhc.errors.RunError` instead of waiting forever.
"""

from __future__ import annotations

import hashlib
import time

from dask.distributed import Client, KilledWorker, WorkerPlugin, as_completed

from hhc.errors import RunError

from .sweeps import _chunks, _run_chunk, _warm_up

__all__ = ["WarmUpPlugin", "run_sweep"]

#: seconds between looks for finished chunks, and between checks for live workers
POLL_S = 0.05
CHECK_S = 0.5


class WarmUpPlugin(WorkerPlugin):
    """Prepares a worker once for a sweep's cases (imports, rotor structures).

    Parameters
    ----------
    spec : object
        What to prepare (built by the sweep from its cases); its content names the plugin, so
        registering the same preparation again does not rerun it.
    """

    idempotent = True

    def __init__(self, spec) -> None:
        self.spec = spec
        digest = hashlib.sha1(repr(spec).encode()).hexdigest()[:12]
        self.name = f"hhc-sweep-warm-up-{digest}"

    def setup(self, worker) -> None:
        """Prepare ``worker`` (called once per worker process).

        Parameters
        ----------
        worker : distributed.Worker
            The worker (unused: the preparation is per process).
        """
        _warm_up(self.spec)


def _connect(address: str, timeout: float) -> Client:
    try:
        return Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise RunError(
            f"cannot connect to the dask scheduler at {address!r} within {timeout:g} s: {exc}; "
            "check the address (dask scheduler prints it) or give a longer --dask-timeout"
        ) from exc


def _n_workers(client: Client) -> int:
    return len(client.scheduler_info(n_workers=-1).get("workers", {}))


def _no_workers(address: str, timeout: float, left: int) -> RunError:
    return RunError(
        f"no live dask worker at {address} for {timeout:g} s ({left} sweep cases not run): "
        f"start workers ('dask worker {address}') or give a longer --dask-timeout / "
        "dask_timeout"
    )


def run_sweep(case_list, capacity: bool, address: str, timeout: float, spec, bar) -> list[dict]:
    """Run the cases on the scheduler at ``address``; the rows in completion order.

    Parameters
    ----------
    case_list : list of (Scenario, dict)
        The cases (:func:`hhc.studies.sweeps.cases`).
    capacity : bool
        Also compute each case's capacity.
    address : str
        The scheduler address (checked).
    timeout : float
        Seconds to wait for the scheduler, and for a live worker whenever there is none.
    spec : object
        The workers' preparation.
    bar : object
        Progress bar (``step()`` per row).

    Returns
    -------
    list of dict

    Raises
    ------
    RunError
        If the scheduler cannot be reached, no worker is alive for ``timeout`` seconds, or a
        chunk killed every worker it ran on.
    """
    client = _connect(address, timeout)
    futures = []
    try:
        try:
            client.wait_for_workers(1, timeout=timeout)
        except TimeoutError as exc:
            raise _no_workers(address, timeout, len(case_list)) from exc
        client.register_plugin(WarmUpPlugin(spec))
        chunks = _chunks(case_list, capacity, 2 * max(_n_workers(client), 1))
        futures = client.map(_run_chunk, chunks, pure=False)
        size = {f.key: len(c) for f, c in zip(futures, chunks, strict=True)}
        rows: list[dict] = []
        left = len(futures)
        ready = as_completed(futures, loop=client.loop)
        alone_since = None  # since when the cluster has been seen without workers
        checked = time.monotonic()
        while left:
            done = ready.next_batch(block=False)
            for f in done:
                left -= 1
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
            if done:
                alone_since = None
                continue
            time.sleep(POLL_S)
            now = time.monotonic()
            if now - checked < CHECK_S:
                continue
            checked = now
            if _n_workers(client) > 0:
                alone_since = None
                continue
            alone_since = now if alone_since is None else alone_since
            if now - alone_since >= timeout:
                cases_left = sum(size[f.key] for f in futures if not f.done())
                raise _no_workers(address, timeout, cases_left)
        return rows
    finally:
        if futures:
            client.cancel(futures)
        client.close()

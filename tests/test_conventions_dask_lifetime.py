"""A dask sweep's connection lives no longer than the user's cluster (issue 21, item 5).

A client kept between sweeps outlived the user's ``LocalCluster`` and, in a long-lived session
(``make docs``, a notebook), logged ``Failed to reconnect to scheduler after 60.00 seconds``
a minute after the cluster closed.  Now a sweep uses the user's own default ``Client`` when it
is connected to the same scheduler, and otherwise closes the client it opened when it ends.

The check: run a sweep with a short ``dask_timeout`` (a leaked client gives up reconnecting,
and logs the error, after that many seconds), close the cluster, wait three times that long and
look at what ``distributed.client`` logged.  Skipped without dask.
"""

from __future__ import annotations

import logging
import time

import pytest

from hhc.studies.scenario import default_study
from hhc.studies.sweeps import sweep

distributed = pytest.importorskip("dask.distributed")
from hhc.studies import dask_executor  # noqa: E402 (needs dask)

BASE = default_study().with_values({"controller.name": "hhc", "simulation.revolutions": 4})
TIMEOUT_S = 1.0


class _Records(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.DEBUG)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


@pytest.fixture
def client_log():
    logger = logging.getLogger("distributed.client")
    handler, level = _Records(), logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    yield handler.messages
    logger.removeHandler(handler)
    logger.setLevel(level)


def _cluster():
    return distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    )


def _reconnects(messages: list[str]) -> list[str]:
    return [m for m in messages if "connect" in m.lower()]


def test_sweep_on_an_address_leaves_no_client_behind(client_log):
    """Address only (no Client of the user's): the sweep's own client is closed with the
    sweep; closing the cluster afterwards logs nothing about reconnecting."""
    with _cluster() as cluster:
        before = set(cluster.scheduler.clients)
        res = sweep(
            BASE,
            {"mu": [0.0]},
            dask_address=cluster.scheduler_address,
            dask_timeout=TIMEOUT_S,
            progress=False,
        )
        assert res.backend == "dask" and len(res.rows) == 1
        assert not dask_executor._CLIENTS
        deadline = time.monotonic() + 5.0  # the scheduler drops the closed client's entry
        while set(cluster.scheduler.clients) - before and time.monotonic() < deadline:
            time.sleep(0.05)
        assert set(cluster.scheduler.clients) - before == set()
    time.sleep(3 * TIMEOUT_S)
    assert _reconnects(client_log) == []


def test_sweep_uses_the_users_client_and_leaves_it_open(client_log, monkeypatch):
    """With the user's default Client on the same scheduler the sweep opens no connection of
    its own and leaves the user's running; closing both afterwards logs no reconnect."""
    opened = []
    real = dask_executor.Client

    def counting(*args, **kwargs):
        opened.append(args)
        return real(*args, **kwargs)

    with _cluster() as cluster, distributed.Client(cluster) as mine:
        assert dask_executor.user_client(cluster.scheduler_address) is mine
        monkeypatch.setattr(dask_executor, "Client", counting)
        res = sweep(
            BASE,
            {"mu": [0.0]},
            dask_address=cluster.scheduler_address,
            dask_timeout=TIMEOUT_S,
            progress=False,
        )
        assert res.backend == "dask" and len(res.rows) == 1
        assert opened == [] and mine.status == "running"
        # another scheduler's address does not take the user's client
        assert dask_executor.user_client("tcp://127.0.0.1:1") is None
    time.sleep(3 * TIMEOUT_S)
    assert _reconnects(client_log) == []

"""
A parameter sweep on Dask
=========================

:func:`hhc.sweep` runs one closed loop per combination of the swept values, serially, on local
processes or on a ``dask.distributed`` cluster, with identical rows.  This sweeps the advance
ratio and the servoflap span for the clipped fixed-gain HHC on the servoflap.  It starts a
two-worker ``LocalCluster`` when Dask is installed (``pip install 'hhc[dask]'``); without Dask
it says so and runs the same sweep on a local process pool.  On a real cluster, pass its
scheduler address instead (``hhc sweep ... --dask tcp://HOST:8786``).

Run:  ``python examples/sweep_dask.py [OUTDIR]``
"""

from __future__ import annotations

import sys
from pathlib import Path

import hhc
from hhc.plotting.study import sweep_plot

OUT = Path(sys.argv[1] if len(sys.argv) > 1 else "out")
OUT.mkdir(parents=True, exist_ok=True)

BASE = hhc.default_study().with_values(
    {
        "controller.name": "hhc-clipped",
        "actuators.use": "servoflap",
        "simulation.revolutions": 30,
    }
)
GRID = {"mu": [0.0, 0.1, 0.2, 0.3, 0.4], "flap_span": ["0.6-0.8", "0.8-1.0"]}


def run_sweep():
    """The sweep on a local Dask cluster, or on local processes without Dask."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        print("dask is not installed (pip install 'hhc[dask]'): running on 2 local processes")
        return hhc.sweep(BASE, GRID, workers=2, progress=False)
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, dashboard_address=None, processes=True
        ) as cluster,
        Client(cluster),
    ):
        print(f"dask LocalCluster at {cluster.scheduler_address}, 2 workers")
        return hhc.sweep(BASE, GRID, dask_address=cluster.scheduler_address, progress=False)


if __name__ == "__main__":
    # %%
    # Ten cases; the table gives the reduction, the final vibration, the peak flap deflection
    # against its limit and the predicted loop radius of each.
    result = run_sweep()
    print(result.table())

    # %%
    # The 0.8-1.0 R flap is the less effective one (as the authority map shows): where it
    # can cancel the disturbance (mu <= 0.1) it needs 1.7-1.8 times the deflection of the
    # 0.6-0.8 R flap; from mu = 0.2 on it would need more than its 5 deg and the clipped HHC
    # holds it at the limit.
    sweep_plot(result, x="mu", y="peak_servoflap_deg").figure.savefig(OUT / "sweep_flap.png")

    # %%
    # The 0.6-0.8 R flap cancels the disturbance at every mu (a residual below 1e-5 % of the
    # open loop after 30 revolutions); the 0.8-1.0 R flap, at its limit, leaves 0.7 % at
    # mu = 0.2 and 15-24 % at mu = 0.3-0.4: the residual on a log axis.
    sweep_plot(result, x="mu").figure.savefig(OUT / "sweep_reduction.png")

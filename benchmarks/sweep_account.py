"""Where the CPU time of a sweep with 2 workers goes: an account of the 12- and 100-case sweeps.

The sweeps of ``bench_sweep.py`` (allocation, 60 revolutions, the default plants: LTI in
hover, periodic in forward flight) are run serially and on 2 workers (local processes, and a
local dask cluster of 2 processes when dask is installed) through the real ``sweep()``, with
``run_case`` wrapped so that every case reports, from the process that ran it, its CPU time
(``time.process_time``), the process, the pickled size of its row and which of the plant
caches it missed (a miss builds: the flap-independent shared block of a family, a plant).
From these:

* **serial CPU**: the parent's CPU time for the whole serial sweep, and the sum over cases;
* **per-worker CPU**: each worker's CPU over the sweep (``/proc``: the cases plus unpickling
  the tasks, pickling the rows and the pool's own work) and the sum of its cases;
* **duplication**: the shared blocks and plants built on more than one worker (a family or a
  plant cut between workers), and the CPU of the cases on workers beyond the serial sum;
* **parent overhead**: the parent's CPU time of the sweep with workers (set-up, chunking,
  pickling the tasks, receiving and sorting the rows), against the serial parent's set-up;
* **IPC bytes**: pickled bytes sent per case (the chunks' tasks) and received (the rows);
* **critical path** = the parent's CPU + the busiest worker's CPU, and the speed-up it
  implies: serial CPU / critical path (what two idle cores would give).

The dask sweeps run on a ``LocalCluster`` of 2 worker processes (profiler off, as
``bench_sweep.py``) through a ``Client`` this process holds, as a session that runs several
sweeps does (a sweep without one connects its own, ~0.1 s, and closes it); the cluster's
scheduler lives in this process, so its CPU time counts in the parent's.

CPU time is the figure a machine shared with other work disturbs least, so the account holds
on a busy machine where the wall-time speed-up does not (the load average is printed).

Run: ``python benchmarks/sweep_account.py [--cases 12 100] [--no-dask]`` (about 2 minutes), or
``python benchmarks/bench_sweep.py --account``.
"""

from __future__ import annotations

import argparse
import math
import os
import pickle
import sys
import time
from collections import Counter, defaultdict

#: the plant caches whose misses a case reports (a miss is a build)
_CACHES = ("_shared_block", "_discrete_plant", "_rotor_model")


def _misses() -> dict:
    from hhc.studies import scenario

    return {c: getattr(scenario, c).cache_info().misses for c in _CACHES}


def timed_case(scenario, cells, case, capacity=False):
    """``run_case`` and, in the row's ``_account`` cell, what running it cost this process."""
    from hhc.studies import sweeps

    # the sweep's own run_case (the parent patched its name; a dask worker did not)
    run_case = getattr(sweeps, "_account_run_case", sweeps.run_case)
    before = _misses()
    c, th = time.process_time(), time.thread_time()
    row = run_case(scenario, cells, case, capacity)
    cpu, thread = time.process_time() - c, time.thread_time() - th
    after = _misses()
    row["_account"] = {
        "pid": os.getpid(),
        "cpu": cpu,
        "thread_cpu": thread,
        "bytes": len(pickle.dumps(row)),
        "built": {k: after[k] - before[k] for k in _CACHES},
        "family": _family(scenario),
        "share": hash(scenario.flaps),
    }
    return row


def _family(scenario) -> str:
    return f"mu={scenario.flight.mu:g} {scenario.simulated_model}"


def _proc_cpu(pid: int) -> float:
    """User + system CPU time [s] of a process (``/proc``; nan where there is none)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return math.nan
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _patch() -> None:
    """Route ``sweep()``'s cases through :func:`timed_case` (before the workers fork)."""
    from hhc.studies import sweeps

    if not hasattr(sweeps, "_account_run_case"):
        sweeps._account_run_case = sweeps.run_case
        sweeps.run_case = timed_case


def chunks_before(tasks, parts: int) -> list:
    """The chunking this account replaced (kept to compare in the same run): ``2 x workers``
    chunks cut at equal shares of a case count weighting a periodic case 1.5 LTI cases,
    returned every other one first, whichever worker takes which."""
    from hhc.studies.executors import _family_key, _share_key

    parts = 2 * max(parts, 1)

    def weight(task) -> float:
        return 1.5 if task[0].simulated_model == "periodic" else 1.0

    groups: dict = {}
    for task in tasks:
        groups.setdefault(_share_key(task[0]), []).append(task)
    families: dict = {}
    for g in groups.values():
        families.setdefault(_family_key(g[0][0]), []).append(g)
    size = max(1, math.ceil(len(tasks) / parts))
    pieces = [g[k : k + size] for f in families.values() for g in f for k in range(0, len(g), size)]
    total = sum(weight(t) for t in tasks)
    out: list = []
    cur: list = []
    done = 0.0
    for piece in pieces:
        w = sum(weight(t) for t in piece)
        if cur and len(out) < parts - 1 and done + 0.5 * w > total * (len(out) + 1) / parts:
            out.append(cur)
            cur = []
        cur = cur + piece
        done += w
    if cur:
        out.append(cur)
    return out[0::2] + out[1::2]


def _worker_heap(before: bool) -> None:
    """A dask worker's heap and garbage collector as before this account's changes (the
    nanny's 64 KiB trim threshold, nothing frozen) or as now (run on each worker)."""
    import ctypes
    import gc

    from hhc.studies import dask_executor as de

    libc = ctypes.CDLL("libc.so.6")
    libc.mallopt(de._M_TRIM_THRESHOLD, 65536 if before else de._TRIM_THRESHOLD_MAX)
    if before:
        gc.unfreeze()
    else:
        gc.freeze()


class _Before:
    """Within the block, sweeps chunk as before (:func:`chunks_before`)."""

    def __enter__(self):
        from hhc.studies import executors

        self.saved = executors.chunks
        executors.chunks = chunks_before

    def __exit__(self, *exc):
        from hhc.studies import executors

        executors.chunks = self.saved


def _tasks_bytes(base, grid, parts: int) -> tuple[int, list[int]]:
    """Pickled bytes of the chunks the parent sends (``(run, chunk, share)`` per chunk)."""
    from hhc.studies import executors
    from hhc.studies.sweeps import cases, run_case

    case_list, _ = cases(base, grid)
    tasks = [(sc, cells, i, False) for i, (sc, cells) in enumerate(case_list)]
    share = executors.shares_maps(tasks)
    sizes = [len(pickle.dumps((run_case, c, share))) for c in executors.chunks(tasks, parts)]
    return len(tasks), sizes


def _one(n: int, backend: str, pids_of, run) -> dict:
    """One sweep of ``n`` cases: the parent's CPU and wall time, each worker's CPU, the rows."""
    pids = pids_of()
    before = {p: _proc_cpu(p) for p in pids}
    c, w = time.process_time(), time.perf_counter()
    res = run()
    parent, wall = time.process_time() - c, time.perf_counter() - w
    workers = {p: _proc_cpu(p) - before[p] for p in pids}
    assert len(res.rows) == n and not res.failures, res.failures[:1]
    return {"backend": backend, "parent": parent, "wall": wall, "workers": workers, "res": res}


def account(run: dict, serial: dict | None = None) -> dict:
    """The figures of one sweep (see the module docstring), against its ``serial`` run."""
    rows = run["res"].rows
    recs = [r["_account"] for r in rows]
    by_pid: dict[int, list] = defaultdict(list)
    for r in recs:
        by_pid[r["pid"]].append(r)
    out = {
        "backend": run["backend"],
        "cases": len(rows),
        "wall_s": run["wall"],
        "parent_cpu_s": run["parent"],
        "case_cpu_s": sum(r["cpu"] for r in recs),
        "row_bytes_per_case": sum(r["bytes"] for r in recs) / len(recs),
        "built": {k: sum(r["built"][k] for r in recs) for k in _CACHES},
    }
    if run["backend"] == "serial":
        out["critical_path_cpu_s"] = run["parent"]
        fam = defaultdict(list)
        for r in recs:
            fam[r["family"]].append(r)
        out["families"] = {
            k: {
                "cases": len(v),
                "cpu_s": sum(r["cpu"] for r in v),
                "first_case_cpu_s": v[0]["cpu"],
                "plain_case_cpu_s": sorted(
                    r["cpu"] for r in v if not r["built"]["_discrete_plant"]
                )[len([r for r in v if not r["built"]["_discrete_plant"]]) // 2]
                if any(not r["built"]["_discrete_plant"] for r in v)
                else math.nan,
            }
            for k, v in fam.items()
        }
        return out
    workers = {}
    for pid, rs in sorted(by_pid.items()):
        workers[pid] = {
            "cases": len(rs),
            "case_cpu_s": sum(r["cpu"] for r in rs),
            "case_thread_cpu_s": sum(r["thread_cpu"] for r in rs),
            "proc_cpu_s": run["workers"].get(pid, math.nan),
            "families": dict(Counter(r["family"] for r in rs)),
            "built": {k: sum(r["built"][k] for r in rs) for k in _CACHES},
        }
    out["workers"] = workers
    busiest = max(
        (w["proc_cpu_s"] if w["proc_cpu_s"] == w["proc_cpu_s"] else w["case_cpu_s"])
        for w in workers.values()
    )
    out["critical_path_cpu_s"] = run["parent"] + busiest
    fams = defaultdict(set)
    for r in recs:
        fams[r["family"]].add(r["pid"])
    out["families_on_both"] = sorted(k for k, v in fams.items() if len(v) > 1)
    if serial is not None:
        out["duplicated_cpu_s"] = out["case_cpu_s"] - serial["case_cpu_s"]
        out["duplicated_builds"] = {k: out["built"][k] - serial["built"][k] for k in _CACHES}
        out["parent_overhead_cpu_s"] = run["parent"] - (
            serial["parent_cpu_s"] - serial["case_cpu_s"]
        )
        out["speedup_cpu"] = serial["parent_cpu_s"] / out["critical_path_cpu_s"]
        out["speedup_balanced_cpu"] = serial["parent_cpu_s"] / (
            run["parent"] + sum(w["proc_cpu_s"] for w in workers.values()) / len(workers)
        )
        out["speedup_wall"] = serial["wall_s"] / run["wall"]
    return out


def _local(n, base, grid):
    from hhc.studies import executors
    from hhc.studies.sweeps import sweep

    def pids():
        return sorted(executors._POOL[0][0]._processes or ()) if executors._POOL else []

    return _one(n, "processes", pids, lambda: sweep(base, grid, workers=2, progress=False))


def _best_of(best: dict, accs: dict) -> None:
    for k, a in accs.items():
        if k not in best or a["critical_path_cpu_s"] < best[k]["critical_path_cpu_s"]:
            best[k] = a


def measure(ns=(12, 100), dask: bool = True, repeat: int = 2, before: bool = True) -> dict:
    """The account of each sweep size, serial, on 2 local workers and on 2 dask workers; of
    ``repeat`` runs each (serial and workers interleaved), the one with the shortest critical
    path; with ``before``, interleaved with the same sweeps chunked as before
    (:func:`chunks_before`; on dask also with the worker heap as before, :func:`_worker_heap`).
    The dask runs come after the local ones: a ``LocalCluster``'s scheduler lives in
    this process, and its CPU time would count in the local runs' parent."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import bench_sweep as bs

    from hhc.studies.executors import shutdown_workers
    from hhc.studies.sweeps import sweep

    _patch()
    load = [os.getloadavg()]
    sweep(bs._base(), bs._grid(1), workers=1, progress=False)  # imports, rotor structure
    shutdown_workers()
    sweep(bs._base(), bs._grid(12), workers=2, progress=False)  # starts the kept workers
    out: dict = {n: {} for n in ns}

    def serial(n):
        b = bs._base()
        return _one(n, "serial", list, lambda: sweep(b, bs._grid(n), workers=1, progress=False))

    try:
        for n in ns:
            for _ in range(repeat):
                ser = account(serial(n))
                _best_of(out[n], {"serial": ser})
                _best_of(out[n], {"processes": account(_local(n, bs._base(), bs._grid(n)), ser)})
                if before:
                    with _Before():
                        run = _local(n, bs._base(), bs._grid(n))
                    _best_of(out[n], {"processes, before": account(run, ser)})
            cases_n, sizes = _tasks_bytes(bs._base(), bs._grid(n), 2)
            out[n]["task_bytes_per_case"] = sum(sizes) / cases_n
    finally:
        shutdown_workers()
    if dask:
        try:
            import cloudpickle
            import dask as dask_mod
            from dask.distributed import Client, LocalCluster
        except ImportError:
            dask = False
    if dask:
        cloudpickle.register_pickle_by_value(sys.modules[__name__])
        with (
            dask_mod.config.set({"distributed.worker.profile.enabled": False}),
            LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            Client(cluster) as client,  # the sweeps' client, as a session keeps one
        ):
            pids = sorted(client.run(os.getpid).values())
            addr = cluster.scheduler_address
            sweep(bs._base(), bs._grid(1), dask_address=addr, progress=False)  # prepares

            def on_dask(n):
                b, g = bs._base(), bs._grid(n)
                return _one(
                    n, "dask", lambda: pids, lambda: sweep(b, g, dask_address=addr, progress=False)
                )

            for n in ns:
                for _ in range(repeat):
                    client.run(_worker_heap, False)
                    _best_of(out[n], {"dask": account(on_dask(n), out[n]["serial"])})
                    if before:
                        client.run(_worker_heap, True)
                        with _Before():
                            run = on_dask(n)
                        _best_of(out[n], {"dask, before": account(run, out[n]["serial"])})
            client.run(_worker_heap, False)
    load.append(os.getloadavg())
    out["load_average_before_after"] = load
    return out


def format_account(acc: dict) -> str:
    lines = []
    for n, best in acc.items():
        if not isinstance(n, int):
            continue
        s = best["serial"]
        lines.append(
            f"== {n} cases: serial CPU {s['parent_cpu_s']:.3f} s (cases {s['case_cpu_s']:.3f} s,"
            f" set-up and assembly {s['parent_cpu_s'] - s['case_cpu_s']:.3f} s), wall "
            f"{s['wall_s']:.3f} s; builds {s['built']}"
        )
        for fam, f in s["families"].items():
            lines.append(
                f"   family {fam:<18} {f['cases']:>3} cases {f['cpu_s']:.3f} s CPU, first case "
                f"{f['first_case_cpu_s']:.3f} s, median plain case {f['plain_case_cpu_s']:.4f} s"
            )
        lines.append(
            f"   IPC: tasks {best['task_bytes_per_case']:.0f} B/case sent, rows "
            f"{s['row_bytes_per_case']:.0f} B/case back"
        )
        for k in ("processes", "processes, before", "dask", "dask, before"):
            if k not in best:
                continue
            a = best[k]
            lines.append(
                f"-- {k}: critical path {a['critical_path_cpu_s']:.3f} s CPU -> speed-up "
                f"{a['speedup_cpu']:.2f} x (balanced {a['speedup_balanced_cpu']:.2f} x; wall "
                f"{a['wall_s']:.3f} s, {a['speedup_wall']:.2f} x)"
            )
            lines.append(
                f"   parent CPU {a['parent_cpu_s']:.3f} s (overhead over serial set-up "
                f"{a['parent_overhead_cpu_s']:+.3f} s); duplicated case CPU "
                f"{a['duplicated_cpu_s']:+.3f} s, builds {a['duplicated_builds']}; families on "
                f"both workers: {', '.join(a['families_on_both']) or 'none'}"
            )
            for pid, w in a["workers"].items():
                lines.append(
                    f"   worker {pid}: {w['cases']:>3} cases, {w['case_cpu_s']:.3f} s in cases "
                    f"({w['case_thread_cpu_s']:.3f} s in its thread), "
                    f"{w['proc_cpu_s']:.3f} s process; {w['families']}"
                )
    la = acc["load_average_before_after"]
    lines.append(f"load average before {la[0][0]:.2f}, after {la[1][0]:.2f}")
    return "\n".join(lines)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, nargs="+", default=[12, 100], choices=(12, 100))
    p.add_argument("--no-dask", action="store_true")
    p.add_argument("--repeat", type=int, default=2)
    p.add_argument("--no-before", action="store_true", help="skip the runs chunked as before")
    a = p.parse_args(argv)
    acc = measure(tuple(a.cases), dask=not a.no_dask, repeat=a.repeat, before=not a.no_before)
    print(format_account(acc))


if __name__ == "__main__":
    main()

"""Sweep benchmark: the marginal cost of a case, the speed-up of local workers, the scaling.

The sweep of issue 13: mu (0, 0.1, 0.2, 0.3, 0.4) x flap span (10 spans of 0.2 R, inboard
edges 0.35-0.80) x actuators (servoflap, both) = 100 cases of the default study with the
flap-limited allocation, 60 revolutions x 64 steps (forward flight on the periodic rotor,
hover on the LTI model, the defaults).  Timed in the same run against the baseline, one
open-loop ``control.forced_response`` of the default study's LTI plant (model CH-47, mu = 0.2,
servoflap) over 500 revolutions x 64 steps.

Every serial figure, the kept workers' and the baseline are timed in turn (interleaved, best
of several), in wall time and in CPU time (``time.process_time``; for the workers, this
process's plus the busiest worker's, from ``/proc``): on a machine shared with other work the
CPU time is the figure it disturbs least, and both are reported.

* **marginal serial cost per case** = (T(100 cases) - T(1 case)) / 99 in one process whose
  imports and rotor structure are done (what every further case costs); target <= 0.2 x the
  baseline.  Every timed sweep uses its own blade loading (C_T/sigma = 0.1 + k 1e-6), so no
  plant is reused from an earlier repetition; within a sweep the cases share what they share.
* **speed-up with 2 local workers** at 12 and 100 cases: serial time / time with
  ``workers=2`` (reported as the ratio of the time with workers to the serial time, target
  <= 1 / speed-up), both in a prepared process, the workers kept from an earlier sweep (the
  issue's "workers initialized once and reused"; targets >= 1.4 x and >= 1.7 x), and with the
  workers started for the timed sweep (forked from the prepared process).  Best of 7 (12
  cases) or 3 (100 cases) runs of each.
* **scaling curve**: wall time and time per case for 1-400 cases with 1 and 2 workers (200
  and 400 cases add servoflap limits of 4-7 deg: cases that share their plant).
* the same 100 cases on the LTI plant (``plant.model = "lti"``) for comparison.
* the speed-ups at 12 and 100 cases on a local dask cluster of 2 worker processes, prepared
  once by a first sweep (with dask installed), started with the workers' statistical profiler
  off (``distributed.worker.profile.enabled = False``: its stack sample every 10 ms made a
  case ~25 % slower in a worker than in a plain process, measured in CPU time), through a
  ``Client`` held for all the sweeps; wall time and CPU critical path (this process, which
  hosts the cluster's scheduler, plus the busiest worker).

Speed-ups need two idle cores: run with nothing else on the machine (``uptime`` before and
after is printed).

The chunks of cases go one per worker, cut by a cost model fit from measured per-case CPU
times (:func:`hhc.studies.executors.chunks`); ``python benchmarks/bench_sweep.py --account``
(``benchmarks/sweep_account.py``) tells where the 2-worker sweeps' CPU time goes: per worker,
duplicated builds, the parent's share, the bytes sent, the critical path.

Run: ``python benchmarks/bench_sweep.py`` (about 3 minutes).
"""

from __future__ import annotations

import itertools
import math
import os
import time

import numpy as np
from _timing import best_and_median, figure

MUS = [0.0, 0.1, 0.2, 0.3, 0.4]
SPANS = [f"{r:.2f}-{r + 0.2:.2f}" for r in np.arange(0.35, 0.801, 0.05)]
ACTUATORS = ["servoflap", "both"]
LIMITS = [4.0, 5.0, 6.0, 7.0]
CURVE = (1, 12, 25, 50, 100, 200, 400)
TARGETS = {"marginal": 0.2, "speedup_12": 1.4, "speedup_100": 1.7}
_counter = itertools.count(1)


def _grid(n: int) -> dict:
    """The n-case grid (first key slowest)."""
    two = ["0.60-0.80", "0.80-1.00"]
    grids = {
        1: {"mu": [0.2], "flap_span": two[:1], "actuators": ["servoflap"]},
        12: {"mu": [0.1, 0.2, 0.3], "flap_span": two, "actuators": ACTUATORS},
        25: {"mu": MUS, "flap_span": SPANS[:5], "actuators": ["servoflap"]},
        50: {"mu": MUS, "flap_span": SPANS[:5], "actuators": ACTUATORS},
        100: {"mu": MUS, "flap_span": SPANS, "actuators": ACTUATORS},
    }
    if n in (200, 400):
        return grids[100] | {"servoflap_limit_deg": LIMITS[: n // 100]}
    return grids[n]


def _base(model: str = "auto"):
    """The default study with the allocation, on a blade loading no earlier sweep used."""
    from hhc.studies.scenario import default_study

    ct = 0.1 + 1e-6 * next(_counter)
    return default_study().with_values(
        {"controller.name": "allocation", "flight.ct_sigma": ct, "plant.model": model}
    )


def _sweep_time(n: int, workers: int, model: str = "auto") -> float:
    return _sweep_times(n, workers, model)[0]


def _sweep_times(n: int, workers: int, model: str = "auto") -> tuple[float, float]:
    """Wall and CPU time [s] of one sweep of ``n`` cases; the CPU time is this process's
    (serial) or this process's plus the busiest worker's (the critical path, Linux only:
    ``nan`` elsewhere), the figure a shared machine disturbs least."""
    from hhc.studies.sweeps import sweep

    base = _base(model)
    pids = _worker_pids() if workers > 1 else []
    before = [_proc_cpu(p) for p in pids]
    c, t = time.process_time(), time.perf_counter()
    res = sweep(base, _grid(n), workers=workers, progress=False)
    dt, cpu = time.perf_counter() - t, time.process_time() - c
    assert len(res.rows) == n and not res.failures
    if workers > 1:
        busy = [_proc_cpu(p) - b for p, b in zip(pids, before, strict=True)]
        cpu = cpu + max(busy) if busy and pids == _worker_pids() else math.nan
    return dt, cpu


def _worker_pids() -> list[int]:
    """The kept local pool's worker processes (none before the first sweep with workers)."""
    from hhc.studies import executors

    if not executors._POOL:
        return []
    return sorted(executors._POOL[0][0]._processes or ())


def _proc_cpu(pid: int) -> float:
    """User + system CPU time [s] of a process (``/proc``; nan where there is none)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return math.nan
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _best(fn, repeat: int) -> float:
    return min(fn() for _ in range(repeat))


def _interleaved(runs: dict, repeats: dict) -> dict:
    """Best wall and best CPU time of each of ``runs`` (name -> callable giving (wall, cpu)),
    run in turn ``repeats[name]`` times, interleaved so that a change in the machine's load
    affects every figure and its baseline alike."""
    best = {k: [math.inf, math.inf] for k in runs}
    for r in range(max(repeats.values())):
        for k, fn in runs.items():
            if r < repeats[k]:
                wall, cpu = fn()
                best[k] = [min(best[k][0], wall), min(best[k][1], cpu)]
    return best


def _dask_times() -> dict:
    """Best wall time and best CPU critical path [s] of the 12- and 100-case sweeps on a local
    dask cluster of 2 worker processes (1 thread each), prepared by a first sweep, through a
    ``Client`` held as a session that runs several sweeps holds one (without one, each sweep
    connects its own, ~0.1 s); {} without dask.  The critical path is this process's CPU time
    (the client's, and the scheduler's: a ``LocalCluster``'s lives here) plus the busiest
    worker's (``/proc``)."""
    try:
        import dask
        from dask.distributed import Client, LocalCluster
    except ImportError:
        return {}
    from hhc.studies.executors import shutdown_workers
    from hhc.studies.sweeps import sweep

    def timed(n, address, pids):
        base = _base()
        before = [_proc_cpu(p) for p in pids]
        c, t = time.process_time(), time.perf_counter()
        res = sweep(base, _grid(n), dask_address=address, progress=False)
        dt, cpu = time.perf_counter() - t, time.process_time() - c
        assert len(res.rows) == n and not res.failures
        busy = [_proc_cpu(p) - b for p, b in zip(pids, before, strict=True)]
        return dt, cpu + max(busy)

    with (
        dask.config.set({"distributed.worker.profile.enabled": False}),
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        address = cluster.scheduler_address
        pids = sorted(client.run(os.getpid).values())
        timed(1, address, pids)  # prepares the workers
        out = {}
        for n in (12, 100):
            runs = [timed(n, address, pids) for _ in range(7 if n < 100 else 3)]
            out[n] = (min(r[0] for r in runs), min(r[1] for r in runs))
        shutdown_workers()
    return out


def _baseline():
    """One open-loop forced response, 500 rev x 64 steps, as a callable giving (wall, cpu)."""
    import control

    from hhc.core.plant import make_plant
    from hhc.models import FlightCondition, rotor_structure

    plant = make_plant(
        rotor_structure("ch47-model"), FlightCondition(mu=0.2), actuators="servoflap"
    )
    sys_ = plant.state_space()
    t = np.arange(500 * 64 + 1) * 2 * np.pi / 64
    u = np.sin(3 * t)[None, :].repeat(sys_.ninputs, axis=0)

    def once():
        c, w = time.process_time(), time.perf_counter()
        control.forced_response(sys_, t, u)
        return time.perf_counter() - w, time.process_time() - c

    return once


def baseline_forced_response() -> tuple[float, float]:
    """Best and median [s] of one open-loop forced response, 500 rev x 64 steps."""
    once = _baseline()
    return best_and_median(once, 5)


def run() -> dict:
    """Every figure of the module docstring (times in seconds)."""
    from hhc.studies.executors import shutdown_workers

    load_before = os.getloadavg()
    base = _baseline()
    base()
    _sweep_time(1, 1)  # imports, rotor structure
    shutdown_workers()
    _sweep_time(12, 2)  # starts the kept workers
    # every serial figure, the kept workers' and the baseline in turn
    best = _interleaved(
        {
            "base": base,
            "one": lambda: _sweep_times(1, 1),
            "s12": lambda: _sweep_times(12, 1),
            "k12": lambda: _sweep_times(12, 2),
            "s100": lambda: _sweep_times(100, 1),
            "k100": lambda: _sweep_times(100, 2),
            "lti1": lambda: _sweep_times(1, 1, "lti"),
            "lti100": lambda: _sweep_times(100, 1, "lti"),
        },
        {"base": 7, "one": 5, "s12": 7, "k12": 7, "s100": 3, "k100": 3, "lti1": 3, "lti100": 2},
    )
    wall = {k: v[0] for k, v in best.items()}
    cpu = {k: v[1] for k, v in best.items()}
    t1 = wall["one"]
    serial = {12: wall["s12"], 100: wall["s100"]}
    kept = {12: wall["k12"], 100: wall["k100"]}

    def fresh(n):
        shutdown_workers()
        return _sweep_time(n, 2)

    started = {n: _best(lambda n=n: fresh(n), 7 if n < 100 else 3) for n in (12, 100)}
    curve = []
    for n in CURVE:
        ts = {1: t1 if n == 1 else serial.get(n), 2: None}
        if ts[1] is None:
            ts[1] = _best(lambda n=n: _sweep_time(n, 1), 1 if n > 100 else 3)
        ts[2] = kept.get(n) or _best(lambda n=n: _sweep_time(n, 2), 1 if n > 100 else 3)
        curve.append({"cases": n, "serial_s": ts[1], "two_workers_s": ts[2]})
    shutdown_workers()
    on_dask = _dask_times()
    return {
        "baseline_forced_response_s": {"best": wall["base"], "cpu": cpu["base"]},
        "one_case_s": t1,
        "serial_s": serial,
        "marginal_s": (wall["s100"] - t1) / 99,
        "marginal_lti_s": (wall["lti100"] - wall["lti1"]) / 99,
        "cpu_s": {
            "baseline": cpu["base"],
            "one_case": cpu["one"],
            "serial": {12: cpu["s12"], 100: cpu["s100"]},
            "two_kept_workers_critical_path": {12: cpu["k12"], 100: cpu["k100"]},
            "marginal": (cpu["s100"] - cpu["one"]) / 99,
            "marginal_lti": (cpu["lti100"] - cpu["lti1"]) / 99,
        },
        "two_kept_workers_s": kept,
        "two_started_workers_s": started,
        "dask_two_workers_s": {n: v[0] for n, v in on_dask.items()},
        "dask_two_workers_critical_path_cpu_s": {n: v[1] for n, v in on_dask.items()},
        "scaling": curve,
        "load_average_before_after": [list(load_before), list(os.getloadavg())],
        "cpu_count": os.cpu_count(),
    }


def figures(r: dict) -> list[dict]:
    """The headline figures: the marginal cost per case against one forced response, and the
    wall time with 2 workers against the serial one (a speed-up S is a ratio 1 / S)."""
    base = r["baseline_forced_response_s"]["best"]
    fr = "control.forced_response 500 rev x 64 steps"
    out = [
        figure(
            "sweep: marginal serial cost per case (100 cases, allocation, 60 rev)",
            r["marginal_s"],
            "s",
            baseline=base,
            baseline_label=fr,
            target=TARGETS["marginal"],
            note="default plants: periodic for mu > 0",
        ),
        figure(
            "sweep: marginal serial cost per case, LTI plants",
            r["marginal_lti_s"],
            "s",
            baseline=base,
            baseline_label=fr,
            target=TARGETS["marginal"],
            note="plant.model = lti",
        ),
    ]
    cpu = r.get("cpu_s")
    if cpu:  # CPU time: what a machine shared with other work disturbs least
        fr_cpu = f"{fr}, CPU time"
        out += [
            figure(
                "sweep: marginal serial CPU time per case (100 cases, allocation, 60 rev)",
                cpu["marginal"],
                "s",
                baseline=cpu["baseline"],
                baseline_label=fr_cpu,
                target=TARGETS["marginal"],
                note="default plants: periodic for mu > 0; CPU time",
            ),
            figure(
                "sweep: marginal serial CPU time per case, LTI plants",
                cpu["marginal_lti"],
                "s",
                baseline=cpu["baseline"],
                baseline_label=fr_cpu,
                target=TARGETS["marginal"],
                note="plant.model = lti; CPU time",
            ),
        ]
        ser = {int(k): v for k, v in cpu["serial"].items()}
        paths = (
            ("2 kept local workers", cpu["two_kept_workers_critical_path"]),
            ("2 prepared dask workers", r.get("dask_two_workers_critical_path_cpu_s", {})),
        )
        for label, crit in paths:
            for n, t in sorted((int(k), v) for k, v in crit.items()):
                if t == t:  # nan without /proc
                    out.append(
                        figure(
                            f"sweep: {n} cases on {label}, CPU critical path",
                            t,
                            "s",
                            baseline=ser[n],
                            baseline_label="the same sweep serially, CPU time",
                            target=1.0 / TARGETS[f"speedup_{n}"],
                            note=f"speed-up {ser[n] / t:.2f} x (this process + busiest worker)",
                        )
                    )
    pools = (
        ("2 kept local workers", r["two_kept_workers_s"], True),
        ("2 local workers started for the sweep", r["two_started_workers_s"], False),
        ("2 prepared dask workers (LocalCluster)", r["dask_two_workers_s"], True),
    )
    serial = {int(k): v for k, v in r["serial_s"].items()}  # (keys are str after JSON)
    for label, times, judged in pools:
        for n, t in sorted((int(k), v) for k, v in times.items()):
            out.append(
                figure(
                    f"sweep: {n} cases on {label}",
                    t,
                    "s",
                    baseline=serial[n],
                    baseline_label="the same sweep serially",
                    target=1.0 / TARGETS[f"speedup_{n}"] if judged else None,
                    note=f"speed-up {serial[n] / t:.2f} x",
                )
            )
    return out


def format_table(results: dict) -> str:
    lines = [
        f"baseline: control.forced_response, 500 rev x 64 steps: "
        f"{1e3 * results['baseline_forced_response_s']['best']:.1f} ms best wall, "
        f"{1e3 * results['baseline_forced_response_s']['cpu']:.1f} ms best CPU",
        f"{'figure':<62} {'value':>9} {'baseline':>9} {'ratio':>6} {'target':>6}",
    ]
    for f in figures(results):
        tgt = "-" if f["target"] is None else f"{f['target']:.3g}"
        verdict = "" if f["pass"] is None else ("ok" if f["pass"] else "MISSED")
        lines.append(
            f"{f['name']:<62} {f['value']:>9.4f} {f['baseline']:>9.4f} {f['ratio']:>6.3f} "
            f"{tgt:>6} {verdict} {f['note']}"
        )
    lines.append("scaling (wall s; ms per case; speed-up)")
    head = ("cases", "1 worker", "2 workers", "ms/case 1", "ms/case 2", "speed-up")
    lines.append(" ".join(f"{h:>10}" for h in head))
    for c in results["scaling"]:
        n, a, b = c["cases"], c["serial_s"], c["two_workers_s"]
        cells = (f"{n}", f"{a:.3f}", f"{b:.3f}", f"{1e3 * a / n:.1f}", f"{1e3 * b / n:.1f}")
        lines.append(" ".join(f"{c:>10}" for c in (*cells, f"{a / b:.2f}")))
    la = results["load_average_before_after"]
    lines.append(
        f"load average before {la[0][0]:.2f}, after {la[1][0]:.2f} ({results['cpu_count']} CPUs)"
    )
    return "\n".join(lines)


if __name__ == "__main__":
    import sys

    if "--account" in sys.argv[1:]:  # where the CPU time of the 2-worker sweeps goes
        import sweep_account

        sweep_account.main([a for a in sys.argv[1:] if a != "--account"])
    else:
        print(format_table(run()))

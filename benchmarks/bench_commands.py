"""Whole-command times of ``hhc``: every command against the imports it needs, and the plotting
share of ``hhc demo`` (the ``make demo`` job).

Each command runs as a user runs it, the ``hhc`` entry point in a fresh process (best and
median of ``REPEAT`` runs after one warm-up run), with the threading of ``make demo``
(``OMP_NUM_THREADS=1``, ``OPENBLAS_NUM_THREADS=1``, ``MPLBACKEND=Agg``) and byte-code caching
on, as in a normal installation (``PYTHONDONTWRITEBYTECODE`` is dropped: without it every hhc
module is compiled again in every process, ~0.1 s).  Baselines, timed in the same run:
``python -c "import control, cvxpy"`` for a command that needs python-control or cvxpy (target
<= 1.5 x) and ``python -c "import numpy, scipy"`` for one that needs neither (target <= 1.5 x).
What a command needs is what it imports (``-X importtime``, column ``imported``; both
libraries are imported only where used): since the allocation is posed in cvxpy and compiled
from it (issue 20 item 3), the commands that run it (``compare``, ``demo``, the allocation
scenario) import cvxpy again and are measured against ``import control, cvxpy``.  The commands
that needed python-control and cvxpy in the first release (the LQG loops, ``compare``,
``demo``) also get their ratio to ``import control, cvxpy`` (column ``/ctl+cvx``), whatever
they import today.

The ratio to ``python -c "import numpy, scipy.linalg"`` (column ``/linalg``) is printed
beside: scipy.linalg, which every computing command needs, alone costs about as much as
``import numpy, scipy`` (scipy's submodules load lazily), so it shows what is left to the
command itself.

The plotting share of ``hhc demo`` is the wall time of its ``write_plots`` call (measured inside
the process) over the whole process's wall time; target <= 25 %.  Its CPU share (the call's
CPU time over the process's) is printed beside: it does not depend on what else the machine
runs.  The import of the plotting modules (matplotlib, before the call) is reported apart.  The demo
writes ``demo.json`` in a forked child while it draws the figures (:mod:`hhc.cli._overlap`), so
the plotting share is the wall time of drawing with the JSON written beside; the split of the
whole demo (the comparison, the figures with the JSON, start-up and imports) is printed too.
The demo runs as the ``hhc`` program (:func:`hhc.cli.program`), which ends without the
interpreter's teardown; the baseline ``python -c`` pays its own.

The load average before and after is printed: whole-process times on a shared machine are only
meaningful when nothing else runs.

Run: ``python benchmarks/bench_commands.py`` (about 2 minutes); ``python
benchmarks/bench_commands.py --demo`` times only the demo against ``import control, cvxpy``,
alternately in one run (``REPEAT=N`` runs of each, default 5).
"""

from __future__ import annotations

import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _timing import figure

ROOT = Path(__file__).resolve().parents[1]
REPEAT = 5
TARGET_RATIO = 1.5
TARGET_PLOT_SHARE = 0.25

#: (label, arguments, needed python-control or cvxpy in the first release: the allocation was
#: solved through cvxpy, the LQG designed with python-control)
COMMANDS = (
    ("--help", "--help", False),
    ("modes", "modes --rotor ch47-model", False),
    ("authority", "authority --rotor ch47-model --mu 0.2", False),
    ("lti-error", "lti-error --rotor ch47-model --mu 0 0.2", False),
    ("run open_loop", "run examples/open_loop.toml", False),
    ("run hover_servoflap_hhc", "run examples/hover_servoflap_hhc.toml", False),
    ("run forward_flight_allocation", "run examples/forward_flight_allocation.toml", True),
    ("run identified_hhc_drift", "run examples/identified_hhc_drift.toml", False),
    ("run swashplate_lqg", "run examples/swashplate_lqg.toml", True),
    ("compare (no LQG)", "compare --controllers hhc-clipped hhc-rls allocation", True),
    ("compare", "compare", True),
    ("demo", "demo --out {tmp}/demo", True),
    ("sweep mu x3", "sweep --param mu 0 0.1 0.2 --workers 1 --no-progress", False),
    ("bode (plot)", "bode --rotor ch47-model --input servoflap --mu 0 0.2 -o {tmp}/b.png", False),
)

#: ``hhc demo`` (the program itself, :func:`hhc.cli.program`) with its write_plots call timed,
#: wall and CPU (printed on stderr as PLOTS_S=... PLOTS_CPU_S=...), the import of the plotting
#: modules (matplotlib), which the demo pays too (IMPORT_S=... IMPORT_CPU_S=...), and the
#: split of the rest: the comparison (COMPARE_S) and the demo's files (WRITE_S: the figures
#: drawn while a forked child writes demo.json)
_DEMO_PROBE = """
import sys, time
t, c = time.perf_counter(), time.process_time()
import hhc.plotting.study as ps
print(f"IMPORT_S={time.perf_counter() - t:.6f} IMPORT_CPU_S={time.process_time() - c:.6f}",
      file=sys.stderr)
def phase(module, name, label):
    orig = getattr(module, name)
    def timed(*a, **k):
        t, c = time.perf_counter(), time.process_time()
        try:
            return orig(*a, **k)
        finally:
            print(f"{label}_S={time.perf_counter() - t:.6f} "
                  f"{label}_CPU_S={time.process_time() - c:.6f}", file=sys.stderr)
    setattr(module, name, timed)
phase(ps, "write_plots", "PLOTS")
import hhc.cli.study as st, hhc.studies.comparison as sc
phase(sc, "compare", "COMPARE")
phase(st, "write_demo_files", "WRITE")
from hhc.cli import program  # the hhc program itself: its end without teardown too
sys.exit(program(["demo", "--out", sys.argv[1]]))
"""


def _env() -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg")
    return env


def _hhc() -> str:
    exe = Path(sys.executable).parent / "hhc"
    return str(exe) if exe.exists() else "hhc"


def _wall(argv, repeat: int = REPEAT) -> tuple[float, float]:
    """Best and median wall time [s] of a fresh process, after one warm-up run."""
    env = _env()
    subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, check=True)
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, check=True)
        ts.append(time.perf_counter() - t)
    return min(ts), float(np.median(ts))


def _imported(argv) -> set[str]:
    """Which of python-control, cvxpy, matplotlib the command imported (``-X importtime``)."""
    code = "import sys; from hhc.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", code, *argv[1:]],
        cwd=ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        check=True,
    )
    names = set(re.findall(r"\|\s*(\w+)\s*$", proc.stderr, re.M))
    return {m for m in ("control", "cvxpy", "matplotlib") if m in names}


def _timed_process(argv, env) -> tuple[float, float, str]:
    """Wall and CPU time (user + system, of the process and its children) [s] of one fresh
    process, and its stderr."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    proc = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc.stderr


def _demo_plot_share(tmp: str, repeat: int = REPEAT) -> dict:
    """The demo (with its plotting timed inside) and ``python -c "import control, cvxpy"``
    run alternately, ``repeat`` times each after one warm-up of each: the plotting share and
    the demo's ratio to the baseline, by wall and by CPU time, from the same run."""
    env = _env()
    argv = [sys.executable, "-c", _DEMO_PROBE, f"{tmp}/probe"]
    base_argv = [sys.executable, "-c", "import control, cvxpy"]
    runs, base = [], []
    for i in range(repeat + 1):
        b_wall, b_cpu, _ = _timed_process(base_argv, env)
        wall, cpu, err = _timed_process(argv, env)
        got = {k: float(v) for k, v in re.findall(r"(\w+_S)=([0-9.]+)", err)}
        if i:  # the first run of each warms up
            runs.append((wall, cpu, got))
            base.append((b_wall, b_cpu))
    med = lambda xs: float(np.median(xs))  # noqa: E731
    wall, cpu = [r[0] for r in runs], [r[1] for r in runs]
    plots = [r[2]["PLOTS_S"] for r in runs]
    plots_cpu = [r[2]["PLOTS_CPU_S"] for r in runs]
    imports_cpu = [r[2]["IMPORT_CPU_S"] for r in runs]
    compare_s = [r[2]["COMPARE_S"] for r in runs]
    write_s = [r[2]["WRITE_S"] for r in runs]
    fastest = int(np.argmin(wall))  # the run least disturbed by the machine
    return {
        "share_median": med([p / t for p, t in zip(plots, wall, strict=True)]),
        "share_of_fastest_run": plots[fastest] / wall[fastest],
        "cpu_share_median": med([p / t for p, t in zip(plots_cpu, cpu, strict=True)]),
        "plotting_import_cpu_share_median": med(
            [p / t for p, t in zip(imports_cpu, cpu, strict=True)]
        ),
        "plots_s_median": med(plots),
        "plots_cpu_s_median": med(plots_cpu),
        "plotting_import_cpu_s_median": med(imports_cpu),
        "compare_s_median": med(compare_s),
        "write_s_median": med(write_s),
        "rest_s_median": med([t - a - b for t, a, b in zip(wall, compare_s, write_s, strict=True)]),
        "total_s_median": med(wall),
        "total_cpu_s_median": med(cpu),
        "total_s_best": min(wall),
        "total_cpu_s_best": min(cpu),
        "baseline_s_best": min(b[0] for b in base),
        "baseline_cpu_s_best": min(b[1] for b in base),
        "ratio_best": min(wall) / min(b[0] for b in base),
        "cpu_ratio_best": min(cpu) / min(b[1] for b in base),
        "ratio_median": med(wall) / med([b[0] for b in base]),
        "cpu_ratio_median": med(cpu) / med([b[1] for b in base]),
    }


def format_demo(d: dict) -> str:
    """The demo's plotting share and its ratio to ``import control, cvxpy`` (one run)."""
    return "\n".join(
        [
            f"hhc demo plotting share: median {100 * d['share_median']:.1f} % of the wall time "
            f"(fastest run {100 * d['share_of_fastest_run']:.1f} %; plots "
            f"{d['plots_s_median']:.2f} s of {d['total_s_median']:.2f} s), "
            f"{100 * d['cpu_share_median']:.1f} % of the CPU time ({d['plots_cpu_s_median']:.2f} "
            f"of {d['total_cpu_s_median']:.2f} s), target <= {100 * TARGET_PLOT_SHARE:.0f} %",
            "  importing the plotting modules (matplotlib): "
            f"{d['plotting_import_cpu_s_median']:.2f} s CPU, "
            f"{100 * d['plotting_import_cpu_share_median']:.1f} % (not in the share)",
            f"  split of the wall time (medians): comparison {d['compare_s_median']:.2f} s, "
            f"figures with demo.json beside {d['write_s_median']:.2f} s, start-up, imports and "
            f"the rest {d['rest_s_median']:.2f} s",
            f"hhc demo / python -c 'import control, cvxpy', same run: wall best "
            f"{d['total_s_best']:.2f} / {d['baseline_s_best']:.2f} s = {d['ratio_best']:.2f} x "
            f"(medians {d['ratio_median']:.2f} x); CPU best {d['total_cpu_s_best']:.2f} / "
            f"{d['baseline_cpu_s_best']:.2f} s = {d['cpu_ratio_best']:.2f} x "
            f"(medians {d['cpu_ratio_median']:.2f} x), target <= {TARGET_RATIO} x",
        ]
    )


def run() -> dict:
    """Whole-process times, ratios to the baselines, the demo's plotting share."""
    load_before = os.getloadavg()
    py = sys.executable
    base_heavy = _wall([py, "-c", "import control, cvxpy"])
    base_light = _wall([py, "-c", "import numpy, scipy"])
    base_control = _wall([py, "-c", "import control"])
    # what every computing command imports at least (scipy.linalg alone is ~0.1 s): the floor
    base_linalg = _wall([py, "-c", "import numpy, scipy.linalg"])
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, args, needs_control in COMMANDS:
            argv = [_hhc(), *args.format(tmp=tmp).split()]
            best, median = _wall(argv)
            imported = _imported(argv)
            needs = bool(imported & {"control", "cvxpy"})
            base = base_heavy if needs else base_light
            rows.append(
                {
                    "command": f"hhc {label}",
                    "best_s": best,
                    "median_s": median,
                    "needs": "control/cvxpy" if needs else "neither",
                    "imported": sorted(imported),
                    "baseline": "import control, cvxpy" if needs else "import numpy, scipy",
                    "baseline_s": base[0],
                    "ratio": best / base[0],
                    "first_release_needed_control_cvxpy": needs_control,
                    "ratio_to_import_control_cvxpy": best / base_heavy[0],
                    "ratio_to_import_linalg": best / base_linalg[0],
                }
            )
        demo = _demo_plot_share(tmp)
    return {
        "commands": rows,
        "baselines_s": {
            "import control, cvxpy": base_heavy,
            "import numpy, scipy": base_light,
            "import control": base_control,
            "import numpy, scipy.linalg": base_linalg,
        },
        "demo_plot_share": demo,
        "load_average_before_after": [list(load_before), list(os.getloadavg())],
    }


def figures(r: dict) -> list[dict]:
    """Every command's whole-process time against its baseline import, and the plotting share
    of ``hhc demo``."""
    out = [
        figure(
            f"{c['command']}: whole process",
            c["best_s"],
            "s",
            baseline=c["baseline_s"],
            baseline_label=f"python -c '{c['baseline']}'",
            target=TARGET_RATIO,
            note=f"imports {', '.join(c['imported']) or 'neither control nor cvxpy'}"
            + (
                f"; {c['ratio_to_import_control_cvxpy']:.2f} x import control, cvxpy "
                "(its first-release baseline)"
                if c["first_release_needed_control_cvxpy"]
                else ""
            ),
        )
        for c in r["commands"]
    ]
    d = r["demo_plot_share"]
    out.append(
        figure(
            "hhc demo: plotting (write_plots) in the whole process",
            d["plots_s_median"],
            "s",
            baseline=d["total_s_median"],
            baseline_label="the whole demo process",
            target=TARGET_PLOT_SHARE,
            note="medians",
        )
    )
    return out


def format_table(results: dict) -> str:
    b = results["baselines_s"]
    lines = ["baselines (best / median of fresh processes):"]
    lines += [f"  python -c '{k}': {v[0]:.3f} / {v[1]:.3f} s" for k, v in b.items()]
    lines.append(
        f"{'command':<36} {'best':>7} {'median':>7} {'ratio':>6} {'/linalg':>7} {'/ctl+cvx':>8}  "
        f"{'needs':<15} imported"
    )
    for r in results["commands"]:
        verdict = "PASS" if r["ratio"] <= TARGET_RATIO else "FAIL"
        lines.append(
            f"{r['command']:<36} {r['best_s']:>7.3f} {r['median_s']:>7.3f} {r['ratio']:>6.2f} "
            f"{r['ratio_to_import_linalg']:>7.2f} "
            + (
                f"{r['ratio_to_import_control_cvxpy']:>8.2f}  "
                if r["first_release_needed_control_cvxpy"]
                else f"{'':>8}  "
            )
            + f"{r['needs']:<15} "
            f"{', '.join(r['imported']) or '-':<20} {verdict}"
        )
    lines.append(format_demo(results["demo_plot_share"]))
    la = results["load_average_before_after"]
    lines.append(f"load average before {la[0][0]:.2f}, after {la[1][0]:.2f}")
    return "\n".join(lines)


if __name__ == "__main__":
    if sys.argv[1:] == ["--demo"]:  # only the demo and its baseline, interleaved
        load = os.getloadavg()
        with tempfile.TemporaryDirectory() as tmp:
            print(format_demo(_demo_plot_share(tmp, repeat=int(os.environ.get("REPEAT", 5)))))
        print(f"load average before {load[0]:.2f}, after {os.getloadavg()[0]:.2f}")
    else:
        print(format_table(run()))

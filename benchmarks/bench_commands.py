"""Whole-command times of ``hhc``: every command against the imports it needs, and the plotting
share of ``hhc demo`` (the ``make demo`` job).

Each command runs as a user runs it, the ``hhc`` entry point in a fresh process (best and
median of ``REPEAT`` runs after one warm-up run), with the threading of ``make demo``
(``OMP_NUM_THREADS=1``, ``OPENBLAS_NUM_THREADS=1``, ``MPLBACKEND=Agg``) and byte-code caching
on, as in a normal installation (``PYTHONDONTWRITEBYTECODE`` is dropped: without it every hhc
module is compiled again in every process, ~0.1 s).  Baselines, timed in the same run:
``python -c "import control, cvxpy"`` for a command that needs python-control or cvxpy (target
<= 1.5 x) and ``python -c "import numpy, scipy"`` for one that needs neither (target <= 1.5 x).
What a command needs is what it imports (``-X importtime``; both libraries are imported only
where used): today no command imports either (the allocation solves with Clarabel directly, the
LQG's Riccati equations with scipy), so every command's baseline is ``import numpy, scipy``.
The commands that needed python-control and cvxpy in the first release (the LQG loops,
``compare``, ``demo``) also get their ratio to ``import control, cvxpy`` (column ``/ctl+cvx``),
the issue's target for them before the imports went.

The ratio to ``python -c "import numpy, scipy.linalg"`` (column ``/linalg``) is printed
beside: scipy.linalg, which every computing command needs, alone costs about as much as
``import numpy, scipy`` (scipy's submodules load lazily), so it shows what is left to the
command itself.

The plotting share of ``hhc demo`` is the wall time of its ``write_plots`` call (measured inside
the process) over the whole process's wall time; target <= 25 %.

The load average before and after is printed: whole-process times on a shared machine are only
meaningful when nothing else runs.

Run: ``python benchmarks/bench_commands.py`` (about 2 minutes).
"""

from __future__ import annotations

import os
import re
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

#: ``hhc demo`` with its write_plots call timed (printed on stderr as PLOTS_S=...)
_DEMO_PROBE = """
import sys, time
import hhc.plotting.study as ps
orig = ps.write_plots
def timed(*a, **k):
    t = time.perf_counter()
    try:
        return orig(*a, **k)
    finally:
        print(f"PLOTS_S={time.perf_counter() - t:.6f}", file=sys.stderr)
ps.write_plots = timed
from hhc.cli import main
sys.exit(main(["demo", "--out", sys.argv[1]]))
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


def _demo_plot_share(tmp: str, repeat: int = REPEAT) -> dict:
    env = _env()
    argv = [sys.executable, "-c", _DEMO_PROBE, f"{tmp}/probe"]
    runs = []
    for i in range(repeat + 1):
        t = time.perf_counter()
        proc = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, check=True)
        total = time.perf_counter() - t
        plots = float(re.search(r"PLOTS_S=([0-9.]+)", proc.stderr).group(1))
        if i:  # the first run warms up
            runs.append((total, plots))
    share = [p / t for t, p in runs]
    best = min(runs)  # the run least disturbed by the machine
    return {
        "share_median": float(np.median(share)),
        "share_of_fastest_run": best[1] / best[0],
        "plots_s_median": float(np.median([p for _, p in runs])),
        "total_s_median": float(np.median([t for t, _ in runs])),
    }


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
    d = results["demo_plot_share"]
    lines.append(
        f"hhc demo plotting share: median {100 * d['share_median']:.1f} % "
        f"(fastest run {100 * d['share_of_fastest_run']:.1f} %; plots {d['plots_s_median']:.2f} s "
        f"of {d['total_s_median']:.2f} s), target <= {100 * TARGET_PLOT_SHARE:.0f} %"
    )
    la = results["load_average_before_after"]
    lines.append(f"load average before {la[0][0]:.2f}, after {la[1][0]:.2f}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(format_table(run()))

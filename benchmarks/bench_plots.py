"""The demo's figures, :func:`hhc.plotting.study.write_plots`, against the same call of another
git revision's plotting code (default ``main``), timed interleaved in one process.

The other revision's ``hhc/plotting/*.py`` are read with ``git show`` into a temporary package
(``hhc_plotting_ref``, its ``hhc.plotting`` imports pointed at itself) so both draw the same
comparison, the demo's (``hhc demo``'s defaults, or a saved one: ``--result demo.json``), in
the same process: CPU time (``time.process_time``, what does not depend on the other jobs of
a shared machine) and wall time of each call, alternately, best and median of ``REPEAT``
runs after one warm-up run of each.  The load average is printed before and after.

``--images DIR`` also writes both revisions' PNG files into ``DIR/ref`` and ``DIR/new`` and
prints, per figure, the share of pixels that differ and the largest difference of a channel.

Run: ``REPEAT=7 python benchmarks/bench_plots.py [--ref main] [--result demo.json]
[--images DIR]`` (about 20 s with a saved result).
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
REPEAT = int(os.environ.get("REPEAT", "7"))


def _reference_package(ref: str, into: Path) -> str:
    """Write ``ref``'s ``hhc/plotting`` into ``into/hhc_plotting_ref``; its module name."""
    names = subprocess.run(
        ["git", "ls-tree", "--name-only", f"{ref}:hhc/plotting"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    pkg = into / "hhc_plotting_ref"
    pkg.mkdir()
    for name in names:
        if not name.endswith(".py"):
            continue
        text = subprocess.run(
            ["git", "show", f"{ref}:hhc/plotting/{name}"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        (pkg / name).write_text(re.sub(r"\bhhc\.plotting\b", "hhc_plotting_ref", text))
    sys.path.insert(0, str(into))
    return "hhc_plotting_ref"


def _result(path: str | None):
    import hhc

    if path:
        return hhc.load_result(path)
    from hhc.studies.comparison import compare
    from hhc.studies.scenario import default_study

    return compare(default_study(), progress=None)


def _timed(fn) -> tuple[float, float]:
    t, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - t, time.process_time() - c


def _compare_images(ref_dir: Path, new_dir: Path) -> None:
    from PIL import Image

    for new in sorted(new_dir.glob("*.png")):
        a = np.asarray(Image.open(ref_dir / new.name).convert("RGB"), dtype=int)
        b = np.asarray(Image.open(new).convert("RGB"), dtype=int)
        if a.shape != b.shape:
            print(f"  {new.name}: sizes differ {a.shape} {b.shape}")
            continue
        d = np.abs(a - b).max(axis=2)
        print(
            f"  {new.name:24s} {a.shape[1]}x{a.shape[0]} px: {100 * np.mean(d > 0):5.2f} % of "
            f"pixels differ, {100 * np.mean(d > 32):5.2f} % by more than 32/255, largest {d.max()}"
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ref", default="main", help="git revision to compare with")
    parser.add_argument("--result", help="a saved comparison (demo.json); default: compute it")
    parser.add_argument("--images", help="folder for both revisions' PNG files")
    args = parser.parse_args(argv)
    print("load average before:", os.getloadavg())
    result = _result(args.result)
    with tempfile.TemporaryDirectory() as tmp:
        ref = importlib.import_module(_reference_package(args.ref, Path(tmp)) + ".study")
        from hhc.plotting import study as new

        out = Path(args.images) if args.images else Path(tmp) / "png"
        calls = {
            args.ref: lambda: ref.write_plots(result, out / "ref"),
            "this tree": lambda: new.write_plots(result, out / "new"),
        }
        for fn in calls.values():  # warm-up: fonts, caches
            fn()
        times: dict[str, list] = {k: [] for k in calls}
        for _ in range(REPEAT):
            for k, fn in calls.items():
                times[k].append(_timed(fn))
        print(f"write_plots of the demo's comparison, {REPEAT} interleaved runs [s]:")
        for k, ts in times.items():
            w, c = np.array(ts).T
            print(
                f"  {k:10s} CPU best {c.min():.3f} median {np.median(c):.3f}   "
                f"wall best {w.min():.3f} median {np.median(w):.3f}"
            )
        (w0, c0), (w1, c1) = (np.array(ts).T for ts in times.values())
        print(
            f"  this tree / {args.ref}: CPU best {c1.min() / c0.min():.3f} median "
            f"{np.median(c1) / np.median(c0):.3f}; wall best {w1.min() / w0.min():.3f} "
            f"median {np.median(w1) / np.median(w0):.3f}"
        )
        if args.images:
            _compare_images(out / "ref", out / "new")
    print("load average after:", os.getloadavg())
    return 0


if __name__ == "__main__":
    sys.exit(main())

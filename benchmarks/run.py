"""Run the benchmarks ``benchmarks/bench_*.py`` (`make bench`) and publish their figures.

Each module provides ``run() -> dict`` and, for its headline figures, ``figures(results) ->
list`` of :func:`_timing.figure` records (a value, the baseline timed in the same run, their
ratio and the target); a module may also provide ``format_table(results)`` for its own layout,
otherwise the dict is printed one key per line.  A failing benchmark is reported and the others
still run; the exit code is 1 if any failed.

After a full run the figures are written to ``benchmarks/results.json`` (machine, versions,
date, every module's figures and raw results) and the README's speed table, between the
markers ``<!-- speed-table:begin -->`` and ``<!-- speed-table:end -->``, is regenerated from
it, so the prose cannot drift from what was measured.  ``python benchmarks/run.py --readme``
regenerates the table from an existing ``results.json`` without running anything; naming
modules (``python benchmarks/run.py plant loop``) runs only those and updates their entries.
"""

from __future__ import annotations

import datetime
import importlib.metadata
import importlib.util
import json
import math
import os
import platform
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results.json"
README = HERE.parent / "README.md"
BEGIN, END = "<!-- speed-table:begin -->", "<!-- speed-table:end -->"
PACKAGES = ("numpy", "scipy", "control", "cvxpy", "clarabel", "matplotlib", "hhc")
sys.path.insert(0, str(HERE))  # the bench modules share benchmarks/_timing.py


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(f"benchmarks.{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _generic(results: dict, indent: str = "  ") -> str:
    lines = []
    for key, value in results.items():
        if isinstance(value, dict):
            lines.append(f"{indent}{key}:")
            lines.append(_generic(value, indent + "  "))
        elif isinstance(value, float):
            lines.append(f"{indent}{key:<40} {value:.4g}")
        else:
            lines.append(f"{indent}{key:<40} {value}")
    return "\n".join(lines)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if hasattr(x, "tolist"):
        return _jsonable(x.tolist())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, bool | int | float | str) or x is None:
        return x
    return repr(x)


def machine() -> dict:
    """What the figures were measured on."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "versions": versions,
        "threads": {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")},
        "load_average_at_start": list(load) if load else None,
    }


def _fmt_time(v: float) -> str:
    if v >= 1.0:
        return f"{v:.2f} s"
    if v >= 1e-3:
        return f"{v * 1e3:.3g} ms"
    return f"{v * 1e6:.3g} µs"


def _fmt_value(f: dict) -> str:
    return _fmt_time(f["value"]) if f["unit"] == "s" else f"{f['value']:g} {f['unit']}"


def speed_table(results: dict) -> str:
    """The README's speed table (Markdown) from a results.json document."""
    m = results["machine"]
    v = m["versions"]
    lines = [
        f"Measured by `make bench` on {m['date'][:10]} ({m['cpus']} cores, Python "
        f"{m['python']}, numpy {v.get('numpy')}, scipy {v.get('scipy')}, control "
        f"{v.get('control')}, cvxpy {v.get('cvxpy')}, clarabel {v.get('clarabel')}); "
        "ratios are to baselines timed in the same run, on a shared machine "
        "(`benchmarks/results.json` has every figure).",
        "",
        "| what | measured | baseline (same run) | ratio | target |",
        "|---|---|---|---|---|",
    ]
    for name in sorted(results["modules"]):
        for f in results["modules"][name].get("figures", []):
            if f["ratio"] is not None:
                base = f"{f['baseline_label']}: {_fmt_time(f['baseline'])}"
                ratio = f"{f['ratio']:.3g} x"
                target = "" if f["target"] is None else f"<= {f['target']:.3g} x"
            else:
                base, ratio = "", ""
                target = "" if f["target"] is None else f"<= {f['target']:g}"
            verdict = {True: " ok", False: " **missed**", None: ""}[f["pass"]]
            note = f" ({f['note']})" if f["note"] else ""
            lines.append(
                f"| {f['name']}{note} | {_fmt_value(f)} | {base} | {ratio} | {target}{verdict} |"
            )
    return "\n".join(lines)


def update_readme(results: dict, readme: Path = README) -> bool:
    """Replace the README's speed table; ``False`` when the README has no markers."""
    text = readme.read_text(encoding="utf-8")
    if BEGIN not in text or END not in text:
        return False
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    readme.write_text(f"{head}{BEGIN}\n{speed_table(results)}\n{END}{tail}", encoding="utf-8")
    return True


def main(argv: list[str] | None = None) -> int:
    """Run the benchmarks whose module names contain one of ``argv`` (all by default)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv == ["--readme"]:
        results = json.loads(RESULTS.read_text(encoding="utf-8"))
        print("README speed table " + ("updated" if update_readme(results) else "not found"))
        return 0
    paths = sorted(HERE.glob("bench_*.py"))
    if argv:
        paths = [p for p in paths if any(a in p.stem for a in argv)]
    previous = json.loads(RESULTS.read_text(encoding="utf-8")) if RESULTS.exists() else {}
    modules = dict(previous.get("modules", {})) if argv else {}
    info = machine()
    failed = []
    for path in paths:
        print(f"== {path.stem} ==", flush=True)
        t0 = time.perf_counter()
        try:
            module = _load(path)
            results = module.run()
            table = getattr(module, "format_table", None)
            print(table(results) if table else _generic(results))
            figs = module.figures(results) if hasattr(module, "figures") else []
            for f in figs:
                verdict = {True: "ok", False: "MISSED", None: "-"}[f["pass"]]
                ratio = "" if f["ratio"] is None else f"  ratio {f['ratio']:.3g}"
                print(f"  * {f['name']}: {_fmt_value(f)}{ratio}  target {f['target']}  {verdict}")
            modules[path.stem] = {
                "figures": figs,
                "results": _jsonable(results),
                "seconds": time.perf_counter() - t0,
                "machine": info,
            }
        except Exception:
            traceback.print_exc()
            failed.append(path.stem)
        print(f"({time.perf_counter() - t0:.1f} s)\n", flush=True)
    doc = {"machine": info, "modules": modules}
    RESULTS.write_text(json.dumps(_jsonable(doc), indent=1) + "\n", encoding="utf-8")
    print(f"wrote {RESULTS.relative_to(HERE.parent)}")
    if update_readme(doc):
        print("README speed table regenerated")
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

"""Run every benchmark module ``benchmarks/bench_*.py`` (`make bench`).

Each module provides ``run() -> dict``; a module may also provide ``format_table(results)``
for its own layout, otherwise the dict is printed one key per line.  A failing benchmark is
reported and the others still run; the exit code is 1 if any failed.
"""

from __future__ import annotations

import importlib.util
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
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


def main(argv: list[str] | None = None) -> int:
    """Run the benchmarks whose module names contain one of ``argv`` (all by default)."""
    argv = sys.argv[1:] if argv is None else argv
    paths = sorted(HERE.glob("bench_*.py"))
    if argv:
        paths = [p for p in paths if any(a in p.stem for a in argv)]
    failed = []
    for path in paths:
        print(f"== {path.stem} ==", flush=True)
        t0 = time.perf_counter()
        try:
            module = _load(path)
            results = module.run()
            table = getattr(module, "format_table", None)
            print(table(results) if table else _generic(results))
        except Exception:
            traceback.print_exc()
            failed.append(path.stem)
        print(f"({time.perf_counter() - t0:.1f} s)\n", flush=True)
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

"""Stored results of the toolbox's commands, taken before a restructuring, to hold it to them.

A refactor that "changes no result" must reproduce every number the commands print.  This module
runs a fixed set of commands in process (every example scenario, the default comparison, the
margins study, a small sweep and the model commands), each with ``--json``, and reduces their
output to the numbers and strings that are results (timings, paths and progress removed).
``tests/test_golden.py`` compares them with ``tests/reference/golden_summaries.json`` to 1e-12.

Regenerate (only when a result is meant to change, and say why in the commit)::

    python -m tests.reference.golden --write
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
STORE = Path(__file__).with_name("golden_summaries.json")

#: keys whose values are not results (wall-clock time, file locations)
VOLATILE = {
    "elapsed_s",
    "timings_s",
    "scenario",
    "wall_s",
    "time_s",
    "seconds",
    "path",
    "file",
    "files",
}


def _examples() -> list[str]:
    return sorted(p.name for p in (ROOT / "examples").glob("*.toml"))


def commands() -> dict[str, list[str]]:
    """The commands whose JSON output is stored, by a name."""
    out = {f"run {name}": ["run", f"examples/{name}", "--json"] for name in _examples()}
    out["compare"] = ["compare", "--json"]
    out["margins"] = ["margins", "--actuators", "servoflap", "swashplate", "both", "--json"]
    out["authority"] = [
        "authority", "--rotor", "ch47-model", "--sweep", "--harmonic", "3",
        "--mu", "0", "0.2", "0.4", "--flap-span", "0.4", "0.6", "--flap-span", "0.6", "0.8",
        "--json",
    ]  # fmt: skip
    out["authority h34"] = ["authority", "--rotor", "h34", "--sweep", "--mu", "0", "0.3", "--json"]
    out["lti-error"] = ["lti-error", "--rotor", "ch47-model", "--mu", "0.2", "0.4", "--json"]
    out["modes"] = ["modes", "--rotor", "ch47-model", "--json"]
    out["modes h34"] = ["modes", "--rotor", "h34", "--json"]
    out["bode"] = ["bode", "--rotor", "ch47-model", "--mu", "0", "0.2", "--json"]
    return out


SWEEP = [
    "sweep", "--param", "mu", "0.1", "0.3", "--param", "actuators", "servoflap", "both",
    "--revolutions", "30", "--no-progress",
]  # fmt: skip


def _clean(tree):
    if isinstance(tree, dict):
        return {k: _clean(v) for k, v in tree.items() if k not in VOLATILE}
    if isinstance(tree, list):
        return [_clean(v) for v in tree]
    return tree


def _run(argv: list[str]) -> object:
    from hhc.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
        code = main(argv)
    if code not in (0, None):
        raise RuntimeError(f"hhc {' '.join(argv)} exited {code}")
    return json.loads(buf.getvalue())


#: the libraries whose versions decide round-off (their LAPACK, solvers and defaults)
LIBRARIES = ("numpy", "scipy", "control", "cvxpy", "clarabel")
ENVIRONMENT = "__environment__"


def environment() -> dict[str, str]:
    """The versions of :data:`LIBRARIES` installed now (and the Python minor version)."""
    import importlib.metadata
    import sys

    out = {name: importlib.metadata.version(name) for name in LIBRARIES}
    out["python"] = f"{sys.version_info.major}.{sys.version_info.minor}"
    return out


def current() -> dict[str, object]:
    """Every stored command's cleaned JSON output, computed now."""
    import os

    here = os.getcwd()
    os.chdir(ROOT)  # the example scenarios name their files relative to the repository
    try:
        out = {name: _clean(_run(argv)) for name, argv in commands().items()}
        with tempfile.TemporaryDirectory() as tmp:
            target = Path(tmp) / "sweep.json"
            _run_quiet([*SWEEP, "--json", str(target)])
            # the sweep saves as every result does (hhc._archive: a header, the content in
            # "data"); the stored summary is that content
            out["sweep"] = _clean(json.loads(target.read_text())["data"])
    finally:
        os.chdir(here)
    return out


def _run_quiet(argv: list[str]) -> None:
    from hhc.cli import main

    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        code = main(argv)
    if code not in (0, None):
        raise RuntimeError(f"hhc {' '.join(argv)} exited {code}")


def differences(new, old, path: str = "", rtol: float = 1e-12, atol: float = 1e-14) -> list[str]:
    """Where ``new`` differs from ``old``: numbers beyond ``atol + rtol |old|``, anything else
    unequal, keys missing.  Keys that ``new`` adds are allowed (a result may gain fields)."""
    if isinstance(old, dict):
        if not isinstance(new, dict):
            return [f"{path}: a {type(new).__name__}, was a dict"]
        out = []
        for k, v in old.items():
            if k not in new:
                out.append(f"{path}/{k}: missing")
            else:
                out += differences(new[k], v, f"{path}/{k}", rtol, atol)
        return out
    if isinstance(old, list):
        if not isinstance(new, list) or len(new) != len(old):
            return [f"{path}: length {len(new) if isinstance(new, list) else '-'}, was {len(old)}"]
        out = []
        for i, (a, b) in enumerate(zip(new, old, strict=True)):
            out += differences(a, b, f"{path}[{i}]", rtol, atol)
        return out
    numbers = (int, float)
    if isinstance(old, numbers) and not isinstance(old, bool):
        if not isinstance(new, numbers) or isinstance(new, bool):
            return [f"{path}: {new!r}, was {old!r}"]
        if math.isnan(old) and math.isnan(new):
            return []
        if math.isinf(old) or math.isinf(new):
            return [] if new == old else [f"{path}: {new!r}, was {old!r}"]
        if abs(new - old) > atol + rtol * abs(old):
            return [f"{path}: {new!r}, was {old!r} (difference {new - old:.3g})"]
        return []
    return [] if new == old else [f"{path}: {new!r}, was {old!r}"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help=f"store the results in {STORE.name}")
    args = parser.parse_args(argv)
    now = current()
    if args.write:
        now[ENVIRONMENT] = environment()
        STORE.write_text(json.dumps(now, indent=1, sort_keys=True) + "\n")
        print(f"wrote {STORE}")
        return 0
    stored = json.loads(STORE.read_text())
    stored.pop(ENVIRONMENT, None)
    diffs = differences(now, stored)
    print("\n".join(diffs) or "no differences")
    return 1 if diffs else 0


if __name__ == "__main__":
    raise SystemExit(main())

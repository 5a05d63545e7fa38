# ruff: noqa: E501  (the table of cases reads best one case per line)
"""Hostile inputs against the ``hhc`` command line (issue 11): one line per case with what happened.

Run by hand, never in CI (not a ``bench_*`` module)::

    python benchmarks/hostile_cases.py                 # the hhc next to this interpreter
    python benchmarks/hostile_cases.py --hhc PATH/hhc  # another install (e.g. an older tree)

Each case writes its input files into a scratch folder, runs ``hhc`` there with a time limit
and an address-space limit (so that a runaway allocation fails instead of taking the machine)
and classifies the outcome:

``error N``      a one-line ``hhc: error: ...`` on stderr and exit code N (1 or 2)
``ok``           exit 0, nothing on stderr but notes
``TRACEBACK``    a Python traceback (the last line is shown)
``HANG``         still running at the time limit (killed)
``KILLED``       ended by a signal (e.g. out of memory)
``WARNING``      a RuntimeWarning printed (before the result or an error)

and prints the expected outcome next to it (``2`` bad input, ``1`` a model or run that fails,
``0`` success, ``0+note``: success with a note on stderr).
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["CASES", "main", "run_case"]

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CH47 = (ROOT / "models" / "data" / "ch47-model.toml").read_text()
SCENARIO = (ROOT / "examples" / "hover_servoflap_hhc.toml").read_text()
ALLOC = (ROOT / "examples" / "forward_flight_allocation.toml").read_text()
#: seconds per case, and the address-space limit of the child [bytes]
TIME_LIMIT = 60
MEMORY_LIMIT = 6 * 2**30


def _sub(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _rotor(old: str, new: str) -> dict:
    return {"r.toml": _sub(CH47, old, new)}


def _scenario(old: str, new: str, base: str = SCENARIO) -> dict:
    return {"s.toml": _sub(base, old, new)}


#: (category, label, files {name: text or bytes}, argv after 'hhc', expected outcome)
CASES = [
    # -- tracebacks ------------------------------------------------------------------------
    ("traceback", "binary rotor file", {"r.toml": b"\xff\xfe\x00\x81"}, "modes --rotor r.toml", "2"),
    ("traceback", "latin-1 rotor file", {"r.toml": CH47.replace("CH-47", "CH-47 \xe9").encode("latin-1")}, "modes --rotor r.toml", "2"),
    ("traceback", "binary scenario file", {"s.toml": b"\x00\xff\x81\x82"}, "run s.toml", "2"),
    ("traceback", "rotor = 5", {"r.toml": 'units = "ft-slug-s"\nrotor = 5\ntables = {}\n'}, "modes --rotor r.toml", "2"),
    ("traceback", "tables = 5", {"r.toml": CH47.split("[tables]")[0].replace('units = "ft-slug-s"', 'units = "ft-slug-s"\ntables = 5') + "[[servoflap]]" + CH47.split("[[servoflap]]")[1]}, "modes --rotor r.toml", "2"),
    ("traceback", "servoflap = [1, 2]", {"r.toml": CH47.split("[[servoflap]]")[0].replace('units = "ft-slug-s"', 'units = "ft-slug-s"\nservoflap = [1, 2]')}, "modes --rotor r.toml", "2"),
    ("traceback", 'units = ["ft-slug-s"]', _rotor('units = "ft-slug-s"', 'units = ["ft-slug-s"]'), "modes --rotor r.toml", "2"),
    ("traceback", '[controller] name = ["hhc"]', _scenario('name = "hhc"', 'name = ["hhc"]'), "run s.toml", "2"),
    ("traceback", "radius = 1e300", _rotor("radius = 5.052", "radius = 1e300"), "modes --rotor r.toml", "2"),
    ("traceback", "revolutions = 1e9", _scenario("revolutions = 60", "revolutions = 1000000000"), "run s.toml", "2"),
    ("traceback", "steps_per_rev = 1e8", _scenario("steps_per_rev = 64", "steps_per_rev = 100000000"), "run s.toml", "2"),
    ("traceback", "n_azimuth = 1e8", _scenario('constraint = "sampled"', 'constraint = "sampled"\nn_azimuth = 100000000', ALLOC), "run s.toml", "2"),
    ("traceback", "--elements 100000", {}, "modes --rotor ch47-model --elements 100000", "2"),
    ("traceback", "--revolutions 1e9", {"s.toml": SCENARIO}, "run s.toml --revolutions 1000000000", "2"),
    # -- hangs ------------------------------------------------------------------------------
    ("hang", "run a FIFO", {"fifo": None}, "run fifo", "2"),
    ("hang", "run /dev/zero", {}, "run /dev/zero", "2"),
    ("hang", "--rotor /dev/zero", {}, "modes --rotor /dev/zero", "2"),
    # -- silently wrong ---------------------------------------------------------------------
    ("silent", "radius = true", _rotor("radius = 5.052", "radius = true"), "modes --rotor r.toml", "2"),
    ("silent", "blades = true", _rotor("blades = 3", "blades = true"), "modes --rotor r.toml", "2"),
    ("silent", "blades = 100 (solidity 2.8)", _rotor("blades = 3", "blades = 100"), "modes --rotor r.toml", "2"),
    ("silent", "cg_offset 100 ft", _rotor("[0.042, 0.007149629], [0.5, 0.007149629]", "[0.042, 100.0], [0.5, 100.0]"), "modes --rotor r.toml", "2"),
    ("silent", "mass = 1e300", _rotor("[0.042, 0.02724083]", "[0.042, 1e300]"), "modes --rotor r.toml", "2"),
    ("silent", "flap outboard of tip loss", _rotor("inner = 0.6\nouter = 0.8", "inner = 0.985\nouter = 1.0"), "authority --rotor r.toml --mu 0.2", "2"),
    ("silent", "allow_implausible = true", _rotor("blades = 3", "blades = 100\nallow_implausible = true"), "modes --rotor r.toml", "0"),
    ("silent", "growth_per_rev = 10", _scenario("[simulation]", "[simulation]\n", SCENARIO.replace("phase_deg", "growth_per_rev = 10\nphase_deg", 1)), "run s.toml", "2"),
    ("silent", "initial_T_scale = -1", _scenario('name = "hhc"', 'name = "hhc-rls"\ninitial_T = "identity-scaled"\ninitial_T_scale = -1.0'), "run s.toml", "2"),
    # -- failures that exit 0 ---------------------------------------------------------------
    ("exit0", "sweep mu -1", {}, "sweep --param mu -1 0.2 --revolutions 4 --workers 1 --no-progress --json sw.json", "2"),
    ("exit0", "sweep revolutions 0", {}, "sweep --param revolutions 0 4 --workers 1 --no-progress", "2"),
    ("exit0", "sweep unknown rotor", {}, "sweep --param rotor nosuch ch47-model --revolutions 4 --workers 1 --no-progress", "2"),
    ("exit0", "sweep a failing case", {}, "sweep --param settle_revs 1 1000 --revolutions 4 --workers 1 --no-progress", "1"),
    ("exit0", "sweep a failing case, --keep-going", {}, "sweep --param settle_revs 1 1000 --revolutions 4 --workers 1 --no-progress --keep-going --json sw.json", "1"),
    ("exit0", "controller: no update due", _scenario("[simulation]", "[simulation]", SCENARIO.replace("settle_revs", "settle_revs = 1000\n#", 1)), "run s.toml", "2"),
    ("exit0", "controller: every update fails", _scenario("trim_deg = [0.5, 0.0, 0.0]", "trim_deg = [6.0, 0.0, 0.0]", ALLOC), "run s.toml", "1"),
    # -- inconsistencies --------------------------------------------------------------------
    ("inconsistent", "--plot /dev/null/x.png", {}, "modes --rotor ch47-model --plot /dev/null/x.png", "2"),
    ("inconsistent", "directory as --rotor", {"d/x": ""}, "modes --rotor d", "2"),
    ("inconsistent", "UTF-8 BOM rotor", {"r.toml": b"\xef\xbb\xbf" + CH47.encode()}, "modes --rotor r.toml", "0"),
    ("inconsistent", "UTF-8 BOM scenario", {"s.toml": b"\xef\xbb\xbf" + SCENARIO.encode()}, "run s.toml --revolutions 4", "0"),
    ("inconsistent", "compare --alpha 0", {}, "compare --alpha 0 --revolutions 4", "2"),
    ("inconsistent", "run --plot unwritable", {"s.toml": SCENARIO}, "run s.toml --revolutions 4 --plot s.toml/sub", "2"),
    ("inconsistent", "authority | head -2", {}, "authority --rotor ch47-model --mu 0.2 | head -2", "0"),
    ("inconsistent", "model not buildable (--n-modes 500)", {}, "modes --rotor ch47-model --n-modes 500", "2"),
    # -- outputs ----------------------------------------------------------------------------
    ("outputs", "run --plot twice into one folder", {"s.toml": SCENARIO}, "run s.toml --revolutions 4 --plot out && hhc run s.toml --revolutions 4 --plot out", "0+note"),
    ("outputs", "sweep --json over an existing file", {"sw.json": "{}"}, "sweep --param mu 0 --revolutions 4 --workers 1 --no-progress --json sw.json", "0+note"),
]  # fmt: skip


def _limit() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def _classify(proc, timed_out: bool) -> str:
    err = proc.stderr if proc is not None else ""
    if timed_out:
        return "HANG"
    if "Traceback" in err:
        last = [ln for ln in err.splitlines() if ln.strip()][-1]
        return f"TRACEBACK {last[:90]}"
    if proc.returncode < 0:
        return f"KILLED by signal {-proc.returncode}"
    warn = " WARNING" if "Warning" in err else ""
    lines = [ln for ln in err.splitlines() if ln.startswith("hhc: error:")]
    if proc.returncode == 0:
        notes = [ln for ln in err.splitlines() if "replac" in ln or "overwr" in ln]
        return ("ok+note" if notes else "ok") + warn
    msg = lines[-1][len("hhc: error: ") :] if lines else err.strip().splitlines()[-1:]
    return f"error {proc.returncode}{warn}: {str(msg)[:110]}"


def run_case(hhc: str, files: dict, argv: str, work: Path) -> str:
    """Write ``files`` into ``work``, run ``hhc argv`` there and classify the outcome.

    Parameters
    ----------
    hhc : str
        The ``hhc`` executable.
    files : dict
        File name -> text, bytes, or ``None`` (a FIFO for ``fifo``, a read-only folder else).
    argv : str
        The arguments (a shell line: ``hhc`` inside it is replaced by the executable too).
    work : pathlib.Path
        Scratch folder (emptied first).

    Returns
    -------
    str
    """
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    for name, content in files.items():
        p = work / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if content is None:
            if name == "fifo":
                os.mkfifo(p)
            else:
                p.mkdir()
                p.chmod(0o500)
        elif isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content)
    line = f"{hhc} " + argv.replace("&& hhc ", f"&& {hhc} ")
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg")
    try:
        proc = subprocess.run(
            ["bash", "-o", "pipefail", "-c", line],
            cwd=work,
            capture_output=True,
            text=True,
            timeout=TIME_LIMIT,
            preexec_fn=_limit,
            env=env,
        )
    except subprocess.TimeoutExpired:
        return _classify(None, True)
    return _classify(proc, False)


def main(argv: list[str] | None = None) -> int:
    """Run every case (or those whose label contains one of ``--only``) and print a table.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments.

    Returns
    -------
    int
        0 (the table is the result).
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hhc", default=str(Path(sys.executable).with_name("hhc")))
    ap.add_argument("--only", nargs="*", default=None)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        for cat, label, files, cmd, expected in CASES:
            if args.only and not any(o in label for o in args.only):
                continue
            got = run_case(args.hhc, files, cmd, Path(tmp) / "w")
            print(f"{cat:<12} {label:<36} expect {expected:<6} got {got}", flush=True)
            for p in Path(tmp).rglob("*"):
                if p.is_dir():
                    p.chmod(0o700)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``hhc demo`` writes its figures and ``demo.json`` at once (:mod:`hhc.cli._overlap`) and the
``hhc`` program ends without the interpreter's teardown (:func:`hhc.cli.program`).

The overlapped path must write what the serial path writes (the demo's five files, byte for
byte), a failure in the child must reach the parent as the same error (class and message) or
as a :class:`~hhc.errors.RunError` naming the work, and the serial path is taken where
``fork`` is missing, one CPU is usable or the process runs other threads.  The program's
early end must keep the exit code, the output and the ``atexit`` handlers.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from hhc.cli import _overlap
from hhc.cli._overlap import can_overlap, overlapped
from hhc.errors import InputError, RunError


def _machine_can_fork() -> bool:
    """``fork`` and two usable CPUs (the test process's own threads aside)."""
    if not hasattr(os, "fork"):
        return False
    return len(getattr(os, "sched_getaffinity", lambda pid: range(os.cpu_count() or 1))(0)) >= 2


@pytest.fixture
def forking(monkeypatch):
    """The overlapped path, in a test process that may run threads of other tests (a command
    process runs none at that point; these children run a few lines that take no lock)."""
    if not _machine_can_fork():
        pytest.skip("fork or a second CPU unavailable")
    monkeypatch.setattr(_overlap, "_threads", lambda: 1)
    assert can_overlap()


def _write(path: Path, text: str):
    return lambda: path.write_text(text)


def test_both_pieces_run_and_the_child_is_another_process(forking, tmp_path):
    """The child writes its file by name; the parent's value is returned; the child is a
    separate process (its pid differs) that has ended when the call returns."""
    got = overlapped(
        lambda: os.getpid(),
        lambda: (tmp_path / "child.txt").write_text(str(os.getpid())),
        what="writing child.txt",
    )
    assert got == os.getpid()
    child = int((tmp_path / "child.txt").read_text())
    assert child != os.getpid()
    with pytest.raises(ChildProcessError):  # reaped: no child left behind
        os.waitpid(child, os.WNOHANG)


def test_serial_where_fork_is_missing_or_one_cpu_is_usable(monkeypatch, tmp_path):
    """One usable CPU, or no fork: both pieces in this process, here first."""
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0}, raising=False)
    assert not can_overlap()
    order = []
    overlapped(
        lambda: order.append(("here", os.getpid())),
        lambda: order.append(("beside", os.getpid())),
        what="x",
    )
    assert order == [("here", os.getpid()), ("beside", os.getpid())]
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    monkeypatch.delattr(os, "fork")
    assert not can_overlap()


def test_serial_while_another_thread_runs(monkeypatch):
    """A thread of the process (it could hold a lock the child would need): no fork."""
    import threading

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)

    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        assert not can_overlap()
    finally:
        stop.set()
        t.join()


def test_an_error_in_the_child_is_raised_in_the_parent(forking, tmp_path):
    """The same class and message as the serial path raises (so the same exit code)."""

    def bad():
        raise InputError("servoflap.limit_deg = 99 is outside the allowed range (0, 30]")

    with pytest.raises(InputError, match=r"limit_deg = 99 is outside"):
        overlapped(_write(tmp_path / "a.txt", "a"), bad, what="writing demo.json")
    assert (tmp_path / "a.txt").read_text() == "a"  # the parent's work was done


def test_an_unpicklable_error_and_a_killed_child_name_the_work(forking):
    class Local(Exception):  # defined in a function: pickle cannot find it
        pass

    def unpicklable():
        raise Local("disk on fire")

    with pytest.raises(RunError, match=r"writing demo.json failed: Local: disk on fire"):
        overlapped(lambda: None, unpicklable, what="writing demo.json")
    with pytest.raises(RunError, match=r"writing demo.json: .* ended by signal 9"):
        overlapped(
            lambda: None,
            lambda: os.kill(os.getpid(), signal.SIGKILL),
            what="writing demo.json",
        )


def test_warnings_of_the_child_are_raised_in_the_parent(forking):
    with pytest.warns(RuntimeWarning, match="3 values are not finite"):
        overlapped(
            lambda: None,
            lambda: warnings.warn("3 values are not finite", RuntimeWarning, stacklevel=1),
            what="x",
        )


def test_a_failure_here_stops_the_child_and_propagates(forking, tmp_path):
    """The parent's own error wins; the child (which would write after 5 s) is ended."""
    import time

    def slow():
        time.sleep(5)
        (tmp_path / "late.txt").write_text("late")

    def fail():
        raise RunError("the figures could not be drawn")

    t = time.perf_counter()
    with pytest.raises(RunError, match="figures could not be drawn"):
        overlapped(fail, slow, what="x")
    assert time.perf_counter() - t < 2.0
    assert not (tmp_path / "late.txt").exists()


@pytest.fixture(scope="module")
def comparison():
    """One controller on the servoflap, 24 revolutions: a comparison with every kind of
    entry demo.json and the figures hold, cheap to draw."""
    from hhc.studies.comparison import compare
    from hhc.studies.scenario import default_study

    study = default_study().with_values({"simulation.revolutions": 24})
    return compare(study, actuators=("servoflap",), controllers=("hhc-clipped",), capacity=False)


def test_demo_files_are_the_same_overlapped_and_serial(forking, monkeypatch, comparison, tmp_path):
    """``write_demo_files`` forked and serial: the same five files, byte for byte, and the
    same notes on stderr, in the same order."""
    from hhc.cli import _common
    from hhc.cli._output import Outputs
    from hhc.cli.study import write_demo_files

    forks = []
    real_fork = os.fork
    monkeypatch.setattr(os, "fork", lambda: forks.append(1) or real_fork())
    written = {}
    for mode in ("fork", "serial"):
        if mode == "serial":
            monkeypatch.setattr(_overlap, "can_overlap", lambda: False)
        notes: list[str] = []
        monkeypatch.setattr(_common, "note", notes.append)
        monkeypatch.setattr("hhc.cli._output.note", notes.append)
        folder = tmp_path / mode
        folder.mkdir()
        out = Outputs(None)
        write_demo_files(comparison, out, folder)
        files = sorted(folder.iterdir())
        written[mode] = ({p.name: p.read_bytes() for p in files}, [n.split("/")[-1] for n in notes])
    assert sorted(written["fork"][0]) == [
        "demo.json",
        "demo_deflection.png",
        "demo_harmonics.png",
        "demo_power.png",
        "demo_vibration.png",
    ]
    assert len(forks) == 1  # the first pass forked, the second did not
    assert written["fork"] == written["serial"]


_PROGRAM = """
import atexit, sys
from hhc.cli import program
atexit.register(lambda: print("atexit ran", file=sys.stderr))
program(sys.argv[1:])
print("not reached: program ends the process")
"""


@pytest.mark.parametrize(
    ("argv", "code", "stdout"),
    [(["--version"], 0, "hhc "), (["modes", "--rotor", "no-such-rotor"], 2, "")],
    ids=["version", "bad-rotor"],
)
def test_program_ends_with_the_exit_code_output_and_atexit_handlers(argv, code, stdout):
    """``program`` (the console script) ends the process itself: the command's exit code,
    its output flushed, the handlers registered before it ran."""
    proc = subprocess.run(
        [sys.executable, "-c", _PROGRAM, *argv], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == code, proc.stderr
    assert proc.stdout.startswith(stdout) and "not reached" not in proc.stdout
    assert proc.stderr.rstrip().endswith("atexit ran")
    if code:
        assert "hhc: error: unknown rotor" in proc.stderr

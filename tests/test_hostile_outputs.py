"""Issue 21, hostile outputs: a destination that is a device node, FIFO or socket is refused
before the work (the atomic rename would replace the node itself: as root, ``hhc run --save
/dev/null`` would replace /dev/null); a symbolic link is kept and the file it names replaced;
a full stdout is an error; every command that writes files writes a ``manifest.json`` and
checks its output folder before the work."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hhc._files import atomic_path, check_destination, write_text
from hhc.cli import main
from hhc.errors import InputError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
HOVER = (EXAMPLES / "hover_servoflap_hhc.toml").read_text()


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _never(*args, **kwargs):
    raise AssertionError("the work was done before the bad destination was found")


@pytest.fixture
def hover(tmp_path):
    path = tmp_path / "hover.toml"
    path.write_text(HOVER.replace("revolutions = 60", "revolutions = 6"))
    return path


def _device_link(tmp_path, suffix):
    """A symbolic link to /dev/null with the output's suffix (a copy of the node needs root;
    the link is followed to the same character device)."""
    link = tmp_path / f"dev{suffix}"
    link.symlink_to(os.devnull)
    return link


def _fifo(tmp_path, suffix):
    path = tmp_path / f"pipe{suffix}"
    os.mkfifo(path)
    return path


NODES = {"device": _device_link, "fifo": _fifo}


@pytest.mark.parametrize("node", NODES, ids=list(NODES))
@pytest.mark.parametrize(
    "argv, suffix",
    [
        (["run", "{scenario}", "--save", "{dest}"], ".npz"),
        (["run", "{scenario}", "--save", "{dest}"], ".json"),
        (
            ["sweep", "--scenario", "{scenario}", "--param", "alpha", "0.5", "--json", "{dest}"],
            ".json",
        ),
        (
            ["sweep", "--scenario", "{scenario}", "--param", "alpha", "0.5", "--csv", "{dest}"],
            ".csv",
        ),
        (
            ["sweep", "--scenario", "{scenario}", "--param", "alpha", "0.5", "--plot", "{dest}"],
            ".png",
        ),
        (["compare", "--scenario", "{scenario}", "--save", "{dest}"], ".npz"),
        (["modes", "--rotor", "ch47-model", "--plot", "{dest}"], ".png"),
        (["bode", "--rotor", "ch47-model", "--output", "{dest}"], ".png"),
        (["calibrate", "{config}", "-o", "{dest}"], ".toml"),
        (["init", "scenario", "{dest}", "--force"], ".toml"),
    ],
    ids=[
        "run-npz",
        "run-json",
        "sweep-json",
        "sweep-csv",
        "sweep-plot",
        "compare-save",
        "modes-plot",
        "bode-output",
        "calibrate-output",
        "init",
    ],
)
def test_a_device_or_fifo_destination_is_refused_before_the_work(
    capsys, tmp_path, hover, monkeypatch, argv, suffix, node
):
    import hhc.studies.comparison
    import hhc.studies.run
    import hhc.studies.sweeps

    for mod, name in (
        (hhc.studies.run, "run_scenario"),
        (hhc.studies.sweeps, "sweep"),
        (hhc.studies.comparison, "compare"),
    ):
        monkeypatch.setattr(mod, name, _never)
    dest = NODES[node](tmp_path, suffix)
    config = Path(__file__).resolve().parents[1] / "models/data/ch47-model.calibration.toml"
    args = [a.format(scenario=hover, dest=dest, config=config) for a in argv]
    code, out, err = run(capsys, *args)
    assert code == 2, err
    assert err.strip().splitlines()[-1].startswith("hhc: error:")
    assert "not a regular file" in err and str(dest) in err
    assert (dest.is_symlink() and Path(os.path.realpath(dest)) == Path(os.devnull)) or (
        node == "fifo" and dest.exists() and not dest.is_file()
    )


def test_check_destination():
    with pytest.raises(InputError, match="a device or special file, not a regular file"):
        check_destination(os.devnull, "--save")
    with pytest.raises(InputError, match="is a folder"):
        check_destination(Path(__file__).parent, "--save")


def test_atomic_write_through_a_link_keeps_the_link(tmp_path):
    target = tmp_path / "real.txt"
    target.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    write_text(link, "new")
    assert link.is_symlink() and target.read_text() == "new"
    with pytest.raises(InputError, match="not a regular file"), atomic_path(os.devnull):
        raise AssertionError("never reached")


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs /dev/full")
@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["init", "scenario", "--list"]])
def test_a_full_stdout_is_an_error(argv):
    """The output is lost: the exit code says so (it was 0)."""
    with open("/dev/full", "w") as full:
        p = subprocess.run(
            [sys.executable, "-m", "hhc", *argv], stdout=full, stderr=subprocess.PIPE, text=True
        )
    assert p.returncode != 0
    assert "Traceback" not in p.stderr
    assert p.stderr.strip().splitlines()[-1].startswith("hhc: error:")


def test_margins_plot_writes_a_manifest_and_checks_its_folder_first(
    capsys, tmp_path, hover, monkeypatch
):
    import hhc.studies.margins

    code, _, err = run(capsys, "margins", hover, "--plot", f"{hover}/sub")
    assert code == 2 and f"{hover} is not a folder" in err
    real = hhc.studies.margins.margins
    monkeypatch.setattr(hhc.studies.margins, "margins", _never)
    code, _, err = run(capsys, "margins", hover, "--plot", f"{hover}/sub")
    assert code == 2
    monkeypatch.setattr(hhc.studies.margins, "margins", real)
    code, _, err = run(capsys, "margins", hover, "--plot", tmp_path / "m")
    assert code == 0, err
    manifest = json.loads((tmp_path / "m" / "manifest.json").read_text())
    assert manifest["files"] == ["margins_servoflap.png"]
    assert manifest["command"].startswith("hhc margins")


def test_compare_save_writes_a_manifest_and_checks_first(capsys, tmp_path, hover, monkeypatch):
    import hhc.studies.comparison

    real = hhc.studies.comparison.compare
    monkeypatch.setattr(hhc.studies.comparison, "compare", _never)
    code, _, err = run(capsys, "compare", "--scenario", hover, "--save", f"{hover}/c.npz")
    assert code == 2 and f"{hover} is not a folder" in err
    code, _, err = run(capsys, "compare", "--scenario", hover, "--save", tmp_path / "c.txt")
    assert code == 2 and "give a .npz or .json file" in err
    monkeypatch.setattr(hhc.studies.comparison, "compare", real)
    dest = tmp_path / "out" / "c.json"
    code, _, err = run(
        capsys,
        "compare",
        "--scenario",
        hover,
        "--actuators",
        "servoflap",
        "--controllers",
        "hhc",
        "--revolutions",
        "10",
        "--save",
        dest,
    )
    assert code == 0, err
    manifest = json.loads((dest.parent / "manifest.json").read_text())
    assert manifest["files"] == ["c.json"]
    from hhc import load_result

    assert len(load_result(dest).runs) == 1


def test_init_writes_a_manifest(capsys, tmp_path):
    dest = tmp_path / "s" / "user.toml"
    code, _, err = run(capsys, "init", "scenario", dest, "--from", "user_controller")
    assert code == 0, err
    manifest = json.loads((dest.parent / "manifest.json").read_text())
    assert manifest["files"] == ["user.toml", "user_controller.py"]
    assert manifest["command"].startswith("hhc init scenario")

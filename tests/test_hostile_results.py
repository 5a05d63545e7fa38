"""Issue 21, ``hhc plot`` and ``hhc.load_result`` on hostile files: the reader trusts nothing in
the file.  Each damaged, truncated, edited or special file ends in exit code 2 with one
``hhc: error:`` line naming the file (an :class:`~hhc.errors.InputError` from the API); a FIFO
is never waited on; a symbolic link to ``/dev/zero`` or a few compressed kilobytes that declare
gigabytes are refused before anything is read or allocated; non-finite numbers are drawn with
a warning saying how many and where."""

from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

from hhc import load_result
from hhc.cli import main
from hhc.errors import InputError, ResourceLimitError
from hhc.studies.run import run_scenario
from hhc.studies.scenario import load_scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
HOVER = (EXAMPLES / "hover_servoflap_hhc.toml").read_text()


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A 6-revolution hover run saved as .npz and .json."""
    d = tmp_path_factory.mktemp("saved")
    (d / "hover.toml").write_text(HOVER.replace("revolutions = 60", "revolutions = 6"))
    res = run_scenario(load_scenario(d / "hover.toml"))
    return res.save(d / "run.npz"), res.save(d / "run.json")


def plot(capsys, path, *extra):
    code = main(["plot", str(path), "--out", str(Path(path).parent / "figs"), *extra])
    out, err = capsys.readouterr()
    return code, err


def refused(capsys, path, pattern):
    """Exit code 2 with one error line naming the file and matching ``pattern``; the API
    raises an InputError with the same message."""
    code, err = plot(capsys, path)
    lines = err.strip().splitlines()
    assert code == 2, err
    assert "Traceback" not in err and lines[-1].startswith(f"hhc: error: {path}")
    assert pytest.approx(0) == sum("hhc: error" in x for x in lines[:-1])
    with pytest.raises(InputError, match=pattern):
        load_result(path)
    import re

    assert re.search(pattern, lines[-1]), lines[-1]


def _edit_json(saved, tmp_path, name, edit):
    doc = json.loads(saved[1].read_text())
    edit(doc)
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return path


# -- files that are not results, or not whole ----------------------------------------------------
def test_truncated_and_empty_archives(capsys, saved, tmp_path):
    raw = saved[0].read_bytes()
    for name, data in (
        ("trunc.npz", raw[: len(raw) // 2]),
        ("empty.npz", b""),
        ("head.npz", raw[:200]),
    ):
        (tmp_path / name).write_bytes(data)
        refused(capsys, tmp_path / name, r"not a saved hhc result \(not a \.npz archive")
    (tmp_path / "empty.json").write_text("")
    refused(capsys, tmp_path / "empty.json", r"not a saved hhc result \(not JSON")
    (tmp_path / "trunc.json").write_text(saved[1].read_text()[:500])
    refused(capsys, tmp_path / "trunc.json", r"not a saved hhc result \(not JSON")


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_a_link_to_dev_zero_is_refused_before_reading(capsys, tmp_path, suffix):
    link = tmp_path / f"zero{suffix}"
    link.symlink_to("/dev/zero")
    refused(capsys, link, r"is a device or special file, not a regular file")


def test_a_fifo_is_refused_without_waiting(capsys, tmp_path):
    fifo = tmp_path / "pipe.npz"
    os.mkfifo(fifo)
    refused(capsys, fifo, r"is a FIFO, not a regular file")


def test_deeply_nested_json(capsys, tmp_path):
    head = '{"format": "hhc-result", "version": 1, "kind": "RunResult", "data": '
    for name, text in (
        ("a.json", head + "[" * 100000 + "]" * 100000 + "}"),
        ("b.json", "[" * 100000 + "]" * 100000),
    ):
        (tmp_path / name).write_text(text)
        refused(capsys, tmp_path / name, "nested too deep")


def test_a_large_file_is_checked_against_the_budget(capsys, saved, tmp_path, monkeypatch):
    """The JSON parse takes up to JSON_EXPANSION times the file's size: a file larger than
    the budget / JSON_EXPANSION is refused before it is read."""
    from hhc._archive import JSON_EXPANSION

    size = saved[1].stat().st_size
    monkeypatch.setenv("HHC_MEMORY_BUDGET", str(size * JSON_EXPANSION - 1))
    refused(capsys, saved[1], "too large for a saved result")
    monkeypatch.setenv("HHC_MEMORY_BUDGET", str(size * JSON_EXPANSION))
    assert load_result(saved[1]).summary["revolutions"] == 6


def test_an_archive_declaring_gigabytes_is_refused_before_decompressing(capsys, saved, tmp_path):
    """A header declaring 2^34 doubles (128 GiB) behind a few compressed bytes."""
    with np.load(saved[0]) as z:
        meta = z["__meta__"]
    bomb = tmp_path / "bomb.npz"
    with zipfile.ZipFile(bomb, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        buf = io.BytesIO()
        np.lib.format.write_array(buf, meta)
        zf.writestr("__meta__.npy", buf.getvalue())
        hdr = io.BytesIO()
        np.lib.format.write_array_header_1_0(
            hdr, {"descr": "<f8", "fortran_order": False, "shape": (2**34,)}
        )
        zf.writestr("a0.npy", hdr.getvalue() + bytes(64))
    refused(capsys, bomb, "would need about 128 GiB of memory")
    with pytest.raises(ResourceLimitError):
        load_result(bomb)


def _npz(saved, tmp_path, name, edit):
    with np.load(saved[0]) as z:
        arrays = {k: z[k] for k in z.files}
    edit(arrays)
    path = tmp_path / name
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize(
    "edit, pattern",
    [
        (lambda a: a.pop("a3"), r"refers to an array 'a3' it does not hold"),
        (lambda a: a.pop("__meta__"), r"the archive has no __meta__"),
        (lambda a: a.__setitem__("__meta__", np.array("{{")), r"not JSON"),
        (lambda a: a.__setitem__("a0", np.array([["a"] * 6] * 6)), r"could not convert string"),
        (lambda a: a.__setitem__("a0", np.zeros((6, 2, 2))), r"harmonics has shape \(6, 2, 2\)"),
    ],
    ids=["missing-array", "no-meta", "meta-not-json", "text-array", "3d-array"],
)
def test_edited_archives(capsys, saved, tmp_path, edit, pattern):
    refused(capsys, _npz(saved, tmp_path, "edited.npz", edit), pattern)


def test_an_object_array_is_never_unpickled(capsys, saved, tmp_path):
    path = tmp_path / "obj.npz"
    with np.load(saved[0]) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["a0"] = np.array([1, "a", None], dtype=object)
    np.savez(path, **arrays)  # allow_pickle is np.savez's default
    refused(capsys, path, r"holds object, not numbers or text; objects are never unpickled")


def _sim(d):
    return d["data"]["simulation"]


@pytest.mark.parametrize(
    "edit, pattern",
    [
        (lambda d: d["data"].pop("simulation"), r"the entry 'simulation' is missing"),
        (lambda d: d["data"].pop("summary"), r"the entry 'summary' is missing"),
        (lambda d: _sim(d).pop("harmonics"), r"the entry 'harmonics' is missing"),
        (lambda d: _sim(d)["plant"].pop("groups"), r"the entry 'groups' is missing"),
        (lambda d: d.__setitem__("data", [1, 2]), r"its data is a list, not a table"),
        (lambda d: d["data"].__setitem__("simulation", "x"), r"wrong type or shape"),
        (lambda d: d["data"].__setitem__("summary", [1]), r"wrong type or shape|summary is not"),
        (lambda d: _sim(d).__setitem__("steps_per_rev", "x"), r"wrong type or shape"),
        (lambda d: _sim(d).__setitem__("steps_per_rev", 0), r"steps_per_rev = 0, expected >= 1"),
        (lambda d: _sim(d).__setitem__("steps_per_rev", -3), r"steps_per_rev = -3"),
        (lambda d: _sim(d).__setitem__("steps_per_rev", 10**9), r"would need about .* GiB"),
        (lambda d: _sim(d)["plant"].__setitem__("n_blades", 10**12), r"would need about"),
        (lambda d: _sim(d)["plant"].__setitem__("n_blades", 0), r"n_blades = 0"),
        (lambda d: _sim(d)["harmonics"][0].append(1.0), r"inhomogeneous"),
        (lambda d: _sim(d).__setitem__("harmonics", [["a"] * 6] * 6), r"could not convert"),
        (lambda d: _sim(d)["vibration"].pop(), r"vibration has shape \(5,\), expected \(6,\)"),
        (lambda d: _sim(d)["samples"]["outputs"].pop(), r"samples/outputs .* \(383, 3\)"),
        (lambda d: _sim(d).__setitem__("samples", [1]), r"wrong type or shape"),
        (lambda d: _sim(d)["plant"]["groups"][0].__setitem__("index", [0, 1, 99]),
         r"input positions \[0, 1, 99\], expected three of 0-2"),
        (lambda d: _sim(d).__setitem__("limits", {"servoflap": "x"}), r"could not convert"),
        (lambda d: _sim(d).__setitem__("peaks", {"continuous": 3}), r"wrong type or shape"),
        (lambda d: d.__setitem__("kind", "Foo"), r"holds a Foo, not a SimulationResult"),
        (lambda d: d.__setitem__("version", "1"), r"result format version '1'"),
        (lambda d: d.__setitem__("version", True), r"result format version True"),
        (lambda d: d["data"]["summary"].__setitem__("blade_outputs", {"psi_deg": "x"}),
         r"its content cannot be drawn"),
    ],
    ids=["no-simulation", "no-summary", "no-harmonics", "no-groups", "data-list",
         "simulation-str", "summary-list", "K-str", "K-0", "K-negative", "K-1e9",
         "blades-1e12", "blades-0", "ragged", "text-harmonics", "short-vibration",
         "short-outputs", "samples-list", "group-index", "limit-str", "peaks-int",
         "unknown-kind", "version-str", "version-bool", "blade-outputs"],
)  # fmt: skip
def test_edited_json_results(capsys, saved, tmp_path, edit, pattern):
    path = _edit_json(saved, tmp_path, "edited.json", edit)
    code, err = plot(capsys, path)
    assert code == 2 and "Traceback" not in err, err
    import re

    assert re.search(pattern, err.strip().splitlines()[-1]), err


def test_a_sweep_with_mistyped_rows(capsys, tmp_path):
    from hhc.studies.sweeps import SweepResult

    rows = (
        {"case": 0, "alpha": 0.5, "vibration_reduction_percent": "x"},
        {"case": 1, "alpha": "y", "vibration_reduction_percent": 3.0},
    )
    sweep = SweepResult({}, {"alpha": [0.5, 1.0]}, rows, backend="serial", workers=1, elapsed_s=0)
    path = sweep.save(tmp_path / "sweep.json")
    code, err = plot(capsys, path)
    assert code == 2 and "Traceback" not in err, err
    assert err.strip() == (
        f"hhc: error: {path}: its content cannot be drawn (ValueError: could not convert string "
        "to float: 'x'); the file is damaged or was edited"
    )


@pytest.mark.parametrize("value", ["NaN", "1e999", "-1e999"])
def test_non_finite_numbers_are_drawn_with_a_warning(capsys, saved, tmp_path, value):
    """JSON's NaN/Infinity literals and an overflowing 1e999 (parsed as inf) in two histories:
    drawn as gaps, with one note counting them (it was silent)."""
    text = saved[1].read_text()
    doc = json.loads(text)
    n_vib = len(_sim(doc)["vibration"])
    vib = json.dumps(_sim(doc)["vibration"], separators=(",", ":"))
    assert text.count(vib) == 1
    edited = text.replace(vib, vib.replace("[", f"[{value},", 1).rsplit(",", 1)[0] + "]")
    path = tmp_path / "nan.json"
    path.write_text(edited)
    code, err = plot(capsys, path)
    assert code == 0, err
    notes = [x for x in err.splitlines() if x.startswith("note:") and "not finite" in x]
    assert len(notes) == 1 and "1 in vibration" in notes[0] and str(path) in notes[0]
    with pytest.warns(UserWarning, match=r"1 values are not finite"):
        res = load_result(path)
    assert len(res.simulation.vibration) == n_vib and not np.isfinite(res.simulation.vibration[0])
    assert (tmp_path / "figs" / "run_time_history.png").is_file()


def test_nan_in_an_archive_is_counted(capsys, saved, tmp_path):
    def edit(a):
        a["a0"][1, 1] = np.nan
        a["a0"][2, 2] = np.inf

    path = _npz(saved, tmp_path, "nan.npz", edit)
    code, err = plot(capsys, path)
    assert code == 0 and "2 values are not finite (NaN or infinity: 2 in harmonics)" in err


def test_the_saved_files_still_load_and_plot_quietly(capsys, saved):
    for path in saved:
        code, err = plot(capsys, path)
        assert code == 0 and "not finite" not in err and "error" not in err, err

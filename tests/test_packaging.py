"""Packaging as a user meets it: the version in one place, ``hhc --version`` and ``python -m hhc``,
the typed marker, and ``hhc init``, whose templates are generated from the built-in files and
the option schema so that they cannot drift from what the toolbox reads."""

from __future__ import annotations

import dataclasses
import importlib.metadata
import math
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tomllib
import zipfile
from importlib import resources
from pathlib import Path

import pytest

import hhc
from hhc.cli import main
from hhc.controllers.registry import CONTROLLERS
from hhc.models import BUILTIN_ROTORS, load_rotor
from hhc.models.calibration_config import load_calibration
from hhc.studies import schema
from hhc.studies.scenario import default_study, load_scenario
from hhc.studies.templates import example_names, scenario_template

ROOT = Path(__file__).resolve().parents[1]


def test_version_is_the_distributions():
    assert hhc.__version__ == importlib.metadata.version("hhc")


def test_version_flag_and_python_dash_m(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"hhc {hhc.__version__}"
    proc = subprocess.run(
        [sys.executable, "-m", "hhc", "--version"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"hhc {hhc.__version__}"


def test_typed_marker_is_package_data():
    assert resources.files("hhc").joinpath("py.typed").is_file()


def test_scenario_template_reads_back_to_the_default_study(tmp_path):
    """The template is a scenario file: it reads back to the default study (title and
    description aside) and names every key of the schema and of its controller."""
    path = tmp_path / "s.toml"
    assert main(["init", "scenario", str(path)]) == 0
    sc = load_scenario(path)
    expect = default_study().to_dict(complete=True)
    got = sc.to_dict(complete=True)
    for d in (expect, got):
        d.pop("title", None), d.pop("description", None)
    assert got == expect
    text = path.read_text()
    keys = [o.key for o in schema.TOP_OPTIONS]
    for opts, subs, _, _ in schema.SECTIONS.values():
        keys += [o.key for o in opts] + [o.key for so in subs.values() for o in so]
    keys += [o.key for o in CONTROLLERS[sc.controller.name].options]
    for key in keys:
        assert f"# {key}: " in text, key
    assert all(len(line) <= 100 for line in text.splitlines())


#: the keys of the [controller] table itself (name, design), beside the controller's options
CONTROLLER_KEYS = {o.key for o in schema.CONTROLLER_OPTIONS}


def _option_lines(text: str) -> set[str]:
    """The keys the template documents inside its [controller] table."""
    table = text.split("\n[controller]\n")[1].split("\n[")[0]
    return set(re.findall(r"^# ([A-Za-z_][A-Za-z0-9_]*): ", table, flags=re.M))


@pytest.mark.parametrize("name", list(CONTROLLERS), ids=str)
def test_scenario_template_for_each_controller(tmp_path, name):
    """``hhc init scenario --controller NAME`` writes that controller with its options only
    (every one documented, none of another controller's), it reads back to the default study
    with that controller at its defaults, and it runs (2 revolutions)."""
    from hhc.studies.run import run_scenario
    from hhc.studies.scenario import ControllerSpec

    path = tmp_path / "s.toml"
    assert main(["init", "scenario", str(path), "--controller", name]) == 0
    text = path.read_text()
    assert _option_lines(text) == CONTROLLER_KEYS | {o.key for o in CONTROLLERS[name].options}
    sc = load_scenario(path)
    given = {}
    if name == "open-loop":  # u_deg has no default: zero on the 2m command harmonics
        from hhc.studies.scenario import plant_of

        given = {"u_deg": [0.0] * (2 * plant_of(default_study())[0].n_inputs)}
    assert sc.controller == ControllerSpec(name, given)
    expect = dataclasses.replace(default_study(), controller=ControllerSpec(name, given))
    got, want = sc.to_dict(complete=True), expect.to_dict(complete=True)
    for d in (got, want):
        d.pop("title", None), d.pop("description", None)
    assert got == want
    run = run_scenario(sc.with_values({"simulation.revolutions": 2}))
    assert run.simulation.revolutions == 2
    assert math.isfinite(run.summary["final_vibration_g"])
    assert all(len(line) <= 100 for line in text.splitlines())


def test_scenario_template_from_an_example_with_another_controller(tmp_path, capsys):
    """``--from EXAMPLE --controller NAME``: the example's values with NAME at its defaults;
    ``--controller`` is refused for the other kinds and an unknown name is named."""
    from hhc.studies.scenario import ControllerSpec

    path = tmp_path / "s.toml"
    argv = ["init", "scenario", str(path), "--from", "hover_servoflap_hhc", "--controller", "lqg"]
    assert main(argv) == 0
    example = load_scenario(ROOT / "examples" / "hover_servoflap_hhc.toml")
    got = load_scenario(path).to_dict(complete=True)
    want = dataclasses.replace(example, controller=ControllerSpec("lqg")).to_dict(complete=True)
    for d in (got, want):
        d.pop("title", None), d.pop("description", None)
    assert got == want
    assert _option_lines(path.read_text()) == CONTROLLER_KEYS | {
        o.key for o in CONTROLLERS["lqg"].options
    }
    capsys.readouterr()
    assert main(["init", "rotor", str(tmp_path / "r.toml"), "--controller", "lqg"]) == 2
    assert "--controller applies to 'hhc init scenario' only" in capsys.readouterr().err
    assert main(["init", "scenario", str(tmp_path / "x.toml"), "--controller", "lqr"]) == 2
    assert "unknown controller 'lqr'" in capsys.readouterr().err


def test_commented_out_tables_become_valid_when_uncommented():
    """The airload and noise tables are written commented out; uncommented they are valid."""
    lines = []
    for line in scenario_template().splitlines():
        if line.startswith("# [disturbance.airload]") or line.startswith("# [noise]"):
            line = line[2:]
        elif line.startswith(("# amplitude_deg =", "# std_g =")):
            line = line[2:]
        lines.append(line)
    data = tomllib.loads("\n".join(lines))
    assert "airload" in data["disturbance"] and "noise" in data
    from hhc.studies.scenario import scenario_from_dict

    sc = scenario_from_dict(data, "uncommented")
    assert sc.airload is not None and sc.noise is not None


@pytest.mark.parametrize("rotor", sorted(BUILTIN_ROTORS), ids=str)
def test_rotor_template_is_the_builtin_rotor(tmp_path, rotor):
    path = tmp_path / "r.toml"
    assert main(["init", "rotor", str(path), "--from", rotor]) == 0
    assert load_rotor(path).summary() == load_rotor(rotor).summary()


def test_calibration_template_is_the_builtin_config(tmp_path):
    path = tmp_path / "c.toml"
    assert main(["init", "calibration", str(path)]) == 0
    shipped = load_calibration(ROOT / "models" / "data" / "ch47-model.calibration.toml")
    assert load_calibration(path).name == shipped.name


def test_example_scenarios_are_shipped(tmp_path, capsys):
    """``--list`` names the repository's examples and ``--from`` writes each one unchanged."""
    names = sorted(p.stem for p in (ROOT / "examples").glob("*.toml"))
    assert example_names() == names
    assert main(["init", "scenario", "--list"]) == 0
    assert capsys.readouterr().out.split() == names
    for name in names:
        path = tmp_path / f"{name}.toml"
        assert main(["init", "scenario", str(path), "--from", name]) == 0
        assert path.read_text() == (ROOT / "examples" / f"{name}.toml").read_text()
    # an example of a user controller comes with its module, and runs where it was written
    written = tmp_path / "user_controller.py"
    assert written.read_text() == (ROOT / "examples" / "user_controller.py").read_text()
    assert load_scenario(tmp_path / "user_controller.toml").controller.name.endswith(
        ":LeakyHarmonicIntegrator"
    )


def test_init_refuses_to_overwrite_and_unknown_names(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text("keep")
    assert main(["init", "scenario", str(path)]) == 2
    assert "exists; give --force" in capsys.readouterr().err
    assert path.read_text() == "keep"
    assert main(["init", "scenario", str(path), "--force"]) == 0
    capsys.readouterr()
    assert main(["init", "rotor", str(tmp_path / "r.toml"), "--from", "uh60"]) == 2
    assert "rotor 'uh60' is not built in; choose from h34, ch47-model" in capsys.readouterr().err
    assert main(["init", "scenario", str(tmp_path / "x.toml"), "--from", "nope"]) == 2
    assert "no example scenario 'nope'" in capsys.readouterr().err


# --- the built distributions ------------------------------------------------------------------

#: what `make docs`, `make demo` and a test run leave in a working tree (all git-ignored): none
#: of it may reach the sdist or the wheel
GENERATED = (
    "docs/_build/html/index.html",
    "docs/api/hhc.rst",
    "docs/auto_examples/model_tour.py",
    "docs/sg_execution_times.rst",
    "tests/__pycache__/test_layout.cpython-311.pyc",
    "out/run_time_history.png",
    ".hypothesis/examples/x",
)
#: files the build writes into the sdist
SDIST_METADATA = ("PKG-INFO", "setup.cfg", "hhc.egg-info/")


def _tracked() -> list[str] | None:
    """The version-controlled files of the repository, or None outside a git checkout."""
    try:
        proc = subprocess.run(
            ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True, timeout=60
        )
    except OSError:
        return None
    if proc.returncode != 0:
        return None
    return [f for f in proc.stdout.split("\0") if f]


@pytest.fixture(scope="module")
def dists(tmp_path_factory):
    """The sdist and the wheel built from a copy of the version-controlled files (plus the
    generated leftovers of GENERATED), and the wheel built again from the unpacked sdist, as
    ``python -m build`` does.  The build backend declared in pyproject.toml is installed from
    the package index into a scratch folder (the project's venv may hold an older
    setuptools)."""
    tmp = tmp_path_factory.mktemp("dist")
    tracked = _tracked()
    if tracked is None:
        pytest.skip("not a git checkout: the version-controlled file list is unknown")
    src = tmp / "src"
    for name in tracked:
        path, dest = ROOT / name, src / name
        dest.parent.mkdir(parents=True, exist_ok=True)
        if path.is_symlink():
            dest.symlink_to(path.readlink())
        elif path.is_file():
            shutil.copy2(path, dest)
    for name in GENERATED:
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        (src / name).write_text("generated\n")
    requires = tomllib.loads((ROOT / "pyproject.toml").read_text())["build-system"]["requires"]
    backend = tmp / "backend"
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--target", str(backend), *requires],
        capture_output=True,
        text=True,
        timeout=600,
    )
    if proc.returncode != 0:
        tail = (proc.stderr.strip().splitlines() or ["?"])[-1]
        pytest.skip(f"no build backend: pip could not install {requires} ({tail})")

    def build(kind: str, where: Path) -> Path:
        out = tmp / f"out-{kind}-{where.name}"
        code = f"from setuptools import build_meta as b; print(b.build_{kind}({str(out)!r}))"
        proc = subprocess.run(
            [sys.executable, "-c", code],
            cwd=where,
            capture_output=True,
            text=True,
            timeout=600,
            env={**os.environ, "PYTHONPATH": str(backend)},
        )
        assert proc.returncode == 0, proc.stderr[-3000:]
        return out / proc.stdout.strip().splitlines()[-1]

    sdist = build("sdist", src)
    wheel = build("wheel", src)
    with tarfile.open(sdist) as tar:
        tar.extractall(tmp / "unpacked", filter="tar")
    (top,) = (tmp / "unpacked").iterdir()
    return {"sdist": sdist, "wheel": wheel, "wheel_from_sdist": build("wheel", top)}


def _wheel_files(path: Path) -> set[str]:
    with zipfile.ZipFile(path) as zf:
        return {n for n in zf.namelist() if not n.endswith("/")}


def _source_packages() -> set[str]:
    """Every folder with an ``__init__.py`` under hhc/, models/ and controllers/, as the
    installed package path (hhc/models and hhc/controllers are links to the latter two)."""
    out = set()
    for folder, prefix in (
        ("hhc", "hhc"),
        ("models", "hhc/models"),
        ("controllers", "hhc/controllers"),
    ):
        root = ROOT / folder
        for init in root.rglob("__init__.py"):
            if init.resolve().is_relative_to(root.resolve()):
                out.add("/".join([prefix, *init.parent.relative_to(root).parts]))
    return out


def test_wheel_has_every_subpackage_module_and_data_file(dists):
    files = _wheel_files(dists["wheel"])
    packages = _source_packages()
    assert {"hhc", "hhc/models", "hhc/controllers", "hhc/core", "hhc/cli"} <= packages
    missing = sorted(p for p in packages if f"{p}/__init__.py" not in files)
    assert not missing, f"subpackages missing from the wheel: {missing}"
    modules = {
        f"{prefix}/{p.relative_to(ROOT / folder).as_posix()}"
        for folder, prefix in (("models", "hhc/models"), ("controllers", "hhc/controllers"))
        for p in (ROOT / folder).rglob("*.py")
    } | {
        p.relative_to(ROOT).as_posix()
        for p in (ROOT / "hhc").rglob("*.py")
        if p.resolve().is_relative_to((ROOT / "hhc").resolve())
    }
    assert sorted(modules - files) == []
    data = {"hhc/py.typed"}
    data |= {f"hhc/models/data/{p.name}" for p in (ROOT / "models" / "data").glob("*.toml")}
    data |= {f"hhc/examples/{p.name}" for p in (ROOT / "examples").glob("*.toml")}
    data |= {
        p.relative_to(ROOT).as_posix()
        for p in (ROOT / "hhc").rglob("*.pyi")
        if p.resolve().is_relative_to((ROOT / "hhc").resolve())
    }
    data |= {f"hhc/controllers/{p.name}" for p in (ROOT / "controllers").glob("*.pyi")}
    assert len(data) > 5
    assert sorted(data - files) == []


def test_wheel_installs_one_namespace_and_nothing_else(dists):
    """Only ``hhc`` and its metadata: no top-level ``models`` / ``controllers`` claimed in a
    user's environment, nothing from tests/ or docs/ (built or not)."""
    files = _wheel_files(dists["wheel"])
    tops = {f.split("/")[0] for f in files}
    assert tops == {"hhc", "hhc-" + hhc.__version__ + ".dist-info"}
    stray = sorted(f for f in files if "/tests/" in f or "_build" in f or "__pycache__" in f)
    assert stray == []


def test_wheel_from_the_sdist_is_the_same(dists):
    """The sdist carries everything the wheel is built from."""
    a, b = _wheel_files(dists["wheel"]), _wheel_files(dists["wheel_from_sdist"])
    assert sorted(a ^ b) == []


def test_sdist_is_the_version_controlled_files(dists):
    """Built after `make docs` and a test run, the sdist still holds only version-controlled
    files (and the metadata the build writes), and every file `make test` needs."""
    tracked = set(_tracked() or ())
    with tarfile.open(dists["sdist"]) as tar:
        names = [m.name.split("/", 1)[1] for m in tar.getmembers() if m.isfile()]
    # hhc/models/... is stored through the link: the tracked file is models/...
    links = {
        "hhc/models/": "models/",
        "hhc/controllers/": "controllers/",
        "hhc/examples/": "examples/",
    }

    def source(name: str) -> str:
        for link, folder in links.items():
            if name.startswith(link):
                return folder + name.removeprefix(link)
        return name

    untracked = sorted(
        n for n in names if source(n) not in tracked and not n.startswith(SDIST_METADATA)
    )
    assert untracked == [], f"the sdist carries files git does not track: {untracked}"
    have = {source(n) for n in names}
    needed = [
        f
        for f in tracked
        if f.startswith(("tests/", "examples/", "docs/", "benchmarks/", "models/", "controllers/"))
        or f in ("Makefile", "pyproject.toml", "README.md", "LICENSE", "MANIFEST.in")
    ]
    assert sorted(set(needed) - have) == []

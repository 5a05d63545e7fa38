"""Commented templates of the toolbox's input files, generated so that they cannot drift.

* :func:`scenario_template`: a scenario with every section and key of the option schema
  (:mod:`hhc.studies.schema` and the controller registry), each preceded by its description,
  unit, allowed values and default, set to the values of the default study; it runs as written
  (``hhc init scenario s.toml && hhc run s.toml``).  Tables the study does not use (an airload
  disturbance, noise) are written commented out.
* :func:`rotor_template` and :func:`calibration_template`: the built-in rotor and calibration
  files (commented by their authors), with a header naming where they came from.
* :func:`example_names` / :func:`example_scenario`: the example scenarios shipped with the
  package (the repository's ``examples/*.toml``).

``hhc init rotor|scenario|calibration FILE`` writes them.
"""

from __future__ import annotations

import textwrap
from importlib import resources
from pathlib import Path

from hhc import __version__
from hhc._toml import toml_value
from hhc.controllers.registry import CONTROLLERS
from hhc.controllers.registry import entry as controller_entry
from hhc.conventions import harmonic_vector_names
from hhc.errors import InputError
from hhc.models import BUILTIN_ROTORS
from hhc.options import thaw

from . import schema
from .scenario import ControllerSpec, default_study, load_scenario, plant_of

__all__ = [
    "CALIBRATIONS",
    "calibration_template",
    "example_modules",
    "example_names",
    "example_scenario",
    "rotor_template",
    "scenario_template",
]

#: built-in calibration configurations (rotor name -> file in hhc.models' data)
CALIBRATIONS = {"ch47-model": "ch47-model.calibration.toml"}
_WIDTH = 100


def _comment(text: str, prefix: str = "# ") -> list[str]:
    return textwrap.wrap(
        text, _WIDTH, initial_indent=prefix, subsequent_indent=prefix, break_on_hyphens=False
    )


def _keys(options, values: dict, *, active: bool) -> list[str]:
    """Comment and assignment lines of ``options`` (an absent value: the comment only)."""
    out = []
    for opt in options:
        out += _comment(f"{opt.key}: {opt.summary()}")
        v = values.get(opt.key)
        if v is None and not active:  # a commented-out table shows every key it can have
            if opt.required and opt.kind == "floats" and opt.length:
                v = [0.0] * opt.length
            elif not opt.required and opt.default is not None:
                v = thaw(opt.default) if isinstance(opt.default, tuple) else opt.default
        if v is not None:
            line = f"{opt.key} = {toml_value(v)}"
            out.append(line if active else f"# {line}")
    return out


def _section(path: str, doc: str | None, options, values, *, active: bool) -> list[str]:
    out = [""]
    if doc:
        out += _comment(doc[0].upper() + doc[1:] + ".")
    out.append(f"[{path}]" if active else f"# [{path}]")
    return out + _keys(options, values, active=active)


def scenario_template(controller: str | None = None, *, example: str | None = None) -> str:
    """A scenario with every key of the schema, commented, set to the default study.

    Parameters
    ----------
    controller : str, optional
        A registered controller (or a user controller ``module:Class``): the template names
        it and writes its options (with their defaults) and no other controller's.  Default:
        the study's own controller.
    example : str, optional
        One of :func:`example_names`: its values instead of the default study's (with
        ``controller``, the example switched to that controller).

    Returns
    -------
    str
        TOML text; :func:`hhc.studies.scenario.load_scenario` reads it back to the default
        study (title aside) or the example, with ``controller`` and its default options.

    Raises
    ------
    InputError
        If ``controller`` or ``example`` is unknown (with close matches).
    """
    import dataclasses

    base = default_study() if example is None else _load_example(example)
    if controller is not None:
        spec = ControllerSpec(controller, _required_options(controller, base))
        base = dataclasses.replace(base, controller=spec)
    sc = base.with_values({"title": "my study", "description": "written by hhc init scenario"})
    d = sc.to_dict(complete=True)
    what = (
        "the default study's (model CH-47, mu = 0.2, servoflap, 3/rev hub disturbance)"
        if example is None
        else f"those of the example scenario {example!r}"
    )
    entry = CONTROLLERS.get(sc.controller.name)
    ctl = entry.description if entry is not None else sc.controller.name
    lines = [
        f"# An hhc scenario (written by `hhc init scenario`, hhc {__version__}): one closed loop.",
        *_comment(
            "Every key of the format is listed with its description, unit, allowed values and "
            f"default; the values are {what}, with the controller '{sc.controller.name}' "
            f"({ctl}) and its options only.  Edit what you need and run it with `hhc run "
            "FILE`.  Commented-out tables are optional; keys that are absent take their "
            "default."
        ),
        "",
    ]
    lines += _keys(schema.TOP_OPTIONS, d, active=True)
    for name, (opts, subs, _required, doc) in schema.SECTIONS.items():
        values = d.get(name, {})
        if name == "controller":
            lines += _controller(values)
            continue
        present = name in d
        if opts or not subs:
            lines += _section(name, doc, opts, values, active=present)
        else:
            lines += [""] + _comment(doc[0].upper() + doc[1:] + ".")
        for sub, sub_opts in subs.items():
            sub_values = values.get(sub, {})
            lines += _section(f"{name}.{sub}", None, sub_opts, sub_values, active=sub in values)
    return "\n".join(lines) + "\n"


def _required_options(name: str, base) -> dict:
    """Values for the options of controller ``name`` that have no default: the open-loop
    command harmonics of the plant, all zero (the plant of ``base``)."""
    out: dict = {}
    for opt in controller_entry(name, "hhc init scenario --controller").options:
        if not opt.required:
            continue
        if name == "open-loop" and opt.key == "u_deg":
            pl = plant_of(base)[0]
            names = harmonic_vector_names(list(pl.input_names), pl.harmonic)
            out["u_deg"] = [0.0] * len(names)  # in the order of the names
        elif opt.kind == "floats" and opt.length:
            out[opt.key] = [0.0] * opt.length
        else:
            raise InputError(
                f"hhc init scenario --controller {name}: option {opt.key!r} has no default; "
                "write the template without --controller and set the controller by hand"
            )
    return out


def _load_example(name: str):
    """The example scenario ``name`` as a :class:`~hhc.studies.scenario.Scenario`."""
    stem = name[:-5] if name.endswith(".toml") else name
    example_scenario(stem)  # an unknown name raises, naming the examples
    with resources.as_file(_example_files(".toml")[f"{stem}.toml"]) as path:
        return load_scenario(path)


def _controller(values: dict) -> list[str]:
    name = values["name"]
    entry = controller_entry(name, "hhc init scenario --controller")
    doc = (
        "the controller: name is a registered controller (" + ", ".join(CONTROLLERS) + ") or a "
        "user controller 'package.module:Class'; its other keys depend on the name (those of "
        f"'{name}', {entry.description}, below; docs/scenario-format.md lists them all)"
    )
    lines = ["", *_comment(doc[0].upper() + doc[1:] + "."), "[controller]"]
    lines += _keys(schema.SECTIONS["controller"][0], values, active=True)
    return lines + _keys(entry.options, values, active=True)


def _data_text(name: str) -> str:
    return resources.files("hhc.models").joinpath("data", name).read_text(encoding="utf-8")


def rotor_template(name: str = "ch47-model") -> str:
    """The built-in rotor file ``name`` (commented), to copy and edit.

    Parameters
    ----------
    name : str, optional
        A built-in rotor (``ch47-model``, ``h34``).

    Returns
    -------
    str

    Raises
    ------
    InputError
        If ``name`` is not a built-in rotor.
    """
    if name not in BUILTIN_ROTORS:
        raise InputError(f"rotor {name!r} is not built in; choose from {', '.join(BUILTIN_ROTORS)}")
    head = (
        f"# Written by `hhc init rotor` (hhc {__version__}) from the built-in rotor {name!r}: "
        "the format is\n# docs/conventions.md and the README's 'Rotor files'; load it with "
        '[rotor] name = "<this file>".\n#\n'
    )
    return head + _data_text(BUILTIN_ROTORS[name])


def calibration_template(name: str = "ch47-model") -> str:
    """The built-in calibration configuration of rotor ``name`` (``hhc calibrate`` input).

    Parameters
    ----------
    name : str, optional
        A rotor with a built-in calibration (:data:`CALIBRATIONS`).

    Returns
    -------
    str

    Raises
    ------
    InputError
        If there is no built-in calibration of ``name``.
    """
    if name not in CALIBRATIONS:
        raise InputError(
            f"no built-in calibration of {name!r}; choose from {', '.join(CALIBRATIONS)}"
        )
    head = (
        f"# Written by `hhc init calibration` (hhc {__version__}) from the built-in "
        f"calibration of {name!r};\n# run it with `hhc calibrate <this file> -o rotor.toml`.\n#\n"
    )
    return head + _data_text(CALIBRATIONS[name])


def _examples_dir():
    """The shipped example folder as a traversable (``hhc.examples``, a namespace package of
    data installed; the repository's ``examples/`` in the source tree)."""
    try:
        return resources.files("hhc.examples")
    except (ModuleNotFoundError, TypeError):
        return Path(__file__).resolve().parents[2] / "examples"


def _example_files(suffix: str) -> dict:
    return {f.name: f for f in _examples_dir().iterdir() if f.name.endswith(suffix)}


def example_names() -> list[str]:
    """The example scenarios shipped with the package (file stems), sorted.

    Returns
    -------
    list of str
    """
    return sorted(name[:-5] for name in _example_files(".toml"))


def example_scenario(name: str) -> str:
    """The text of the shipped example scenario ``name``.

    Parameters
    ----------
    name : str
        One of :func:`example_names` (with or without ``.toml``).

    Returns
    -------
    str

    Raises
    ------
    InputError
        If there is no such example.
    """
    stem = name[:-5] if name.endswith(".toml") else name
    names = example_names()
    if stem not in names:
        raise InputError(f"no example scenario {name!r}; choose from {', '.join(names)}")
    return _example_files(".toml")[f"{stem}.toml"].read_text(encoding="utf-8")


def example_modules(name: str) -> dict[str, str]:
    """The Python modules shipped beside example ``name`` that its scenario names (a user
    controller ``module:Class``): file name -> text.

    Parameters
    ----------
    name : str
        One of :func:`example_names`.

    Returns
    -------
    dict of str to str
        Empty for an example of a built-in controller.
    """
    import tomllib

    data = tomllib.loads(example_scenario(name))
    controller = data.get("controller", {}).get("name", "")
    if ":" not in controller:
        return {}
    name = controller.split(":")[0].split(".")[0] + ".py"
    module = _example_files(".py").get(name)
    return {} if module is None else {name: module.read_text(encoding="utf-8")}

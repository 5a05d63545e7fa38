"""Property-based hostility (issue 11): random mutations of the built-in rotor files and of the
example scenarios (a value of another type, a sign flip, a magnitude of 1e300, a key removed,
an unknown key) end in success or in a clean error of the documented classes, never in another
exception.

Documented classes: :class:`~hhc.errors.InputError` (bad input: every rotor, scenario and option
error, the resource limit) and, for inputs that are valid but cannot be built or run,
:class:`~hhc.errors.ModelError` / :class:`~hhc.errors.RunError`.  Rotors are taken as far as
their blade modes (so the mutated tables reach the finite elements); scenarios are validated,
which loads and checks their rotor too.  The example counts keep the module at a few seconds.
"""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hhc.errors import InputError, ModelError, RunError
from hhc.models import blade_modes, nondimensional, rotor_from_dict
from hhc.studies.scenario import scenario_from_dict

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
ROTORS = {
    name: tomllib.loads(resources.files("hhc.models").joinpath("data", f"{name}.toml").read_text())
    for name in ("ch47-model", "h34")
}
SCENARIOS = {p.name: tomllib.loads(p.read_text()) for p in sorted(EXAMPLES.glob("*.toml"))}
CLEAN = (InputError, ModelError, RunError)


def _paths(node, prefix=()):
    """Every (path, value) of a parsed TOML document, tables and lists included."""
    yield prefix, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


#: replacement values: other types, signs, extreme magnitudes, non-finite numbers
HOSTILE = st.one_of(
    st.sampled_from(
        [
            True,
            False,
            0,
            -1,
            1e300,
            -1e300,
            1e-300,
            math.inf,
            -math.inf,
            math.nan,
            10**30,
            "",
            "x",
            [],
            [1, 2],
            [[0.5, "a"]],
            {},
            {"a": 1},
            1_000_000_000,
        ]
    ),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**12), max_value=10**12),
    st.text(max_size=5),
)


@st.composite
def mutated(draw, documents):
    """A deep copy of one document with 1-3 mutations: a value replaced (by a hostile value, its
    negative or itself times 1e6), a key removed or an unknown key added."""
    name = draw(st.sampled_from(sorted(documents)))
    doc = copy.deepcopy(documents[name])
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p, _ in _paths(doc) if p]
        path = draw(st.sampled_from(paths))
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        last = path[-1]
        old = parent[last]
        action = draw(st.sampled_from(["replace", "negate", "scale", "remove", "unknown"]))
        if action == "negate" and isinstance(old, int | float) and not isinstance(old, bool):
            parent[last] = -old
        elif action == "scale" and isinstance(old, int | float) and not isinstance(old, bool):
            parent[last] = old * 1e6
        elif action == "remove":
            del parent[last]
        elif action == "unknown" and isinstance(parent, dict):
            parent["unknown_key"] = copy.deepcopy(draw(HOSTILE))
        else:
            # a copy: the sampled lists and tables are shared between examples, and a later
            # mutation inside one would alter the pool (or make a list contain itself)
            parent[last] = copy.deepcopy(draw(HOSTILE))
    return name, doc


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
)
@given(mutated(ROTORS))
def test_mutated_rotor_files_fail_cleanly(case):
    """A mutated rotor file is either a valid rotor whose blade modes can be computed, or a
    clean RotorInputError/ModelError; never a TypeError, OverflowError or KeyError."""
    name, doc = case
    try:
        props = rotor_from_dict(doc, name)
        blade_modes(nondimensional(props), n_modes=6, n_elements=12)
    except CLEAN:
        pass


@settings(
    max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None
)
@given(mutated(SCENARIOS))
def test_mutated_scenarios_fail_cleanly(case):
    """A mutated example scenario validates (its rotor loaded and checked) or is a clean
    ScenarioError; never another exception."""
    name, doc = case
    try:
        scenario_from_dict(doc, name, base_dir=EXAMPLES)
    except CLEAN:
        pass

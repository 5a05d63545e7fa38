"""The per-span part of a sweep's periodic plants is only the servoflap's columns (issue 20,
item 2).

A(psi) of the periodic plant does not depend on the servoflap (thesis Eqs. 2.49, 2.51, 2.66
put the flap in the inputs only), so with the states ordered [rotor and swashplate servo,
flap servos] every map is block upper triangular and its first block is the same for every
flap span.  Beyond the sub-step and step maps (``test_shared_maps*.py``), a flap span then

* evaluates only its servoflap's generator columns (:meth:`PeriodicPlant.group_columns`,
  :meth:`LTPRotor.input_columns`, :func:`actuated_columns`), once its block is known to be
  computed from the seeding plant's coefficients;
* takes its first sub-step count from the block's kept spectral radius and its flap servos'
  (eigenvalues of a block triangular matrix), except next to a rounding step;
* runs the lifted maps' recursion over its own columns only (states and command harmonics
  the block's rows never reach) and its Floquet radius from the block's and the servos'.

Each shortcut is checked here against the direct computation: the columns against the whole
matrices (round-off, relative 1e-13), the maps of a span against its own unshared
discretization (relative 1e-12, as the other sharing tests: both are the same sixth-order
Magnus integration to tol = 1e-10, so a different sub-step count would show as ~1e-11).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import hhc.models.ltp as ltp
from hhc.core.discrete import discretize, shared_block
from hhc.core.periodic import PeriodicPlant
from hhc.core.plant import _rotor_stable, actuated_columns, actuated_matrices, make_plant
from hhc.models import FlightCondition, build_model, rotor_structure
from hhc.models.ltp import SharedBlock
from hhc.models.periodic import flap_properties

SPANS = ([0.40, 0.60], [0.70, 0.90])
MAPS = ("Phi_j", "Gamma_j", "G_air", "C_j", "D_j", "Phi_rev", "L_u", "L_air", "O", "H_u")
MAPS += ("H_air", "O_pos", "Hpos_u", "Z_x", "Z_u", "Z_air")


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def _plant(st, mu, span=None, inflow="dynamic"):
    flaps = None if span is None else [span]
    return PeriodicPlant.of(
        make_plant(build_model(st, FlightCondition(mu=mu), flaps=flaps, inflow=inflow))
    )


@pytest.fixture(scope="module")
def structure():
    return rotor_structure("ch47-model")


@pytest.mark.parametrize("inflow", ["dynamic", "quasi-static", "off"])
def test_group_columns_are_the_matrices_columns(structure, inflow):
    """The servoflap's columns of A and B (and the rotor's input columns they come from)
    equal those of the whole matrices, for the dynamic and the algebraic inflow."""
    p = _plant(structure, 0.3, SPANS[0], inflow)
    psi = np.linspace(0.0, 2.0 * math.pi, 7)
    M = p.matrices(psi)
    R = p.rotor.matrices(psi)
    cols = np.arange(3, 6)  # eta_0, eta_c, eta_s
    for got, full in zip(p.rotor.input_columns(psi, cols), R.B, strict=True):
        assert _rel(got, full[:, :, cols]) < 1e-13
    nz = p.n_rotor_states
    A_cols, B_cols = p.group_columns(psi, [1])
    assert _rel(A_cols, M.A[:, :, nz + 6 : nz + 12]) < 1e-13
    assert _rel(B_cols, M.B[:, :, 3:6]) < 1e-13


def test_actuated_columns_are_actuated_matrices_columns(structure):
    """Given the same rotor columns, the actuator assembly is the same numbers (to the bit)."""
    p = _plant(structure, 0.2, SPANS[1])
    psi = np.linspace(0.0, 1.0, 3)
    R = p.rotor.matrices(psi)
    chans = p.info["channels"]
    A, B, _, _ = actuated_matrices(R.A, R.B, R.C, R.D, chans)
    cols = np.arange(chans[1][0].start, chans[1][0].stop)
    A_c, B_c = actuated_columns(tuple(b[:, :, cols] for b in R.B), [(1, chans[1][1])], A.shape[-1])
    nz = p.n_rotor_states
    assert np.array_equal(A_c, A[:, :, nz + 6 : nz + 12])
    assert np.array_equal(B_c, B[:, :, 3:6])


@pytest.mark.parametrize("inflow", ["dynamic", "quasi-static"])
def test_a_span_evaluates_its_columns_only_and_equals_the_unshared(structure, inflow, monkeypatch):
    """Seeded by the rotor file's flaps, each span takes the kept block's generator columns
    (``rest_hits``), lifted-map columns (``lifted_hits``) and spectral radius, and its maps,
    accuracy figures and Floquet radius equal its own unshared discretization's."""
    seed = _plant(structure, 0.3, None, inflow)
    block = shared_block(seed)
    assert isinstance(block, SharedBlock)
    discretize(seed, 64, shared=block)
    block.seeding = False
    for k, span in enumerate(SPANS, start=1):
        p = _plant(structure, 0.3, span, inflow)
        calls = []
        real = PeriodicPlant._matrices
        with monkeypatch.context() as mp:
            mp.setattr(
                PeriodicPlant,
                "_matrices",
                lambda s, psi, calls=calls, real=real: calls.append(psi) or real(s, psi),
            )
            got = discretize(p, 64, shared=block)
        # the whole matrices only at the K samples (outputs), never at the Magnus nodes
        assert [c.size for c in calls] == [64], [c.size for c in calls]
        assert block.lifted_hits == k and block.rest_hits >= 2 * k
        own = discretize(p, 64)
        for key in ("substeps", "n_samples"):
            assert got.maps_info[key] == own.maps_info[key], key
        for key in ("error_estimate", "fourier_tail"):
            assert got.maps_info[key] == pytest.approx(own.maps_info[key], rel=1e-9), key
        rho, rho_own = (d.maps_info["floquet_spectral_radius"] for d in (got, own))
        assert rho == pytest.approx(rho_own, rel=1e-12)
        for name in MAPS:
            assert _rel(getattr(got, name), getattr(own, name)) < 1e-12, (span, name)


def test_another_flight_condition_takes_nothing(structure):
    """A plant whose block comes from other coefficients (another advance ratio) evaluates
    its whole generator and composes its own lifted maps: its maps are its own."""
    seed = _plant(structure, 0.2)
    block = shared_block(seed)
    discretize(seed, 64, shared=block)
    block.seeding = False
    other = _plant(structure, 0.35, SPANS[0])
    got = discretize(other, 64, shared=block)
    assert block.rest_hits == 0 and block.lifted_hits == 0
    own = discretize(other, 64)
    for name in MAPS:
        assert _rel(getattr(got, name), getattr(own, name)) < 1e-14, name


def _triangular_system(rho_S, rho_F):
    """A block upper triangular generator (3 + 2 states, one input) whose blocks have the
    spectral radii rho_S and rho_F, and its other columns alone."""
    A = np.zeros((5, 5))
    A[:3, :3] = np.diag([-rho_S, -0.5 * rho_S, -0.1])
    A[3:, 3:] = [[0.0, 1.0], [-(rho_F**2), 0.0]]  # eigenvalues +- i rho_F
    A[:3, 3:] = 7.0  # the coupling: no effect on the eigenvalues
    G = np.concatenate([A, np.ones((5, 1))], axis=1)
    calls = []

    def generator(psi):
        calls.append(psi.size)
        return np.broadcast_to(G, (psi.size, *G.shape)).copy()

    def rest(psi):
        return generator(psi)[:, :, 3:5]

    return generator, rest, calls


@pytest.mark.parametrize("x", [3.4, 3.0 + 1e-12], ids=["inside", "at-a-rounding-step"])
def test_first_substeps_from_the_kept_radius(x):
    """The first sub-step count is ceil(h rho / 0.16) of the whole mean A; a system with the
    kept block radius gets it from the blocks' radii (no whole evaluation), except when the
    count is within 1e-9 of a rounding step, where the whole mean decides."""
    h = 2.0 * math.pi / 64
    rho_S = x * ltp._THETA / h
    gen, rest, calls = _triangular_system(rho_S, 0.1 * rho_S)
    block = SharedBlock([0, 1, 2], [0])
    seeded = ltp._first_substeps(gen, 5, h, block, None)
    assert seeded == math.ceil(h * ltp._mean_spectral_radius(gen, 5) / ltp._THETA)
    assert block._memo[("radius", 5)] == pytest.approx(rho_S, rel=1e-14)
    block.seeding = False
    calls.clear()
    got = ltp._first_substeps(gen, 5, h, block, rest)
    direct = ltp._first_substeps(gen, 5, h, None, None)
    assert got == direct
    whole = calls.count(16)  # the rest generator asks 16 samples, each a call here too
    assert whole == (3 if x != 3.4 else 2)  # rest; (+ the guard's whole); the direct one


@pytest.mark.parametrize("mu", [0.0, 0.3])
@pytest.mark.parametrize("actuators", ["swashplate", "servoflap", "both"])
def test_rotor_stability_decides_the_plant_stability(structure, mu, actuators):
    """make_plant's stability check (the rotor's eigenvalues, kept per model) gives the
    whole A's answer for every actuator set."""
    model = build_model(structure, FlightCondition(mu=mu))
    plant = make_plant(model, actuators=actuators)
    assert _rotor_stable(model, model.angle_form()[0]) is plant.is_stable() is True


def test_flap_properties_are_validated_once(structure):
    props = structure.props
    a = flap_properties(props, [(0.5, 0.7)])
    assert a is flap_properties(props, [[0.5, 0.7]])
    assert a == props.with_servoflaps([(0.5, 0.7)])

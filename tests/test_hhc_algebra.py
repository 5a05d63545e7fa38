"""Algebra and closed-loop tests of the T-matrix HHC on a quasi-static harmonic plant.

The plant is ``z_k = z0 + T u_k + noise`` (conventions.md), i.e. no rotor dynamics: the command
returned at the end of revolution k is seen in full at revolution k + 1.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import scipy.optimize as so
from hypothesis import given, settings
from hypothesis import strategies as st

from hhc.controllers.identification import (
    KalmanTIdentifier,
    ProbingSignal,
    RLSIdentifier,
)
from hhc.controllers.tmatrix import (
    HHCWeights,
    TMatrixController,
    fixed_point,
    local_cost,
    max_phase_error_deg,
    optimal_gain,
    optimal_increment,
    phase_margins_deg,
    rotate_phase,
    spectral_radius_vs_phase,
    update_map,
)
from hhc.conventions import tmatrix_from_response
from hhc.errors import InputError


# ----------------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------------
def random_spd(rng: np.random.Generator, n: int, floor: float = 0.1) -> np.ndarray:
    A = rng.normal(size=(n, n))
    return A @ A.T / n + floor * np.eye(n)


def random_problem(seed: int, p2: int = 6, m2: int = 4):
    rng = np.random.default_rng(seed)
    T = rng.normal(size=(p2, m2))
    z0 = rng.normal(size=p2)
    return rng, T, z0


def run_quasi_static(
    ctrl: TMatrixController,
    T: np.ndarray,
    z0: np.ndarray,
    n_revs: int,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Drive ``ctrl`` with the quasi-static plant; return commands u_0..u_n and measurements."""
    u = ctrl.initial_command()
    us, zs = [u], []
    for rev in range(n_revs):
        z = z0 + T @ u
        if noise:
            assert rng is not None
            z = z + noise * rng.normal(size=z.shape)
        zs.append(z)
        u = ctrl.update(rev, z)
        us.append(u)
    return np.array(us), np.array(zs)


# ----------------------------------------------------------------------------------------------
# optimal increment
# ----------------------------------------------------------------------------------------------
def test_increment_matches_numerical_minimisation():
    rng, T, _ = random_problem(0)
    w = HHCWeights(random_spd(rng, 6), random_spd(rng, 4, 0.0), np.diag(rng.uniform(0, 1, 4)))
    z_meas = rng.normal(size=6)
    u_curr = rng.normal(size=4)
    du = optimal_increment(T, w, z_meas, u_curr)

    # numerical minimisation (finite-difference BFGS, no gradient supplied)
    res = so.minimize(
        lambda d: local_cost(T, w, z_meas, u_curr, d),
        np.zeros(4),
        method="BFGS",
        options={"gtol": 1e-10},
    )
    np.testing.assert_allclose(du, res.x, atol=1e-5)
    assert local_cost(T, w, z_meas, u_curr, du) <= res.fun + 1e-12

    # brute force: stacked least squares with Cholesky factors of the weights
    Wz, Wu, Wdu = w.matrices(6, 4)
    Lz = np.linalg.cholesky(Wz)
    Lu = np.linalg.cholesky(Wu + 1e-300 * np.eye(4)) if np.any(Wu) else np.zeros((4, 4))
    Ld = np.diag(np.sqrt(np.diag(Wdu)))
    A = np.vstack([Lz.T @ T, Lu.T, Ld.T])
    b = np.concatenate([-Lz.T @ z_meas, -Lu.T @ u_curr, np.zeros(4)])
    np.testing.assert_allclose(du, np.linalg.lstsq(A, b, rcond=None)[0], rtol=1e-9, atol=1e-12)

    # gains reproduce the increment
    K, Ku = optimal_gain(T, w)
    np.testing.assert_allclose(du, -(K @ z_meas + Ku @ u_curr), rtol=1e-12, atol=1e-14)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    p=st.integers(1, 3),
    m=st.integers(1, 3),
    wu=st.floats(0.0, 2.0),
    wdu=st.floats(0.0, 2.0),
)
def test_increment_is_stationary_and_minimal(seed, p, m, wu, wdu):
    rng = np.random.default_rng(seed)
    T = rng.normal(size=(2 * p, 2 * m))
    if wu + wdu < 1e-3 and m > p:
        wu = 0.5  # keep the Hessian positive definite for wide T
    w = HHCWeights(np.diag(rng.uniform(0.5, 2.0, 2 * p)), wu, wdu)
    z, u = rng.normal(size=2 * p), rng.normal(size=2 * m)
    du = optimal_increment(T, w, z, u)
    J0 = local_cost(T, w, z, u, du)
    for _ in range(5):
        v = 1e-3 * rng.normal(size=2 * m)
        assert local_cost(T, w, z, u, du + v) >= J0 - 1e-12


def test_weights_expand_scalars_and_diagonals():
    w = HHCWeights(2.0, [1.0, 2.0, 3.0, 4.0], 0.0)
    Wz, Wu, Wdu = w.matrices(6, 4)
    np.testing.assert_array_equal(Wz, 2 * np.eye(6))
    np.testing.assert_array_equal(Wu, np.diag([1.0, 2.0, 3.0, 4.0]))
    np.testing.assert_array_equal(Wdu, np.zeros((4, 4)))
    with pytest.raises(ValueError):
        w.Wu[0, 0] = 5.0  # read-only


# ----------------------------------------------------------------------------------------------
# closed loop on the quasi-static plant
# ----------------------------------------------------------------------------------------------
def test_exact_model_cancels_in_one_update():
    _, T, z0 = random_problem(1, 6, 6)
    ctrl = TMatrixController(T, weights=HHCWeights(1.0, 0.0, 0.0), alpha=1.0)
    _, zs = run_quasi_static(ctrl, T, z0, 3)
    assert np.linalg.norm(zs[0]) > 1.0
    assert np.linalg.norm(zs[1]) < 1e-10 * np.linalg.norm(zs[0])
    assert np.linalg.norm(zs[2]) < 1e-10 * np.linalg.norm(zs[0])
    K, Ku = optimal_gain(T)
    np.testing.assert_allclose(K, np.linalg.inv(T), rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(Ku, 0.0)
    assert ctrl.quasi_static_spectral_radius() < 1e-12


def test_predicted_rho_equals_observed_contraction():
    """Rotated model, Wu = Wdu = 0: Phi = I - alpha R(-phi) is normal, ratio == rho exactly."""
    rng, T, z0 = random_problem(2)
    alpha, phi = 0.7, 35.0
    w = HHCWeights(np.diag(rng.uniform(0.5, 3.0, 6)))
    T_hat = rotate_phase(T, phi)
    ctrl = TMatrixController(T_hat, weights=w, alpha=alpha)
    rho_theory = abs(1 - alpha * np.exp(1j * math.radians(phi)))
    Phi, rho = update_map(T, T_hat, w, alpha)
    assert rho == pytest.approx(rho_theory, abs=1e-12)
    assert ctrl.quasi_static_spectral_radius(T) == pytest.approx(rho, abs=1e-12)

    us, _ = run_quasi_static(ctrl, T, z0, 25)
    u_inf = fixed_point(T, T_hat, w, z0)
    err = np.linalg.norm(us - u_inf, axis=1)
    ratios = err[1:] / err[:-1]
    np.testing.assert_allclose(ratios, rho, atol=1e-8)
    # with an exact-shape model (Wu = 0) the limit is the least-squares optimum
    np.testing.assert_allclose(
        u_inf,
        -np.linalg.solve(T.T @ w.matrices(6, 4)[0] @ T, T.T @ w.matrices(6, 4)[0] @ z0),
        rtol=1e-9,
    )


def test_update_map_reproduces_iteration_general_case():
    """Wu, Wdu > 0 and an arbitrary model error: e_{k+1} = Phi e_k and ||e_k||^(1/k) -> rho."""
    rng, T, z0 = random_problem(3)
    T_hat = T + 0.3 * rng.normal(size=T.shape)
    w = HHCWeights(random_spd(rng, 6), 0.05, 0.2)
    alpha = 0.8
    Phi, rho = update_map(T, T_hat, w, alpha)
    assert rho < 1
    ctrl = TMatrixController(T_hat, weights=w, alpha=alpha)
    us, _ = run_quasi_static(ctrl, T, z0, 120)
    u_inf = fixed_point(T, T_hat, w, z0)
    e = us - u_inf
    np.testing.assert_allclose(e[1:], e[:-1] @ Phi.T, atol=1e-10)
    k0, k1 = 40, 110
    observed = (np.linalg.norm(e[k1]) / np.linalg.norm(e[k0])) ** (1.0 / (k1 - k0))
    assert observed == pytest.approx(rho, rel=2e-2)
    assert ctrl.history[-1]["rho_est"] == pytest.approx(ctrl.quasi_static_spectral_radius())


# ----------------------------------------------------------------------------------------------
# phase-error robustness
# ----------------------------------------------------------------------------------------------
def test_phase_rotation_analytic_single_block():
    r"""One 2x2 harmonic block, alpha = 1, Wu = Wdu = 0, T_hat = T e^{j phi}.

    Complex form: K_hat = 1/(g e^{j phi}), so u_{k+1} - u_inf = (1 - e^{-j phi}) (u_k - u_inf)
    and rho = |1 - e^{-j phi}| = 2 |sin(phi/2)| < 1  <=>  |phi| < 60 deg.
    """
    g = 0.8 * np.exp(1j * 0.4)
    T = tmatrix_from_response([[g]])
    np.testing.assert_allclose(T, [[g.real, g.imag], [-g.imag, g.real]])
    np.testing.assert_allclose(
        rotate_phase(T, 25.0), tmatrix_from_response([[g * np.exp(1j * math.radians(25.0))]])
    )
    phis = np.linspace(-170, 170, 35)
    np.testing.assert_allclose(
        spectral_radius_vs_phase(T, None, 1.0, phis),
        2 * np.abs(np.sin(np.radians(phis) / 2)),
        atol=1e-12,
    )
    assert max_phase_error_deg(T, HHCWeights(), 1.0) == pytest.approx(60.0, abs=1e-6)

    z0 = np.array([1.0, -0.5])
    for phi, converges in [(55.0, True), (-55.0, True), (65.0, False), (-65.0, False)]:
        ctrl = TMatrixController(rotate_phase(T, phi), alpha=1.0)
        _, zs = run_quasi_static(ctrl, T, z0, 200)
        ratio = np.linalg.norm(zs[-1]) / np.linalg.norm(zs[0])
        if converges:
            assert ratio < 1e-5
        else:
            assert ratio > 1e5


@pytest.mark.parametrize("alpha", [1.0, 0.5, 0.25])
def test_phase_margin_multichannel_matches_arccos(alpha):
    """For any full-column-rank T and Wz, Wu = Wdu = 0: margin = arccos(alpha / 2)."""
    rng, T, _ = random_problem(4, 6, 4)
    w = HHCWeights(random_spd(rng, 6))
    expected = math.degrees(math.acos(alpha / 2))
    assert max_phase_error_deg(T, w, alpha) == pytest.approx(expected, abs=1e-6)
    eps = 0.5
    assert update_map(T, rotate_phase(T, expected - eps), w, alpha)[1] < 1
    assert update_map(T, rotate_phase(T, -(expected - eps)), w, alpha)[1] < 1
    assert update_map(T, rotate_phase(T, expected + eps), w, alpha)[1] > 1


def test_phase_margins_with_control_weight():
    rng, T, _ = random_problem(5, 6, 4)
    w = HHCWeights(1.0, 0.3, 0.1)
    neg, pos = phase_margins_deg(T, w, 1.0)
    for sign, margin in [(-1, neg), (1, pos)]:
        assert update_map(T, rotate_phase(T, sign * (margin - 1e-3)), w, 1.0)[1] < 1
        assert update_map(T, rotate_phase(T, sign * (margin + 1e-3)), w, 1.0)[1] >= 1
    assert max_phase_error_deg(T, w, 1.0) == min(neg, pos)


# ----------------------------------------------------------------------------------------------
# identification
# ----------------------------------------------------------------------------------------------
def _identification_data(seed: int, n: int, noise: float, mode: str = "random"):
    rng, T, z0 = random_problem(seed, 6, 4)
    probe = ProbingSignal(4, 0.5, mode=mode, seed=seed)
    drift = np.cumsum(0.02 * rng.normal(size=(n, 4)), axis=0)  # slowly moving base command
    us = np.array([drift[k] + probe.sample(k) for k in range(n)])
    zs = us @ T.T + z0 + noise * rng.normal(size=(n, 6))
    return T, z0, us, zs


def _rel(A, B):
    return np.linalg.norm(A - B) / np.linalg.norm(B)


@pytest.mark.parametrize("model", ["global", "difference"])
def test_rls_recovers_T(model):
    noise = 1e-3
    T, z0, us, zs = _identification_data(10, 300, noise)
    ident = RLSIdentifier(6, 4, forgetting=0.99, model=model)
    for u, z in zip(us, zs, strict=True):
        ident.update(u, z)
    assert _rel(ident.T, T) < 5e-3
    tol_z0 = 5e-3 if model == "global" else 2e-2
    assert _rel(ident.z0, z0) < tol_z0


@pytest.mark.parametrize("model", ["global", "difference"])
def test_kalman_recovers_T(model):
    noise = 1e-3
    T, z0, us, zs = _identification_data(11, 300, noise, mode="rotate")
    R = (2 if model == "difference" else 1) * noise**2
    ident = KalmanTIdentifier(6, 4, Q=1e-10, R=R, P0=10.0, model=model)
    for u, z in zip(us, zs, strict=True):
        ident.update(u, z)
    assert _rel(ident.T, T) < 5e-3
    assert np.all(ident.T_std < 1e-2)


def test_probing_signal_is_deterministic():
    p = ProbingSignal(4, 0.1, mode="random", seed=3)
    np.testing.assert_array_equal(p.sample(7), ProbingSignal(4, 0.1, seed=3).sample(7))
    assert set(np.abs(p.sample(2))) == {0.1}
    r = ProbingSignal(3, 2.0, mode="rotate")
    np.testing.assert_array_equal(
        np.array([r.sample(k) for k in range(6)]),
        [[2, 0, 0], [0, 2, 0], [0, 0, 2], [-2, 0, 0], [0, -2, 0], [0, 0, -2]],
    )


@pytest.mark.parametrize("kind", ["rls", "kalman"])
def test_online_identified_hhc_converges_from_wrong_guess(kind):
    rng, T, z0 = random_problem(20, 6, 4)
    T_guess = 1.3 * rotate_phase(T, 80.0)  # beyond the 60 deg margin: the fixed gain diverges
    assert update_map(T, T_guess, None, 1.0)[1] > 1.0
    noise = 1e-4
    if kind == "rls":
        ident = RLSIdentifier(6, 4, forgetting=0.95, p0=1e2)
    else:
        ident = KalmanTIdentifier(6, 4, Q=1e-8, R=2 * noise**2, P0=1.0)
    ctrl = TMatrixController(T_guess, identifier=ident, probing=0.02, alpha=1.0)
    np.testing.assert_array_equal(ident.T, T_guess)  # the guess seeds the identifier
    run_quasi_static(ctrl, T, z0, 150, noise=noise, rng=rng)

    u_opt = fixed_point(T, T, None, z0)
    assert np.linalg.norm(ctrl.u_cmd - u_opt) < 1e-2 * np.linalg.norm(u_opt)
    assert _rel(ctrl.T_hat, T) < 2e-2
    assert ctrl.quasi_static_spectral_radius(T) < 0.1

    fixed = TMatrixController(T_guess, alpha=1.0)
    _, zs = run_quasi_static(fixed, T, z0, 60)
    assert np.linalg.norm(zs[-1]) > 10 * np.linalg.norm(zs[0])


# ----------------------------------------------------------------------------------------------
# controller timing, allocator, history
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("settle", "every", "expected"),
    [(0, 1, list(range(13))), (2, 3, [2, 5, 8, 11]), (0, 4, [0, 4, 8, 12]), (3, 1, [3, 7, 11])],
)
def test_update_timing(settle, every, expected):
    _, T, z0 = random_problem(6, 4, 4)
    ctrl = TMatrixController(T, alpha=0.5, settle_revs=settle, update_every=every)
    us, _ = run_quasi_static(ctrl, T, z0, 13)
    revs = [h["rev"] for h in ctrl.history]
    assert revs == expected
    for k in range(13):  # the command only changes right after an update
        changed = not np.array_equal(us[k + 1], us[k])
        assert changed == (k in expected)
    ctrl.reset()
    assert ctrl.history == [] and ctrl.events == []
    np.testing.assert_array_equal(ctrl.initial_command(), np.zeros(4))


def test_average_uses_mean_of_settled_revs():
    _, T, z0 = random_problem(7, 4, 4)
    ctrl = TMatrixController(T, alpha=1.0, update_every=3, average=True)
    zs = [z0 + k for k in range(3)]
    u0 = ctrl.initial_command()
    ctrl.update(0, zs[0])  # first update uses revolution 0 only
    np.testing.assert_allclose(ctrl.history[0]["z"], zs[0])
    ctrl.update(1, zs[1])
    ctrl.update(2, zs[2])
    ctrl.update(3, zs[0])
    np.testing.assert_allclose(ctrl.history[1]["z"], (zs[1] + zs[2] + zs[0]) / 3)
    assert not np.array_equal(ctrl.history[0]["u"], u0)


class _FakeAllocator:
    def __init__(self, T, fail_calls=()):
        self.T, self.fail_calls, self.calls = T, set(fail_calls), 0

    def solve(self, z_meas, u_curr, T):
        self.calls += 1
        if self.calls in self.fail_calls:
            return np.zeros_like(u_curr), "infeasible"
        return optimal_increment(T, None, z_meas, u_curr), "optimal"


def test_allocator_used_and_failure_holds_command():
    _, T, z0 = random_problem(8, 4, 4)
    plain = TMatrixController(T, alpha=0.5)
    alloc = TMatrixController(T, alpha=0.5, allocator=_FakeAllocator(T))
    np.testing.assert_allclose(
        run_quasi_static(alloc, T, z0, 5)[0], run_quasi_static(plain, T, z0, 5)[0], atol=1e-12
    )

    ctrl = TMatrixController(T, alpha=0.5, allocator=_FakeAllocator(T, fail_calls={2}))
    us, _ = run_quasi_static(ctrl, T, z0, 5)
    np.testing.assert_array_equal(us[2], us[1])  # update at rev 1 failed: command held
    assert not np.array_equal(us[3], us[2])
    assert ctrl.events == [
        {
            "rev": 1,
            "kind": "allocator_status",
            "detail": "allocator status 'infeasible'; command held",
        }
    ]
    assert ctrl.history[1]["status"] == "infeasible"
    assert {"rev", "u", "z", "rho_est"} <= set(ctrl.history[0])


def test_nonfinite_measurement_is_ignored():
    _, T, z0 = random_problem(9, 4, 4)
    ctrl = TMatrixController(T)
    u = ctrl.initial_command()
    assert np.array_equal(ctrl.update(0, np.full(4, np.nan)), u)
    assert ctrl.events[0]["kind"] == "bad_measurement"
    assert ctrl.history == []


# ----------------------------------------------------------------------------------------------
# parameter validation
# ----------------------------------------------------------------------------------------------
T_OK = np.eye(4)


@pytest.mark.parametrize("alpha", [0.0, -0.1, 1.5, float("nan"), "1", True])
def test_bad_alpha(alpha):
    allowed = r"alpha (must be a finite real number|= .* is outside the allowed range \(0, 1\])"
    with pytest.raises(InputError, match=allowed):
        TMatrixController(T_OK, alpha=alpha)
    with pytest.raises(InputError, match=allowed):
        update_map(T_OK, T_OK, None, alpha)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"Wz": -0.1}, "Wz must be symmetric positive definite; smallest eigenvalue -0.1"),
        ({"Wz": 0.0}, "Wz must be symmetric positive definite; smallest eigenvalue 0"),
        ({"Wz": [[1.0, 2.0], [0.0, 1.0]]}, "Wz must be symmetric"),
        (
            {"Wz": [[1.0, 2.0], [2.0, 1.0]]},
            "Wz must be symmetric positive definite; smallest eigenvalue -1",
        ),
        ({"Wz": np.ones((2, 3))}, "Wz must be a square matrix"),
        ({"Wz": np.ones((2, 2, 2))}, "Wz must be a scalar, 1-D diagonal or 2-D matrix"),
        ({"Wu": [1.0, -1.0]}, "Wu must be symmetric positive semidefinite; smallest eigenvalue -1"),
        ({"Wu": -2.0}, "Wu must be symmetric positive semidefinite"),
        ({"Wdu": float("nan")}, "Wdu must be finite"),
        ({"Wdu": 1j}, "Wdu must be real"),
    ],
)
def test_bad_weights(kwargs, match):
    with pytest.raises(InputError, match=re.escape(match)):
        HHCWeights(**kwargs)


def test_bad_weights_combined_with_T():
    with pytest.raises(InputError, match=re.escape("Wz must be (2p x 2p) = (4, 4)")):
        optimal_gain(T_OK, HHCWeights(np.eye(6)))
    with pytest.raises(InputError, match=re.escape("Wu must be (2m x 2m) = (4, 4)")):
        TMatrixController(T_OK, weights=HHCWeights(1.0, np.eye(2)))
    T_def = np.zeros((4, 4))
    T_def[:, :2] = np.eye(4)[:, :2]  # rank 2
    with pytest.raises(InputError, match="Hessian T'WzT \\+ Wu \\+ Wdu must be positive"):
        TMatrixController(T_def)
    with pytest.raises(InputError, match="Hessian"):
        optimal_increment(T_def, HHCWeights(1.0, 0.0, 0.0), np.zeros(4), np.zeros(4))
    TMatrixController(T_def, weights=HHCWeights(1.0, 0.0, 0.1))  # Wdu > 0 regularises
    with pytest.raises(InputError, match="weights must be an HHCWeights"):
        optimal_gain(T_OK, {"Wz": 1.0})


@pytest.mark.parametrize(
    ("T", "match"),
    [
        (np.array([[1.0, np.nan], [0.0, 1.0]]), "T must be finite; got NaN or inf at entries"),
        (np.array([[1.0, np.inf], [0.0, 1.0]]), "T must be finite"),
        (np.ones((3, 2)), "T must have even dimensions (2p, 2m)"),
        (np.ones(4), "T must be a 2-D array of shape (2p, 2m)"),
        (np.ones((2, 2)) * 1j, "T must be real"),
    ],
)
def test_bad_T(T, match):
    with pytest.raises(InputError, match=re.escape(match)):
        TMatrixController(T)
    with pytest.raises(InputError, match=re.escape(match)):
        optimal_gain(T)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"settle_revs": -1}, "settle_revs must be an integer >= 0; got -1"),
        ({"settle_revs": 1.5}, "settle_revs must be an integer >= 0"),
        ({"update_every": 0}, "update_every must be an integer >= 1; got 0"),
        ({"update_every": 2.0}, "update_every must be an integer >= 1"),
        ({"u0": np.zeros(3)}, "u0 must have shape (4,)"),
        ({"u0": [np.nan] * 4}, "u0 must be finite"),
        ({"probing": 0.1}, "probing requires identifier="),
        ({"allocator": object()}, "allocator must provide solve"),
        ({"weights": 1.0}, "weights must be an HHCWeights"),
    ],
)
def test_bad_controller_parameters(kwargs, match):
    with pytest.raises(InputError, match=re.escape(match)):
        TMatrixController(T_OK, **kwargs)


def test_bad_controller_combinations_and_calls():
    with pytest.raises(InputError, match="T or identifier must be given"):
        TMatrixController()
    with pytest.raises(InputError, match=re.escape("identifier shape (6, 4) must match")):
        TMatrixController(T_OK, identifier=RLSIdentifier(6, 4))
    with pytest.raises(InputError, match="probing amplitude must be finite and >= 0"):
        TMatrixController(identifier=RLSIdentifier(4, 4), probing=-0.1)
    with pytest.raises(InputError, match=re.escape("probing n_inputs must be 4")):
        TMatrixController(identifier=RLSIdentifier(4, 4), probing=ProbingSignal(2, 0.1))
    with pytest.raises(InputError, match=re.escape("T_hat must have the shape of T_true")):
        update_map(T_OK, np.eye(2))
    ctrl = TMatrixController(T_OK)
    with pytest.raises(InputError, match=re.escape("z must have shape (4,)")):
        ctrl.update(0, np.zeros(6))
    with pytest.raises(InputError, match="rev must be an integer >= 0"):
        ctrl.update(-1, np.zeros(4))
    ctrl.update(3, np.zeros(4))
    with pytest.raises(InputError, match="rev must increase"):
        ctrl.update(3, np.zeros(4))
    with pytest.raises(InputError, match=re.escape("T_true must have shape (4, 4)")):
        ctrl.quasi_static_spectral_radius(np.eye(2))
    with pytest.raises(
        InputError, match=r"resolution_deg = 0.0 is outside the allowed range \(0, 180\]"
    ):
        max_phase_error_deg(T_OK, resolution_deg=0.0)


def test_identifier_without_model_holds_until_gain_available():
    ctrl = TMatrixController(identifier=RLSIdentifier(2, 2, p0=1e-12))  # T_hat stays ~0
    u = ctrl.initial_command()
    assert np.array_equal(ctrl.update(0, np.ones(2)), u)
    assert ctrl.events[0]["kind"] == "gain_unavailable"
    assert "Hessian" in ctrl.events[0]["detail"]


@pytest.mark.parametrize(
    ("factory", "match"),
    [
        (lambda: RLSIdentifier(6, 4, forgetting=0.0), "forgetting must be in (0, 1]; got 0.0"),
        (lambda: RLSIdentifier(6, 4, forgetting=1.2), "forgetting must be in (0, 1]"),
        (lambda: RLSIdentifier(6, 4, p0=-1.0), "p0 must be symmetric positive definite"),
        (
            lambda: RLSIdentifier(6, 4, initial_T=np.ones((4, 6))),
            "initial_T must have shape (6, 4)",
        ),
        (
            lambda: RLSIdentifier(6, 4, initial_T=np.full((6, 4), np.nan)),
            "initial_T must be finite",
        ),
        (lambda: RLSIdentifier(0, 4), "n_outputs must be an integer >= 1"),
        (lambda: RLSIdentifier(6, 4, model="local"), "model must be one of"),
        (
            lambda: RLSIdentifier(6, 4, max_trace=0.0),
            "max_trace = 0.0 is outside the allowed range > 0",
        ),
        (lambda: KalmanTIdentifier(6, 4, R=0.0), "R must be symmetric positive definite"),
        (lambda: KalmanTIdentifier(6, 4, Q=-1.0), "Q must be symmetric positive semidefinite"),
        (
            lambda: KalmanTIdentifier(6, 4, P0=np.ones(3)),
            "P0 as a 1-D diagonal must have length 24",
        ),
        (lambda: ProbingSignal(4, -1.0), "amplitude must be >= 0"),
        (lambda: ProbingSignal(4, 1.0, mode="chirp"), "mode must be one of"),
        (lambda: ProbingSignal(0, 1.0), "n_inputs must be an integer >= 1"),
    ],
)
def test_bad_identifier_parameters(factory, match):
    with pytest.raises(InputError, match=re.escape(match)):
        factory()


def test_bad_identifier_data():
    ident = RLSIdentifier(6, 4)
    with pytest.raises(InputError, match=re.escape("u must have shape (4,)")):
        ident.update(np.zeros(6), np.zeros(6))
    with pytest.raises(InputError, match="z must be finite"):
        ident.update(np.zeros(4), np.full(6, np.nan))
    assert issubclass(InputError, ValueError)
    assert issubclass(InputError, ValueError)


def test_absolute_design_weights_built_once():
    """An absolute design's weights do not depend on the model: one validated HHCWeights,
    equal to the direct construction, serves every T; a relative design scales them by each
    T's own kappa (not kept)."""
    from hhc.controllers.tmatrix import HHCDesign, HHCWeights

    rng = np.random.default_rng(5)
    T1, T2 = rng.normal(size=(6, 6)), 3.0 * rng.normal(size=(6, 6))
    d = HHCDesign(wz=1.0, wu=(1e-3, 2e-3, 1e-3, 2e-3, 1e-3, 2e-3), wdu=0.01, relative=False)
    w = d.weights(T1)
    assert d.weights(T2) is w
    direct = HHCWeights(d.wz, d.wu, d.wdu)
    for a, b in zip(w.matrices(6, 6), direct.matrices(6, 6), strict=True):
        assert np.array_equal(a, b)
    r = d.replace(relative=True)
    assert not np.array_equal(r.weights(T1).matrices(6, 6)[1], r.weights(T2).matrices(6, 6)[1])

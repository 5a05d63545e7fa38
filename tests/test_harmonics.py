"""Harmonic analysis, MBC transforms and blade-frame maps (hhc.core.harmonics,
hhc.core.bladeframe, hhc.conventions)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hhc.conventions import harmonic_vector_names, tmatrix_from_response
from hhc.core.bladeframe import (
    blade_deflection_histories,
    blade_deflection_matrix,
    blade_trim_deflection,
    blades_to_mbc,
    mbc_to_blades,
    peak_blade_deflection,
    rotating_frame_components,
    rotating_frame_matrix,
)
from hhc.core.harmonics import (
    harmonic_analyzer,
    per_revolution_harmonics,
    sampling_error_factor,
    sliding_harmonics,
)
from hhc.errors import InputError as HarmonicsError
from tests.reference.trig_peak import trig_poly_peak

TWO_PI = 2.0 * np.pi


def multi_harmonic(psi, mean, coeffs):
    """mean + sum_m c_m cos(m psi) + s_m sin(m psi) with coeffs[m-1] = (c_m, s_m)."""
    y = np.full_like(psi, mean)
    for m, (c, s) in enumerate(coeffs, start=1):
        y = y + c * np.cos(m * psi) + s * np.sin(m * psi)
    return y


def direct_blade_deflection(u6, trim, n_harmonic, n_blades, blade, psi_ref):
    """delta_q at fixed-frame reference azimuth psi_ref, written out term by term."""
    n = n_harmonic
    x0 = trim[0] + u6[0] * np.cos(n * psi_ref) + u6[1] * np.sin(n * psi_ref)
    xc = trim[1] + u6[2] * np.cos(n * psi_ref) + u6[3] * np.sin(n * psi_ref)
    xs = trim[2] + u6[4] * np.cos(n * psi_ref) + u6[5] * np.sin(n * psi_ref)
    psi_q = psi_ref + TWO_PI * blade / n_blades
    return x0 + xc * np.cos(psi_q) + xs * np.sin(psi_q)


# --------------------------------------------------------------------------------------------
# harmonic analysis
# --------------------------------------------------------------------------------------------

ANALYZER_CASES = [
    pytest.param(64, 4, 0.0, id="K64-N4"),
    pytest.param(64, 31, 0.0, id="K64-N31-below-nyquist"),
    pytest.param(7, 3, 0.3, id="K7-N3-psi0"),
    pytest.param(360, 5, -1.2, id="K360-N5-psi0"),
    pytest.param(32, 1, 2.0, id="K32-N1"),
]


@pytest.mark.parametrize(("steps", "n", "psi0"), ANALYZER_CASES)
def test_analyzer_recovers_harmonic_with_mean_and_others(steps, n, psi0):
    rng = np.random.default_rng(steps + n)
    coeffs = rng.uniform(0.5, 2.0, size=((steps - 1) // 2, 2)) * rng.choice([-1, 1], (1, 2))
    psi = psi0 + TWO_PI * np.arange(steps) / steps
    y = multi_harmonic(psi, 3.7, coeffs)
    c, s = harmonic_analyzer(y, n, steps, psi0=psi0)
    np.testing.assert_allclose([c, s], coeffs[n - 1], rtol=1e-12, atol=1e-13)
    c0, s0 = harmonic_analyzer(y, 0, steps, psi0=psi0)
    np.testing.assert_allclose([c0, s0], [3.7, 0.0], rtol=1e-12, atol=1e-13)


def test_analyzer_batched_axis():
    steps, n = 24, 3
    psi = TWO_PI * np.arange(steps) / steps
    amp = np.arange(1.0, 7.0).reshape(3, 2)
    y = amp[:, None, :] * np.cos(n * psi)[None, :, None] + 0.5 * np.sin(n * psi)[None, :, None]
    c, s = harmonic_analyzer(y, n, steps, axis=1)
    assert c.shape == s.shape == (3, 2)
    np.testing.assert_allclose(c, amp, rtol=1e-12)
    np.testing.assert_allclose(s, 0.5, rtol=1e-12)


@pytest.fixture
def record():
    steps, n_revs = 16, 5
    rng = np.random.default_rng(7)
    y = rng.normal(size=(n_revs * steps, 3))
    return y, steps, n_revs


@pytest.mark.parametrize("n", [0, 2, 7], ids=["N0", "N2", "N7"])
def test_per_revolution_matches_direct(record, n):
    y, steps, n_revs = record
    z = per_revolution_harmonics(y, n, steps, psi0=0.4)
    assert z.shape == (n_revs, 6)
    for r in range(n_revs):
        c, s = harmonic_analyzer(y[r * steps : (r + 1) * steps], n, steps, axis=0, psi0=0.4)
        np.testing.assert_allclose(z[r, 0::2], c, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(z[r, 1::2], s, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("n", [0, 3, 7], ids=["N0", "N3", "N7"])
@pytest.mark.parametrize("extra", [0, 5], ids=["whole-revs", "partial-rev"])
def test_sliding_matches_direct(record, n, extra):
    y, steps, n_revs = record
    y = np.vstack([y, y[:extra] + 1.0])
    psi0 = -0.7
    zs = sliding_harmonics(y, n, steps, psi0=psi0)
    assert zs.shape == (y.shape[0] - steps + 1, 6)
    for i in range(zs.shape[0]):
        c, s = harmonic_analyzer(y[i : i + steps], n, steps, axis=0, psi0=psi0 + TWO_PI * i / steps)
        np.testing.assert_allclose(zs[i, 0::2], c, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(zs[i, 1::2], s, rtol=1e-12, atol=1e-14)
    zr = per_revolution_harmonics(y[: n_revs * steps], n, steps, psi0=psi0)
    np.testing.assert_allclose(zs[::steps][:n_revs], zr, rtol=1e-12, atol=1e-14)


def test_sliding_constant_for_stationary_signal():
    steps, n = 12, 4
    psi = TWO_PI * np.arange(10 * steps + 3) / steps
    y = np.stack([2.0 * np.cos(n * psi) - 1.5 * np.sin(n * psi) + 0.3 * np.cos(psi)], axis=1)
    zs = sliding_harmonics(y, n, steps)
    np.testing.assert_allclose(zs, np.broadcast_to([2.0, -1.5], zs.shape), atol=1e-13)


def test_harmonic_vector_names():
    assert harmonic_vector_names(["CT", "CM", "CL"], 3) == [
        "CT_3c", "CT_3s", "CM_3c", "CM_3s", "CL_3c", "CL_3s",
    ]  # fmt: skip
    assert harmonic_vector_names(("theta_0", "eta_c"), 4) == [
        "theta_0_4c", "theta_0_4s", "eta_c_4c", "eta_c_4s",
    ]  # fmt: skip


@pytest.mark.parametrize(
    "g", [0.8 - 0.3j, -1.2 + 2.5j, 0.4 + 0j], ids=["lag", "lead-negative", "real"]
)
def test_tmatrix_matches_steady_state_response(g):
    """z = T u for y(psi) = Re(g (x_c - j x_s) e^{jN psi}), the steady response to x(psi)."""
    steps, n = 40, 4
    psi = TWO_PI * np.arange(steps) / steps
    u = np.array([0.7, -1.1])
    y = np.real(g * (u[0] - 1j * u[1]) * np.exp(1j * n * psi))
    z = np.array(harmonic_analyzer(y, n, steps))
    t = tmatrix_from_response(np.array([[g]]))
    np.testing.assert_allclose(t, [[g.real, g.imag], [-g.imag, g.real]])
    np.testing.assert_allclose(t @ u, z, rtol=1e-12, atol=1e-14)


def test_tmatrix_blocks_and_batch():
    rng = np.random.default_rng(3)
    g = rng.normal(size=(2, 3, 2)) + 1j * rng.normal(size=(2, 3, 2))
    t = tmatrix_from_response(g)
    assert t.shape == (2, 6, 4)
    for i in range(3):
        for j in range(2):
            blk = t[:, 2 * i : 2 * i + 2, 2 * j : 2 * j + 2]
            gij = g[:, i, j]
            np.testing.assert_array_equal(blk[:, 0, 0], gij.real)
            np.testing.assert_array_equal(blk[:, 0, 1], gij.imag)
            np.testing.assert_array_equal(blk[:, 1, 0], -gij.imag)
            np.testing.assert_array_equal(blk[:, 1, 1], gij.real)


# --------------------------------------------------------------------------------------------
# MBC
# --------------------------------------------------------------------------------------------

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(
    n_blades=st.integers(3, 6),
    x=st.tuples(finite, finite, finite),
    psi=st.floats(-20.0, 20.0, allow_nan=False),
)
def test_mbc_round_trip_identity(n_blades, x, psi):
    xq = mbc_to_blades(*x, psi, n_blades)
    assert xq.shape == (n_blades,)
    back = blades_to_mbc(xq, psi, n_blades)
    np.testing.assert_allclose(back, x, rtol=1e-10, atol=1e-10 * (1.0 + max(map(abs, x))))


@pytest.mark.parametrize("n_blades", [3, 4, 5, 6], ids=lambda n: f"Nb{n}")
def test_mbc_arrays_and_definition(n_blades):
    rng = np.random.default_rng(n_blades)
    psi = rng.uniform(0, TWO_PI, size=(5, 1))
    x0, xc, xs = rng.normal(size=(3, 5, 4))
    xq = mbc_to_blades(x0, xc, xs, psi, n_blades)
    assert xq.shape == (n_blades, 5, 4)
    q = 2
    expect = (
        x0 + xc * np.cos(psi + TWO_PI * q / n_blades) + xs * np.sin(psi + TWO_PI * q / n_blades)
    )
    np.testing.assert_allclose(xq[q], expect, rtol=1e-13)
    for got, want in zip(blades_to_mbc(xq, psi, n_blades), (x0, xc, xs), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-13)


# --------------------------------------------------------------------------------------------
# blade-frame map
# --------------------------------------------------------------------------------------------

BLADE_CASES = [
    pytest.param(4, 4, id="Nb4-N4"),
    pytest.param(3, 3, id="Nb3-N3"),
    pytest.param(5, 5, id="Nb5-N5"),
    pytest.param(4, 8, id="Nb4-N8"),
    pytest.param(4, 2, id="Nb4-N2-nonmultiple"),
    pytest.param(4, 3, id="Nb4-N3-nonmultiple"),
    pytest.param(3, 1, id="Nb3-N1"),
]


@pytest.mark.parametrize(("n_blades", "n"), BLADE_CASES)
def test_blade_matrix_matches_direct_sum(n_blades, n):
    rng = np.random.default_rng(10 * n_blades + n)
    u6, trim = rng.normal(size=6), rng.normal(size=3)
    phi = np.linspace(0.0, TWO_PI, 97)  # blade's own azimuth
    for q in range(n_blades):
        h = blade_deflection_matrix(n_blades, n, phi, blade=q)
        assert h.shape == (97, 6)
        got = h @ u6 + blade_trim_deflection(*trim, phi)
        want = direct_blade_deflection(u6, trim, n, n_blades, q, phi - TWO_PI * q / n_blades)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
        if n % n_blades == 0:
            np.testing.assert_allclose(h, blade_deflection_matrix(n_blades, n, phi), atol=1e-12)
    psi_ref = np.linspace(0.0, TWO_PI, 50)
    hist = blade_deflection_histories(u6, n_blades, n, psi_ref, trim=trim)
    assert hist.shape == (n_blades, 50)
    for q in range(n_blades):
        want = direct_blade_deflection(u6, trim, n, n_blades, q, psi_ref)
        np.testing.assert_allclose(hist[q], want, rtol=1e-12, atol=1e-12)


def test_blade_histories_batched():
    rng = np.random.default_rng(1)
    u6, trim = rng.normal(size=(2, 3, 6)), rng.normal(size=(3, 3))
    psi = np.linspace(0, 1, 7)
    hist = blade_deflection_histories(u6, 4, 4, psi, trim=trim)
    assert hist.shape == (2, 3, 4, 7)
    np.testing.assert_allclose(
        hist[1, 2], blade_deflection_histories(u6[1, 2], 4, 4, psi, trim=trim[2]), rtol=1e-14
    )


@pytest.mark.parametrize(("n_blades", "n"), BLADE_CASES)
def test_rotating_components_match_fft(n_blades, n):
    rng = np.random.default_rng(n_blades * n)
    u6 = rng.normal(size=6)
    steps = 64
    phi = TWO_PI * np.arange(steps) / steps
    for q in (0, n_blades - 1):
        hist = direct_blade_deflection(u6, (0, 0, 0), n, n_blades, q, phi - TWO_PI * q / n_blades)
        spec = np.fft.rfft(hist)
        amp = 2.0 * spec / steps
        amp[0] = spec[0] / steps
        comps = rotating_frame_components(u6, n, n_blades=n_blades, blade=q)
        assert sorted(comps) == [n - 1, n, n + 1]
        for k, a in comps.items():
            np.testing.assert_allclose(a, amp[k], rtol=1e-11, atol=1e-12)
        others = np.delete(amp, [n - 1, n, n + 1])
        np.testing.assert_allclose(others, 0.0, atol=1e-12)


def test_rotating_frame_matrix_and_batch():
    rng = np.random.default_rng(5)
    u6 = rng.normal(size=(4, 6))
    comps = rotating_frame_components(u6, 4)
    cs = u6 @ rotating_frame_matrix().T
    for i, k in enumerate((3, 4, 5)):
        assert comps[k].shape == (4,)
        np.testing.assert_allclose(comps[k], cs[:, 2 * i] - 1j * cs[:, 2 * i + 1])


# --------------------------------------------------------------------------------------------
# peaks and the sampling bound
# --------------------------------------------------------------------------------------------

PEAK_CASES = [
    pytest.param(4, 4, True, id="Nb4-N4-trim"),
    pytest.param(3, 3, False, id="Nb3-N3-no-trim"),
    pytest.param(4, 2, True, id="Nb4-N2-nonmultiple-trim"),
]


@pytest.mark.parametrize(("n_blades", "n", "with_trim"), PEAK_CASES)
def test_peak_matches_brute_force(n_blades, n, with_trim):
    rng = np.random.default_rng(100 + n)
    u6 = rng.normal(size=6)
    trim = rng.normal(size=3) if with_trim else np.zeros(3)
    psi = np.linspace(0.0, TWO_PI, 1_000_000, endpoint=False)
    brute = max(
        np.abs(direct_blade_deflection(u6, trim, n, n_blades, q, psi)).max()
        for q in range(n_blades)
    )
    peak = peak_blade_deflection(u6, n_blades, n, trim=trim)
    # 1e6-point sampling underestimates by <= (D pi / K)^2 / 2 ~ 1e-10 relative.
    assert brute <= peak * (1 + 1e-12)
    assert peak <= brute * (1 + 2e-10)


def test_peak_refinement_accuracy_and_batch():
    rng = np.random.default_rng(11)
    u6, trim = rng.normal(size=(200, 6)), rng.normal(size=(200, 3))
    peak = peak_blade_deflection(u6, 4, 4, trim=trim)
    assert peak.shape == (200,)
    fine = peak_blade_deflection(u6, 4, 4, trim=trim, n_samples=2048)
    np.testing.assert_allclose(peak, fine, rtol=1e-12)
    np.testing.assert_allclose(peak[7], peak_blade_deflection(u6[7], 4, 4, trim=trim[7]))
    assert peak_blade_deflection(np.zeros(6), 4, 4) == 0.0


@pytest.mark.parametrize(("n_blades", "n", "with_trim"), PEAK_CASES)
def test_one_vector_peak_is_the_batch_peak(n_blades, n, with_trim):
    """The limiters' one-vector call (its own shortcut: one maximum, no scatter) gives the
    same bits as the batch path for every row, on random inputs and on a steady N/rev input
    whose blades share their peak (ties between the blades' maxima)."""
    from hhc.core.bladeframe import BladePeak

    rng = np.random.default_rng(7 + n)
    u6 = rng.normal(size=(40, 6)) * 3.0
    trim = rng.normal(size=(40, 3)) if with_trim else np.zeros((40, 3))
    u6[0], trim[0] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0  # collective only: every blade alike
    peak = BladePeak.of(n_blades, n)
    batch = peak(u6, trim)
    for i in range(u6.shape[0]):
        np.testing.assert_array_equal(peak(u6[i], trim[i]), batch[i])


def test_trig_poly_peak_known_and_brute_force():
    # 3 cos(2 psi - 0.4): peak 3 exactly; cos psi + cos 2 psi peaks at psi=0 with 2.
    a = np.array([[0.0, 0.0, 3 * np.cos(0.4)], [0.0, 1.0, 1.0]])
    b = np.array([[0.0, 0.0, 3 * np.sin(0.4)], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(trig_poly_peak(a, b), [3.0, 2.0], rtol=1e-14)
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(2, 20, 7))
    psi = np.linspace(0, TWO_PI, 200_000, endpoint=False)
    k = np.arange(7)
    vals = np.cos(np.outer(psi, k)) @ a.T + np.sin(np.outer(psi, k)) @ b.T
    brute = np.abs(vals).max(axis=0)
    peak = trig_poly_peak(a, b)
    assert np.all(brute <= peak * (1 + 1e-12))
    np.testing.assert_allclose(peak, brute, rtol=(6 * np.pi / 200_000) ** 2)


@pytest.mark.parametrize("degree", [1, 2, 3, 5, 8], ids=lambda d: f"D{d}")
@pytest.mark.parametrize("ratio", [2.05, 3.0, 4.5, 8.0], ids=lambda r: f"K{r}D")
def test_sampling_error_factor_bound_holds(degree, ratio):
    rng = np.random.default_rng(degree * 100 + int(ratio * 10))
    n_samples = max(2 * degree + 1, int(ratio * degree))
    factor = sampling_error_factor(degree, n_samples)
    a, b = rng.normal(size=(2, 200, degree + 1))
    a[:50, :-1] *= 1e-3  # near-pure top harmonic: the hardest case for the bound
    b[:50, :-1] *= 1e-3
    true_peak = trig_poly_peak(a, b)
    psi = rng.uniform(0, TWO_PI, size=(200, 1)) + TWO_PI * np.arange(n_samples) / n_samples
    k = np.arange(degree + 1)
    sampled = np.abs(
        np.einsum("pkd,pd->pk", np.cos(psi[..., None] * k), a)
        + np.einsum("pkd,pd->pk", np.sin(psi[..., None] * k), b)
    ).max(axis=1)
    assert np.all(true_peak <= factor * sampled * (1 + 1e-12))
    if n_samples > degree * np.pi:
        assert factor <= 1.0 / (1.0 - degree * np.pi / n_samples)  # sharper than Bernstein


@pytest.mark.parametrize("n_samples", [4, 8, 34], ids=lambda k: f"K{k}")
def test_sampling_error_factor_sharp_for_degree_one(n_samples):
    psi = TWO_PI * np.arange(n_samples) / n_samples
    sampled = np.abs(np.cos(psi - np.pi / n_samples)).max()
    assert sampling_error_factor(1, n_samples) * sampled == pytest.approx(1.0, rel=1e-12)
    assert sampling_error_factor(0, 1) == 1.0
    assert math.isclose(sampling_error_factor(5, 40), 1 / math.cos(5 * math.pi / 40))


# --------------------------------------------------------------------------------------------
# bad inputs
# --------------------------------------------------------------------------------------------

Y16 = np.zeros(16)
U6 = np.zeros(6)

BAD_INPUTS = [
    pytest.param(lambda: mbc_to_blades(0, 0, 0, 0.0, 2), r"n_blades must be an integer >= 3",
                 id="mbc-two-blades"),
    pytest.param(lambda: blades_to_mbc(np.zeros(2), 0.0, 2), r"n_blades .* >= 3",
                 id="inverse-two-blades"),
    pytest.param(lambda: peak_blade_deflection(U6, 2, 2), r"n_blades", id="peak-two-blades"),
    pytest.param(lambda: blade_deflection_matrix(4.0, 4, 0.0), r"n_blades",
                 id="float-n-blades"),
    pytest.param(lambda: harmonic_analyzer(Y16, 8, 16),
                 r"steps_per_rev=16 is too small for n_harmonic=8", id="nyquist"),
    pytest.param(lambda: harmonic_analyzer(np.zeros(6), 4, 6), r"steps_per_rev >= 9",
                 id="steps-too-small"),
    pytest.param(lambda: sliding_harmonics(np.zeros((20, 1)), 3, 6), r"too small",
                 id="sliding-steps-too-small"),
    pytest.param(lambda: harmonic_analyzer(Y16, -1, 16), r"n_harmonic must be an integer >= 0",
                 id="negative-harmonic"),
    pytest.param(lambda: harmonic_analyzer(Y16, 2.5, 16), r"n_harmonic must be an integer",
                 id="fractional-harmonic"),
    pytest.param(lambda: harmonic_analyzer(np.zeros(15), 2, 16),
                 r"exactly one revolution.*got 15", id="analyzer-length"),
    pytest.param(lambda: harmonic_analyzer(np.zeros((2, 16)), 2, 16, axis=2), r"axis must be",
                 id="analyzer-axis"),
    pytest.param(lambda: harmonic_analyzer(np.r_[Y16[:-1], np.nan], 2, 16),
                 r"samples must be finite", id="analyzer-nan"),
    pytest.param(lambda: harmonic_analyzer(Y16 + 0j, 2, 16), r"samples must be real",
                 id="analyzer-complex"),
    pytest.param(lambda: per_revolution_harmonics(np.zeros(32), 2, 16), r"y must be 2-D",
                 id="per-rev-1d"),
    pytest.param(lambda: per_revolution_harmonics(np.zeros((33, 2)), 2, 16),
                 r"not a multiple of steps_per_rev=16", id="per-rev-partial"),
    pytest.param(lambda: sliding_harmonics(np.zeros((15, 2)), 2, 16), r"at least one revolution",
                 id="sliding-short"),
    pytest.param(lambda: sliding_harmonics(np.full((20, 1), np.inf), 2, 16), r"y must be finite",
                 id="sliding-inf"),
    pytest.param(lambda: harmonic_vector_names("CT", 3), r"sequence of str",
                 id="names-bare-string"),
    pytest.param(lambda: harmonic_vector_names(["CT"], 0), r"n_harmonic must be an integer >= 1",
                 id="names-zero-harmonic"),
    pytest.param(lambda: tmatrix_from_response(np.ones(3)), r"G must have shape \(\.\.\., p, m\)",
                 id="tmatrix-1d"),
    pytest.param(lambda: tmatrix_from_response([[np.nan]]), r"G must be finite",
                 id="tmatrix-nan"),
    pytest.param(lambda: blades_to_mbc(np.zeros((3, 2)), 0.0, 4),
                 r"xq must have shape \(n_blades=4", id="mbc-wrong-blade-axis"),
    pytest.param(lambda: blades_to_mbc(np.zeros((3, 2)), np.zeros(3), 3), r"does not broadcast",
                 id="mbc-psi-shape"),
    pytest.param(lambda: mbc_to_blades(np.zeros(2), 0, 0, np.zeros(3), 3), r"must broadcast",
                 id="mbc-broadcast"),
    pytest.param(lambda: mbc_to_blades(0, 0, 0, np.nan, 3), r"psi must be finite",
                 id="mbc-nan-psi"),
    pytest.param(lambda: blade_deflection_matrix(4, 4, 0.0, blade=4), r"blade must be .* \[0, 3\]",
                 id="blade-index"),
    pytest.param(lambda: blade_deflection_matrix(4, 0, 0.0), r"n_harmonic must be an integer >= 1",
                 id="blade-zero-harmonic"),
    pytest.param(lambda: blade_deflection_histories(np.zeros(5), 4, 4, 0.0),
                 r"u6 must have shape \(\.\.\., 6\)", id="u6-shape"),
    pytest.param(lambda: blade_deflection_histories(U6, 4, 4, 0.0, trim=(0, 0)),
                 r"trim must have shape \(\.\.\., 3\)", id="trim-shape"),
    pytest.param(lambda: peak_blade_deflection(np.zeros((2, 6)), 4, 4, trim=np.zeros((3, 3))),
                 r"do not broadcast", id="peak-batch-mismatch"),
    pytest.param(lambda: peak_blade_deflection(np.r_[U6[:-1], np.nan], 4, 4),
                 r"u6 must be finite", id="peak-nan"),
    pytest.param(lambda: peak_blade_deflection(U6, 4, 4, n_samples=10),
                 r"n_samples must exceed 2\*degree = 10", id="peak-few-samples"),
    pytest.param(lambda: rotating_frame_components(U6, 4, blade=1), r"n_blades .* required",
                 id="components-needs-blades"),
    pytest.param(lambda: sampling_error_factor(3, 6), r"n_samples must exceed 2\*degree = 6",
                 id="factor-few-samples"),
    pytest.param(lambda: sampling_error_factor(-1, 6), r"degree must be an integer >= 0",
                 id="factor-negative-degree"),
    pytest.param(lambda: trig_poly_peak(np.zeros(3), np.zeros(4)), r"equal last axes",
                 id="trig-shape"),
]  # fmt: skip


@pytest.mark.parametrize(("call", "match"), BAD_INPUTS)
def test_bad_inputs_raise_value_error(call, match):
    with pytest.raises(HarmonicsError, match=match) as info:
        call()
    assert isinstance(info.value, ValueError)

"""Constant-coefficient MBC matrices (thesis App. A.3-A.6) recomputed by azimuthal averaging.

Independent construction (thesis App. B): each per-blade rotating-frame term is written as a
periodic coefficient matrix of psi, straight from Eqs. 2.20, 2.44-2.53 (modal forces, u_T = r +
mu sin psi) and 2.61-2.73 (hub shears and moments); the blade quantity is expanded as
x = x0 + xc cos psi + xs sin psi with the derivatives of Eqs. B.7-B.9,

    x = T(psi) X,  x' = T X' + T_1 X,  x'' = T X'' + 2 T_1 X' + T_2 X,

and the summation operators (B.11-B.13) become averages over psi of S(psi) = [1; 2 cos; 2 sin]
(modal equations) or, for the hub loads C_T = sum_q S_q, C_M = -sum e S_q cos psi_q, C_L = +sum
e S_q sin psi_q (Eqs. 2.69-2.73), of H(psi) = N [1; -e cos; e sin].  The integrand is a trig
polynomial of degree <= 4, so the mean over 32 uniform samples is exact; the comparison with
``hhc.models.mbc`` is to 1e-12 relative.

The integrals are random arrays (every entry distinct, no symmetry, so a transposed or swapped
block fails) and the real model CH-47 integrals; mu = 0, 0.2, 0.4; e = 0.042.
"""

from __future__ import annotations

import numpy as np
import pytest

from hhc.models import mbc, rotor_structure
from hhc.models.integrals import AeroIntegrals, FlapIntegrals, StructuralIntegrals

MUS = [0.0, 0.2, 0.4]
E = 0.042
NPSI = 32
PSI = 2 * np.pi * np.arange(NPSI) / NPSI


# -- MBC machinery ---------------------------------------------------------------------------
def T0(psi, n):
    I = np.eye(n)
    return np.hstack([I, np.cos(psi) * I, np.sin(psi) * I])


def T1(psi, n):  # d/dpsi of the expansion basis (Eq. B.8)
    I = np.eye(n)
    return np.hstack([0 * I, -np.sin(psi) * I, np.cos(psi) * I])


def T2(psi, n):  # second derivative (Eq. B.9)
    I = np.eye(n)
    return np.hstack([0 * I, -np.cos(psi) * I, -np.sin(psi) * I])


def S_op(psi, n):
    """Summation operators (B.11-B.13) as a (3n, n) matrix: [1; 2 cos; 2 sin]."""
    I = np.eye(n)
    return np.vstack([I, 2 * np.cos(psi) * I, 2 * np.sin(psi) * I])


def H_op(psi):
    """Hub-load operator (Eqs. 2.69-2.73) for a per-blade shear without its 1/N: rows C_T, C_M,
    C_L of N * (1/N) sum_q [1, -e cos psi_q, e sin psi_q]."""
    return np.array([[1.0], [-E * np.cos(psi)], [E * np.sin(psi)]])


def average(f, psi=PSI):
    return sum(f(p) for p in psi) / len(psi)


def modal_mbc(P, D=None, A=None):
    """MBC of the per-blade term P(psi) x + D(psi) x' + A(psi) x'' acting on the modal equations.
    Returns (coefficient of X, of X', of X'')."""
    zero = lambda psi: None  # noqa: E731
    D = D or zero
    A = A or zero

    def part(which):
        def f(psi):
            p, d, a = P(psi), D(psi), A(psi)
            n = next(m for m in (p, d, a) if m is not None).shape[1]
            S = S_op(psi, next(m for m in (p, d, a) if m is not None).shape[0])
            out = 0
            if which == 0:
                for c, T in ((p, T0), (d, T1), (a, T2)):
                    if c is not None:
                        out = out + S @ c @ T(psi, n)
            elif which == 1:
                if d is not None:
                    out = out + S @ d @ T0(psi, n)
                if a is not None:
                    out = out + S @ (2 * a) @ T1(psi, n)
            else:
                if a is not None:
                    out = out + S @ a @ T0(psi, n)
            return out

        return average(f)

    return part(0), part(1), part(2)


def hub_mbc(P, D=None, A=None, scale=0.5):
    """MBC hub loads of a per-blade shear bracket (the 1/(2N) of Eqs. 2.61-2.66 is ``scale`` /N;
    inertial shears 2.67-2.68 have 1/N, ``scale`` = 1)."""
    zero = lambda psi: None  # noqa: E731
    D = D or zero
    A = A or zero

    def part(which):
        def f(psi):
            p, d, a = P(psi), D(psi), A(psi)
            n = next(m for m in (p, d, a) if m is not None).shape[1]
            H = scale * H_op(psi)
            out = 0
            if which == 0:
                for c, T in ((p, T0), (d, T1), (a, T2)):
                    if c is not None:
                        out = out + H @ c @ T(psi, n)
            elif which == 1:
                if d is not None:
                    out = out + H @ d @ T0(psi, n)
                if a is not None:
                    out = out + H @ (2 * a) @ T1(psi, n)
            else:
                if a is not None:
                    out = out + H @ a @ T0(psi, n)
            return out

        return average(f)

    return part(0), part(1), part(2)


# -- per-blade coefficient functions (rotating frame) ---------------------------------------------
def m2(x):
    x = np.asarray(x, dtype=float)
    return x.reshape(1, 1) if x.ndim == 0 else (x[:, None] if x.ndim == 1 else x)


def pitch_coef(X, mu):
    """[X^2 + 2 mu sin X^1 + mu^2 sin^2 X^0] (Eqs. 2.44, 2.45, 2.49, 2.51; 2.61, 2.62, 2.66)."""
    return lambda p: m2(X[2]) + 2 * mu * np.sin(p) * m2(X[1]) + (mu * np.sin(p)) ** 2 * m2(X[0])


def rate_coef(X, mu):
    """[X^1 + mu sin X^0] on a rate (Eqs. 2.48, 2.52, 2.53; 2.65)."""
    return lambda p: m2(X[1]) + mu * np.sin(p) * m2(X[0])


def slope_coef(X, mu):
    """[mu cos X^1 + 1/2 mu^2 sin 2psi X^0] (Eqs. 2.47, 2.64)."""
    return lambda p: mu * np.cos(p) * m2(X[1]) + 0.5 * mu**2 * np.sin(2 * p) * m2(X[0])


def inflow_coef(X, mu):
    """-[X^1 + mu sin X^0] lambda_0 - [X^2 + mu sin X^1](lambda_c cos + lambda_s sin) (Eqs. 2.46,
    2.63): the inflow is a fixed-frame quantity, so its 'expansion' is built in."""

    def f(p):
        a = -(m2(X[1]) + mu * np.sin(p) * m2(X[0]))
        b = -(m2(X[2]) + mu * np.sin(p) * m2(X[1]))
        return np.hstack([a, b * np.cos(p), b * np.sin(p)])

    return f


def row(x):
    return np.atleast_1d(np.asarray(x, dtype=float))[None, :]


def as_hub(X):
    """Hub integrals (G, H, J per mode; F, K scalars) as (1, n) rows for each power k."""
    return [row(X[k]) for k in range(3)]


# -- integrals -----------------------------------------------------------------------------------
def random_integrals(nm=3, seed=0):
    rng = np.random.default_rng(seed)

    def r(*shape):
        return rng.standard_normal(shape)

    ai = AeroIntegrals(
        A=r(3, nm, nm),
        B=r(3, nm, nm),
        C=r(3, nm, nm),
        D=r(3, nm),
        F=r(3),
        G=r(3, nm),
        H=r(3, nm),
        J=r(3, nm),
        M=r(3, nm, nm),
        N=r(3, nm),
        S=r(3, nm),
    )
    fi = FlapIntegrals(E=r(3, nm), K=r(3), L=r(3, nm))
    si = StructuralIntegrals(m_a=r(nm), m_theta_r=float(r(1)[0]))
    M_LL = np.diag(rng.uniform(0.5, 2, nm))
    K_LL = np.diag(rng.uniform(1, 30, nm))
    M_L0 = r(nm)
    return ai, fi, si, M_LL, K_LL, M_L0


@pytest.fixture(scope="module")
def ch47_integrals():
    st = rotor_structure("ch47-model", n_modes=5, n_elements=24)
    p = st.props
    fi = st.flap((0.6, 0.8), p.servoflaps[0].lift, p.servoflaps[0].moment)
    m = st.modes
    return st.aero, fi, st.structural, m.M_LL, m.K_LL, m.M_L0


def close(got, ref, what):
    scale = max(np.abs(ref).max(), 1e-300)
    err = np.abs(np.asarray(got) - ref).max() / scale
    assert got.shape == ref.shape, (what, got.shape, ref.shape)
    assert err <= 1e-12, f"{what}: relative error {err:.3e}"


# -- tests ----------------------------------------------------------------------------------------
@pytest.fixture(params=["random", "ch47"])
def integrals(request, ch47_integrals):
    return random_integrals() if request.param == "random" else ch47_integrals


def test_delta_and_psi(integrals):
    """App. A.3: Delta_a_ddot, Delta_a_dot, Delta_a from the MBC of M_LL a'' + K_LL a, and the Psi
    matrices from M_L0 theta_r'' (K_L0 = 0), by substitution (B.7-B.9) and summation."""
    _, _, _, M_LL, K_LL, M_L0 = integrals
    ref_a, ref_d, ref_dd = modal_mbc(lambda p: K_LL, None, lambda p: M_LL)
    dd, d, a = mbc.delta_matrices(M_LL, K_LL)
    close(dd, ref_dd, "Delta_a_ddot")
    close(d, ref_d, "Delta_a_dot")
    close(a, ref_a, "Delta_a")
    m = M_L0[:, None]
    ref_a, ref_d, ref_dd = modal_mbc(lambda p: np.zeros_like(m), None, lambda p: m)
    pdd, pd, pa = mbc.psi_matrices(M_L0)
    close(pdd, ref_dd, "Psi_theta_ddot")
    close(pd, ref_d, "Psi_theta_dot")
    close(pa, ref_a, "Psi_theta")


@pytest.mark.parametrize("mu", MUS)
def test_lift_and_moment_matrices(integrals, mu):
    """App. A.4: L_a (A pitch + B slope + C rate stiffness), L_a_dot, L_theta_r, L_lambda, L_eta,
    M_a, M_a_dot, M_theta_r, M_theta_r_dot, M_eta from Eqs. 2.44-2.53."""
    ai, fi, _, _, _, _ = integrals
    L = mbc.lift_matrices(ai, mu)
    Mm = mbc.moment_matrices(ai, mu)
    # L_a: theta (A), slope (B) and rate (C) terms; the rate term's stiffness part is its X part
    ref_A = modal_mbc(pitch_coef(ai.A, mu))[0]
    ref_B = modal_mbc(slope_coef(ai.B, mu))[0]
    ref_C, ref_Cd, _ = modal_mbc(lambda p: 0 * m2(ai.C[1]), rate_coef(ai.C, mu))
    close(L["L_a"], ref_A + ref_B + ref_C, "L_a")
    close(L["L_a_dot"], ref_Cd, "L_a_dot")
    close(L["L_theta_r"], modal_mbc(pitch_coef(ai.S, mu))[0], "L_theta_r")
    lam = average(lambda p: S_op(p, ai.D.shape[1]) @ inflow_coef(ai.D, mu)(p))
    close(L["L_lambda"], lam, "L_lambda")
    ref_M, ref_Md, _ = modal_mbc(lambda p: 0 * m2(ai.M[1]), rate_coef(ai.M, mu))
    close(Mm["M_a"], ref_M, "M_a")
    close(Mm["M_a_dot"], ref_Md, "M_a_dot")
    ref_N, ref_Nd, _ = modal_mbc(lambda p: 0 * m2(ai.N[1]), rate_coef(ai.N, mu))
    close(Mm["M_theta_r"], ref_N, "M_theta_r")
    close(Mm["M_theta_r_dot"], ref_Nd, "M_theta_r_dot")
    L_eta, M_eta = mbc.flap_force_matrices(fi, mu)
    close(L_eta, modal_mbc(pitch_coef(fi.E, mu))[0], "L_eta")
    close(M_eta, modal_mbc(pitch_coef(fi.L, mu))[0], "M_eta")


@pytest.mark.parametrize("mu", MUS)
def test_gamma_matrices(integrals, mu):
    """App. A.5: Gamma_a (G pitch + H slope + J rate stiffness), Gamma_a_dot, Gamma_theta_r,
    Gamma_lambda, Gamma_eta from the shears 2.61-2.66 (factor 1/(2N)) and the hub sums 2.69-2.73."""
    ai, fi, _, _, _, _ = integrals
    G = mbc.gamma_matrices(ai, mu, E)
    Gh, Hh, Jh = as_hub(ai.G), as_hub(ai.H), as_hub(ai.J)
    ref_G = hub_mbc(pitch_coef(Gh, mu))[0]
    ref_H = hub_mbc(slope_coef(Hh, mu))[0]
    ref_J, ref_Jd, _ = hub_mbc(lambda p: 0 * Jh[1], rate_coef(Jh, mu))
    close(G["Gamma_a"], ref_G + ref_H + ref_J, "Gamma_a")
    close(G["Gamma_a_dot"], ref_Jd, "Gamma_a_dot")
    Fh = as_hub(ai.F)
    close(G["Gamma_theta_r"], hub_mbc(pitch_coef(Fh, mu))[0], "Gamma_theta_r")
    lam = average(lambda p: 0.5 * H_op(p) @ inflow_coef(Fh, mu)(p))
    close(G["Gamma_lambda"], lam, "Gamma_lambda")
    close(mbc.gamma_eta(fi, mu, E), hub_mbc(pitch_coef(as_hub(fi.K), mu))[0], "Gamma_eta")


def test_phi_matrices(integrals):
    """App. A.6: inertial hub loads of (1/N) m*_a a'' and (1/N) m*_theta_r theta_r'' (Eqs. 2.67,
    2.68) with a'' from B.9; independent of mu."""
    _, _, si, _, _, _ = integrals
    P = mbc.phi_matrices(si, E)
    ma = row(si.m_a)
    a, d, dd = hub_mbc(lambda p: 0 * ma, None, lambda p: ma, scale=1.0)
    close(P["Phi_a"], a, "Phi_a")
    close(P["Phi_a_dot"], d, "Phi_a_dot")
    close(P["Phi_a_ddot"], dd, "Phi_a_ddot")
    mt = row(si.m_theta_r)
    a, d, dd = hub_mbc(lambda p: 0 * mt, None, lambda p: mt, scale=1.0)
    close(P["Phi_theta_r"], a, "Phi_theta_r")
    close(P["Phi_theta_r_dot"], d, "Phi_theta_r_dot")
    close(P["Phi_theta_r_ddot"], dd, "Phi_theta_r_ddot")


def test_averaging_detects_a_wrong_entry():
    """Sanity check of the test itself: perturbing one printed coefficient (the mu^2 A^0 / 4 of
    L_a's cosine-cosine block, to 1/2) is caught at the 1e-12 level."""
    ai, *_ = random_integrals()
    mu = 0.3
    bad = mbc.lift_matrices(ai, mu)["L_a"].copy()
    n = ai.A.shape[1]
    bad[n : 2 * n, n : 2 * n] += 0.25 * mu**2 * ai.A[0]
    ref = (
        modal_mbc(pitch_coef(ai.A, mu))[0]
        + modal_mbc(slope_coef(ai.B, mu))[0]
        + modal_mbc(lambda p: 0 * m2(ai.C[1]), rate_coef(ai.C, mu))[0]
    )
    with pytest.raises(AssertionError):
        close(bad, ref, "L_a (perturbed)")


# -- finite blade sums ----------------------------------------------------------------------------
def finite_sum(g, N, psi):
    """(1/N) sum_q g(psi + 2 pi q / N): the summation operators of B.11-B.13 (g carries the
    operator's 1, 2 cos, 2 sin) for a rotor at azimuth psi."""
    return sum(g(psi + 2 * np.pi * q / N) for q in range(N)) / N


def harmonics(g, N, n=64):
    """Fourier coefficients over one revolution of the finite-N sum: (n//2+1, ...) complex."""
    psi = 2 * np.pi * np.arange(n) / n
    F = np.array([finite_sum(g, N, p) for p in psi])
    return np.fft.rfft(F, axis=0) / n


def example_terms(mu):
    """Thesis Eq. B.14 example, f = (1 + mu sin psi)^2 x, as S(psi) f T(psi): (3, 3)."""
    return lambda p: S_op(p, 1) @ np.array([[(1 + mu * np.sin(p)) ** 2]]) @ T0(p, 1)


def test_thesis_example_b14_three_blades():
    """N = 3, f = (1 + mu sin psi)^2 x: the finite sums give B.16-B.18, i.e. the constant matrix
    B.19 plus 3/rev terms.  Derived by hand (trig identities) and checked here to 1e-13:

        f_0 = (1 + mu^2/2) x0 - (mu^2/4) cos 3psi xc + (mu - (mu^2/4) sin 3psi) xs
        f_c = -(mu^2/2) cos 3psi x0 + (1 + mu^2/4 + mu sin 3psi) xc - mu cos 3psi xs
        f_s = (2 mu - (mu^2/2) sin 3psi) x0 - mu cos 3psi xc + (1 + 3mu^2/4 - mu sin 3psi) xs

    The thesis prints -(mu^2/2) cos 3psi for the f_0 <- xc term and omits mu sin 3psi in f_c <- xc
    (typos in the dropped periodic terms only; B.19 is right)."""
    mu = 0.35
    g = example_terms(mu)
    for psi in np.linspace(0, 2 * np.pi, 13):
        c3, s3 = np.cos(3 * psi), np.sin(3 * psi)
        ref = np.array(
            [
                [1 + mu**2 / 2, -(mu**2) / 4 * c3, mu - mu**2 / 4 * s3],
                [-(mu**2) / 2 * c3, 1 + mu**2 / 4 + mu * s3, -mu * c3],
                [2 * mu - mu**2 / 2 * s3, -mu * c3, 1 + 0.75 * mu**2 - mu * s3],
            ]
        )
        np.testing.assert_allclose(finite_sum(g, 3, psi), ref, rtol=0, atol=1e-13)
    b19 = np.array([[1 + mu**2 / 2, 0, mu], [0, 1 + mu**2 / 4, 0], [2 * mu, 0, 1 + 0.75 * mu**2]])
    np.testing.assert_allclose(average(g), b19, rtol=0, atol=1e-14)
    np.testing.assert_allclose(mbc.pitch_pattern([1.0, 1.0, 1.0], mu), b19, rtol=0, atol=1e-14)


def _patterns(mu):
    """All per-blade integrand patterns S P T (and the rate/second-derivative variants) used by the
    matrices above, for scalar integrals X^k = (0.7, -1.3, 2.1): one (3, 3) function each."""
    X = [np.array(0.7), np.array(-1.3), np.array(2.1)]
    pats = {
        "pitch": pitch_coef(X, mu),
        "slope": slope_coef(X, mu),
        "rate": rate_coef(X, mu),
    }

    def term(P, T):
        return lambda p: S_op(p, 1) @ P(p) @ T(p, 1)

    out = {}
    for name, P in pats.items():
        for tname, T in (("T", T0), ("T'", T1), ("T''", T2)):
            out[f"{name}*{tname}"] = term(P, T)
    out["inflow"] = lambda p: S_op(p, 1) @ inflow_coef(X, mu)(p)
    out["hub pitch"] = lambda p: 0.5 * H_op(p) @ pitch_coef(X, mu)(p) @ T0(p, 1)
    out["hub slope"] = lambda p: 0.5 * H_op(p) @ slope_coef(X, mu)(p) @ T0(p, 1)
    out["hub rate*T'"] = lambda p: 0.5 * H_op(p) @ rate_coef(X, mu)(p) @ T1(p, 1)
    out["hub inertial*T''"] = lambda p: H_op(p) @ np.array([[0.7]]) @ T2(p, 1)
    return out


@pytest.mark.parametrize("N", [3, 4])
@pytest.mark.parametrize("mu", MUS)
def test_finite_blade_sums_are_average_plus_N_per_rev(N, mu):
    """For N = 3, 4 blades the explicit sums (1/N) sum_q [1, 2 cos psi_q, 2 sin psi_q] (...) equal
    the psi-average used for the MBC matrices plus terms at multiples of N/rev only: the constant
    part is N-independent, every harmonic that is not a multiple of N vanishes (1e-13), and in
    hover the sums are exactly constant (the constant-coefficient model is exact in hover for
    N >= 3).  In forward flight N = 3 and 4 do carry N/rev terms (these are what the LTI model
    drops), checked to be present (> 1e-3 mu)."""
    for name, g in _patterns(mu).items():
        c = harmonics(g, N)
        np.testing.assert_allclose(c[0].real, average(g), rtol=0, atol=1e-13, err_msg=name)
        k = np.arange(c.shape[0])
        off = c[(k % N != 0)]
        assert np.abs(off).max() < 1e-13, name
        if mu == 0:
            assert np.abs(c[1:]).max() < 1e-13, name
    if mu > 0:
        c = harmonics(_patterns(mu)["pitch*T"], N)
        assert np.abs(c[N]).max() > 1e-3 * mu


def test_sums_need_three_blades_and_saturate_beyond_four():
    """Control cases: with N = 2 even the hover sums are not constant (2/rev terms: the cyclic
    coordinates are not independent for two blades, hence the N >= 3 rule), and for N >= 5 the
    degree-4 integrands leave no periodic part at all (sums constant to 1e-13 at mu = 0.4)."""
    hover = _patterns(0.0)
    assert max(np.abs(harmonics(g, 2)[1:]).max() for g in hover.values()) > 0.1
    for N in (5, 6):
        for name, g in _patterns(0.4).items():
            c = harmonics(g, N)
            assert np.abs(c[1:]).max() < 1e-13, (N, name)
            np.testing.assert_allclose(c[0].real, average(g), rtol=0, atol=1e-13)

"""Brute-force time-domain reference for the periodic rotor with actuators (a test oracle).

Written from the thesis's blade equations (Secs. 2.2-2.6) without the trig-polynomial
coefficients, App. A integrals or harmonic machinery of ``hhc.models.periodic`` /
``hhc.models.ltp``: at every right-hand-side evaluation the section angle of attack of every
blade is formed at Gauss points along the span from the current states and the *actual*
velocities u_T = r + mu sin psi_q, and the modal forces and root shears are spanwise
quadratures of the section loads.  Only the blade modes (``hhc.models.modes``: M_LL, K_LL,
M_L0 and the mode shapes), the blade property tables and the Pitt-Peters matrices are shared
with the code under test.  Integration: scipy ``solve_ivp`` (DOP853, tight tolerances) one
sample step at a time, the command held over each step (zero-order hold).

Equations (psi = Omega t, ()' = d/dpsi, blade q at psi_q = psi + 2 pi q / N)
------------------------------------------------------------------------------
Section kinematics (Eqs. 2.25-2.27, 2.35-2.36, 2.55)::

    u_T = r + mu sin psi_q,   u_P = lambda_0 + r (lambda_c cos psi_q + lambda_s sin psi_q)
                                    + mu w'(r) cos psi_q + w_dot(r)
    alpha = theta_q + theta_e(r) + alpha_dist,q - u_P / u_T

with w = sum_m phi_m^w a_m, theta_e = sum_m phi_m^theta a_m.  Modal equations (Eq. 2.20 with
K_L0 = 0, forces Eqs. 2.34, 2.50, normalized by I_b Omega^2)::

    M_LL a'' + K_LL a = Q - M_L0 theta_q''
    Q_m = gamma/2 int_[rc,B] u_T^2 alpha phi_m^w dr + gamma/2 int_flap nbar u_T^2 eta phi_m^w dr
          + gamma/2 int_flap pbar cbar u_T^2 eta phi_m^theta dr
          - gamma cbar^2/16 int_[rc,B] u_T (theta_e' + theta_q') phi_m^theta dr

(flap spans clipped at the tip-loss station B).  Root shear (Eq. 2.59, units rho A (Omega R)^2)
and hub loads (Eqs. 2.69-2.73)::

    S_q = sigma a / (2N) [int_[rc,B] u_T^2 alpha dr + int_flap nbar u_T^2 eta dr]       (aero)
        + sigma a / (gamma N) int_[e,1] m (x_cg (theta_e'' + theta_q'') - w'') dr    (inertial)
    C_T = sum_q S_q,  C_M = -e sum_q S_q cos psi_q,  C_L = e sum_q S_q sin psi_q

Inflow (Eq. 2.57): M_lambda lambda' + L_lambda^-1 lambda = [C_T, C_M, C_L]_aero.  Actuators
(hhc.plant): pos'' = w_a^2 (v - pos) - 2 zeta w_a pos' per fixed-frame channel, and the blade
angle theta_q = pos_0 + pos_c cos psi_q + pos_s sin psi_q with its psi-derivatives by the
chain rule.  The airload disturbance is a uniform angle of attack alpha_dist over [rc, B].
"""

from __future__ import annotations

import math

import numpy as np
import scipy.integrate
from numpy.polynomial.legendre import leggauss

from hhc.models.inflow import pitt_peters_matrices, trim_inflow

DEG = math.pi / 180.0


def _quadrature(breaks: np.ndarray, a: float, b: float, order: int = 6):
    """Gauss-Legendre points and weights on every sub-interval of [a, b] cut at ``breaks``."""
    x, w = leggauss(order)
    edges = np.unique(np.concatenate([[a, b], breaks[(breaks > a) & (breaks < b)]]))
    lo, hi = edges[:-1], edges[1:]
    r = (0.5 * (lo + hi))[:, None] + (0.5 * (hi - lo))[:, None] * x[None, :]
    return r.ravel(), (0.5 * (hi - lo))[:, None] * w[None, :]


class PeriodicRotorReference:
    """Blade-by-blade rotor with actuators, integrated in the time domain.

    Parameters
    ----------
    structure : RotorStructure
        Rotor (its properties, nondimensional blade tables and modes).
    flight : FlightCondition
    channels : list of (kind, flap_index, bandwidth_per_rev, damping)
        Actuator channels in the plant's input order: ``("pitch", None, w, z)`` for the
        swashplate, ``("flap", k, w, z)`` for servoflap k (0-based, rotor file order).
    """

    def __init__(self, structure, flight, channels):
        p = structure.props
        self.N = p.blades
        self.mu = float(flight.mu)
        self.e = p.hinge_offset
        self.gamma = structure.lock
        self.sigma_a = structure.sigma_a
        self.cbar = p.chord
        self.lift_slope = p.lift_slope
        self.props_flaps = p.servoflaps
        self.modes = structure.modes
        self.nm = self.modes.n_modes
        ct_sigma = p.ct_sigma if flight.ct_sigma is None else flight.ct_sigma
        M_in, L_in = pitt_peters_matrices(trim_inflow(flight, p.solidity * ct_sigma))
        self.M_in_inv, self.L_in_inv = np.linalg.inv(M_in), np.linalg.inv(L_in)
        self.M_inv = np.linalg.inv(self.modes.M_LL)
        self.channels = list(channels)
        breaks = self.modes.stations
        # aerodynamic span and flap spans (clipped at B)
        self.r_a, w_a = _quadrature(breaks, p.root_cutout, p.tip_loss)
        self.w_a = w_a.ravel()
        self.flaps = []
        for f in p.servoflaps:
            lo, hi = f.span[0], min(f.span[1], p.tip_loss)
            r, w = _quadrature(breaks, lo, hi)
            self.flaps.append((r, w.ravel(), f.lift, f.moment, self.modes.evaluate(r)))
        self.shape_a = self.modes.evaluate(self.r_a)  # (w, w', theta) at the aero points
        # inertial shear coefficients from the mass and cg tables
        blade = structure.blade
        r_s, w_s = _quadrature(np.union1d(breaks, blade.r), breaks[0], breaks[-1])
        w_s = w_s.ravel()
        m = np.interp(r_s, blade.r, blade.mass)
        x = np.interp(r_s, blade.r, blade.xcg)
        W, _, TH = self.modes.evaluate(r_s)
        k = self.sigma_a / self.gamma
        self.m_a = k * (w_s * m) @ (x[:, None] * TH - W)  # per unit a''
        self.m_theta = k * float(np.sum(w_s * m * x))  # per unit theta_q''

    # -- blade angles from the actuator states ------------------------------------------------
    def _angles(self, psi, act, v):
        """Per channel: blade angle, rate and acceleration (N,) of every blade [rad]."""
        q = np.arange(self.N)
        ph = psi + 2 * math.pi * q / self.N
        c, s = np.cos(ph), np.sin(ph)
        out = []
        for i, (_, _, w, z) in enumerate(self.channels):
            pos, vel = act[6 * i : 6 * i + 3], act[6 * i + 3 : 6 * i + 6]
            acc = w**2 * (DEG * v[3 * i : 3 * i + 3] - pos) - 2 * z * w * vel
            ang = pos[0] + pos[1] * c + pos[2] * s
            rate = vel[0] + vel[1] * c + vel[2] * s + (-pos[1] * s + pos[2] * c)
            accel = (
                acc[0]
                + acc[1] * c
                + acc[2] * s
                + 2 * (-vel[1] * s + vel[2] * c)
                + (-pos[1] * c - pos[2] * s)
            )
            out.append((ang, rate, accel, vel, acc))
        return out, c, s

    def _split(self, y):
        N, nm = self.N, self.nm
        a = y[: N * nm].reshape(N, nm)
        ad = y[N * nm : 2 * N * nm].reshape(N, nm)
        lam = y[2 * N * nm : 2 * N * nm + 3]
        act = y[2 * N * nm + 3 :]
        return a, ad, lam, act

    def evaluate(self, psi, y, v, alpha3):
        """(y', [C_T, C_M, C_L] total) at azimuth psi for state y, held command v [deg] and
        airload angle of attack alpha3 = [alpha_0, alpha_c, alpha_s] [rad]."""
        N, mu = self.N, self.mu
        a, ad, lam, act = self._split(y)
        ch, c, s = self._angles(psi, act, v)
        theta = np.zeros(N)
        theta_d = np.zeros(N)
        theta_dd = np.zeros(N)
        etas = [np.zeros(N) for _ in self.flaps]
        for (kind, k, _, _), (ang, rate, accel, _, _) in zip(self.channels, ch, strict=True):
            if kind == "pitch":
                theta, theta_d, theta_dd = ang, rate, accel
            else:
                etas[k] = ang
        alpha_d = alpha3[0] + alpha3[1] * c + alpha3[2] * s
        W, dW, TH = self.shape_a
        r = self.r_a
        # section kinematics, (N, P)
        uT = r[None, :] + mu * s[:, None]
        uP = (
            lam[0]
            + r[None, :] * (lam[1] * c[:, None] + lam[2] * s[:, None])
            + mu * (a @ dW.T) * c[:, None]
            + ad @ W.T
        )
        alpha = theta[:, None] + a @ TH.T + alpha_d[:, None] - uP / uT
        lift = uT**2 * alpha  # lift per (rho c (Omega R)^2 a / 2)
        Q = 0.5 * self.gamma * (lift * self.w_a) @ W
        twist_rate = ad @ TH.T + theta_d[:, None]
        Q -= self.gamma * self.cbar**2 / 16.0 * (uT * twist_rate * self.w_a) @ TH
        S_aero = self.sigma_a / (2 * N) * (lift @ self.w_a)
        for (rf, wf, nbar, pbar, (Wf, _, THf)), eta in zip(self.flaps, etas, strict=True):
            uTf = rf[None, :] + mu * s[:, None]
            load = uTf**2 * eta[:, None] * wf
            Q += 0.5 * self.gamma * nbar * load @ Wf
            Q += 0.5 * self.gamma * pbar * self.cbar * load @ THf
            S_aero += self.sigma_a / (2 * N) * nbar * load.sum(axis=1)
        add = Q - a @ self.modes.K_LL.T - np.outer(theta_dd, self.modes.M_L0)
        add = add @ self.M_inv.T
        S = S_aero + (add @ self.m_a + self.m_theta * theta_dd) / N
        hub_aero = np.array([S_aero.sum(), -self.e * S_aero @ c, self.e * S_aero @ s])
        hub = np.array([S.sum(), -self.e * S @ c, self.e * S @ s])
        lam_d = self.M_in_inv @ (hub_aero - self.L_in_inv @ lam)
        act_d = np.concatenate([np.concatenate([vel, acc]) for (_, _, _, vel, acc) in ch])
        yd = np.concatenate([ad.ravel(), add.ravel(), lam_d, act_d])
        return yd, hub

    def simulate(self, commands, airload, steps_per_rev, *, rtol=1e-11, atol=1e-14):
        """Outputs [C_T, C_M, C_L] and states at every sample from rest.

        ``commands`` (S, m) held command per step [deg]; ``airload`` (6,) coefficients
        [alpha_0_c, alpha_0_s, alpha_c_c, ...] [deg] of the N/rev airload."""
        K = int(steps_per_rev)
        h = 2 * math.pi / K
        n = 2 * self.N * self.nm + 3 + 6 * len(self.channels)
        a = np.asarray(airload, dtype=float) * DEG

        def alpha3(psi):
            cN, sN = math.cos(self.N * psi), math.sin(self.N * psi)
            return a[0::2] * cN + a[1::2] * sN

        y = np.zeros(n)
        Y, X = [], []
        for j, v in enumerate(np.asarray(commands, dtype=float)):
            t0 = j * h
            X.append(y.copy())
            Y.append(self.evaluate(t0, y, v, alpha3(t0))[1])
            sol = scipy.integrate.solve_ivp(
                lambda t, yy, v=v: self.evaluate(t, yy, v, alpha3(t))[0],
                (t0, t0 + h),
                y,
                method="DOP853",
                rtol=rtol,
                atol=atol,
            )
            y = sol.y[:, -1]
        return np.array(Y), np.array(X)

    def blade_quantities(self, psi, y, v, alpha3, station):
        """(elastic tip twist [rad], section c_l at r/R = ``station``) of every blade (N,), from
        the section angle of attack of the equations above (c_l = a alpha + a nbar eta)."""
        mu, r = self.mu, float(station)
        a, ad, lam, act = self._split(y)
        ch, c, s = self._angles(psi, act, v)
        W, dW, TH = (x[0] for x in self.modes.evaluate(np.array([r])))
        th_tip = self.modes.evaluate(np.array([1.0]))[2][0]
        theta = np.zeros(self.N)
        cl_flap = np.zeros(self.N)
        for (kind, k, _, _), (ang, _, _, _, _) in zip(self.channels, ch, strict=True):
            if kind == "pitch":
                theta = ang
            else:
                f = self.props_flaps[k]
                if f.span[0] <= r <= f.span[1]:
                    cl_flap = cl_flap + self.lift_slope * f.lift * ang
        uT = r + mu * s
        uP = lam[0] + r * (lam[1] * c + lam[2] * s) + mu * (a @ dW) * c + ad @ W
        alpha_d = alpha3[0] + alpha3[1] * c + alpha3[2] * s
        alpha = theta + a @ TH + alpha_d - uP / uT
        return a @ th_tip, self.lift_slope * alpha + cl_flap


def _compare(name: str = "ch47-model", mu: float = 0.3, n_modes: int = 9, revolutions: int = 1):
    """Largest relative differences (per output) between this reference and the sampled
    periodic plant over ``revolutions`` from rest, under the commands and airload of
    tests/test_periodic_plant.py (printed when the module is run as a script)."""
    from hhc.controllers.base import OpenLoopInput
    from hhc.core.discrete import discretize
    from hhc.core.disturbance import AirloadDisturbance
    from hhc.core.periodic import PeriodicPlant
    from hhc.core.plant import make_plant
    from hhc.core.simulation import simulate
    from hhc.models import FlightCondition, rotor_structure

    st = rotor_structure(name, n_modes=n_modes)
    fl = FlightCondition(mu)
    pp = PeriodicPlant.of(make_plant(st, fl))
    dp = discretize(pp, 64)
    u = np.zeros(2 * pp.n_inputs)
    u[0], u[3], u[6], u[11] = 0.5, -0.3, 1.0, 0.7
    air = AirloadDisturbance(amplitude=(0.2, 0.1, 0.05), phase_deg=(0.0, 40.0, -70.0))
    res = simulate(dp, OpenLoopInput(u), revolutions=revolutions, disturbance=air)
    channels = [
        ("pitch" if g.name == "swashplate" else "flap", None if g.name == "swashplate" else 0)
        + (g.actuator.bandwidth_per_rev, g.actuator.damping)
        for g in pp.groups
    ]
    ref = PeriodicRotorReference(st, fl, channels)
    Y, _ = ref.simulate(res.commands, air.coefficients(1)[0], 64)
    return np.abs(res.outputs - Y).max(axis=0) / np.abs(Y).max(axis=0)


if __name__ == "__main__":  # .venv/bin/python tests/reference/periodic_blade.py
    for args in (("ch47-model", 0.3, 9, 2), ("h34", 0.4, 5, 1)):
        err = _compare(*args)
        print(f"{args}: max |plant - reference| / max |reference| for CT, CM, CL: {err}")

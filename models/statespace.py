"""The LTI state-space rotor of thesis Sec. 2.7 (Eqs. 2.76-2.89).

State (Eq. 2.79): x = [a_L (3 n_m), a_L_dot (3 n_m), lambda (3), a_0 (3), a_0_dot (3)], each
MBC block ordered [collective, cosine, sine]; a_0 is the rigid-pitch (root pitch) amplitude
theta_r in rad.  Input: u = [a_0_ddot (3), eta (3 per servoflap)], root-pitch acceleration in
rad per rev^2 (time is psi = Omega t) and servoflap angle in rad (positive trailing edge down).
Output: y = [C_T, C_M, C_L, C_T/sigma] (Eqs. 2.69-2.75, total = aerodynamic + inertial).
A disturbance input is kept beside the model (``parts['B_alpha'], parts['D_alpha']``): a
uniform angle-of-attack perturbation alpha_0, alpha_c, alpha_s [rad] over the aerodynamic span,
which loads the blade like a rigid pitch angle without its inertia (an airload disturbance that
reaches the hub through the rotor's own response).

Users normally want angle inputs in degrees: :meth:`RotorModel.frequency_response` and
:meth:`RotorModel.angle_form` give the root-pitch angle input exactly as Eq. 3.1 does
(G_theta = s^2 G_theta_ddot), without the double integrator.

Model structure (blade modes, integrals) depends only on the rotor; :func:`rotor_structure`
computes it once and :func:`build_model` reuses it for every flight condition and flap set.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hhc._memo import ObjectMemo
from hhc._validation import check_array
from hhc.conventions import DEG, HUB_OUTPUTS, MBC
from hhc.errors import ModelError, RotorInputError

from . import mbc
from .freqresp import frequency_response as _freqresp
from .inflow import FlightCondition, InflowState, pitt_peters_matrices, trim_inflow
from .inflow_forcing import disk_forcing_rows
from .integrals import (
    AeroIntegrals,
    FlapIntegrals,
    StructuralIntegrals,
    aero_integrals,
    flap_integrals,
    structural_integrals,
)
from .modes import BladeModes, blade_modes
from .properties import (
    Aerodynamics,
    NondimensionalBlade,
    RotorProperties,
    load_rotor,
    nondimensional,
)
from .unsteady import DEFICIENCIES
from .unsteady_rotor import (
    NoncirculatoryTerms,
    flap_unsteady_terms,
    noncirculatory_terms,
    rate_hub_loads,
    with_lift_deficiency,
)

__all__ = [
    "INFLOW_OPTIONS",
    "OUTPUTS",
    "RotorModel",
    "RotorStructure",
    "build_model",
    "flight_condition",
    "rotor_structure",
]

OUTPUTS = (*HUB_OUTPUTS, "CT_sigma")
INFLOW_OPTIONS = ("dynamic", "quasi-static", "off")


@dataclass(frozen=True)
class RotorStructure:
    """Flight-independent part of the model: nondimensional blade, modes and integrals.

    Parameters
    ----------
    props : RotorProperties
        The dimensional rotor description.
    blade : NondimensionalBlade
        The blade in nondimensional form.
    modes : BladeModes
        Rotating blade modes and modal matrices.
    aero : AeroIntegrals
        App. A.1 aerodynamic integrals over [r_c, B].
    structural : StructuralIntegrals
        App. A.2 structural integrals.
    lock : float
        Lock number gamma = rho a c R^4 / I_b.
    sigma_a : float
        Solidity times lift-curve slope, sigma a (1/rad).
    """

    props: RotorProperties
    blade: NondimensionalBlade
    modes: BladeModes
    aero: AeroIntegrals
    structural: StructuralIntegrals
    lock: float
    sigma_a: float

    @property
    def n_modes(self) -> int:
        return self.modes.n_modes

    @functools.cached_property
    def noncirculatory(self) -> NoncirculatoryTerms:
        """The unsteady section's blade terms (apparent mass, pitch-rate lift) of this rotor,
        computed once per structure (:class:`NoncirculatoryTerms`)."""
        return noncirculatory_terms(self)

    @property
    def aerodynamics(self) -> Aerodynamics:
        """The rotor's ``[aerodynamics]`` options (:class:`~hhc.models.properties.Aerodynamics`)."""
        return self.props.aerodynamics

    def with_aerodynamics(self, aerodynamics: Aerodynamics | None = None, **changes):
        """This structure with other aerodynamic options (the modes and integrals reused).

        Parameters
        ----------
        aerodynamics : Aerodynamics, optional
            The options (default: the rotor's).
        **changes
            Options changed on top (``model="unsteady"``, ``inflow_forcing=...``; ``None``
            values ignored).

        Returns
        -------
        RotorStructure
            ``self`` when nothing changes.

        Raises
        ------
        RotorInputError
            If an option or value is unknown.
        """
        aero = self.aerodynamics if aerodynamics is None else aerodynamics
        if not isinstance(aero, Aerodynamics):
            raise RotorInputError(
                f"aerodynamics must be an Aerodynamics object; got {type(aero).__name__}"
            )
        aero = aero.replace(**changes)
        if aero == self.aerodynamics:
            return self
        return dataclasses.replace(self, props=self.props.replace(aerodynamics=aero))

    def flap(self, span: tuple[float, float], lift: float, moment: float) -> FlapIntegrals:
        """App. A.1 integrals of a servoflap on this rotor (:func:`flap_integrals`).

        Parameters
        ----------
        span : (float, float)
            Flap edges (inner, outer) as r/R; clipped at the tip-loss station.
        lift : float
            Flap lift effectiveness nbar = c_l_eta / a.
        moment : float
            Flap moment effectiveness pbar = c_m_eta / a.

        Returns
        -------
        FlapIntegrals
        """
        p = self.props
        return flap_integrals(
            self.modes,
            span,
            tip_loss=p.tip_loss,
            lock=self.lock,
            sigma_a=self.sigma_a,
            chord=p.chord,
            lift=lift,
            moment=moment,
        )

    def model_flaps(self, flaps=None) -> list[tuple[tuple[float, float], FlapIntegrals]]:
        """The servoflaps of a model of this rotor: each one's span and App. A.1 integrals.

        Parameters
        ----------
        flaps : list of (float, float), optional
            Servoflap spans r/R overriding the rotor file's (the file's effectiveness values
            kept, :meth:`RotorProperties.with_servoflaps` checks the spans).

        Returns
        -------
        list of ((float, float), FlapIntegrals)

        Raises
        ------
        RotorInputError
            If there is no servoflap, or a span is invalid.
        """
        props = self.props
        if flaps is not None:
            props = props.with_servoflaps([tuple(map(float, f)) for f in flaps])
        if not props.servoflaps:
            raise RotorInputError(f"{props.name}: the model needs at least one servoflap")
        return [(f.span, self.flap(f.span, f.lift, f.moment)) for f in props.servoflaps]


def rotor_structure(
    rotor: RotorStructure | RotorProperties | str | Path, *, n_modes: int = 9, n_elements: int = 40
) -> RotorStructure:
    """Blade modes (Sec. 2.3) and the rotor integrals (App. A.1-A.2) of a rotor.

    The one conversion "rotor name, file, properties or structure -> structure" of the package:
    a :class:`RotorStructure` is returned as it is.

    Parameters
    ----------
    rotor : RotorStructure, RotorProperties, str or pathlib.Path
        The rotor: a built-in rotor name / rotor file path (:func:`load_rotor`), its
        properties, or an already computed structure (returned unchanged).
    n_modes : int, optional
        Number of blade modes kept (ignored for a :class:`RotorStructure`).
    n_elements : int, optional
        Minimum number of finite elements of the blade (ignored for a
        :class:`RotorStructure`).

    Returns
    -------
    RotorStructure
        Reusable for every flight condition and flap set (:func:`build_model`).

    Raises
    ------
    RotorInputError
        If ``rotor`` is none of these.
    """
    if isinstance(rotor, RotorStructure):
        return rotor
    props = load_rotor(rotor) if isinstance(rotor, str | Path) else rotor
    if not isinstance(props, RotorProperties):
        raise RotorInputError(
            f"rotor must be a RotorStructure, a RotorProperties, a built-in rotor name or a "
            f"rotor file path; got {type(rotor).__name__} {rotor!r}"
        )
    blade = nondimensional(props)
    modes = blade_modes(blade, n_modes=n_modes, n_elements=n_elements)
    return structure_from_modes(props, blade, modes)


def flight_condition(flight) -> FlightCondition:
    """A flight condition from a :class:`FlightCondition`, an advance ratio or ``None`` (hover).

    Parameters
    ----------
    flight : FlightCondition, float or None
        The flight condition, or an advance ratio mu (edgewise flight), or ``None`` for hover.

    Returns
    -------
    FlightCondition

    Raises
    ------
    RotorInputError
        For any other value.
    """
    if flight is None:
        return FlightCondition()
    if isinstance(flight, FlightCondition):
        return flight
    if isinstance(flight, int | float):
        return FlightCondition(float(flight))
    raise RotorInputError("flight must be a FlightCondition or an advance ratio mu")


def structure_from_modes(
    props: RotorProperties, blade: NondimensionalBlade, modes: BladeModes
) -> RotorStructure:
    """The rotor integrals (App. A.1-A.2) on precomputed blade modes.

    Lets a caller that changes only aerodynamic properties (the tip loss B, the root cutout)
    reuse the modes, which depend on the nondimensional blade alone.

    Parameters
    ----------
    props : RotorProperties
        The rotor; its tip loss, root cutout, chord, Lock number and solidity set the
        integrals.
    blade : NondimensionalBlade
        ``nondimensional(props)``.
    modes : BladeModes
        Modes of that nondimensional blade (the caller guarantees they belong to it).

    Returns
    -------
    RotorStructure
    """
    lock = props.lock_number
    sigma_a = props.solidity * props.lift_slope
    aero = aero_integrals(
        modes,
        root_cutout=props.root_cutout,
        tip_loss=props.tip_loss,
        lock=lock,
        sigma_a=sigma_a,
        chord=props.chord,
    )
    structural = structural_integrals(
        modes,
        mass_table=(blade.r, blade.mass),
        xcg_table=(blade.r, blade.xcg),
        lock=lock,
        sigma_a=sigma_a,
    )
    return RotorStructure(props, blade, modes, aero, structural, lock, sigma_a)


@dataclass(frozen=True)
class RotorModel:
    """The closed-inflow-loop LTI rotor (Eqs. 2.88-2.89) and its named signals.

    ``A, B, C, D`` are in the thesis's units (radians; root-pitch *acceleration* input), in
    psi time (psi = Omega t), fixed-frame MBC states (see the module docstring).

    Parameters
    ----------
    structure : RotorStructure
        The flight-independent part (modes, integrals).
    flight : FlightCondition
        The flight condition the model was built for.
    inflow : InflowState
        Trim inflow at that condition.
    flaps : tuple of (float, float)
        Servoflap spans (inner, outer) r/R, in input order.
    inflow_model : str
        ``"dynamic"``, ``"quasi-static"`` or ``"off"`` (:data:`INFLOW_OPTIONS`).
    A : numpy.ndarray, shape (n_x, n_x)
        State matrix (per rev).
    B : numpy.ndarray, shape (n_x, 3 + 3 n_flaps)
        Input matrix for [theta_ddot_0, theta_ddot_c, theta_ddot_s] (rad per rev^2) and the
        servoflap angles (rad).
    C : numpy.ndarray, shape (4, n_x)
        Output matrix of [C_T, C_M, C_L, C_T/sigma].
    D : numpy.ndarray, shape (4, 3 + 3 n_flaps)
        Feedthrough matrix.
    state_names : tuple of str
        One name per state (``a1_0``, ..., ``lambda_0``, ..., ``theta_0``, ``theta_0_dot``, ...).
    input_names : tuple of str
        ``theta_ddot_0, theta_ddot_c, theta_ddot_s`` then ``eta_0, eta_c, eta_s`` per flap
        (``eta1_0, ...`` with several flaps).
    output_names : tuple of str, optional
        :data:`OUTPUTS`, ``("CT", "CM", "CL", "CT_sigma")``.
    aerodynamics : Aerodynamics, optional
        The aerodynamic options the model was built with (those of ``structure``).
    parts : dict, optional
        Pieces kept beside the model: ``"C_aero"``, ``"D_aero"`` (aerodynamic hub loads
        driving the inflow) and ``"B_alpha"``, ``"D_alpha"`` (the uniform angle-of-attack
        disturbance input alpha_0, alpha_c, alpha_s, rad).
    """

    structure: RotorStructure
    flight: FlightCondition
    inflow: InflowState
    flaps: tuple[tuple[float, float], ...]
    inflow_model: str
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...] = OUTPUTS
    aerodynamics: Aerodynamics = field(default_factory=Aerodynamics)
    parts: dict = field(default_factory=dict, repr=False)

    # -- signal bookkeeping -----------------------------------------------------------------
    @property
    def sigma(self) -> float:
        return self.structure.props.solidity

    @property
    def n_flaps(self) -> int:
        return len(self.flaps)

    @property
    def angle_input_names(self) -> tuple[str, ...]:
        """Angle inputs [deg] of :meth:`frequency_response` (``theta_0, theta_c, eta_0, ...``)."""
        return ("theta_0", "theta_c", "theta_s") + self.input_names[3:]

    def _input_index(self, name: str) -> int:
        names = self.angle_input_names
        if name not in names:
            raise RotorInputError(f"unknown input {name!r}; available: {', '.join(names)}")
        return names.index(name)

    def _output_index(self, name: str) -> int:
        if name not in self.output_names:
            raise RotorInputError(
                f"unknown output {name!r}; available: {', '.join(self.output_names)}"
            )
        return self.output_names.index(name)

    # -- angle-input form -------------------------------------------------------------------
    def angle_form(self):
        """(A_rr, (B0, B1, B2), C_r, (D0, D1, D2)) with inputs [theta (3), eta (3 per flap)] in
        rad: G(s) = C_r (sI - A_rr)^-1 (B0 + s B1 + s^2 B2) + D0 + s D1 + s^2 D2, the exact
        root-pitch *angle* response s^2 G_theta_ddot of Eq. 3.1 (a_0 = theta_r is an input)."""
        nr = self.A.shape[0] - 6
        r = slice(0, nr)
        a0 = slice(nr, nr + 3)
        a0d = slice(nr + 3, nr + 6)
        A, B, C, D = self.A, self.B, self.C, self.D
        n_eta = B.shape[1] - 3
        zeros_b = np.zeros((nr, n_eta))
        zeros_d = np.zeros((C.shape[0], n_eta))
        # the unsteady flap's rate and acceleration terms (parts; zero for the thesis's model)
        p = self.parts
        B1e = p["B1_eta"][r] if "B1_eta" in p else zeros_b
        B2e = p["B2_eta"][r] if "B2_eta" in p else zeros_b
        D1e = p.get("D1_eta", zeros_d)
        D2e = p.get("D2_eta", zeros_d)
        B0 = np.hstack([A[r, a0], B[r, 3:]])
        B1 = np.hstack([A[r, a0d], B1e])
        B2 = np.hstack([B[r, :3], B2e])
        D0 = np.hstack([C[:, a0], D[:, 3:]])
        D1 = np.hstack([C[:, a0d], D1e])
        D2 = np.hstack([D[:, :3], D2e])
        return A[r, r], (B0, B1, B2), C[:, r], (D0, D1, D2)

    def frequency_response(
        self, omega_per_rev, *, per_degree: bool = True, method: str = "auto"
    ) -> np.ndarray:
        """Complex response of [C_T, C_M, C_L, C_T/sigma] to the angle inputs.

        The thesis's quantities and layout (coefficients per degree, an array indexed
        frequency, output, input); the plants of :mod:`hhc.core.plant` give the same loads in
        python-control's conventions (g per degree, ``control.FrequencyResponseData``).

        The inputs are :attr:`angle_input_names` (root pitch theta_0, theta_c, theta_s and the
        servoflap angles, fixed-frame MBC); the root-pitch angle response is exact (Eq. 3.1).

        Parameters
        ----------
        omega_per_rev : array_like
            Normalized frequencies omega/Omega (per rev), >= 0.
        per_degree : bool, optional
            True: response per degree of input; False: per radian.
        method : str, optional
            Evaluation method of :func:`hhc.models.freqresp.frequency_response`
            (``"auto"``, ``"modal"`` or ``"solve"``).

        Returns
        -------
        numpy.ndarray, complex, shape (len(omega), 4, n_inputs)
            Hub-load coefficients per degree (or radian) of input.

        Raises
        ------
        RotorInputError
            If a frequency is negative or not finite.
        """
        w = check_array(omega_per_rev, "omega_per_rev", error=RotorInputError)
        if np.any(w < 0):
            raise RotorInputError("omega_per_rev must be >= 0 (normalized frequency omega/Omega)")
        A, Bs, C, Ds = self.angle_form()
        G = _freqresp(A, Bs, C, Ds, 1j * np.atleast_1d(w), method=method)
        return G * DEG if per_degree else G

    def thesis_frequency_response(self, omega_per_rev) -> np.ndarray:
        """Response (F, 4, n_inputs) of the thesis-form system (A, B, C, D).

        Inputs are root-pitch *acceleration* [rad/rev^2] and servoflap [rad]; computed through
        the angle form (G_theta_ddot = G_theta / s^2, Eq. 3.1), which avoids the defective
        double integrator of the root-pitch states.  Equals
        ``control.frequency_response(self.state_space())``.

        Parameters
        ----------
        omega_per_rev : array_like, shape (F,)
            Normalized frequencies omega/Omega (per rev), > 0.

        Returns
        -------
        numpy.ndarray, complex, shape (F, 4, n_inputs)

        Raises
        ------
        RotorInputError
            If a frequency is not positive (double integrator at omega = 0).
        """
        w = check_array(omega_per_rev, "omega_per_rev", error=RotorInputError)
        if np.any(w <= 0):
            raise RotorInputError(
                "omega_per_rev must be > 0 (the acceleration input has a "
                "double integrator at omega = 0)"
            )
        G = self.frequency_response(w, per_degree=False)
        G[:, :, :3] /= ((1j * w) ** 2)[:, None, None]
        return G

    def transfer(self, output: str, input: str, omega_per_rev) -> np.ndarray:
        """One channel of :meth:`frequency_response`, e.g. ``transfer('CT_sigma', 'eta_0', w)``.

        Parameters
        ----------
        output : str
            Output name, one of :attr:`output_names`.
        input : str
            Angle input name, one of :attr:`angle_input_names`.
        omega_per_rev : array_like
            Normalized frequencies omega/Omega (per rev), >= 0.

        Returns
        -------
        numpy.ndarray, complex, shape (len(omega),)
            Response per degree of input.

        Raises
        ------
        RotorInputError
            If the output or input name is unknown.
        """
        G = self.frequency_response(omega_per_rev)
        return G[:, self._output_index(output), self._input_index(input)]

    def G_theta(self, omega_per_rev) -> np.ndarray:
        """Thesis G_theta_r0(j omega) = (C_T/sigma)/theta_r0 per degree (Eq. 3.1).

        Parameters
        ----------
        omega_per_rev : array_like
            Normalized frequencies omega/Omega (per rev), >= 0.

        Returns
        -------
        numpy.ndarray, complex
            (C_T/sigma) per degree of collective root pitch theta_0.
        """
        return self.transfer("CT_sigma", "theta_0", omega_per_rev)

    def G_eta(self, omega_per_rev, flap: int = 1) -> np.ndarray:
        """Thesis G_eta0(j omega) = (C_T/sigma)/eta_0 per degree, for servoflap ``flap``.

        Parameters
        ----------
        omega_per_rev : array_like
            Normalized frequencies omega/Omega (per rev), >= 0.
        flap : int, optional
            Servoflap number, 1..n_flaps (model input order).

        Returns
        -------
        numpy.ndarray, complex
            (C_T/sigma) per degree of collective servoflap angle.

        Raises
        ------
        RotorInputError
            If ``flap`` is outside 1..n_flaps.
        """
        if not 1 <= flap <= self.n_flaps:
            raise RotorInputError(f"flap = {flap} outside 1..{self.n_flaps}")
        return self.transfer("CT_sigma", self.angle_input_names[3 * flap], omega_per_rev)

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the closed-inflow-loop A in the fixed frame [per rev], excluding the
        root-pitch double integrator."""
        A, *_ = self.angle_form()
        return np.linalg.eigvals(A)

    # -- python-control objects ---------------------------------------------------------------
    def state_space(self):
        """The thesis-form ``control.StateSpace`` (inputs: root-pitch acceleration, rad/rev^2,
        and servoflap angles, rad; time in rotor revolutions x 2 pi, i.e. psi).

        Raises
        ------
        ModelError
            For the unsteady model, whose flap rate and acceleration terms the thesis form
            (flap angle inputs) cannot hold: use :meth:`angle_form` or a plant.
        """
        if "B1_eta" in self.parts:
            raise ModelError(
                "the unsteady model's servoflap rate and acceleration terms are not in the "
                "thesis form (A, B, C, D); use angle_form(), frequency_response() or a plant "
                "(make_plant), whose actuators supply the flap rate"
            )
        import control

        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            inputs=list(self.input_names),
            outputs=list(self.output_names),
            states=list(self.state_names),
            name="rotor",
        )

    def summary(self) -> dict:
        out = {
            "rotor": self.structure.props.summary(),
            "flight": self.inflow.as_dict(),
            "flaps": [list(f) for f in self.flaps],
            "n_states": int(self.A.shape[0]),
            "inflow_model": self.inflow_model,
        }
        if not self.aerodynamics.is_default:
            out["aerodynamics"] = self.aerodynamics.as_dict()
        return out


def _state_names(nm: int, inflow: bool) -> tuple[str, ...]:
    names = [f"a{k + 1}_{b}" for b in MBC for k in range(nm)]
    names += [f"a{k + 1}_{b}_dot" for b in MBC for k in range(nm)]
    if inflow:
        names += [f"lambda_{b}" for b in MBC]
    names += [f"theta_{b}" for b in MBC] + [f"theta_{b}_dot" for b in MBC]
    return tuple(names)


def _input_names(n_flaps: int) -> tuple[str, ...]:
    names = [f"theta_ddot_{b}" for b in MBC]
    for k in range(n_flaps):
        tag = "eta" if n_flaps == 1 else f"eta{k + 1}"
        names += [f"{tag}_{b}" for b in MBC]
    return tuple(names)


#: the flap-independent terms of build_model per rotor structure and advance ratio
_BLADE_TERMS = ObjectMemo(16)


def _blade_terms(st: RotorStructure, mu: float, e: float) -> tuple:
    """The terms of :func:`build_model` that do not depend on the servoflaps (the blade's
    structural, aerodynamic and hub-load matrices and the second block row of Eq. 2.81): every
    flap span of one rotor and flight condition shares them, and build_model only reads them."""
    aero = st.aerodynamics
    # the unsteady section's blade terms beyond the thesis (docs/unsteady-aerodynamics.md)
    nc = st.noncirculatory if aero.unsteady else None
    M_LL, M_L0, si = st.modes.M_LL, st.modes.M_L0, st.structural
    if nc is not None:  # apparent mass: added section mass at mid-chord (Theodorsen)
        M_LL, M_L0 = M_LL + nc.M_LL, M_L0 + nc.M_L0
        si = StructuralIntegrals(si.m_a + nc.m_a, si.m_theta_r + nc.m_theta_r)
    # Eq. 2.21 structural terms (A.3)
    D_dd, D_d, D_a = mbc.delta_matrices(M_LL, st.modes.K_LL)
    P_dd, P_d, P_a = mbc.psi_matrices(M_L0, st.modes.K_L0)
    # Eq. 2.54 aerodynamic forcing (A.4)
    Lm = mbc.lift_matrices(st.aero, mu)
    Mm = mbc.moment_matrices(st.aero, mu)
    if nc is not None:  # pitch-rate lift u_T theta_dot: the rate pattern of Eqs. 2.48, 2.53
        a_stiff, a_damp = mbc.rate_pattern(nc.X_a, mu)
        r_stiff, r_damp = mbc.rate_pattern(nc.X_r, mu)
        Lm = dict(Lm, L_a=Lm["L_a"] + a_stiff, L_a_dot=Lm["L_a_dot"] + a_damp)
        Mm = dict(
            Mm, M_theta_r=Mm["M_theta_r"] + r_stiff, M_theta_r_dot=Mm["M_theta_r_dot"] + r_damp
        )
    # Eqs. 2.74-2.75 hub loads (A.5, A.6)
    G = mbc.gamma_matrices(st.aero, mu, e)
    Ph = mbc.phi_matrices(si, e)

    # Eq. 2.81: second block row, premultiplied by Delta_a_ddot^-1 (block diagonal M_LL)
    Dinv = np.linalg.inv(D_dd)
    a21 = Dinv @ (Lm["L_a"] + Mm["M_a"] - D_a)
    a22 = Dinv @ (Lm["L_a_dot"] + Mm["M_a_dot"] - D_d)
    a23 = Dinv @ Lm["L_lambda"]
    a24 = Dinv @ (Lm["L_theta_r"] + Mm["M_theta_r"] - P_a)
    a25 = Dinv @ (Mm["M_theta_r_dot"] - P_d)
    b_th = -Dinv @ P_dd
    out = (nc, M_LL, si, Lm, G, Ph, Dinv, a21, a22, a23, a24, a25, b_th)
    for x in (Dinv, a21, a22, a23, a24, a25, b_th):  # its own arrays (not the structure's)
        x.flags.writeable = False
    return out


def build_model(
    rotor: RotorProperties | RotorStructure | str,
    flight: FlightCondition | float | None = None,
    *,
    flaps=None,
    inflow: str = "dynamic",
    aerodynamics: Aerodynamics | None = None,
    n_modes: int = 9,
    n_elements: int = 40,
) -> RotorModel:
    """Assemble the LTI rotor model (thesis Eqs. 2.76-2.89).

    With the default (the thesis's) aerodynamic options this is the thesis's model; the
    ``[aerodynamics]`` options of issue 22 (``docs/unsteady-aerodynamics.md``) change it:
    ``inflow_forcing = "disk-moments"`` drives the inflow with the disk moments
    (:mod:`hhc.models.inflow_forcing`), ``model = "unsteady"`` adds the finite-state lift
    deficiency's lag states (:func:`hhc.models.unsteady_rotor.with_lift_deficiency`).

    Parameters
    ----------
    rotor : str, RotorProperties or RotorStructure
        Rotor name or file path, a :class:`RotorProperties` or a precomputed
        :class:`RotorStructure` (reuse the structure across flight conditions and flap spans:
        it holds the modes).
    flight : FlightCondition or float, optional
        Flight condition, or an advance ratio mu (default hover, :func:`flight_condition`).
    flaps : list of (float, float), optional
        (inner, outer) r/R spans overriding the rotor file's servoflaps (the file's first flap
        supplies n-bar and p-bar); ``None`` keeps the file's flaps.
    inflow : str, optional
        ``"dynamic"`` (Pitt-Peters, Eq. 2.57), ``"quasi-static"`` (lambda = L y_aero, the
        inflow time constants set to zero) or ``"off"`` (no inflow perturbation; the thesis's
        ``inflag = 0``).
    aerodynamics : Aerodynamics, optional
        Aerodynamic options (default: the rotor's ``[aerodynamics]``, those of
        ``rotor.props``); the model's structure carries them.
    n_modes : int, optional
        Number of blade modes (ignored when ``rotor`` is a :class:`RotorStructure`).
    n_elements : int, optional
        Minimum number of finite elements (ignored when ``rotor`` is a
        :class:`RotorStructure`).

    Returns
    -------
    RotorModel

    Raises
    ------
    RotorInputError
        If an argument is invalid, the rotor has no servoflap, or the aerodynamic options
        are not available with this inflow model.
    ModelError
        If the state-space matrices are not finite.
    """
    flight = flight_condition(flight)
    if inflow not in INFLOW_OPTIONS:
        raise RotorInputError(f"inflow = {inflow!r}; allowed: {', '.join(INFLOW_OPTIONS)}")
    st = rotor_structure(rotor, n_modes=n_modes, n_elements=n_elements).with_aerodynamics(
        aerodynamics
    )
    aero = st.aerodynamics
    if aero.unsteady and inflow == "quasi-static":
        raise RotorInputError(
            "[aerodynamics] model = 'unsteady' needs inflow 'dynamic' or 'off' (the lag states "
            "cannot be closed with a quasi-static inflow); got inflow = 'quasi-static'"
        )
    props = st.props
    flap_spans, flap_int = zip(*st.model_flaps(flaps), strict=True)
    ct_sigma = props.ct_sigma if flight.ct_sigma is None else flight.ct_sigma
    state = trim_inflow(flight, props.solidity * ct_sigma)
    mu, e = flight.mu, props.hinge_offset
    nm = st.n_modes

    # the blade's terms (structural, aerodynamic, hub loads; Eqs. 2.21, 2.54, 2.74-2.75, 2.81),
    # the same for every flap span: computed once per rotor structure and advance ratio
    nc, M_LL, si, Lm, G, Ph, Dinv, a21, a22, a23, a24, a25, b_th = _BLADE_TERMS.get(
        st, float(mu), lambda: _blade_terms(st, mu, e)
    )
    L_eta = np.hstack([sum(mbc.flap_force_matrices(fi, mu)) for fi in flap_int])
    G_eta = np.hstack([mbc.gamma_eta(fi, mu, e) for fi in flap_int])
    # the servoflaps, then a uniform angle-of-attack perturbation alpha (3 MBC components,
    # rad) used as the airload disturbance input: lift like a rigid pitch angle, no inertia
    b_eta = np.hstack([Dinv @ L_eta, Dinv @ Lm["L_theta_r"]])
    n = 3 * nm
    n_eta = b_eta.shape[1] - 3
    nx = 2 * n + 9
    A = np.zeros((nx, nx))
    B = np.zeros((nx, 3 + n_eta + 3))
    ia, iad, il, i0, i0d = (
        slice(0, n),
        slice(n, 2 * n),
        slice(2 * n, 2 * n + 3),
        slice(2 * n + 3, 2 * n + 6),
        slice(2 * n + 6, 2 * n + 9),
    )
    A[ia, iad] = np.eye(n)
    A[iad, ia], A[iad, iad], A[iad, il], A[iad, i0], A[iad, i0d] = a21, a22, a23, a24, a25
    A[i0, i0d] = np.eye(3)
    B[iad, :3], B[iad, 3:] = b_th, b_eta
    B[i0d, :3] = np.eye(3)
    # the unsteady flap: its rate and acceleration are inputs of the angle form (B1, B2)
    fl = None
    if nc is not None:
        same = tuple(f.span for f in props.servoflaps) == tuple(flap_spans)
        flap_props = props.servoflaps if same else props.with_servoflaps(flap_spans).servoflaps
        fl = flap_unsteady_terms(st, flap_props, mu, e, aero.inflow_forcing == "disk-moments")
        cols = slice(3, 3 + n_eta)
        B[iad, cols] += Dinv @ fl["F0"]
        B1e, B2e = np.zeros((nx, n_eta)), np.zeros((nx, n_eta))
        B1e[iad], B2e[iad] = Dinv @ fl["F1"], Dinv @ fl["F2"]
    # Eqs. 2.84-2.85 aerodynamic loads driving the inflow; Eqs. 2.86-2.87 total loads
    C_aero = np.zeros((3, nx))
    C_aero[:, ia], C_aero[:, iad] = G["Gamma_a"], G["Gamma_a_dot"]
    C_aero[:, il], C_aero[:, i0] = G["Gamma_lambda"], G["Gamma_theta_r"]
    G_eta = np.hstack([G_eta, G["Gamma_theta_r"]])
    D_aero = np.hstack([np.zeros((3, 3)), G_eta])
    if aero.inflow_forcing == "disk-moments":
        # the inflow driven by the disk's aerodynamic moments (inflow_forcing module); the
        # hub-load outputs C and D keep the hub reactions
        C_aero, D_aero = disk_forcing_rows(st, flap_spans, mu, e, nx)
    rate_out = np.zeros((3, nx))  # hub loads of the pitch-rate lift (total outputs)
    if nc is not None:
        # the circulatory pitch-rate lift forces the inflow (hub reactions or disk moments);
        # the non-circulatory loads shed no vorticity into the wake and do not
        disk = aero.inflow_forcing == "disk-moments"
        for X, circulatory in ((nc.J_circ, True), (nc.J_nc, False)):
            hub = rate_hub_loads(X, mu, e, n, nx)
            rate_out += hub
            if circulatory:
                C_aero = C_aero + (rate_hub_loads(X, mu, e, n, nx, disk=True) if disk else hub)
    Pdd = Ph["Phi_a_ddot"]
    C = np.zeros((3, nx))
    C[:, ia] = G["Gamma_a"] + Ph["Phi_a"] + Pdd @ a21
    C[:, iad] = G["Gamma_a_dot"] + Ph["Phi_a_dot"] + Pdd @ a22
    C[:, il] = G["Gamma_lambda"] + Pdd @ a23
    C[:, i0] = G["Gamma_theta_r"] + Ph["Phi_theta_r"] + Pdd @ a24
    C[:, i0d] = Ph["Phi_theta_r_dot"] + Pdd @ a25
    C += rate_out
    D = np.hstack([Ph["Phi_theta_r_ddot"] + Pdd @ b_th, G_eta + Pdd @ b_eta])
    if fl is not None:
        D[:, cols] += fl["H0"] + Pdd @ Dinv @ fl["F0"]
        D1e = fl["H1"] + Pdd @ B1e[iad]
        D2e = fl["H2"] + Pdd @ B2e[iad]
        D_aero[:, cols] += fl["A0"]

    # Eqs. 2.57, 2.83, 2.88: close the inflow loop
    M_in, L_in = pitt_peters_matrices(state)
    keep = np.ones(nx, dtype=bool)
    if inflow == "dynamic":
        Minv = np.linalg.inv(M_in)
        A[il, il] = -Minv @ np.linalg.inv(L_in)
        A[il, :] += Minv @ C_aero
        B[il, :] += Minv @ D_aero
        if fl is not None:
            B1e[il] += Minv @ fl["A1"]
    elif inflow == "quasi-static":
        # lambda = L (C_aero x + D_aero u) solved algebraically, substituted everywhere
        Gl = C_aero[:, il]
        S = np.linalg.solve(np.eye(3) - L_in @ Gl, L_in)
        Cx = C_aero.copy()
        Cx[:, il] = 0.0
        lam_x, lam_u = S @ Cx, S @ D_aero
        A += A[:, il] @ lam_x
        B += A[:, il] @ lam_u
        C_new = C + C[:, il] @ lam_x
        D = D + C[:, il] @ lam_u
        C = C_new
        keep[il] = False
    else:
        keep[il] = False
    A, B, C = A[np.ix_(keep, keep)], B[keep], C[:, keep]
    C = np.vstack([C, C[0:1] / props.solidity])
    D = np.vstack([D, D[0:1] / props.solidity])
    B, B_alpha = B[:, :-3], B[:, -3:]
    D, D_alpha = D[:, :-3], D[:, -3:]
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(C))):
        raise ModelError("state-space matrices contain non-finite entries")
    extra = {}
    if fl is not None:
        extra = {
            "B1_eta": B1e[keep],
            "B2_eta": B2e[keep],
            "D1_eta": np.vstack([D1e, D1e[0:1] / props.solidity]),
            "D2_eta": np.vstack([D2e, D2e[0:1] / props.solidity]),
        }
    names = _state_names(nm, inflow == "dynamic")
    model = RotorModel(
        structure=st,
        flight=flight,
        inflow=state,
        flaps=tuple(flap_spans),
        inflow_model=inflow,
        A=A,
        B=B,
        C=C,
        D=D,
        state_names=names,
        input_names=_input_names(len(flap_spans)),
        aerodynamics=aero,
        parts={
            "C_aero": C_aero[:, keep],
            "D_aero": D_aero,
            "B_alpha": B_alpha,
            "D_alpha": D_alpha,
            **extra,
        },
    )
    if nc is not None and aero.lift_deficiency:
        model = with_lift_deficiency(
            model,
            deficiency=DEFICIENCIES[aero.deficiency],
            inflow_forcing=aero.inflow_forcing,
            pitch_rate=nc.pitch_rate,
            flap_rate=fl["q_rate"] if fl is not None else None,
            mass=M_LL,
            structural=si,
        )
    return model

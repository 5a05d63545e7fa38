"""The controller, identifier and allocator interfaces, as abstract classes.

:func:`hhc.core.simulation.simulate` drives two kinds of controller:

* :class:`HarmonicController` (``kind = "harmonic"``) acts once per revolution on the N/rev
  harmonics: ``initial_command()`` is the command applied from revolution 0 and
  ``update(rev, z)`` is called at the end of revolution ``rev`` with its measured N/rev hub-load
  harmonic vector ``z`` (g units, ``[CT_Nc, CT_Ns, CM_Nc, ...]``) and returns the command for the
  next revolution (the interleaved N/rev command harmonics in degrees over the plant inputs,
  ``docs/conventions.md``).
* :class:`SampledController` (``kind = "sampled"``) is a discrete LTI system driven by the output
  samples: ``discrete(dt_psi)`` returns ``(Ak, Bk, Ck, Dk)`` from the sampled hub loads in g units
  to the commands in degrees, for the sample interval ``dt_psi`` [rad of azimuth].

Both keep ``events``, a list of ``{"rev", "kind", "detail"}`` records the run reports, and
``reset()`` returns them to their initial state before every simulation.  A user's controller
derives from one of them; a class that lacks a method cannot be instantiated (Python names the
missing method), and :func:`~hhc.core.simulation.simulate` checks the interface of duck-typed
objects too.

User controllers in scenario files
----------------------------------
A subclass runs from a scenario file or the command line when the scenario names it,
``[controller] name = "package.module:Class"`` (:mod:`hhc.controllers.registry`).  It declares
the ``[controller]`` keys it accepts in the class attribute :attr:`~HarmonicController.options`
(a tuple of :class:`hhc.options.Option`: kind, range, default, unit, doc), which the scenario
reader validates (unknown keys and values out of range are errors naming the file and key),
and builds itself in :meth:`~HarmonicController.from_context` from the design plant (a
:class:`hhc.controllers.registry.BuildContext`: plant, its discretization, the sampled-data
T-matrix, the seed) and the validated options.  ``examples/user_controller.py`` is one.

:class:`Identifier` (an online T-matrix estimate) and :class:`Allocator` (a constrained HHC
increment) are the parts :class:`hhc.controllers.tmatrix.TMatrixController` is built from.
"""

from __future__ import annotations

import abc
from typing import Any, ClassVar, Self

import numpy as np
from numpy.typing import ArrayLike

from hhc._validation import FloatArray, check_array
from hhc.errors import InputError
from hhc.options import Option

__all__ = [
    "Allocator",
    "HarmonicController",
    "Identifier",
    "OpenLoopInput",
    "SampledController",
]


def check_sign(sign: object) -> int:
    """The feedback convention of a compensator returned as (or given as) a python-control
    system: ``-1`` for ``u = -K y`` (python-control's ``feedback`` default), ``+1`` for
    ``u = +K y``; anything else is an :class:`~hhc.errors.InputError`."""
    if isinstance(sign, bool) or sign not in (-1, 1):
        raise InputError(
            f"sign = {sign!r}; allowed: -1 (u = -K y, control.feedback's default) or +1 (u = +K y)"
        )
    return -1 if sign == -1 else 1


class _Controller(abc.ABC):
    """What both kinds of controller share: ``events``, the scenario keys and the build."""

    events: list[dict[str, Any]]
    #: the ``[controller]`` keys a scenario may set for this class (module docstring)
    options: ClassVar[tuple[Option, ...]] = ()

    @classmethod
    def from_context(cls, context: Any, options: dict[str, Any]) -> Self:
        """Build the controller for a scenario (``[controller] name = "module:Class"``).

        The default is ``cls(**options)``; override it to design on the plant.

        Parameters
        ----------
        context : hhc.controllers.registry.BuildContext
            The design plant: ``plant``, ``discrete`` (its discretization at the simulation's
            steps per revolution), ``T`` (its sampled-data N/rev T-matrix, g per degree),
            ``seed`` and ``source``; ``context.error(message)`` makes the error to raise.
        options : dict
            The validated :attr:`options` (every key, defaults filled in).

        Returns
        -------
        HarmonicController or SampledController
            An instance of ``cls``.
        """
        return cls(**options)


class HarmonicController(_Controller):
    """A controller that updates once per revolution on the N/rev harmonics.

    Attributes
    ----------
    kind : str
        ``"harmonic"``.
    events : list of dict
        ``{"rev", "kind", "detail"}`` records (held commands, solver status, ...).
    """

    kind: ClassVar[str] = "harmonic"

    @abc.abstractmethod
    def reset(self) -> None:
        """Return to the initial state and clear :attr:`events` (called before every run)."""

    @abc.abstractmethod
    def initial_command(self) -> FloatArray:
        """The command harmonic vector [deg] applied from revolution 0, shape (2m,)."""

    @abc.abstractmethod
    def update(self, rev: int, z: FloatArray) -> FloatArray:
        """Process the measurement of revolution ``rev``; return the command for ``rev + 1``.

        Parameters
        ----------
        rev : int
            0-based revolution index (increasing between resets).
        z : numpy.ndarray, shape (2p,)
            Measured N/rev hub-load harmonic vector of that revolution [g].

        Returns
        -------
        numpy.ndarray, shape (2m,)
            Command harmonic vector [deg].
        """


class SampledController(_Controller):
    """A discrete LTI controller driven by every output sample.

    Attributes
    ----------
    kind : str
        ``"sampled"``.
    events : list of dict
        ``{"rev", "kind", "detail"}`` records.
    """

    kind: ClassVar[str] = "sampled"

    @abc.abstractmethod
    def reset(self) -> None:
        """Clear :attr:`events` (the controller state starts at zero in every run)."""

    @abc.abstractmethod
    def discrete(self, dt_psi: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """The controller discretized for samples every ``dt_psi`` rad of azimuth.

        Parameters
        ----------
        dt_psi : float
            Sample interval [rad of azimuth].

        Returns
        -------
        Ak, Bk, Ck, Dk : numpy.ndarray
            ``xi+ = Ak xi + Bk y``, ``u = Ck xi + Dk y`` with ``y`` the hub-load samples [g] and
            ``u`` the commands [deg].
        """


class Identifier(abc.ABC):
    """An online estimate of the T-matrix (``z = z0 + T u``) from measured pairs.

    Attributes
    ----------
    n_outputs, n_inputs : int
        Sizes 2p and 2m of ``z`` and ``u``.
    """

    n_outputs: int
    n_inputs: int

    @property
    @abc.abstractmethod
    def T(self) -> FloatArray:
        """The current estimate, shape (n_outputs, n_inputs)."""

    @abc.abstractmethod
    def update(self, u: ArrayLike, z: ArrayLike) -> None:
        """Incorporate one measured pair: command ``u`` [deg] and response ``z`` [g].

        Parameters
        ----------
        u : array_like, shape (n_inputs,)
            Command applied while ``z`` was measured.
        z : array_like, shape (n_outputs,)
            Measured harmonic vector.
        """

    @abc.abstractmethod
    def reset(self, initial_T: ArrayLike | None = None) -> None:
        """Forget all data, optionally starting again from ``initial_T``.

        Parameters
        ----------
        initial_T : array_like, optional
            New initial estimate (kept for later resets).
        """


class Allocator(abc.ABC):
    """A (constrained) choice of the HHC increment (:class:`~hhc.controllers.TMatrixController`)."""

    @abc.abstractmethod
    def solve(
        self, z_meas: FloatArray, u_curr: FloatArray, T: FloatArray
    ) -> tuple[FloatArray, str]:
        """The increment ``du`` for the measurement ``z_meas`` at the command ``u_curr``.

        Parameters
        ----------
        z_meas : numpy.ndarray, shape (2p,)
            Measured harmonic vector [g].
        u_curr : numpy.ndarray, shape (2m,)
            Current command [deg].
        T : numpy.ndarray, shape (2p, 2m)
            The controller's model.

        Returns
        -------
        du : numpy.ndarray, shape (2m,)
            Increment [deg] (zeros unless the status is ``"optimal"``).
        status : str
            ``"optimal"`` or the reason the command should be held.
        """


class OpenLoopInput(HarmonicController):
    """A fixed N/rev harmonic command.

    Parameters
    ----------
    u : array_like, shape (2m,)
        Command harmonic vector [deg], interleaved cos/sin over the plant inputs.
    """

    def __init__(self, u: ArrayLike) -> None:
        self.u = np.array(check_array(u, "open-loop input u", (None,)), dtype=float)
        self.events: list[dict[str, Any]] = []

    def reset(self) -> None:
        """Clear the events (the command is fixed)."""
        self.events = []

    def initial_command(self) -> FloatArray:
        """The fixed command."""
        return self.u.copy()

    def update(self, rev: int, z: FloatArray) -> FloatArray:
        """The fixed command, whatever the measurement.

        Parameters
        ----------
        rev : int
            Revolution index.
        z : numpy.ndarray
            Measured harmonics (ignored).

        Returns
        -------
        numpy.ndarray
        """
        return self.u.copy()

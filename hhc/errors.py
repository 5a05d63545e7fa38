"""The toolbox's exceptions: one base class and a few subclasses, each also the right builtin.

::

    HHCError                         anything the toolbox raises on purpose
    +-- InputError (ValueError)      bad input: a value, a file, an option; CLI exit code 2
    |   +-- RotorInputError          rotor files, flight conditions, model options
    |   +-- ScenarioError            scenario files, study options (compare, sweep), configs
    |   +-- DesignError              a controller cannot be designed as asked for this plant
    |   +-- ResourceLimitError       a run would need more memory than the budget allows
    +-- ModelError (RuntimeError)    a valid input whose model cannot be built; exit code 1
    +-- RunError (RuntimeError)      a run that fails (solver failure, non-finite results); exit 1

Catch :class:`HHCError` for everything, :class:`InputError` (or ``ValueError``) for bad input.
The command line maps them to exit codes in one place (:data:`hhc.cli.EXIT_CODES`).  Messages
name the file, section, key or argument and the allowed values, and say what to do.

This module imports nothing: every layer (models, core, controllers, studies, CLI) uses it.
"""

from __future__ import annotations

__all__ = [
    "CalibrationError",
    "DesignError",
    "HHCError",
    "InputError",
    "ModelError",
    "ResourceLimitError",
    "RotorInputError",
    "RunError",
    "ScenarioError",
]


class HHCError(Exception):
    """Base class of every exception the toolbox raises on purpose."""


class InputError(HHCError, ValueError):
    """Invalid input: an argument, array, option or file content outside what is allowed."""


class RotorInputError(InputError):
    """A rotor description, flight condition or model option is invalid."""


class ScenarioError(InputError):
    """An invalid scenario, study option or configuration file; the message names the file,
    the section and key, and what is allowed."""


class DesignError(InputError):
    """A controller cannot be designed as asked for this plant (for example an LQG that is not
    stabilizable, or whose sampled closed loop is unstable)."""


class ResourceLimitError(InputError):
    """A run, sweep, allocator or mesh would need more memory than the budget allows; the
    message names the size, the limit and how to raise it."""


class ModelError(HHCError, RuntimeError):
    """The model could not be built from valid input (for example a singular mass matrix or an
    unstable plant)."""


class CalibrationError(ModelError):
    """A rotor calibration did not meet its targets (:mod:`hhc.models.calibrate`).

    Parameters
    ----------
    message : str
        What was missed.
    result : hhc.models.calibrate.CalibrationResult, optional
        The best fit and its report.
    """

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.result = result


class RunError(HHCError, RuntimeError):
    """A run failed: a solver error, a result that is not finite, a controller that never
    produced a command."""

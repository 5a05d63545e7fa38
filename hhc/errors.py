"""The toolbox's exceptions: one base class and a few subclasses, each also the right builtin.

::

    HHCError                         anything the toolbox raises on purpose
    +-- InputError (ValueError)      bad input: a value, a file, an option; CLI exit code 2
    |   +-- RotorInputError          rotor files, flight conditions, model options
    |   +-- ScenarioError            scenario files, study options (compare, sweep), configs
    |   +-- DesignError              a controller cannot be designed as asked for this plant
    |   +-- ResourceLimitError       a run would need more memory than the budget allows
    |   +-- InputTypeError (TypeError)          a value of the wrong type ("0.2" for a number)
    |   +-- MissingFileError (FileNotFoundError) an input file that does not exist
    +-- ModelError (RuntimeError)    a valid input whose model cannot be built; exit code 1
    +-- RunError (RuntimeError)      a run that fails (solver failure, non-finite results); exit 1

A wrong type or a missing file of a rotor or scenario is also a :class:`RotorInputError` or
:class:`ScenarioError` (:class:`RotorInputTypeError`, :class:`MissingScenarioFileError`, ...):
:func:`type_error_class` and :func:`missing_file_class` pick the class for a format's error.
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
    "InputTypeError",
    "MissingFileError",
    "MissingRotorFileError",
    "MissingScenarioFileError",
    "ModelError",
    "ResourceLimitError",
    "RotorInputError",
    "RotorInputTypeError",
    "RunError",
    "ScenarioError",
    "ScenarioTypeError",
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


class InputTypeError(InputError, TypeError):
    """An input of the wrong type (a string where a number belongs, a list for a table)."""


class RotorInputTypeError(RotorInputError, InputTypeError):
    """A rotor, flight-condition or model input of the wrong type."""


class ScenarioTypeError(ScenarioError, InputTypeError):
    """A scenario or study option of the wrong type."""


class MissingFileError(InputError, FileNotFoundError):
    """An input file (rotor, scenario, calibration, saved result) that does not exist."""

    def __reduce__(self):
        # rebuilt from the message (ValueError's and OSError's constructors cannot be mixed)
        return (type(self), self.args)


class MissingRotorFileError(RotorInputError, MissingFileError):
    """A rotor file or calibration config that does not exist."""


class MissingScenarioFileError(ScenarioError, MissingFileError):
    """A scenario or configuration file that does not exist."""


_TYPE = {RotorInputError: RotorInputTypeError, ScenarioError: ScenarioTypeError}
_MISSING = {RotorInputError: MissingRotorFileError, ScenarioError: MissingScenarioFileError}


def type_error_class(error: type[InputError]) -> type[InputError]:
    """The wrong-type error of a format whose errors are ``error`` (also a ``TypeError``).

    Parameters
    ----------
    error : type
        An :class:`InputError` subclass.

    Returns
    -------
    type
        ``error`` itself if it is already an :class:`InputTypeError`, else the
        :class:`InputTypeError` subclass of its family.
    """
    if issubclass(error, InputTypeError):
        return error
    return next((_TYPE[c] for c in error.__mro__ if c in _TYPE), InputTypeError)


def missing_file_class(error: type[InputError]) -> type[InputError]:
    """The missing-file error of a format whose errors are ``error`` (also a
    ``FileNotFoundError``).

    Parameters
    ----------
    error : type
        An :class:`InputError` subclass.

    Returns
    -------
    type
    """
    if issubclass(error, MissingFileError):
        return error
    return next((_MISSING[c] for c in error.__mro__ if c in _MISSING), MissingFileError)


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

"""Package namespaces whose public names are imported on first use, and optional dependencies.

``import hhc`` (and every command of the command line, which imports one submodule) must not
pay for the modules it does not use and their dependencies (python-control, cvxpy, matplotlib);
each package ``__init__`` maps its public names to their modules and hands the map to
:func:`lazy_exports`.  An optional dependency (pandas, dask) is imported by
:func:`optional_import` where it is used, with the extra to install if it is missing.
"""

from __future__ import annotations

import importlib

__all__ = ["lazy_exports", "optional_import"]


def lazy_exports(namespace: dict, exports: dict[str, str]):
    """Module-level ``__getattr__`` and ``__dir__`` for a package with lazy public names.

    Parameters
    ----------
    namespace : dict
        The package's ``globals()``; an imported name is stored there, so it is looked up once.
    exports : dict of str to str
        Public name -> the module that defines it.

    Returns
    -------
    (callable, callable)
        ``__getattr__(name)`` (raises ``AttributeError`` for an unknown name, as a module does)
        and ``__dir__()``.
    """
    package = namespace["__name__"]

    def __getattr__(name: str):
        if name in exports:
            value = getattr(importlib.import_module(exports[name]), name)
            namespace[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__():
        return sorted(set(namespace) | set(exports))

    return __getattr__, __dir__


def optional_import(module: str, feature: str, extra: str, *, error: type[Exception] = ImportError):
    """Import an optional dependency, or raise ``error`` naming the extra that installs it.

    Parameters
    ----------
    module : str
        The module, e.g. ``"pandas"`` or ``"dask.distributed"``.
    feature : str
        What needs it, for the message (``"to_pandas()"``).
    extra : str
        The hhc extra that installs it (``pip install 'hhc[<extra>]'``).
    error : type, optional
        Exception class raised (default ``ImportError``).

    Returns
    -------
    module
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise error(
            f"{feature} needs {module.partition('.')[0]}, an optional dependency that is not "
            f"installed: install hhc[{extra}] (pip install 'hhc[{extra}]')"
        ) from exc

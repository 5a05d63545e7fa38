"""Package namespaces whose public names are imported on first use.

``import hhc`` (and every command of the command line, which imports one submodule) must not
pay for the modules it does not use and their dependencies (python-control, cvxpy, matplotlib);
each package ``__init__`` maps its public names to their modules and hands the map to
:func:`lazy_exports`.
"""

from __future__ import annotations

import importlib

__all__ = ["lazy_exports"]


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

"""The export's optional dependencies (the ``export`` extra), imported only when an export runs."""

from __future__ import annotations

import importlib
from types import ModuleType

from pliant.errors import PliantError


class MissingDependencyError(PliantError, ImportError):
    """An optional package an export needs is not installed (the message says which and how to get it)."""


def require(module: str, package: str) -> ModuleType:
    """Import ``module``, or raise :class:`MissingDependencyError` naming the PyPI ``package`` to install."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingDependencyError(
            f"this export needs the Python package {package!r} (module {module!r}), which is not installed: "
            f"pip install 'pliant[export]' (or pip install {package})"
        ) from None

"""Import optional dependencies with a clear error naming the extra to install."""

from __future__ import annotations

import importlib
from typing import Any

from .errors import MissingDependencyError

__all__ = ["require"]


def require(package: str, feature: str, extra: str | None) -> Any:
    """Import an optional dependency.

    Parameters
    ----------
    package : str
        The module to import.
    feature : str
        What needs it, for the message.
    extra : str or None
        The pip extra that installs it (``pyproject.toml``'s optional dependencies),
        None for a core dependency.

    Returns
    -------
    module
        The imported module.

    Raises
    ------
    MissingDependencyError
        The package is not installed (the message says ``pip install 'geoauv[extra]'``).
    """
    try:
        return importlib.import_module(package)
    except ImportError:
        raise MissingDependencyError(package, feature, extra) from None

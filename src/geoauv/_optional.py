"""Import optional dependencies with a clear error naming the extra to install."""

from __future__ import annotations

import importlib
from typing import Any

from .errors import MissingDependencyError

__all__ = ["require"]


def require(package: str, feature: str, extra: str) -> Any:
    """Import ``package`` or raise MissingDependencyError naming the pip extra."""
    try:
        return importlib.import_module(package)
    except ImportError:
        raise MissingDependencyError(package, feature, extra) from None

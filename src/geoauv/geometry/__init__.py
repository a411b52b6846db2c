"""Plain-function SO(3)/SE(3) layer (numpy in, numpy out, vectorised over batch axes).

Conventions: ``docs/conventions.md``. ``exp`` and ``log`` here are the SE(3) maps;
the SO(3) ones are ``exp_so3`` and ``log_so3``.
"""

from __future__ import annotations

from . import pose, rotations, se3, so3
from .pose import *  # noqa: F403 - the names listed in pose.__all__
from .rotations import *  # noqa: F403 - the names listed in rotations.__all__
from .se3 import *  # noqa: F403 - the names listed in se3.__all__
from .so3 import *  # noqa: F403 - the names listed in so3.__all__

# the facade re-exports each submodule's public names, listed once in its __all__
__all__ = [*so3.__all__, *se3.__all__, *rotations.__all__, *pose.__all__]

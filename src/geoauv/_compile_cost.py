"""About how long each compiled kernel takes to compile, for the first run's notice.

CPU seconds of each kernel's compile with everything it compiles inside it (Numba's
compile events), measured by ``benchmarks/bench_startup.py`` on a cold ``geoauv demo``
(empty ``NUMBA_CACHE_DIR``; 2026-12-20, Python 3.11, the shared 2-core development
machine, docs/benchmarks.md) and, for the kernels the demo does not compile
(``accel_many``, ``damping_many``, the adaptive integrator's ``quat_rhs``), by the same
listener on cold ``body_acceleration``, ``damping_wrench`` and
``simulate(method="RK45")`` calls.  A kernel compiled only inside another (``exp_se3``,
``log_se3``, ``chain_samples``) costs little on its own.

Kept apart from the kernels' sources on purpose: the kernels' cache folder is stamped
with a hash of their sources (:mod:`geoauv._jit`), so re-measuring these figures must
not invalidate every user's compiled code.
"""

from __future__ import annotations

__all__ = ["COMPILE_CPU_S", "MIN_NOTICE_S", "DEFAULT_CPU_S"]

#: qualified kernel name → CPU s to compile it (module doc).
COMPILE_CPU_S: dict[str, float] = {
    "geoauv.planning.compiled.solve_chain_compiled": 51.0,
    "geoauv.dynamics.compiled.fly_block": 34.0,
    "geoauv.dynamics.compiled.inverse_many": 7.6,
    "geoauv.dynamics.stability._margins": 1.1,
    "geoauv.dynamics.compiled.drag_many": 0.9,
    "geoauv.dynamics.compiled.restoring_many": 0.5,
    "geoauv.planning.compiled.motion_samples": 0.4,
    "geoauv.planning.compiled.segment_twist": 0.4,
    "geoauv.geometry.kernels.exp_se3": 0.3,
    "geoauv.geometry.kernels.log_se3": 0.3,
    "geoauv.geometry.kernels.chain_samples": 0.3,
    "geoauv.dynamics.compiled.accel_many": 5.5,
    "geoauv.dynamics.compiled.damping_many": 1.5,
    "geoauv.dynamics.compiled.quat_rhs": 2.2,
    # a cold call on its own (2026-12-20, the loaded development machine)
    "geoauv.mission.riccati.riccati_gains": 2.8,
}

#: A kernel without a measurement (CPU s).
DEFAULT_CPU_S = 1.0

#: Compiles estimated below this (CPU s) are not announced: they are not a silent wait.
MIN_NOTICE_S = 5.0

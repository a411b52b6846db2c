"""Compile every kernel once, when the package is built, and keep the machine code for
the installed copy (issue 20: "compile less, once").

``pip install .`` builds a wheel and installs it.  The build (``setup.py``'s ``build_py``)
runs this module in a child process against the freshly built sources: it compiles every
kernel a command may call from Python (:data:`geoauv._jit.KERNELS`) by running what
those commands run — the shipped missions planned, allocated and flown, open loop and
with feedback, a small Monte-Carlo study, the adaptive integrator and the batch model
functions — with ``NUMBA_CACHE_DIR`` set to a folder of its own, then copies that
folder's ``geoauv-<stamp>`` tree into the package as ``geoauv/_kernels`` with a ``STAMP``
file.  The installed package's first use copies it into the user's cache folder
(:func:`geoauv._jit.seed_from_package`), so the first ``geoauv demo`` after installing
loads the kernels instead of compiling them for minutes.

Numba checks every cached entry as usual (its own version, the Python version, this
CPU's name and features, the sources' stamp): a wheel built on another machine or with
another Numba carries entries that do not match, and those kernels are compiled on first
use as before; nothing else changes.  The machine code is the same as a first run's
(same sources, same compiler, same CPU), so results do not depend on where a kernel was
compiled.  Set ``GEOAUV_PREBUILD=0`` to build without it (a wheel for other machines).

Run: python -m geoauv._prebuild OUT_DIR   (the build does; NUMBA_CACHE_DIR is set here)
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

__all__ = ["compile_everything", "main"]


def compile_everything(say: Any = print) -> list[str]:
    """Run the work that compiles every kernel (see the module doc).

    Parameters
    ----------
    say : Callable
        Writes one line per stage.

    Returns
    -------
    list of str
        The kernels of :data:`geoauv._jit.KERNELS` still not compiled afterwards (empty
        when every one is).
    """
    import numpy as np

    from . import _jit
    from .dynamics import ModelParameters, body_acceleration, damping_wrench
    from .mission import execute, load_mission
    from .report.contents import example_missions
    from .simulation import simulate
    from .study import run_montecarlo

    t0 = time.process_time()
    for path in example_missions():
        mission = load_mission(path)
        execute(mission, feedback=True)
        say(f"  {path.stem}: planned and flown ({time.process_time() - t0:.0f} CPU-s)")
    mission = load_mission(example_missions()[0])
    run_montecarlo(mission, 4, seed=1, feedback=True)
    say(f"  Monte-Carlo study ({time.process_time() - t0:.0f} CPU-s)")
    vehicle = mission.vehicle
    rot = np.eye(3)
    twist = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.02])
    body_acceleration(vehicle, rot, twist, np.zeros(6))
    damping_wrench(ModelParameters.from_vehicle(vehicle), twist)
    simulate(vehicle, 0.2, initial_twist=twist, method="RK45")
    say(f"  model functions and the adaptive integrator ({time.process_time() - t0:.0f} "
        "CPU-s)")
    return sorted(name for name, (disp, _group) in _jit.KERNELS.items()
                  if not disp.signatures)


def _identity() -> str:
    """The ``STAMP`` file's text: the sources' stamp (the line
    :func:`geoauv._jit.seed_from_package` reads), then what the machine code was compiled
    with (Numba, Python, the CPU), so that a second build of the same tree on the same
    machine (``pip install .`` then ``pip install '.[test]'``) reuses it."""
    import hashlib
    import platform

    import numba
    from numba.core.registry import cpu_target

    from ._jit import _STAMP

    cpu = cpu_target.target_context.codegen().magic_tuple()
    digest = hashlib.sha256(repr(cpu).encode()).hexdigest()[:16]
    return (f"{_STAMP}\nnumba {numba.__version__}, python {platform.python_version()}, "
            f"{cpu[0]} {cpu[1]} (features {digest})\n")


def main(argv: list[str] | None = None) -> int:
    """Compile everything into ``OUT_DIR`` (the package's ``_kernels`` folder).

    Parameters
    ----------
    argv : list of str, optional
        ``[OUT_DIR]``.

    Returns
    -------
    int
        0 when the folder was written, 1 when nothing was (the reason on stderr).
    """
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m geoauv._prebuild OUT_DIR", file=sys.stderr)
        return 2
    out = Path(args[0])
    stamp = _identity()
    try:
        if (out / "STAMP").read_text() == stamp:
            print(f"geoauv prebuild: {out} is up to date (the same sources, Numba, Python "
                  "and CPU)")
            return 0
    except OSError:
        pass
    with tempfile.TemporaryDirectory(prefix="geoauv-prebuild-") as tmp:
        os.environ["NUMBA_CACHE_DIR"] = tmp
        os.environ["GEOAUV_SHIPPED_KERNELS"] = "0"   # compile, do not copy an older set
        from . import _jit

        t0 = time.process_time()
        missing = compile_everything()
        folder = _jit.cache_folder()
        if not folder.is_dir():
            print(f"geoauv prebuild: nothing was cached in {folder}", file=sys.stderr)
            return 1
        if out.exists():
            shutil.rmtree(out)
        shutil.copytree(folder, out, ignore=shutil.ignore_patterns("*.tmp", "*.lock"))
        (out / "STAMP").write_text(stamp)
    print(f"geoauv prebuild: {sum(1 for _ in out.rglob('*.nbc'))} compiled functions in "
          f"{time.process_time() - t0:.0f} CPU-s"
          + (f"; not compiled here (compiled on first use): {', '.join(missing)}"
             if missing else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Build hook (the metadata is in pyproject.toml): a non-editable build compiles the
compiled core once and ships its machine code in the package, so that the first run
after ``pip install .`` does not spend minutes compiling (src/geoauv/_prebuild.py).

``GEOAUV_PREBUILD=0`` builds without it (e.g. a wheel for other machines, whose CPU the
compiled code would not match).  A failed compile never fails the build: the kernels are
then compiled on first use, as in an editable install.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py


class BuildPyWithKernels(build_py):
    """``build_py``, then ``python -m geoauv._prebuild build/lib/geoauv/_kernels``."""

    def run(self) -> None:
        super().run()
        if getattr(self, "editable_mode", False):
            return
        if os.environ.get("GEOAUV_PREBUILD", "1").strip() == "0":
            return
        lib = Path(self.build_lib).resolve()
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(
            [str(lib), *filter(None, [env.get("PYTHONPATH")])])
        cmd = [sys.executable, "-m", "geoauv._prebuild", str(lib / "geoauv" / "_kernels")]
        print("geoauv: compiling the simulation core once, for the installed package "
              "(about 2 CPU-min; GEOAUV_PREBUILD=0 skips it)", flush=True)
        try:
            subprocess.run(cmd, env=env, check=True, cwd=str(lib))
        except (OSError, subprocess.CalledProcessError) as exc:
            print(f"geoauv: the simulation core was not compiled at build ({exc}); it is "
                  "compiled on first use", flush=True)


setup(cmdclass={"build_py": BuildPyWithKernels})

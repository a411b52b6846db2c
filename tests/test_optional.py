"""Optional dependencies never crash: a feature that needs an extra that is not installed
stops with one line naming the extra to install, exit code 2 (issue 21).

Each case runs the CLI in a fresh interpreter with the package hidden
(``sys.modules[name] = None`` makes every ``import name`` fail, as on an install
without that extra), so the real import paths are exercised.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "geoauv"
MISSION = ROOT / "examples" / "missions" / "odin-heave.toml"

_RUN = ("import sys\n"
        "for name in sys.argv[1].split(','):\n"
        "    sys.modules[name] = None\n"
        "from geoauv.cli import main\n"
        "sys.exit(main(sys.argv[2:]))\n")


def run_without(hidden: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", _RUN, hidden, *args], capture_output=True,
                          text=True, timeout=300, cwd=ROOT)


@pytest.mark.parametrize(("hidden", "args", "extra"), [
    ("sympy", ["analyze", "odin", "--axes", "3,4,5", "--exact", "yes"], "exact"),
    ("sympy", ["connection", "odin", "--symbolic"], "exact"),
    ("sympy", ["connection", "symbolic"], "exact"),
    ("distributed,dask", ["montecarlo", str(MISSION), "--samples", "10", "--workers", "2"],
     "dask"),
    ("casadi", ["plan", "--vehicle", "odin", "--axes", "3,4,5", "--goal", "0,0,1,0,0,0",
                "--polish", "time"], "optimal"),
])
def test_missing_extra_names_it(hidden, args, extra):
    proc = run_without(hidden, *args)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert f"pip install 'geoauv[{extra}]'" in lines[0]
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr


def test_numeric_path_works_without_sympy():
    """`--exact` not given: the numeric classification, said in the output."""
    proc = run_without("sympy", "analyze", "odin", "--axes", "3,4,5")
    assert proc.returncode == 0, proc.stderr
    assert "decoupling vector fields (numeric, tol" in proc.stdout
    assert "pure heave (X3)" in proc.stdout
    assert proc.stderr == ""


def _extras() -> set[str]:
    with open(ROOT / "pyproject.toml", "rb") as fh:
        return set(tomllib.load(fh)["project"]["optional-dependencies"])


def test_every_require_names_an_existing_extra():
    """Every `require(package, feature, extra)` in the package names an extra that
    pyproject.toml defines (or None for a core dependency), so the message is true."""
    extras = _extras()
    found = []
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id == "require" and len(node.args) == 3):
                extra = node.args[2]
                assert isinstance(extra, ast.Constant), (path, ast.dump(node))
                found.append((path.name, extra.value))
                assert extra.value is None or extra.value in extras, (path, extra.value)
    assert len(found) >= 5

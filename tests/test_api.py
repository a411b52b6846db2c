"""The public facade: every name in ``geoauv.__all__`` imports and is the object its
module defines; importing the package itself stays cheap."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

import geoauv


@pytest.mark.parametrize("name", geoauv.__all__)
def test_every_public_name_imports(name):
    namespace: dict[str, object] = {}
    exec(f"from geoauv import {name}", namespace)  # noqa: S102 - the import statement itself
    value = namespace[name]
    assert value is getattr(geoauv, name)
    if name != "__version__":
        module = importlib.import_module(geoauv._EXPORTS[name])
        assert value is getattr(module, name)
        assert name in dir(geoauv)


def test_the_facade_exports_the_pipeline_entry_points():
    for name in ("allocate", "time_optimal", "execute", "Mission", "run_montecarlo",
                 "connection_table", "simulate", "simulate_batch", "plan", "load_vehicle"):
        assert name in geoauv.__all__, name
    assert callable(geoauv.allocate) and callable(geoauv.run_montecarlo)


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no_such_name"):
        geoauv.no_such_name  # noqa: B018


def test_importing_geoauv_pulls_in_no_submodule_or_optional_dependency():
    # geoauv._version (one string, read for geoauv.__version__) and geoauv._console (the
    # Ctrl-C handler of the geoauv command, installed before any other import; os, sys and
    # _signal only) are the exceptions
    code = ("import sys, geoauv; "
            "print(sorted(m for m in sys.modules if (m.startswith('geoauv.') and m not in "
            "('geoauv._version', 'geoauv._console')) or m in "
            "('numba', 'sympy', 'dask', 'matplotlib', 'scipy', 'casadi')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def test_results_share_one_status_vocabulary():
    import numpy as np

    from geoauv.errors import STATUSES
    from geoauv.mission.refine import RefineReport
    from geoauv.mission.verdict import Cause, Verdict, judge_infeasible
    from geoauv.planning import PlanResult

    from conftest import make_vehicle

    v = make_vehicle()
    good = geoauv.simulate(v, 0.2, [1.0, 0, 0, 0, 0, 0], dt=0.05)
    bad = geoauv.simulate(v, 0.2, [1e9, 0, 0, 0, 0, 0], dt=0.05, max_speed=1.0)
    assert (good.status, good.ok, good.success) == ("success", True, True)
    assert (bad.status, bad.ok, bad.success) == ("diverged", False, False)
    assert good.summary()["ok"] is True and bad.summary()["status"] == "diverged"
    batch = geoauv.simulate_batch(geoauv.ModelParameters.from_vehicle(v).batched(2), 0.2,
                                  np.array([[1.0, 0, 0, 0, 0, 0], [1e9, 0, 0, 0, 0, 0]]),
                                  dt=0.05, max_speed=1.0)
    assert list(batch.status) == ["success", "diverged"] and list(batch.ok) == [True, False]

    none = PlanResult(False, "no chain", None, (), float("inf"), 0, 0.0, 6, "")
    assert (none.status, none.ok) == ("infeasible", False)
    refine = RefineReport(3, False, (), [], [], "budget")
    assert (refine.status, refine.ok) == ("not_converged", False)
    assert refine.to_json()["status"] == "not_converged"
    assert judge_infeasible("no chain").status == "infeasible"
    assert Verdict(False, (Cause("simulation", "diverged"),), "").status == "diverged"
    assert Verdict(False, (Cause("position", "far"),), "").status == "missed"
    ok = Verdict(True, (), "fine")
    assert (ok.status, ok.to_json()["status"]) == ("success", "success")
    for status in (good.status, bad.status, none.status, refine.status, ok.status):
        assert status in STATUSES


def test_no_bare_builtin_exception_is_raised_in_the_package():
    """Errors raised by geoauv are geoauv.errors types (which subclass the built-ins),
    never a bare ValueError or RuntimeError."""
    import ast
    from pathlib import Path

    bare = []
    for path in sorted(Path(geoauv.__file__).parent.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Raise) and node.exc is not None:
                exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
                if isinstance(exc, ast.Name) and exc.id in ("ValueError", "RuntimeError"):
                    bare.append(f"{path.name}:{node.lineno}")
    assert bare == []

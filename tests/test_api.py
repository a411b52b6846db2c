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
    code = ("import sys, geoauv; "
            "print(sorted(m for m in sys.modules if m.startswith('geoauv.') or m in "
            "('numba', 'sympy', 'dask', 'matplotlib', 'scipy', 'casadi')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"

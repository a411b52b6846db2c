"""The first run: the user is told the compiled core is being compiled, within a second;
nothing is compiled for --help or bad input (issues 20 and 21)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from geoauv import _jit

MISSIONS = Path(__file__).resolve().parents[1] / "examples" / "missions"


def _env(cache: Path) -> dict[str, str]:
    """A child's environment with ``cache`` as its Numba cache and nothing compiled: not
    even the kernels an installed package ships (:func:`_jit.seed_from_package`)."""
    env = dict(os.environ)
    env["NUMBA_CACHE_DIR"] = str(cache)
    env["GEOAUV_SHIPPED_KERNELS"] = "0"
    return env


def test_first_demo_says_it_compiles_within_a_second(tmp_path):
    """With an empty NUMBA_CACHE_DIR the demo's first lines name the one-time compile
    (and its estimated length) within 1 s of the first mission's line."""
    cache = tmp_path / "numba"
    cache.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "geoauv", "demo", "--out",
                             str(tmp_path / "demo")], env=_env(cache), text=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    seen: list[tuple[float, str]] = []
    try:
        assert proc.stderr is not None
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = proc.stderr.readline()
            if not line:
                break
            seen.append((time.monotonic(), line.strip()))
            if "compiling the simulation core once" in line:
                break
    finally:
        proc.kill()
        proc.wait()
    first = next(t for t, text in seen if text.startswith("geoauv: [1/"))
    notice = [(t, text) for t, text in seen if "compiling the simulation core once" in text]
    assert notice, seen
    t, text = notice[0]
    assert t - first <= 1.0
    assert "later runs skip this" in text and " s;" in text


def _until_notice(argv: list[str], tmp_path: Path) -> list[str]:
    """The stderr lines of ``geoauv ARGV`` with an empty cache, up to the notice (then the
    process is killed: nothing is compiled in full)."""
    cache = tmp_path / "numba"
    cache.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "geoauv", *argv], env=_env(cache),
                            text=True, cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    seen: list[str] = []
    try:
        assert proc.stderr is not None
        for line in proc.stderr:
            seen.append(line.strip())
            if "compiling the simulation core once" in line or len(seen) > 20:
                break
    finally:
        proc.kill()
        proc.wait()
    return seen


@pytest.mark.parametrize("argv", [
    ["run", str(MISSIONS / "odin-heave.toml"), "--out", "run"],
    ["simulate", "odin", "--duration", "1"],
    ["montecarlo", str(MISSIONS / "odin-heave.toml"), "--samples", "10"]])
def test_run_simulate_and_montecarlo_say_they_compile_before_the_work(tmp_path, argv):
    seen = _until_notice(argv, tmp_path)
    assert seen and "compiling the simulation core once" in seen[-1], seen
    assert re.fullmatch(r"geoauv: compiling the simulation core once \(about \d+ s; later "
                        r"runs skip this\)", seen[-1]), seen[-1]
    assert not any(w in line for line in seen[:-1] for w in ("planning", "simulating")), seen


@pytest.mark.parametrize("argv", [["--help"], ["simulate", "odin", "--duration", "-5"],
                                  ["run", "no-such-mission.toml", "--out", "x"]])
def test_help_and_bad_input_compile_nothing(tmp_path, argv):
    cache = tmp_path / "numba"
    cache.mkdir()
    r = subprocess.run([sys.executable, "-m", "geoauv", *argv], env=_env(cache),
                       capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert r.returncode in (0, 2)
    written = [p for p in cache.rglob("*") if p.is_file()]
    assert written == []


def test_cache_is_shared_by_sources_not_by_path(tmp_path, monkeypatch):
    """The cache folder depends on the kernels' sources (their stamp), not on where the
    package is installed; NUMBA_CACHE_DIR moves it."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert _jit.cache_folder() == tmp_path / f"geoauv-{_jit._STAMP}"
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert _jit.cache_folder() == tmp_path / "xdg" / "geoauv" / f"numba-{_jit._STAMP}"
    assert len(_jit._STAMP) == 16 and _jit._STAMP == _jit._stamp()


def test_a_new_version_prunes_the_oldest_cache_folders_only(tmp_path):
    """Old versions beyond KEEP_VERSIONS go, the least recently used first; nothing else
    in the folder is touched (another prefix, another name, a file)."""
    import os

    from geoauv import _jit

    names = [f"numba-{i:016x}" for i in range(5)]
    for age, name in enumerate(names):             # numba-...0 the most recently used
        (tmp_path / name / "x").mkdir(parents=True)
        os.utime(tmp_path / name, (1e9 - age, 1e9 - age))
    for other in ("geoauv-0123456789abcdef", "numba-notaversion", "mine"):
        (tmp_path / other).mkdir()
    (tmp_path / "numba-fedcba9876543210.txt").write_text("a file")
    new = tmp_path / "numba-ffffffffffffffff"
    gone = _jit.prune_versions(new)
    assert sorted(p.name for p in gone) == names[_jit.KEEP_VERSIONS - 1:]
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted([*names[:_jit.KEEP_VERSIONS - 1], "geoauv-0123456789abcdef",
                           "numba-notaversion", "mine", "numba-fedcba9876543210.txt"])
    assert _jit.prune_versions(new) == []


def test_an_uncachable_function_is_named_in_a_warning_not_an_error(tmp_path, monkeypatch):
    """When Numba finds a compiled function it cannot cache (dynamic globals: seen with
    NUMBA_OPT=0), it warns naming the function's file through the locator; geoauv's
    locator carries that file (it raised AttributeError in the middle of the compile)."""
    import warnings
    from types import SimpleNamespace

    from numba.core import caching

    from geoauv.dynamics import compiled

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    py = compiled.fly_block.py_func
    impl = caching.CompileResultCacheImpl(py)
    assert isinstance(impl.locator, _jit._SharedLocator)
    cres = SimpleNamespace(lifted=(), library=SimpleNamespace(has_dynamic_globals=True),
                           fndesc=SimpleNamespace(qualname="fly_block"))
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        assert impl.check_cachable(cres) is False
    assert [w.filename for w in seen] == [compiled.__file__]


def test_seed_copies_the_shipped_kernels_of_these_sources_only(tmp_path, monkeypatch):
    """A new cache folder is filled from the kernels compiled at build when their STAMP is
    these sources'; not for other sources, not when the user says 0, never over a folder
    that exists (and no copy is left behind)."""
    shipped = tmp_path / "shipped"
    (shipped / "geometry.kernels").mkdir(parents=True)
    (shipped / "geometry.kernels" / "k.nbi").write_text("index")
    (shipped / "STAMP").write_text(_jit._STAMP + "\nnumba 0.0, python 3.11, a cpu\n")
    monkeypatch.setattr(_jit, "SHIPPED", shipped)
    monkeypatch.delenv("GEOAUV_SHIPPED_KERNELS", raising=False)
    new = tmp_path / "cache" / f"geoauv-{_jit._STAMP}"
    assert _jit.seed_from_package(new)
    assert (new / "geometry.kernels" / "k.nbi").read_text() == "index"
    assert not (new / "STAMP").exists()
    assert not _jit.seed_from_package(new)                # exists: left as it is
    assert sorted(p.name for p in new.parent.iterdir()) == [new.name]
    other = tmp_path / "other" / f"geoauv-{_jit._STAMP}"
    monkeypatch.setenv("GEOAUV_SHIPPED_KERNELS", "0")
    assert not _jit.seed_from_package(other) and not other.exists()
    monkeypatch.delenv("GEOAUV_SHIPPED_KERNELS")
    (shipped / "STAMP").write_text("0123456789abcdef\n")
    assert not _jit.seed_from_package(other) and not other.exists()


def test_shipped_kernels_load_without_a_compile(tmp_path):
    """Kernels compiled in one cache folder and shipped (as the build does) are loaded by
    a process with another, empty cache folder: cached before the first call, and the
    first call compiles nothing."""
    first = tmp_path / "first"
    env = _env(first)
    compile_one = ("import numpy as np; from geoauv.geometry import kernels; "
                   "kernels.exp_se3(np.zeros(6), np.empty((3, 3)), np.empty(3))")
    subprocess.run([sys.executable, "-c", compile_one], env=env, check=True, timeout=300)
    shipped = tmp_path / "shipped"
    import shutil

    shutil.copytree(first / f"geoauv-{_jit._STAMP}", shipped)
    (shipped / "STAMP").write_text(_jit._STAMP + "\n")
    env = _env(tmp_path / "second")
    env["GEOAUV_SHIPPED_KERNELS"] = "1"
    check = (f"from pathlib import Path; from geoauv import _jit; "
             f"_jit.SHIPPED = Path({str(shipped)!r}); "
             "from numba.core import event; seen = []\n"
             "class L(event.Listener):\n"
             "    def on_start(self, ev): seen.append(ev)\n"
             "    def on_end(self, ev): pass\n"
             "event.register('numba:compile', L())\n"
             "import numpy as np; from geoauv.geometry import kernels\n"
             "print(_jit._cached(kernels.exp_se3))\n"
             "kernels.exp_se3(np.zeros(6), np.empty((3, 3)), np.empty(3)); print(len(seen))")
    r = subprocess.run([sys.executable, "-c", check], env=env, capture_output=True,
                       text=True, check=True, timeout=300)
    assert r.stdout.split() == ["True", "0"], r.stdout + r.stderr


def test_every_kernel_compiles_for_one_signature():
    """After a flight, a plan, an LQR and a Monte-Carlo chunk, no kernel of the package
    holds more than one compiled signature (each compile is paid once)."""
    from numba.core.registry import CPUDispatcher

    import geoauv
    from geoauv.study.montecarlo import run_montecarlo

    root = Path(__file__).resolve().parents[1]
    run_montecarlo(root / "examples" / "missions" / "odin-heave.toml", 8, dt=0.05,
                   feedback=True)
    odin = geoauv.load_vehicle("odin")
    geoauv.plan(odin, [0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 10, 0], axes=[3, 4, 5])
    geoauv.body_acceleration(odin, [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0] * 6, [0] * 6)
    many = {}
    for module in ("dynamics.compiled", "geometry.kernels", "planning.compiled",
                   "dynamics.stability", "mission.riccati"):
        mod = sys.modules[f"geoauv.{module}"]
        for name, obj in vars(mod).items():
            if isinstance(obj, CPUDispatcher) and len(obj.signatures) > 1:
                many[f"{module}.{name}"] = [str(s) for s in obj.signatures]
    # segment_twist is also called by the planner's Python on a family's matrix (C) and
    # by the compiled solver on a slice of the packed matrices (A): two layouts
    many.pop("planning.compiled.segment_twist", None)
    assert many == {}


def test_notice_only_when_a_kernel_is_not_cached(monkeypatch):
    """The notice names the estimate of what is not compiled yet (the measured table of
    geoauv._compile_cost), once per process; nothing when every kernel of the command is
    cached or what is left compiles in a few seconds."""
    from geoauv import _compile_cost

    class Fake:
        def __init__(self, compiled):
            self.overloads = {"sig": object()} if compiled else {}

    said: list[str] = []
    monkeypatch.setattr(_jit, "_ANNOUNCED", [])
    monkeypatch.setattr(_jit.event, "register", lambda *a: None)
    monkeypatch.setattr(_compile_cost, "COMPILE_CPU_S",
                        {"a.warm": 30.0, "a.cold": 42.0, "a.small": 2.0, "a.other": 100.0})
    monkeypatch.setattr(_jit, "KERNELS", {"a.warm": (Fake(True), "flight"),
                                          "a.small": (Fake(False), "flight")})
    assert _jit.announce_compiling(["flight"], said.append) == 2.0 and said == []
    monkeypatch.setattr(_jit, "KERNELS", {"a.warm": (Fake(True), "flight"),
                                          "a.cold": (Fake(False), "flight"),
                                          "a.other": (Fake(False), "planner")})
    assert _jit.announce_compiling(["flight"], said.append) == 42.0
    assert said == ["compiling the simulation core once (about 40 s; later runs skip this)"]
    assert _jit.announce_compiling(["flight", "planner"], said.append) == 142.0
    assert len(said) == 1                                 # once per process


def test_every_announced_kernel_has_a_measured_compile_time():
    """Each kernel of the groups the commands announce has its compile time in the table
    (a new kernel without one would be estimated at a default)."""
    from geoauv import _compile_cost

    _jit.announce_compiling([], None)                     # imports every kernel module
    announced = {name for name, (_, group) in _jit.KERNELS.items()
                 if group in ("planner", "flight")}
    assert announced and announced <= set(_compile_cost.COMPILE_CPU_S), (
        announced - set(_compile_cost.COMPILE_CPU_S))


def test_cached_reads_the_on_disk_index(tmp_path):
    """A kernel compiled by one process counts as cached in the next (Numba's index in the
    shared folder); one never compiled does not."""
    env = _env(tmp_path)
    compile_one = ("import numpy as np; from geoauv.geometry import kernels; "
                   "kernels.exp_se3(np.zeros(6), np.empty((3, 3)), np.empty(3))")
    subprocess.run([sys.executable, "-c", compile_one], env=env, check=True, timeout=300)
    check = ("from geoauv import _jit; from geoauv.geometry import kernels; "
             "from geoauv.dynamics import compiled; "
             "print(_jit._cached(kernels.exp_se3), _jit._cached(compiled.fly_block))")
    r = subprocess.run([sys.executable, "-c", check], env=env, capture_output=True,
                       text=True, check=True, timeout=300)
    assert r.stdout.split() == ["True", "False"]
    index = list((tmp_path / f"geoauv-{_jit._STAMP}" / "geometry.kernels").glob("*.nbi"))
    assert [p.name.split("-")[0] for p in index] == ["kernels.exp_se3"]


def test_prebuild_reuses_an_up_to_date_folder(tmp_path, capsys):
    """A second build of the same tree on the same machine keeps the kernels compiled by
    the first (their STAMP names the sources, Numba, Python and CPU) instead of compiling
    for two minutes again; any other STAMP is compiled anew (not run here)."""
    from geoauv import _prebuild

    out = tmp_path / "_kernels"
    out.mkdir()
    (out / "STAMP").write_text(_prebuild._identity())
    (out / "kept.nbi").write_text("x")
    assert _prebuild.main([str(out)]) == 0
    assert "up to date" in capsys.readouterr().out
    assert (out / "kept.nbi").exists()
    assert _prebuild._identity().split("\n", 1)[0] == _jit._STAMP
    assert _prebuild.main([]) == 2


def test_the_notice_counts_every_group_s_kernels():
    """announce_compiling imports every kernel module, the feedback group's too, so that
    a fresh process estimates what a run with feedback compiles."""
    check = ("from geoauv import _jit; _jit.announce_compiling([], None); "
             "print(' '.join(sorted({g for _, g in _jit.KERNELS.values()})))")
    r = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True,
                       check=True, timeout=120)
    assert r.stdout.split() == ["adaptive", "feedback", "flight", "model", "planner"]


def test_kernel_groups_name_groups_that_exist():
    """What a mission run announces names real kernel groups, with feedback and the
    adaptive integrator only when asked for."""
    from geoauv.mission.pipeline import kernel_groups

    _jit.announce_compiling([], None)                     # imports every kernel module
    groups = {group for _, group in _jit.KERNELS.values()}
    assert kernel_groups() == ("planner", "flight")
    assert set(kernel_groups(feedback=True, method="RK45")) == {
        "planner", "flight", "feedback", "adaptive"} <= groups

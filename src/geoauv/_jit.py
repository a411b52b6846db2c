"""The Numba decorator of the compiled core, its on-disk cache and the notice of a compile.

**Cache.**  Every compiled function is cached on disk (``cache=True``) in one folder per
version of the compiled sources: ``$NUMBA_CACHE_DIR/geoauv-<stamp>`` when that variable
is set, else ``$XDG_CACHE_HOME/geoauv`` (default ``~/.cache/geoauv``) ``/numba-<stamp>``.
The stamp is a hash of the source files the kernels are compiled from
(:data:`KERNEL_SOURCES`), so

* the cache is shared by every checkout, worktree and virtual environment holding the
  same sources (an installed copy and an editable one alike), and survives a reinstall;
* editing any of those files invalidates every kernel (Numba's own stamp covers only the
  file of each function, so a kernel calling a changed function of another file would
  otherwise keep the old machine code).

A new version's first compile removes the oldest folders of other versions beside it
(those named like this one's, last used longest ago), keeping the :data:`KEEP_VERSIONS`
most recently used, so that upgrades do not pile up ~5 MB each; each process marks its
version's folder as used when it first locates a kernel there.

A new version's folder is first filled with the kernels compiled when the package was
built, if it was (:data:`SHIPPED`, written by :mod:`geoauv._prebuild` during ``pip
install .``; :func:`seed_from_package`), so an installed package's first run loads them.

Numba's index also keys each entry by its own version, the Python version and the CPU.
When that folder is not writable, Numba's usual locations apply (``__pycache__`` beside
the source, then its user cache); if none is writable the function is compiled without a
cache (paid again in every process) rather than failing at import.

**What is compiled.**  Nothing at import: a function is compiled at its first call, for
the types of that call, so ``--help`` or a bad argument compiles nothing and a command
compiles only what it runs.  The kernels are written so that each is compiled for one
type signature (contiguous, writable arrays; no literal constants as arguments).

**Notice.**  :func:`announce_compiling` tells a user, before the work starts, that the
kernels a command needs are not cached yet and about how long compiling them takes, then
one line per kernel compiled (the first run after installing or upgrading).

**Threads.**  The one parallel kernel (:func:`geoauv.dynamics.compiled.fly_block`) runs on
Numba's threading layer (OpenMP where available: it is thread-safe, so Dask's threaded
workers may launch kernels at the same time, which ``workqueue`` aborts on) with the
wait policy ``OMP_WAIT_POLICY=PASSIVE`` unless the user set one: its threads sleep
between parallel regions instead of spinning (libgomp's default keeps them spinning for
a while after every region, CPU time of a whole core spent while the serial code between
the regions runs; docs/benchmarks.md).
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
import time
import types
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

# before Numba loads its OpenMP threading layer (GNU libgomp reads it once, at load)
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402
from numba.core import caching, event  # noqa: E402

__all__ = ["jit", "prange", "inline_copy", "announce_compiling", "cache_folder",
           "KERNEL_SOURCES", "KERNELS", "KEEP_VERSIONS", "SHIPPED", "prune_versions",
           "seed_from_package"]

prange = numba.prange

#: The package's source files the compiled kernels are built from (relative to the
#: package): functions, constants, and the decorator itself.
KERNEL_SOURCES = ("_jit.py", "dynamics/compiled.py", "dynamics/stability.py",
                  "geometry/kernels.py", "geometry/so3.py", "mission/riccati.py",
                  "planning/compiled.py")

_PACKAGE = Path(__file__).resolve().parent

#: qualified name → (dispatcher, group): the kernels a command may call from Python and
#: the group of commands that use them ("planner": planning a mission and its controls;
#: "flight": the fixed-step simulator; "feedback": the tracking LQR's gains; "adaptive":
#: the adaptive integrators; "model": the model's batch functions of the public API).
#: How long each takes to compile is in :mod:`geoauv._compile_cost`.
KERNELS: dict[str, tuple[Any, str]] = {}


def _stamp() -> str:
    digest = hashlib.sha256()
    for rel in KERNEL_SOURCES:
        path = _PACKAGE / rel
        digest.update(rel.encode())
        try:
            digest.update(path.read_bytes())
        except OSError:
            digest.update(b"missing")
    return digest.hexdigest()[:16]


_STAMP = _stamp()


def cache_folder() -> Path:
    """The folder of this version's compiled kernels (see the module doc).

    Returns
    -------
    Path
        The folder (it may not exist yet).
    """
    base = os.environ.get("NUMBA_CACHE_DIR")
    if base:
        return Path(base) / f"geoauv-{_STAMP}"
    xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(xdg) / "geoauv" / f"numba-{_STAMP}"


#: Versions of the compiled kernels kept in the cache (this one included).
KEEP_VERSIONS = 3

_VERSION_NAME = re.compile(r"(numba|geoauv)-[0-9a-f]{16}")
_located: set[str] = set()


def _mark_used(folder: Path) -> None:
    """Once per process: prune the old versions when ``folder`` (this version's) is new,
    and stamp it as used now."""
    key = str(folder)
    if key in _located:
        return
    _located.add(key)
    if not folder.exists():
        prune_versions(folder)
        seed_from_package(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        os.utime(folder)
    except OSError:
        pass


#: The kernels compiled when the package was built (:mod:`geoauv._prebuild`), if it was.
SHIPPED = _PACKAGE / "_kernels"


def seed_from_package(folder: Path) -> bool:
    """Fill this version's new cache ``folder`` with the kernels compiled when the package
    was built (:data:`SHIPPED`), when they are of these sources (the first line of their
    ``STAMP`` file) and the environment variable ``GEOAUV_SHIPPED_KERNELS`` is not ``0``.

    The copy is made beside ``folder`` and renamed into place, so a process running at
    the same time sees the folder whole or not at all (when two copy at once, the first
    rename wins and the other copy is removed).  Numba checks each entry as it loads it
    (its version, the CPU): an entry compiled for another machine is compiled again.

    Parameters
    ----------
    folder : Path
        This version's folder (:func:`cache_folder`), not existing yet.

    Returns
    -------
    bool
        Whether the folder was filled.
    """
    import shutil

    if os.environ.get("GEOAUV_SHIPPED_KERNELS", "1").strip() == "0":
        return False
    try:
        if (SHIPPED / "STAMP").read_text().split("\n", 1)[0].strip() != _STAMP:
            return False
    except OSError:
        return False
    tmp = folder.parent / f".{folder.name}.seed-{os.getpid()}"
    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
        shutil.copytree(SHIPPED, tmp, ignore=shutil.ignore_patterns("STAMP"))
        os.rename(tmp, folder)
    except OSError:
        shutil.rmtree(tmp, ignore_errors=True)
        return False
    return True


def prune_versions(folder: Path, keep: int = KEEP_VERSIONS) -> list[Path]:
    """Remove the cache folders of other kernel versions beside ``folder`` beyond the
    ``keep`` − 1 most recently used (only folders named as geoauv names them).

    Parameters
    ----------
    folder : Path
        This version's folder (:func:`cache_folder`); it is never removed.
    keep : int
        Versions kept, this one included.

    Returns
    -------
    list of Path
        The folders removed.
    """
    import shutil

    parent = folder.parent
    try:
        others = [p for p in parent.iterdir() if p.name != folder.name and p.is_dir()
                  and not p.is_symlink() and _VERSION_NAME.fullmatch(p.name)
                  and p.name.split("-")[0] == folder.name.split("-")[0]]
        others.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return []
    gone = others[max(0, keep - 1):]
    for p in gone:
        shutil.rmtree(p, ignore_errors=True)
    return gone


class _SharedLocator(caching._CacheLocator):
    """Numba cache locator of the package's kernels: :func:`cache_folder`, one sub-folder
    per source file, the stamp of all :data:`KERNEL_SOURCES` as the source stamp."""

    def __init__(self, py_func: Any, py_file: str) -> None:
        self._lineno = py_func.__code__.co_firstlineno
        self._py_file = py_file              # Numba names it in "cannot cache" warnings
        rel = Path(py_file).resolve().relative_to(_PACKAGE)
        self._cache_path = str(cache_folder() / rel.with_suffix("").as_posix().replace(
            "/", "."))

    def get_cache_path(self) -> str:
        return self._cache_path

    def get_source_stamp(self) -> str:
        return _STAMP

    def get_disambiguator(self) -> str:
        return str(self._lineno)

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> _SharedLocator | None:
        try:
            Path(py_file).resolve().relative_to(_PACKAGE)
        except (ValueError, OSError):
            return None                      # not geoauv's: Numba's own locators
        self = cls(py_func, py_file)
        _mark_used(cache_folder())
        try:
            self.ensure_cache_path()
        except OSError:
            return None                      # not writable: Numba's own locators
        return self


try:
    if _SharedLocator not in caching.CacheImpl._locator_classes:
        caching.CacheImpl._locator_classes.insert(0, _SharedLocator)
except AttributeError:  # pragma: no cover - another Numba: its own locations apply
    pass


def jit(parallel: bool = False, inline: bool = False, nrt: bool = True, *,
        group: str | None = None) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(cache=True)`` (``parallel`` for the batch kernel), IEEE arithmetic (no
    fastmath: results must equal the reference to rounding).

    Parameters
    ----------
    parallel : bool
        Compile with ``parallel=True`` (``prange`` loops run on threads).
    inline : bool
        Inline into compiled callers at Numba's IR level (the callee is compiled again
        in every caller: only for small helpers).
    nrt : bool
        False for a function that allocates nothing: compiled without Numba's reference
        counting, so that a call from another compiled function passes its arrays
        without the atomic increments and decrements that otherwise cost more than the
        arithmetic of the building blocks here.
    group : str, optional
        A kernel that commands call from Python: its group (:data:`KERNELS`) for
        :func:`announce_compiling`.

    Returns
    -------
    Callable
        The decorator.
    """
    options: dict[str, Any] = {"parallel": parallel, "error_model": "numpy"}
    if inline:
        options["inline"] = "always"
    if not nrt:
        options["_nrt"] = False

    def wrap(fn: Callable[..., Any]) -> Any:
        try:
            out = numba.njit(cache=True, **options)(fn)
        except RuntimeError:  # no writable cache location
            out = numba.njit(cache=False, **options)(fn)
        if group is not None:
            KERNELS[f"{fn.__module__}.{fn.__qualname__}"] = (out, group)
        return out

    return wrap


def inline_copy(fn: Any) -> Any:
    """A second compiled version of ``fn`` that inlines into its compiled callers (the
    same source, so nothing is written twice): for a hot loop that calls a function which
    other callers call as a function of its own.

    Parameters
    ----------
    fn : Callable or Numba dispatcher
        The function (its Python source is used).

    Returns
    -------
    Numba dispatcher
        ``jit(inline=True)`` of a copy named ``<name>_inline``.
    """
    py = getattr(fn, "py_func", fn)
    copy = types.FunctionType(py.__code__, py.__globals__, py.__name__ + "_inline",
                              py.__defaults__, py.__closure__)
    copy.__qualname__ = py.__qualname__ + "_inline"
    copy.__doc__ = py.__doc__
    return jit(inline=True)(copy)


def _cached(dispatcher: Any) -> bool:
    """Whether the dispatcher has machine code in this process or in its on-disk cache,
    compiled for this CPU (Numba's index keys an entry by the signature, the CPU's name
    and features, and the code; an entry of another machine is compiled again)."""
    if dispatcher.overloads:
        return True
    try:
        magic = dispatcher.targetctx.codegen().magic_tuple()
        index = dispatcher._cache._cache_file._load_index()
        return any(key[1] == magic for key in index)
    except Exception:  # noqa: BLE001 - no cache, or another Numba: assume a compile
        return False


class _Notice(event.Listener):
    """Writes one line when a geoauv kernel has been compiled (not loaded from the
    cache), with the time since the notice."""

    def __init__(self, say: Callable[[str], None]) -> None:
        self.say = say
        self.depth = 0
        self.started = time.perf_counter()

    def on_start(self, ev: Any) -> None:
        self.depth += 1

    def on_end(self, ev: Any) -> None:
        self.depth -= 1
        disp = (ev.data or {}).get("dispatcher")
        fn = getattr(disp, "py_func", None)
        name = f"{getattr(fn, '__module__', '')}.{getattr(fn, '__qualname__', '')}"
        if self.depth == 0 and name in KERNELS:
            self.say(f"compiled {name.removeprefix('geoauv.')} "
                     f"({time.perf_counter() - self.started:.0f} s)")


_ANNOUNCED: list[_Notice] = []


def announce_compiling(groups: Iterable[str], say: Callable[[str], None] | None) -> float:
    """Tell the user (``say``) that the kernels of ``groups`` are compiled now, when those
    not cached take long enough to compile to matter (:data:`geoauv._compile_cost.
    MIN_NOTICE_S`): one line before the work, "compiling the simulation core once (about
    N s; later runs skip this)", then one line per kernel compiled (once per process).

    Parameters
    ----------
    groups : iterable of str
        The kernel groups the command uses (:data:`KERNELS`).
    say : Callable or None
        Writes one line of progress (None: nothing is said).

    Returns
    -------
    float
        The estimated compile time of what is not cached (CPU s; 0 when all is).
    """
    import importlib

    from ._compile_cost import COMPILE_CPU_S, DEFAULT_CPU_S, MIN_NOTICE_S

    for module in ("dynamics.compiled", "dynamics.stability", "geometry.kernels",
                   "mission.riccati", "planning.compiled"):
        importlib.import_module(f"geoauv.{module}")
    wanted = set(groups)
    total = float(sum(COMPILE_CPU_S.get(name, DEFAULT_CPU_S)
                      for name, (disp, group) in KERNELS.items()
                      if group in wanted and not _cached(disp)))
    if total < MIN_NOTICE_S or say is None or _ANNOUNCED:
        return total                   # (nearly) all cached, nobody to tell, or told
    notice = _Notice(say)
    event.register("numba:compile", notice)
    _ANNOUNCED.append(notice)
    say(f"compiling the simulation core once (about {max(5, 5 * round(total / 5)):.0f} s; "
        f"later runs skip this)")
    sys.stderr.flush()
    return total

"""File output, written once: atomic file writes, the build-then-swap of output folders,
the rule for what ``--out`` may replace, the one-writer lock, and JSON cleaning.

This module sits at the bottom of the package (it imports only :mod:`geoauv.errors`,
:mod:`geoauv._validate` and :mod:`geoauv._version`, and no numpy until it writes JSON), so
every layer that writes files uses it: :func:`write_atomically` (any writer),
:func:`write_text`, :func:`write_bytes` and :func:`write_json` for whole files,
:func:`build_then_replace` for folders.

The ``--out`` rule
------------------
geoauv owns only the files it wrote.  A folder geoauv writes carries a small manifest,
:data:`MANIFEST` (``.geoauv-output.json``: the command, the geoauv version and the list of
the files it wrote).  A rerun into the folder replaces exactly the files listed there and
keeps every other file (a mission file kept in the folder can be rerun in place); a file
of the user's with the name of a new result is refused (:class:`OutputError`, exit code 2
in the CLI, naming it) unless ``force``.  An existing folder without the manifest is
accepted only when empty; any other (user files, ``.``, ``~``), an empty path, or a
regular file in the way is refused.  ``force=True`` (``--force``) allows writing into a
folder without the manifest (its files are kept; those with the names of new results are
replaced), never into a regular file, the current, home, a root, top-level or
mount-point folder, or a folder holding the current or home folder.  A single output file
(``simulate --out FILE.csv``) is overwritten only when geoauv wrote it and nobody changed
it since (a hidden record beside it holds its SHA-256, :func:`is_geoauv_file`), or with
``force``.  Before any work the location is checked: writable, with room for the
estimated size.

One writer per folder: :func:`output_lock` holds a lock file ``.NAME.geoauv-lock`` beside
the folder (``flock``, released when the process ends however it ends); a second run into
the same place is refused with "another geoauv (pid N) is writing DIR".

Folders are built in a hidden sibling ``.NAME.new-XXXX`` and swapped in at the end (the
previous folder goes to ``.NAME.old-XXXX`` and loses its geoauv files once the new one is
in place), so a failed run leaves the previous results as they were.  A run killed between
the two renames leaves the folder missing and the previous results in ``.NAME.old-*``: the
next run into the same place restores them first (:func:`restore_interrupted`), before
any work, and cleans the other leftovers only after its own result is in place, removing
only what geoauv wrote (:func:`clean_leftovers`).  Messages name the user's folder, never
the hidden one (:func:`display_path`).
"""

from __future__ import annotations

import glob
import hashlib
import json
import math
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import Any, TypeVar

from ._version import __version__
from .errors import InputError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: the lock falls back to a pid file
    fcntl = None  # type: ignore[assignment]

__all__ = ["LOCK_SUFFIX", "MANIFEST", "OUT_RULE", "OutputError", "allow_replacing",
           "build_then_replace", "check_output_dir", "check_output_file", "clean_leftovers",
           "display_path", "finite_json", "is_geoauv_file", "is_geoauv_output", "json_text",
           "output_lock", "output_notices", "owned_files", "record_output_file",
           "replace_directory", "restore_interrupted", "write_atomically", "write_bytes",
           "write_csv", "write_json", "write_text"]

#: Name of the manifest file marking a folder written by geoauv.
MANIFEST = ".geoauv-output.json"

#: Suffix of the one-writer lock file beside an output folder (``.NAME.geoauv-lock``).
LOCK_SUFFIX = ".geoauv-lock"

#: The ``--out`` rule in one sentence, for every command's ``--help``.
OUT_RULE = ("geoauv replaces only the files geoauv wrote (those listed in DIR/"
            f"{MANIFEST}) and keeps every other file in DIR; a file of yours with the name "
            "of a new result, or a non-empty folder without that list, is refused (exit 2) "
            "unless --force is given, and a regular file in the way, the current, home or "
            "a root folder never are. One geoauv at a time writes into DIR.")

T = TypeVar("T")

#: Output folders the caller allowed to replace without a manifest (``--force``).
_FORCED: ContextVar[frozenset[Path]] = ContextVar("geoauv_forced_outputs", default=frozenset())


class OutputError(InputError):
    """An output path that geoauv refuses to write or replace (the message says why)."""


# ---------------------------------------------------------------------------- JSON
def finite_json(x: Any, *, strict: bool = False) -> Any:
    """JSON-ready copy: numpy scalars and arrays converted, non-finite floats as None,
    −0.0 as 0.0 (every other number at full precision).

    Parameters
    ----------
    x : data made of mappings, lists / tuples, numpy arrays and scalars, numbers,
        strings and None.
    strict : raise ``TypeError`` for any other object (default: keep it as it is, for
        ``json`` to judge).

    Returns
    -------
    Any
        The same data with plain Python containers and numbers.
    """
    import numpy as np

    if isinstance(x, Mapping):
        return {str(k): finite_json(v, strict=strict) for k, v in x.items()}
    if isinstance(x, list | tuple):
        if x and all(type(v) is float for v in x):        # a row of plain floats at once
            return [v + 0.0 if v - v == 0.0 else None for v in x]  # inf − inf, NaN: not 0
        return [finite_json(v, strict=strict) for v in x]
    if isinstance(x, np.ndarray):
        # numbers converted by numpy as a whole, not one call per value
        if x.dtype.kind in "biu":
            return x.tolist()
        if x.dtype.kind == "f":
            x = x + 0.0                                 # −0.0 is written 0.0
            finite = np.isfinite(x)
            if finite.all():
                return x.tolist()
            out = x.astype(object)
            out[~finite] = None
            return out.tolist()
        return finite_json(x.tolist(), strict=strict)
    if isinstance(x, bool | np.bool_):
        return bool(x)
    if isinstance(x, int | np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        v = float(x)
        return v + 0.0 if math.isfinite(v) else None      # + 0.0: −0.0 is written 0.0
    if strict and not (x is None or isinstance(x, str)):
        raise TypeError(f"cannot write {type(x).__name__} as JSON")
    return x


def json_text(doc: Any, *, indent: int | None = 1) -> str:
    """``doc`` as JSON text (:func:`finite_json` first, so NaN and inf become null),
    ending with a newline.

    Parameters
    ----------
    doc : JSON-like data.
    indent : as for :func:`json.dumps`.

    Returns
    -------
    str
        The text.
    """
    return json.dumps(finite_json(doc), indent=indent, allow_nan=False) + "\n"


# ---------------------------------------------------------------------------- files
def write_atomically(path: str | os.PathLike[str], writer: Callable[[Path], None]) -> Path:
    """Write a file through a temporary name in the same folder, then move it in place.

    The file is flushed to disk and made readable by everyone (mode 0644, like a file
    written with ``open``) before the move.  A failure leaves the previous file (if
    any) untouched and no partial file behind.

    Parameters
    ----------
    path : the file to write (its folder is created).
    writer : ``writer(tmp)`` writes the content to the temporary path ``tmp``.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        writer(Path(tmp))
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically.

    Parameters
    ----------
    path : the file to write.
    text : its content.

    Returns
    -------
    Path
        ``path``.
    """
    def writer(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)

    return write_atomically(path, writer)


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically.

    Parameters
    ----------
    path : the file to write.
    data : its content.

    Returns
    -------
    Path
        ``path``.
    """
    def writer(tmp: Path) -> None:
        tmp.write_bytes(data)

    return write_atomically(path, writer)


def write_json(path: str | os.PathLike[str], doc: Any, *, indent: int | None = 1) -> Path:
    """Write ``doc`` as JSON (:func:`json_text`: non-finite numbers as null) atomically.

    Parameters
    ----------
    path : the file to write.
    doc : JSON-like data (numpy arrays and scalars allowed).
    indent : as for :func:`json.dumps`.

    Returns
    -------
    Path
        ``path``.
    """
    return write_text(path, json_text(doc, indent=indent))


def write_csv(path: str | os.PathLike[str], header: Sequence[str], rows: Any, *,
              digits: int = 10) -> Path:
    """Write a numeric table as CSV atomically: one header line, then one line per row,
    each number with ``digits`` significant digits (``nan`` / ``inf`` as such).

    Parameters
    ----------
    path : the file to write.
    header : the column names.
    rows : (n, len(header)) numbers.
    digits : significant digits.

    Returns
    -------
    Path
        ``path``.
    """
    form = f"{{:.{digits}g}}"
    lines = [",".join(header)] + [",".join(form.format(float(x)) for x in row) for row in rows]
    return write_text(path, "\n".join(lines) + "\n")


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _file_record(path: Path) -> Path:
    return path.parent / f".{path.name}{MANIFEST}"


def is_geoauv_file(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a regular file exactly as geoauv wrote it: its hidden record
    (``.NAME.geoauv-output.json`` beside it, :func:`record_output_file`) holds the file's
    SHA-256.  A file changed since, or one that merely looks like geoauv's, is not.

    Parameters
    ----------
    path : the file.

    Returns
    -------
    bool
        True when geoauv wrote it and nobody changed it since.
    """
    p = Path(path)
    if p.is_symlink() or not p.is_file():
        return False
    try:
        doc = json.loads(_file_record(p).read_text(encoding="utf-8"))
        return (isinstance(doc, dict) and doc.get("written_by") == "geoauv"
                and doc.get("file") == p.name and doc.get("sha256") == _sha256(p))
    except (OSError, ValueError):
        return False


def record_output_file(path: str | os.PathLike[str], command: str) -> Path:
    """Record that geoauv wrote the file ``path`` (a hidden ``.NAME.geoauv-output.json``
    beside it with the file's SHA-256), so that the next run may overwrite it.

    Parameters
    ----------
    path : the file just written.
    command : the command that wrote it.

    Returns
    -------
    Path
        The record's path.
    """
    p = Path(path)
    doc = {"written_by": "geoauv", "command": command, "version": __version__,
           "file": p.name, "sha256": _sha256(p),
           "note": f"geoauv overwrites {p.name} on the next run only while it is unchanged"}
    return write_json(_file_record(p), doc)


def check_output_file(path: str | os.PathLike[str], *, field: str = "--out",
                      force: bool = False, size: float | None = None) -> Path:
    """Check, before any work, that ``path`` may be written as one output file.

    Refused (:class:`OutputError`): an empty path, an existing folder (or anything that
    is not a regular file), an existing regular file that geoauv did not write or that
    was changed since (:func:`is_geoauv_file`) unless ``force``, and a location that is
    not writable or has less than ``size`` bytes free.

    Parameters
    ----------
    path : the file to be written.
    field : the option or field named in the error message.
    force : overwrite any existing regular file.
    size : the estimated size of the file, bytes (checked against the free space).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OutputError
        when the file may not be written.
    """
    text = os.fspath(path)
    if not str(text).strip():
        raise OutputError(f"{field}: expected a file name, found an empty path")
    p = Path(path)
    if p.is_symlink() or p.exists():
        if not p.is_file():
            raise OutputError(f"{field}: expected a file name, found the existing "
                              f"{_kind(p)} {p} (geoauv never replaces it)")
        if not force and not is_geoauv_file(p):
            raise OutputError(f"{field}: {p} exists and is not a file geoauv wrote (or it "
                              "was changed since); refusing to overwrite it (pass --force "
                              "to replace it)")
    _check_room(p.absolute(), field, size)
    return p


def _kind(p: Path) -> str:
    if p.is_symlink():
        return "symbolic link"
    if p.is_dir():
        return "folder"
    if p.is_file():
        return "file"
    return "special file"


def _check_room(target: Path, field: str, size: float | None) -> None:
    """Refuse a location whose nearest existing folder is not writable or lacks
    ``size`` bytes."""
    from ._validate import size_text

    anc = target.parent
    while not (anc.exists() or anc.is_symlink()) and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise OutputError(f"{field}: cannot create {target}: {anc} is a {_kind(anc)}, "
                          "not a folder")
    if not os.access(anc, os.W_OK | os.X_OK):
        why = "permission denied"
        try:
            if os.statvfs(anc).f_flag & os.ST_RDONLY:
                why = "read-only file system"
        except (OSError, AttributeError):
            pass
        raise OutputError(f"{field}: cannot write {target}: {anc} is not writable ({why})")
    if size:
        try:
            free = shutil.disk_usage(anc).free
        except OSError:
            return
        if free < size:
            raise OutputError(f"{field}: {target} needs about {size_text(size)}, but "
                              f"{anc} has {size_text(free)} free; free some space or "
                              "choose another place")


# ---------------------------------------------------------------------------- folders
def _read_manifest(folder: Path) -> dict[str, Any] | None:
    if folder.is_symlink() or not folder.is_dir():
        return None
    try:
        doc = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and doc.get("written_by") == "geoauv" else None


def is_geoauv_output(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a folder (not a link) holding a geoauv manifest.

    Parameters
    ----------
    path : the folder.

    Returns
    -------
    bool
        True when geoauv wrote it (:data:`MANIFEST` names geoauv).
    """
    return _read_manifest(Path(path)) is not None


def owned_files(path: str | os.PathLike[str]) -> frozenset[str] | None:
    """The files (relative POSIX paths) the manifest of the folder ``path`` says geoauv
    wrote; None for a folder without a manifest or with one that lists none (written by
    geoauv before manifests listed their files).

    Parameters
    ----------
    path : the folder.

    Returns
    -------
    frozenset of str or None
        The listed files, without the manifest itself.
    """
    doc = _read_manifest(Path(path))
    files = None if doc is None else doc.get("files")
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        return None
    return frozenset(files)


def _entries(folder: Path) -> tuple[list[str], list[str]]:
    """(files, folders) under ``folder`` as relative POSIX paths, links not followed:
    every entry that is not a real folder counts as a file."""
    files: list[str] = []
    dirs: list[str] = []
    stack = [(folder, "")]
    while stack:
        here, rel = stack.pop()
        try:
            items = sorted(os.scandir(here), key=lambda e: e.name)
        except OSError:
            continue
        for item in items:
            sub = f"{rel}{item.name}"
            try:
                is_dir = item.is_dir(follow_symlinks=False)
            except OSError:
                is_dir = False
            if is_dir:
                dirs.append(sub)
                stack.append((Path(item.path), sub + "/"))
            else:
                files.append(sub)
    return sorted(files), sorted(dirs)


def _user_files(folder: Path, new: Iterable[str] = ()) -> tuple[list[str], list[str]]:
    """(files, empty folders) of the existing output ``folder`` that geoauv did not write:
    everything its manifest does not list (for a manifest without a list, everything
    but the files the new run writes under the same names)."""
    files, dirs = _entries(folder)
    listed = owned_files(folder)
    owned = set(listed) if listed is not None else set(new) & set(files)
    owned.add(MANIFEST)
    user = [f for f in files if f not in owned]
    empty = [d for d in dirs if not any(f.startswith(d + "/") for f in files)
             and not any(e.startswith(d + "/") for e in dirs)]
    return user, empty


def _clashes(kept: Iterable[str], new: Iterable[str]) -> list[str]:
    """The kept paths that a new file would overwrite (the same path, or one a folder of
    the other)."""
    new = set(new)
    prefixes = {"/".join(n.split("/")[:k]) for n in new for k in range(1, n.count("/") + 1)}
    return sorted(k for k in kept if k in new or k in prefixes
                  or any(n.startswith(k + "/") for n in new))


def _protected(p: Path) -> str | None:
    """Why ``p`` may never be replaced, even with force (None if it may)."""
    try:
        resolved = p.resolve()
        cwd, home = Path.cwd().resolve(), Path.home().resolve()
        if resolved == cwd:
            return "the current folder"
        if resolved == home:
            return "the home folder"
        if resolved == Path(resolved.anchor):
            return "a root folder"
        if cwd.is_relative_to(resolved):
            return "a folder holding the current folder"
        if home.is_relative_to(resolved):
            return "a folder holding the home folder"
    except (OSError, RuntimeError):
        return "a path that cannot be resolved"
    return None


def _forced(out: Path, force: bool) -> bool:
    return force or out in _FORCED.get()


def check_output_dir(out_dir: str | os.PathLike[str], *, field: str = "--out",
                     force: bool = False, expected: Iterable[str] = (),
                     size: float | None = None) -> Path:
    """Check, before any work, that ``out_dir`` may be written as an output folder.

    Accepted: a path that does not exist yet, an empty folder, or a folder with the
    geoauv manifest in which no file geoauv did not write has the name of one of the
    ``expected`` new files; with ``force`` (or inside :func:`allow_replacing`) also any
    other folder (its files are kept; those with the names of new files are replaced)
    except the current or home folder, a root folder, one holding the current or home
    folder, a top-level folder or a mount point.  The location must be writable with
    ``size`` bytes free.

    Parameters
    ----------
    out_dir : the output folder.
    field : the option or field named in the error message.
    force : allow writing into a folder without the manifest, replacing its files of
        the same names as new ones.
    expected : the relative paths of the files the command will write (checked against
        the files geoauv did not write).
    size : the estimated size of the new files, bytes.

    Returns
    -------
    Path
        The absolute path.

    Raises
    ------
    OutputError
        naming ``field``: an empty path, a regular file or link in the way, a protected or
        unwritable location, a folder not written by geoauv (without ``force``), a file of
        the user's in the way of a new one (without ``force``).
    """
    text = os.fspath(out_dir)
    if not str(text).strip():
        raise OutputError(f"{field}: expected a folder name, found an empty path")
    p = Path(out_dir)
    out = p.absolute()
    if p.is_symlink() or p.exists():
        if p.is_symlink() or not p.is_dir():
            raise OutputError(f"{field}: expected a folder, found the existing {_kind(p)} "
                              f"{p} (geoauv never replaces it)")
        why = _protected(p)
        if why is not None:
            raise OutputError(f"{field}: {p} is {why}; geoauv never writes its results "
                              "there (give the name of a new folder, such as out)")
        forced = _forced(out, force)
        if is_geoauv_output(p):
            clash = _clashes(_user_files(p, expected)[0], expected)
            if clash and not forced:
                raise OutputError(
                    f"{field}: {p / clash[0]} is not a file geoauv wrote (it is not listed in "
                    f"{MANIFEST}) and a new result has its name; move it away, or pass "
                    "--force to replace it")
        else:
            try:
                empty = not any(p.iterdir())
            except OSError as exc:
                raise OutputError(f"{field}: cannot read the folder {p}: "
                                  f"{exc.strerror or exc}") from None
            if not empty:
                resolved = p.resolve()
                if resolved.parent == Path(resolved.anchor) or resolved.is_mount():
                    raise OutputError(f"{field}: {p} is a top-level folder or a mount point "
                                      "not written by geoauv; geoauv never writes into it, "
                                      "even with --force")
                if not forced:
                    raise OutputError(f"{field}: {p} is an existing folder with files not "
                                      "written by geoauv; refusing to write into it (choose "
                                      "a new or empty folder, or pass --force to add the "
                                      "results to it, replacing its files of the same names)")
    _check_room(out, field, size)
    return out


# ---------------------------------------------------------------------------- notes
#: Where the folder rules report what they did (a restored or kept folder); None: nowhere.
_NOTICE: ContextVar[Callable[[str], None] | None] = ContextVar("geoauv_output_notice",
                                                               default=None)


@contextmanager
def output_notices(callback: Callable[[str], None] | None) -> Iterator[None]:
    """Within this block, the folder rules report to ``callback`` what they did besides
    writing: previous results restored after a kill, leftovers they kept.

    Parameters
    ----------
    callback : receives one sentence per event (None: drop them).

    Yields
    ------
    None
        Inside the block the notices go to ``callback``.
    """
    token = _NOTICE.set(callback)
    try:
        yield
    finally:
        _NOTICE.reset(token)


def _notice(text: str) -> None:
    callback = _NOTICE.get()
    if callback is not None:
        callback(text)


# ---------------------------------------------------------------------------- paths shown
#: (hidden build folder, the folder it becomes) of the builds in progress
_BUILDING: ContextVar[tuple[tuple[Path, Path], ...]] = ContextVar("geoauv_building",
                                                                 default=())


def display_path(path: str | os.PathLike[str]) -> Path:
    """The path a user should see for ``path``: inside a folder being built aside
    (:func:`build_then_replace`) the same place in the folder it becomes.

    Parameters
    ----------
    path : a path, possibly inside a hidden ``.NAME.new-*`` build folder.

    Returns
    -------
    Path
        The path in the user's folder (``path`` itself when it is not in a build).
    """
    p = Path(path)
    changed = True
    while changed:
        changed = False
        for tmp, out in _BUILDING.get():
            for base in (tmp, tmp.absolute()):
                if p == base or p.is_relative_to(base):
                    p = out / p.relative_to(base)
                    changed = True
                    break
            if changed:
                break
    return p


def _rename_in_error(exc: BaseException) -> None:
    """Show the user's folder instead of the hidden build folder in an OSError."""
    if isinstance(exc, OSError):
        for attr in ("filename", "filename2"):
            name = getattr(exc, attr, None)
            if isinstance(name, str):
                setattr(exc, attr, str(display_path(name)))


# ---------------------------------------------------------------------------- one writer
#: lock file → [open descriptor, depth] of the output locks this process holds
_HELD: dict[Path, list[Any]] = {}


def _lock_path(out: Path) -> Path:
    return out.parent / f".{out.name}{LOCK_SUFFIX}"


def _make_parents(folder: Path, field: str) -> list[Path]:
    """Create ``folder`` and its missing parents; returns the ones created."""
    missing: list[Path] = []
    p = folder
    while not (p.exists() or p.is_symlink()) and p != p.parent:
        missing.append(p)
        p = p.parent
    for q in reversed(missing):
        try:
            q.mkdir()
        except FileExistsError:
            pass
        except OSError as exc:
            raise OutputError(f"{field}: cannot create the folder {q}: "
                              f"{exc.strerror or exc}") from None
    return missing


def _holder(lock: Path) -> str:
    try:
        words = lock.read_text(encoding="utf-8").split()
    except (OSError, ValueError):
        return ""
    return f" (pid {words[0]})" if words and words[0].isdigit() else ""


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:
        return False
    return True


def _take_lock(lock: Path, out: Path, field: str) -> int:
    """Open and lock ``lock``; refuse when another process holds it."""
    def busy() -> OutputError:
        return OutputError(f"{field}: another geoauv{_holder(lock)} is writing {out}; wait "
                           "for it to finish or choose another folder")

    while True:
        try:
            flags = os.O_RDWR | os.O_CREAT | (0 if fcntl is not None else os.O_EXCL)
            fd = os.open(lock, flags, 0o644)
        except FileExistsError:
            # no flock (Windows): the lock file is created exclusively, and one whose
            # process is gone is stale
            words = _holder(lock).strip(" ()").split()
            pid = int(words[-1]) if words and words[-1].isdigit() else None
            if pid is not None and _pid_alive(pid):
                raise busy() from None
            lock.unlink(missing_ok=True)
            continue
        except OSError as exc:
            raise OutputError(f"{field}: cannot write next to {out}: {exc.strerror or exc}"
                              ) from None
        if fcntl is None:
            return fd
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            raise busy() from None
        try:                                # the holder before us may have removed it
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)


@contextmanager
def output_lock(out_dir: str | os.PathLike[str], *, field: str = "--out",
                command: str = "geoauv") -> Iterator[Path]:
    """Hold the one-writer lock of the output ``out_dir`` for the block.

    The lock is the file ``.NAME.geoauv-lock`` beside ``out_dir`` (its parent folders are
    created, and removed again if they are still empty at the end), locked with
    ``flock`` and holding the process id; the kernel releases it when the process ends
    however it ends, so a lock left by a killed run is stale and taken over.  Without
    ``flock`` the file is created exclusively and a file whose process is gone is stale.
    The same process may take it again (nested calls).

    Parameters
    ----------
    out_dir : the output folder or file.
    field : the option named in the error message.
    command : written into the lock file beside the process id.

    Yields
    ------
    Path
        The absolute ``out_dir``.

    Raises
    ------
    OutputError
        "another geoauv (pid N) is writing DIR", or the folder cannot be written.
    """
    out = Path(out_dir).absolute()
    lock = _lock_path(out)
    held = _HELD.get(lock)
    if held is not None:
        held[1] += 1
        try:
            yield out
        finally:
            held[1] -= 1
        return
    created = _make_parents(out.parent, field)
    try:
        fd = _take_lock(lock, out, field)
    except BaseException:
        _remove_empty(created)
        raise
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()} {command}\n".encode())
    except OSError:
        pass
    _HELD[lock] = [fd, 1]
    try:
        yield out
    finally:
        del _HELD[lock]
        lock.unlink(missing_ok=True)            # still locked: nobody else removes it
        os.close(fd)
        _remove_empty(created)


def _remove_empty(folders: Iterable[Path]) -> None:
    for q in folders:                           # deepest first
        try:
            q.rmdir()
        except OSError:
            break


# ---------------------------------------------------------------------------- after a kill
def _leftovers(out: Path, kind: str) -> list[Path]:
    parent = out.parent
    if not parent.is_dir():
        return []
    found = [p for p in parent.glob(f".{glob.escape(out.name)}.{kind}-*")
             if p.is_dir() and not p.is_symlink()]
    return sorted(found, key=lambda p: (p.stat().st_mtime, p.name))


def restore_interrupted(out_dir: str | os.PathLike[str]) -> Path | None:
    """Put back the results a killed run left aside: when ``out_dir`` is missing and a
    hidden ``.NAME.old-*`` (the previous results, moved aside for the swap) or a finished
    ``.NAME.new-*`` beside it carries the geoauv manifest, the newest such folder becomes
    ``out_dir`` again (reported through :func:`output_notices`).

    Parameters
    ----------
    out_dir : the output folder.

    Returns
    -------
    Path or None
        The folder restored from, or None.
    """
    out = Path(out_dir).absolute()
    if out.exists() or out.is_symlink():
        return None
    olds = [p for p in _leftovers(out, "old") if is_geoauv_output(p)]
    news = [p for p in _leftovers(out, "new")
            if (_read_manifest(p) or {}).get("state") == "complete"]
    for p in (olds or news)[::-1]:
        try:
            os.replace(p, out)
        except OSError:
            continue
        what = ("the previous results" if p in olds else
                "the finished results of an interrupted run")
        _notice(f"{what} of {out} were left in {p.name} by a run that was killed; "
                f"restored them to {out}")
        return p
    return None


def _twin(path: Path, other: Path) -> bool:
    """Whether ``other`` holds the same file as ``path`` (a hard link, or a copy with
    the same content and kind)."""
    try:
        if not (other.exists() or other.is_symlink()):
            return False
        a, b = os.lstat(path), os.lstat(other)
        if (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino):
            return True
        if stat.S_ISLNK(a.st_mode) and stat.S_ISLNK(b.st_mode):
            return os.readlink(path) == os.readlink(other)
        if not (stat.S_ISREG(a.st_mode) and stat.S_ISREG(b.st_mode)) or a.st_size != b.st_size:
            return False
        return _sha256(path) == _sha256(other)
    except OSError:
        return False


def _discard(folder: Path, reference: Path | None, owned: Iterable[str] | None = None,
             replaced: Iterable[str] = ()) -> list[str]:
    """Remove from ``folder`` what geoauv wrote (``owned``, default its manifest's list),
    the files ``replaced`` on purpose (``--force``) and every file that ``reference``
    also holds at the same place (the user's files carried over); returns what is left
    (then the folder stays, with its manifest)."""
    listed = owned_files(folder) if owned is None else frozenset(owned)
    drop = set(listed or ()) | set(replaced)
    files, dirs = _entries(folder)
    left = []
    for rel in files:
        if rel == MANIFEST:
            continue
        path = folder / rel
        if rel in drop or (reference is not None and _twin(path, reference / rel)):
            try:
                path.unlink()
            except OSError:
                left.append(rel)
        else:
            left.append(rel)
    for rel in sorted(dirs, key=lambda d: -d.count("/")):
        try:
            (folder / rel).rmdir()
        except OSError:
            pass
    if not left:
        (folder / MANIFEST).unlink(missing_ok=True)
        try:
            folder.rmdir()
        except OSError:
            left = _entries(folder)[0] or ["(an entry that cannot be removed)"]
    return left


def clean_leftovers(out_dir: str | os.PathLike[str]) -> list[Path]:
    """Remove the ``.NAME.new-*`` / ``.NAME.old-*`` siblings of ``out_dir`` that
    interrupted runs left, but only what geoauv wrote in them: a build that never
    finished is geoauv's alone; in a finished build or a previous folder only the files
    its manifest lists and those ``out_dir`` also holds go.  A sibling without the
    manifest is never touched; one left with other files in it is kept and reported.

    Parameters
    ----------
    out_dir : the output folder whose siblings are looked at.

    Returns
    -------
    list of Path
        The folders removed.
    """
    out = Path(out_dir).absolute()
    reference = out if out.is_dir() and not out.is_symlink() else None
    removed: list[Path] = []
    for kind in ("new", "old"):
        for p in _leftovers(out, kind):
            try:
                empty = not any(p.iterdir())
            except OSError:
                continue
            doc = _read_manifest(p)
            if empty:
                p.rmdir()
                removed.append(p)
                continue
            if doc is None:
                continue
            if kind == "new" and doc.get("state") != "complete":
                # a build that never finished: only geoauv wrote into it
                shutil.rmtree(p, ignore_errors=True)
                removed.append(p)
                continue
            left = _discard(p, reference)
            if left:
                _notice(f"kept {p} (left by an interrupted run): it holds {len(left)} "
                        f"file(s) geoauv did not write or cannot match, e.g. {left[0]}")
            else:
                removed.append(p)
    return removed


# ---------------------------------------------------------------------------- the swap
def _write_manifest(folder: Path, command: str, files: Sequence[str] | None = None) -> None:
    doc: dict[str, Any] = {
        "written_by": "geoauv", "command": command, "version": __version__,
        "state": "building" if files is None else "complete",
        "note": "geoauv replaces the files listed here on the next run into this folder "
                "and keeps every other file",
        "files": [] if files is None else list(files)}
    write_json(folder / MANIFEST, doc, indent=1)


@contextmanager
def allow_replacing(*paths: str | os.PathLike[str]) -> Iterator[None]:
    """Within this block, :func:`build_then_replace` may write into these folders even
    without a manifest, replacing files of the user's with the names of new ones (what
    ``--force`` means); never a file, the current, home or a root folder.

    Parameters
    ----------
    *paths : the folders allowed.

    Yields
    ------
    None
        Inside the block the folders may be replaced.
    """
    token = _FORCED.set(_FORCED.get() | {Path(p).absolute() for p in paths})
    try:
        yield
    finally:
        _FORCED.reset(token)


def _carry_over(src: Path, dst: Path) -> None:
    """Give the user's file ``src`` a second name ``dst`` (a hard link; a copy where the
    file system has none)."""
    dst.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(src, dst, follow_symlinks=False)
        return
    except OSError:
        pass
    if src.is_symlink():
        os.symlink(os.readlink(src), dst)
    elif src.is_file():
        shutil.copy2(src, dst)
    else:
        raise OutputError(f"--out: cannot keep the special file {src} in the new results "
                          "(move it out of the folder)")


def replace_directory(build: str | os.PathLike[str], out_dir: str | os.PathLike[str], *,
                      owned: Iterable[str] | None = None,
                      replaced: Iterable[str] = ()) -> list[str]:
    """Move the finished folder ``build`` to ``out_dir``, replacing what was there.

    An existing ``out_dir`` is first renamed aside (``.NAME.old-*``); if the final rename
    fails it is put back.  Once the new folder is in place, the old one loses what geoauv
    wrote (``owned``, default the files its manifest lists), the files ``replaced`` on
    purpose, and every file the new folder also holds (the user's files, carried over by
    :func:`build_then_replace`); anything else stays in the hidden folder (reported).
    This does not check whether ``out_dir`` may be replaced: :func:`build_then_replace`
    does.

    Parameters
    ----------
    build : the finished folder (a sibling of ``out_dir``).
    out_dir : the folder it replaces.
    owned : the relative paths of the old folder's files geoauv wrote.
    replaced : files of the user's the new folder replaces (``--force``).

    Returns
    -------
    list of str
        The files left in the hidden old folder (empty: it is gone).
    """
    build, out_dir = Path(build), Path(out_dir)
    backup = None
    if out_dir.exists() or out_dir.is_symlink():
        backup = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.old-", dir=out_dir.parent))
        backup.rmdir()
        os.replace(out_dir, backup)
    try:
        os.replace(build, out_dir)
    except BaseException:
        if backup is not None:
            os.replace(backup, out_dir)
        raise
    if backup is None:
        return []
    if backup.is_symlink() or not backup.is_dir():
        backup.unlink(missing_ok=True)
        return []
    left = _discard(backup, out_dir, owned, replaced)
    if left:
        _notice(f"kept {backup}: {len(left)} file(s) appeared in {out_dir} during the run "
                f"and are not in the new results, e.g. {left[0]}")
    return left


def build_then_replace(out_dir: str | os.PathLike[str], build: Callable[[Path], T], *,
                       command: str = "run", force: bool = False,
                       expected: Iterable[str] = (), size: float | None = None) -> T:
    """Build an output folder aside and swap it in, keeping every file of the user's.

    Under the folder's one-writer lock (:func:`output_lock`): results a killed run left
    aside are restored (:func:`restore_interrupted`), ``out_dir`` is checked
    (:func:`check_output_dir`), then a fresh hidden sibling ``.NAME.new-*`` gets a
    manifest naming ``command`` (first, so that a leftover of a killed run is
    recognisable) and ``build(tmp)`` fills it.  When ``build`` returns, the manifest
    lists every file it wrote, the files of the existing ``out_dir`` that geoauv did not
    write are carried over (hard links, so they are never without a name), and the new
    folder replaces the old one (:func:`replace_directory`).  A file of the user's with
    the name of a new one is refused (:class:`OutputError` naming it) unless ``force``.
    On any exception the sibling is removed and ``out_dir`` stays as it was; errors and
    :func:`display_path` name ``out_dir``, never the hidden folder.  Other leftovers of
    interrupted runs beside it are cleaned once the new folder is in place
    (:func:`clean_leftovers`).

    Parameters
    ----------
    out_dir : the output folder.
    build : ``build(tmp)`` writes the folder's files into ``tmp``.
    command : the command named in the manifest.
    force : allow writing into a folder without the manifest and replacing the user's
        files of the same names as new ones.
    expected : the files the build will write (checked before it starts).
    size : the estimated size of the new files, bytes (checked before it starts).

    Returns
    -------
    object
        What ``build`` returns.
    """
    with output_lock(out_dir, command=command) as out:
        forced = _forced(out, force)
        restore_interrupted(out)
        check_output_dir(out, force=forced, expected=expected, size=size)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.new-", dir=out.parent))
        token = _BUILDING.set((*_BUILDING.get(), (tmp, out)))
        keep = False
        try:
            _write_manifest(tmp, command)
            result = build(tmp)
            new = [f for f in _entries(tmp)[0] if f != MANIFEST]
            _write_manifest(tmp, command, new)
            owned: Iterable[str] | None = None
            replaced: list[str] = []
            if out.is_dir() and not out.is_symlink():
                check_output_dir(out, force=forced)     # nothing else appeared meanwhile
                listed = owned_files(out)
                user, empty = _user_files(out, new)
                owned = listed if listed is not None else set(new) & set(_entries(out)[0])
                replaced = _clashes(user, new)
                if replaced and not forced:
                    keep = True                         # finished work is never thrown away
                    raise OutputError(
                        f"--out: {out / replaced[0]} is not a file geoauv wrote (it is not "
                        f"listed in {MANIFEST}) and a new result has its name; the new "
                        f"results are in {tmp} (move them, or the file, away; --force "
                        "replaces it)")
                for rel in user:
                    if rel not in replaced:
                        _carry_over(out / rel, tmp / rel)
                for rel in empty:
                    if not _clashes([rel], new):
                        (tmp / rel).mkdir(parents=True, exist_ok=True)
            os.chmod(tmp, 0o755)
            replace_directory(tmp, out, owned=owned, replaced=replaced)
        except BaseException as exc:
            if not keep:
                _rename_in_error(exc)
                shutil.rmtree(tmp, ignore_errors=True)
            raise
        finally:
            _BUILDING.reset(token)
        clean_leftovers(out)
    return result

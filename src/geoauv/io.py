"""File output, written once: atomic file writes, the build-then-swap folder replacement,
the rule for what ``--out`` may replace, and JSON cleaning.

This module sits at the bottom of the package (it imports only :mod:`geoauv.errors` and
:mod:`geoauv._version`), so every layer that writes files uses it: :func:`write_atomically`
(any writer), :func:`write_text`, :func:`write_bytes` and :func:`write_json` for whole
files, :func:`build_then_replace` for folders.

The ``--out`` rule
------------------
geoauv never deletes what it did not write.  A folder geoauv writes carries a small
manifest, :data:`MANIFEST` (``.geoauv-output.json``: the command and the geoauv
version).  An existing output folder is replaced only when it has that manifest; an
existing folder without it (user files, ``.``, ``~``), an empty path, or a regular file
in the way is refused with :class:`OutputError` (exit code 2 in the CLI).  ``force=True``
(``--force``) allows replacing a folder without the manifest, never a regular file, the
current, home, a root, top-level or mount-point folder, or a folder holding the current
one.  A single output file (``simulate --out FILE.csv``) is overwritten only when it
starts like a file geoauv writes (``signature``), or with ``force``.

Folders are built in a hidden sibling ``.NAME.new-XXXX`` and swapped in at the end (the
previous folder goes to ``.NAME.old-XXXX`` and is deleted once the new one is in place),
so a failed run leaves the previous results as they were.  A run killed between the two
steps (SIGTERM, power loss) can leave such siblings behind; the next run into the same
place removes them, but only those that carry the manifest (or are empty), so a user's
folder that happens to match the pattern is never touched.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import Any, TypeVar

from ._version import __version__
from .errors import InputError

__all__ = ["MANIFEST", "OUT_RULE", "OutputError", "allow_replacing", "build_then_replace",
           "check_output_dir", "check_output_file", "clean_leftovers", "finite_json",
           "is_geoauv_output", "json_text", "replace_directory", "write_atomically",
           "write_bytes", "write_csv", "write_json", "write_text"]

#: Name of the manifest file marking a folder written by geoauv.
MANIFEST = ".geoauv-output.json"

#: The ``--out`` rule in one sentence, for every command's ``--help``.
OUT_RULE = ("An existing output is replaced only if geoauv wrote it (a folder holding "
            f"{MANIFEST}); any other folder is refused (exit 2) unless --force is given, "
            "and a regular file in the way, the current, home or a root folder never are.")

T = TypeVar("T")

#: Output folders the caller allowed to replace without a manifest (``--force``).
_FORCED: ContextVar[frozenset[Path]] = ContextVar("geoauv_forced_outputs", default=frozenset())


class OutputError(InputError):
    """An output path that geoauv refuses to write or replace (the message says why)."""


# ---------------------------------------------------------------------------- JSON
def finite_json(x: Any, *, strict: bool = False) -> Any:
    """JSON-ready copy: numpy scalars and arrays converted, non-finite floats as None.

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
        return [finite_json(v, strict=strict) for v in x]
    if isinstance(x, np.ndarray):
        return finite_json(x.tolist(), strict=strict)
    if isinstance(x, bool | np.bool_):
        return bool(x)
    if isinstance(x, int | np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        v = float(x)
        return v if math.isfinite(v) else None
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


def check_output_file(path: str | os.PathLike[str], *, field: str = "--out",
                      signature: bytes | None = None, force: bool = False) -> Path:
    """Check that ``path`` may be written as one output file.

    Refused (:class:`OutputError`): an empty path, an existing folder (or anything that
    is not a regular file), and an existing regular file that does not start with
    ``signature`` (the first bytes of every file of this kind geoauv writes) unless
    ``force``.

    Parameters
    ----------
    path : the file to be written.
    field : the option or field named in the error message.
    signature : the first bytes of every file of this kind geoauv writes (None: no
        existing file may be overwritten without ``force``).
    force : overwrite any existing regular file.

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
        if not force and not (signature is not None and _starts_with(p, signature)):
            raise OutputError(f"{field}: {p} exists and was not written by geoauv; "
                              "refusing to overwrite it (pass --force to replace it)")
    return p


def _starts_with(path: Path, signature: bytes) -> bool:
    try:
        with open(path, "rb") as fh:
            return fh.read(len(signature)) == signature
    except OSError:
        return False


def _kind(p: Path) -> str:
    if p.is_symlink():
        return "symbolic link"
    if p.is_dir():
        return "folder"
    if p.is_file():
        return "file"
    return "special file"


# ---------------------------------------------------------------------------- folders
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
    p = Path(path)
    if p.is_symlink() or not p.is_dir():
        return False
    try:
        doc = json.loads((p / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and doc.get("written_by") == "geoauv"


def _protected(p: Path) -> str | None:
    """Why ``p`` may never be replaced, even with force (None if it may)."""
    try:
        resolved = p.resolve()
        if resolved == Path.cwd().resolve():
            return "the current folder"
        if resolved == Path.home().resolve():
            return "the home folder"
        if resolved == Path(resolved.anchor):
            return "a root folder"
        if Path.cwd().resolve().is_relative_to(resolved):
            return "a folder holding the current folder"
    except (OSError, RuntimeError):
        return "a path that cannot be resolved"
    return None


def check_output_dir(out_dir: str | os.PathLike[str], *, field: str = "--out",
                     force: bool = False) -> Path:
    """Check, before any work, that ``out_dir`` may be written as an output folder.

    Accepted: a path that does not exist yet, or an existing folder with the geoauv
    manifest; with ``force`` (or inside :func:`allow_replacing`) also any other folder
    except the current, home or a root folder and their parents, a top-level folder or a
    mount point.

    Parameters
    ----------
    out_dir : the output folder.
    field : the option or field named in the error message.
    force : allow replacing a folder without the manifest.

    Returns
    -------
    Path
        The absolute path.

    Raises
    ------
    OutputError
        naming ``field``: an empty path, a regular file or link in the way, any other
        existing folder.
    """
    text = os.fspath(out_dir)
    if not str(text).strip():
        raise OutputError(f"{field}: expected a folder name, found an empty path")
    p = Path(out_dir)
    out = p.absolute()
    if not (p.is_symlink() or p.exists()):
        return out
    if p.is_symlink() or not p.is_dir():
        raise OutputError(f"{field}: expected a folder, found the existing {_kind(p)} {p} "
                          "(geoauv never replaces it)")
    why = _protected(p)
    if why is not None:
        raise OutputError(f"{field}: {p} is {why}; geoauv never replaces it (give the name "
                          "of a new folder, such as out)")
    if is_geoauv_output(p):
        return out
    resolved = p.resolve()
    if resolved.parent == Path(resolved.anchor) or resolved.is_mount():
        raise OutputError(f"{field}: {p} is a top-level folder or a mount point not written "
                          "by geoauv; geoauv never replaces it, even with --force")
    if not (force or out in _FORCED.get()):
        what = "folder with files not written by geoauv" if any(p.iterdir()) else \
            "folder not written by geoauv"
        raise OutputError(f"{field}: {p} is an existing {what}; refusing to replace it "
                          "(choose a new folder, or pass --force to replace it)")
    return out


def clean_leftovers(out_dir: str | os.PathLike[str]) -> list[Path]:
    """Remove ``.NAME.new-*`` / ``.NAME.old-*`` siblings of ``out_dir`` left by an
    interrupted run; only those that are empty or carry the geoauv manifest.

    Parameters
    ----------
    out_dir : the output folder whose siblings are looked at.

    Returns
    -------
    list of Path
        The folders removed.
    """
    out = Path(out_dir).absolute()
    parent = out.parent
    removed: list[Path] = []
    if not parent.is_dir():
        return removed
    for pattern in (f".{out.name}.new-*", f".{out.name}.old-*"):
        for p in parent.glob(pattern):
            if p.is_symlink() or not p.is_dir():
                continue
            try:
                empty = not any(p.iterdir())
            except OSError:
                continue
            if empty or is_geoauv_output(p):
                shutil.rmtree(p, ignore_errors=True)
                removed.append(p)
    return removed


def _write_manifest(folder: Path, command: str) -> None:
    doc = {"written_by": "geoauv", "command": command, "version": __version__,
           "note": "geoauv replaces this folder as a whole on the next run into it"}
    write_json(folder / MANIFEST, doc, indent=1)


@contextmanager
def allow_replacing(*paths: str | os.PathLike[str]) -> Iterator[None]:
    """Within this block, :func:`build_then_replace` may replace these folders even
    without a manifest (what ``--force`` means); never a file, the current, home or a
    root folder.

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


def replace_directory(build: str | os.PathLike[str], out_dir: str | os.PathLike[str]) -> None:
    """Move the finished folder ``build`` to ``out_dir``, replacing what was there.

    An existing ``out_dir`` is first renamed aside and deleted only once the new folder
    is in place; if the final rename fails the old folder is put back.  This does not
    check whether ``out_dir`` may be replaced: :func:`build_then_replace` does.

    Parameters
    ----------
    build : the finished folder (a sibling of ``out_dir``).
    out_dir : the folder it replaces.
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
    if backup is not None:
        if backup.is_dir() and not backup.is_symlink():
            shutil.rmtree(backup, ignore_errors=True)
        else:
            backup.unlink(missing_ok=True)


def build_then_replace(out_dir: str | os.PathLike[str], build: Callable[[Path], T], *,
                       command: str = "run", force: bool = False) -> T:
    """Build an output folder aside and swap it in.

    ``out_dir`` is checked first (:func:`check_output_dir`: refused unless new, written
    by geoauv, or ``force``), leftovers of interrupted runs beside it are removed
    (:func:`clean_leftovers`), then a fresh hidden sibling folder gets the manifest
    naming ``command`` (first, so that a leftover of a killed run is recognisable),
    ``build(tmp)`` fills it, and it replaces ``out_dir`` when ``build`` returns.  On any
    exception the sibling is removed and ``out_dir`` stays as it was.

    Parameters
    ----------
    out_dir : the output folder.
    build : ``build(tmp)`` writes the folder's files into ``tmp``.
    command : the command named in the manifest.
    force : allow replacing a folder without the manifest.

    Returns
    -------
    object
        What ``build`` returns.
    """
    out = check_output_dir(out_dir, force=force)
    out.parent.mkdir(parents=True, exist_ok=True)
    clean_leftovers(out)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.new-", dir=out.parent))
    try:
        _write_manifest(tmp, command)
        result = build(tmp)
        check_output_dir(out, force=force)      # nothing appeared meanwhile
        os.chmod(tmp, 0o755)
        replace_directory(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return result

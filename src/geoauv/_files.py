"""Input files named on the command line, found and checked without heavy imports.

A vehicle is a preset name (a file of ``geoauv/vehicle/presets``) or the path of a TOML
file; a mission is the path of a TOML file.  :func:`preset_file`, :func:`locate_vehicle`
and :func:`check_input_file` are the one place that decides what such a name means and
what is wrong with it; the vehicle loader (:mod:`geoauv.vehicle.schema`) uses them, and
the command line calls :func:`check_vehicle_argument` / :func:`check_mission_argument`
before it imports numpy or the model, so that a bad name is answered at once.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

from ._validate import did_you_mean, fail
from .errors import MissionError, VehicleError

__all__ = ["check_input_file", "check_mission_argument", "check_vehicle_argument",
           "locate_vehicle", "looks_like_path", "preset_file", "preset_names",
           "presets_folder", "resolved"]


def presets_folder() -> Path:
    """The folder of the packaged vehicle presets (found without importing the vehicle
    package).

    Returns
    -------
    Path
        ``geoauv/vehicle/presets``.
    """
    spec = importlib.util.find_spec("geoauv.vehicle")
    if spec is None or not spec.submodule_search_locations:  # pragma: no cover
        raise VehicleError("vehicle: expected the packaged presets, found no "
                           "geoauv.vehicle package")
    return Path(list(spec.submodule_search_locations)[0]) / "presets"


def preset_names() -> list[str]:
    """The names of the packaged presets, sorted.

    Returns
    -------
    list of str
        Such as ``["bluerov2-heavy", "odin"]``.
    """
    return sorted(p.name[:-len(".toml")] for p in presets_folder().iterdir()
                  if p.name.endswith(".toml"))


def preset_file(name: str) -> Path:
    """The file of a packaged preset.

    Parameters
    ----------
    name : the preset's name (e.g. ``"odin"``).

    Returns
    -------
    Path
        The TOML file.

    Raises
    ------
    VehicleError
        No such preset (the message suggests a close name).
    """
    names = preset_names()
    if name not in names:
        hint = did_you_mean(name, names)
        fail("vehicle", f"a preset name ({', '.join(names)}){hint} or a path to a .toml file",
             repr(name), VehicleError)
    return presets_folder() / f"{name}.toml"


def looks_like_path(text: str) -> bool:
    """Whether a vehicle argument is a file path (it ends with ``.toml`` or holds a
    separator) rather than a preset name.

    Parameters
    ----------
    text : the argument.

    Returns
    -------
    bool
        True for a path.
    """
    return text.endswith(".toml") or os.sep in text or "/" in text


def locate_vehicle(name_or_path: str | os.PathLike[str], relative_to: Path | None) -> Path:
    """The file a vehicle argument names: a preset's file, or the path (relative to
    ``relative_to`` when given and the path is relative).

    Parameters
    ----------
    name_or_path : a preset name or a path.
    relative_to : the folder a relative path is taken from (None: the current one).

    Returns
    -------
    Path
        The file (not checked to exist).
    """
    if isinstance(name_or_path, os.PathLike) or looks_like_path(str(name_or_path)):
        path = Path(name_or_path)
        if relative_to is not None and not path.is_absolute():
            path = relative_to / path
        return path
    return preset_file(str(name_or_path))


def resolved(path: Path, field: str, error: type[VehicleError] | type[MissionError]
             = VehicleError) -> Path:
    """``path.resolve()``, with a symbolic-link loop or an unreadable path reported as
    ``error`` naming ``field``.

    Parameters
    ----------
    path : the path.
    field : the field named in the message.
    error : the exception class raised.

    Returns
    -------
    Path
        The resolved path.
    """
    try:
        return path.resolve()
    except (OSError, RuntimeError) as exc:      # "Symlink loop from ..." (RuntimeError)
        fail(field, "a file path without a loop of symbolic links",
             f"{path} ({' '.join(str(exc).split()) or type(exc).__name__})", error)
        raise AssertionError from None  # unreachable, for type checkers


def check_input_file(path: Path, field: str,
                     error: type[VehicleError] | type[MissionError] = VehicleError) -> Path:
    """Refuse a path that is not an existing regular file (a folder, a device, a pipe,
    a missing file, a loop of symbolic links).

    Parameters
    ----------
    path : the file.
    field : names a missing file in the message (``"vehicle"``, ``"mission"``).
    error : the exception class raised.

    Returns
    -------
    Path
        ``path``.
    """
    resolved(path, field, error)
    if not (path.exists() or path.is_symlink()):
        fail(field, "an existing .toml file", str(path), error)
    if not path.is_file():
        kind = ("a folder" if path.is_dir() else "a broken symbolic link" if path.is_symlink()
                else "a special file (device, pipe or socket)")
        fail(f"{path}", "a regular .toml file", kind, error)
    return path


def check_vehicle_argument(name_or_path: str, field: str = "vehicle") -> None:
    """Check a vehicle argument before anything is imported: a preset name, or an
    existing regular file.

    Parameters
    ----------
    name_or_path : the argument.
    field : the field named for a missing file.

    Raises
    ------
    VehicleError
        No such preset or file.
    """
    check_input_file(locate_vehicle(name_or_path, None), field)


def check_mission_argument(path: str | os.PathLike[str]) -> None:
    """Check a mission argument before anything is imported: an existing regular file.

    Parameters
    ----------
    path : the argument.

    Raises
    ------
    MissionError
        No such file, or not a regular file.
    """
    p = Path(path)
    resolved(p, "mission", MissionError)
    if not p.is_file():
        raise MissionError(f"mission: expected a TOML file, found no file at {p}"
                           if not p.exists() else
                           f"mission: expected a TOML file, found the "
                           f"{'folder' if p.is_dir() else 'special file'} {p}")

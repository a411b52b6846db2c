"""Vehicle description files: TOML → :class:`~geoauv.vehicle.model.Vehicle`.

The format is documented key by key in docs/vehicle-format.md.  In short: every
numeric value may be written bare or as an inline table ``{ value = ..., unit = ...,
source = ... | estimated = true, how = ... | derived = true, how = ... }``; the
provenance is stored in :attr:`Vehicle.provenance` under the dotted path of the field
(``"rigid_body.mass"``, ``"thrusters.T3.max"``).  A file may start from a preset with
``[vehicle] base = "odin"`` and override any value.

Every problem raises :class:`~geoauv.errors.VehicleError` with a one-line message
``<file>: <field>: expected <what>, found <what>``.
"""

from __future__ import annotations

import copy
import os
import re
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
from numpy.typing import NDArray

from .._files import locate_vehicle, looks_like_path, preset_file, preset_names, resolved
from .._validate import MAX_MAGNITUDE, as_array, as_float, check_keys, did_you_mean, fail
from ..errors import VehicleError
from .model import AXIS_NAMES, CommandMap, Provenance, QuadraticDamping, Thruster, Vehicle

__all__ = ["load_vehicle", "vehicle_from_dict", "list_presets", "preset_path", "UNITS",
           "MAX_MAGNITUDE", "MAX_THRUSTERS", "MAX_FILE_BYTES", "MAX_CONDITION"]

#: Most thrusters a vehicle may have (allocation, figures and reports stay usable).
MAX_THRUSTERS = 64
#: Largest vehicle file read (bytes).
MAX_FILE_BYTES = 16 * 1024 * 1024
#: Largest condition number of the metric G (ratio of its largest to smallest eigenvalue).
MAX_CONDITION = 1e12
#: Deepest nesting of arrays in a vehicle file (a matrix is 2 deep).
MAX_NESTING = 16
#: Physical ranges of the environment (m/s^2, kg/m^3).
MAX_GRAVITY = 100.0
MAX_DENSITY = 1e5

# --------------------------------------------------------------------------------------
# keys
# --------------------------------------------------------------------------------------
_PROV_KEYS = ("source", "estimated", "derived", "how")
_VALUE_KEYS = ("value", "unit", *_PROV_KEYS)
_TOP_KEYS = ("vehicle", "environment", "rigid_body", "added_mass", "damping", "thrusters")
_VEHICLE_KEYS = ("name", "description", "base")
_ENV_KEYS = ("density", "gravity")
_RIGID_KEYS = ("mass", "inertia", "cg", "cb", "weight", "buoyancy", "displaced_volume")
_ADDED_KEYS = ("diagonal", "matrix")
_DAMPING_KEYS = ("linear", "quadratic", "quadratic_table")
_QTABLE_KEYS = ("speed", "coefficient", *_PROV_KEYS)
_THRUSTER_KEYS = ("name", "position", "direction", "min", "max", "command", "power", "remove")
_COMMAND_KEYS = (
    "kind", "unit", "range", "command", "thrust", "coefficients", "deadband", *_PROV_KEYS
)

#: Mutually exclusive keys: when an overriding file gives one, the base's other goes.
_EXCLUSIVE: dict[tuple[str, ...], tuple[str, ...]] = {
    ("rigid_body",): ("buoyancy", "displaced_volume"),
    ("added_mass",): ("diagonal", "matrix"),
}

DEFAULT_DENSITY = 1000.0
DEFAULT_GRAVITY = 9.81

# --------------------------------------------------------------------------------------
# units
# --------------------------------------------------------------------------------------
#: Unit kind → (SI unit, {accepted spelling: factor to SI}); spellings are compared after
#: :func:`_normalise_unit` ("kg m^2" == "kg·m²" == "kg*m2").
UNITS: dict[str, tuple[str, dict[str, float]]] = {
    "mass": ("kg", {"kg": 1.0, "g": 1e-3}),
    "length": ("m", {"m": 1.0, "cm": 1e-2, "mm": 1e-3}),
    "inertia": ("kg m^2", {"kg m^2": 1.0, "g cm^2": 1e-7}),
    "density": ("kg/m^3", {"kg/m^3": 1.0, "g/cm^3": 1e3}),
    "acceleration": ("m/s^2", {"m/s^2": 1.0}),
    "force": ("N", {"N": 1.0, "kN": 1e3}),
    "volume": ("m^3", {"m^3": 1.0, "L": 1e-3, "l": 1e-3, "cm^3": 1e-6}),
    "mixed": ("SI", {"SI": 1.0}),
    "dimensionless": ("1", {"1": 1.0}),
    "speed": ("m/s", {"m/s": 1.0, "cm/s": 1e-2}),
    "angular_speed": ("rad/s", {"rad/s": 1.0, "deg/s": float(np.pi / 180.0)}),
    "quadratic_linear": ("kg/m", {"kg/m": 1.0, "N s^2/m^2": 1.0}),
    "quadratic_angular": (
        "kg m^2", {"kg m^2": 1.0, "N m s^2": 1.0, "N m s^2/rad^2": 1.0, "kg m^2/rad^2": 1.0}
    ),
    "volt": ("V", {"V": 1.0, "mV": 1e-3}),
    "normalised": ("normalised", {"normalised": 1.0, "normalized": 1.0, "1": 1.0}),
}

_COMMAND_UNITS = {"V": "volt", "normalised": "normalised"}


def _normalise_unit(text: str) -> str:
    s = text.strip()
    for a, b in (("²", "2"), ("³", "3"), ("^", ""), ("·", "."), ("⋅", "."), ("*", ".")):
        s = s.replace(a, b)
    s = re.sub(r"\s*/\s*", "/", s)
    s = re.sub(r"[\s.]+", ".", s)
    return s or "1"


# --------------------------------------------------------------------------------------
# context: field naming, errors, provenance
# --------------------------------------------------------------------------------------
class _Ctx:
    def __init__(self, source: str) -> None:
        self.source = source
        self.prov: dict[str, Provenance] = {}

    def field(self, path: str) -> str:
        return f"{self.source}: {path}" if self.source else path

    def fail(self, path: str, expected: str, found: Any) -> NoReturn:
        fail(self.field(path), expected, found, VehicleError)
        raise AssertionError("unreachable")  # pragma: no cover

    # ---- structure ------------------------------------------------------------
    def table(self, value: Any, path: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            self.fail(path, "a table", value)
        return value

    def keys(self, table: Mapping[str, Any], path: str, allowed: Sequence[str]) -> None:
        where = f"[{path}]" if path else "the top level"
        check_keys(table, allowed, path, expected=f"a known key of {where}", fail_with=self.fail)

    def missing(self, path: str, what: str) -> NoReturn:
        self.fail(path, f"{what} (required)", "nothing")

    def required(self, table: Mapping[str, Any], path: str, what: str) -> Any:
        """``table``'s value at the last key of ``path``; refused, naming ``what``, if
        absent."""
        key = path.rsplit(".", 1)[-1]
        if key not in table:
            self.missing(path, what)
        return table[key]

    def section(self, data: Mapping[str, Any], name: str, allowed: Sequence[str],
                what: str) -> dict[str, Any]:
        """The required table ``[name]`` of ``data``, its keys checked against
        ``allowed``."""
        tab = self.table(self.required(data, name, what), name)
        self.keys(tab, name, allowed)
        return tab

    def string(self, value: Any, path: str, *, nonempty: bool = True) -> str:
        if not isinstance(value, str):
            self.fail(path, "a string", value)
        if nonempty and not value.strip():
            self.fail(path, "a non-empty string", repr(value))
        return value

    # ---- provenance -----------------------------------------------------------
    def provenance(self, table: Mapping[str, Any], path: str) -> Provenance | None:
        """Read source/estimated/derived/how from ``table``; None if none is present."""
        if not any(k in table for k in _PROV_KEYS):
            return None
        source = self.string(table.get("source", ""), _join(path, "source"), nonempty=False)
        how = self.string(table.get("how", ""), _join(path, "how"), nonempty=False)
        flags = {}
        for key in ("estimated", "derived"):
            flag = table.get(key, False)
            if not isinstance(flag, bool):
                self.fail(_join(path, key), "true or false", flag)
            flags[key] = flag
        if (flags["estimated"] or flags["derived"]) and not how.strip():
            which = "estimated" if flags["estimated"] else "derived"
            self.fail(_join(path, "how"), f"a non-empty explanation when {which} = true",
                      "nothing")
        if not (flags["estimated"] or flags["derived"]) and not source.strip():
            self.fail(_join(path, "source"),
                      "a non-empty source (or estimated/derived = true with how)", "nothing")
        prov = Provenance(source=source.strip(), estimated=flags["estimated"],
                          derived=flags["derived"], how=how.strip())
        self.prov[path] = prov
        return prov

    def note_default(self, path: str, text: str, *, estimated: bool = False) -> None:
        if estimated:
            self.prov[path] = Provenance(estimated=True, how=f"default, not in the file: {text}")
        else:
            self.prov[path] = Provenance(source=f"default, not in the file: {text}")

    def note_derived(self, path: str, how: str) -> None:
        self.prov[path] = Provenance(derived=True, how=how)

    # ---- numbers --------------------------------------------------------------
    def unwrap(self, raw: Any, path: str, unit_kind: str | None) -> tuple[Any, float]:
        """Split an optional value table into (payload, factor to SI); records provenance."""
        if not isinstance(raw, dict):
            return raw, 1.0
        self.keys(raw, path, _VALUE_KEYS)
        if "value" not in raw:
            self.missing(_join(path, "value"), "a value in the inline table")
        self.provenance(raw, path)
        factor = 1.0
        if "unit" in raw:
            unit = self.string(raw["unit"], _join(path, "unit"), nonempty=False)
            factor = self.unit_factor(unit, path, unit_kind)
        return raw["value"], factor

    def unit_factor(self, unit: str, path: str, unit_kind: str | None) -> float:
        if unit_kind is None:
            self.fail(_join(path, "unit"), "no unit for this field", repr(unit))
        si, accepted = UNITS[unit_kind]
        factors = {_normalise_unit(u): f for u, f in accepted.items()}
        key = _normalise_unit(unit)
        if key not in factors:
            others = [u for u in accepted if _normalise_unit(u) != _normalise_unit(si)]
            alt = f" (or {', '.join(others)})" if others else ""
            self.fail(_join(path, "unit"), f"'{si}'{alt}", repr(unit))
        return factors[key]

    def number(self, raw: Any, path: str, unit_kind: str | None, **limits: Any) -> float:
        value, factor = self.unwrap(raw, path, unit_kind)
        if isinstance(value, str):
            self.fail(path, "a number", repr(value))
        x = as_float(value, self.field(path), error=VehicleError) * factor
        x = as_float(x, self.field(path), error=VehicleError, **limits)
        self._bounded(np.array([x]), path)
        return x

    def _bounded(self, arr: NDArray[np.float64], path: str) -> None:
        """Every entry within :data:`MAX_MAGNITUDE` (SI units)."""
        if arr.size and float(np.max(np.abs(arr))) > MAX_MAGNITUDE:
            big = float(arr.flat[int(np.argmax(np.abs(arr)))])
            self.fail(path, f"numbers of magnitude at most {MAX_MAGNITUDE:g} in SI units "
                      "(a larger value is a unit mistake and overflows the model)", f"{big:g}")

    def array(
        self, raw: Any, path: str, unit_kind: str | None, shapes: Sequence[tuple[int, ...]]
    ) -> NDArray[np.float64]:
        value, factor = self.unwrap(raw, path, unit_kind)
        self._check_numeric(value, path, value)
        shape_text = " or ".join(_shape_text(s) for s in shapes)
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            self.fail(path, f"an array of shape {shape_text}", value)
        if arr.shape not in [tuple(s) for s in shapes]:
            if len(shapes) == 1:
                arr = as_array(arr, self.field(path), shapes[0], error=VehicleError)
            else:
                self.fail(path, f"an array of shape {shape_text}", f"shape {arr.shape}")
        arr = as_array(arr, self.field(path), None, error=VehicleError)
        arr = arr * factor
        self._bounded(arr, path)
        return arr

    def vector(self, raw: Any, path: str, unit_kind: str | None) -> NDArray[np.float64]:
        """A 1-D array of any length >= 1."""
        value, factor = self.unwrap(raw, path, unit_kind)
        self._check_numeric(value, path, value)
        if not isinstance(value, list | tuple | np.ndarray) or np.size(value) == 0:
            self.fail(path, "a non-empty list of numbers", value)
        arr = as_array(value, self.field(path), (None,), error=VehicleError)
        arr = arr * factor
        self._bounded(arr, path)
        return arr

    def _check_numeric(self, value: Any, path: str, whole: Any, depth: int = 0) -> None:
        """Numbers or (nested) lists of numbers; no strings or booleans."""
        if depth > MAX_NESTING:
            self.fail(path, f"arrays nested at most {MAX_NESTING} deep", "deeper nesting")
        if isinstance(value, np.ndarray):
            if value.dtype.kind not in "iuf":
                self.fail(path, "numbers", whole)
        elif isinstance(value, list | tuple):
            for item in value:
                self._check_numeric(item, path, whole, depth + 1)
        elif isinstance(value, bool | np.bool_) or not isinstance(
            value, int | float | np.integer | np.floating
        ):
            self.fail(path, "numbers", whole)


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _shape_text(shape: Sequence[int]) -> str:
    return "(" + ", ".join(str(s) for s in shape) + (",)" if len(shape) == 1 else ")")


# --------------------------------------------------------------------------------------
# presets and files
# --------------------------------------------------------------------------------------
def preset_path(name: str) -> Path:
    """Path of a packaged preset file (:func:`geoauv._files.preset_file`).

    Parameters
    ----------
    name : str
        The preset's name (e.g. ``"odin"``).

    Returns
    -------
    Path
        The TOML file.

    Raises
    ------
    VehicleError
        No such preset (the message suggests a close name).
    """
    return preset_file(name)


def list_presets() -> list[dict[str, str]]:
    """The packaged presets.

    Returns
    -------
    list of dict
        ``[{"name", "description", "file"}, ...]``.
    """
    out = []
    for name in preset_names():
        path = preset_path(name)
        data = _read_toml(path)
        vehicle = data.get("vehicle", {}) if isinstance(data.get("vehicle"), dict) else {}
        out.append({
            "name": name,
            "description": str(vehicle.get("description", "")),
            "file": str(path),
        })
    return out


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        if path.exists() and not path.is_file():
            kind = "a folder" if path.is_dir() else "a special file (device, pipe or socket)"
            fail(f"{path}", "a regular .toml file", kind, VehicleError)
        with open(path, "rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            size = path.stat().st_size
            fail(f"{path}", f"a vehicle file of at most {MAX_FILE_BYTES // 2**20} MiB",
                 f"{size / 2**20:.3g} MiB", VehicleError)
        text = raw.decode("utf-8")
        return tomllib.loads(text)
    except FileNotFoundError:
        fail("vehicle", "an existing .toml file", str(path), VehicleError)
    except OSError as exc:
        fail(f"{path}", "a readable file", f"{type(exc).__name__}: {exc}", VehicleError)
    except UnicodeDecodeError as exc:
        fail(f"{path}", "a UTF-8 text file (TOML)",
             f"byte 0x{raw[exc.start]:02x} at offset {exc.start} that is not UTF-8",
             VehicleError)
    except RecursionError:
        fail(f"{path}", f"arrays and tables nested at most {MAX_NESTING} deep",
             "nesting too deep to parse", VehicleError)
    except tomllib.TOMLDecodeError as exc:
        fail(f"{path}", "valid TOML", str(exc), VehicleError)
    raise AssertionError("unreachable")  # pragma: no cover


def load_vehicle(name_or_path: str | os.PathLike[str]) -> Vehicle:
    """Load a preset by name or a vehicle .toml file.

    Parameters
    ----------
    name_or_path : str or path
        A preset name (``"odin"``, ``"bluerov2-heavy"``) or the path of a file.

    Returns
    -------
    Vehicle
        The checked vehicle, with the provenance of every value.

    Raises
    ------
    VehicleError
        The file or a field of it is invalid (the message names the field).
    """
    path = locate_vehicle(name_or_path, None)
    data = _read_toml(path)
    return _build(data, source=str(path), directory=path.parent,
                  seen=(resolved(path, "vehicle"),))


def vehicle_from_dict(data: dict[str, Any], *, source: str) -> Vehicle:
    """Build a vehicle from parsed TOML tables.

    A relative ``base`` path is resolved against the current directory.

    Parameters
    ----------
    data : dict
        The tables, as ``tomllib`` reads them.
    source : str
        Names the vehicle in error messages.

    Returns
    -------
    Vehicle
        The checked vehicle.

    Raises
    ------
    VehicleError
        A field is invalid (the message names it).
    """
    return _build(data, source=source, directory=None, seen=())


def _build(
    data: Any, *, source: str, directory: Path | None, seen: tuple[Path, ...]
) -> Vehicle:
    ctx = _Ctx(source)
    top = ctx.table(data, "vehicle file")
    try:
        merged = _resolve_base(ctx, top, directory, seen)
        vehicle = _parse(ctx, merged)
    except RecursionError:
        ctx.fail("vehicle file", f"arrays and tables nested at most {MAX_NESTING} deep",
                 "nesting too deep to read")
    _check_derived(ctx, vehicle)
    return vehicle


def _check_derived(ctx: _Ctx, v: Vehicle) -> None:
    """The quantities the model derives from the file must be finite and well-posed;
    a failure names the inputs that made them bad."""
    for name, value, inputs in (
            ("weight", v.weight, "rigid_body.mass x environment.gravity"),
            ("buoyancy", v.buoyancy, "rigid_body.buoyancy or displaced_volume"),
    ):
        if not np.isfinite(value):
            ctx.fail(f"rigid_body.{name}", f"a finite {name} (from {inputs})", f"{value}")
    metric = v.metric
    sources = "rigid_body.mass, rigid_body.inertia, rigid_body.cg and added_mass"
    if not np.all(np.isfinite(metric)):
        ctx.fail("rigid_body", f"a finite metric G (from {sources})", "overflow")
    eig = np.linalg.eigvalsh(metric)
    if not eig[0] > 0:
        ctx.fail("rigid_body", f"a positive definite metric G (from {sources})",
                 f"smallest eigenvalue {eig[0]:.4g}")
    cond = float(eig[-1] / eig[0])
    if not cond <= MAX_CONDITION:
        diag = np.diag(metric)
        names = ["mass"] * 3 + ["inertia"] * 3
        hi, lo = int(np.argmax(diag)), int(np.argmin(diag))
        ctx.fail(f"rigid_body.{names[hi]}",
                 f"a metric G with condition number at most {MAX_CONDITION:g} (from {sources})",
                 f"condition number {cond:.3g}: G[{hi + 1},{hi + 1}] = {diag[hi]:.3g} against "
                 f"G[{lo + 1},{lo + 1}] = {diag[lo]:.3g} (rigid_body.{names[lo]})")
    inverse = v.metric_inverse
    if not np.all(np.isfinite(inverse)):
        ctx.fail("rigid_body", f"an invertible metric G (from {sources})", "no finite inverse")
    b = v.thruster_matrix
    if not np.all(np.isfinite(b)):
        k = int(np.argwhere(~np.isfinite(b))[0][1])
        ctx.fail(f"thrusters.{v.thrusters[k].name}.position",
                 "a position and direction giving a finite thruster matrix column", "overflow")


# --------------------------------------------------------------------------------------
# base files and merging
# --------------------------------------------------------------------------------------
def _resolve_base(
    ctx: _Ctx, data: dict[str, Any], directory: Path | None, seen: tuple[Path, ...]
) -> dict[str, Any]:
    vehicle = data.get("vehicle")
    if not isinstance(vehicle, dict) or "base" not in vehicle:
        return data
    base = ctx.string(vehicle["base"], "vehicle.base")
    if not looks_like_path(base):
        names = preset_names()
        if base not in names:
            hint = did_you_mean(base, names)
            ctx.fail("vehicle.base",
                     f"a preset name ({', '.join(names)}){hint} or a path to a .toml file",
                     repr(base))
    path = locate_vehicle(base, directory)
    real = resolved(path, f"{ctx.source}: vehicle.base")
    if real in seen:
        ctx.fail("vehicle.base", "a chain of base files without a cycle", str(path))
    if not path.exists():
        ctx.fail("vehicle.base", "a preset name or an existing .toml file", repr(base))
    base_data = _read_toml(path)
    base_ctx = _Ctx(str(path))
    base_top = base_ctx.table(base_data, "vehicle file")
    base_merged = _resolve_base(base_ctx, base_top, path.parent, (*seen, real))
    return _merge_files(ctx, base_merged, data)


def _merge_files(ctx: _Ctx, base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, value in over.items():
        if key == "thrusters":
            out["thrusters"] = _merge_thrusters(ctx, out.get("thrusters", []), value)
        else:
            out[key] = _merge_value(out.get(key), value, (key,))
    out.setdefault("vehicle", {}).pop("base", None)
    return out


def _is_value_table(x: Any) -> bool:
    return isinstance(x, dict) and "value" in x


def _atomic(path: tuple[str, ...]) -> bool:
    """Tables replaced as a whole by an override (their parts belong together)."""
    if len(path) != 3:
        return False
    return path[:2] == ("damping", "quadratic_table") or (
        path[0] == "thrusters" and path[2] == "command"
    )


def _merge_value(base: Any, over: Any, path: tuple[str, ...]) -> Any:
    if (
        isinstance(base, dict)
        and isinstance(over, dict)
        and not _is_value_table(base)
        and not _is_value_table(over)
        and not _atomic(path)
    ):
        out = copy.deepcopy(base)
        group = _EXCLUSIVE.get(path, ())
        if any(k in over for k in group):
            for k in group:
                out.pop(k, None)
        for key, value in over.items():
            out[key] = _merge_value(out.get(key), value, (*path, key))
        return out
    return copy.deepcopy(over)


def _merge_thrusters(ctx: _Ctx, base: Any, over: Any) -> Any:
    if not isinstance(base, list) or not isinstance(over, list):
        return copy.deepcopy(over)
    out: list[Any] = copy.deepcopy(base)
    names = [t.get("name") if isinstance(t, dict) else None for t in out]
    for i, entry in enumerate(over):
        where = f"thrusters[{i}]"
        entry = ctx.table(entry, where)
        if "name" not in entry:
            ctx.missing(f"{where}.name", "a thruster name (merged by name with the base)")
        name = ctx.string(entry["name"], f"{where}.name")
        remove = entry.get("remove", False)
        if not isinstance(remove, bool):
            ctx.fail(f"thrusters.{name}.remove", "true or false", remove)
        if name in names:
            k = names.index(name)
            if remove:
                extra = sorted(set(entry) - {"name", "remove"})
                if extra:
                    ctx.fail(f"thrusters.{name}.{extra[0]}",
                             "no other key next to remove = true", repr(extra[0]))
                del out[k]
                del names[k]
            else:
                merged = copy.deepcopy(out[k])
                for key, value in entry.items():
                    if key == "remove":
                        continue
                    merged[key] = _merge_value(merged.get(key), value, ("thrusters", name, key))
                out[k] = merged
        elif remove:
            known = ", ".join(str(n) for n in names) or "none"
            ctx.fail(f"thrusters.{name}.remove",
                     f"the name of a thruster of the base vehicle ({known})", repr(name))
        else:
            new = {k: copy.deepcopy(v) for k, v in entry.items() if k != "remove"}
            out.append(new)
            names.append(name)
    return out


# --------------------------------------------------------------------------------------
# parsing
# --------------------------------------------------------------------------------------
def _parse(ctx: _Ctx, data: dict[str, Any]) -> Vehicle:
    ctx.keys(data, "", _TOP_KEYS)

    # [vehicle]
    vtab = ctx.section(data, "vehicle", _VEHICLE_KEYS, "a [vehicle] table with a name")
    name = ctx.string(ctx.required(vtab, "vehicle.name", "a vehicle name"),
                      "vehicle.name").strip()
    description = ctx.string(vtab.get("description", ""), "vehicle.description",
                             nonempty=False).strip()

    # [environment]
    env = ctx.table(data.get("environment", {}), "environment")
    ctx.keys(env, "environment", _ENV_KEYS)
    if "density" in env:
        density = ctx.number(env["density"], "environment.density", "density",
                             minimum=0.0, strict_minimum=True, maximum=MAX_DENSITY)
    else:
        density = DEFAULT_DENSITY
        ctx.note_default("environment.density",
                         "fresh water, 1000 kg/m^3 (sea water is about 1025 kg/m^3)",
                         estimated=True)
    if "gravity" in env:
        gravity = ctx.number(env["gravity"], "environment.gravity", "acceleration",
                             minimum=0.0, strict_minimum=True, maximum=MAX_GRAVITY)
    else:
        gravity = DEFAULT_GRAVITY
        ctx.note_default("environment.gravity", "standard value 9.81 m/s^2")

    # [rigid_body]
    rb = ctx.section(data, "rigid_body", _RIGID_KEYS, "a [rigid_body] table")
    mass = ctx.number(ctx.required(rb, "rigid_body.mass", "the mass in kg"), "rigid_body.mass",
                      "mass", minimum=0.0, strict_minimum=True)
    inertia = _inertia(ctx, ctx.required(rb, "rigid_body.inertia",
                                         "the inertia about the CG in kg m^2"))
    if "cg" in rb:
        cg = ctx.array(rb["cg"], "rigid_body.cg", "length", [(3,)])
    else:
        cg = np.zeros(3)
        ctx.note_default("rigid_body.cg", "CG at the body origin, (0, 0, 0) m")
    cb = ctx.array(ctx.required(rb, "rigid_body.cb", "the centre of buoyancy in m"),
                   "rigid_body.cb", "length", [(3,)])

    if "weight" in rb:
        weight = ctx.number(rb["weight"], "rigid_body.weight", "force",
                            minimum=0.0, strict_minimum=True)
        mg = mass * gravity
        if abs(weight - mg) > 1e-3 * mg:
            ctx.fail("rigid_body.weight",
                     f"mass * gravity = {mg:.6g} N within 0.1 % (check the units)",
                     f"{weight:.6g} N")
    else:
        weight = mass * gravity
        ctx.note_derived("rigid_body.weight", f"W = m g = {mass:.6g} kg x {gravity:.6g} m/s^2 "
                         f"= {weight:.6g} N")
    has_b, has_v = "buoyancy" in rb, "displaced_volume" in rb
    if has_b and has_v:
        ctx.fail("rigid_body.buoyancy",
                 "exactly one of buoyancy and displaced_volume", "both")
    if not (has_b or has_v):
        ctx.missing("rigid_body.buoyancy",
                    "buoyancy in N or displaced_volume in m^3 (one of the two)")
    if has_b:
        buoyancy = ctx.number(rb["buoyancy"], "rigid_body.buoyancy", "force",
                              minimum=0.0, strict_minimum=True)
        volume = buoyancy / (density * gravity)
        ctx.note_derived("rigid_body.displaced_volume",
                         f"V = B/(rho g) = {buoyancy:.6g}/({density:.6g} x {gravity:.6g}) "
                         f"= {volume:.6g} m^3")
    else:
        volume = ctx.number(rb["displaced_volume"], "rigid_body.displaced_volume", "volume",
                            minimum=0.0, strict_minimum=True)
        buoyancy = density * gravity * volume
        ctx.note_derived("rigid_body.buoyancy",
                         f"B = rho g V = {density:.6g} x {gravity:.6g} x {volume:.6g} "
                         f"= {buoyancy:.6g} N")

    # [added_mass]
    am = ctx.table(data.get("added_mass", {}), "added_mass")
    ctx.keys(am, "added_mass", _ADDED_KEYS)
    added = _added_mass(ctx, am)

    # [damping]
    dp = ctx.table(data.get("damping", {}), "damping")
    ctx.keys(dp, "damping", _DAMPING_KEYS)
    linear = _linear_damping(ctx, dp)
    quadratic = _quadratic_damping(ctx, dp)

    # [[thrusters]]
    thrusters = _thrusters(ctx, data.get("thrusters", []))

    return Vehicle(
        name=name,
        mass=mass,
        inertia=inertia,
        cg=cg,
        cb=cb,
        density=density,
        gravity=gravity,
        weight=weight,
        buoyancy=buoyancy,
        added_mass=added,
        linear_damping=linear,
        quadratic_damping=quadratic,
        thrusters=thrusters,
        description=description,
        provenance=dict(sorted(ctx.prov.items())),
        source_file=ctx.source,
    )


def _symmetric(ctx: _Ctx, m: NDArray[np.float64], path: str) -> NDArray[np.float64]:
    scale = max(1.0, float(np.max(np.abs(m))))
    if np.max(np.abs(m - m.T)) > 1e-9 * scale:
        ctx.fail(path, "a symmetric matrix", m)
    return 0.5 * (m + m.T)


def _inertia(ctx: _Ctx, raw: Any) -> NDArray[np.float64]:
    path = "rigid_body.inertia"
    arr = ctx.array(raw, path, "inertia", [(3,), (3, 3)])
    j = np.diag(arr) if arr.shape == (3,) else _symmetric(ctx, arr, path)
    eig = np.linalg.eigvalsh(j)
    if not np.all(eig > 0.0):
        ctx.fail(path, "a symmetric positive definite matrix",
                 f"eigenvalues {np.array2string(eig, precision=4)}")
    tol = 1e-9 * float(eig.max())
    if eig[0] + eig[1] < eig[2] - tol:
        ctx.fail(path, "principal moments with J1 + J2 >= J3 (a rigid body's inertia)",
                 f"principal moments {np.array2string(eig, precision=4)}")
    return j


def _psd(ctx: _Ctx, m: NDArray[np.float64], path: str, what: str) -> None:
    eig = np.linalg.eigvalsh(m)
    scale = max(1.0, float(np.max(np.abs(eig))))
    if eig.min() < -1e-9 * scale:
        ctx.fail(path, what, f"smallest eigenvalue {eig.min():.4g}")


def _added_mass(ctx: _Ctx, am: dict[str, Any]) -> NDArray[np.float64]:
    if "diagonal" in am and "matrix" in am:
        ctx.fail("added_mass.matrix", "only one of diagonal and matrix", "both")
    if "diagonal" in am:
        d = ctx.array(am["diagonal"], "added_mass.diagonal", "mixed", [(6,)])
        if np.any(d < 0):
            ctx.fail("added_mass.diagonal", "6 values >= 0", d)
        return np.diag(d)
    if "matrix" in am:
        m = ctx.array(am["matrix"], "added_mass.matrix", "mixed", [(6, 6)])
        m = _symmetric(ctx, m, "added_mass.matrix")
        _psd(ctx, m, "added_mass.matrix", "a positive semi-definite matrix")
        return m
    ctx.note_default("added_mass", "no added mass (zeros)")
    return np.zeros((6, 6))


def _linear_damping(ctx: _Ctx, dp: dict[str, Any]) -> NDArray[np.float64]:
    path = "damping.linear"
    if "linear" not in dp:
        ctx.note_default(path, "no linear damping (zeros)")
        return np.zeros((6, 6))
    arr = ctx.array(dp["linear"], path, "mixed", [(6,), (6, 6)])
    if arr.shape == (6,):
        if np.any(arr < 0):
            ctx.fail(path, "6 values >= 0", arr)
        return np.diag(arr)
    _psd(ctx, 0.5 * (arr + arr.T), path, "a matrix whose symmetric part is positive "
         "semi-definite (dissipative)")
    return arr


def _quadratic_damping(ctx: _Ctx, dp: dict[str, Any]) -> QuadraticDamping:
    path = "damping.quadratic"
    if "quadratic" in dp:
        coeff = ctx.array(dp["quadratic"], path, "mixed", [(6,)])
        if np.any(coeff < 0):
            ctx.fail(path, "6 values >= 0", coeff)
    else:
        coeff = np.zeros(6)
        ctx.note_default(path, "no quadratic damping (zeros)")
    tables: dict[int, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    raw_tables = ctx.table(dp.get("quadratic_table", {}), "damping.quadratic_table")
    ctx.keys(raw_tables, "damping.quadratic_table", AXIS_NAMES)
    for axis_name, raw in raw_tables.items():
        axis = AXIS_NAMES.index(axis_name)
        tpath = f"damping.quadratic_table.{axis_name}"
        tab = ctx.table(raw, tpath)
        ctx.keys(tab, tpath, _QTABLE_KEYS)
        ctx.provenance(tab, tpath)
        for key in ("speed", "coefficient"):
            if key not in tab:
                ctx.missing(f"{tpath}.{key}", "a list of numbers")
        rot = axis >= 3
        speed = ctx.vector(tab["speed"], f"{tpath}.speed",
                           "angular_speed" if rot else "speed")
        value = ctx.vector(tab["coefficient"], f"{tpath}.coefficient",
                           "quadratic_angular" if rot else "quadratic_linear")
        if speed.shape != value.shape:
            ctx.fail(f"{tpath}.coefficient", f"{speed.size} values (one per speed)",
                     f"{value.size} values")
        if np.any(speed < 0):
            ctx.fail(f"{tpath}.speed", "speeds >= 0", speed)
        if np.any(np.diff(speed) <= 0):
            ctx.fail(f"{tpath}.speed", "strictly increasing speeds", speed)
        if np.any(value < 0):
            ctx.fail(f"{tpath}.coefficient", "coefficients >= 0", value)
        tables[axis] = (speed, value)
    return QuadraticDamping(coefficients=coeff, tables=tables)


def _thrusters(ctx: _Ctx, raw: Any) -> tuple[Thruster, ...]:
    if not isinstance(raw, list):
        ctx.fail("thrusters", "an array of tables [[thrusters]]", raw)
    if len(raw) > MAX_THRUSTERS:
        ctx.fail("thrusters", f"at most {MAX_THRUSTERS} thrusters", f"{len(raw)} thrusters")
    out: list[Thruster] = []
    seen: set[str] = set()
    for i, entry in enumerate(raw):
        tab = ctx.table(entry, f"thrusters[{i}]")
        if "name" not in tab:
            ctx.missing(f"thrusters[{i}].name", "a thruster name")
        name = ctx.string(tab["name"], f"thrusters[{i}].name").strip()
        path = f"thrusters.{name}"
        if name in seen:
            ctx.fail(f"{path}.name", "unique thruster names", f"a second thruster {name!r}")
        seen.add(name)
        ctx.keys(tab, path, _THRUSTER_KEYS)
        if "remove" in tab:
            ctx.fail(f"{path}.remove", "remove only in a file with [vehicle].base naming a "
                     "vehicle that has this thruster", repr(tab["remove"]))
        for key in ("position", "direction", "min", "max"):
            if key not in tab:
                ctx.missing(f"{path}.{key}", {"position": "a position in m",
                                               "direction": "a direction vector",
                                               "min": "the minimum thrust in N",
                                               "max": "the maximum thrust in N"}[key])
        position = ctx.array(tab["position"], f"{path}.position", "length", [(3,)])
        direction = ctx.array(tab["direction"], f"{path}.direction", "dimensionless", [(3,)])
        norm = float(np.linalg.norm(direction))
        if norm < 1e-9:
            ctx.fail(f"{path}.direction", "a nonzero vector", direction)
        if abs(norm - 1.0) > 1e-9:
            given = ctx.prov.get(f"{path}.direction")
            note = (f"normalised: the file gives "
                    f"({', '.join(f'{x:.6g}' for x in direction)}) of norm {norm:.9g}")
            if given is None:
                ctx.prov[f"{path}.direction"] = Provenance(derived=True, how=note)
            else:
                how = f"{given.how}; {note}" if given.how else note
                ctx.prov[f"{path}.direction"] = Provenance(
                    source=given.source, estimated=given.estimated,
                    derived=given.derived or not given.estimated, how=how)
            direction = direction / norm
        lo = ctx.number(tab["min"], f"{path}.min", "force")
        hi = ctx.number(tab["max"], f"{path}.max", "force")
        if lo > hi:
            ctx.fail(f"{path}.min", f"min <= max = {hi:g} N", f"{lo:g} N")
        command = None
        if "command" in tab:
            command = _command(ctx, tab["command"], f"{path}.command", lo, hi)
        power: tuple[float, ...] = ()
        if "power" in tab:
            coeffs = ctx.array(tab["power"], f"{path}.power", "dimensionless",
                               [(k,) for k in range(1, 9)])
            if coeffs.size == 0:
                ctx.fail(f"{path}.power", "coefficients c0, c1, ... of P(|F|) in W", coeffs)
            grid = np.linspace(0.0, max(abs(lo), abs(hi)), 64)
            if np.any(np.polynomial.polynomial.polyval(grid, coeffs) < -1e-9):
                ctx.fail(f"{path}.power", "a power model P(|F|) >= 0 W over the thrust range",
                         "negative power")
            power = tuple(float(c) for c in coeffs)
        out.append(Thruster(name=name, position=position, direction=direction,
                            min_thrust=lo, max_thrust=hi, command_map=command, power=power))
    return tuple(out)


def _command(ctx: _Ctx, raw: Any, path: str, lo: float, hi: float) -> CommandMap:
    tab = ctx.table(raw, path)
    ctx.keys(tab, path, _COMMAND_KEYS)
    ctx.provenance(tab, path)
    if "kind" not in tab:
        ctx.missing(f"{path}.kind", "'table' or 'polynomial'")
    kind = ctx.string(tab["kind"], f"{path}.kind")
    if kind not in ("table", "polynomial"):
        ctx.fail(f"{path}.kind", "'table' or 'polynomial'", repr(kind))
    if "unit" not in tab:
        ctx.missing(f"{path}.unit", "'V' or 'normalised'")
    unit = ctx.string(tab["unit"], f"{path}.unit")
    if unit not in _COMMAND_UNITS:
        ctx.fail(f"{path}.unit", "'V' or 'normalised'", repr(unit))
    ukind = _COMMAND_UNITS[unit]

    def pair(key: str) -> tuple[float, float]:
        arr = ctx.array(tab[key], f"{path}.{key}", ukind, [(2,)])
        return float(arr[0]), float(arr[1])

    command: tuple[float, ...] = ()
    thrust: tuple[float, ...] = ()
    coefficients: tuple[float, ...] = ()
    if kind == "table":
        for key in ("coefficients",):
            if key in tab:
                ctx.fail(f"{path}.{key}", "no coefficients for kind = 'table'", "coefficients")
        for key in ("command", "thrust"):
            if key not in tab:
                ctx.missing(f"{path}.{key}", "a list of numbers for kind = 'table'")
        cmd = ctx.vector(tab["command"], f"{path}.command", ukind)
        thr = ctx.vector(tab["thrust"], f"{path}.thrust", "force")
        if cmd.size < 2:
            ctx.fail(f"{path}.command", "at least 2 samples", f"{cmd.size}")
        if thr.shape != cmd.shape:
            ctx.fail(f"{path}.thrust", f"{cmd.size} values (one per command)",
                     f"{thr.size} values")
        if np.any(np.diff(cmd) <= 0):
            ctx.fail(f"{path}.command", "strictly increasing commands", cmd)
        if np.any(np.diff(thr) < 0):
            ctx.fail(f"{path}.thrust", "non-decreasing thrust", thr)
        if thr[-1] <= thr[0]:
            ctx.fail(f"{path}.thrust", "thrust that increases over the table", thr)
        rng = pair("range") if "range" in tab else (float(cmd[0]), float(cmd[-1]))
        if rng[0] < cmd[0] - 1e-12 or rng[1] > cmd[-1] + 1e-12:
            ctx.fail(f"{path}.range", f"a range inside the table's commands "
                     f"[{cmd[0]:g}, {cmd[-1]:g}]", f"[{rng[0]:g}, {rng[1]:g}]")
        command, thrust = tuple(map(float, cmd)), tuple(map(float, thr))

        def evaluate(u: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.interp(u, cmd, thr)
    else:
        for key in ("command", "thrust"):
            if key in tab:
                ctx.fail(f"{path}.{key}", "no command/thrust samples for kind = 'polynomial'",
                         key)
        if "coefficients" not in tab:
            ctx.missing(f"{path}.coefficients", "[c0, c1, ...] for kind = 'polynomial'")
        if "range" not in tab:
            ctx.missing(f"{path}.range", "[lo, hi] for kind = 'polynomial'")
        coef = ctx.vector(tab["coefficients"], f"{path}.coefficients", "force")
        rng = pair("range")
        coefficients = tuple(map(float, coef))
        poly = np.polynomial.Polynomial(coef)

        def evaluate(u: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.asarray(poly(u), dtype=float)

    if not rng[0] < rng[1]:
        ctx.fail(f"{path}.range", "[lo, hi] with lo < hi", f"[{rng[0]:g}, {rng[1]:g}]")
    if kind == "polynomial":
        _check_monotonic(ctx, np.polynomial.Polynomial(np.array(coefficients)), rng,
                         f"{path}.coefficients")
    deadband = (0.0, 0.0)
    if "deadband" in tab:
        deadband = pair("deadband")
        if not (rng[0] <= deadband[0] <= 0.0 <= deadband[1] <= rng[1]):
            ctx.fail(f"{path}.deadband", f"[lo, hi] with {rng[0]:g} <= lo <= 0 <= hi <= "
                     f"{rng[1]:g}", f"[{deadband[0]:g}, {deadband[1]:g}]")
    ends = evaluate(np.array(rng, dtype=float))
    span = max(1.0, float(np.max(np.abs(ends))))
    if lo < ends[0] - 1e-6 * span:
        ctx.fail(path.rsplit(".", 1)[0] + ".min",
                 f"a thrust the command can reach (>= {ends[0]:.6g} N at {rng[0]:g} {unit})",
                 f"{lo:g} N")
    if hi > ends[1] + 1e-6 * span:
        ctx.fail(path.rsplit(".", 1)[0] + ".max",
                 f"a thrust the command can reach (<= {ends[1]:.6g} N at {rng[1]:g} {unit})",
                 f"{hi:g} N")
    return CommandMap(kind=kind, unit=unit, command_range=rng, command=command, thrust=thrust,
                      coefficients=coefficients, deadband=deadband)


def _check_monotonic(
    ctx: _Ctx, poly: np.polynomial.Polynomial, rng: tuple[float, float], path: str
) -> None:
    """Thrust must not decrease anywhere on the command range (checked numerically)."""
    lo, hi = rng
    grid = np.linspace(lo, hi, 4001)
    deriv = poly.deriv()
    # critical points inside the range, then the sign of the derivative between them
    roots = deriv.roots() if deriv.degree() > 0 else np.array([])
    crit = np.sort(np.real(roots[(np.abs(np.imag(roots)) < 1e-9)]))
    crit = crit[(crit > lo) & (crit < hi)]
    knots = np.concatenate([[lo], crit, [hi]])
    mids = 0.5 * (knots[:-1] + knots[1:])
    scale = max(1.0, float(np.max(np.abs(poly(grid)))))
    values = poly(grid)
    bad_slope = mids[deriv(mids) < 0]
    drop = np.diff(values) < -1e-12 * scale
    if bad_slope.size or np.any(drop):
        where = float(bad_slope[0]) if bad_slope.size else float(grid[1:][drop][0])
        ctx.fail(path, f"thrust non-decreasing in the command on the range [{lo:g}, {hi:g}]",
                 f"a polynomial that decreases near u = {where:.4g}")
    if not values[-1] > values[0]:
        ctx.fail(path, "a polynomial that increases over its range", "a constant thrust")

"""``geoauv connection``: the table of covariant derivatives (seed Table 4)."""

from __future__ import annotations

import argparse
from typing import Any

from .._files import check_vehicle_argument
from .common import EXAMPLES, EXIT_OK, print_json

__all__ = ["add_parser", "command", "grid"]

_NAMES = ["X1", "X2", "X3", "X4", "X5", "X6"]


def add_parser(sub: Any) -> None:
    """Add ``connection`` to the CLI's subparsers.

    Parameters
    ----------
    sub : the action returned by ``add_subparsers`` of the CLI's parser.
    """
    p = sub.add_parser(
        "connection", help="print the connection table nabla_(X_i) X_j (seed Table 4)",
        description="Print the table of covariant derivatives of the basis fields X1..X6 "
                    "for the modified (drag) connection, or the Levi-Civita one.",
        epilog="Examples:\n  geoauv connection odin\n  geoauv connection symbolic\n"
               "  geoauv connection odin --symbolic --json",
        formatter_class=EXAMPLES)
    p.add_argument("vehicle", help="preset, vehicle file, or 'symbolic' (diag(m1..j3))")
    p.add_argument("--symbolic", action="store_true", help="exact arithmetic (sympy)")
    p.add_argument("--no-drag", action="store_true", help="the Levi-Civita connection")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=command)


def _exact_rows(args: argparse.Namespace) -> tuple[str, list[dict[str, Any]]]:
    """The table in exact arithmetic (sympy): of a symbolic diagonal metric, or of the
    vehicle's data read as exact decimals."""
    from .._optional import require
    from ..geometry.connection import connection_table
    from ..vehicle import load_vehicle

    sympy = require("sympy", "geoauv connection --symbolic", "exact")
    if args.vehicle == "symbolic":
        m1, m2, m3, j1, j2, j3 = sympy.symbols("m1 m2 m3 j1 j2 j3", positive=True)
        metric = sympy.diag(m1, m2, m3, j1, j2, j3)
        drag = list(sympy.symbols("D1:7", positive=True))
        label = "symbolic diagonal metric diag(m1, m2, m3, j1, j2, j3)"
    else:
        vehicle = load_vehicle(args.vehicle)
        metric = sympy.Matrix(6, 6, [sympy.nsimplify(repr(float(x)), rational=True)
                                     for x in vehicle.metric.ravel()])
        drag = [sympy.nsimplify(repr(float(x)), rational=True)
                for x in vehicle.quadratic_damping.at_zero_speed()]
        label = f"{vehicle.name} (exact decimals of its data)"
    table = connection_table(metric, drag=None if args.no_drag else drag)
    rows = []
    for i in range(6):
        for j in range(6):
            entry = sympy.simplify(table[i][j])
            expr = sum((entry[k] * sympy.Symbol(_NAMES[k]) for k in range(6)), sympy.S(0))
            rows.append({"i": i + 1, "j": j + 1, "entry": sympy.sstr(sympy.simplify(expr))})
    return label, rows


def _numeric_rows(args: argparse.Namespace) -> tuple[str, list[dict[str, Any]]]:
    import numpy as np

    from ..geometry.connection import connection_table
    from ..vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    drag_v = None if args.no_drag else vehicle.quadratic_damping.at_zero_speed()
    table = connection_table(vehicle.metric, drag=drag_v)
    rows = []
    for i in range(6):
        for j in range(6):
            e = np.asarray(table[i][j])
            terms = [f"{e[k]:+.4g} {_NAMES[k]}" for k in range(6) if abs(e[k]) > 1e-12]
            rows.append({"i": i + 1, "j": j + 1, "entry": " ".join(terms) or "0",
                         "vector": [float(x) for x in e]})
    return vehicle.name, rows


def command(args: argparse.Namespace) -> int:
    """Print the connection table as a 6 × 6 grid (or its JSON).

    Parameters
    ----------
    args : the parsed arguments.

    Returns
    -------
    int
        The exit code (0).
    """
    if args.vehicle != "symbolic":
        check_vehicle_argument(args.vehicle)    # before the heavy imports
    exact = args.vehicle == "symbolic" or args.symbolic
    label, rows = _exact_rows(args) if exact else _numeric_rows(args)
    if args.json:
        print_json({"metric": label, "drag": not args.no_drag, "table": rows})
        return EXIT_OK
    kind = "Levi-Civita" if args.no_drag else "modified (drag) connection"
    print(f"{kind} for {label}: row i, column j holds (i, j) = nabla_(X_i) X_j "
          "(the layout of seed Table 4)")
    print("\n".join(grid(rows)))
    return EXIT_OK


def grid(rows: list[dict[str, Any]]) -> list[str]:
    """The 36 entries (i, j) as a 6 × 6 text table, rows i, columns j.

    Parameters
    ----------
    rows : dicts with ``i``, ``j`` (1-based) and ``entry`` (text).

    Returns
    -------
    list of str
        The lines of the table.
    """
    cell = {(r["i"], r["j"]): r["entry"] for r in rows}
    width = max([len(v) for v in cell.values()] + [6])
    head = "i \\ j".ljust(6) + " | " + " | ".join(f"X{j}".center(width) for j in range(1, 7))
    out = [head, "-" * len(head)]
    for i in range(1, 7):
        out.append(f"X{i}".ljust(6) + " | "
                   + " | ".join(cell[(i, j)].ljust(width) for j in range(1, 7)))
    return [line.rstrip() for line in out]

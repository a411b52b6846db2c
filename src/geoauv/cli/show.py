"""``geoauv show``: every parameter of a vehicle with its unit and provenance."""

from __future__ import annotations

import argparse
from typing import Any

from .._files import check_vehicle_argument
from .common import EXAMPLES, EXIT_OK, print_json

__all__ = ["add_parser", "command"]


def add_parser(sub: Any) -> None:
    """Add ``show`` to the CLI's subparsers.

    Parameters
    ----------
    sub : the action returned by ``add_subparsers`` of the CLI's parser.
    """
    p = sub.add_parser("show", help="print every parameter of a vehicle with provenance",
                       description="Print every parameter of a vehicle with its unit and "
                                   "provenance, and the derived metric and thruster matrix.",
                       epilog="Examples:\n  geoauv show odin\n  geoauv show my-rov.toml --json",
                       formatter_class=EXAMPLES)
    p.add_argument("vehicle", help="preset name or vehicle TOML file")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    """Print the vehicle's parameters (or its JSON).

    Parameters
    ----------
    args : the parsed arguments.

    Returns
    -------
    int
        The exit code (0).
    """
    check_vehicle_argument(args.vehicle)        # before the heavy imports

    from ..vehicle import format_vehicle, load_vehicle, vehicle_to_json

    vehicle = load_vehicle(args.vehicle)
    if args.json:
        print_json(vehicle_to_json(vehicle))
    else:
        print(format_vehicle(vehicle))
    return EXIT_OK

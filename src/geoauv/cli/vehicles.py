"""``geoauv vehicles``: list the built-in vehicle presets."""

from __future__ import annotations

import argparse
from typing import Any

from .common import EXAMPLES, EXIT_OK, print_json

__all__ = ["add_parser", "command"]


def add_parser(sub: Any) -> None:
    """Add ``vehicles`` to the CLI's subparsers.

    Parameters
    ----------
    sub : the action returned by ``add_subparsers`` of the CLI's parser.
    """
    p = sub.add_parser("vehicles", help="list the built-in vehicle presets",
                       description="List the built-in vehicle presets.",
                       epilog="Examples:\n  geoauv vehicles\n  geoauv vehicles --json",
                       formatter_class=EXAMPLES)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    """Print the presets, one a line (or as JSON).

    Parameters
    ----------
    args : the parsed arguments.

    Returns
    -------
    int
        The exit code (0).
    """
    from ..vehicle import list_presets

    presets = list_presets()
    if args.json:
        print_json(presets)
    else:
        for p in presets:
            print(f"{p['name']:<16} {p.get('description', '')}")
    return EXIT_OK

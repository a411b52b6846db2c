"""The geoauv command line: the top layer, a thin shell over the library.

One module per command (:mod:`~geoauv.cli.vehicles`, :mod:`~geoauv.cli.show`,
:mod:`~geoauv.cli.simulate`, :mod:`~geoauv.cli.connection`, :mod:`~geoauv.cli.analyze`,
:mod:`~geoauv.cli.plan`, :mod:`~geoauv.cli.run`, :mod:`~geoauv.cli.demo`,
:mod:`~geoauv.cli.montecarlo`), each with ``add_parser(sub)`` and ``command(args)``;
:mod:`~geoauv.cli.common` holds what they share and :mod:`~geoauv.cli.app` the parser
and :func:`main`.  No other module of the package imports this one.

Exit codes: 0 ok, 1 infeasible / limits violated / not ok, 2 bad input (one line on
stderr, never a traceback), 3 internal error.  ``--json`` prints machine-readable
output on stdout only.
"""

from .app import build_parser, main

__all__ = ["build_parser", "main"]

"""The package version, in one place at the bottom (the facade, the CLI's ``--version``
and the output manifest of :mod:`geoauv.io` read it)."""

__version__ = "0.1.0"

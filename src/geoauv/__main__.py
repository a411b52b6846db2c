"""``python -m geoauv``: the ``geoauv`` command (:mod:`geoauv.cli`)."""

import sys

from .cli.app import main

sys.exit(main())

"""``python -m geoauv.cli``: the ``geoauv`` command."""

import sys

from .app import main

sys.exit(main())

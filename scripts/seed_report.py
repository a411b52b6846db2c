#!/usr/bin/env python
"""Write docs/seed-comparison.md: the computed decoupling fields of all 63 coordinate
input sets against the seed's claims (see geoauv.validation.seed_report)."""

from __future__ import annotations

import sys
from pathlib import Path

from geoauv.validation.seed_report import main

if __name__ == "__main__":
    root = Path(__file__).resolve().parent.parent
    sys.exit(main(sys.argv[1:], default_output=root / "docs" / "seed-comparison.md"))

"""Seed-checking tools: the thesis' statements as data and their comparison with the
computation (the layer just below the report and the CLI).

The core library (``analysis``, ``dynamics``, …) never imports this package.
:mod:`~geoauv.validation.seed_claims` transcribes the seed's claims on decoupling vector
fields; :mod:`~geoauv.validation.seed_report` compares them with
:func:`geoauv.analysis.decoupling_fields`, confirms disagreements with the dynamics model
and the simulator, and writes docs/seed-comparison.md
(``python -m geoauv.validation.seed_report``).
"""

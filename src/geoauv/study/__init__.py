"""Studies over many simulated runs: Monte-Carlo dispersion of a mission's schedule, and
the failure atlas of a vehicle (every thruster failure, analysed, planned and flown)."""

from .atlas import AtlasResult, run_atlas
from .montecarlo import STATISTICS, MonteCarloResult, montecarlo_options, run_montecarlo

__all__ = ["STATISTICS", "AtlasResult", "MonteCarloResult", "montecarlo_options", "run_atlas",
           "run_montecarlo"]

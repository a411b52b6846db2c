"""Studies over many simulated runs: Monte-Carlo dispersion of a mission's schedule."""

from .montecarlo import STATISTICS, MonteCarloResult, montecarlo_options, run_montecarlo

__all__ = ["STATISTICS", "MonteCarloResult", "montecarlo_options", "run_montecarlo"]

"""Benchmark: cost of the dynamics and the simulator, against an in-run baseline.

Baseline: a plain per-step forward-Euler loop over vehicles in the style of the common
marine simulators (one vehicle at a time, Euler angles integrated, 6×6 matrices built
per call).  Figures: µs per body_acceleration call, µs per fixed RKMK4 step for one
vehicle, and µs per vehicle-step of the batch RKMK4 at N = 1,000 and 10,000.

Run: python benchmarks/bench_dynamics.py [--json]
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from geoauv import body_acceleration, load_vehicle
from geoauv.dynamics import ModelParameters
from geoauv.simulation import simulate, simulate_batch


def _time(fn, repeat: int = 5, number: int = 1) -> float:
    """Best wall time of ``number`` calls, in seconds per call."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def baseline_euler_step(m, d_lin, d_quad, w, b, zb, eta, nu, tau, dt):
    """A textbook per-vehicle step: Fossen-style M, C(ν), D(ν), g(η) rebuilt each call,
    forward Euler on (η, ν) with Euler-angle kinematics (what the benchmark beats)."""
    phi, theta, psi = eta[3:]
    cphi, sphi, cth, sth, cpsi, spsi = (np.cos(phi), np.sin(phi), np.cos(theta),
                                        np.sin(theta), np.cos(psi), np.sin(psi))
    r = np.array([[cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
                  [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
                  [-sth, cth * sphi, cth * cphi]])
    t = np.array([[1, sphi * sth / cth, cphi * sth / cth], [0, cphi, -sphi],
                  [0, sphi / cth, cphi / cth]])
    mnu = m @ nu
    c = np.zeros((6, 6))
    c[0:3, 3:6] = -_skew(mnu[0:3])
    c[3:6, 0:3] = -_skew(mnu[0:3])
    c[3:6, 3:6] = -_skew(mnu[3:6])
    dmat = d_lin + np.diag(d_quad * np.abs(nu))
    g = np.array([(w - b) * sth, -(w - b) * cth * sphi, -(w - b) * cth * cphi,
                  zb * b * cth * sphi, zb * b * sth, 0.0])
    nudot = np.linalg.solve(m, tau - c @ nu - dmat @ nu - g)
    etadot = np.concatenate([r @ nu[:3], t @ nu[3:]])
    return eta + dt * etadot, nu + dt * nudot


def _skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def run(n_batch=(1_000, 10_000)) -> dict:
    v = load_vehicle("bluerov2-heavy")
    rng = np.random.default_rng(0)
    r = np.eye(3)
    xi = rng.normal(size=6) * 0.2
    w = rng.normal(size=6)
    results: dict[str, float] = {}

    # baseline: per-vehicle forward Euler step
    m = v.metric
    dl, dq = v.linear_damping, v.quadratic_damping.coefficients
    eta = np.zeros(6)
    results["baseline_euler_step_us"] = 1e6 * _time(
        lambda: baseline_euler_step(m, dl, dq, v.weight, v.buoyancy, v.cb[2], eta, xi, w, 0.01),
        number=2000)
    results["body_acceleration_us"] = 1e6 * _time(lambda: body_acceleration(v, r, xi, w),
                                                  number=2000)
    steps = 500
    results["rkmk4_step_single_us"] = 1e6 * _time(
        lambda: simulate(v, steps * 0.01, w, initial_twist=xi, dt=0.01, record_dt=steps * 0.01),
        repeat=3) / steps
    params = ModelParameters.from_vehicle(v)
    for n in n_batch:
        bp = params.batched(n)
        xi_b = rng.normal(size=(n, 6)) * 0.2
        nsteps = 50
        results[f"rkmk4_batch_{n}_us_per_vehicle_step"] = 1e6 * _time(
            lambda bp=bp, xi_b=xi_b, nsteps=nsteps: simulate_batch(
                bp, nsteps * 0.01, w, initial_twist=xi_b, dt=0.01, record="final"),
            repeat=3) / (nsteps * n)
    base = results["baseline_euler_step_us"]
    ratios = {k + "_vs_baseline": base / val for k, val in results.items()
              if k != "baseline_euler_step_us"}
    return {"figures_us": results, "speedup_vs_baseline": ratios}


def main() -> None:
    out = run()
    if "--json" in sys.argv:
        print(json.dumps(out, indent=2))
        return
    base = out["figures_us"]["baseline_euler_step_us"]
    print(f"{'figure':<44}{'µs':>12}{'× faster than baseline':>26}")
    for k, val in out["figures_us"].items():
        print(f"{k:<44}{val:>12.3f}{base / val:>26.2f}")


if __name__ == "__main__":
    main()

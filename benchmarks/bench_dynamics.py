"""Benchmark: cost of the dynamics and the simulator, against an in-run baseline.

Baseline: a plain per-step forward-Euler loop in numpy in the style of Fossen's
PythonVehicleSimulator (one vehicle at a time, Euler angles integrated, M, C(ν), D(ν),
g(η) rebuilt per call).  Figures, measured in interleaved rounds in the same process:
µs per body_acceleration call, µs per RKMK4 step of one vehicle through ``simulate``,
µs per vehicle-step of the plain compiled kernel (``run_block`` on prepared arrays) and
of ``simulate_batch`` at N = 1,000 and 10,000; each as a speed-up over the baseline.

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


def _kernel_runner(params: ModelParameters, n: int, nsteps: int, w, xi0):
    """The plain compiled kernel (geoauv.dynamics.compiled.run_block) on prepared arrays:
    what simulate_batch costs without its Python set-up (grids, inputs, records)."""
    from geoauv.dynamics.compiled import pack, run_block

    rows, tx, ty, tn, flags = pack(params)
    grid = np.linspace(0.0, nsteps * 0.01, nsteps + 1)
    wr = np.ascontiguousarray(np.broadcast_to(w, (nsteps, 3, 1, 6)))
    pidx = np.zeros(n, dtype=np.int64)
    widx = np.zeros(n, dtype=np.int64)
    rec = np.full(nsteps, -1, dtype=np.int64)
    rec[-1] = 1
    out_r, out_b, out_x = np.empty((n, 2, 3, 3)), np.empty((n, 2, 3)), np.empty((n, 2, 6))

    def go() -> None:
        rot = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        pos = np.zeros((n, 3))
        xi = np.array(np.broadcast_to(xi0, (n, 6)))
        code = np.zeros(n, dtype=np.int64)
        bad = np.full(n, -1, dtype=np.int64)
        run_block(rows, pidx, tx, ty, tn, flags, rot, pos, xi, code, bad, grid, 0, wr, widx,
                  1e3, rec, out_r, out_b, out_x)

    return go


def run(n_batch=(1_000, 10_000), rounds: int = 5) -> dict:
    """Interleaved rounds (baseline, kernel, single, batch, …) so that load changes hit
    every figure alike; each figure is the median over the rounds of the best of a few."""
    v = load_vehicle("bluerov2-heavy")
    rng = np.random.default_rng(0)
    r = np.eye(3)
    xi = rng.normal(size=6) * 0.2
    w = rng.normal(size=6)
    m = v.metric
    dl, dq = v.linear_damping, v.quadratic_damping.coefficients
    eta = np.zeros(6)
    params = ModelParameters.from_vehicle(v)
    steps = 500
    nsteps = 50
    batches = {n: (params.batched(n), rng.normal(size=(n, 6)) * 0.2) for n in n_batch}
    kernels = {n: _kernel_runner(params, n, nsteps, w, xi) for n in n_batch}
    jobs = {
        "baseline_euler_step_us": (lambda: baseline_euler_step(
            m, dl, dq, v.weight, v.buoyancy, v.cb[2], eta, xi, w, 0.01), 1, 500),
        "body_acceleration_us": (lambda: body_acceleration(v, r, xi, w), 1, 500),
        "rkmk4_step_single_us": (lambda: simulate(
            v, steps * 0.01, w, initial_twist=xi, dt=0.01, record_dt=steps * 0.01), steps, 1),
    }
    for n in n_batch:
        bp, xi_b = batches[n]
        jobs[f"kernel_{n}_us_per_vehicle_step"] = (kernels[n], nsteps * n, 1)
        jobs[f"rkmk4_batch_{n}_us_per_vehicle_step"] = (
            lambda bp=bp, xi_b=xi_b: simulate_batch(bp, nsteps * 0.01, w, initial_twist=xi_b,
                                                    dt=0.01, record="final"), nsteps * n, 1)
    for fn, _, _ in jobs.values():  # compile / load the cache before timing
        fn()
    samples: dict[str, list[float]] = {k: [] for k in jobs}
    for _ in range(rounds):
        for key, (fn, per, number) in jobs.items():
            samples[key].append(1e6 * _time(fn, repeat=3, number=number) / per)
    results = {k: float(np.median(v_)) for k, v_ in samples.items()}
    base = results["baseline_euler_step_us"]
    ratios = {k + "_vs_baseline": base / val for k, val in results.items()
              if k != "baseline_euler_step_us"}
    return {"figures_us": results, "speedup_vs_baseline": ratios, "rounds": rounds}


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

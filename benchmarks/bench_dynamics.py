"""Benchmark: cost of the dynamics and the simulator, against in-run baselines.

Baseline: a plain per-step forward-Euler loop in numpy in the style of Fossen's
PythonVehicleSimulator (one vehicle at a time, Euler angles integrated, M, C(ν), D(ν),
g(η) rebuilt per call).  Figures, measured in interleaved rounds in the same process:
µs per body_acceleration call, µs per RKMK4 step of one vehicle through ``simulate``,
µs per vehicle-step of the plain compiled kernel (``fly_block`` on prepared arrays) and
of ``simulate_batch`` at N = 1,000 and 10,000; each as a speed-up over the baseline.

Peers (issue 20), at N = 1,000, 10,000 and 100,000 vehicles, CPU time per vehicle-step
(all threads), interleaved rounds, best of the rounds: geoauv's plain kernel and
``simulate_batch`` against a hand-written Numba kernel of the same RKMK4 scheme
(benchmarks/hand_kernel.py, the baseline) and against JAX jit + vmap on the CPU
(benchmarks/jax_kernel.py; skipped when JAX is not installed).  Every peer's final
states are checked against geoauv's first.

Run: python benchmarks/bench_dynamics.py [--json]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from geoauv import body_acceleration, load_vehicle
from geoauv.dynamics import ModelParameters
from geoauv.simulation import simulate, simulate_batch

sys.path.insert(0, str(Path(__file__).resolve().parent))   # the peers beside this file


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
    """The plain compiled kernel (geoauv.dynamics.compiled.fly_block, its wrench given in
    advance) on prepared arrays: what simulate_batch costs without its Python set-up
    (grids, inputs, records).  Returns a callable that runs it and returns the final
    (rot, pos, xi)."""
    from geoauv.dynamics.compiled import DIRECT, fly_block, pack

    rows, tx, ty, tn, flags = pack(params)
    grid = np.linspace(0.0, nsteps * 0.01, nsteps + 1)
    forces = np.ascontiguousarray(np.broadcast_to(w, (1, 1, 6)))
    frow = np.zeros((nsteps, 3), dtype=np.int64)
    zi = np.zeros(n, dtype=np.int64)
    rec = np.full(nsteps, -1, dtype=np.int64)
    rec[-1] = 1
    out_r, out_b, out_x = np.empty((n, 2, 3, 3)), np.empty((n, 2, 3)), np.empty((n, 2, 6))
    e1, e2, e3 = np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0, 0))
    ei = np.zeros((0, 3), dtype=np.int64)

    def go():
        rot = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        pos = np.zeros((n, 3))
        xi = np.array(np.broadcast_to(xi0, (n, 6)))
        code = np.zeros(n, dtype=np.int64)
        bad = np.full(n, -1, dtype=np.int64)
        fly_block(rows, zi, tx, ty, tn, flags, rot, pos, xi, code, bad, grid, 0, zi, nsteps,
                  forces, frow, zi, e2, e1, e1, e2, e2, zi, e3, e2, e2, ei, e3, e3, ei, e2,
                  DIRECT, 1e3, rec, out_r, out_b, out_x, np.zeros(n),
                  np.zeros(n, dtype=np.bool_))
        return rot, pos, xi

    return go


def peers(n_peer=(1_000, 10_000, 100_000), rounds: int = 5,
          vehicle_steps: int = 1_000_000) -> dict:
    """geoauv's kernel and simulate_batch against the hand-written kernel and JAX (module
    doc); CPU µs per vehicle-step and the ratios."""
    import hand_kernel
    import jax_kernel

    v = load_vehicle("bluerov2-heavy")
    rng = np.random.default_rng(0)
    xi = rng.normal(size=6) * 0.2
    w = rng.normal(size=6)
    params = ModelParameters.from_vehicle(v)
    with_jax = jax_kernel.available()
    out: dict = {"jax": with_jax, "rounds": rounds, "sizes": {}}
    for n in n_peer:
        nsteps = max(10, vehicle_steps // n)
        bp = params.batched(n)
        jobs = {
            "kernel": _kernel_runner(params, n, nsteps, w, xi),
            "simulate_batch": lambda bp=bp, nsteps=nsteps: simulate_batch(
                bp, nsteps * 0.01, w, initial_twist=xi, dt=0.01, record="final"),
            "hand": hand_kernel.run_hand(v, n, nsteps, 0.01, w, xi),
        }
        if with_jax:
            jobs["jax"] = jax_kernel.run_jax(v, n, nsteps, 0.01, w, xi)
        finals = {k: fn() for k, fn in jobs.items()}      # compile / load, and results
        ref_b = finals["kernel"][1]
        agree = {"simulate_batch": float(np.abs(finals["simulate_batch"].positions[:, -1]
                                                - ref_b).max()),
                 **{k: float(np.abs(finals[k][1] - ref_b).max())
                    for k in ("hand", "jax") if k in finals}}
        cpu: dict[str, list[float]] = {k: [] for k in jobs}
        for _ in range(rounds):
            for key, fn in jobs.items():
                t0 = time.process_time()
                fn()
                cpu[key].append(time.process_time() - t0)
        us = {k: 1e6 * min(t) / (n * nsteps) for k, t in cpu.items()}
        ratios = {f"{k}_vs_hand": us[k] / us["hand"] for k in ("kernel", "simulate_batch")}
        if with_jax:
            ratios.update({f"{k}_vs_jax": us[k] / us["jax"]
                           for k in ("kernel", "simulate_batch")})
        out["sizes"][str(n)] = {"steps": nsteps, "cpu_us_per_vehicle_step": us,
                                "ratios": ratios, "max_position_difference_m": agree}
    return out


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
    return {"figures_us": results, "speedup_vs_baseline": ratios, "rounds": rounds,
            "peers": peers(n_peer=(1_000,) if n_batch == (1_000,) else (1_000, 10_000, 100_000),
                           rounds=rounds)}


def main() -> None:
    out = run()
    if "--json" in sys.argv:
        print(json.dumps(out, indent=2))
        return
    base = out["figures_us"]["baseline_euler_step_us"]
    print(f"{'figure':<44}{'µs':>12}{'× faster than baseline':>26}")
    for k, val in out["figures_us"].items():
        print(f"{k:<44}{val:>12.3f}{base / val:>26.2f}")
    print("\npeers, CPU µs per vehicle-step (ratios: geoauv ÷ peer, < 1 is faster)")
    for n, row in out["peers"]["sizes"].items():
        us = row["cpu_us_per_vehicle_step"]
        print(f"N = {n:>6}: " + ", ".join(f"{k} {val:.3f}" for k, val in us.items())
              + " | " + ", ".join(f"{k} {val:.2f}" for k, val in row["ratios"].items()))


if __name__ == "__main__":
    main()

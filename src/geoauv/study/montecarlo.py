"""Monte-Carlo robustness of a mission's exported thruster schedule.

:func:`run_montecarlo` plans the mission once, takes the piecewise-constant thruster
schedule that ``geoauv run`` exports (:func:`geoauv.mission.mission_schedule`) and
simulates it on N perturbed vehicles (:mod:`geoauv.study.perturbations`) with the
vectorised :func:`~geoauv.simulation.simulate_batch`, chunk by chunk.  Thruster k of
sample i gives

    f_ik(t) = clip(deadband_ik(gain_ik · u_k(t)), limits_k),   deadband: |x| < d → 0,

so the body wrench is B f_i(t) (N, 6).  With ``feedback=True`` every sample is also run
with feed-forward + SE(3) feedback (LQR by default, :mod:`geoauv.mission.tracking`)
through the same perturbed thrusters.

Chunks run in this process by default (Dask is not imported), or as one task each on a
dask.distributed cluster (``scheduler=ADDRESS`` or ``workers=K``).  The draws are made
up-front for all samples, and a chunk's result depends only on its samples, so the
table is identical for any chunk size and any cluster.  Schema and outputs:
docs/montecarlo.md.
"""

from __future__ import annotations

import csv
import math
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._display import resolution
from .._optional import require
from .._validate import check_scheduler, check_workers
from .._work import BATCH_STEPS_PER_SECOND, announce
from ..dynamics.parameters import ModelParameters
from ..errors import InputError
from ..geometry.so3 import rotation_angle
from ..io import write_atomically
from ..mission.tracking import DEFAULT_BANDWIDTH, FEEDBACK_LAWS, Reference, hold_index
from .parallel import Progress, executed_text, run_tasks, scheduler_slots
from .perturbations import Draws, Perturbation, apply, draw, perturbations_from

__all__ = ["MonteCarloResult", "run_montecarlo", "montecarlo_options", "STATISTICS"]

Array = NDArray[np.float64]

#: The statistics reported for every error column.
STATISTICS = ("mean", "p50", "p90", "p95", "p99", "max")
_MC_KEYS = ("samples", "seed", "chunk_size", "dt", "tolerance", "feedback", "bandwidth",
            "feedback_law", "perturb")
_HIST_BINS = 30


# ---------------------------------------------------------------------------- options
def montecarlo_options(mission: Any) -> dict[str, Any]:
    """The mission's validated ``[montecarlo]`` table (docs/montecarlo.md).

    Parameters
    ----------
    mission : Mission
        The mission.

    Returns
    -------
    dict
        The options, {} if the mission has no such table.

    Raises
    ------
    InputError
        An unknown key or a bad value in the table.
    """
    raw = getattr(mission, "raw", {}) or {}
    table = raw.get("montecarlo", {})
    if not isinstance(table, dict):
        raise InputError(f"montecarlo: expected a table, found {type(table).__name__}")
    for k in table:
        if k not in _MC_KEYS:
            raise InputError(f"montecarlo.{k}: expected one of {', '.join(_MC_KEYS)}, "
                             f"found unknown key '{k}'")
    out = dict(table)
    for key, kind in (("samples", int), ("seed", int), ("chunk_size", int)):
        if key in out and (not isinstance(out[key], int) or isinstance(out[key], bool)
                           or out[key] < (0 if key == "seed" else 1)):
            raise InputError(f"montecarlo.{key}: expected a positive integer, "
                             f"found {out[key]!r}")
        if key in out:
            out[key] = kind(out[key])
    for key in ("dt", "tolerance", "bandwidth"):
        if key in out:
            v = out[key]
            if isinstance(v, bool) or not isinstance(v, int | float) or not v > 0 \
                    or not math.isfinite(v):
                raise InputError(f"montecarlo.{key}: expected a positive number, found {v!r}")
            out[key] = float(v)
    if "feedback_law" in out and out["feedback_law"] not in FEEDBACK_LAWS:
        raise InputError(f"montecarlo.feedback_law: expected one of "
                         f"{', '.join(FEEDBACK_LAWS)}, found {out['feedback_law']!r}")
    if "feedback" in out and not isinstance(out["feedback"], bool):
        raise InputError(f"montecarlo.feedback: expected true or false, found "
                         f"{out['feedback']!r}")
    if "perturb" in out and not isinstance(out["perturb"], dict):
        raise InputError("montecarlo.perturb: expected a table of NAME = \"DIST\"")
    return out


# ---------------------------------------------------------------------------- chunk job
@dataclass(frozen=True)
class _Job:
    """Everything a chunk needs (picklable, no plan object)."""

    params: ModelParameters
    start: tuple[Array, Array]
    goal: tuple[Array, Array]
    times: Array
    forces: Array
    thruster_matrix: Array
    lower: Array
    upper: Array
    duration: float
    dt: float
    grid: Array
    reference: Reference
    controller: Any = None            # TrackingController or None


#: With ``workers`` (or a running ``distributed.Client`` as the scheduler) and no explicit
#: chunk size, chunks are cut so that every worker gets about this many tasks.
TASKS_PER_WORKER = 4


def _produced(u: Array, gain: Array, deadband: Array, lo: Array, hi: Array) -> Array:
    f = gain * u
    f = np.where(np.abs(f) < deadband, 0.0, f)
    return np.clip(f, lo, hi)


def _sim_chunk(job: _Job, batch: Any, closed: bool) -> dict[str, Array]:
    from ..simulation import simulate_batch
    from ..simulation.inputs import ControlInput, ThrusterLaw

    lo, hi = job.lower, job.upper
    ref = job.reference
    if closed:
        # the controller's law in the compiled loop, through the perturbed thrusters
        law = job.controller.thruster_law(job.thruster_matrix, gain=batch.gain,
                                          deadband=batch.deadband, track_deviation=True)
    else:
        law = ThrusterLaw(job.times, job.forces, job.thruster_matrix, lo, hi,
                          gain=batch.gain, deadband=batch.deadband, reference=ref,
                          track_deviation=True)
    wrench = _Wrench(job, batch)
    control = ControlInput(wrench.zero if closed else wrench, job.times[1:].copy(),
                           description="perturbed thrusters", law=law,
                           feedback=wrench.feedback if closed else None)
    res = simulate_batch(batch.params, job.duration, control,
                         initial_pose=(batch.initial_rotation, batch.initial_position),
                         dt=job.dt, record="final")
    if closed:
        sat = np.asarray(res.saturated, dtype=bool)
    else:
        # saturation: gain · u beyond a limit at some step (gain may be negative)
        umax, umin = job.forces.max(axis=0), job.forces.min(axis=0)
        fmax = np.maximum(batch.gain * umax, batch.gain * umin)
        fmin = np.minimum(batch.gain * umax, batch.gain * umin)
        keep_hi = np.abs(fmax) >= batch.deadband
        keep_lo = np.abs(fmin) >= batch.deadband
        sat = (((fmax > hi + 1e-9) & keep_hi) | ((fmin < lo - 1e-9) & keep_lo)).any(axis=1)
    pos = res.positions[:, -1]
    rot = res.rotations[:, -1]
    _, b_end, _ = ref.at(job.duration)
    dev = np.maximum(np.asarray(res.max_tracking_deviation),
                     np.linalg.norm(pos - b_end, axis=-1))
    goal_r, goal_b = job.goal
    return {
        "position_error": np.linalg.norm(pos - goal_b, axis=-1),
        "attitude_error": np.degrees(rotation_angle(goal_r, rot)),
        "max_tracking_deviation": dev,
        "saturated": sat.copy(),
        "status": np.asarray(res.status).astype(str),
    }


class _Wrench:
    """The wrench of a chunk's perturbed thrusters (N, 6), open loop at time t or with
    the controller's feedback: the Python reference of the compiled law (it gives the
    wrenches recorded with the two recorded states)."""

    def __init__(self, job: _Job, batch: Any) -> None:
        self.job, self.batch = job, batch
        self.zeros = np.zeros((batch.gain.shape[0], 6))

    def _through(self, u: Array) -> Array:
        j, b = self.job, self.batch
        return _produced(u, b.gain, b.deadband, j.lower, j.upper) @ j.thruster_matrix.T

    def __call__(self, t: float) -> Array:
        return self._through(self.job.forces[hold_index(self.job.times, t)])

    def zero(self, t: float) -> Array:
        return self.zeros

    def feedback(self, t: float, rot: Array, pos: Array, xi: Array) -> Array:
        return self._through(self.job.controller.command(t, rot, pos, xi))


def _run_chunk(job: _Job, draws: Draws, feedback: bool) -> dict[str, Array]:
    """Simulate one chunk."""
    batch = apply(job.params, draws, job.start)
    out = _sim_chunk(job, batch, closed=False)
    if feedback:
        for k, v in _sim_chunk(job, batch, closed=True).items():
            out[f"feedback_{k}"] = v
    return out


class _Chunks(Sequence[Draws]):
    """The chunks' draws, each taken only when its task starts (in-process, one chunk's
    copy at a time)."""

    def __init__(self, draws: Draws, bounds: list[tuple[int, int]]) -> None:
        self.draws, self.bounds = draws, bounds

    def __len__(self) -> int:
        return len(self.bounds)

    def __getitem__(self, i: Any) -> Any:
        a, b = self.bounds[i]
        return self.draws.take(a, b)


def _run_chunk_of(shared: tuple[_Job, bool], draws: Draws) -> dict[str, Array]:
    """One task of :func:`~geoauv.study.parallel.run_tasks`: the chunk of ``draws`` (a
    module-level function, so that Dask can ship it)."""
    job, feedback = shared
    return _run_chunk(job, draws, feedback)


# ---------------------------------------------------------------------------- result
def _stats(x: Array) -> dict[str, float | None]:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return dict.fromkeys(STATISTICS)
    q = np.percentile(x, [50, 90, 95, 99])
    return {"mean": float(x.mean()), "p50": float(q[0]), "p90": float(q[1]),
            "p95": float(q[2]), "p99": float(q[3]), "max": float(x.max())}


def rankdata(x: Array) -> Array:
    """Ranks 1..n of x, ties given their average rank (as scipy.stats.rankdata; written here
    so that a study does not import scipy.stats, 2 s).

    Parameters
    ----------
    x : (n,) array
        Values.

    Returns
    -------
    (n,) ndarray of float
        Their ranks.
    """
    x = np.asarray(x)
    order = np.argsort(x, kind="mergesort")
    xs = x[order]
    new = np.concatenate([[True], xs[1:] != xs[:-1]])
    group = np.cumsum(new) - 1
    starts = np.flatnonzero(np.concatenate([new, [True]]))
    average = 0.5 * (starts[:-1] + starts[1:] - 1) + 1.0
    ranks = np.empty(x.size)
    ranks[order] = average[group]
    return ranks


def _spearman(x: Array, y: Array) -> float | None:
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3:
        return None
    rx, ry = rankdata(x[ok]), rankdata(y[ok])
    sx, sy = rx.std(), ry.std()
    if sx == 0 or sy == 0:
        return None
    return float(np.mean((rx - rx.mean()) * (ry - ry.mean())) / (sx * sy))


def _sensitivity(table: dict[str, Array], draw_columns: Sequence[str], target: str
                 ) -> dict[str, Any]:
    rho = {c: _spearman(np.asarray(table[c], float), np.asarray(table[target], float))
           for c in draw_columns}
    ranked = [(c, r) for c, r in rho.items() if r is not None]
    top = max(ranked, key=lambda cr: abs(cr[1]))[0] if ranked else None
    return {"method": "Spearman rank correlation", "target": target, "rho": rho,
            "most_influential": top}


#: Below these spreads (m, degrees; the display resolution of :mod:`geoauv._display`) the
#: errors of a study have no spread: they differ by round-off only, and their histogram
#: is one bin saying so.
SPREAD_RESOLUTION = {"position_error": resolution("m"), "attitude_error": resolution("°")}


def _histogram(x: Array, resolution: float) -> dict[str, Any]:
    """Histogram of the finite errors ``x``: ``edges`` and ``counts`` of
    :data:`_HIST_BINS` bins, or, when the errors spread less than ``resolution``, one bin
    with ``no_spread`` true (a histogram of round-off would be noise, and numpy refuses
    bins narrower than the floats can tell apart)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"edges": [], "counts": [], "no_spread": False}
    lo, hi = float(x.min()), float(x.max())
    flat = {"edges": [lo, hi], "counts": [int(x.size)], "no_spread": True,
            "resolution": resolution}
    if not hi - lo >= resolution:
        return flat
    try:
        counts, edges = np.histogram(x, bins=_HIST_BINS)
    except ValueError:                  # bins narrower than the floats around them
        return flat
    return {"edges": [float(e) for e in edges], "counts": [int(c) for c in counts],
            "no_spread": False}


@dataclass
class MonteCarloResult:
    """A study's table (one row per sample: ``sample``, the draws, then the outcomes
    ``position_error`` (m), ``attitude_error`` (deg), ``max_tracking_deviation`` (m),
    ``saturated``, ``status`` and with feedback the same names prefixed ``feedback_``)
    and its statistics (see :meth:`to_json`)."""

    table: dict[str, Array]
    draw_columns: list[str]
    statistics: dict[str, Any]
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        """The number of samples N (rows of the table)."""
        return int(self.table["sample"].size)

    @property
    def columns(self) -> list[str]:
        """The table's column names, in order."""
        return list(self.table)

    @property
    def probability_of_saturation(self) -> float:
        """Fraction of samples in which a thruster saturates."""
        return float(self.statistics["probability_of_saturation"])

    def to_json(self) -> dict[str, Any]:
        """The statistics document written as ``montecarlo.json``.

        Returns
        -------
        dict
            The run information, then the statistics.
        """
        return {**self.info, **self.statistics}

    def to_csv(self, path: str | Path) -> None:
        """Write the table as CSV (floats with repr precision).

        Parameters
        ----------
        path : str or Path
            The file written.
        """
        cols = self.columns

        def writer(tmp: Path) -> None:
            with open(tmp, "w", newline="", encoding="utf-8") as fh:
                w = csv.writer(fh)
                w.writerow(cols)
                data = [self.table[c] for c in cols]
                for i in range(self.n_samples):
                    w.writerow([_cell(d[i]) for d in data])

        write_atomically(path, writer)

    def to_parquet(self, path: str | Path) -> None:
        """Write the table as Parquet (needs pyarrow).

        Parameters
        ----------
        path : str or Path
            The file written.

        Raises
        ------
        MissingDependencyError
            pyarrow is not installed.
        """
        pa = require("pyarrow", "Parquet output", "parquet")
        pq = require("pyarrow.parquet", "Parquet output", "parquet")
        table = pa.table({c: np.asarray(v) for c, v in self.table.items()})

        def writer(tmp: Path) -> None:
            pq.write_table(table, str(tmp))

        write_atomically(path, writer)


def _cell(x: Any) -> str:
    if isinstance(x, np.bool_ | bool):
        return "true" if x else "false"
    if isinstance(x, np.integer | int):
        return str(int(x))
    if isinstance(x, np.floating | float):
        return repr(float(x))
    return str(x)


def _summarise(table: dict[str, Array], draw_columns: list[str], feedback: bool
               ) -> dict[str, Any]:
    def block(prefix: str) -> dict[str, Any]:
        return {
            "position_error": _stats(table[f"{prefix}position_error"]),
            "attitude_error": _stats(table[f"{prefix}attitude_error"]),
            "max_tracking_deviation": _stats(table[f"{prefix}max_tracking_deviation"]),
            "probability_of_saturation": float(np.mean(table[f"{prefix}saturated"])),
            "diverged": int(np.sum(table[f"{prefix}status"] != "success")),
            "sensitivity": _sensitivity(table, draw_columns, f"{prefix}position_error"),
            "histograms": {key: _histogram(table[f"{prefix}{key}"], res)
                           for key, res in SPREAD_RESOLUTION.items()},
        }

    out = {"units": {"position_error": "m", "attitude_error": "deg",
                     "max_tracking_deviation": "m"}, **block("")}
    if feedback:
        out["closed_loop"] = block("feedback_")
    return out


def _stderr_line(text: str) -> None:
    sys.stderr.write(f"geoauv: {text}\n")
    sys.stderr.flush()


# ---------------------------------------------------------------------------- the study
def _prepare(mission: Any, dt: float | None, feedback: bool, bandwidth: float,
             law: str = "lqr") -> tuple[_Job, Any]:
    from ..mission import mission_schedule, plan_mission
    from ..mission.tracking import (
        TrackingController,
        flown_reference,
        integrator_times,
        tabulated_reference,
    )

    plan = plan_mission(mission)
    sched = mission_schedule(mission, plan)
    v = mission.vehicle
    step = float(mission.simulation.dt if dt is None else dt)
    if not step > 0:
        raise InputError(f"dt: expected a positive number (s), found {dt}")
    grid, stages = integrator_times(sched.duration, step, sched.t[1:])
    # a refined plan is tracked along its nominal flight (its chain ends off the goal by
    # the drift the refinement absorbs)
    reference = (flown_reference(mission, plan, sched, step, stages)
                 if mission.refine.enabled else tabulated_reference(plan, stages))
    controller = (TrackingController.for_mission(mission, sched, reference, bandwidth,
                                                 law=law, dt=step)
                  if feedback else None)
    lo, hi = (np.asarray(x, dtype=float) for x in v.thrust_limits)
    r0, b0 = plan.start
    job = _Job(ModelParameters.from_vehicle(v), (np.asarray(r0, float), np.asarray(b0, float)),
               (np.asarray(plan.goal[0], float), np.asarray(plan.goal[1], float)),
               sched.t, sched.forces, np.asarray(v.thruster_matrix, dtype=float), lo, hi,
               float(sched.duration), step, grid, reference, controller)
    return job, sched


def _chunks(n: int, size: int) -> list[tuple[int, int]]:
    return [(a, min(a + size, n)) for a in range(0, n, size)]


def _load(mission: Any) -> Any:
    if isinstance(mission, str | Path):
        from ..mission import load_mission

        return load_mission(Path(mission))
    return mission


def run_montecarlo(
    mission: Any,
    n_samples: int | None = None,
    *,
    seed: int | None = None,
    perturbations: Iterable[str | Perturbation] | None = None,
    chunk_size: int | None = None,
    scheduler: Any = None,
    workers: int | None = None,
    feedback: bool | None = None,
    progress: Any = None,
    dt: float | None = None,
    bandwidth: float | None = None,
    feedback_law: str | None = None,
) -> MonteCarloResult:
    """Simulate a mission's exported thruster schedule on perturbed vehicles.

    Parameters
    ----------
    mission : a Mission or the path of a mission TOML file.
    n_samples : N (default the mission's ``montecarlo.samples``, else 1000).
    seed : seed of ``numpy.random.default_rng`` (default ``montecarlo.seed``, else 0).
    perturbations : ``NAME=DIST`` strings / Perturbation objects, added to (and
        overriding by name) the mission's ``[montecarlo.perturb]`` table.  No
        perturbation at all simulates the nominal vehicle N times.
    chunk_size : samples per vectorised batch (default ``montecarlo.chunk_size``, else
        2000, or with ``workers`` or a ``distributed.Client`` about 4 tasks per worker);
        it never changes the results.
    scheduler : the address of a running dask.distributed scheduler (or a
        ``distributed.Client``); each chunk becomes one task.
    workers : start a ``LocalCluster(n_workers=workers, threads_per_worker=1)`` for the
        call instead (at most :func:`geoauv._validate.max_workers`; more workers than
        samples are cut to the number of samples).  Its workers keep their scratch files
        in a temporary folder of their own, removed when the study ends.
    feedback : also run feed-forward + feedback on every sample (default
        ``montecarlo.feedback``, else False).
    progress : True for a tqdm bar (or one line per chunk) on stderr, a callable
        (done, total), or None / False for none.
    dt : fixed integration step, s (default ``montecarlo.dt``, else the mission's
        ``simulation.dt``).
    bandwidth : feedback bandwidth, rad/s, of the "pd" law (default
        ``montecarlo.bandwidth``, else 0.5).
    feedback_law : "lqr" (finite-horizon LQR along the plan, :mod:`geoauv.mission.lqr`)
        or "pd" (default ``montecarlo.feedback_law``, else "lqr").

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    InputError / MissionError : bad options or mission.  InfeasibleError : the plan has
    no schedule.  MissingDependencyError : Dask requested but not installed.
    """
    mission = _load(mission)
    opts = montecarlo_options(mission)
    n = int(opts.get("samples", 1000) if n_samples is None else n_samples)
    if n < 1:
        raise InputError(f"samples: expected a positive integer, found {n}")
    seed = int(opts.get("seed", 0) if seed is None else seed)
    size = int(opts.get("chunk_size", 2000) if chunk_size is None else chunk_size)
    if size < 1:
        raise InputError(f"chunk_size: expected a positive integer, found {size}")
    feedback = bool(opts.get("feedback", False) if feedback is None else feedback)
    bandwidth = float(opts.get("bandwidth", DEFAULT_BANDWIDTH) if bandwidth is None
                      else bandwidth)
    law = str(opts.get("feedback_law", "lqr") if feedback_law is None else feedback_law)
    if law not in FEEDBACK_LAWS:
        raise InputError(f"feedback_law: expected one of {', '.join(FEEDBACK_LAWS)}, "
                         f"found {law!r}")
    dt = opts.get("dt") if dt is None else dt
    if scheduler is not None and workers is not None:
        raise InputError("scheduler and workers: give one or the other, not both")
    if workers is not None:
        workers = min(check_workers(workers), n)
    if scheduler is not None:
        check_scheduler(scheduler)
    perts = perturbations_from(opts.get("perturb"), perturbations or ())

    started = time.perf_counter()
    job, sched = _prepare(mission, dt, feedback, bandwidth, law)
    v = mission.vehicle
    nt = job.thruster_matrix.shape[1]
    draws = draw(perts, n, nt, seed)
    slots = workers if workers is not None else scheduler_slots(scheduler)
    if slots is not None and chunk_size is None and "chunk_size" not in opts:
        # several tasks per worker (of a cluster started here, or of a running client's
        # cluster), so that Dask can balance them (the table does not depend on the
        # chunking)
        size = max(1, min(size, -(-n // (TASKS_PER_WORKER * int(slots)))))
    chunks = _chunks(n, size)
    if progress is True:
        # the work, known before it starts: samples x steps (twice with feedback)
        vehicle_steps = n * (job.duration / job.dt) * (2 if feedback else 1)
        announce(_stderr_line, f"montecarlo {mission.name}: {n:,} samples x "
                               f"{job.duration / job.dt:.3g} steps"
                               + (" (open loop and feedback)" if feedback else ""),
                 vehicle_steps / BATCH_STEPS_PER_SECOND)
    bar = Progress(progress, n, f"montecarlo {mission.name}", unit="sample")
    try:
        parts = run_tasks(_run_chunk_of, (job, feedback), _Chunks(draws, chunks),
                          scheduler=scheduler, cluster_workers=workers, progress=bar,
                          weights=[b - a for a, b in chunks], key="geoauv-mc")
    finally:
        bar.close()
    where = executed_text(scheduler=scheduler, cluster_workers=workers)
    elapsed = time.perf_counter() - started

    draw_cols = draws.columns()              # per-thruster columns numbered 1..n
    table: dict[str, NDArray[Any]] = {"sample": np.arange(n)}
    table.update(draw_cols)
    for key in parts[0]:
        table[key] = np.concatenate([p[key] for p in parts])
    stats = _summarise(table, list(draw_cols), feedback)
    info = {
        "mission": mission.name,
        "vehicle": v.name,
        "samples": n,
        "seed": seed,
        "chunk_size": size,
        "chunks": len(chunks),
        "dt": job.dt,
        "integrator": "rkmk4 (fixed step)",
        "duration": job.duration,
        "schedule_steps": int(sched.t.size),
        "perturbations": {p.name: str(p.distribution) for p in draws.perturbations},
        "feedback": feedback,
        "bandwidth": bandwidth if feedback and law == "pd" else None,
        "feedback_law": law if feedback else None,
        "executed": where,
        "wall_time": elapsed,
        "vehicle_seconds": n * job.duration * (2 if feedback else 1),
        "throughput": n * job.duration * (2 if feedback else 1) / elapsed if elapsed > 0
        else None,
    }
    return MonteCarloResult(table, list(draw_cols), stats, info)

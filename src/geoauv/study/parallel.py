"""Where a study's tasks run, and its progress bar: one code path for every study.

:func:`run_tasks` calls ``func(shared, item)`` for every item of a study (a chunk of
Monte-Carlo samples, a case of the failure atlas) and returns the results in the order
of the items, wherever they ran:

* in this process, one after the other (the default; nothing is imported);
* on ``processes=K`` local worker processes (:class:`concurrent.futures.ProcessPoolExecutor`,
  started with "spawn", so a worker never inherits a half-held lock of the parent);
* on a dask.distributed cluster: ``scheduler=ADDRESS`` (or a ``distributed.Client``), or a
  ``LocalCluster`` of ``cluster_workers=K`` processes started for the call, whose
  scheduler and workers keep their scratch files in a temporary folder of their own,
  removed at the end.  ``shared`` is scattered to every worker once; each item becomes
  one task.  A malformed or unreachable scheduler address is an InputError; K is at most
  64 per core (:func:`geoauv._validate.check_workers`).

A task's result depends only on ``shared`` and its item, so the results are the same
wherever the tasks ran.  A worker process runs each task with the caller's warning
filters and numpy floating-point error state (the CLI silences both; a worker must not
print a stray warning that the parent would have swallowed).

:class:`Progress` is the bar: tqdm when installed (the ``progress`` extra), otherwise
one line per update on stderr with the elapsed time and an estimate of the time left.
"""

from __future__ import annotations

import multiprocessing
import os
import shutil
import sys
import tempfile
import time
import uuid
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from .._optional import require
from .._validate import check_scheduler, check_workers
from ..errors import InputError

__all__ = ["Progress", "TaskFailure", "executed_text", "run_tasks", "scheduler_slots"]


# ---------------------------------------------------------------------------- progress
def _duration(seconds: float) -> str:
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {(s % 3600) // 60:02d} min"


class Progress:
    """A study's progress on stderr.

    Parameters
    ----------
    mode : True for a bar (tqdm, or one line per update without it), "lines" for the
        lines even with tqdm, a callable ``(done, total)``, or None / False for none.
    total : the amount of work (samples, cases).
    label : what is running, e.g. "montecarlo odin-heave".
    unit : the unit of ``total`` ("sample", "case").
    """

    def __init__(self, mode: Any, total: int, label: str, unit: str = "task") -> None:
        self.mode, self.total, self.done, self.bar = mode, int(total), 0, None
        self.label, self.unit = label, unit
        self.started = time.perf_counter()
        if mode is True:
            try:
                from tqdm import tqdm
            except ImportError:
                self.bar = None
            else:
                self.bar = tqdm(total=total, desc=label, unit=unit, file=sys.stderr)

    def update(self, n: int = 1) -> None:
        """Count ``n`` more units done.

        Parameters
        ----------
        n : the units just finished.
        """
        self.done += n
        if self.mode is None or self.mode is False:
            return
        if callable(self.mode) and self.mode is not True:
            self.mode(self.done, self.total)
        elif self.bar is not None:
            self.bar.update(n)
        else:
            sys.stderr.write(f"geoauv: {self.label}: {self.line()}\n")
            sys.stderr.flush()

    def line(self) -> str:
        """The fallback line: done/total, elapsed time and the time left at the mean rate.

        Returns
        -------
        str
            e.g. "12/37 cases, 3 min 05 s elapsed, about 6 min 25 s left".
        """
        elapsed = time.perf_counter() - self.started
        text = f"{self.done}/{self.total} {self.unit}s, {_duration(elapsed)} elapsed"
        if 0 < self.done < self.total:
            text += f", about {_duration(elapsed * (self.total - self.done) / self.done)} left"
        return text

    def close(self) -> None:
        """Close the bar (a no-op without tqdm)."""
        if self.bar is not None:
            self.bar.close()


# ---------------------------------------------------------------------------- tasks
class TaskFailure:
    """What :func:`run_tasks` returns in place of the result of a task that raised (with
    ``capture_errors``): the exception's type name and text."""

    def __init__(self, exc: BaseException, note: str = "") -> None:
        self.kind = type(exc).__name__
        self.text = (" ".join(str(exc).split()) or self.kind) + (f" ({note})" if note else "")

    def __repr__(self) -> str:
        return f"TaskFailure({self.kind}: {self.text})"


Environment = tuple[int, list[Any], dict[str, Any], int | None]


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _environment(workers: int | None = None) -> Environment:
    """The caller's process id, warning filters and numpy error state, for the workers;
    with ``workers`` (local worker processes on this machine), the compiled kernels'
    threads each worker may use: this machine's cores shared out, so that K workers
    whose batch kernels each start a thread per core do not run K threads per core."""
    import numpy as np

    errstate: dict[str, Any] = {k: v for k, v in np.geterr().items()}
    threads = None if workers is None else max(1, _cores() // max(1, int(workers)))
    return os.getpid(), list(warnings.filters), errstate, threads


def _pattern(regex: Any) -> str:
    return "" if regex is None else str(getattr(regex, "pattern", regex))


def _call(env: Environment, func: Callable[[Any, Any], Any], shared: Any, item: Any) -> Any:
    """Run one task; in another process, under the caller's warning filters and numpy
    error state, with its share of the cores (a module-level function, so that it can be
    shipped to a worker; a worker thread of the caller's own process shares its state
    already).  The thread count changes no result: a batch kernel's vehicles are
    independent."""
    import numpy as np

    pid, filters, errstate, threads = env
    if pid == os.getpid():
        return func(shared, item)
    if threads is not None:
        import numba

        numba.set_num_threads(min(int(threads), numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]
    with warnings.catch_warnings(), np.errstate(**errstate):
        warnings.resetwarnings()
        for action, message, category, module, lineno in reversed(filters):
            warnings.filterwarnings(action, _pattern(message), category, _pattern(module),
                                    lineno)
        return func(shared, item)


def scheduler_slots(scheduler: Any) -> int | None:
    """How many tasks a running Dask client's cluster runs at once (its workers'
    threads), to cut a study into enough tasks; None for anything else (an address is
    connected to only when the study runs).

    Parameters
    ----------
    scheduler : a ``distributed.Client``, an address, or None.

    Returns
    -------
    int or None
        The threads of the client's workers (at least 1), or None.
    """
    nthreads = getattr(scheduler, "nthreads", None)
    if scheduler is None or isinstance(scheduler, str) or not callable(nthreads):
        return None
    try:
        total = sum(int(v) for v in dict(nthreads()).values())
    except Exception:  # a client that cannot answer: the default chunk size stands
        return None
    return max(1, total)


def executed_text(*, scheduler: Any = None, cluster_workers: int | None = None,
                  processes: int | None = None) -> str:
    """Where :func:`run_tasks` runs the tasks, in words (a study's ``executed`` field).

    Parameters
    ----------
    scheduler, cluster_workers, processes : as for :func:`run_tasks`.

    Returns
    -------
    str
        "local", "local (K processes)", "dask (scheduler)" or "dask (LocalCluster of K
        workers)".
    """
    if scheduler is not None:
        return "dask (scheduler)"
    if cluster_workers is not None:
        return f"dask (LocalCluster of {int(cluster_workers)} workers)"
    if processes is not None and int(processes) > 1:
        return f"local ({int(processes)} processes)"
    return "local"


def run_tasks(func: Callable[[Any, Any], Any], shared: Any, items: Sequence[Any], *,
              scheduler: Any = None, cluster_workers: int | None = None,
              processes: int | None = None, progress: Progress | None = None,
              weights: Sequence[int] | None = None, order: Sequence[int] | None = None,
              on_result: Callable[[int, Any], None] | None = None,
              capture_errors: bool = False, key: str = "geoauv-task") -> list[Any]:
    """Run ``func(shared, item)`` for every item, here, on local processes or on Dask.

    Parameters
    ----------
    func : a module-level function (it is pickled for worker processes).
    shared : what every task needs (sent to each worker once on Dask).
    items : one per task.
    scheduler : the address of a running dask.distributed scheduler, or a
        ``distributed.Client``.
    cluster_workers : start a ``LocalCluster(n_workers=K, threads_per_worker=1)`` for the
        call.
    processes : run on K local worker processes (1 or None: in this process).
    progress : updated by ``weights[i]`` (default 1) as task i finishes.
    weights : the progress units of each task.
    order : the order in which tasks are started (default the items' order); the results
        come back in the items' order whatever it is.
    on_result : called with (i, result) as task i finishes, in the calling process.
    capture_errors : a task that raises (or whose worker is lost) gives a
        :class:`TaskFailure` instead of raising.
    key : the prefix of the Dask task keys.

    Returns
    -------
    list
        The results, in the order of ``items``.

    Raises
    ------
    InputError
        More than one of scheduler, cluster_workers and processes, or a count below 1.
    MissingDependencyError
        Dask asked for but not installed.
    """
    given = [name for name, v in (("scheduler", scheduler), ("workers", cluster_workers),
                                  ("processes", processes)) if v is not None]
    if len(given) > 1:
        raise InputError(f"{' and '.join(given)}: give one of them, not several")
    for name, count in (("workers", cluster_workers), ("processes", processes)):
        if count is not None:
            check_workers(count, name)
    n = len(items)
    sequence = list(range(n)) if order is None else [int(i) for i in order]
    if sorted(sequence) != list(range(n)):
        raise InputError("order: expected a permutation of the task indices")
    results: list[Any] = [None] * n

    def finish(i: int, value: Any) -> None:
        results[i] = value
        if on_result is not None:
            on_result(i, value)
        if progress is not None:
            progress.update(1 if weights is None else int(weights[i]))

    if scheduler is not None or cluster_workers is not None:
        _on_dask(func, shared, items, sequence, scheduler, cluster_workers, finish,
                 capture_errors, key)
    elif processes is not None and int(processes) > 1:
        _on_processes(func, shared, items, sequence, int(processes), finish, capture_errors)
    else:
        for i in sequence:
            try:
                value = func(shared, items[i])
            except Exception as exc:
                if not capture_errors:
                    raise
                value = TaskFailure(exc)
            finish(i, value)
    return results


#: why a pool breaks at its start, most often
_BROKEN = ("a worker process stopped; a script that starts worker processes must guard its "
           "work with `if __name__ == '__main__':`, and workers=1 runs in this process")


def _on_processes(func: Callable[[Any, Any], Any], shared: Any, items: Sequence[Any],
                  sequence: list[int], workers: int, finish: Callable[[int, Any], None],
                  capture_errors: bool) -> None:
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    env = _environment(workers)
    pool = ProcessPoolExecutor(max_workers=workers,
                               mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = {pool.submit(_call, env, func, shared, items[i]): i for i in sequence}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in sorted(done, key=lambda f: sequence.index(futures[f])):
                exc = fut.exception()
                if exc is not None and not capture_errors:
                    raise exc
                finish(futures[fut], fut.result() if exc is None else
                       TaskFailure(exc, _BROKEN if isinstance(exc, BrokenProcessPool) else ""))
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _on_dask(func: Callable[[Any, Any], Any], shared: Any, items: Sequence[Any],
             sequence: list[int], scheduler: Any, cluster_workers: int | None,
             finish: Callable[[int, Any], None], capture_errors: bool, key: str) -> None:
    distributed = require("distributed", "running a study on Dask", "dask")
    cluster = None
    scratch: str | None = None
    own_client = True
    if scheduler is not None and isinstance(scheduler, distributed.Client):
        client, own_client = scheduler, False
    elif scheduler is not None:
        check_scheduler(scheduler)
        try:
            client = distributed.Client(scheduler)
        except (OSError, ValueError, TypeError, TimeoutError) as exc:
            raise InputError(f"scheduler: expected a running Dask scheduler at {scheduler}, "
                             f"found none ({' '.join(str(exc).split()) or type(exc).__name__})"
                             ) from None
    else:
        # the scheduler and the workers keep their scratch files in one folder of ours,
        # removed at the end: nothing is left in TMPDIR
        dask = require("dask", "running a study on Dask", "dask")
        scratch = tempfile.mkdtemp(prefix="geoauv-dask-")
        try:
            with dask.config.set({"temporary-directory": scratch}):
                cluster = distributed.LocalCluster(n_workers=int(cluster_workers or 1),
                                                   threads_per_worker=1,
                                                   dashboard_address=None,
                                                   local_directory=scratch)
            client = distributed.Client(cluster)
        except BaseException:
            if cluster is not None:
                cluster.close()
            shutil.rmtree(scratch, ignore_errors=True)
            raise
    try:
        # a cluster started here shares this machine's cores; a scheduler's workers keep
        # their own setting
        env = _environment(cluster_workers)
        remote = client.scatter(shared, broadcast=True)
        tag = uuid.uuid4().hex[:12]
        # the scheduler starts the tasks by priority (higher first), not by submission
        futures = [client.submit(_call, env, func, remote, items[i], key=f"{key}-{i}-{tag}",
                                 pure=False, priority=len(sequence) - rank)
                   for rank, i in enumerate(sequence)]
        index = {f.key: i for f, i in zip(futures, sequence, strict=True)}
        for fut in distributed.as_completed(futures):
            i = index[fut.key]
            try:
                value = fut.result()
            except Exception as exc:
                if not capture_errors:
                    raise
                value = TaskFailure(exc)
            finish(i, value)
    finally:
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)

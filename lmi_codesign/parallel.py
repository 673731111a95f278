"""Running independent jobs (random starts, Pareto points, benchmark problems) on an executor.

Every job is a pure function call ``fn(*args)`` whose result depends only on its arguments (the
random starts carry their own seeds; serial jobs get deep copies of their arguments, as a worker
gets unpickled ones, so no cached state passes from job to job), so the results are identical
whichever executor ran them, and they are always returned in the order of the jobs.

Executors:

* ``"serial"`` -- in this process, one after the other (the default for one job or one worker);
* ``"processes"`` -- local processes (:class:`concurrent.futures.ProcessPoolExecutor`);
* a Dask ``distributed.Client``, or a scheduler address ``"tcp://HOST:PORT"`` -- a Dask cluster
  (optional dependency ``dask[distributed]``).
"""

from __future__ import annotations

import copy
import logging
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from .errors import InputFormatError

__all__ = ["ExecutorSpec", "run_jobs", "resolve_executor"]

#: Start method of the local worker processes (see :func:`run_jobs`).
_START_METHOD = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() \
    else "spawn"

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ExecutorSpec:
    """Where independent jobs run.

    Parameters
    ----------
    kind : {"serial", "processes", "dask"}
        The engine.
    workers : int or None
        Number of local processes (``"processes"`` only; default: CPU count).
    client : object
        A ``dask.distributed.Client`` (``"dask"`` only) or None.
    address : str or None
        A Dask scheduler address (``"dask"`` only) used when ``client`` is None.
    """

    kind: str = "serial"
    workers: int | None = None
    client: Any = None
    address: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("serial", "processes", "dask"):
            raise InputFormatError(f"executor: expected 'serial', 'processes' or 'dask', found "
                                   f"{self.kind!r}")
        if self.workers is not None and self.workers < 1:
            raise InputFormatError(f"executor: expected workers >= 1, found {self.workers}")
        if self.kind == "dask" and self.client is None and not self.address:
            raise InputFormatError("executor: a Dask executor needs a Client or a scheduler "
                                   "address such as tcp://127.0.0.1:8786")


def resolve_executor(executor: Any = None) -> ExecutorSpec:
    """Turn ``None``, a name, a scheduler address or a Dask ``Client`` into an ExecutorSpec."""
    if executor is None:
        return ExecutorSpec("serial")
    if isinstance(executor, ExecutorSpec):
        return executor
    if isinstance(executor, str):
        if executor.startswith(("tcp://", "tls://", "inproc://", "ucx://")):
            return ExecutorSpec("dask", address=executor)
        if executor in ("serial", "processes"):
            return ExecutorSpec(executor)
        raise InputFormatError(f"executor: expected 'serial', 'processes', a Dask scheduler "
                               f"address (tcp://HOST:PORT) or a Client, found {executor!r}")
    if type(executor).__name__ == "Client" and hasattr(executor, "submit"):
        return ExecutorSpec("dask", client=executor)
    raise InputFormatError(f"executor: cannot use an object of type {type(executor).__name__}")


def run_jobs(fn: Callable[..., Any], jobs: Sequence[tuple], executor: Any = None,
             progress: Callable[[int, Any], None] | None = None) -> list[Any]:
    """Run ``fn(*job)`` for every job and return the results in job order.

    Parameters
    ----------
    fn : callable
        A module-level (picklable) function.
    jobs : sequence of tuples
        Positional arguments of each call.
    executor : see :func:`resolve_executor`
    progress : callable, optional
        Called as ``progress(index, result)`` as each job finishes (in completion order for
        parallel executors).
    """
    spec = resolve_executor(executor)
    jobs = [tuple(j) for j in jobs]
    results: list[Any] = [None] * len(jobs)
    if spec.kind == "serial" or len(jobs) <= 1:
        for i, job in enumerate(jobs):
            # a deep copy is what a worker receives after pickling: state cached inside an
            # argument (a problem's warm-started norm evaluations) cannot leak from one job
            # into the next, so serial and parallel runs give the same results
            results[i] = fn(*copy.deepcopy(job))
            if progress:
                progress(i, results[i])
        return results
    if spec.kind == "processes":
        workers = min(spec.workers or os.cpu_count() or 1, len(jobs))
        # forkserver, not fork: a worker forked from a parent whose native thread pools are
        # running (Clarabel's, after an LMI step in the parent) can deadlock in its first solve
        # (measured: the ELMO alternation hung in a forked worker's Clarabel call)
        with ProcessPoolExecutor(max_workers=workers,
                                 mp_context=multiprocessing.get_context(_START_METHOD)) as pool:
            futures = {pool.submit(fn, *job): i for i, job in enumerate(jobs)}
            for fut in as_completed(futures):
                i = futures[fut]
                results[i] = fut.result()
                if progress:
                    progress(i, results[i])
        return results
    return _run_dask(fn, jobs, spec, results, progress)


def _run_dask(fn, jobs, spec: ExecutorSpec, results, progress):
    try:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise InputFormatError("executor: Dask is not installed; pip install "
                               "'lmi_codesign[dask]'") from exc
    client = spec.client
    own = client is None
    if own:
        log.info("connecting to Dask scheduler %s", spec.address)
        client = Client(spec.address)
    try:
        futures = [client.submit(fn, *job, pure=False) for job in jobs]
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in dask_completed(futures):
            i = index[fut.key]
            results[i] = fut.result()
            if progress:
                progress(i, results[i])
    finally:
        if own:
            client.close()
    return results

"""Seeded random restarts of the nonsmooth optimizer; the best start is kept and certified.

Every start is an independent job: :func:`run_start` is a pure function of
``(problem, options, index, seed)`` -- its start point comes from
``numpy.random.default_rng([seed, index])`` (start 0 is the structure's initial values when
``include_initial``) -- so the starts can run on any executor of :mod:`lmi_codesign.parallel`
(serial, local processes, Dask) and give the same results. One summary line per start is
logged and passed to the ``progress`` callback, like hinfstruct's ``Display='final'``.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from ...errors import StabilizationError, StructureError
from ...sizes import MAX_STARTS
from .._threads import one_blas_thread
from ._descent import box_centre
from .optimizer import NonsmoothOptions, minimize
from ..problem import TuningProblem
from ..result import SynthesisResult, make_result
from ...certify.tolerances import CERTIFY_RTOL

__all__ = ["TuneOptions", "StartResult", "start_point", "run_start", "run_starts",
           "scaled_restarts", "tune"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TuneOptions:
    """Options of a tuning run (any method; defaults in brackets).

    Parameters
    ----------
    starts : int
        Number of starts [5].
    seed : int
        Seed of the random starts [0].
    include_initial : bool
        Start 0 is the structure's initial values (the others are random) [True].
    time_limit : float or None
        Wall-clock *safety stop* for the synthesis in seconds; each of the ``starts`` jobs
        gets an equal share (so that a job's result does not depend on the executor) [None].
        The iteration budgets (``nonsmooth.max_iter`` per start, the LMI step budgets) decide
        a run; a run that the safety stop ends says so in its ``status`` (its result then
        depends on the machine's speed and load).
    nonsmooth : NonsmoothOptions
        Options of each local run.
    certify : bool
        Certify the best result (every channel) [True].
    certify_rtol : float
        Certification tightness goal [1e-6].
    certify_time_limit : float or None
        Certification time per channel [None].
    executor : str or object
        Where the starts run (:func:`lmi_codesign.parallel.resolve_executor`) ["serial"].
    method_options : object or None
        The method's own frozen options object, for the methods that have one (the
        ``"alternate"`` and ``"lmi"`` methods:
        :class:`lmi_codesign.synthesis.methods.MethodOptions`;
        None: that method's defaults). The ``"nonsmooth"`` method has none and refuses one.
    verbose : bool
        Progress lines for every LMI step, not only one per start and phase [False].
    """

    starts: int = 5
    seed: int = 0
    include_initial: bool = True
    time_limit: float | None = None
    nonsmooth: NonsmoothOptions = field(default_factory=NonsmoothOptions)
    certify: bool = True
    certify_rtol: float = CERTIFY_RTOL
    certify_time_limit: float | None = None
    executor: Any = "serial"
    method_options: Any = None
    verbose: bool = False

    def __post_init__(self) -> None:
        if int(self.starts) != self.starts or not 1 <= self.starts <= MAX_STARTS:
            raise StructureError(f"tune options: expected starts in 1..{MAX_STARTS} (an "
                                 f"integer), found {self.starts}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise StructureError(f"tune options: expected a non-negative integer seed, found "
                                 f"{self.seed}")
        if self.time_limit is not None and not self.time_limit > 0:
            raise StructureError(f"tune options: expected a positive time limit, found "
                                 f"{self.time_limit}")
        if not self.certify_rtol > 0:
            raise StructureError(f"tune options: expected certify_rtol > 0, found "
                                 f"{self.certify_rtol}")
        if not isinstance(self.nonsmooth, NonsmoothOptions):
            raise StructureError(f"tune options: nonsmooth must be NonsmoothOptions, found "
                                 f"{type(self.nonsmooth).__name__}")
        object.__setattr__(self, "starts", int(self.starts))
        object.__setattr__(self, "seed", int(self.seed))

    def job_options(self) -> NonsmoothOptions:
        """The local options of one start (its share of the time limit)."""
        if self.time_limit is None:
            return self.nonsmooth
        share = self.time_limit / self.starts
        tl = share if self.nonsmooth.time_limit is None else min(share,
                                                                 self.nonsmooth.time_limit)
        return replace(self.nonsmooth, time_limit=tl)


@dataclass(frozen=True, eq=False)
class StartResult:
    """Outcome of one start (picklable, executor-independent); ``stabilized``: its
    stabilization phase's outcome (:attr:`.optimizer.LocalResult.stabilized`)."""

    index: int
    seed: int
    theta0: np.ndarray
    theta: np.ndarray
    gamma: float
    stable: bool
    iterations: int
    stab_iterations: int
    evaluations: int
    status: str
    time_s: float
    trace: tuple[float, ...]
    stabilized: tuple | None = None

    def summary(self, starts: int | None = None) -> str:
        """One line, as hinfstruct's ``Display='final'``."""
        of = f"/{starts}" if starts else ""
        g = f"{self.gamma:.6g}" if math.isfinite(self.gamma) else "inf"
        return (f"start {self.index + 1}{of}: gamma = {g}"
                f"{'' if self.stable else ' (not stabilized)'}, {self.iterations} iterations"
                f" (+{self.stab_iterations} stabilization), {self.time_s:.2f} s, "
                f"stop: {self.status}")

    def to_dict(self) -> dict[str, Any]:
        return {"index": self.index, "seed": self.seed, "gamma": self.gamma,
                "stable": self.stable, "iterations": self.iterations,
                "stab_iterations": self.stab_iterations, "evaluations": self.evaluations,
                "status": self.status, "time_s": self.time_s, "trace": list(self.trace)}


def start_point(problem: TuningProblem, index: int, seed: int,
                include_initial: bool = True) -> np.ndarray:
    """The start of job ``index``: the initial values for index 0 (``include_initial``),
    else a draw of :meth:`ControllerStructure.random_start` with
    ``numpy.random.default_rng([seed, index])``."""
    s = problem.structure
    if include_initial and index == 0:
        return s.initial()
    return s.random_start(np.random.default_rng([int(seed), int(index)]))


@one_blas_thread
def run_start(problem: TuningProblem, options: NonsmoothOptions, index: int, seed: int,
              include_initial: bool = True, trace_every: int = 1,
              stabilized: tuple | None = None) -> StartResult:
    """One start: a pure function of its arguments (a job for any executor).
    ``stabilized``: the :attr:`StartResult.stabilized` of the same start under options that
    differ at most in the H-infinity phase (:func:`.optimizer.minimize`)."""
    theta0 = start_point(problem, index, seed, include_initial)
    t0 = time.monotonic()
    r = minimize(problem, theta0, options, raise_unstable=False, stabilized=stabilized)
    return _start_result(index, seed, theta0, r, time.monotonic() - t0, trace_every)


def _start_result(index: int, seed: int, theta0: np.ndarray, r, time_s: float,
                  trace_every: int = 1) -> StartResult:
    """The :class:`StartResult` of a local run ``r`` (:func:`.optimizer.minimize`) from
    ``theta0``."""
    trace = tuple(float(v) for v in r.history[::max(1, trace_every)])
    return StartResult(int(index), int(seed), theta0, np.asarray(r.theta, float), float(r.gamma),
                       bool(r.stable), int(r.iterations), int(r.stab_iterations),
                       int(r.evaluations), r.status, time_s, trace, r.stabilized)


def run_starts(problem: TuningProblem, options: TuneOptions,
               progress: Callable[[str], None] | None = None,
               stabilized: list | None = None) -> list[StartResult]:
    """Run every start (on ``options.executor``) and return them in start order.

    ``stabilized``: per start, the :attr:`StartResult.stabilized` of a run of the same starts
    whose options differ at most in the H-infinity phase (the stabilization is not repeated).
    """
    from ...parallel import run_jobs

    job_opts = options.job_options()
    stab = list(stabilized) if stabilized is not None else [None] * options.starts
    if len(stab) != options.starts:
        raise StructureError(f"run_starts: expected {options.starts} stabilization outcomes, "
                             f"found {len(stab)}")
    jobs = [(problem, job_opts, i, options.seed, options.include_initial, 1, stab[i])
            for i in range(options.starts)]

    def report(_i: int, res: StartResult) -> None:
        line = res.summary(options.starts)
        log.info(line)
        if progress:
            if options.verbose:
                for k, v in enumerate(res.trace):
                    progress(f"  start {res.index + 1} iteration {k}: gamma {v:.9g}")
            progress(line)

    return run_jobs(run_start, jobs, options.executor, report)


@one_blas_thread
def scaled_restarts(problem: TuningProblem, options: TuneOptions, theta: np.ndarray,
                    scales: tuple[float, ...], progress: Callable[[str], None] | None = None,
                    origin: str = "the best start") -> list[StartResult]:
    """Local runs from ``theta`` (a start's result) scaled away from the box centre by each
    factor of ``scales``, for those where the scaled point's closed loops are stable (one norm
    evaluation screens it; an unstable one costs no run).

    A local minimum at moderate gain can hide lower values along a high-gain direction (DIS2:
    every start of seed 1 ends at 1.05477 with ``||K|| = 8.3``; from ten times that point the
    descent goes on to 1.0227 at ``||K|| ~ 7e3``). The restarts are numbered after the starts
    (``options.starts + k``) and carry ``options.seed``; deterministic like the starts.
    ``origin`` names ``theta`` in the progress lines.
    """
    s = problem.structure
    centre = box_centre(s)
    job_opts = options.job_options()
    out = []
    for k, c in enumerate(scales):
        theta0 = s.clip(centre + float(c) * (np.asarray(theta, float) - centre))
        if not math.isfinite(problem.objective(theta0)):
            continue
        t0 = time.monotonic()
        r = minimize(problem, theta0, job_opts, raise_unstable=False)
        res = _start_result(options.starts + k, options.seed, theta0, r, time.monotonic() - t0)
        line = f"restart from {origin} scaled by {c:g}: " + res.summary().split(": ", 1)[1]
        log.info(line)
        if progress:
            progress(line)
        out.append(res)
    return out


def tune(problem: TuningProblem, options: TuneOptions | None = None,
         progress: Callable[[str], None] | None = None) -> SynthesisResult:
    """The ``"nonsmooth"`` method: seeded multistart, best start kept, then certified.

    Raises
    ------
    StabilizationError
        If no start found stabilizing parameters within the stabilization cap.
    StructureError
        If ``options.method_options`` is set (this method has no options of its own).
    """
    opts = options or TuneOptions()
    if opts.method_options is not None:
        raise StructureError(f"tune options: the \"nonsmooth\" method has no method options, "
                             f"found {type(opts.method_options).__name__}")
    t0 = time.monotonic()
    results = run_starts(problem, opts, progress)
    ok = [r for r in results if r.stable and math.isfinite(r.gamma)]
    if not ok:
        raise StabilizationError(
            f"problem {problem.name!r}: none of the {opts.starts} starts (seed {opts.seed}) "
            f"found stabilizing parameters (stabilization cap "
            f"{opts.nonsmooth.stab_max_iter} iterations, time limit "
            f"{opts.job_options().time_limit}); statuses: "
            f"{sorted({r.status for r in results})}")
    best = min(ok, key=lambda r: (r.gamma, r.index))
    safety = [f"start {r.index + 1}" for r in results if r.status == "time limit"]
    status = (f"time limit (safety stop: {len(safety)} start(s))" if safety else best.status)
    if progress:
        progress(f"best: start {best.index + 1}, gamma = {best.gamma:.9g}; certifying "
                 f"{len(problem.channels)} channel(s)")
    return make_result(problem, best.theta, method="nonsmooth", certify=opts.certify,
                       certify_rtol=opts.certify_rtol,
                       certify_time_limit=opts.certify_time_limit,
                       iterations=best.iterations + best.stab_iterations,
                       time_s=time.monotonic() - t0, seed=opts.seed, starts=opts.starts,
                       best_start=best.index, history=[r.to_dict() for r in results],
                       status=status, extra={"safety_stops": safety}, progress=progress)

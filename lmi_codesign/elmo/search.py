"""Search jobs of the ELMO co-design: seeded starts, restarted local runs, full-model polish.

Every function here that runs an optimization is a *job*: a pure function of its arguments
(the random starts carry their own seeds, see :func:`start_points`), so the jobs can run on any
executor of :mod:`lmi_codesign.parallel` and give the same results in the same order. Each job
gets a fixed time share (not "what is left of the strategy's budget"), so that its result does
not depend on which jobs ran before it; the time limits are safety stops, and a run that hits
one is reported (``status``) because its result then depends on the machine's speed.

Why the local runs are *restarted* (:func:`search_job`): the nonsmooth optimizer
(:func:`lmi_codesign.synthesis.nonsmooth.minimize`) builds a quasi-Newton / modified-Newton
metric along its path; on these stiff, lightly damped loops the metric can become poor and the
run stops ("iteration cap", "no descent") far from a local minimum. A fresh run from the end
point starts with a new metric; rounds continue while they decrease gamma by more than a
relative ``round_tol`` (iterated local search; the restart never accepts an increase, since
every step of the optimizer is a descent step).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

__all__ = ["SearchSpec", "StartOutcome", "search_job", "polish_job", "start_points",
           "perturbed_start"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SearchSpec:
    """Budget of one job: iterations per local run, restarts, time share, stability margin."""

    max_iter: int
    rounds: int
    round_tol: float
    time_limit: float
    margin: float


@dataclass(frozen=True, eq=False)
class StartOutcome:
    """Result of one start (picklable): full-model candidates and one summary row.

    ``candidates`` holds ``(gamma_full, theta)`` for the start point and the end of every
    round (floating-point gamma on the full model, ``inf`` if unstable there or too close to
    the imaginary axis, see :func:`~.codesign.checked_gamma`).
    """

    kind: str
    candidates: tuple
    row: dict
    error: str | None = None


def _local(problem, theta0, max_iter: int, time_limit: float, solver: Callable):
    from ..synthesis.nonsmooth import NonsmoothOptions

    opts = NonsmoothOptions(max_iter=max_iter, time_limit=max(time_limit, 1e-3))
    return solver(problem, theta0, opts, raise_unstable=False)


def search_job(search_problem, full_problem, theta0: np.ndarray, kind: str, spec: SearchSpec,
               solver: Callable | None = None) -> StartOutcome:
    """Restarted local runs from ``theta0`` on ``search_problem``, candidates on the full model.

    Rounds of :func:`~lmi_codesign.synthesis.nonsmooth.minimize` (``spec.max_iter``
    iterations each) from the previous round's end point, while a round decreases the search
    gamma by more than ``spec.round_tol`` (relative), within ``spec.time_limit`` seconds.
    A numerical failure of the optimizer (singular matrix at a bad random point) ends the job
    with ``error`` set; the candidates found so far are kept.
    """
    from .codesign import checked_gamma

    if solver is None:
        from ..synthesis.nonsmooth import minimize as solver
    t0 = time.monotonic()
    deadline = t0 + spec.time_limit
    x = np.asarray(theta0, float)
    cands = [(checked_gamma(full_problem, x, spec.margin), x)]
    g_prev, status, iters, rounds, g_search, error = math.inf, "", 0, 0, math.inf, None
    for _ in range(max(spec.rounds, 1)):
        left = deadline - time.monotonic()
        if left <= 0:
            status = "time limit"
            break
        try:
            r = _local(search_problem, x, spec.max_iter, left, solver)
        except (np.linalg.LinAlgError, ValueError, ArithmeticError) as exc:
            error = f"{type(exc).__name__}: {exc}"
            log.warning("ELMO start %s failed: %s", kind, error)
            break
        rounds += 1
        iters += int(r.iterations)
        status = r.status
        if not r.stable or not math.isfinite(r.gamma):
            break
        x = np.asarray(r.theta, float)
        g_search = float(r.gamma)
        cands.append((checked_gamma(full_problem, x, spec.margin), x))
        if not g_search < g_prev * (1.0 - spec.round_tol) or r.iterations == 0 \
                or r.status == "time limit":
            break
        g_prev = g_search
    g_full = min(c[0] for c in cands[1:]) if len(cands) > 1 else math.inf
    row = {"start": kind, "gamma_search": _num(g_search), "gamma_full": _num(g_full),
           "gamma_start": _num(cands[0][0]), "status": status if error is None else "failed",
           "rounds": rounds, "iterations": iters, "time_s": time.monotonic() - t0}
    if error is not None:
        row["error"] = error
    return StartOutcome(kind, tuple(cands), row, error)


def polish_job(full_problem, theta0: np.ndarray, gamma0: float, max_iter: int,
               time_limit: float, margin: float, solver: Callable | None = None
               ) -> tuple[float, np.ndarray, dict]:
    """A short local run on the full model from a candidate; never returns a worse one."""
    from .codesign import checked_gamma

    if solver is None:
        from ..synthesis.nonsmooth import minimize as solver
    t0 = time.monotonic()
    try:
        r = _local(full_problem, theta0, max_iter, time_limit, solver)
    except (np.linalg.LinAlgError, ValueError, ArithmeticError) as exc:
        return gamma0, np.asarray(theta0, float), {"error": str(exc)}
    g = checked_gamma(full_problem, r.theta, margin) if r.stable else math.inf
    info = {"from": _num(gamma0), "to": _num(g), "iterations": int(r.iterations),
            "status": r.status, "time_s": time.monotonic() - t0}
    if g <= gamma0:
        return g, np.asarray(r.theta, float), info
    return gamma0, np.asarray(theta0, float), info


def perturbed_start(structure, rng: np.random.Generator, spread: float = 4.0) -> np.ndarray:
    """A random start around the structure's initial values.

    Nonzero initial gains (the rigid-body PID) are multiplied by a log-uniform factor in
    ``[1/spread, spread]`` (their sign, which the rigid-body design fixes, is kept); gains
    whose initial value is 0 (the couplings the rigid-body design does not use: ``PD(y)``,
    piezo laws) are drawn as ``0.3 scale N(0, 1)`` with the parameter's random-start scale;
    the payload-mass ``delta`` keeps its initial value. The result is clipped to the bounds.
    :meth:`ControllerStructure.random_start` draws ``initial + scale N(0, 1)`` for every gain,
    which flips the PID's signs and rarely stabilizes the ELMO loops.
    """
    x = structure.initial()
    for i, p in enumerate(structure.parameters):
        if p.name.endswith(".delta"):
            continue
        if x[i] != 0.0:
            x[i] *= math.exp(rng.uniform(-math.log(spread), math.log(spread)))
        else:
            x[i] = 0.3 * p.scale * rng.standard_normal()
    return structure.clip(x)


def start_points(structure, n: int, seed: int, stream: int) -> list[np.ndarray]:
    """``n`` random starts, start ``k`` drawn with ``numpy.random.default_rng([seed, stream,
    k])`` (independent of the executor and of the other starts)."""
    return [perturbed_start(structure, np.random.default_rng([int(seed), int(stream), k]))
            for k in range(n)]


def distinct(cands: Sequence[tuple[float, np.ndarray]], rtol: float = 1e-9
             ) -> list[tuple[float, np.ndarray]]:
    """Finite candidates sorted by gamma, near-duplicates (same theta to ``rtol``) removed."""
    out: list[tuple[float, np.ndarray]] = []
    for g, th in sorted(cands, key=lambda c: c[0]):
        if not math.isfinite(g):
            continue
        if any(np.allclose(th, t2, rtol=rtol, atol=0) for _, t2 in out):
            continue
        out.append((g, th))
    return out


def _num(x):
    if x is None:
        return None
    x = float(x)
    return None if math.isnan(x) else ("inf" if math.isinf(x) else x)

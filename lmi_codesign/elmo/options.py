"""Options of the ELMO co-design run (one frozen object; every default in one place)."""

from __future__ import annotations

import math
import functools
from dataclasses import dataclass
from typing import Any, Callable

from ..errors import StructureError
from ..sizes import MAX_ELMO_ITER, MAX_ELMO_STARTS, MAX_MASSES, MAX_SEARCH_MODELS
from ..synthesis.alternate import (LMI_PHASE_PROBE, LMI_PHASE_STEPS, MAX_LMI_UNKNOWNS,
                                   SOLVER_MAX_ROUNDS)
from .tolerances import CERTIFY_RTOL, ROUND_TOL, STABILITY_MARGIN

__all__ = ["CodesignOptions"]


@dataclass(frozen=True)
class CodesignOptions:
    """Options of the co-design run (work budgets in iterations; times are safety stops).

    Parameters
    ----------
    starts : int
        Random starts per strategy, besides the warm and rigid-body starts [3].
    seed : int
        Seed of the random starts [0].
    max_iter : int
        Iterations of one local run [150] (with ``method="alternate"``: of each of its
        nonsmooth phases).
    method : {"alternate", "nonsmooth"}
        The local method of every search, polish and Pareto run ["alternate"]: the alternation
        of LMI path steps on the KYP bounded-real LMI (payload parameter held in the step,
        line-searched between phases) with the nonsmooth optimizer
        (:func:`lmi_codesign.synthesis.alternate.alternate_solver`), or the nonsmooth optimizer
        alone (:func:`lmi_codesign.synthesis.nonsmooth.optimizer.minimize`).
    lmi_steps : int
        LMI steps of one LMI phase [30].
    lmi_probe : int
        An LMI phase stops after this many steps when none beats the point handed over [3].
    lmi_rounds : int
        LMI/nonsmooth rounds of one alternation [3].
    max_lmi_unknowns : int or None
        LMI phases whose step LMI has more unknowns are skipped before any work (decided by the
        problem's size, so deterministic) [600, about 1 s per step on one core; ELMO strategies
        III and IV at 30 Hz have about 2300-2550]. None: never skipped.
    rounds : int
        Local runs per start, each restarted from the previous end point while it decreases
        the objective by more than ``round_tol`` (relative) [4] (:mod:`.search`).
    round_tol : float
        [1e-4].
    polish_iter : int
        Iterations of the refinement on the full model [20].
    polish_candidates : int
        Distinct best candidates polished on the full model [2].
    reduced_hz : float, None, or a tuple of them
        Search models: the flexible modes kept [Hz] (None = the full model, slow). Every start
        runs on every search model, and every candidate is re-evaluated on the full model,
        which decides [(30, 100)]. The Pareto re-tuning uses the first model only.
    certify_rtol : float
        Target tightness of each certified interval [1e-5].
    certify_fallbacks : int
        When the selected design cannot be certified, how many next-best distinct candidates
        are certified in turn (the first certified one is kept) [2].
    stability_margin : float
        Candidates whose closed-loop spectral abscissa exceeds ``-stability_margin`` [rad/s]
        are rejected [1e-4]: near-marginal loops (an almost cancelled pole at 0, e.g. an
        integral gain driven to 0) have finite norms but cannot be certified.
    pareto_masses : int
        Number of masses of the trade-off grid over the mass range (0 disables) [4].
    pareto_iter : int
        Iterations per local run of a Pareto point's search [60].
    target : float
        gamma_performance target of the largest admissible mass [1.05].
    safety_time : float
        Safety stop of one search job (a start, a polish, a Pareto point) [s] [600]; a job that
        reaches it says so in its status, since its result then depends on the machine.
    certify_time : float
        Safety stop of one certification [s] [120].
    executor : str, ExecutorSpec or dask Client
        Where the starts, polishes and Pareto masses run
        (:func:`lmi_codesign.parallel.resolve_executor`: "serial", "processes", a Dask
        scheduler address or Client) ["serial"]. Every job is seeded and budgeted in
        iterations, so the executors give the same designs.
    """

    starts: int = 3
    seed: int = 0
    max_iter: int = 150
    method: str = "alternate"
    lmi_steps: int = LMI_PHASE_STEPS
    lmi_probe: int = LMI_PHASE_PROBE
    lmi_rounds: int = SOLVER_MAX_ROUNDS
    max_lmi_unknowns: int | None = MAX_LMI_UNKNOWNS
    rounds: int = 4
    round_tol: float = ROUND_TOL
    polish_iter: int = 20
    polish_candidates: int = 2
    reduced_hz: float | None | tuple = (30.0, 100.0)
    certify_rtol: float = CERTIFY_RTOL
    certify_fallbacks: int = 2
    stability_margin: float = STABILITY_MARGIN
    pareto_masses: int = 4
    pareto_iter: int = 60
    target: float = 1.05
    safety_time: float = 600.0
    certify_time: float = 120.0
    executor: Any = "serial"

    def __post_init__(self) -> None:
        from ..parallel import resolve_executor

        resolve_executor(self.executor)  # raises InputFormatError for a bad executor
        ints = {"starts": 0, "max_iter": 1, "polish_iter": 0, "pareto_masses": 0,
                "certify_fallbacks": 0, "rounds": 1, "polish_candidates": 0, "pareto_iter": 1,
                "seed": 0, "lmi_steps": 1, "lmi_probe": 1, "lmi_rounds": 1}
        if self.method not in ("alternate", "nonsmooth"):
            raise StructureError(f"co-design options: method must be 'alternate' or "
                                 f"'nonsmooth', found {self.method!r}")
        m = self.max_lmi_unknowns
        if m is not None and (isinstance(m, bool) or not isinstance(m, (int, float))
                              or int(m) != m or m < 1):
            raise StructureError(f"co-design options: max_lmi_unknowns must be an integer >= 1 "
                                 f"or None, found {m!r}")
        if m is not None:
            object.__setattr__(self, "max_lmi_unknowns", int(m))
        for name, lo in ints.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or int(v) != v or v < lo:
                raise StructureError(f"co-design options: {name} must be an integer >= {lo}, "
                                     f"found {v!r}")
            object.__setattr__(self, name, int(v))
        for name, hi in (("starts", MAX_ELMO_STARTS), ("max_iter", MAX_ELMO_ITER),
                         ("polish_iter", MAX_ELMO_ITER), ("pareto_iter", MAX_ELMO_ITER),
                         ("pareto_masses", MAX_MASSES)):
            if getattr(self, name) > hi:
                raise StructureError(f"co-design options: {name} must be at most {hi} "
                                     f"(lmi_codesign.sizes), found {getattr(self, name)}")
        if self.pareto_masses == 1:
            raise StructureError("co-design options: pareto_masses must be 0 or >= 2, found 1")
        for name in ("certify_rtol", "certify_time", "safety_time", "target",
                     "stability_margin", "round_tol"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v > 0):
                raise StructureError(f"co-design options: {name} must be positive and finite, "
                                     f"found {v!r}")
        hz = self.reduced_hz if isinstance(self.reduced_hz, (tuple, list)) else (self.reduced_hz,)
        if not hz or any(h is not None and (isinstance(h, bool) or not isinstance(h, (int, float))
                                            or not h > 0 or not math.isfinite(h)) for h in hz):
            raise StructureError(f"co-design options: reduced_hz must be a positive frequency, "
                                 f"None, or a non-empty tuple of them, found {self.reduced_hz!r}")
        if len(hz) > MAX_SEARCH_MODELS:
            raise StructureError(f"co-design options: at most {MAX_SEARCH_MODELS} search models "
                                 f"(reduced_hz), found {len(hz)}")
        object.__setattr__(self, "reduced_hz", tuple(None if h is None else float(h) for h in hz))

    def local_solver(self) -> Callable[..., Any]:
        """The local method of ``method`` as ``solver(problem, theta0, NonsmoothOptions,
        raise_unstable=False)``, picklable (a module-level function or a
        :func:`functools.partial` of one) for the process and Dask executors."""
        if self.method == "nonsmooth":
            from ..synthesis.nonsmooth.optimizer import minimize

            return minimize
        from ..synthesis.alternate import alternate_solver

        return functools.partial(alternate_solver, lmi_steps=self.lmi_steps,
                                 probe=self.lmi_probe, max_rounds=self.lmi_rounds,
                                 max_lmi_unknowns=self.max_lmi_unknowns)

"""Golden-section search on single parameters: the alternation's phase for the parameters the
LMI path holds fixed (:mod:`.alternate`)."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .problem import TuningProblem
from .tolerances import LINE_SEARCH_XATOL

__all__ = ["line_search"]


def line_search(problem: TuningProblem, theta: np.ndarray, idx: Sequence[int], evals: int
                ) -> tuple[np.ndarray, int]:
    """Golden-section search on each parameter in ``idx`` (bounded); keep only decreases."""
    # scipy.optimize on first use: its import (~0.15 s) is not paid by the runs without
    # parameters held fixed in the LMI path (the usual case)
    from scipy.optimize import minimize_scalar

    s = problem.structure
    th = theta.copy()
    f0 = problem.objective(th)
    used = 0
    for i in idx:
        lo, hi = float(s.lower[i]), float(s.upper[i])
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
            continue

        def f(v, i=i):
            t = th.copy()
            t[i] = v
            val = problem.objective(t)
            return val if math.isfinite(val) else 1e300

        r = minimize_scalar(f, bounds=(lo, hi), method="bounded",
                            options={"maxiter": evals, "xatol": LINE_SEARCH_XATOL * (hi - lo)})
        used += int(r.nfev)
        if r.fun < f0:
            th[i] = float(r.x)
            f0 = float(r.fun)
    return th, used

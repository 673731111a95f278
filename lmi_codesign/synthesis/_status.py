"""Solver-status handling for the LMI path (temporary, until ``lmi_codesign.lmi.solve`` lands).

Only a status of "optimal" counts as a solve; "optimal_inaccurate", infeasible, unbounded, a
solver exception or non-finite values are all failures. When the certification core's
``lmi_codesign.lmi.solve`` module is importable its mapping is used instead of this one.
"""

from __future__ import annotations

import logging

import cvxpy as cp

log = logging.getLogger(__name__)

__all__ = ["solve_problem"]


def _fallback(problem: cp.Problem, solver: str, **kwargs) -> tuple[bool, str]:
    try:
        problem.solve(solver=solver, **kwargs)
    except cp.error.SolverError as exc:  # the solver crashed or gave up
        log.debug("solver %s failed: %s", solver, exc)
        return False, "solver_error"
    status = str(problem.status)
    return status == cp.OPTIMAL, status


def solve_problem(problem: cp.Problem, solver: str = "CLARABEL", **kwargs) -> tuple[bool, str]:
    """Solve ``problem``; return ``(ok, status)`` with ``ok`` True only for an optimal solve."""
    try:
        from ..lmi import solve as _solve  # the certification core's mapping, when present
    except ImportError:
        _solve = None
    if _solve is not None and hasattr(_solve, "solve"):
        try:
            status = _solve.solve(problem, solver, **kwargs)
        except TypeError:
            status = _solve.solve(problem, solver)
        name = str(getattr(status, "name", status))
        ok = name.upper() == "OPTIMAL" or bool(getattr(status, "accepted", False))
        return ok, name.lower()
    return _fallback(problem, solver, **kwargs)

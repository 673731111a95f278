"""Solver-status handling for the LMI path: a thin adapter over :mod:`lmi_codesign.lmi.solve`.

Only a status of "optimal" counts as a solve; "optimal_inaccurate", infeasible, unbounded, a
solver exception or non-finite values are all failures (the mapping is the certification
core's :class:`lmi_codesign.lmi.solve.SolveStatus`; this module only adapts its outcome).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import cvxpy as cp

__all__ = ["solve_problem"]


def solve_problem(problem: "cp.Problem", solver: str = "CLARABEL", **kwargs
                  ) -> tuple[bool, str]:
    """Solve ``problem``; return ``(ok, status)`` with ``ok`` True only for an optimal solve
    (:mod:`lmi_codesign.lmi.solve`, and with it cvxpy, imported on the first call)."""
    from ...lmi.solve import solve_detailed

    out = solve_detailed(problem, solver, **kwargs)
    return out.ok, out.status.value

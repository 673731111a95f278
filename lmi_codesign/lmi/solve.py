"""The one place that calls an SDP solver through cvxpy, and maps its status once.

Solver statuses are mapped onto :class:`SolveStatus`. Only :attr:`SolveStatus.OPTIMAL` counts as
a solve (:attr:`SolveStatus.accepted`): ``OPTIMAL_INACCURATE`` ("solved to reduced accuracy") is
never accepted as progress nor as a proof, and neither is any solver answer on its own -- a
certificate is issued only by :mod:`lmi_codesign.certify` after exact/rigorous verification.
(Clarabel reports "optimal" on badly scaled problems whose answer is wrong by 40x: scale before
solving and verify after.) cvxpy's "solution may be inaccurate" warning is not printed: the
status it announces is mapped to ``OPTIMAL_INACCURATE`` and refused like any other failure.

Supported solvers: ``CLARABEL`` (default), ``SCS``, ``CVXOPT`` and ``MOSEK`` where installed.
"""

from __future__ import annotations

import enum
import logging
import time
import warnings
from dataclasses import dataclass
from typing import Any

import cvxpy as cp

from ..errors import SolverError

__all__ = ["SolveStatus", "SolveOutcome", "SUPPORTED_SOLVERS", "available_solvers",
           "map_status", "solve", "solve_detailed"]

log = logging.getLogger(__name__)

#: SDP-capable solvers this package knows how to call (and bound in time).
SUPPORTED_SOLVERS = ("CLARABEL", "SCS", "CVXOPT", "MOSEK")

# option name of a wall-clock limit (seconds) per solver
_TIME_LIMIT_OPTION = {"CLARABEL": "time_limit", "SCS": "time_limit_secs"}


class SolveStatus(enum.Enum):
    """Outcome of a solve, common to all solvers."""

    OPTIMAL = "optimal"
    OPTIMAL_INACCURATE = "optimal_inaccurate"
    INFEASIBLE = "infeasible"
    INFEASIBLE_INACCURATE = "infeasible_inaccurate"
    UNBOUNDED = "unbounded"
    UNBOUNDED_INACCURATE = "unbounded_inaccurate"
    INFEASIBLE_OR_UNBOUNDED = "infeasible_or_unbounded"
    USER_LIMIT = "user_limit"
    SOLVER_ERROR = "solver_error"
    NOT_INSTALLED = "not_installed"

    @property
    def accepted(self) -> bool:
        """True only for ``OPTIMAL`` (the only status that counts as a solve)."""
        return self is SolveStatus.OPTIMAL


_CVXPY_MAP = {
    cp.OPTIMAL: SolveStatus.OPTIMAL,
    cp.OPTIMAL_INACCURATE: SolveStatus.OPTIMAL_INACCURATE,
    cp.INFEASIBLE: SolveStatus.INFEASIBLE,
    cp.INFEASIBLE_INACCURATE: SolveStatus.INFEASIBLE_INACCURATE,
    cp.UNBOUNDED: SolveStatus.UNBOUNDED,
    cp.UNBOUNDED_INACCURATE: SolveStatus.UNBOUNDED_INACCURATE,
    cp.USER_LIMIT: SolveStatus.USER_LIMIT,
    cp.SOLVER_ERROR: SolveStatus.SOLVER_ERROR,
    getattr(cp, "INFEASIBLE_OR_UNBOUNDED", "infeasible_or_unbounded"):
        SolveStatus.INFEASIBLE_OR_UNBOUNDED,
}


def map_status(status: str | None) -> SolveStatus:
    """Map a cvxpy status string onto :class:`SolveStatus` (unknown -> ``SOLVER_ERROR``)."""
    return _CVXPY_MAP.get(status, SolveStatus.SOLVER_ERROR)


def available_solvers() -> tuple[str, ...]:
    """The supported solvers installed here, default first."""
    installed = set(cp.installed_solvers())
    return tuple(s for s in SUPPORTED_SOLVERS if s in installed)


@dataclass(frozen=True)
class SolveOutcome:
    """Detailed outcome of :func:`solve_detailed`."""

    status: SolveStatus
    solver: str
    time_s: float
    message: str = ""

    @property
    def ok(self) -> bool:
        """True only for an ``OPTIMAL`` solve."""
        return self.status.accepted


def solve_detailed(problem: cp.Problem, solver: str = "CLARABEL", *,
                   time_limit: float | None = None, verbose: bool = False,
                   **options: Any) -> SolveOutcome:
    """Solve ``problem`` with ``solver``; never raises for a solver failure.

    Parameters
    ----------
    problem : cvxpy.Problem
    solver : str
        One of :data:`SUPPORTED_SOLVERS` (case-insensitive).
    time_limit : float, optional
        Wall-clock limit in seconds, passed to solvers that support one (Clarabel, SCS).
    verbose : bool
        Solver output.
    **options
        Passed to the solver through cvxpy.

    Raises
    ------
    SolverError
        If ``solver`` is not one of the supported names.
    """
    name = str(solver).upper()
    if name not in SUPPORTED_SOLVERS:
        raise SolverError(f"unknown solver {solver!r}; expected one of {SUPPORTED_SOLVERS}")
    if name not in cp.installed_solvers():
        return SolveOutcome(SolveStatus.NOT_INSTALLED, name, 0.0,
                            f"{name} is not installed (installed: {available_solvers()})")
    opts = dict(options)
    if time_limit is not None and name in _TIME_LIMIT_OPTION:
        opts.setdefault(_TIME_LIMIT_OPTION[name], float(time_limit))
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            problem.solve(solver=name, verbose=verbose, **opts)
    except cp.error.SolverError as exc:
        log.debug("solver %s failed: %s", name, exc)
        return SolveOutcome(SolveStatus.SOLVER_ERROR, name, time.perf_counter() - t0, str(exc))
    status = map_status(problem.status)
    if status.accepted and problem.value is not None and problem.objective is not None:
        val = problem.value
        try:
            finite = val is not None and abs(float(val)) < float("inf")
        except (TypeError, ValueError):
            finite = False
        if not finite:
            status = SolveStatus.SOLVER_ERROR
    return SolveOutcome(status, name, time.perf_counter() - t0, str(problem.status))


def solve(problem: cp.Problem, solver: str = "CLARABEL", **options: Any) -> SolveStatus:
    """Solve ``problem`` and return its :class:`SolveStatus` (only ``OPTIMAL`` is accepted)."""
    return solve_detailed(problem, solver, **options).status

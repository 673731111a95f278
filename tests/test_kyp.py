"""KYP bounded-real LMI analysis and the solver-status mapping."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

from lmi_codesign.certify import exact
from lmi_codesign.errors import DimensionError, SolverError
from lmi_codesign.lmi.kyp import brl_analysis, brl_lmi
from lmi_codesign.lmi.solve import (SUPPORTED_SOLVERS, SolveStatus, available_solvers,
                                    map_status, solve, solve_detailed)
from lmi_codesign.norms import hinf_norm
from lmi_codesign.systems import System

from _certify_helpers import second_order, second_order_peak


def _random_stable(seed: int, n: int, m: int = 2, p: int = 2) -> System:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.2) * np.eye(n)
    return System(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)),
                  rng.standard_normal((p, m)))


def test_status_mapping_only_optimal_accepted():
    assert map_status(cp.OPTIMAL) is SolveStatus.OPTIMAL and SolveStatus.OPTIMAL.accepted
    for s in (cp.OPTIMAL_INACCURATE, cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE, cp.UNBOUNDED,
              cp.UNBOUNDED_INACCURATE, cp.USER_LIMIT, cp.SOLVER_ERROR, None, "weird"):
        assert not map_status(s).accepted
    assert map_status(cp.OPTIMAL_INACCURATE) is SolveStatus.OPTIMAL_INACCURATE
    assert map_status("weird") is SolveStatus.SOLVER_ERROR


def test_solver_selection():
    assert available_solvers()[0] == "CLARABEL"
    assert set(available_solvers()) <= set(SUPPORTED_SOLVERS)
    x = cp.Variable()
    prob = cp.Problem(cp.Minimize(x), [x >= 1])
    with pytest.raises(SolverError):
        solve(prob, "NOT_A_SOLVER")
    missing = [s for s in SUPPORTED_SOLVERS if s not in available_solvers()]
    if missing:
        assert solve(prob, missing[0]) is SolveStatus.NOT_INSTALLED
    out = solve_detailed(prob, "clarabel", time_limit=10)
    assert out.ok and out.solver == "CLARABEL" and x.value == pytest.approx(1.0)
    infeasible = cp.Problem(cp.Minimize(x), [x >= 1, x <= 0])
    assert solve(infeasible) in (SolveStatus.INFEASIBLE, SolveStatus.INFEASIBLE_INACCURATE)


@pytest.mark.parametrize("seed,n", [(0, 3), (1, 8), (2, 16)])
def test_brl_analysis_matches_norm(seed, n):
    sys = _random_stable(seed, n)
    ref = hinf_norm(sys).value
    r = brl_analysis(sys)
    assert r.ok, r.status
    # interior-point optimum at margin 1e-9: within 1e-5 of the norm (it may even be slightly
    # below it: a solver answer is not a proof)
    assert r.gamma == pytest.approx(ref, rel=1e-5)
    assert r.max_eigenvalue < 1e-6 * ref


def test_lmi_P_verifies_after_slight_inflation():
    sys = second_order(2.0, 0.05)
    r = brl_analysis(sys, margin=1e-7)
    assert r.ok
    gamma = r.gamma * (1 + 1e-4)
    X = gamma * r.P
    X = 0.5 * (X + X.T)
    data = tuple(exact.fmpq_matrix(M) for M in (sys.A, sys.B, sys.C, sys.D))
    assert exact.brl_holds(*data, X, gamma) == (True, True)
    assert second_order_peak(0.05) <= gamma


def test_lightly_damped_with_scaling():
    sys = second_order(10.0, 1e-3)
    r = brl_analysis(sys)
    assert r.ok and r.gamma == pytest.approx(second_order_peak(1e-3), rel=1e-4)


def test_brl_lmi_is_symmetric_expression():
    sys = second_order(1.0, 0.3)
    P = cp.Variable((2, 2), symmetric=True)
    M = brl_lmi(sys.A, sys.B, sys.C, sys.D, P, 1.5)
    P.value = np.array([[2.0, 0.3], [0.3, 1.0]])
    A, B, C, D = sys.A, sys.B, sys.C, sys.D
    ref = np.block([[A.T @ P.value + P.value @ A, P.value @ B, C.T],
                    [B.T @ P.value, -1.5 * np.eye(1), D.T], [C, D, -1.5 * np.eye(1)]])
    assert M.shape == (4, 4) and np.allclose(M.value, M.value.T) and np.allclose(M.value, ref)


def test_brl_analysis_rejects_bad_sizes():
    with pytest.raises(DimensionError):
        brl_analysis(System(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]]))
    with pytest.raises(DimensionError):
        brl_analysis(_random_stable(0, 5), max_states=4)
    with pytest.raises(ValueError):
        brl_analysis(_random_stable(0, 3), margin=-1)


def test_unstable_system_is_infeasible():
    sys = System([[0.5]], [[1.0]], [[1.0]], [[0.0]])
    r = brl_analysis(sys, scale=False)
    assert not r.ok and r.gamma is None

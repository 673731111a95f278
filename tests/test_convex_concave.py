"""The LMI path: monotone, every iterate carrying a BRL certificate; the step solvers."""

from __future__ import annotations

import numpy as np
import pytest

from _lmi_helpers import flex_affine, sof_problem, stabilized
from lmi_codesign.certify import certify_system
from lmi_codesign.errors import StabilizationError
from lmi_codesign.synthesis.lmi_path.affine_lft import (AffineLftProblem, brl_passes,
                                               riccati_certificate)
from lmi_codesign.synthesis.alternate import lmi_problem
from lmi_codesign.synthesis.lmi_path.convex_concave import (ConvexConcaveOptions, DenseStep,
                                                   convex_concave, prove_iterate)
from lmi_codesign.synthesis.lmi_path.small_lmi import LmiBlock, solve_small_lmi
from lmi_codesign.systems import System


def _check_path(problem: AffineLftProblem, res) -> None:
    """Monotone gamma along accepted iterates; each iterate's P verifies the BRL at its gamma."""
    acc = [it for it in res.iterates if it.accepted]
    gammas = [it.gamma for it in acc]
    assert all(b <= a for a, b in zip(gammas, gammas[1:])), gammas
    for it in acc:
        for ch, P in zip(problem.channels, it.P):
            assert brl_passes(*ch.loop(it.theta), P, it.gamma), (it.iteration, it.gamma)
        # the floating-point norm is below the verified level
        assert it.norm <= it.gamma * (1 + 1e-9)


@pytest.fixture(scope="module")
def ac4():
    tp = sof_problem("AC4")
    th = stabilized(tp)
    aff, fixed = lmi_problem(tp, th)
    assert fixed == []
    return tp, aff, th


@pytest.mark.parametrize("solver", ["HKM", "CLARABEL"])
def test_monotone_and_certified_iterates(ac4, solver):
    """The dense step solved by the interior point of small_lmi (default) or through cvxpy."""
    tp, aff, th = ac4
    res = convex_concave(aff, th, ConvexConcaveOptions(step="dense", solver=solver,
                                                       max_iter=25))
    assert res.step == "dense"
    assert res.n_accepted >= 5
    _check_path(aff, res)
    # a real decrease from the start (AC4 from a stabilizing start: gamma drops by > 2x)
    assert res.gamma < 0.5 * res.gamma_start
    # the problem's objective agrees with the tuning problem's closed loops
    assert abs(aff.objective(res.theta) - tp.objective(res.theta)) <= 1e-8 * res.norm


def test_final_iterate_certified_by_the_core(ac4):
    tp, aff, th = ac4
    res = convex_concave(aff, th, ConvexConcaveOptions(step="dense", max_iter=15))
    cl = tp.closed_loops(res.theta)[0]
    b = certify_system(cl, target_rtol=1e-6)
    assert b.certified and b.stable
    # the LMI path's own level is an upper bound of the proven interval's lower end
    assert b.gamma_lo <= res.gamma * (1 + 1e-9)
    assert b.gamma_hi <= res.gamma * (1 + 1e-5)
    # and the path's own final P is a certificate: proven in ball arithmetic at its gamma
    assert prove_iterate(aff, res.theta, res.P, res.gamma)
    # ... which fails below the norm (a proof cannot be forged)
    assert not prove_iterate(aff, res.theta, res.P, 0.99 * b.gamma_lo)


def test_dense_step_is_dpp(ac4):
    _, aff, th = ac4
    assert DenseStep(aff.balanced(th)).is_dpp


def test_reduced_step_on_a_flexible_loop():
    """Reduced-model search, full-model certificates: still monotone and certified (n = 22)."""
    aff = flex_affine(10)
    th0 = np.zeros(aff.n_theta)
    opts = ConvexConcaveOptions(step="reduced", reduced_order=8, max_iter=12)
    res = convex_concave(aff, th0, opts)
    assert res.step == "reduced"
    assert res.n_accepted >= 3
    _check_path(aff, res)
    assert res.gamma < 0.8 * res.gamma_start


def test_unstable_start_is_refused():
    tp = sof_problem("AC4")
    aff, _ = lmi_problem(tp, tp.structure.initial())
    # a large positive gain destabilizes AC4 (the open loop is unstable anyway)
    bad = np.full(aff.n_theta, 1e3)
    if np.all(np.isfinite(aff.norms(bad))):
        pytest.skip("this gain happens to stabilize")
    with pytest.raises(StabilizationError, match="stabiliz"):
        convex_concave(aff, bad)


def test_options_validation():
    with pytest.raises(ValueError, match="step"):
        ConvexConcaveOptions(step="sparse")
    with pytest.raises(ValueError, match="max_iter"):
        ConvexConcaveOptions(max_iter=0)
    with pytest.raises(ValueError, match="prox"):
        ConvexConcaveOptions(prox=-1.0)


def test_riccati_certificate_levels():
    """Below the norm no certificate exists; slightly above, one passes the check."""
    A = np.array([[-0.1, 1.0], [-1.0, -0.1]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    D = np.zeros((1, 1))
    from lmi_codesign.norms import hinf_norm

    g = hinf_norm(System(A, B, C, D)).value
    assert riccati_certificate(A, B, C, D, 0.99 * g) is None
    P = riccati_certificate(A, B, C, D, 1.001 * g)
    assert P is not None and brl_passes(A, B, C, D, P, 1.001 * g)


def test_small_lmi_solver_analytic():
    """min t s.t. [[t, 1], [1, x]] >= 0, x <= 2: t* = 1/2 (Schur complement)."""
    F0 = -np.array([[0.0, 1.0], [1.0, 0.0]])
    Ft = -np.array([[1.0, 0.0], [0.0, 0.0]])
    Fx = -np.array([[0.0, 0.0], [0.0, 1.0]])
    blk = LmiBlock(F0, np.array([Ft, Fx]), np.array([0, 1]))
    r = solve_small_lmi(np.array([1.0, 0.0]), None, [blk], np.array([3.0, 1.0]),
                        hi=np.array([np.inf, 2.0]), gap_tol=1e-10)
    assert r.status == "optimal"
    assert abs(r.x[0] - 0.5) < 1e-6 and abs(r.x[1] - 2.0) < 1e-5
    # the returned point is strictly feasible
    assert np.linalg.eigvalsh(-(F0 + r.x[0] * Ft + r.x[1] * Fx))[0] > 0


def test_small_lmi_solver_rejects_infeasible_start():
    blk = LmiBlock(np.eye(2), np.array([np.eye(2)]), np.array([0]))
    r = solve_small_lmi(np.array([1.0]), None, [blk], np.array([0.0]))
    assert r.status == "infeasible_start"

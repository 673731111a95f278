"""The smoothed spectral abscissa and the stabilization fallback that minimizes it in boxes."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from lmi_codesign.errors import StructureError
from lmi_codesign.synthesis.config import default_structure
from lmi_codesign.synthesis.nonsmooth.multistart import start_point
from lmi_codesign.synthesis.nonsmooth.optimizer import NonsmoothOptions, minimize
from lmi_codesign.synthesis.nonsmooth.smoothed import (smoothed_abscissa,
                                                      smoothed_abscissa_matrix)
from lmi_codesign.synthesis.problem import TuningProblem

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import compleib_sets  # noqa: E402


def test_diagonal_matrix_value_is_the_scalar_root():
    """For ``A = diag(l_i)``, ``tr Q(s) = sum_i 1 / (2 (s - l_i))``; the reference root comes
    from scipy's brentq on that scalar equation (xtol 1e-14), agreement 1e-9 relative."""
    lam = np.array([-1.0, 0.5, 2.0])
    for eps in (1.0, 1e-2, 1e-5):
        v, g, alpha = smoothed_abscissa_matrix(np.diag(lam), eps)
        ref = brentq(lambda s: np.sum(0.5 / (s - lam)) - 1.0 / eps, 2.0 + 1e-13, 2.0 + 1e3,
                     xtol=1e-14)
        assert alpha == 2.0
        assert v == pytest.approx(ref, rel=1e-9)
        # for a normal matrix the gradient is diagonal, its trace 1 (a shift of A by c I
        # shifts the value by c)
        assert np.allclose(g, np.diag(np.diag(g)), atol=1e-12)
        assert np.trace(g) == pytest.approx(1.0, rel=1e-9)


def test_value_is_above_the_abscissa_and_tends_to_it():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((6, 6)) + 3.0 * np.triu(rng.standard_normal((6, 6)), 1)
    alpha = float(np.max(np.linalg.eigvals(A).real))
    vals = [smoothed_abscissa_matrix(A, eps)[0] for eps in (1.0, 1e-1, 1e-3, 1e-6)]
    assert all(v > alpha for v in vals)
    assert all(a > b for a, b in zip(vals, vals[1:]))
    assert vals[-1] - alpha < 1e-3 * max(1.0, abs(alpha))


def test_gradient_matches_central_differences():
    """Non-normal 5x5 matrix; central differences with step 1e-6 (error ~1e-10 relative)."""
    rng = np.random.default_rng(7)
    A = rng.standard_normal((5, 5))
    E = rng.standard_normal((5, 5))
    h = 1e-6
    for eps in (0.5, 1e-3):
        _, g, _ = smoothed_abscissa_matrix(A, eps)
        fd = (smoothed_abscissa_matrix(A + h * E, eps)[0]
              - smoothed_abscissa_matrix(A - h * E, eps)[0]) / (2 * h)
        assert float(np.sum(g * E)) == pytest.approx(fd, rel=1e-6)


def test_bad_input_is_refused():
    with pytest.raises(StructureError, match="square"):
        smoothed_abscissa_matrix(np.ones((2, 3)), 1.0)
    with pytest.raises(StructureError, match="eps"):
        smoothed_abscissa_matrix(np.eye(2), 0.0)
    with pytest.raises(StructureError, match="non-finite"):
        smoothed_abscissa_matrix(np.array([[np.nan]]), 1.0)


def _nn10() -> TuningProblem:
    p = compleib_sets.load("NN10")
    return TuningProblem(p, default_structure(p, 0))


def test_parameter_gradient_matches_central_differences():
    """The chain rule through the closed loop ``A + B2 K C2`` (NN10's static gain)."""
    prob = _nn10()
    th = start_point(prob, 1, 1)
    d = np.random.default_rng(0).standard_normal(th.size)
    h = 1e-6
    _, items, _ = smoothed_abscissa(prob, th, 0.1)
    fd = (smoothed_abscissa(prob, th + h * d, 0.1)[0]
          - smoothed_abscissa(prob, th - h * d, 0.1)[0]) / (2 * h)
    assert float(items[0][1] @ d) == pytest.approx(fd, rel=1e-6)


@pytest.mark.slow
def test_nn10_is_stabilized_only_with_the_smoothed_fallback():
    """NN10 (B1 = 0: any stabilizing gain has gamma 0). From seed 1's start 2 the abscissa
    descent with its rescaled retries ends at alpha > 0 (measured 0.60); the smoothed
    fallback finds a gain whose closed-loop poles, recomputed here with numpy, are all in the
    open left half-plane."""
    prob = _nn10()
    th0 = start_point(prob, 1, 1)
    plain = minimize(prob, th0, NonsmoothOptions(stab_smoothed=False, max_iter=0),
                     raise_unstable=False)
    assert not plain.stable and plain.spectral_abscissa > 0
    res = minimize(prob, th0, NonsmoothOptions(max_iter=0), raise_unstable=False)
    assert res.stable
    p = compleib_sets.load("NN10")
    K = res.theta.reshape(p.B2.shape[1], p.C2.shape[0])
    assert np.max(np.linalg.eigvals(p.A + p.B2 @ K @ p.C2).real) < 0


def test_a_reused_stabilization_gives_the_same_run():
    """The chains of the "alternate" method share each start's stabilization phase: a run
    given the stabilization outcome of a run with the other metric ends where a run that
    stabilizes itself ends (AC4, seed 1's start 2, which needs stabilization iterations)."""
    from lmi_codesign import compleib

    p = compleib.load("AC4")
    prob = TuningProblem(p, default_structure(p, 0))
    th0 = start_point(prob, 1, 1)
    newton = minimize(prob, th0, NonsmoothOptions(second_order=True))
    fresh = minimize(prob, th0, NonsmoothOptions(second_order=False))
    reused = minimize(prob, th0, NonsmoothOptions(second_order=False),
                      stabilized=newton.stabilized)
    assert fresh.stab_iterations > 0 and reused.stab_iterations == fresh.stab_iterations
    assert np.array_equal(newton.stabilized[0], fresh.stabilized[0])
    assert reused.gamma == pytest.approx(fresh.gamma, rel=1e-12)
    assert np.allclose(reused.theta, fresh.theta, rtol=1e-9, atol=0)

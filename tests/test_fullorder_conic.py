"""gamma_full's LMIs in Clarabel's conic form (synthesis/bounds/_conic.py), without cvxpy."""

from __future__ import annotations

import numpy as np
import pytest

from lmi_codesign import compleib
from lmi_codesign.synthesis.bounds import _conic
from lmi_codesign.synthesis.bounds import fullorder as fo

from _lmi_helpers import regular_random_plant


def _sym(rng, n):
    X = rng.standard_normal((n, n))
    return X + X.T


def test_svec_is_an_isometry_and_smat_inverts_it():
    """svec(X)' svec(Y) = tr(X Y) (the sqrt(2) off the diagonal); smat(svec(X)) = X."""
    rng = np.random.default_rng(0)
    for n in (1, 2, 5):
        X, Y = _sym(rng, n), _sym(rng, n)
        assert _conic.svec(X) @ _conic.svec(Y) == pytest.approx(np.trace(X @ Y), rel=1e-12)
        assert np.allclose(_conic.smat(_conic.svec(X), n), X, rtol=0, atol=1e-12)


@pytest.mark.parametrize("which", fo.PROBLEMS)
def test_conic_data_reproduce_the_lmis_at_a_random_point(which):
    """b - A x stacks -svec(L1 + m I), -svec(L2 + m I) and svec of the third LMI, with the
    L's of fullorder._lmis at a random (R, S, gamma): the affine maps are the LMIs'."""
    rng = np.random.default_rng(1)
    data = fo._blocks(regular_random_plant(), None, None)
    n = data[0].shape[0]
    N12, N21 = fo.ga_data(data)
    R, S, g, m = _sym(rng, n), _sym(rng, n), 0.7, 1e-3
    A, b, sizes = _conic.conic_data(data, m, which, fo._lmis, N12, N21)
    i, j = np.triu_indices(n)
    x = np.concatenate([R[i, j], S[i, j], [g]])
    L1, L2, L3 = fo._lmis(data, R, S, g, N12, N21)
    third = {"full": L3, "R": R, "S": S}[which]
    want = [-_conic.svec(0.5 * (L + L.T) + m * np.eye(L.shape[0]))
            for L, used in ((L1, which != "S"), (L2, which != "R")) if used and L.shape[0]]
    want = np.concatenate(want + [_conic.svec(third)])
    assert sizes[-1] == third.shape[0] and sum(k * (k + 1) // 2 for k in sizes) == b.size
    assert np.allclose(b - A @ x, want, rtol=0, atol=1e-10 * max(1.0, np.abs(want).max()))


def test_ac15_as_with_the_cvxpy_form():
    """AC15: 14.855467431964145 from the same LMIs through cvxpy and Clarabel (gamma_full at
    commit a166667, before this form); the direct form agrees within the solver's tolerance
    (rel 1e-6) and is trusted the same way."""
    b = fo.gamma_full(compleib.load("AC15"))
    assert b.trustworthy, b.reason
    assert b.gamma == pytest.approx(14.855467431964145, rel=1e-6)


@pytest.mark.parametrize("name, value", [("AC8", 1.61666), ("HE5", 1.76526)])
def test_regular_plants_stay_trusted(name, value):
    """AC8 and HE5 (regular): gamma_full was trusted through cvxpy (1.61666 and 1.76526,
    benchmarks/results/limits.md of stop 29); the direct form alone fails a trust check there
    (the float LMI check on AC8, an inaccurate second scaling on HE5), so the cvxpy form is
    solved as well, and the value is trusted as before (rel 1e-5)."""
    b = fo.gamma_full(compleib.load(name))
    assert b.trustworthy, b.reason
    assert b.gamma == pytest.approx(value, rel=1e-5)

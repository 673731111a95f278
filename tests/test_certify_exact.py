"""The rigorous primitives of the certificate (definiteness, exact LFT, ball lower bound)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from flint import arb, arb_mat, fmpq, fmpq_mat

from lmi_codesign.certify import exact
from lmi_codesign.plants import Plant
from lmi_codesign.systems import System

from _certify_helpers import second_order, second_order_peak


def _arb(M) -> arb_mat:
    return exact.arb_matrix(np.asarray(M, dtype=float))


def test_to_fmpq_is_exact():
    assert exact.to_fmpq(0.1) == fmpq(3602879701896397, 36028797018963968)
    assert exact.to_fmpq(-2.5) == fmpq(-5, 2)
    with pytest.raises(ValueError):
        exact.to_fmpq(float("nan"))


def test_positive_definite_known_cases():
    assert exact.positive_definite(_arb(np.eye(3)))
    assert exact.positive_definite(_arb([[2.0, 1.0], [1.0, 2.0]]))
    assert not exact.positive_definite(_arb([[1.0, 2.0], [2.0, 1.0]]))  # eigenvalue -1
    assert not exact.positive_definite(_arb([[1.0, 0.0], [0.0, 0.0]]))  # singular
    assert not exact.positive_definite(_arb([[1.0, 0.0], [0.0, -1e-300]]))
    # positive definite by a hair: eigenvalues 1 +- (1 - 2^-40)
    t = 1 - 2.0 ** -40
    assert exact.positive_definite(_arb([[1.0, t], [t, 1.0]]))
    assert not exact.positive_definite(_arb([[1.0, 1.0], [1.0, 1.0]]))
    assert exact.positive_definite(arb_mat(0, 0))


def test_positive_definite_ill_conditioned_hilbert():
    n = 10  # cond ~ 1.6e13, exact rational entries 1/(i+j+1)
    H = fmpq_mat(n, n, [fmpq(1, i + j + 1) for i in range(n) for j in range(n)])
    with exact.working_precision(128):
        assert exact.positive_definite(arb_mat(H))
        # subtracting more than the smallest eigenvalue (~1.1e-13) makes it indefinite
        shift = fmpq_mat(n, n, [fmpq(1, 10**12) if i == j else 0 for i in range(n)
                                for j in range(n)])
        assert not exact.positive_definite(arb_mat(H - shift))


def test_wide_balls_are_not_proof():
    with exact.working_precision(64):
        M = arb_mat([[arb("1 +/- 2"), 0], [0, 1]])
        assert not exact.positive_definite(M)


def test_brl_holds_only_above_the_norm():
    sys = second_order(1.0, 0.05)
    norm = second_order_peak(0.05)
    data = tuple(exact.fmpq_matrix(M) for M in (sys.A, sys.B, sys.C, sys.D))
    from lmi_codesign.certify.riccati import RiccatiCandidates

    rc = RiccatiCandidates(sys.A, sys.B, sys.C, sys.D, data, norm)
    g = norm * (1 + 1e-6)
    alpha, eps = rc.regularization(g, 1e-6, 1.0, np.ones(1), 0.25, 0.25)
    X = rc.solve(g, alpha, eps)
    assert exact.brl_holds(*data, X, g) == (True, True)
    # the same P cannot prove a level below the norm; nor can any P (the LMI is infeasible)
    assert exact.brl_holds(*data, X, norm * (1 - 1e-6))[1] is False
    with pytest.raises(ValueError):
        exact.brl_holds(*data, X + np.triu(np.ones((2, 2)), 1) * 1e-3, g)  # not symmetric
    with pytest.raises(ValueError):
        exact.brl_holds(*data, X, 0.0)


def test_exact_lft_matches_float_interconnection_with_d22():
    rng = np.random.default_rng(3)
    n, nw, nu, nz, ny, nk = 4, 2, 2, 3, 2, 2
    A = rng.standard_normal((n, n)) - 3 * np.eye(n)
    plant = Plant.from_matrices(A, rng.standard_normal((n, nw)), rng.standard_normal((n, nu)),
                                rng.standard_normal((nz, n)), rng.standard_normal((ny, n)),
                                rng.standard_normal((nz, nw)), rng.standard_normal((nz, nu)),
                                rng.standard_normal((ny, nw)), 0.3 * rng.standard_normal((ny, nu)))
    K = System(-np.eye(nk), rng.standard_normal((nk, ny)), rng.standard_normal((nu, nk)),
               0.2 * rng.standard_normal((nu, ny)), plant.y, plant.u, name="K")
    from lmi_codesign.certify.certificate import controller_blocks, plant_blocks

    pb, kb = plant_blocks(plant), controller_blocks(K)
    Kw = exact.expand_controller(kb["a"], kb["b"], kb["c"], kb["d"], kb["inputs"],
                                 kb["outputs"], pb["y"], pb["u"])
    exact_cl = exact.closed_loop_exact(pb, Kw)
    float_cl = plant.closed_loop(K)
    for Q, M in zip(exact_cl, (float_cl.A, float_cl.B, float_cl.C, float_cl.D)):
        assert np.allclose(exact.fmpq_to_float(Q), M, rtol=1e-12, atol=1e-12)


def test_ill_posed_loop_raises():
    one = fmpq_mat(1, 1, [1])
    zero = fmpq_mat(1, 1, [0])
    e = fmpq_mat(0, 0)
    with pytest.raises(ZeroDivisionError):
        # I - DK D22 = 1 - 1*1 = 0
        exact.lower_lft(zero, one, one, one, one, zero, zero, zero, one, e,
                        fmpq_mat(0, 1), fmpq_mat(1, 0), one)


def test_gain_lower_bound_and_float_below():
    sys = second_order(2.0, 1e-3)
    data = tuple(exact.fmpq_matrix(M) for M in (sys.A, sys.B, sys.C, sys.D))
    w = 2.0 * math.sqrt(1 - 2e-6)
    ball = exact.gain_lower_bound(*data, w, np.array([1.0 + 0j]))
    assert abs(float(ball.mid()) / second_order_peak(1e-3) - 1) < 1e-10
    lo = exact.float_below(ball)
    assert arb(lo) <= ball and lo <= second_order_peak(1e-3)
    # at infinite frequency G = D = 0
    assert float(exact.gain_lower_bound(*data, math.inf, np.array([1.0])).mid()) == 0.0
    with pytest.raises(ValueError):
        exact.gain_lower_bound(*data, 1.0, np.array([0.0]))


def test_proven_unstable():
    assert exact.proven_unstable(exact.fmpq_matrix([[0.5, 1.0], [0.0, -1.0]])) is True
    assert exact.proven_unstable(exact.fmpq_matrix([[-0.5, 1.0], [0.0, -1.0]])) is False
    assert exact.proven_unstable(exact.fmpq_matrix([[0.0, 1.0], [0.0, 0.0]])) is None


def test_exact_sum_keeps_every_bit():
    a = np.array([[1.0]])
    b = np.array([[2.0 ** -80]])
    s = exact.exact_sum([a, b])
    assert s[0, 0] == fmpq(1) + fmpq(1, 2**80)

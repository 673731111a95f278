"""The Lyapunov-structured LMI block and the block-arrow Schur solve of the LMI path
(synthesis.lmi_path.lyapunov_block) against their dense forms.

The structured block is the same LMI as the dense :class:`LmiBlock` whose coefficients are
``L(E_a) = J' E_a G + G' E_a J`` over the symmetric basis, then the dense ``Fd``: every
product the interior-point method takes of it (``apply``, ``adjoint``, ``coef_norms``,
``schur_gram``) must agree with the dense one to rounding, and an LMI solved with the
block-arrow elimination must land where the dense Schur solve lands.
"""

from __future__ import annotations

import numpy as np
import pytest

from lmi_codesign.errors import InternalError
from lmi_codesign.synthesis.lmi_path.lyapunov_block import ArrowSchur, LyapunovBlock
from lmi_codesign.synthesis.lmi_path.small_lmi import LmiBlock, solve_small_lmi


def _sym_basis(n: int) -> list[np.ndarray]:
    # the basis of lmi_step.symmetric_basis: e_a e_a' and (e_a e_b' + e_b e_a') / sqrt(2),
    # upper-triangle order
    out = []
    for p, q in zip(*np.triu_indices(n)):
        E = np.zeros((n, n))
        if p == q:
            E[p, p] = 1.0
        else:
            E[p, q] = E[q, p] = np.sqrt(0.5)
        out.append(E)
    return out


def _pair(rng, n: int, N: int, k: int):
    """A random structured block and its dense twin (same variables 0..r+k-1)."""
    G = rng.standard_normal((n, N))
    Fd = rng.standard_normal((k, N, N))
    Fd = Fd + Fd.transpose(0, 2, 1)
    F0 = -np.eye(N)
    r = n * (n + 1) // 2
    idx = np.arange(r + k)
    J = np.hstack([np.eye(n), np.zeros((n, N - n))])
    dense = [J.T @ E @ G + G.T @ E @ J for E in _sym_basis(n)] + list(Fd)
    return (LyapunovBlock(F0, G, Fd, idx),
            LmiBlock(F0, np.array(dense).reshape(r + k, N, N), idx))


@pytest.mark.parametrize("n, N, k", [(1, 3, 0), (3, 5, 2), (4, 9, 3)])
def test_structured_block_products_match_the_dense_block(n, N, k):
    rng = np.random.default_rng(7 + n)
    lb, db = _pair(rng, n, N, k)
    x = rng.standard_normal(lb.idx.size)
    np.testing.assert_allclose(lb.apply(x), db.apply(x), atol=1e-12)
    Z = rng.standard_normal((N, N))
    Z = Z + Z.T
    np.testing.assert_allclose(lb.adjoint(Z), db.adjoint(Z), atol=1e-11)
    np.testing.assert_allclose(lb.coef_norms(), db.coef_norms(), rtol=1e-12, atol=1e-12)
    # S = L L' and Z = Rz Rz' positive definite, as in an interior-point iteration
    S = rng.standard_normal((N, N))
    S = S @ S.T + N * np.eye(N)
    Zp = rng.standard_normal((N, N))
    Zp = Zp @ Zp.T + np.eye(N)
    L, Rz = np.linalg.cholesky(S), np.linalg.cholesky(Zp)
    ref = db.schur_gram(L, Rz)
    np.testing.assert_allclose(lb.schur_gram(L, Rz), ref, rtol=1e-10,
                               atol=1e-10 * np.abs(ref).max())


def test_structured_block_rejects_a_wrong_variable_count():
    with pytest.raises(InternalError, match="LyapunovBlock"):
        LyapunovBlock(-np.eye(4), np.ones((2, 4)), np.zeros((1, 4, 4)), np.arange(3))


def _arrow_matrix(rng, sizes, s):
    """A random positive definite matrix with no entry between two groups."""
    nx = sum(sizes) + s
    groups, start = [], 0
    for m in sizes:
        groups.append(np.arange(start, start + m))
        start += m
    M = np.zeros((nx, nx))
    shared = np.arange(start, nx)
    for g in groups:
        idx = np.concatenate([g, shared])
        A = rng.standard_normal((idx.size, idx.size))
        M[np.ix_(idx, idx)] += A @ A.T + np.eye(idx.size)
    return M, groups, shared


def test_arrow_solve_matches_the_dense_solve():
    rng = np.random.default_rng(3)
    M, groups, shared = _arrow_matrix(rng, (4, 6, 3), 2)
    arrow = ArrowSchur(M.shape[0], groups)
    for g in groups:
        # each group with its coupling to the shared variables (no shared-shared part) ...
        idx = np.concatenate([g, shared])
        part = M[np.ix_(idx, idx)].copy()
        part[g.size:, g.size:] = 0.0
        arrow.add(idx, part)
    # ... and the shared block once, through the general (gather) path of ``add``
    arrow.add(shared, M[np.ix_(shared, shared)])
    np.testing.assert_allclose(np.column_stack([arrow.matvec(e) for e in np.eye(M.shape[0])]),
                               M, atol=1e-12)
    r = rng.standard_normal(M.shape[0])
    np.testing.assert_allclose(arrow.solver()(r), np.linalg.solve(M, r), rtol=1e-8,
                               atol=1e-10)


def test_arrow_rejects_overlapping_groups():
    with pytest.raises(InternalError, match="overlap"):
        ArrowSchur(5, [np.array([0, 1]), np.array([1, 2])])


def test_lmi_solved_with_the_arrow_elimination_lands_where_the_dense_solve_lands():
    # minimize sum(x) subject to two structured blocks, each with its own X (a group) and a
    # shared dense unknown: the block-arrow and the dense Schur solves must give one optimum
    rng = np.random.default_rng(11)
    n, N = 2, 4
    r = n * (n + 1) // 2
    G1, G2 = rng.standard_normal((n, N)), rng.standard_normal((n, N))
    Fs = rng.standard_normal((1, N, N))
    Fs = Fs + Fs.transpose(0, 2, 1)
    F0 = -4.0 * np.eye(N)
    b1 = LyapunovBlock(F0, G1, Fs, np.concatenate([np.arange(r), [2 * r]]))
    b2 = LyapunovBlock(F0, G2, -Fs, np.concatenate([np.arange(r, 2 * r), [2 * r]]))
    m = 2 * r + 1
    c = np.concatenate([rng.standard_normal(2 * r), [1.0]])
    lo, hi = -np.ones(m), np.ones(m)
    x0 = np.zeros(m)
    groups = [np.arange(r), np.arange(r, 2 * r)]
    a = solve_small_lmi(c, None, [b1, b2], x0, lo, hi, groups=groups)
    d = solve_small_lmi(c, None, [b1, b2], x0, lo, hi)
    assert a.status == d.status == "optimal", (a.status, d.status)
    np.testing.assert_allclose(a.x, d.x, atol=1e-5)
    for b in (b1, b2):
        assert np.linalg.eigvalsh(b.F0 + b.apply(a.x)).max() <= 1e-8

"""The LMIs of :mod:`.fullorder` in Clarabel's conic form (a private module).

``min gamma`` subject to the projected LMIs of :func:`.fullorder._lmis` is written directly in
Clarabel's standard form ``min c'x`` s.t. ``A x + s = b``, ``s`` in a product of
positive-semidefinite cones (Goulart & Chen, "Clarabel: an interior-point solver for conic
programs with quadratic objectives", arXiv:2405.12762, 2024), with ``x = (R, S, gamma)`` (each
symmetric matrix by its upper triangle), instead of through cvxpy: the same problem and the same
solver, without cvxpy's import, its solver probing and its canonicalization, which cost more
than the solves on the small plants of a tuning run (0.2-0.4 s per problem on COMPleib).

A PSD cone of size ``k`` holds ``svec(M)``: the upper triangle of ``M`` column by column, the
off-diagonal entries multiplied by ``sqrt(2)``, so that ``svec(X)' svec(Y) = tr(X Y)``
(Clarabel's ``PSDTriangleConeT``). The LMIs are affine in ``x``: with ``U = [A; C1; 0]``,
``P = [I; 0; 0]`` and ``W1 = diag(N12, I)``, the ``R`` part of the first is
``W1' (U R P' + P R U') W1 = X R Y' + Y R X'`` (``X = W1' U``, ``Y = W1' P``), and likewise
for the second with ``[A'; B1'; 0]`` and ``S``; :func:`_basis_svecs` evaluates such a map on every
symmetric basis matrix at once.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

__all__ = ["solve_clarabel", "conic_data", "svec", "smat", "CLARABEL_STATUS"]

#: Clarabel's statuses onto the values of :class:`lmi_codesign.lmi.solve.SolveStatus` (the
#: mapping cvxpy applies to the same solver); any other status is a solver error.
CLARABEL_STATUS = {
    "Solved": "optimal", "AlmostSolved": "optimal_inaccurate",
    "PrimalInfeasible": "infeasible", "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "DualInfeasible": "unbounded", "AlmostDualInfeasible": "unbounded_inaccurate",
    "MaxIterations": "user_limit", "MaxTime": "user_limit",
}

_SQRT2 = math.sqrt(2.0)


def _svec_index(k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows, columns and weights of ``svec`` on ``k x k`` matrices (upper triangle, column by
    column, ``sqrt(2)`` off the diagonal)."""
    cols = np.repeat(np.arange(k), np.arange(1, k + 1))
    rows = np.concatenate([np.arange(b + 1) for b in range(k)]) if k else np.zeros(0, int)
    return rows, cols, np.where(rows == cols, 1.0, _SQRT2)


def svec(M: np.ndarray) -> np.ndarray:
    """``svec`` of a symmetric matrix (its upper triangle)."""
    r, c, w = _svec_index(M.shape[0])
    return M[r, c] * w


def smat(v: np.ndarray, k: int) -> np.ndarray:
    """The symmetric ``k x k`` matrix of ``svec`` ``v``."""
    r, c, w = _svec_index(k)
    M = np.zeros((k, k))
    M[r, c] = v / w
    M[c, r] = v / w
    return M


def _basis_svecs(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """``svec(X E Y' + Y E X')`` for every symmetric basis matrix ``E`` of the ``n x n``
    symmetric matrices, ``E = e_i e_j' + e_j e_i'`` (``i < j``) or ``e_i e_i'``, in the order
    of ``np.triu_indices(n)``: a ``k(k+1)/2 x n(n+1)/2`` array (``X``, ``Y``: ``k x n``)."""
    k, n = X.shape
    r, c, w = _svec_index(k)
    i, j = np.triu_indices(n)
    Xa, Ya, Xb, Yb = X[r], Y[r], X[c], Y[c]
    V = Xa[:, i] * Yb[:, j] + Xa[:, j] * Yb[:, i] + Ya[:, i] * Xb[:, j] + Ya[:, j] * Xb[:, i]
    V[:, i == j] *= 0.5
    return V * w[:, None]


def _sym_from_upper(v: np.ndarray, n: int) -> np.ndarray:
    """The symmetric matrix whose upper triangle (``np.triu_indices`` order) is ``v``."""
    M = np.zeros((n, n))
    i, j = np.triu_indices(n)
    M[i, j] = v
    M[j, i] = v
    return M


def _blocks(data, N12, N21):
    """``(X1, Y1, G1), (X2, Y2, G2)``: the ``R`` (``S``) maps and the ``gamma`` coefficient of
    the two projected LMIs (module docstring)."""
    A, B1, B2, C1, C2, D11, D12, D21 = data
    n, nz, nw = A.shape[0], C1.shape[0], B1.shape[1]
    out = []
    for N, Am, F, a, b in ((N12, A, C1, nz, nw), (N21, A.T, B1.T, nw, nz)):
        W = sla.block_diag(N, np.eye(b))
        U = np.vstack([Am, F, np.zeros((b, n))])
        P = np.vstack([np.eye(n), np.zeros((a + b, n))])
        G = -np.diag(np.concatenate([np.zeros(n), np.ones(a + b)]))
        out.append((W.T @ U, W.T @ P, W.T @ G @ W))
    return out


def conic_data(data, margin: float, which: str, lmis, N12, N21
               ) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """``(A, b, sizes)`` of the ``which`` problem (:data:`.fullorder.PROBLEMS`): ``b - A x``
    stacks ``-svec(L1(x) + margin I)``, ``-svec(L2(x) + margin I)`` (those used and not empty)
    and ``svec`` of the third LMI (``[[R, I], [I, S]]``, or ``R`` or ``S`` alone), each in a PSD
    cone of the size in ``sizes``; ``x = (R, S, gamma)``, ``R`` and ``S`` by their upper
    triangles in ``np.triu_indices`` order. ``lmis``: :func:`.fullorder._lmis` (its value at
    ``x = 0`` gives the constant terms)."""
    n = data[0].shape[0]
    Z0 = lmis(data, np.zeros((n, n)), np.zeros((n, n)), 0.0, N12, N21)
    (X1, Y1, G1), (X2, Y2, G2) = _blocks(data, N12, N21)
    rows, rhs, sizes = [], [], []
    for k, (X, Y, G), L0, used in ((0, (X1, Y1, G1), Z0[0], which != "S"),
                                   (1, (X2, Y2, G2), Z0[1], which != "R")):
        if not (used and L0.shape[0]):
            continue
        V = _basis_svecs(X, Y)                 # L(x) + margin I <= 0: s = -svec(...) >= 0
        Vz = np.zeros_like(V)
        rows.append(np.hstack(([V, Vz] if k == 0 else [Vz, V]) + [svec(G)[:, None]]))
        rhs.append(-svec(0.5 * (L0 + L0.T) + margin * np.eye(L0.shape[0])))
        sizes.append(int(L0.shape[0]))
    if which == "full" and n:                  # [[R, I], [I, S]] >= 0: s = svec(L3(x))
        Pr = np.vstack([np.eye(n), np.zeros((n, n))])
        Ps = np.vstack([np.zeros((n, n)), np.eye(n)])
        V3 = np.hstack([_basis_svecs(Pr, 0.5 * Pr), _basis_svecs(Ps, 0.5 * Ps)])
        rows.append(np.hstack([-V3, np.zeros((V3.shape[0], 1))]))
        rhs.append(svec(Z0[2]))
        sizes.append(2 * n)
    elif n:                                    # R >= 0 (or S >= 0) alone
        V3 = _basis_svecs(np.eye(n), 0.5 * np.eye(n))
        blank = np.zeros_like(V3)
        rows.append(np.hstack(([-V3, blank] if which == "R" else [blank, -V3])
                              + [np.zeros((V3.shape[0], 1))]))
        rhs.append(np.zeros(V3.shape[0]))
        sizes.append(n)
    nx = n * (n + 1) + 1
    A = np.vstack(rows) if rows else np.zeros((0, nx))
    b = np.concatenate(rhs) if rhs else np.zeros(0)
    return A, b, sizes


def solve_clarabel(data, margin: float, time_limit: float | None, which: str, lmis, N12, N21):
    """``min gamma`` of the ``which`` problem (:func:`conic_data`) with Clarabel; returns
    ``(gamma, dual_value, status, R, S)`` like :func:`.fullorder._solve`. ``dual_value`` is
    ``-b' z``, the Lagrangian at ``x = 0`` with the solver's multipliers ``z`` (the dual
    objective)."""
    import clarabel

    n = data[0].shape[0]
    nv = n * (n + 1) // 2
    A, b, sizes = conic_data(data, margin, which, lmis, N12, N21)
    c = np.zeros(2 * nv + 1)
    c[-1] = 1.0
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.max_threads = 1
    if time_limit is not None:
        st.time_limit = float(time_limit)
    try:
        sol = clarabel.DefaultSolver(sp.csc_matrix((c.size, c.size)), c, sp.csc_matrix(A), b,
                                     [clarabel.PSDTriangleConeT(k) for k in sizes], st).solve()
    except Exception:  # noqa: BLE001 - clarabel raises plain Exceptions on bad data
        return None, None, "solver_error", None, None
    status = CLARABEL_STATUS.get(str(sol.status), "solver_error")
    x = np.asarray(sol.x, float)
    if status != "optimal" or not np.all(np.isfinite(x)):
        return None, None, status if status != "optimal" else "solver_error", None, None
    z = np.asarray(sol.z, float)
    dual = float(-b @ z) if np.all(np.isfinite(z)) else None
    return (float(x[-1]), dual, status, _sym_from_upper(x[:nv], n),
            _sym_from_upper(x[nv:2 * nv], n))

"""Directions along which the primal of the elimination LMIs grows without bound, exactly.

Along such a state direction ``v`` every Farkas multiplier of :mod:`.dual_exact` has a singular
``Z3`` (``Z3 [0; v] = 0`` on the S side, ``[v; 0]`` on the R side), so a definiteness test can
never prove it. The functions here find the directions in rational arithmetic and restrict the
null-space bases so that the multipliers vanish on them *exactly*; the verifier then proves
semidefiniteness on the range (:func:`.dual_exact.check_dual`). Restricting a basis to part of
its null space weakens the certificate's condition, never its validity, so nothing here is
part of the proof: it only makes a provable certificate possible.

Two kinds (S side; the R side is the same with ``(A, B2, C1, D12)``):

* singular structure: ``v = C2^T y`` with ``D21^T y = 0`` leaves ``Phi2`` unchanged
  (:func:`forced_restriction`, which also follows the directions it implies);
* stable invariant zeros of ``(A^T, C2^T, B1^T, D21^T)``: ``Phi2(v v^*) = 2 Re(lambda)
  (M_x^T v)(M_x^T v)^* <= 0`` (:func:`stable_zero_directions`).
"""

from __future__ import annotations

import numpy as np
from flint import fmpq

from ...errors import InternalError
from .. import exact
from . import dual_exact as dx

#: Relative real part (of the largest root modulus) below which a zero counts as stable: a
#: borderline factor kept by mistake only weakens the bound, never the proof.
STABLE_RTOL = 1e-9

__all__ = ["forced_restriction", "output_nulling_subspace", "stable_zero_directions",
           "complement_projector", "restrict"]


def forced_restriction(N, F, G, n: int, max_steps: int = 64):
    """Restrict a null-space basis until the multiplier's adjoint vanishes exactly on the
    directions that every Farkas multiplier must annihilate; ``(N', W)``.

    ``N`` (columns ``[x; e]``, ``n`` state rows) is the basis of one elimination condition and
    ``[F; G]`` the map of its adjoint (``[A; C1]`` for the R side, ``[A^T; B1^T]`` for the S
    side). A state direction ``v`` with ``N_x^T v = 0`` is a recession direction of the primal
    (``R`` or ``S -> + s v v^T`` leaves the condition unchanged), so every valid multiplier has
    ``Phi*(Z) v = 0``, i.e. ``Z_k N^T [F v; G v] = 0`` when ``N_x`` has full column rank: the
    basis loses the columns that see ``[F v; G v]`` -- a subset of the null space, so the
    certificate stays valid (:mod:`.dual_exact`). Repeated until no new direction appears;
    ``W`` is the exact basis of the directions, on which ``Phi*`` then vanishes exactly.
    """
    for _ in range(max_steps):
        W = dx.exact_null(dx._rows(N, 0, n).transpose()) if N.ncols() else exact._eye(n)
        if W.ncols() == 0 or N.ncols() == 0:
            return N, W
        U = dx._vcat(F * W, G * W)
        T = dx.exact_null(U.transpose() * N)
        if T.ncols() == N.ncols():
            return N, W
        N = N * T
    raise InternalError("forced_restriction: no fixed point within the step limit")


def output_nulling_subspace(A, B, C, D):
    """Exact basis (columns) of the largest ``V`` with ``[A; C] V`` in
    ``[V; 0] + range([B; D])`` (the weakly unobservable subspace: the states from which some
    input keeps the output at zero; Trentelman, Stoorvogel & Hautus, *Control Theory for
    Linear Systems*, 2001, Ch. 7), by ``V_{k+1} = {x in V_k : [A; C] x in [V_k; 0] +
    range([B; D])}``."""
    n, p = A.nrows(), C.nrows()
    AC = dx._vcat(A, C)
    V = exact._eye(n)
    while V.ncols():
        k = V.ncols()
        L = dx.exact_null(exact._blocks([[V, B], [dx.fmpq_mat(p, k), D]]).transpose())
        rows = ([L.transpose() * AC] if L.ncols() else []) + \
            ([dx.exact_null(V.transpose()).transpose()] if k < n else [])
        if not rows:
            return V
        V_next = dx.exact_null(rows[0] if len(rows) == 1 else dx._vcat(*rows))
        if V_next.ncols() == k:
            return V
        V = V_next
    return V


def _poly_at(coeffs, M):
    """``f(M)`` exactly by Horner (``coeffs`` from the constant term up)."""
    n = M.nrows()
    out = dx.fmpq_mat(n, n)
    for c in reversed(coeffs):
        out = out * M + exact._eye(n) * fmpq(c)
    return out


def stable_zero_directions(A, B, C, D):
    """``(W, companions)``: ``W`` an exact basis of the smallest rational subspace holding the
    state directions of the
    invariant zeros of ``(A, B, C, D)`` in the closed left half-plane (empty when ``[V; 0],
    [B; D]`` of :func:`output_nulling_subspace` are dependent: singular structure, left to
    :func:`forced_restriction`).

    On the output-nulling subspace ``V`` the zero dynamics ``A V = V M - B U``, ``C V = D U``
    are a rational ``M``; its characteristic polynomial is factored over the rationals and
    every factor with a root of real part <= 0 contributes the kernel of ``f(M)``. A factor
    that also has unstable roots brings their directions along (they cannot be split off in
    rationals): a relaxation, never an error; ``companions`` counts those unstable roots. For
    such a zero ``lambda`` with direction ``v``,
    ``Phi1(v v^T) = 2 Re(lambda) (N_x^T v)(N_x^T v)^* <= 0``: the primal can grow along it,
    so the multiplier must vanish there (:func:`forced_restriction`).
    """
    V = output_nulling_subspace(A, B, C, D)
    k, n = V.ncols(), A.nrows()
    if k == 0:
        return V, 0
    G = exact._blocks([[V, B], [dx.fmpq_mat(C.nrows(), k), D]])
    if G.rank() < G.ncols():
        return dx.fmpq_mat(n, 0), 0
    X = (G.transpose() * G).inv() * G.transpose() * dx._vcat(A * V, C * V)
    M = dx._sub(X, 0, k, 0, k)
    _, factors = M.charpoly().factor()
    keep, companions = [], 0
    for f, _ in factors:
        # enclosures of the roots (flint): the real parts' midpoints decide the side; a
        # borderline factor kept by mistake only weakens the bound, never the proof
        re = np.array([float(r.real.mid()) for r, _ in f.complex_roots()])
        if not re.size:
            continue
        tol = STABLE_RTOL * max(1.0, float(np.max(np.abs(re))))
        if np.min(re) <= tol:
            keep.append(dx.exact_null(_poly_at(list(f.coeffs()), M)))
            companions += int(np.sum(re > tol))
    if not keep:
        return dx.fmpq_mat(n, 0), 0
    K = exact._blocks([keep]) if len(keep) > 1 else keep[0]
    return V * K, companions


def complement_projector(V):
    """Exact ``I - V (V^T V)^-1 V^T`` and a float orthonormal basis of ``V``'s complement."""
    n = V.nrows()
    P = exact._eye(n) - V * (V.transpose() * V).inv() * V.transpose()
    W = exact.fmpq_to_float(dx.exact_null(V.transpose()))
    return P, (np.linalg.qr(W)[0] if W.shape[1] else W)


def _cut(N, z, extra: int):
    """The columns of ``N`` orthogonal to ``[z; 0]`` (``extra`` zero rows below ``z``)."""
    if not z.ncols():
        return N
    return N * dx.exact_null(exact._blocks([[z.transpose(),
                                             dx.fmpq_mat(z.ncols(), extra)]]) * N)


def restrict(d: dx.ExactData, N12, N21):
    """``((N12', W_R, companions_R), (N21', W_S, companions_S))``: each basis cut by its
    stable zero directions, then :func:`forced_restriction`; ``Phi1*(Z1) W_R = 0`` and
    ``Phi2*(Z2) W_S = 0`` hold exactly on the restricted bases."""
    n = d.A.nrows()
    zR, cR = stable_zero_directions(d.A, d.B2, d.C1, d.D12)
    zS, cS = stable_zero_directions(d.A.transpose(), d.C2.transpose(), d.B1.transpose(),
                                    d.D21.transpose())
    N12r, VR = forced_restriction(_cut(N12, zR, d.C1.nrows()), d.A, d.C1, n)
    N21r, VS = forced_restriction(_cut(N21, zS, d.B1.ncols()), d.A.transpose(),
                                  d.B1.transpose(), n)
    return (N12r, VR, cR), (N21r, VS, cS)

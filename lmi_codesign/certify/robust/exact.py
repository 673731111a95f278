"""Exact algebra of the robust (parameter-interval) bound: re-centring and scaling an LFR.

Used by both the issuer (:mod:`.robust.prove`) and the independent verifier (:mod:`.robust.verify`),
so it imports only python-flint and :mod:`.certify.exact`. All operations are on exact rationals.

Setting
-------
``M = (A, B, C, D)`` is a closed loop in LFR form: its first ``k`` inputs are the parameter
channel ``w_delta``, its first ``k`` outputs ``z_delta``, the others the performance channel
``w -> z``; the parameter closes it as ``w_delta = delta z_delta`` (``delta`` a real scalar
repeated ``k`` times). For an interval ``delta in [c - r, c + r]`` write
``w_delta = c z_delta + w_hat`` so that ``w_hat = (delta - c) z_delta`` with ``|delta - c| <= r``.
With ``E = (I - c D_dd)^{-1}`` the loop re-centred at ``c`` is

.. math::

    A_c = A + c B_d E C_d, \\quad
    \\dot x = A_c x + B_d E \\hat w + (B_w + c B_d E D_{dw}) w,

    z_\\delta = E C_d x + E D_{dd} \\hat w + E D_{dw} w, \\quad
    z = (C_z + c D_{zd} E C_d) x + D_{zd} E \\hat w + (D_{zw} + c D_{zd} E D_{dw}) w.

:func:`scaled_system` then scales it for the robust bounded-real test: inputs
``(T w_hat, gamma w)``, outputs ``(r T z_delta, z)`` with ``T`` an invertible diagonal matrix
(a D-scaling, which commutes with ``delta I``) and ``gamma`` the claimed bound.

Theorem (what a verified certificate proves). If ``P > 0`` and the bounded-real matrix of the
scaled system at level 1 is ``< 0`` (:func:`.certify.exact.brl_holds`), then for every real
``delta`` in ``[c - r, c + r]`` the loop ``w_delta = delta z_delta`` is well posed, the closed
loop is stable, and its ``w -> z`` norm is ``<= gamma``. Proof: the inequality states that for all
``(x, w_hat, w) != 0``, with ``x' `` and the outputs given by the re-centred equations,
``2 x^T P x' + r^2 |T z_delta|^2 + |z|^2 - |T w_hat|^2 - gamma^2 |w|^2 < 0``. Along the loop,
``T w_hat = (delta - c) T z_delta`` (``T`` commutes with the scalar), so
``|T w_hat|^2 <= r^2 |T z_delta|^2`` and therefore ``d/dt (x^T P x) + |z|^2 - gamma^2 |w|^2 < 0``:
the dissipation inequality of the bounded-real lemma, which gives stability (``w = 0``) and the
norm bound. Well-posedness: if ``I - delta D_dd`` were singular there would be a
``w_hat != 0`` with ``w_hat = (delta - c) E D_dd w_hat``, i.e. a solution of the loop equations
with ``x = 0, w = 0``; at ``(0, w_hat, 0)`` the left side is then ``>= 0``, a contradiction.
This is the constant-scaling robust-performance test of the main-loop theorem (K. Zhou,
J. C. Doyle, K. Glover, *Robust and Optimal Control*, 1996, Ch. 11: the main loop theorem
and constant D-scalings; the dissipation form: C. Scherer, "LPV control and full block multipliers",
Automatica 37, 2001); for a real repeated scalar it is conservative (complex ``delta`` is
covered too) but sound.

Theorem 2 (dynamic D-G multipliers; :func:`multiplier_holds`). With ``r = (hi - lo) / 2`` write
``z_r = r z_delta`` so that ``w_hat = d z_r``, ``d = (delta - c) / r`` in ``[-1, 1]``. Let
``psi`` be a stable filter with feedthrough ``[I; 0]`` (:func:`lag_basis`), ``zeta = psi z_r``
and ``omega = psi w_hat`` with zero initial filter states, and let ``L(P)`` be the matrix of
the quadratic form, in ``(x_a, w_hat, w)`` with ``x_a = (x, xi_zeta, xi_omega)``,

    ``2 x_a^T P x_a' + zeta^T X zeta - omega^T X omega + 2 zeta^T Y omega + |z|^2
    - gamma^2 |w|^2``

(:func:`multiplier_matrix`). If ``X > 0``, ``Y = -Y^T``, ``L(P) < 0`` and the leading block
``P_0`` of ``P`` on ``(x, xi_zeta)`` is ``> 0``, then for every ``delta`` in ``[lo, hi]`` the
loop is well posed and stable and its ``w -> z`` norm is ``<= gamma``. Proof. (i) A constant
real ``d`` commutes with the filter: ``omega(t) = d zeta(t)`` at every time, so the multiplier
terms equal ``(1 - d^2) zeta^T X zeta + 2 d zeta^T Y zeta = (1 - d^2) zeta^T X zeta >= 0``
(``Y`` skew): a pointwise, "hard" quadratic constraint. (ii) Well-posedness: a ``w_hat != 0``
solving the loop at ``x_a = 0, w = 0`` would make the form ``>= 0`` there (the constraint and
``|z|^2``), contradicting ``L < 0``. (iii) The set ``S_d = {xi_omega = d xi_zeta}`` is invariant
under the loop; on it the state is ``(x, xi_zeta)`` with matrix ``A_d`` and the form restricted
to ``w = 0`` gives ``A_d^T P_d + P_d A_d < 0`` with ``P_d = E_d^T P E_d``. Then ``A_d`` has no
eigenvalue ``j w`` (``v^* (A^T P + P A) v = 0`` there), ``A_d`` depends continuously on ``d``,
and ``A_0`` is Hurwitz because ``P_0 > 0`` (Lyapunov): ``A_d`` is Hurwitz for every ``d``, hence
``P_d > 0``. (iv) From zero initial states, ``d/dt V + |z|^2 - gamma^2 |w|^2 <= 0`` with
``V >= 0`` on ``S_d``: ``||z||_2 <= gamma ||w||_2``. The frequency-domain view is the
multiplier ``psi^* [[X, Y], [Y^T, -X]] psi`` of D-G scalings for a real repeated scalar
(M. K. H. Fan, A. L. Tits, J. C. Doyle, IEEE TAC 36(1), 1991) in the factorized form of the
IQC framework (A. Megretski, A. Rantzer, IEEE TAC 42(6), 1997); the time-domain argument with
an invariant subspace replaces their homotopy argument and needs no positivity of ``P`` on the
``xi_omega`` states.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from flint import arb_mat, fmpq, fmpq_mat

from ...errors import DimensionError, OptionError
from ..exact import (DEFAULT_PREC, arb_matrix, fmpq_matrix, fmpq_to_float, positive_definite,
                     to_fmpq, working_precision)

__all__ = ["submatrix", "hstack", "vstack", "diagonal", "recentered", "scaled_system",
           "closed_at", "lag_basis", "skew_from_upper", "multiplier_system",
           "multiplier_supply", "multiplier_matrix", "multiplier_holds", "physical_lfr",
           "normalized_loop", "physical_interval", "delta_cover", "PLANT_BLOCKS"]

#: The HIFOO blocks of a plant, in order.
PLANT_BLOCKS = ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")

Exact = tuple[fmpq_mat, fmpq_mat, fmpq_mat, fmpq_mat]


def submatrix(M: fmpq_mat, rows: range, cols: range) -> fmpq_mat:
    """The block ``M[rows, cols]`` (ranges of indices)."""
    out = fmpq_mat(len(rows), len(cols))
    for a, i in enumerate(rows):
        for b, j in enumerate(cols):
            out[a, b] = M[i, j]
    return out


def hstack(blocks: Sequence[fmpq_mat]) -> fmpq_mat:
    """Blocks side by side (same number of rows)."""
    r = blocks[0].nrows()
    out = fmpq_mat(r, sum(b.ncols() for b in blocks))
    c0 = 0
    for b in blocks:
        if b.nrows() != r:
            raise DimensionError("hstack: blocks with different numbers of rows")
        for i in range(r):
            for j in range(b.ncols()):
                out[i, c0 + j] = b[i, j]
        c0 += b.ncols()
    return out


def vstack(blocks: Sequence[fmpq_mat]) -> fmpq_mat:
    """Blocks on top of each other (same number of columns)."""
    return hstack([b.transpose() for b in blocks]).transpose()


def diagonal(values: Sequence[fmpq]) -> fmpq_mat:
    """The diagonal matrix of exact values."""
    k = len(values)
    out = fmpq_mat(k, k)
    for i, v in enumerate(values):
        out[i, i] = v
    return out


def _eye(k: int) -> fmpq_mat:
    return diagonal([fmpq(1)] * k)


def _split(M: Exact, k: int) -> tuple[fmpq_mat, ...]:
    A, B, C, D = M
    n, m, p = A.nrows(), B.ncols(), C.nrows()
    if not (0 < k < m + 1 and k < p + 1) or (A.ncols(), B.nrows(), C.ncols()) != (n, n, n) \
            or (D.nrows(), D.ncols()) != (p, m):
        raise DimensionError(f"LFR: inconsistent shapes or parameter channel size {k} "
                             f"(A {n}x{A.ncols()}, B {B.nrows()}x{m}, C {p}x{C.ncols()}, "
                             f"D {D.nrows()}x{D.ncols()})")
    rn, rk, rz, rw = range(n), range(k), range(k, p), range(k, m)
    return (A, submatrix(B, rn, rk), submatrix(B, rn, rw), submatrix(C, rk, rn),
            submatrix(C, rz, rn), submatrix(D, rk, rk), submatrix(D, rk, rw),
            submatrix(D, rz, rk), submatrix(D, rz, rw))


def recentered(M: Exact, k: int, c: fmpq) -> tuple[fmpq_mat, ...]:
    """Blocks of the loop re-centred at ``delta = c`` (module docstring).

    Returns ``(A_c, B_hat, B_w, C_d, D_dd, D_dw, C_z, D_zhat, D_zw)`` where the ``hat`` input is
    ``w_hat`` and the ``d`` output ``z_delta``. Raises ``ZeroDivisionError`` when
    ``I - c D_dd`` is singular (the loop is not well posed at ``c``).
    """
    A, Bd, Bw, Cd, Cz, Ddd, Ddw, Dzd, Dzw = _split(M, k)
    E = (_eye(k) - Ddd * c).inv()
    BdE, DzdE = Bd * E, Dzd * E
    return (A + BdE * Cd * c, BdE, Bw + BdE * Ddw * c, E * Cd, E * Ddd, E * Ddw,
            Cz + DzdE * Cd * c, DzdE, Dzw + DzdE * Ddw * c)


def scaled_system(M: Exact, k: int, lo: float, hi: float, scaling: Sequence[float],
                  gamma: float) -> Exact:
    """The exact scaled system whose norm ``<= 1`` proves the bound ``gamma`` on ``[lo, hi]``.

    ``lo <= hi`` are the ends of the ``delta`` interval, ``scaling`` the ``k`` positive diagonal
    entries of ``T``, ``gamma > 0`` the claimed bound (all floats taken as exact).
    """
    if not lo <= hi:
        raise OptionError(f"scaled_system: expected lo <= hi, found [{lo}, {hi}]")
    if len(scaling) != k or any(not (t > 0) for t in scaling):
        raise OptionError(f"scaled_system: expected {k} positive scalings, found {list(scaling)}")
    if not gamma > 0:
        raise OptionError(f"scaled_system: expected gamma > 0, found {gamma}")
    a, b = to_fmpq(lo), to_fmpq(hi)
    c, r = (a + b) / 2, (b - a) / 2
    T = diagonal([to_fmpq(t) for t in scaling])
    Ti = diagonal([1 / to_fmpq(t) for t in scaling])
    g = 1 / to_fmpq(gamma)
    Ac, Bh, Bw, Cd, Ddd, Ddw, Cz, Dzh, Dzw = recentered(M, k, c)
    rT = T * r
    Bs = hstack([Bh * Ti, Bw * g])
    Cs = vstack([rT * Cd, Cz])
    Ds = vstack([hstack([rT * Ddd * Ti, rT * Ddw * g]), hstack([Dzh * Ti, Dzw * g])])
    return Ac, Bs, Cs, Ds


def closed_at(M: Exact, k: int, delta: float) -> Exact:
    """The exact closed loop ``w -> z`` at the parameter value ``delta`` (float, exact)."""
    Ac, _, Bw, _, _, _, Cz, _, Dzw = recentered(M, k, to_fmpq(delta))
    return Ac, Bw, Cz, Dzw


# ---------------------------------------------------------------------- physical units
def physical_lfr(blocks, k: int, nominal: float, scale: float) -> dict[str, np.ndarray]:
    """The plant's HIFOO blocks with the parameter channel in physical units.

    ``blocks`` are the HIFOO blocks ``A .. D22`` of a plant whose first ``k`` inputs of ``w``
    and outputs of ``z`` form the normalized parameter channel ``w_d = delta z_d``, with the
    value ``p = nominal + scale * delta``. Returns the blocks (same sizes) of the plant closed
    by ``w_d = p z_d`` instead: with ``z' = z_d / scale`` the loop is ``w_d = (p - nominal) z'``,
    and re-centred at ``-nominal`` (:func:`recentered`) it is ``w_d' = p z_d'``. The exact
    rational result is rounded entrywise to the nearest float (a deterministic function of
    the data: the same plant always gives the same bits). Raises ``ZeroDivisionError`` when the
    plant is not well posed at ``p = 0`` and ``ValueError`` for a non-positive scale.
    """
    if not (math.isfinite(scale) and scale > 0 and math.isfinite(nominal)):
        raise OptionError(f"physical_lfr: expected a finite nominal and a positive scale, found "
                          f"{nominal!r}, {scale!r}")
    q = {key: fmpq_matrix(np.asarray(blocks[key], dtype=float)) for key in PLANT_BLOCKS}
    nw, nz = q["B1"].ncols(), q["C1"].nrows()
    B = hstack([q["B1"], q["B2"]])
    C = vstack([q["C1"], q["C2"]])
    D = vstack([hstack([q["D11"], q["D12"]]), hstack([q["D21"], q["D22"]])])
    s_inv = 1 / to_fmpq(scale)
    for i in range(k):                       # z' = z_d / scale
        for j in range(C.ncols()):
            C[i, j] = C[i, j] * s_inv
        for j in range(D.ncols()):
            D[i, j] = D[i, j] * s_inv
    Ac, Bh, Bw, Cd, Ddd, Ddw, Cz, Dzh, Dzw = recentered((q["A"], B, C, D), k,
                                                       -to_fmpq(nominal))
    B2, C2 = hstack([Bh, Bw]), vstack([Cd, Cz])
    D2 = vstack([hstack([Ddd, Ddw]), hstack([Dzh, Dzw])])
    nu, ny = q["B2"].ncols(), q["C2"].nrows()
    rw, ru, rz, ry = range(nw), range(nw, nw + nu), range(nz), range(nz, nz + ny)
    n = range(Ac.nrows())
    parts = {"A": Ac, "B1": submatrix(B2, n, rw), "B2": submatrix(B2, n, ru),
             "C1": submatrix(C2, rz, n), "C2": submatrix(C2, ry, n),
             "D11": submatrix(D2, rz, rw), "D12": submatrix(D2, rz, ru),
             "D21": submatrix(D2, ry, rw), "D22": submatrix(D2, ry, ru)}
    return {key: _floats(parts[key]) for key in PLANT_BLOCKS}


def _floats(m: fmpq_mat) -> np.ndarray:
    """Nearest floats of a rational matrix, shape kept for empty matrices."""
    if m.nrows() == 0 or m.ncols() == 0:
        return np.zeros((m.nrows(), m.ncols()))
    return fmpq_to_float(m)


def normalized_loop(M: Exact, k: int, nominal: float, scale: float) -> Exact:
    """The exact loop in the normalized parameter of a loop in physical units.

    ``M`` is closed by ``w_d = p z_d`` (``p`` the physical value, as the plants of a robust
    certificate); the result is closed by ``w_d = delta z_d'`` with ``p = nominal + scale *
    delta`` exactly: re-centred at ``nominal`` (``w_hat = (p - nominal) z_d``), then
    ``z_d' = scale z_d``. Both numbers are taken as the exact values of the floats, so a proof
    on the result is a proof for the physical values ``nominal + scale * delta``.
    """
    if not (math.isfinite(scale) and scale > 0 and math.isfinite(nominal)):
        raise OptionError(f"normalized_loop: expected a finite nominal and a positive scale, "
                          f"found {nominal!r}, {scale!r}")
    Ac, Bh, Bw, Cd, Ddd, Ddw, Cz, Dzh, Dzw = recentered(M, k, to_fmpq(nominal))
    s = to_fmpq(scale)
    return (Ac, hstack([Bh, Bw]), vstack([Cd * s, Cz]),
            vstack([hstack([Ddd * s, Ddw * s]), hstack([Dzh, Dzw])]))


def delta_cover(nominal: float, scale: float, lo: float, hi: float) -> tuple[float, float]:
    """Float ends ``[d_lo, d_hi]`` inside ``[-1, 1]`` whose exact physical interval
    ``nominal + scale * [d_lo, d_hi]`` contains ``[lo, hi]`` where the range allows it.

    Starts from the rounded ``(v - nominal) / scale`` and steps outwards by one float while the
    exact value falls short, so that :func:`physical_interval` then gives back ``lo`` and
    ``hi`` themselves (the error of one rounding of ``delta`` is far below one step of the
    physical value).
    """
    n, s = to_fmpq(nominal), to_fmpq(scale)
    d_lo = min(max((lo - nominal) / scale, -1.0), 1.0)
    d_hi = min(max((hi - nominal) / scale, -1.0), 1.0)
    for _ in range(4):
        if d_lo > -1.0 and n + s * to_fmpq(d_lo) > to_fmpq(lo):
            d_lo = math.nextafter(d_lo, -math.inf)
        if d_hi < 1.0 and n + s * to_fmpq(d_hi) < to_fmpq(hi):
            d_hi = math.nextafter(d_hi, math.inf)
    return d_lo, d_hi


def physical_interval(nominal: float, scale: float, lo: float, hi: float
                      ) -> tuple[float, float]:
    """Floats inside the exact interval ``nominal + scale * [lo, hi]`` (``scale > 0``).

    The lower end is rounded up and the upper end down, so the printed interval never claims
    more than the exact one that is proven. When no float lies inside (a single value, or
    both ends within one rounding step), the nearest floats of the two ends are returned.
    """
    n, s = to_fmpq(nominal), to_fmpq(scale)
    a, b = n + s * to_fmpq(lo), n + s * to_fmpq(hi)
    na, nb = int(a.p) / int(a.q), int(b.p) / int(b.q)
    fa, fb = na, nb
    if to_fmpq(fa) < a:
        fa = math.nextafter(fa, math.inf)
    if to_fmpq(fb) > b:
        fb = math.nextafter(fb, -math.inf)
    return (fa, fb) if fa <= fb else (na, nb)


# ---------------------------------------------------------------------- D-G multipliers
def lag_basis(poles: Sequence[float], order: int, k: int) -> Exact:
    """Exact realization of the multiplier basis ``psi(s) (x) I_k`` (input ``k``).

    ``psi(s) = [1, g_1, g_1^2, ..., g_1^N, g_2, ..., g_m^N]^T`` with the lags
    ``g_i = p_i / (s + p_i)`` of the positive poles ``p_i`` (floats taken as exact) and
    ``N = order``: a chain of ``N`` first-order lags per pole, outputs ``[u; xi_1; ...]``.
    Returns ``(A, B, C, D)`` with ``q = k (1 + N m)`` outputs and ``k N m`` states; ``order = 0``
    (or no pole) gives the static ``psi = I_k`` (constant D-G scalings).
    """
    if isinstance(order, bool) or int(order) != order or order < 0:
        raise OptionError(f"lag_basis: expected an integer order >= 0, found {order!r}")
    ps = [to_fmpq(p) for p in poles] if order else []
    if any(not p > 0 for p in ps):
        raise OptionError(f"lag_basis: expected positive poles, found {list(poles)}")
    if not (isinstance(k, int) and k > 0):
        raise OptionError(f"lag_basis: expected k >= 1, found {k!r}")
    ns = k * int(order) * len(ps)
    A, B = fmpq_mat(ns, ns), fmpq_mat(ns, k)
    C, D = fmpq_mat(k + ns, ns), fmpq_mat(k + ns, k)
    for i in range(k):
        D[i, i] = 1
    s = 0
    for p in ps:
        for j in range(int(order)):
            for i in range(k):
                row = s + j * k + i
                A[row, row] = -p
                if j == 0:
                    B[row, i] = p
                else:
                    A[row, row - k] = p
                C[k + row, row] = 1
        s += int(order) * k
    return A, B, C, D


def skew_from_upper(values: Sequence[float], q: int) -> fmpq_mat:
    """The exactly skew-symmetric ``q x q`` matrix with the given strict upper triangle.

    ``values`` lists ``Y[i, j]``, ``i < j``, row by row (``q (q - 1) / 2`` floats, exact).
    """
    if len(values) != q * (q - 1) // 2:
        raise DimensionError(f"skew_from_upper: expected {q * (q - 1) // 2} entries, found "
                             f"{len(values)}")
    Y = fmpq_mat(q, q)
    it = iter(values)
    for i in range(q):
        for j in range(i + 1, q):
            v = to_fmpq(next(it))
            Y[i, j] = v
            Y[j, i] = -v
    return Y


def multiplier_system(M: Exact, k: int, lo: float, hi: float, poles: Sequence[float],
                      order: int) -> tuple[fmpq_mat, fmpq_mat, fmpq_mat, int, int, int]:
    """Exact augmented loop of the D-G multiplier test on ``delta in [lo, hi]``.

    The loop re-centred at ``c = (lo + hi) / 2`` (:func:`recentered`) with ``r = (hi - lo) / 2``
    and ``z_r = r z_delta``, so that ``w_hat = d z_r`` with ``|d| <= 1``, is put in series with
    two copies of the basis :func:`lag_basis`: ``zeta = psi z_r`` and ``omega = psi w_hat``.
    State ``(x, xi_zeta, xi_omega)``, input ``v = (w_hat, w)``.

    Returns ``(A_a, B_a, C_o, n_lead, q, m)``: the rows of ``C_o`` (acting on
    ``(x_a, v)``) are ``zeta`` (``q``), ``omega`` (``q``), ``z`` and ``w`` (``m``, the identity
    on the performance input); ``n_lead`` is the number of states of ``(x, xi_zeta)``.
    """
    if not lo <= hi:
        raise OptionError(f"multiplier_system: expected lo <= hi, found [{lo}, {hi}]")
    a, b = to_fmpq(lo), to_fmpq(hi)
    c, r = (a + b) / 2, (b - a) / 2
    Ac, Bh, Bw, Cd, Ddd, Ddw, Cz, Dzh, Dzw = recentered(M, k, c)
    Ap, Bp, Cp, Dp = lag_basis(poles, order, k)
    n, ns, q, m, p = Ac.nrows(), Ap.nrows(), Cp.nrows(), Bw.ncols(), Cz.nrows()
    Z = fmpq_mat
    A_a = vstack([hstack([Ac, Z(n, ns), Z(n, ns)]),
                  hstack([Bp * Cd * r, Ap, Z(ns, ns)]),
                  hstack([Z(ns, n), Z(ns, ns), Ap])])
    B_a = vstack([hstack([Bh, Bw]),
                  hstack([Bp * Ddd * r, Bp * Ddw * r]),
                  hstack([Bp, Z(ns, m)])])
    C_o = vstack([hstack([Dp * Cd * r, Cp, Z(q, ns), Dp * Ddd * r, Dp * Ddw * r]),
                  hstack([Z(q, n), Z(q, ns), Cp, Dp, Z(q, m)]),
                  hstack([Cz, Z(p, ns), Z(p, ns), Dzh, Dzw]),
                  hstack([Z(m, n + 2 * ns + k), _eye(m)])])
    return A_a, B_a, C_o, n + ns, q, m


def multiplier_supply(X: fmpq_mat, Y: fmpq_mat, p: int, m: int, gamma: float) -> fmpq_mat:
    """Exact supply matrix ``diag([[X, Y], [Y^T, -X]], I_p, -gamma^2 I_m)`` on ``C_o``'s rows."""
    q = X.nrows()
    g = to_fmpq(gamma)
    Pi = fmpq_mat(2 * q + p + m, 2 * q + p + m)
    for i in range(q):
        for j in range(q):
            Pi[i, j] = X[i, j]
            Pi[q + i, q + j] = -X[i, j]
            Pi[i, q + j] = Y[i, j]
            Pi[q + j, i] = Y[i, j]
    for i in range(p):
        Pi[2 * q + i, 2 * q + i] = 1
    for i in range(m):
        Pi[2 * q + p + i, 2 * q + p + i] = -g * g
    return Pi


def multiplier_matrix(A_a: fmpq_mat, B_a: fmpq_mat, C_o: fmpq_mat, Pi: fmpq_mat,
                      P: arb_mat) -> arb_mat:
    """Enclosure of ``L(P) = [[A^T P + P A, P B], [B^T P, 0]] + C_o^T Pi C_o``."""
    n, nv = A_a.nrows(), B_a.ncols()
    S = arb_mat(C_o.transpose() * Pi * C_o)
    Aa, Ba = arb_mat(A_a), arb_mat(B_a)
    AtP = Aa.transpose() * P
    PB = P * Ba
    out = arb_mat(n + nv, n + nv)
    for i in range(n + nv):
        for j in range(n + nv):
            v = S[i, j]
            if i < n and j < n:
                v = v + AtP[i, j] + AtP[j, i]
            elif i < n:
                v = v + PB[i, j - n]
            elif j < n:
                v = v + PB[j, i - n]
            out[i, j] = v
    return out


def multiplier_holds(M: Exact, k: int, lo: float, hi: float, poles: Sequence[float],
                     order: int, X: fmpq_mat, Y: fmpq_mat, gamma: float, P,
                     prec: int = DEFAULT_PREC, congruence=None) -> tuple[bool, bool, bool]:
    """Prove the D-G multiplier inequality of one piece; returns ``(X > 0, P_0 > 0, L < 0)``.

    ``P`` is an exactly symmetric float or rational matrix on the augmented state of
    :func:`multiplier_system`; ``P_0`` its leading ``(x, xi_zeta)`` block; ``L`` the matrix
    of :func:`multiplier_matrix` with the supply :func:`multiplier_supply` at level
    ``gamma``. All three ``True`` prove, for every ``delta`` in ``[lo, hi]``, that the loop is
    well posed and stable and that its ``w -> z`` norm is ``<= gamma`` (theorem in the module
    docstring). ``congruence`` (optional float ``G`` of the augmented state's size) is a hint
    for the definiteness tests of ``P_0`` and ``L`` (:func:`.certify.exact.positive_definite`).
    """
    A_a, B_a, C_o, n0, q, m = multiplier_system(M, k, lo, hi, poles, order)
    n = A_a.nrows()
    p = C_o.nrows() - 2 * q - m
    if (X.nrows(), X.ncols(), Y.nrows(), Y.ncols()) != (q, q, q, q):
        raise DimensionError(f"multiplier_holds: expected {q}x{q} multipliers X and Y")
    if X != X.transpose() or Y != -Y.transpose():
        raise OptionError("multiplier_holds: X must be symmetric and Y skew-symmetric")
    if isinstance(P, fmpq_mat):
        shape, symmetric = (P.nrows(), P.ncols()), P == P.transpose()
    else:
        P = np.asarray(P, dtype=float)
        shape, symmetric = P.shape, bool(np.array_equal(P, P.T))
    if shape != (n, n) or not symmetric:
        raise DimensionError(f"multiplier_holds: expected an exactly symmetric {n}x{n} P, found "
                             f"shape {shape}")
    if not (math.isfinite(gamma) and gamma > 0):
        raise OptionError(f"multiplier_holds: expected a finite gamma > 0, found {gamma}")
    G0 = GL = None
    if congruence is not None:
        G = np.asarray(congruence, dtype=float)
        if G.shape != (n, n):
            raise DimensionError(f"multiplier_holds: expected a {n}x{n} congruence")
        G0 = G[:n0, :n0]
        GL = np.eye(n + B_a.ncols())
        GL[:n, :n] = G
    with working_precision(prec):
        x_pos = positive_definite(arb_mat(X))
        if not x_pos:
            return False, False, False
        Pa = arb_matrix(P)
        P0 = arb_mat(n0, n0)
        for i in range(n0):
            for j in range(n0):
                P0[i, j] = Pa[i, j]
        p_pos = positive_definite(P0, congruence=G0)
        if not p_pos:
            return True, False, False
        L = multiplier_matrix(A_a, B_a, C_o, multiplier_supply(X, Y, p, m, gamma), Pa)
        neg = positive_definite(-L, congruence=GL)
    return True, True, neg

"""Exact algebra of the robust (parameter-interval) bound: re-centring and scaling an LFR.

Used by both the issuer (:mod:`.robust`) and the independent verifier (:mod:`.verify_robust`),
so it imports only python-flint and :mod:`.exact`. All operations are on exact rationals.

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
scaled system at level 1 is ``< 0`` (:func:`.exact.brl_holds`), then for every real ``delta``
in ``[c - r, c + r]`` the loop ``w_delta = delta z_delta`` is well posed, the closed loop is
stable, and its ``w -> z`` norm is ``<= gamma``. Proof: the inequality states that for all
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
"""

from __future__ import annotations

from typing import Sequence

from flint import fmpq, fmpq_mat

from .exact import to_fmpq

__all__ = ["submatrix", "hstack", "vstack", "diagonal", "recentered", "scaled_system",
           "closed_at"]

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
            raise ValueError("hstack: blocks with different numbers of rows")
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
        raise ValueError(f"LFR: inconsistent shapes or parameter channel size {k} "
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
        raise ValueError(f"scaled_system: expected lo <= hi, found [{lo}, {hi}]")
    if len(scaling) != k or any(not (t > 0) for t in scaling):
        raise ValueError(f"scaled_system: expected {k} positive scalings, found {list(scaling)}")
    if not gamma > 0:
        raise ValueError(f"scaled_system: expected gamma > 0, found {gamma}")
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

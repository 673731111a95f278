"""Exact rank of the plant's control and measurement blocks at one frequency.

Shared by the prover (:mod:`.limits.prove`) and the independent verifier (:mod:`.limits.verify`);
imports only numpy, python-flint and :mod:`.certify.exact`.

Why. The Parrott bound of :func:`.limits.exact.parrott_bound` projects ``P11`` onto the
orthogonal complement of ``range(P12_j)`` (or of the row space of ``P21_j``). The projector
``I - M (M^H M)^{-1} M^H`` needs a matrix ``M`` of full column rank with the same range. Many
plants have a ``P12`` whose columns are dependent at *every* frequency although the control
map ``[B2; D12]`` has independent columns (COMPleib's ROC problems: three controls whose
effect on ``z`` passes through one state, ``rank P12(j omega) = 1``). No ball enclosure can show
that a matrix is singular, so the projector of the whole block cannot be proven; a *basis* of
columns ``P12[:, b]`` has the same range exactly when

.. math::  \\operatorname{rank} P_{12}(j\\omega) = \\operatorname{rank} P_{12}(j\\omega)[:, b]
           = |b|,

and then ``P12 Q P21 = P12[:, b] Q' P21`` for some ``Q'`` (every column of ``P12`` is a
combination of the basis columns), so the bound proven with the basis holds for every
controller.

How. The frequency ``omega`` is a float, hence an exact rational, and the plant's data are
exact rationals, so the rank is decided exactly, in rational arithmetic, without inverting
``j omega I - A``: with ``M = j omega I - A`` nonsingular, the Rosenbrock matrix
``R = [[M, B], [-C, D]]`` has ``rank R = n + rank(D + C M^{-1} B)`` (Schur complement), and the
complex rank of ``R = R_r + j R_i`` is half the rank of the real matrix
``[[R_r, -R_i], [R_i, R_r]]`` (:func:`complex_rank`).
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
from ...errors import OptionError
from .. import exact

__all__ = ["complex_rank", "block_rank", "check_rank_basis", "check_side_basis",
           "check_dual_basis", "BLOCKS"]

#: The blocks whose bases can be checked: "P12" (rows: performance outputs, columns:
#: controls) and "P21" (rows: measurements, columns: disturbances).
BLOCKS = ("P12", "P21")


def complex_rank(re: np.ndarray, im: np.ndarray) -> int:
    """Exact rank over the complex numbers of ``re + j im`` (float entries taken exactly)."""
    re, im = np.asarray(re, dtype=float), np.asarray(im, dtype=float)
    r, c = re.shape
    if r == 0 or c == 0:
        return 0
    big = np.block([[re, -im], [im, re]])
    rank = exact.fmpq_matrix(big).rank()
    return rank // 2


def _pencil(plant: Mapping[str, np.ndarray], omega: float, B: np.ndarray, C: np.ndarray,
            D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real and imaginary parts of ``[[j omega I - A, B], [-C, D]]``."""
    A = np.asarray(plant["A"], dtype=float)
    n = A.shape[0]
    re = np.block([[-A, B], [-C, D]])
    im = np.zeros_like(re)
    im[:n, :n] = omega * np.eye(n)
    return re, im


def block_rank(plant: Mapping[str, np.ndarray], omega: float, block: str,
               rows: Sequence[int], cols: Sequence[int]) -> int | None:
    """Exact rank of ``P12[rows, cols]`` or ``P21[rows, cols]`` at ``j omega``.

    ``omega`` must be finite and ``>= 0``. None when ``j omega I - A`` is singular (a pole on
    the imaginary axis exactly at ``omega``: the block is not finite there).
    """
    if block not in BLOCKS:
        raise OptionError(f"block_rank: block must be one of {list(BLOCKS)}, found {block!r}")
    if not (math.isfinite(omega) and omega >= 0):
        raise OptionError(f"block_rank: expected a finite frequency >= 0, found {omega!r}")
    rows, cols = list(rows), list(cols)
    A = np.asarray(plant["A"], dtype=float)
    n = A.shape[0]
    if block == "P12":
        B, C, D = plant["B2"][:, cols], plant["C1"][rows], plant["D12"][np.ix_(rows, cols)]
    else:
        B, C, D = plant["B1"][:, cols], plant["C2"][rows], plant["D21"][np.ix_(rows, cols)]
    B, C, D = (np.asarray(m, dtype=float).reshape(s) for m, s in
               ((B, (n, len(cols))), (C, (len(rows), n)), (D, (len(rows), len(cols)))))
    if n:
        re, im = _pencil(plant, omega, np.zeros((n, 0)), np.zeros((0, n)), np.zeros((0, 0)))
        if complex_rank(re, im) < n:
            return None
    if not rows or not cols:
        return 0
    re, im = _pencil(plant, omega, B, C, D)
    return complex_rank(re, im) - n


def check_rank_basis(plant: Mapping[str, np.ndarray], omega: float, block: str,
                     rows: Sequence[int], cols: Sequence[int], basis: Sequence[int]
                     ) -> str | None:
    """None when ``basis`` spans the block exactly (module docstring); else what is wrong.

    For "P12", ``basis`` is a subset of the columns ``cols`` (controls) and the claim is
    ``range P12[rows, cols] = range P12[rows, basis]`` with independent basis columns; for
    "P21", a subset of the rows ``rows`` (measurements) and the claim is the same for the row
    spaces of ``P21[rows, cols]`` and ``P21[basis, cols]``.
    """
    basis = list(basis)
    within = list(cols) if block == "P12" else list(rows)
    if len(set(basis)) != len(basis) or not set(basis) <= set(within):
        return f"the {block} basis {basis} is not a set of distinct indices among {within}"
    full = block_rank(plant, omega, block, rows, cols)
    if full is None:
        return f"j*{omega!r} I - A is singular (a pole on the imaginary axis at this frequency)"
    if block == "P12":
        sub = block_rank(plant, omega, block, rows, basis)
    else:
        sub = block_rank(plant, omega, block, basis, cols)
    if sub != len(basis) or full != len(basis):
        return (f"{block} has rank {full} at this frequency and its basis {basis} rank {sub}: "
                f"expected both equal to the basis size {len(basis)}")
    return None



def check_side_basis(plant: Mapping[str, np.ndarray], omega: float, side: str,
                     z: Sequence[int], w: Sequence[int], u_kept: Sequence[int],
                     y_kept: Sequence[int], basis: Sequence[int]) -> str | None:
    """:func:`check_rank_basis` for a Parrott proof of the channel ``(z, w)``: side "left"
    checks that the controls ``basis`` (plant indices, among the point's kept controls
    ``u_kept``) span ``P12[z, u_kept]``, side "right" that the measurements ``basis`` (among
    ``y_kept``) span the rows of ``P21[y_kept, w]``. Only at a finite frequency."""
    if not (math.isfinite(omega) and omega >= 0):
        return f"a basis of a block is proven only at a finite frequency, found {omega!r}"
    if side == "left":
        return check_rank_basis(plant, omega, "P12", z, u_kept, basis)
    if side == "right":
        return check_rank_basis(plant, omega, "P21", y_kept, w, basis)
    return f"a basis goes with side 'left' or 'right', found {side!r}"


def check_dual_basis(plant: Mapping[str, np.ndarray], omega: float,
                     channels: Sequence[tuple[Sequence[int], Sequence[int]]],
                     u_kept: Sequence[int], y_kept: Sequence[int],
                     u_basis: Sequence[int] | None, y_basis: Sequence[int] | None
                     ) -> str | None:
    """:func:`check_rank_basis` for a dual proof over ``channels`` (``(z, w)`` index lists):
    the controls ``u_basis`` span the columns of ``P12[Z, u_kept]`` and the measurements
    ``y_basis`` the rows of ``P21[y_kept, W]``, ``Z`` and ``W`` being all the channels' outputs
    and disturbances (then ``P12[z_j, :] Q P21[:, w_j] = P12[z_j, b] Q' P21[b', w_j]`` with one
    ``Q'`` for every channel). None (for a basis) keeps the whole block unchecked."""
    if not (math.isfinite(omega) and omega >= 0):
        return f"a basis of a block is proven only at a finite frequency, found {omega!r}"
    Z = sorted({i for z, _ in channels for i in z})
    W = sorted({i for _, w in channels for i in w})
    if u_basis is not None:
        problem = check_rank_basis(plant, omega, "P12", Z, u_kept, u_basis)
        if problem:
            return problem
    if y_basis is not None:
        return check_rank_basis(plant, omega, "P21", y_kept, W, y_basis)
    return None

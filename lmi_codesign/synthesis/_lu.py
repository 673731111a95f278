"""LU factorization and solves for the optimizer's inner loop (a private module).

The same LAPACK calls as :func:`scipy.linalg.lu_factor` and :func:`scipy.linalg.lu_solve`
(``?getrf``, ``?getrs`` of scipy's LAPACK, so the results are the same to the bit), without
their per-call wrapping (batch dispatch, array-API conversion), which costs about ten times the
factorization of the small matrices the peak gradients and the frequency derivatives solve with
(``j w I - A`` of a closed loop: ``n`` of a few states, thousands of calls per tuning run).
Non-finite input raises :class:`ValueError` as scipy's ``check_finite`` does, and an exactly
singular factor warns with :class:`scipy.linalg.LinAlgWarning` as scipy does.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.linalg import LinAlgWarning, get_lapack_funcs

__all__ = ["lu_factor", "lu_solve"]

#: ``?getrf`` / ``?getrs`` by the dtype of their arguments (looked up once per dtype).
_FUNCS: dict[tuple[str, str], object] = {}


def _lapack(name: str, *arrays: np.ndarray):
    key = (name, "".join(a.dtype.char for a in arrays))
    f = _FUNCS.get(key)
    if f is None:
        f, = get_lapack_funcs((name,), arrays)
        _FUNCS[key] = f
    return f


def _finite(a) -> np.ndarray:
    a = np.asarray(a)
    if a.dtype.char in "fdFD" and not np.isfinite(a).all():
        raise ValueError("array must not contain infs or NaNs")
    return a


def lu_factor(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(lu, piv)`` of a square matrix: :func:`scipy.linalg.lu_factor` (``a`` not
    overwritten)."""
    a1 = _finite(a)
    if a1.size == 0 or a1.dtype.char not in "fdFD":
        import scipy.linalg as sla      # the general path for the cases the loop never sees
        return sla.lu_factor(a1)
    lu, piv, info = _lapack("getrf", a1)(a1, overwrite_a=False)
    if info < 0:
        raise ValueError(f"illegal value in {-info}th argument of internal getrf (lu_factor)")
    if info > 0:
        warnings.warn(f"Diagonal number {info} is exactly zero. Singular matrix.",
                      LinAlgWarning, stacklevel=2)
    return lu, piv


def lu_solve(lu_and_piv: tuple[np.ndarray, np.ndarray], b: np.ndarray,
             trans: int = 0) -> np.ndarray:
    """The solution of ``a x = b`` (``trans = 1``: ``a^T x = b``, ``2``: ``a^H x = b``) from
    :func:`lu_factor`: :func:`scipy.linalg.lu_solve` (``b`` not overwritten)."""
    lu, piv = lu_and_piv
    b1 = _finite(b)
    if b1.size == 0 or b1.dtype.char not in "fdFD" or lu.shape[0] != b1.shape[0]:
        import scipy.linalg as sla
        return sla.lu_solve((lu, piv), b1, trans=trans)
    x, info = _lapack("getrs", lu, b1)(lu, piv, b1, trans=trans, overwrite_b=False)
    if info != 0:
        raise ValueError(f"illegal value in {-info}th argument of internal gesv|posv")
    return x

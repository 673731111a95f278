"""A warm-started H-infinity norm for the optimizer's inner loop.

The same two-step level-set algorithm as :func:`lmi_codesign.norms.hinf_norm` (Bruinsma &
Steinbuch, Systems & Control Letters 14(4), 1990), arranged for many calls on slowly changing
closed loops: the peak frequencies of the previous iterate seed the lower bound, every batch of
trial frequencies is evaluated with one stacked solve, and the final peak is polished by a short
zoom. It returns the same fields as :class:`lmi_codesign.norms.HinfNorm` (a subset). The value
is a floating-point estimate (always an evaluated singular value, so never above the true norm
by more than rounding); the tests compare it with :func:`lmi_codesign.norms.hinf_norm`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from ..norms import D_MARGIN, _imag_frequencies, _start_frequencies
from ._freq import refine_peak, responses, sigma_max_batch

__all__ = ["FastNorm", "hinf_fast"]


@dataclass(frozen=True, eq=False)
class FastNorm:
    """Value, peak frequency, singular vectors and stability of :func:`hinf_fast`."""

    value: float
    peak_frequency: float
    u: np.ndarray
    v: np.ndarray
    stable: bool
    spectral_abscissa: float
    iterations: int


def hinf_fast(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, *,
              rtol: float = 1e-9, warm: Sequence[float] = (), max_iter: int = 60,
              polish: bool = True) -> FastNorm:
    """H-infinity norm of ``(A, B, C, D)`` with warm-start frequencies ``warm``; ``polish``
    refines the peak frequency by a local maximization (for accurate gradients)."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    empty = np.zeros(0, complex)
    if n:
        poles = np.linalg.eigvals(A)
        alpha = float(np.max(poles.real))
        if not alpha < 0:
            return FastNorm(np.inf, np.nan, empty, empty, False, alpha, 0)
    else:
        poles, alpha = np.zeros(0, complex), -np.inf
    if m == 0 or p == 0:
        return FastNorm(0.0, 0.0, np.zeros(p, complex), np.zeros(m, complex), True, alpha, 0)
    if n:
        _, (scale, _) = sla.matrix_balance(A, permute=False, separate=True)
        A = A * scale[None, :] / scale[:, None]
        B = B / scale[:, None]
        C = C * scale[None, :]
    cands = np.array([np.inf] + [float(w) for w in warm if np.isfinite(w) and w >= 0]
                     + (_start_frequencies(poles) if n else []))
    vals = _smax(A, B, C, D, cands)
    dnorm = float(vals[0])                       # cands[0] = inf: sigma_max(D)
    k = int(np.argmax(vals))
    best, best_w = float(vals[k]), float(cands[k])
    it = 0
    while n and it < max_iter and best > 0:
        it += 1
        freqs = _imag_frequencies(A, B, C, D, max((1.0 + 2.0 * rtol) * best,
                                                  (1.0 + D_MARGIN) * dnorm))
        if freqs.size == 0:
            break
        trial = list(freqs)
        if freqs.size > 1:
            trial += list(0.5 * (freqs[:-1] + freqs[1:]))
            trial += list(np.sqrt(freqs[:-1] * freqs[1:]))
        trial = np.array(trial)
        tv = _smax(A, B, C, D, trial)
        k = int(np.argmax(tv))
        if tv[k] > best * (1 + rtol):
            best, best_w = float(tv[k]), float(trial[k])
        else:
            if tv[k] > best:
                best, best_w = float(tv[k]), float(trial[k])
            break
    if n and polish and np.isfinite(best_w) and best_w > 0:
        w2, s2 = refine_peak(A, B, C, D, best_w * (1 - 1e-3), best_w, best_w * (1 + 1e-3),
                             s_mid=best, xtol=1e-9)
        if s2 > best:
            best, best_w = s2, w2
    G = responses(A, B, C, D, np.array([best_w]))[0]
    U, s, Vh = np.linalg.svd(G)
    return FastNorm(float(max(best, s[0])), best_w, U[:, 0], Vh[0].conj(), True, alpha, it)


def _smax(A, B, C, D, ws: np.ndarray) -> np.ndarray:
    return sigma_max_batch(A, B, C, D, ws)


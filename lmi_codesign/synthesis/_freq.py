"""Batched frequency responses and local peak search for the optimizer's inner loop.

Small dense linear algebra only: one stacked ``numpy.linalg.solve`` and one stacked SVD per batch
of frequencies. The values are floating-point estimates used to build the optimizer's model;
nothing here is a bound (certification is done by :mod:`lmi_codesign.certify`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["responses", "sigma_max_batch", "refine_peak", "local_peaks"]


def responses(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
              omegas: np.ndarray) -> np.ndarray:
    """``G(j w) = C (j w I - A)^{-1} B + D`` for every ``w`` (shape ``(N, p, m)``).

    Infinite frequencies give ``D``.
    """
    omegas = np.asarray(omegas, dtype=float).reshape(-1)
    N, n = omegas.size, A.shape[0]
    out = np.broadcast_to(D.astype(complex), (N,) + D.shape).copy()
    fin = np.isfinite(omegas)
    if n == 0 or not np.any(fin):
        return out
    w = omegas[fin]
    M = (1j * w)[:, None, None] * np.eye(n)[None] - A[None]
    X = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (w.size,) + B.shape))
    out[fin] += C[None] @ X
    return out


def sigma_max_batch(A, B, C, D, omegas) -> np.ndarray:
    """Largest singular value of ``G(j w)`` for every ``w`` (via the smaller Gram matrix)."""
    G = responses(A, B, C, D, omegas)
    if G.shape[1] == 0 or G.shape[2] == 0:
        return np.zeros(G.shape[0])
    Gh = np.conj(np.swapaxes(G, 1, 2))
    gram = Gh @ G if G.shape[2] <= G.shape[1] else G @ Gh
    return np.sqrt(np.maximum(np.linalg.eigvalsh(gram)[:, -1], 0.0))


def refine_peak(A, B, C, D, lo: float, mid: float, hi: float, *, s_mid: float | None = None,
                max_iter: int = 30, xtol: float = 1e-10) -> tuple[float, float]:
    """Maximize ``sigma_max`` on the bracket ``lo < mid < hi`` (``sigma(mid)`` the largest of the
    three) by successive parabolic interpolation with golden-section safeguards, on
    ``log(omega)`` (on ``omega`` when ``lo = 0``). Returns ``(frequency, value)`` of the best
    point evaluated (a true value of the response, never an overestimate)."""
    use_log = lo > 0
    fwd = np.log if use_log else (lambda w: w)
    inv = np.exp if use_log else (lambda x: x)
    x0, x1, x2 = fwd(lo), fwd(mid), fwd(hi)
    s0, s2 = sigma_max_batch(A, B, C, D, np.array([lo, hi]))
    s1 = float(sigma_max_batch(A, B, C, D, np.array([mid]))[0]) if s_mid is None else s_mid
    if s0 > s1 or s2 > s1:                       # not a bracket: return the best end
        return (lo, float(s0)) if s0 >= s2 else (hi, float(s2))
    golden = 0.3819660112501051
    for _ in range(max_iter):
        if x2 - x0 <= xtol * max(1.0, abs(x1)):
            break
        num = (x1 - x0) ** 2 * (s1 - s2) - (x1 - x2) ** 2 * (s1 - s0)
        den = (x1 - x0) * (s1 - s2) - (x1 - x2) * (s1 - s0)
        xv = x1 - 0.5 * num / den if den != 0 else np.nan
        if not (x0 < xv < x2) or abs(xv - x1) < 1e-3 * xtol * max(1.0, abs(x1)):
            # golden step into the larger part of the bracket
            xv = x1 + golden * (x2 - x1) if x2 - x1 > x1 - x0 else x1 - golden * (x1 - x0)
        sv = float(sigma_max_batch(A, B, C, D, np.array([inv(xv)]))[0])
        if sv >= s1:
            if xv > x1:
                x0, s0 = x1, s1
            else:
                x2, s2 = x1, s1
            x1, s1 = xv, sv
        else:
            if xv > x1:
                x2, s2 = xv, sv
            else:
                x0, s0 = xv, sv
    return float(inv(x1)), float(s1)


def local_peaks(A, B, C, D, edges: list[float], level: float, grid: int = 32
                ) -> list[tuple[float, float]]:
    """Local maxima of ``sigma_max`` above ``level`` on the intervals between ``edges``.

    Each interval is sampled on a logarithmic grid (``0`` included for the first one) and every
    local maximum of the samples above ``level`` is refined with :func:`refine_peak` (a sample
    at ``0`` is a stationary point by symmetry and kept as it is).
    """
    out: list[tuple[float, float]] = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        if not hi > lo:
            continue
        ws = np.geomspace(lo, hi, grid) if lo > 0 else np.concatenate(
            [[0.0], np.geomspace(hi * 1e-5, hi, grid - 1)])
        s = sigma_max_batch(A, B, C, D, ws)
        if s.max() <= level:
            continue
        for i in range(ws.size):
            left = s[i - 1] if i > 0 else -np.inf
            right = s[i + 1] if i + 1 < ws.size else -np.inf
            if not (s[i] > level and s[i] >= left and s[i] >= right):
                continue
            if i == 0 and ws[0] == 0.0:
                out.append((0.0, float(s[0])))
                continue
            if i == 0 or i + 1 == ws.size:
                # rising towards an edge: the edge is a spurious crossing (candidates are
                # accepted generously) and the peak lies in the neighbouring interval
                continue
            out.append(refine_peak(A, B, C, D, float(ws[i - 1]), float(ws[i]),
                                   float(ws[i + 1]), s_mid=float(s[i])))
    return out

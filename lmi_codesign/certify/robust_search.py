"""Floating-point choices of the robust covering: re-centred loops, D-scalings, levels.

:mod:`lmi_codesign.certify.robust` covers a parameter interval with pieces and proves a bound
on each; everything in this module only *chooses* candidates in floating point -- the loop
re-centred at a piece's centre (:func:`recentred_float`), a diagonal D-scaling that makes the
parameter loop small on a frequency grid (:func:`best_scaling`), the level ``gamma`` at which
the scaled loop's norm is below 1 (:func:`level_for`) and the sampled nominal norms
(:class:`NominalNorms`). Soundness never rests on them: each piece is proven in exact/ball
arithmetic on the exact scaled system of :func:`lmi_codesign.certify.robust_exact.scaled_system`.
"""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.optimize as sopt

from ..norms import hinf_norm
from ..systems import System

__all__ = ["recentred_float", "scaled_float", "closed_float", "frequencies", "grid_gamma",
           "best_scaling", "norm_at", "level_for", "closed_scaled_response", "NominalNorms"]


def recentred_float(M: tuple[np.ndarray, ...], k: int, c: float):
    """The closed loop ``M = (A, B, C, D)`` (first ``k`` inputs/outputs: the parameter channel)
    with ``delta = c + delta_hat`` closed at ``c``: the nine blocks ``(A_c, B_hat, B_w, C_d,
    D_dd, D_dw, C_z, D_zh, D_zw)`` of the loop in ``delta_hat`` (float counterpart of
    :func:`lmi_codesign.certify.robust_exact.scaled_system`, used to choose candidates)."""
    A, B, C, D = M
    Bd, Bw, Cd, Cz = B[:, :k], B[:, k:], C[:k], C[k:]
    Ddd, Ddw, Dzd, Dzw = D[:k, :k], D[:k, k:], D[k:, :k], D[k:, k:]
    E = np.linalg.inv(np.eye(k) - c * Ddd)
    BdE, DzdE = Bd @ E, Dzd @ E
    return (A + c * BdE @ Cd, BdE, Bw + c * BdE @ Ddw, E @ Cd, E @ Ddd, E @ Ddw,
            Cz + c * DzdE @ Cd, DzdE, Dzw + c * DzdE @ Ddw)


def scaled_float(parts, r: float, t: np.ndarray, gamma: float) -> System:
    """The re-centred loop ``parts`` of a piece of half-width ``r``, D-scaled by ``t`` and with
    the performance channel divided by ``gamma`` (its norm < 1 proves the piece)."""
    Ac, Bh, Bw, Cd, Ddd, Ddw, Cz, Dzh, Dzw = parts
    ti = 1.0 / t
    Bs = np.hstack([Bh * ti[None, :], Bw / gamma])
    Cs = np.vstack([r * t[:, None] * Cd, Cz])
    Ds = np.block([[r * t[:, None] * Ddd * ti[None, :], r * t[:, None] * Ddw / gamma],
                   [Dzh * ti[None, :], Dzw / gamma]])
    return System(Ac, Bs, Cs, Ds)


def closed_float(parts) -> System:
    """The performance channel ``w -> z`` of the re-centred loop at ``delta_hat = 0``."""
    Ac, _, Bw, _, _, _, Cz, _, Dzw = parts
    return System(Ac, Bw, Cz, Dzw)


def frequencies(A: np.ndarray, count: int) -> np.ndarray:
    """``count`` log-spaced frequencies around the poles of ``A``, plus the pole frequencies."""
    p = np.linalg.eigvals(A)
    mags = np.abs(p[np.abs(p) > 0])
    lo = max(float(mags.min()) / 10.0 if mags.size else 1e-3, 1e-6)
    hi = float(mags.max()) * 10.0 if mags.size else 1e3
    base = np.logspace(np.log10(lo), np.log10(hi), count)
    res = np.abs(p.imag[p.imag > 0])
    return np.unique(np.concatenate([base, res, np.abs(p)]))


def grid_gamma(H: np.ndarray, k: int, r: float, t: np.ndarray) -> float:
    """Smallest gamma with ``sigma_max`` of the scaled response ``<= 1`` on the grid."""
    X = np.concatenate([r * t[None, :, None] * H[:, :k, :k] / t[None, None, :],
                        H[:, k:, :k] / t[None, None, :]], axis=1)
    Y = np.concatenate([r * t[None, :, None] * H[:, :k, k:], H[:, k:, k:]], axis=1)
    Q = np.eye(X.shape[1])[None] - X @ np.conj(np.transpose(X, (0, 2, 1)))
    try:
        L = np.linalg.cholesky(Q)
    except np.linalg.LinAlgError:
        return math.inf
    Z = np.linalg.solve(L, Y)
    return float(np.max(np.linalg.svd(Z, compute_uv=False)[:, 0]))


def best_scaling(H: np.ndarray, k: int, r: float, t0: np.ndarray | None = None
                  ) -> tuple[np.ndarray, float]:
    """Diagonal D-scaling minimizing the grid bound (Nelder-Mead in ``log t``).

    Without a start ``t0``, a scan over common scales ``t = s (1, ..., 1)`` (``s`` from 1e-8
    to 1e8) picks the start; infeasible scalings (parameter loop not small on the grid) are
    ranked by their loop gain so that the search moves towards feasibility.
    """
    def f(logt):
        return grid_gamma(H, k, r, np.exp(logt))

    if t0 is None:
        scan = [(f(np.full(k, x)), np.full(k, x)) for x in np.linspace(-18.4, 18.4, 33)]
        v0, x0 = min(scan, key=lambda c: c[0])
    else:
        x0 = np.log(np.asarray(t0, float))
        v0 = f(x0)
    if not math.isfinite(v0):
        return np.exp(x0), math.inf
    res = sopt.minimize(f, x0, method="Nelder-Mead",
                        options={"maxfev": (120 if t0 is None else 40) * k, "xatol": 1e-3,
                                 "fatol": 1e-7})
    x = np.asarray(res.x, float) if res.fun < v0 else x0
    # short binary fractions: the scaling is stored and re-used exactly
    t = np.array([float(np.float32(v)) for v in np.exp(x)])
    return t, grid_gamma(H, k, r, t)


def norm_at(parts, r, t, gamma) -> float:
    """Floating-point norm of :func:`scaled_float` (the level search's test)."""
    return float(hinf_norm(scaled_float(parts, r, t, gamma), rtol=1e-9).value)


def level_for(parts, r: float, t: np.ndarray, g0: float, target: float = 1.0 - 1e-6,
               rtol: float = 1e-4, max_iter: int = 40, deadline: float | None = None
               ) -> float | None:
    """Smallest gamma (bisection) with ``||scaled(gamma)||_inf <= target`` (float); None when
    ``deadline`` (``time.monotonic``) passed first."""
    def late() -> bool:
        return deadline is not None and time.monotonic() > deadline

    lo, hi = g0, g0 * (1.0 + 2e-4)
    for _ in range(40):
        if late():
            return None
        if norm_at(parts, r, t, hi) <= target:
            break
        lo, hi = hi, hi * 1.5
    else:
        return math.inf
    if lo == g0 and hi <= g0 * (1.0 + 2e-4):
        return hi   # the grid level (a lower estimate) works up to 2e-4
    for _ in range(max_iter):
        if hi / lo - 1.0 < rtol or late():
            break
        mid = math.sqrt(lo * hi)
        if norm_at(parts, r, t, mid) <= target:
            hi = mid
        else:
            lo = mid
    return hi


def closed_scaled_response(parts, count: int) -> np.ndarray:
    """Frequency response of the re-centred loop (inputs w_hat, w; outputs z_delta, z)."""
    Ac, Bh, Bw, Cd, Ddd, Ddw, Cz, Dzh, Dzw = parts
    sys = System(Ac, np.hstack([Bh, Bw]), np.vstack([Cd, Cz]),
                 np.block([[Ddd, Ddw], [Dzh, Dzw]]))
    if sys.n_states == 0:
        return sys.D.astype(complex)[None]
    return sys.freqresp(frequencies(Ac, count))


class NominalNorms:
    """Floating-point norm of the closed loop at one parameter value, cached by value.

    ``samples[delta] = (norm, peak frequency, right singular vector)``; ``norm`` is ``inf``
    for an unstable loop. The cache serves the splitting rule, the binding level and the
    choice of the proven lower-bound sample.
    """

    def __init__(self, Mf: tuple[np.ndarray, ...], k: int) -> None:
        self.Mf, self.k = Mf, k
        self.samples: dict[float, tuple[float, float, np.ndarray]] = {}

    def __call__(self, delta: float) -> float:
        delta = float(delta)
        if delta not in self.samples:
            h = hinf_norm(closed_float(recentred_float(self.Mf, self.k, delta)), rtol=1e-9)
            self.samples[delta] = (float(h.value) if h.stable else math.inf,
                                   float(h.peak_frequency), np.asarray(h.v))
        return self.samples[delta][0]

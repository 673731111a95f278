"""Constant D-scaling pieces of the robust covering (the first method; floating point).

On a piece ``[c - r, c + r]`` a diagonal D-scaling ``T`` and a level ``gamma`` are chosen
(frequency-grid search for ``T``, bisection on ``gamma`` with :func:`lmi_codesign.norms.hinf_norm`)
so that the scaled, re-centred loop of :func:`.robust.exact.scaled_system` has norm ``< 1``;
that exact rational system is then certified with :func:`.certify.bounds.certify_exact`. The test
covers complex and time-varying parameters too, so for a real mass next to a lightly damped
mode its pieces are narrow (docs' robust page); the D-G multipliers of
:mod:`.multiplier` replace it by default.
"""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.optimize as sopt

from ...norms import hinf_norm
from ...systems import System
from ...tolerances import NO_POLE_GRID_HI, NO_POLE_GRID_LO
from .. import exact
from . import exact as rx
from ..bounds import CertifyOptions, certify_exact
from .result import RobustPiece
from ..tolerances import (GRID_FREQUENCY_FLOOR, GRID_LEVEL_SLACK, LEVEL_MARGIN, LEVEL_RTOL,
                          PIECE_BUMPS, PIECE_CERTIFY_RTOL, POINT_BUMPS, POINT_LEVEL_RTOL_FLOOR,
                          SCALING_FATOL, SCALING_XATOL, SEARCH_NORM_RTOL)

__all__ = ["certify_dscaled_piece", "recentred_float", "closed_float", "frequencies",
           "best_scaling", "closed_scaled_response"]


def recentred_float(M: tuple[np.ndarray, ...], k: int, c: float):
    A, B, C, D = M
    Bd, Bw, Cd, Cz = B[:, :k], B[:, k:], C[:k], C[k:]
    Ddd, Ddw, Dzd, Dzw = D[:k, :k], D[:k, k:], D[k:, :k], D[k:, k:]
    E = np.linalg.inv(np.eye(k) - c * Ddd)
    BdE, DzdE = Bd @ E, Dzd @ E
    return (A + c * BdE @ Cd, BdE, Bw + c * BdE @ Ddw, E @ Cd, E @ Ddd, E @ Ddw,
            Cz + c * DzdE @ Cd, DzdE, Dzw + c * DzdE @ Ddw)


def _scaled_float(parts, r: float, t: np.ndarray, gamma: float) -> System:
    Ac, Bh, Bw, Cd, Ddd, Ddw, Cz, Dzh, Dzw = parts
    ti = 1.0 / t
    Bs = np.hstack([Bh * ti[None, :], Bw / gamma])
    Cs = np.vstack([r * t[:, None] * Cd, Cz])
    Ds = np.block([[r * t[:, None] * Ddd * ti[None, :], r * t[:, None] * Ddw / gamma],
                   [Dzh * ti[None, :], Dzw / gamma]])
    return System(Ac, Bs, Cs, Ds)


def closed_float(parts) -> System:
    Ac, _, Bw, _, _, _, Cz, _, Dzw = parts
    return System(Ac, Bw, Cz, Dzw)


def frequencies(A: np.ndarray, count: int) -> np.ndarray:
    p = np.linalg.eigvals(A)
    mags = np.abs(p[np.abs(p) > 0])
    lo = max(float(mags.min()) / 10.0 if mags.size else NO_POLE_GRID_LO, GRID_FREQUENCY_FLOOR)
    hi = float(mags.max()) * 10.0 if mags.size else NO_POLE_GRID_HI
    base = np.logspace(np.log10(lo), np.log10(hi), count)
    res = np.abs(p.imag[p.imag > 0])
    return np.unique(np.concatenate([base, res, np.abs(p)]))


def _grid_gamma(H: np.ndarray, k: int, r: float, t: np.ndarray) -> float:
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
        return _grid_gamma(H, k, r, np.exp(logt))

    if t0 is None:
        scan = [(f(np.full(k, x)), np.full(k, x)) for x in np.linspace(-18.4, 18.4, 33)]
        v0, x0 = min(scan, key=lambda c: c[0])
    else:
        x0 = np.log(np.asarray(t0, float))
        v0 = f(x0)
    if not math.isfinite(v0):
        return np.exp(x0), math.inf
    res = sopt.minimize(f, x0, method="Nelder-Mead",
                        options={"maxfev": (120 if t0 is None else 40) * k, "xatol": SCALING_XATOL,
                                 "fatol": SCALING_FATOL})
    x = np.asarray(res.x, float) if res.fun < v0 else x0
    # short binary fractions: the scaling is stored and re-used exactly
    t = np.array([float(np.float32(v)) for v in np.exp(x)])
    return t, _grid_gamma(H, k, r, t)


def _norm_at(parts, r, t, gamma) -> float:
    return float(hinf_norm(_scaled_float(parts, r, t, gamma), rtol=SEARCH_NORM_RTOL).value)


def _level_for(parts, r: float, t: np.ndarray, g0: float, target: float = 1.0 - LEVEL_MARGIN,
               rtol: float = LEVEL_RTOL, max_iter: int = 40, deadline: float | None = None
               ) -> float:
    """Smallest gamma (bisection) with ``||scaled(gamma)||_inf <= target`` (float); the
    bisection stops with the level found so far once ``deadline`` (``time.monotonic``) has
    passed (the level is a candidate only: the proof decides)."""
    def late() -> bool:
        return deadline is not None and time.monotonic() > deadline

    lo, hi = g0, g0 * (1.0 + GRID_LEVEL_SLACK)
    for _ in range(40):
        if _norm_at(parts, r, t, hi) <= target:
            break
        if late():
            return math.inf
        lo, hi = hi, hi * 1.5
    else:
        return math.inf
    if lo == g0 and hi <= g0 * (1.0 + GRID_LEVEL_SLACK) and rtol >= LEVEL_RTOL:
        return hi   # the grid level (a lower estimate) works up to GRID_LEVEL_SLACK
    for _ in range(max_iter):
        if hi / lo - 1.0 < rtol or late():
            break
        mid = math.sqrt(lo * hi)
        if _norm_at(parts, r, t, mid) <= target:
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


def certify_dscaled_piece(M, k, a, b, parts, t, g_grid, opts, deadline) -> RobustPiece:
    """Level and proof of one piece (its centre loop is stable: the covering checked it)."""
    ts = time.monotonic()
    r = 0.5 * (b - a)

    def done(gamma, ok, reason, terms=(), est=math.nan, hint=None):
        return RobustPiece(a, b, tuple(float(x) for x in t), gamma, ok, reason, est,
                           tuple(terms), time.monotonic() - ts, hint)

    if deadline is not None and time.monotonic() > deadline:
        return done(None, False, "time limit reached before this piece")
    if not math.isfinite(g_grid):
        return done(None, False, "no D-scaling makes the parameter loop small on this piece "
                                 "(robust stability not shown)")
    # a single parameter value (r = 0) is the bounded-real lemma of one loop: as tight as an
    # ordinary certificate (the max-parameter search compares it with a pointwise bound)
    point = r == 0
    gamma = _level_for(parts, r, t, g_grid, rtol=max(opts.certify_rtol, POINT_LEVEL_RTOL_FLOOR)
                       if point else LEVEL_RTOL, deadline=deadline)
    if not math.isfinite(gamma):
        return done(None, False, "robust stability not shown (scaled norm stays >= 1)")
    # only "scaled norm <= 1" matters (gamma is set above), not the tightness of that bound
    copts = CertifyOptions(target_rtol=max(opts.certify_rtol, PIECE_CERTIFY_RTOL),
                           time_limit=None if deadline is None
                           else max(deadline - time.monotonic(), 1.0))
    last = "not attempted"
    for bump in (POINT_BUMPS if point else PIECE_BUMPS):
        g_try = float(np.nextafter(gamma * (1.0 + bump), math.inf))
        data = rx.scaled_system(M, k, a, b, t, g_try)
        approx = System(*(exact.fmpq_to_float(X) for X in data))
        bound = certify_exact(data, approx, copts)
        if bound.certified and bound.gamma_hi is not None and bound.gamma_hi <= 1.0:
            return done(g_try, True, f"proven (scaled norm <= {bound.gamma_hi:.9f})",
                        bound.P_terms, gamma, getattr(bound, "congruence", None))
        last = (bound.reason if not bound.certified else
                f"scaled norm bound {bound.gamma_hi:.9f} > 1")
        if deadline is not None and time.monotonic() > deadline:
            break
    return done(None, False, f"not proven: {last}", (), gamma)



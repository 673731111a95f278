"""The covering of a parameter interval by proven pieces, for one channel (floating point search).

Left to right (depth first), each piece ``[a, b]`` is proven with the D-G multiplier test of
:mod:`.multiplier` (orders tried in turn), or, where that fails or with
``method="d-scaling"``, with the constant D-scaling of :mod:`.dscale`. A piece is split
in two only when it cannot be proven (down to a width of ``(hi - lo) / max_pieces``), or when
its bound exceeds both the sampled nominal norms on it by more than ``split_tol`` and the level
that matters (the largest nominal norm over the channels of its group: performance or limits)
-- down to ``(hi - lo) / tight_pieces`` only. The
lower bound is an enclosure of ``||T(delta*, j w) v|| / ||v||`` at the sampled parameter value
with the largest norm. Nothing here is a proof until the piece's inequality is proven in ball
arithmetic (inside the piece certifiers).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Callable

import numpy as np

from ...errors import CertificationError
from ...norms import hinf_norm
from ...systems import System
from .. import exact
from . import exact as rx
from ..peaks import golden_section
from .dscale import (best_scaling, certify_dscaled_piece, closed_float,
                     closed_scaled_response, recentred_float)
from .multiplier import multiplier_candidate
from .result import LowerSample, RobustChannel, RobustOptions, RobustPiece
from ..tolerances import PEAK_FREQUENCY_RTOL, SEARCH_NORM_RTOL, WIDTH_SLACK

__all__ = ["Nominal", "robust_channel", "critical_frequency"]


class Nominal:
    """Floating-point norm of the closed loop at one parameter value, cached by value.

    ``samples[delta] = (norm, peak frequency, right singular vector)``; ``norm`` is ``inf``
    for an unstable loop. The cache serves the splitting rule, the binding level and the
    choice of the proven lower-bound sample.
    """

    def __init__(self, Mf: tuple[np.ndarray, ...], k: int) -> None:
        self.Mf, self.k = Mf, k
        self.samples: dict[float, tuple[float, float, np.ndarray]] = {}

    def refine(self, lo: float, hi: float, grid: int = 9, steps: int = 12) -> None:
        """Sample ``[lo, hi]`` on a grid, then golden-section steps around the largest norm.

        Only picks where the proven lower bound is evaluated (a sampled norm is no proof);
        ``grid + steps`` norm evaluations at most.
        """
        if hi <= lo:
            self(lo)
            return
        xs = np.linspace(lo, hi, grid)
        vals = [self(x) for x in xs]
        if not all(math.isfinite(v) for v in vals):
            return
        i = int(np.argmax(vals))
        a, b = xs[max(i - 1, 0)], xs[min(i + 1, grid - 1)]
        # linear in delta, and no result kept (unlike golden_refine and pole_peak): the cache
        # records every sample, and the covering picks the largest from it
        for _ in golden_section(self, a, b, steps):
            pass

    def __call__(self, delta: float) -> float:
        delta = float(delta)
        if delta not in self.samples:
            h = hinf_norm(closed_float(recentred_float(self.Mf, self.k, delta)),
                          rtol=SEARCH_NORM_RTOL)
            self.samples[delta] = (float(h.value) if h.stable else math.inf,
                                   float(h.peak_frequency), np.asarray(h.v))
        return self.samples[delta][0]


def critical_frequency(parts, k: int) -> float:
    """Peak frequency of the parameter loop ``||M_DD(j w)||`` at a piece centre (basis pole).

    Rounded to a float32 value (a short binary fraction for the exact basis); 1 rad/s when
    the loop has no states or no finite peak.
    """
    Ac, Bh, _, Cd, Ddd = parts[0], parts[1], parts[2], parts[3], parts[4]
    if Ac.shape[0] == 0:
        return 1.0
    h = hinf_norm(System(Ac, Bh, Cd, Ddd), rtol=PEAK_FREQUENCY_RTOL)
    w = float(h.peak_frequency)
    if not (math.isfinite(w) and w > 0):
        lam = np.abs(np.linalg.eigvals(Ac))
        w = float(np.median(lam[lam > 0])) if np.any(lam > 0) else 1.0
    return float(np.float32(w))


def _multiplier_piece(M, k, a, b, parts, opts: RobustOptions, deadline, ref, level
                      ) -> tuple[RobustPiece | None, str]:
    """The first proven D-G piece over the orders (None and the last reason if none)."""
    ts = time.monotonic()
    pole = critical_frequency(parts, k)
    reason = "no multiplier order tried"
    best = None
    for order in opts.orders:
        left = None if deadline is None else deadline - time.monotonic()
        if left is not None and left <= 0:
            return best, "time limit reached"
        cand = multiplier_candidate(M, k, a, b, (pole,) if order else (), order,
                                    max_cuts=opts.max_cuts, rel=opts.margin, time_limit=left)
        if not cand.ok:
            reason = f"order {order}: {cand.reason}"
            continue
        piece = RobustPiece(a, b, (), cand.gamma, True,
                            f"proven (D-G multiplier, order {order}, pole {pole:.6g} rad/s, "
                            f"{cand.cuts} cuts)", cand.gamma_grid, cand.P_terms,
                            time.monotonic() - ts, cand.congruence, "dg-multiplier",
                            cand.poles, order, cand.X, cand.Y_upper)
        if best is None or piece.gamma < best.gamma:
            best = piece
        if piece.gamma <= max((1.0 + opts.split_tol) * ref, level):
            break
    return best, reason


def _dscaled_piece(M, k, a, b, parts, opts, deadline, t_prev):
    r = 0.5 * (b - a)
    H = closed_scaled_response(parts, opts.grid)
    t, g = best_scaling(H, k, r, t_prev)
    if not math.isfinite(g) and t_prev is not None:
        t, g = best_scaling(H, k, r, None)
    return t, g


def robust_channel(name: str, M: tuple, Mf: tuple[np.ndarray, ...], k: int, lo: float,
                   hi: float, opts: RobustOptions, say: Callable[[str], None],
                   blocks: dict, level: float, nominal: Nominal,
                   target: float | None = None) -> RobustChannel:
    """Covering of ``[lo, hi]`` for one channel (module docstring).

    With a ``target`` (a level the channel must meet), a proven piece whose bound is above it
    is split for tightness too (down to ``1 / tight_pieces`` of the interval), however close
    its bound is to the sampled norms.
    """
    t0 = time.monotonic()
    deadline = None if opts.time_limit is None else t0 + opts.time_limit
    min_width = (hi - lo) / opts.max_pieces
    # the first method (D-scaling alone) keeps its rule: tightness down to max_pieces
    tight_width = min_width if opts.method == "d-scaling" else (hi - lo) / opts.tight_pieces
    stack = [(lo, hi)]
    pieces: list[RobustPiece] = []
    t_prev = None
    while stack:
        a, b = stack.pop(0)
        c = 0.5 * (a + b)
        can_split = 0.5 * (b - a) >= min_width * (1 - WIDTH_SLACK)
        can_tighten = can_split and 0.5 * (b - a) >= tight_width * (1 - WIDTH_SLACK)
        if deadline is not None and time.monotonic() > deadline:
            pieces.append(RobustPiece(a, b, (), None, False, "time limit reached"))
            continue
        parts = recentred_float(Mf, k, c)
        if parts[0].shape[0] and \
                float(np.max(np.linalg.eigvals(parts[0]).real, initial=-math.inf)) >= 0:
            if can_split:
                stack[:0] = [(a, c), (c, b)]
                continue
            pieces.append(RobustPiece(a, b, (), None, False, "closed loop unstable at the "
                                                              "piece centre"))
            continue
        ref = max(nominal(a), nominal(c), nominal(b))
        bar = max((1.0 + opts.split_tol) * ref, level)
        if target is not None:
            bar = min(bar, target)
        piece, why = None, ""
        if opts.method == "dg-multiplier" and b > a:
            # (a single parameter value needs no multiplier: the D-scaled test is then the
            # bounded-real lemma of the loop at that value, and tighter)
            piece, why = _multiplier_piece(M, k, a, b, parts, opts, deadline, ref, level)
            if piece is not None and piece.gamma > bar and can_tighten:
                stack[:0] = [(a, c), (c, b)]
                continue
        if piece is None:
            # the constant D-scaling: the method itself, or where no multiplier is proven
            # (a channel far below the binding level needs no tight bound)
            t, g = _dscaled_piece(M, k, a, b, parts, opts, deadline, t_prev)
            if can_split and not math.isfinite(g) or can_tighten and g > bar:
                stack[:0] = [(a, c), (c, b)]
                continue
            piece = certify_dscaled_piece(M, k, a, b, parts, t, g, opts, deadline)
            if not piece.certified and can_split and "time limit" not in piece.reason:
                stack[:0] = [(a, c), (c, b)]
                continue
            if piece.certified:
                t_prev = np.asarray(piece.scaling)
            elif why:
                piece = replace(piece, reason=f"{why}; D-scaling: {piece.reason}")
        pieces.append(piece)
        say(f"    {name}: delta in [{a:+.5f}, {b:+.5f}] -> gamma <= {piece.gamma} "
            f"({piece.reason})")
    return _channel_result(name, M, k, lo, hi, pieces, nominal, blocks, t0)


def _channel_result(name: str, M: tuple, k: int, lo: float, hi: float,
                    pieces: list[RobustPiece], nominal: Nominal, blocks: dict,
                    t0: float) -> RobustChannel:
    """The channel's result from its pieces: the proven bound, one proven lower bound at the
    sampled value with the largest norm, and the check that the two are ordered."""
    samples = []
    finite = [(v[0], d) for d, v in nominal.samples.items()
              if math.isfinite(v[0]) and np.any(v[2])]
    if finite:
        # one proven lower bound: at the sampled parameter value with the largest norm
        _, d = max(finite)
        val, w, v = nominal.samples[d]
        ball = exact.gain_lower_bound(*rx.closed_at(M, k, d), w, v)
        samples.append(LowerSample(d, exact.float_below(ball), w, v))
    ok = bool(pieces) and all(p.certified for p in pieces)
    g_hi = max(p.gamma for p in pieces) if ok else None
    g_lo = max((s.gamma_lo for s in samples), default=None)
    if g_lo is not None and g_hi is not None and g_lo > g_hi:
        raise CertificationError(f"robust certificate {name}: proven lower bound {g_lo} above "
                                 f"the proven upper bound {g_hi} (internal error)")
    bad = [p for p in pieces if not p.certified]
    reason = (f"certified on {len(pieces)} pieces" if ok else
              f"{len(bad)} of {len(pieces)} pieces not certified, first "
              f"[{bad[0].lo:+.5f}, {bad[0].hi:+.5f}]: {bad[0].reason}")
    return RobustChannel(name, lo, hi, tuple(pieces), tuple(samples), g_lo, g_hi, ok, reason,
                         time.monotonic() - t0, blocks, k)

"""Floating-point peak searches of the certifier (they only choose levels and witnesses).

:func:`lmi_codesign.certify.bounds.certify_exact` inflates a floating-point norm estimate
until a candidate ``P`` verifies. When no candidate verifies at some level, the estimate may
have missed a peak: :func:`higher_peak` asks the Hamiltonian test at that level for crossing
frequencies, :func:`pole_peak` maximizes ``sigma_max`` near the least damped poles (the
Hamiltonian test can miss a crossing of a stiff loop). A peak found restarts the search from
it; its lower bound is then proven in ball arithmetic like any other. Nothing here is a proof.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Iterator

import numpy as np

from ..norms import hamiltonian_crossings, sigma_max
from ..systems import System
from .tolerances import POLE_WINDOW_FLOOR, ZERO_GAIN_SCALE

__all__ = ["fallback_scale", "golden_section", "higher_peak", "pole_peak"]


def fallback_scale(sys: System) -> float:
    """A positive level for a system whose norm estimate is 0 (e.g. C = 0 and D = 0).

    When ``||B|| ||C|| + ||D||`` is 0 as well, the exact power of two
    :data:`~lmi_codesign.certify.tolerances.ZERO_GAIN_SCALE`.
    """
    scale = float(np.linalg.norm(sys.B) * np.linalg.norm(sys.C) + np.linalg.norm(sys.D))
    return scale if scale > 0 else ZERO_GAIN_SCALE


def golden_section(f: Callable[[float], Any], a: float, b: float, steps: int,
                   rank: Callable[[Any], float] | None = None
                   ) -> Iterator[tuple[float, Any, float, Any]]:
    """Golden-section search for a maximum of ``f`` on ``[a, b]``: the certifier's one copy.

    Yields the bracket's two interior points and their values ``(c, f(c), d, f(d))`` after the
    first two evaluations, then after each of the ``steps`` steps (one evaluation each); the
    callers keep what they need (the last bracket, the best point seen, or nothing when ``f``
    records its samples). ``rank`` maps a value to the number compared (default: the value).
    """
    key = (lambda y: y) if rank is None else rank
    g = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    yield c, fc, d, fd
    for _ in range(steps):
        if key(fc) >= key(fd):
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
        yield c, fc, d, fd


def higher_peak(sys: System, gamma: float):
    """A peak above ``gamma`` if the Hamiltonian test finds one (estimate, frequency, v)."""
    try:
        freqs = hamiltonian_crossings(sys, gamma)
    except (ValueError, np.linalg.LinAlgError):
        return None
    if freqs.size == 0:
        return None
    trial = list(freqs)
    if freqs.size > 1:
        trial += list(0.5 * (freqs[:-1] + freqs[1:]))
    best = None
    for w in trial:
        s, _u, v = sigma_max(sys, float(w))
        if best is None or s > best[0]:
            best = (s, float(w), v)
    return best


def pole_peak(sys: System, gamma: float, max_poles: int = 40, steps: int = 40,
               stop: Callable[[], bool] = lambda: False):
    """A peak above ``gamma`` near a lightly damped pole (estimate, frequency, v), or None.

    ``sigma_max`` is maximized (golden section in ``log w``) between ``|Im p|`` and ``|p|``
    (widened by the damping) for the ``max_poles`` least damped poles. Floating point only:
    a found peak restarts the search, whose lower bound is then proven as usual.
    """
    try:
        poles = np.linalg.eigvals(sys.A)
    except np.linalg.LinAlgError:
        return None
    poles = poles[np.isfinite(poles) & (poles.imag >= 0) & (np.abs(poles) > 0)]
    if poles.size == 0:
        return None
    zeta = -poles.real / np.abs(poles)
    best = None

    def sig(lw: float):
        return sigma_max(sys, float(math.exp(lw)))

    for p in poles[np.argsort(zeta)[:max_poles]]:
        if stop():
            break
        lo_w, hi_w = abs(p.imag), abs(p)
        lo_w = max(lo_w, hi_w * POLE_WINDOW_FLOOR) * (1.0 - min(0.5, 2.0 * float(-p.real / abs(p))))
        a, b = math.log(lo_w), math.log(hi_w * (1.0 + min(0.5, 2.0 * float(-p.real / abs(p)))))
        # the better point of the last bracket (not the best seen, as golden_refine of
        # limits.search keeps): one peak per pole, restarted from and proven afterwards
        for c, fc, d, fd in golden_section(sig, a, b, steps, rank=lambda s: s[0]):
            pass
        top, lw = (fc, c) if fc[0] >= fd[0] else (fd, d)
        if best is None or top[0] > best[0]:
            best = (top[0], float(math.exp(lw)), top[2])
    return best if best is not None and best[0] > gamma else None

"""The largest parameter value up to which a fixed controller provably meets a target.

For channel plants in LFR form in one parameter (e.g. the payload mass), a controller, a start
value ``v0`` and a target ``gamma*``, :func:`certified_max_parameter` finds the largest ``v*``
such that **one** robust certificate (:func:`.robust.certify_robust`) proves every listed
channel ``<= gamma*`` for every parameter value in ``[v0, v*]``. Since
``sup_{[v0, v]} ||T||`` grows with ``v``, the candidates are ordered: each candidate ``v`` is

* **proven** -- the robust certificate over ``[v0, v]`` holds with bound ``<= gamma*``;
* **refuted** -- at some sampled value in ``[v0, v]`` a proven lower bound (ball enclosure of
  ``||T(j w) u|| / ||u||``, :func:`.exact.gain_lower_bound`) exceeds ``gamma*``: no
  certificate can hold there;
* **failed** -- neither (the certificate's bound lies above ``gamma*`` but no sample proves
  the excess).

The search starts from the floating-point estimate (the last grid value whose sampled norms
stay below the target, and the next one), then bisects between the largest proven and the
smallest refuted-or-failed candidate for a fixed number of steps; the result reports this
bracket ``[v*_proven, v_bad]`` and keeps the certificate of ``v*_proven``. Budgets are in
candidates (``steps``), not seconds.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from ..errors import ChannelError, StructureError
from ..plants import Plant
from ..systems import System
from . import exact
from . import robust_exact as rx
from .robust import certify_robust, parameter_loops
from .robust_cover import Nominal
from .robust_result import RobustCertificate, RobustOptions
from .tolerances import MAX_PARAMETER_RTOL

__all__ = ["MaxParameterResult", "certified_max_parameter"]

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class MaxParameterResult:
    """Outcome of :func:`certified_max_parameter`.

    Attributes
    ----------
    parameter, unit : str
    start, limit, target : float
    value : float or None
        ``v*_proven``: the largest candidate proven (None when not even ``[start, start]``
        is proven).
    bad : float or None
        The smallest candidate refuted or failed (None when the whole range is proven).
    bad_status : str
        "refuted", "failed" or "" (no bad candidate).
    certificate : RobustCertificate or None
        The certificate of ``[start, value]``.
    steps : tuple of dict
        One per candidate: value, outcome, gamma_lo, gamma_hi, time_s.
    """

    parameter: str
    unit: str
    start: float
    limit: float
    target: float
    value: float | None
    bad: float | None
    bad_status: str
    certificate: RobustCertificate | None = field(repr=False, default=None)
    steps: tuple = ()
    time_s: float = 0.0
    cpu_s: float = 0.0

    @property
    def status(self) -> str:
        if self.value is None:
            return "none proven"
        return "whole range proven" if self.bad is None else "bracketed"

    def to_dict(self, certificate_path: str | None = None) -> dict:
        return {"parameter": self.parameter, "unit": self.unit, "start": self.start,
                "limit": self.limit, "target": self.target, "value": self.value,
                "bracket": [self.value, self.bad], "bad_status": self.bad_status,
                "status": self.status, "certificate": certificate_path,
                "gamma_hi": None if self.certificate is None else self.certificate.gamma_hi,
                "steps": list(self.steps), "time_s": self.time_s, "cpu_s": self.cpu_s}


def _selected(plants, channels: Sequence[str] | None, target: float, steps: int) -> list:
    """The checked arguments: the ``(name, plant)`` pairs held to the target."""
    if not (math.isfinite(target) and target > 0):
        raise StructureError(f"max parameter: expected a positive finite target, found "
                             f"{target!r}")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
        raise StructureError(f"max parameter: steps must be an integer >= 0, found {steps!r}")
    items = list(plants.items()) if isinstance(plants, Mapping) else list(plants)
    if channels is not None:
        missing = [c for c in channels if c not in dict(items)]
        if missing:
            raise ChannelError(f"max parameter: channels {missing} are not among the plants "
                               f"{[n for n, _ in items]}")
        items = [(n, p) for n, p in items if n in set(channels)]
    return items


class _Search:
    """The candidates tried so far: the largest proven, the smallest refuted or failed."""

    def __init__(self, items, controller: System, parameter: str, p, start: float,
                 target: float, loops, options: RobustOptions | None, name: str,
                 say: Callable[[str], None]) -> None:
        self.items, self.controller, self.parameter, self.p = items, controller, parameter, p
        self.start, self.target, self.options, self.name, self.say = (start, target, options,
                                                                       name, say)
        self.d0 = p.to_delta(start)
        self.samplers = [(Nominal(Mf, k), M, k) for _, M, Mf, k, _ in loops]
        self.record: list[dict] = []
        self.best_ok: tuple[float, RobustCertificate] | None = None
        self.bad: tuple[float, str] | None = None

    def refuted(self, v: float) -> tuple[bool, float]:
        """A proven lower bound above the target at a sampled value in [start, v]?"""
        best = 0.0
        for f, M, k in self.samplers:
            for d, (val, w, vec) in sorted(f.samples.items()):
                if self.d0 <= d <= self.p.to_delta(v) and math.isfinite(val) \
                        and val > self.target and np.any(vec):
                    ball = exact.gain_lower_bound(*rx.closed_at(M, k, d), w, vec)
                    lo = exact.float_below(ball)
                    best = max(best, lo)
                    if lo > self.target:
                        return True, lo
        return False, best

    def attempt(self, v: float) -> str:
        """Refute or certify ``[start, v]``; records and returns the outcome."""
        start, target, parameter = self.start, self.target, self.parameter
        ts = time.monotonic()
        f = self.p.to_delta(v)
        for fn, _, _ in self.samplers:
            fn(f)   # the candidate's end is sampled too
        gone, g_lo = self.refuted(v)
        if gone:
            outcome, g_hi = "refuted", None
        else:
            rc = certify_robust(self.items, self.controller, parameter, (start, v),
                                options=self.options,
                                name=self.name or f"max {parameter} at target {target}")
            g_hi = rc.gamma_hi
            g_lo = rc.gamma_lo
            if rc.certified and g_hi <= target:
                outcome = "proven"
                if self.best_ok is None or v > self.best_ok[0]:
                    self.best_ok = (v, rc)
            else:
                outcome = "refuted" if g_lo is not None and g_lo > target else "failed"
        if outcome != "proven" and (self.bad is None or v < self.bad[0]):
            self.bad = (v, outcome)
        self.record.append({"value": v, "outcome": outcome, "gamma_lo": g_lo, "gamma_hi": g_hi,
                            "time_s": time.monotonic() - ts})
        self.say(f"  max {parameter}: [{start:g}, {v:.6g}] {self.p.unit} -> {outcome} "
                 f"(gamma in [{g_lo}, {g_hi}], target {target:g})")
        return outcome

    def bisect(self, steps: int) -> None:
        """Bisection steps between the largest proven and the smallest bad candidate."""
        for _ in range(steps):
            if self.best_ok is None or self.bad is None:
                break
            lo_v, hi_v = self.best_ok[0], self.bad[0]
            if hi_v - lo_v <= MAX_PARAMETER_RTOL * max(1.0, abs(hi_v)):
                break
            self.attempt(0.5 * (lo_v + hi_v))


def certified_max_parameter(plants: Mapping[str, Plant] | Sequence[tuple[str, Plant]],
                            controller: System, parameter: str, start: float, target: float,
                            *, limit: float | None = None, channels: Sequence[str] | None = None,
                            steps: int = 6, grid: int = 21,
                            options: RobustOptions | None = None, name: str = "",
                            progress: Callable[[str], None] | None = None
                            ) -> MaxParameterResult:
    """Largest ``v*`` with all ``channels <= target`` on ``[start, v*]``, by one certificate.

    Parameters
    ----------
    plants, controller, parameter
        As for :func:`.robust.certify_robust`.
    start : float
        The lower end of every candidate interval (e.g. the nominal payload mass).
    target : float
        The level the channels must not exceed (> 0).
    limit : float, optional
        The largest candidate (default the parameter's declared upper value).
    channels : sequence of str, optional
        The channels held to the target (default all); the certificate covers only them.
    steps : int
        Bisection steps after the two estimated candidates [6].
    grid : int
        Parameter values of the floating-point estimate [21].
    options : RobustOptions, optional
    progress : callable, optional
        One line per candidate.
    """
    t0, c0 = time.monotonic(), time.process_time()
    say = progress or (lambda msg: log.info(msg))
    items = _selected(plants, channels, target, steps)
    par, _, loops, p = parameter_loops(items, controller, parameter)
    hi_lim = float(p.high if limit is None else limit)
    start = float(start)
    if not p.low <= start <= hi_lim <= p.high:
        raise ChannelError(f"max parameter: expected {p.low} <= start <= limit <= {p.high} "
                           f"{p.unit}, found start {start}, limit {hi_lim}")
    search = _Search(items, controller, parameter, p, start, target, loops, options, name, say)
    values = np.linspace(start, hi_lim, max(int(grid), 2))
    est = [max(f(p.to_delta(v)) for f, _, _ in search.samplers) for v in values]
    below = [i for i, g in enumerate(est) if g <= target]
    i_est = below[-1] if below and below[0] == 0 else None
    first = [values[i_est]] if i_est is not None else [start]
    if i_est is not None and i_est + 1 < values.size:
        first.append(values[i_est + 1])
    for v in first:
        if search.best_ok is not None and v <= search.best_ok[0] or \
                search.bad is not None and v >= search.bad[0]:
            continue
        search.attempt(float(v))
    if search.best_ok is None and search.bad is not None and search.bad[0] > start:
        search.attempt(start)
    search.bisect(steps)
    best_ok, bad = search.best_ok, search.bad
    value = None if best_ok is None else best_ok[0]
    return MaxParameterResult(par["name"], par["unit"], start, hi_lim, float(target), value,
                              None if bad is None else bad[0], "" if bad is None else bad[1],
                              None if best_ok is None else best_ok[1], tuple(search.record),
                              time.monotonic() - t0, time.process_time() - c0)

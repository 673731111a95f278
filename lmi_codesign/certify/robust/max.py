"""The largest parameter value up to which a fixed controller provably meets a target.

For channel plants in LFR form in one parameter (e.g. the payload mass), a controller, a start
value ``v0`` and a target ``gamma*``, :func:`certified_max_parameter` finds the largest ``v*``
such that **one** robust certificate (:func:`.robust.prove.certify_robust`) proves every listed
channel ``<= gamma*`` for every parameter value in ``[v0, v*]``. Since
``sup_{[v0, v]} ||T||`` grows with ``v``, the candidates are ordered: each candidate ``v`` is

* **proven** -- the robust certificate over ``[v0, v]`` holds with bound ``<= gamma*``;
* **refuted** -- at some sampled value in ``[v0, v]`` a proven lower bound (ball enclosure of
  ``||T(j w) u|| / ||u||``, :func:`.certify.exact.gain_lower_bound`) exceeds ``gamma*``: no
  certificate can hold there;
* **failed** -- neither (the certificate's bound lies above ``gamma*`` but no sample proves
  the excess).

Each candidate's covering asks the multiplier search for a grid margin
(:attr:`RobustOptions.margin`) below the room ``target / sampled - 1`` between the sampled
norms on ``[v0, v]`` and the target (half of it, when that is below the default margin): a
multiplier bound stays about ``margin / 2`` above the norm, so the default margin alone would
leave every candidate whose norm is within 5e-4 of the target unprovable.

A failed candidate is not evidence that the target is missed: before it is taken as the upper
end, it is retried (``retries`` times) with a finer covering -- the split tolerance shrunk to
half the room between the sampled norms and the target, four times more pieces allowed for
tightness, the grid margin a quarter of the room, the channels that met the target kept from
the first covering -- since a covering tuned for tightness relative to the sampled norms may
leave a bound a fraction of a percent above a target that the true norm meets.

The search starts from the floating-point estimate (the last grid value whose sampled norms
stay below the target, and the next one), then bisects between the largest proven and the
smallest refuted-or-failed candidate for a fixed number of steps; it keeps the certificate of
``v*_proven``, which states the target (``claims.target``). The upper end is only a bracket of
the true largest value when it is *refuted*; a *failed* upper end means "proven up to
``v*_proven``, not proven beyond" (:attr:`MaxParameterResult.statement`). Budgets are in
candidates (``steps``, ``retries``), not seconds.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable, Mapping, Sequence

import numpy as np

from ...errors import ChannelError, StructureError
from ...plants import Plant
from ...systems import System
from .. import exact
from . import exact as rx
from .prove import certify_robust, parameter_loops
from .cover import Nominal
from .result import RobustCertificate, RobustOptions
from ..tolerances import (MAX_PARAMETER_RTOL, RETRY_MARGIN_FRACTION, RETRY_SPLIT_TOL_MIN,
                          ROOM_MARGIN_FRACTION, ROOM_MARGIN_MIN)

#: A retried candidate allows this many times more pieces for tightness.
RETRY_TIGHT_FACTOR = 4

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
        "refuted" (a certified lower bound above the target there: the true largest value
        lies in ``[value, bad]``), "failed" (no proof, after the retries: nothing is known
        beyond ``value``) or "" (no bad candidate).
    bad_lower : float or None
        The certified lower bound at ``bad`` when refuted.
    refuted, refuted_lower : float or None
        The smallest refuted candidate and its certified lower bound (above the target):
        whatever ``bad_status``, the true largest value lies below ``refuted``.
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
    bad_lower: float | None = None
    refuted: float | None = None
    refuted_lower: float | None = None

    @property
    def status(self) -> str:
        """"none proven", "whole range proven", "bracketed" (upper end refuted) or "not
        proven beyond" (upper end failed)."""
        if self.value is None:
            return "none proven"
        if self.bad is None:
            return "whole range proven"
        return "bracketed" if self.bad_status == "refuted" else "not proven beyond"

    @property
    def statement(self) -> str:
        """The result in words: a value beyond ``value`` is said to miss the target only when
        it is refuted."""
        u = f" {self.unit}" if self.unit else ""
        if self.bad is None or self.bad_status == "refuted":
            miss = ("" if self.bad is None else
                    f"; {self.bad:.6g}{u} misses the target (refuted: certified lower bound "
                    f"{self.bad_lower:.6g} > {self.target:g})")
        else:
            miss = (f", not proven beyond (first unproven {self.parameter} {self.bad:.6g}{u}: "
                    "proof failed" + ("" if self.refuted is None else
                                      f"; {self.refuted:.6g}{u} misses the target: refuted, "
                                      f"certified lower bound {self.refuted_lower:.6g}") + ")")
        if self.value is None:
            return (f"no {self.parameter} proven to meet the target {self.target:g}" +
                    ("" if self.bad is None else f" ({self.bad:.6g}{u}: {self.bad_status})"))
        whole = " (the whole range)" if self.bad is None else ""
        return (f"proven up to {self.value:.6g}{u}{whole}: every {self.parameter} in "
                f"[{self.start:.6g}, {self.value:.6g}]{u} meets the target {self.target:g}"
                + miss)

    def to_dict(self, certificate_path: str | None = None) -> dict:
        return {"parameter": self.parameter, "unit": self.unit, "start": self.start,
                "limit": self.limit, "target": self.target, "value": self.value,
                "bracket": [self.value, self.bad], "bad_status": self.bad_status,
                "bad_lower": self.bad_lower, "refuted": self.refuted,
                "refuted_lower": self.refuted_lower, "statement": self.statement,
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
        self.bad: tuple[float, str, float | None] | None = None
        self.retries = 1
        self.refuted_at: tuple[float, float] | None = None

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

    def _certify(self, v: float, options: RobustOptions | None,
                 reuse: RobustCertificate | None = None) -> RobustCertificate:
        return certify_robust(self.items, self.controller, self.parameter, (self.start, v),
                              options=options, target=self.target, reuse=reuse,
                              name=self.name or f"max {self.parameter} at target "
                                                f"{self.target:g}")

    def sampled(self, v: float) -> float:
        """The largest finite sampled norm over the channels on ``[start, v]`` (0 if none)."""
        f = self.p.to_delta(v)
        return max((val for fn, _, _ in self.samplers for d, (val, _, _) in fn.samples.items()
                    if self.d0 <= d <= f and math.isfinite(val)), default=0.0)

    def margined(self, v: float, fraction: float,
                 options: RobustOptions | None = None) -> RobustOptions:
        """``options`` (default the search's) with the grid margin ``fraction`` of the room
        between the sampled norms on ``[start, v]`` and the target, when that is smaller than
        their margin (not below :data:`ROOM_MARGIN_MIN`)."""
        opts = options or self.options or RobustOptions()
        sampled = self.sampled(v)
        if not 0.0 < sampled < self.target:
            return opts
        margin = max(ROOM_MARGIN_MIN, float(fraction * (self.target / sampled - 1.0)))
        return replace(opts, margin=margin) if margin < opts.margin else opts

    def _finer(self, rc: RobustCertificate, v: float) -> RobustOptions:
        """Options of a failed candidate's retry: split tolerance half the room between the
        sampled norms and the target, four times the pieces for tightness, grid margin a
        quarter of the room."""
        opts = self.options or RobustOptions()
        sampled = max((s.gamma_lo for c in rc.channels for s in c.samples), default=0.0)
        room = self.target / sampled - 1.0 if sampled > 0 else opts.split_tol
        tol = max(RETRY_SPLIT_TOL_MIN, min(opts.split_tol, 0.5 * room))
        return self.margined(v, RETRY_MARGIN_FRACTION,
                             replace(opts, split_tol=tol,
                                     tight_pieces=opts.tight_pieces * RETRY_TIGHT_FACTOR))

    def attempt(self, v: float) -> str:
        """Refute or certify ``[start, v]`` (a failure retried with a finer covering);
        records and returns the outcome."""
        start, target, parameter = self.start, self.target, self.parameter
        ts = time.monotonic()
        f = self.p.to_delta(v)
        for fn, _, _ in self.samplers:
            fn(f)   # the candidate's end is sampled too
        gone, g_lo = self.refuted(v)
        g_hi, tries = None, 0
        outcome = "refuted" if gone else "failed"
        opts = self.margined(v, ROOM_MARGIN_FRACTION)
        rc = None
        while not gone and outcome == "failed" and tries <= self.retries:
            # (a retry covers again only the channels whose bound missed the target)
            rc = self._certify(v, opts, rc)
            tries += 1
            g_hi, g_lo = rc.gamma_hi, rc.gamma_lo
            if rc.certified and g_hi <= target:
                outcome = "proven"
                if self.best_ok is None or v > self.best_ok[0]:
                    self.best_ok = (v, rc)
            elif g_lo is not None and g_lo > target:
                outcome = "refuted"
            else:
                opts = self._finer(rc, v)
        if outcome != "proven" and (self.bad is None or v < self.bad[0]):
            self.bad = (v, outcome, g_lo if outcome == "refuted" else None)
        if outcome == "refuted" and (self.refuted_at is None or v < self.refuted_at[0]):
            self.refuted_at = (v, g_lo)
        self.record.append({"value": v, "outcome": outcome, "gamma_lo": g_lo, "gamma_hi": g_hi,
                            "coverings": tries, "margin": opts.margin if tries else None,
                            "time_s": time.monotonic() - ts})
        self.say(f"  max {parameter}: [{start:g}, {v:.6g}] {self.p.unit} -> {outcome} "
                 f"(gamma in [{g_lo}, {g_hi}], target {target:g}, {tries} coverings)")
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
                            steps: int = 6, grid: int = 21, retries: int = 1,
                            options: RobustOptions | None = None, name: str = "",
                            progress: Callable[[str], None] | None = None
                            ) -> MaxParameterResult:
    """Largest ``v*`` with all ``channels <= target`` on ``[start, v*]``, by one certificate.

    Parameters
    ----------
    plants, controller, parameter
        As for :func:`.robust.prove.certify_robust`.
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
    retries : int
        Finer coverings of a failed candidate before it is taken as the upper end [1].
    options : RobustOptions, optional
    progress : callable, optional
        One line per candidate.

    Returns
    -------
    MaxParameterResult
        Its certificate (of ``[start, value]``) states the target in its claims; its
        :attr:`~MaxParameterResult.statement` says "not proven beyond" unless the upper end
        is refuted.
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
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise StructureError(f"max parameter: retries must be an integer >= 0, found "
                             f"{retries!r}")
    search = _Search(items, controller, parameter, p, start, target, loops, options, name, say)
    search.retries = retries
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
    cert = None if best_ok is None else best_ok[1]
    # the value stated is the proven one: the upper end of the certificate's interval
    value = None if cert is None else cert.value_range[1]
    return MaxParameterResult(par["name"], par["unit"], start, hi_lim, float(target), value,
                              None if bad is None else bad[0], "" if bad is None else bad[1],
                              cert, tuple(search.record),
                              time.monotonic() - t0, time.process_time() - c0,
                              None if bad is None else bad[2],
                              *(search.refuted_at or (None, None)))

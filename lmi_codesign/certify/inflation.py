"""The inflation search of :func:`lmi_codesign.certify.bounds.certify_exact` (steps 2 and 3).

From a floating-point estimate ``gamma_hat``, the level ``gamma_hat (1 + delta)`` is tried
with Riccati candidates ``P`` until one verifies: ``delta`` starts at half the target and grows
eightfold; a route that failed at some inflation is not tried again at a smaller one. At a
failed level the search looks for a missed peak (:mod:`.peaks`) and restarts from it, raising
the proven lower bound with its witness. After the first verified level, a few bisection
steps in ``log delta`` tighten it. Two routes produce candidates: the balanced realization
(:class:`.riccati.RiccatiCandidates`) first, the scaled real modal realization
(:class:`.modal.ModalCandidates`, built on first need) after it, or first once it has produced
the last verified candidate. Every candidate is decided by :func:`.exact.brl_holds`; nothing
else here is a proof.
"""

from __future__ import annotations

import logging
import math
import time
from typing import Any, Callable

import numpy as np

from ..errors import SolverError
from ..systems import System
from . import exact
from .modal import ModalCandidates
from .peaks import higher_peak, pole_peak
from .riccati import RiccatiCandidates
from .tolerances import TIGHTEN_LOWER_RATIO

__all__ = ["InflationSearch", "proven_lower_bound"]

log = logging.getLogger("lmi_codesign.certify.bounds")

#: (r_alpha, r_eps) regularization splits tried for each inflation, in order.
_SPLITS = ((0.25, 0.25), (0.5, 0.0), (0.0, 0.5))
#: Restarts from a higher peak found by the Hamiltonian test at a failed level.
_MAX_RESTARTS = 5


def proven_lower_bound(data, w: float, v: np.ndarray, prec: int) -> float:
    """The float below a ball enclosing ``||G(j w) v|| / ||v||`` (0 for a zero ``v``)."""
    if v.size == 0 or not np.any(v):
        return 0.0
    ball = exact.gain_lower_bound(*data, w, v, prec=prec)
    return max(0.0, exact.float_below(ball))


class InflationSearch:
    """State of one inflation search (module docstring).

    Parameters
    ----------
    data : tuple of fmpq_mat
        The exact ``(A, B, C, D)``.
    approx : System
        Its float approximation, for the numerics.
    opts : CertifyOptions
        The options of :func:`lmi_codesign.certify.bounds.certify_system`.
    note : callable
        Progress messages.
    t0 : float
        Start time (``time.perf_counter``) of the certification.
    gamma_hat, gamma_lo : float
        The level to inflate from and the proven lower bound.
    w_peak : float
        The frequency of the lower bound's witness ``v``.
    v : numpy.ndarray
        The witness vector.
    """

    def __init__(self, data, approx: System, opts: Any, note: Callable[[str], None], t0: float,
                 gamma_hat: float, gamma_lo: float, w_peak: float, v: np.ndarray) -> None:
        self.data, self.approx, self.opts, self.note = data, approx, opts, note
        self.gamma_hat, self.gamma_lo, self.w_peak, self.v = gamma_hat, gamma_lo, w_peak, v
        self.cands = RiccatiCandidates(approx.A, approx.B, approx.C, approx.D, data, gamma_hat,
                                       opts.prec)
        self.deadline = None if opts.time_limit is None else t0 + opts.time_limit
        self.attempts, self.modal, self.modal_ok, self.prefer = 0, None, opts.modal_route, 0
        self.route_failed, self.timed_out = [0.0, 0.0], False
        self.lo_w, self.lo_v = w_peak, v
        self.delta, self.failed = 0.5 * opts.target_rtol, 0.0

    def out_of_time(self) -> bool:
        """True once the deadline has passed (and from then on)."""
        if self.deadline is not None and time.perf_counter() > self.deadline:
            self.timed_out = True
        return self.timed_out

    def _check(self, terms: list[np.ndarray], gamma: float, G: np.ndarray | None) -> int:
        """The proof of one candidate: the ball precision that proved it, or 0."""
        opts = self.opts
        P = terms[0] if len(terms) == 1 else exact.exact_sum(terms)
        self.attempts += 1
        for prec in (opts.prec, 2 * opts.prec):
            pos, neg = exact.brl_holds(*self.data, P, gamma, prec=prec, congruence=G)
            if pos and neg:
                return prec
            if not pos or self.out_of_time():
                break
        return 0

    def _modal_route(self, g_hat: float):
        """The modal candidates (built on first need), or None when there is no such route."""
        if self.modal is None and self.modal_ok:
            a = self.approx
            try:
                self.modal = ModalCandidates(a.A, a.B, a.C, a.D, self.data, g_hat, self.opts.prec)
            except (SolverError, ValueError) as exc:
                log.info("certify: no modal route (%s)", exc)
                self.modal_ok = False
        return self.modal

    def attempt(self, delta: float, g_hat: float, w: float, vec: np.ndarray):
        """A verified ``(gamma, P_terms, prec, congruence)`` at ``g_hat (1 + delta)``, or None."""
        gamma = g_hat * (1.0 + delta)
        order = (1, 0) if self.prefer else (0, 1)
        for route in order:
            if delta <= self.route_failed[route]:
                continue
            gen = self.cands if route == 0 else self._modal_route(g_hat)
            if gen is None:
                continue
            got = self._attempt_route(gen, route, gamma, delta, w, vec)
            if got is not None:
                self.prefer = route
                return got
            self.route_failed[route] = max(self.route_failed[route], delta)
        return None

    def _attempt_route(self, gen, route: int, gamma: float, delta: float, w: float,
                       vec: np.ndarray):
        """The candidates of one route at one level (splits, then Newton refinements)."""
        opts = self.opts
        G = None if route == 0 else gen.congruence
        for r_a, r_e in _SPLITS:
            if self.out_of_time():
                return None
            alpha, eps = gen.regularization(gamma, delta, w, vec, r_a, r_e)
            X = gen.solve(gamma, alpha, eps)
            if X is None:
                continue
            terms = [X]
            for step in range(opts.newton_steps + 1):
                P_terms = terms if route == 0 else gen.to_original(terms)
                got = self._check(P_terms, gamma, G) if P_terms else 0
                if got:
                    return gamma, tuple(P_terms), got, G
                if step == opts.newton_steps or self.out_of_time():
                    break
                dX = gen.refine(terms, gamma, alpha, eps)
                if dX is None:
                    break
                terms.append(dX)
        return None

    def inflate(self):
        """Grow the inflation until a candidate verifies, restarting from higher peaks.

        Returns ``(delta, gamma, P_terms, prec, congruence)`` or None (``self.delta`` is then
        the inflation reached).
        """
        opts, approx = self.opts, self.approx
        restarts, pole_search_done = 0, False
        while self.delta <= opts.max_inflation and not self.out_of_time():
            delta = self.delta
            got = self.attempt(delta, self.gamma_hat, self.w_peak, self.v)
            if got is not None:
                self.note(f"certify: verified gamma_hi = {got[0]:.12g} (inflation {delta:.3g})")
                return (delta,) + got
            self.failed = delta
            level = self.gamma_hat * (1.0 + delta)
            bigger = higher_peak(approx, level) if restarts < _MAX_RESTARTS else None
            if bigger is None and not pole_search_done:
                # the Hamiltonian test can miss a crossing of a stiff loop: look near the poles
                pole_search_done = True
                bigger = pole_peak(approx, level, stop=self.out_of_time)
            if bigger is not None and bigger[0] > self.gamma_hat * (1.0 + 0.5 * delta):
                restarts += 1
                self._restart(bigger)
                continue
            self.delta = delta * 8.0
        return None

    def _restart(self, bigger) -> None:
        """The estimate missed a peak: restart from the better one.

        The proven lower bound and its witness (frequency, vector) change only together, and
        only upwards.
        """
        opts, approx = self.opts, self.approx
        self.gamma_hat, self.w_peak, self.v = bigger
        new_lo = proven_lower_bound(self.data, self.w_peak, self.v, opts.prec)
        if new_lo > self.gamma_lo:
            self.gamma_lo, self.lo_w, self.lo_v = new_lo, self.w_peak, self.v
        self.gamma_hat = max(self.gamma_hat, self.gamma_lo)
        self.cands = RiccatiCandidates(approx.A, approx.B, approx.C, approx.D, self.data,
                                       self.gamma_hat, opts.prec)
        self.route_failed = [0.0, 0.0]  # the modal basis does not depend on the level
        self.delta, self.failed = 0.5 * opts.target_rtol, 0.0
        self.note(f"certify: a higher peak {self.gamma_hat:.12g} at {self.w_peak:.6g} rad/s "
                  "was found")

    def tighten(self, best):
        """Bisection steps in ``log delta`` between the last failure and ``best``."""
        lo = self.failed if self.failed > 0 else best[0] * TIGHTEN_LOWER_RATIO
        for _ in range(self.opts.tighten_steps):
            if self.out_of_time():
                break
            mid = math.sqrt(lo * best[0])
            got = self.attempt(mid, self.gamma_hat, self.w_peak, self.v)
            if got is not None:
                best = (mid,) + got
            else:
                lo = mid
        return best

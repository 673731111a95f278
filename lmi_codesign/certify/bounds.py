"""Proven bounds ``gamma_lo <= ||G||_inf <= gamma_hi`` for one continuous-time system.

:func:`certify_system` is the certification core used by everything else (the
``lmi-codesign certify`` command, the synthesis results, the benchmark):

1. a floating-point estimate ``gamma_hat``, peak frequency ``w*`` and singular vectors
   (:func:`lmi_codesign.norms.hinf_norm`);
2. ``gamma_lo`` = the lower end of a ball enclosing ``||G(j w*) v|| / ||v||`` for the computed
   right singular vector ``v`` (:func:`lmi_codesign.certify.exact.gain_lower_bound`): a proven
   lower bound, since ``sigma_max(G(j w*)) >= ||G(j w*) v|| / ||v||`` for any ``v``;
3. ``gamma_hi = gamma_hat (1 + delta)`` with a candidate ``P`` from the regularized bounded-real
   Riccati equation (:mod:`lmi_codesign.certify.riccati`), accepted only when ``P > 0`` and the
   bounded-real matrix ``< 0`` are *proven* in ball arithmetic
   (:func:`lmi_codesign.certify.exact.brl_holds`); this also proves stability. The inflation
   ``delta`` starts at half the target, grows geometrically until a candidate verifies, then
   is tightened by bisection (in ``log delta``) between the last failure and the last success;
   When the balanced realization gives nothing at an inflation, the same equation is solved in
   a scaled real modal realization (:mod:`lmi_codesign.certify.modal`: stiff loops with
   ill-conditioned eigenvectors and slow, nearly unobservable modes), the candidate is mapped
   back exactly and proven with the inverse modal transformation as a congruence hint
   (``method = "riccati-modal"``);
4. optionally (small systems) a candidate from the KYP LMI (:mod:`lmi_codesign.lmi.kyp`) when
   the Riccati route verifies nothing.

The data are taken as exact rationals (the float64 values of ``cl``, or the exact closed loop
built by :func:`lmi_codesign.certify.certificate.certify`). A result with ``certified=False``
still reports the proven lower bound and what is known about stability.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from flint import fmpq_mat

from ..errors import DimensionError, OptionError
from ..jsonvalues import json_number
from ..norms import hinf_norm
from ..systems import System
from . import exact
from .inflation import InflationSearch, proven_lower_bound
from .peaks import fallback_scale
from .tolerances import CERTIFY_RTOL, LMI_INFLATIONS, LMI_MARGINS, NORM_RTOL, NORM_RTOL_MAX

__all__ = ["CertifyOptions", "GammaBound", "certify_system", "certify_exact"]

log = logging.getLogger(__name__)

#: Largest state count for which a stability the eigenvalue enclosures leave undecided is
#: settled exactly (Routh-Hurwitz on the exact characteristic polynomial, ~2 s at 60 states).
_EXACT_STATES = 60
_ROUTH = "Routh-Hurwitz (exact)"


@dataclass(frozen=True)
class CertifyOptions:
    """Options of :func:`certify_system`.

    Attributes
    ----------
    target_rtol : float
        Aim for ``gamma_hi / gamma_lo - 1 <= target_rtol`` (default
        :data:`~lmi_codesign.certify.tolerances.CERTIFY_RTOL`, 1e-6).
    time_limit : float or None
        Wall-clock budget in seconds of the certification, a safety stop (default None: the
        inflation, tightening and Newton budgets decide). It is checked between candidates,
        between the two precisions of one proof, in the search of peaks near the poles and
        before the final instability test, so a run stops within about one proof of the
        limit; :attr:`GammaBound.time_limited` says when it did.
    max_inflation : float
        Largest relative inflation ``delta`` tried before giving up (default 1e3).
    tighten_steps : int
        Bisection steps on ``log delta`` after the first verified inflation (default 3).
    norm_rtol : float
        Relative tolerance of the floating-point norm estimate (default
        :data:`~lmi_codesign.certify.tolerances.NORM_RTOL`, 1e-10).
    prec : int
        Ball-arithmetic precision in bits (default 128; retried once at twice this).
    newton_steps : int
        Newton refinements of a Riccati candidate that fails verification (default 3).
    lmi_fallback_states : int
        Try the KYP LMI when the Riccati route fails and the system has at most this many
        states (default 24; 0 disables; needs cvxpy + Clarabel).
    modal_route : bool
        When the balanced realization gives no verified candidate at an inflation, try the
        Riccati candidate of a scaled real modal realization, mapped back exactly, with its
        inverse transformation as a congruence hint of the definiteness tests
        (:mod:`lmi_codesign.certify.modal`; default True).
    """

    target_rtol: float = CERTIFY_RTOL
    time_limit: float | None = None
    max_inflation: float = 1e3
    tighten_steps: int = 3
    norm_rtol: float = NORM_RTOL
    prec: int = exact.DEFAULT_PREC
    lmi_fallback_states: int = 24
    newton_steps: int = 3
    modal_route: bool = True

    def __post_init__(self) -> None:
        if not (self.target_rtol > 0 and math.isfinite(self.target_rtol)):
            raise OptionError(f"CertifyOptions: expected target_rtol > 0, found {self.target_rtol}")
        if self.time_limit is not None and not (self.time_limit > 0
                                                and math.isfinite(self.time_limit)):
            raise OptionError(f"CertifyOptions: expected time_limit > 0 or None, found "
                              f"{self.time_limit}")
        if not self.max_inflation > self.target_rtol:
            raise OptionError(f"CertifyOptions: expected max_inflation > target_rtol, found "
                              f"{self.max_inflation}")
        if (self.tighten_steps < 0 or self.prec < 53 or self.lmi_fallback_states < 0
                or self.newton_steps < 0):
            raise OptionError("CertifyOptions: expected tighten_steps >= 0, prec >= 53, "
                              "lmi_fallback_states >= 0, newton_steps >= 0, found "
                              f"{self.tighten_steps}, {self.prec}, {self.lmi_fallback_states}, "
                              f"{self.newton_steps}")
        if not 0 < self.norm_rtol < NORM_RTOL_MAX:
            raise OptionError(f"CertifyOptions: expected 0 < norm_rtol < 1e-3, found "
                              f"{self.norm_rtol}")


@dataclass(frozen=True, eq=False)
class GammaBound:
    """Proven bounds on the H-infinity norm of one system (data taken as exact).

    Attributes
    ----------
    certified : bool
        True only when ``gamma_hi`` was verified (``P > 0`` and the bounded-real matrix
        ``< 0`` proven in ball arithmetic).
    stable : bool or None
        True: proven, by the verified bounded-real inequality, by verified eigenvalue
        enclosures or by the exact Routh-Hurwitz criterion (``stability_proof``). False: an
        eigenvalue with a positive real part was proven (``"eigenvalue enclosure"``) or the
        exact criterion fails (``"Routh-Hurwitz (exact)"``: an eigenvalue with ``Re >= 0``,
        possibly on the axis). None: unknown -- neither proven
        (floating-point eigenvalues on or right of the axis are not a proof: a defective
        eigenvalue's computed copies spread around it).
    gamma_lo, gamma_hi : float or None
        Proven bounds; ``gamma_hi`` is None when not certified, ``gamma_lo`` None when unstable.
    peak_frequency : float
        Frequency (rad/s) of ``gamma_lo`` (``inf`` for the feedthrough, ``nan`` if unstable).
    method : str
        How ``gamma_hi`` was proven (``"riccati"``, ``"riccati-modal"``, ``"lmi"``) or ``"none"``.
    time_s : float
        Wall-clock time of the certification.
    reason : str
        A one-line explanation (always set; says why when not certified).
    P_terms : tuple of numpy.ndarray
        The verified matrix of the gamma-scaled bounded-real inequality is the *exact* sum of
        these exactly symmetric float matrices (one term unless Newton refinement was needed);
        empty when not certified. :attr:`P` is its float approximation.
    gamma_hat : float
        The floating-point norm estimate.
    lower_vector : numpy.ndarray or None
        The vector ``v`` with ``||G(j w*) v|| / ||v|| >= gamma_lo``.
    inflation : float or None
        ``gamma_hi / gamma_hat - 1``.
    stability_proof : str
        ``"bounded-real inequality"``, ``"eigenvalue enclosure"``, ``"Routh-Hurwitz (exact)"``
        or ``"none"``.
    attempts : int
        Candidates verified (successfully or not).
    prec : int
        Ball precision (bits) of the successful verification.
    exact_system : tuple of fmpq_mat or None
        The exact ``(A, B, C, D)`` that was certified.
    congruence : numpy.ndarray or None
        The float matrix ``G`` (``n x n``) used as a congruence hint by the definiteness tests
        (``G^T P G > 0`` and ``diag(G, I)^T M diag(G, I) < 0`` were proven, which is
        equivalent to ``P > 0`` and ``M < 0`` for any ``G``); None when not needed.
    time_limited : bool
        True when :attr:`CertifyOptions.time_limit` stopped the search (what is reported is
        proven, but a longer run could have proven more or a tighter bound).
    """

    certified: bool
    stable: bool | None
    gamma_lo: float | None
    gamma_hi: float | None
    peak_frequency: float
    method: str
    time_s: float
    reason: str
    P_terms: tuple = ()
    gamma_hat: float = math.nan
    lower_vector: np.ndarray | None = None
    inflation: float | None = None
    stability_proof: str = "none"
    attempts: int = 0
    prec: int = exact.DEFAULT_PREC
    exact_system: tuple | None = field(default=None, repr=False)
    congruence: np.ndarray | None = field(default=None, repr=False)
    time_limited: bool = False

    @property
    def P(self) -> np.ndarray | None:
        """Float approximation of the verified ``P`` (None when not certified)."""
        if not self.P_terms:
            return None
        return sum(self.P_terms[1:], np.array(self.P_terms[0], dtype=float))

    @property
    def tightness(self) -> float | None:
        """``gamma_hi / gamma_lo - 1`` (None when not certified or ``gamma_lo = 0``)."""
        if not self.certified or not self.gamma_lo:
            return None
        return self.gamma_hi / self.gamma_lo - 1.0

    def to_dict(self) -> dict:
        """JSON-ready summary (numbers as floats; no matrices)."""
        return {"certified": self.certified, "stable": self.stable, "gamma_lo": self.gamma_lo,
                "gamma_hi": self.gamma_hi, "peak_frequency": json_number(self.peak_frequency),
                "tightness": self.tightness, "method": self.method, "time_s": self.time_s,
                "reason": self.reason, "stability_proof": self.stability_proof,
                "gamma_estimate": json_number(self.gamma_hat), "time_limited": self.time_limited}


def certify_system(cl: System, *, target_rtol: float = CERTIFY_RTOL,
                   time_limit: float | None = None,
                   options: CertifyOptions | None = None,
                   progress: Callable[[str], None] | None = None) -> GammaBound:
    """Prove bounds on ``||cl||_inf`` with the float64 data of ``cl`` taken as exact.

    Parameters
    ----------
    cl : System
        A continuous-time system with at least one input and one output.
    target_rtol : float
        Tightness goal ``gamma_hi / gamma_lo - 1`` (overridden by ``options``).
    time_limit : float or None
        Seconds allowed for the upper-bound search (overridden by ``options``).
    options : CertifyOptions, optional
        All options.
    progress : callable, optional
        Called with a short message after each verified candidate.

    Returns
    -------
    GammaBound
    """
    opts = options or CertifyOptions(target_rtol=target_rtol, time_limit=time_limit)
    data = tuple(exact.fmpq_matrix(M) for M in (cl.A, cl.B, cl.C, cl.D))
    return certify_exact(data, cl, opts, progress=progress)


def certify_exact(data: tuple[fmpq_mat, fmpq_mat, fmpq_mat, fmpq_mat], approx: System,
                  opts: CertifyOptions, *, progress: Callable[[str], None] | None = None
                  ) -> GammaBound:
    """Certify the exact system ``data`` using the float approximation ``approx`` for numerics."""
    t0 = time.perf_counter()
    if approx.n_inputs == 0 or approx.n_outputs == 0:
        raise DimensionError(f"certify: {approx._label()} has {approx.n_inputs} inputs and "
                             f"{approx.n_outputs} outputs; expected at least one of each")
    note = progress or (lambda msg: log.info(msg))
    try:
        return _certify(data, approx, opts, note, t0)
    except (OverflowError, FloatingPointError, np.linalg.LinAlgError) as exc:
        # float64 cannot evaluate this system (entries near the overflow range, a singular
        # step): nothing is proven, and that is the answer -- not a traceback
        return GammaBound(False, None, None, None, math.nan, "none", time.perf_counter() - t0,
                          f"not certified: the floating-point computations failed on these "
                          f"data ({type(exc).__name__}: {exc}); rescale the model",
                          exact_system=data)


def _certify(data, approx: System, opts: CertifyOptions, note: Callable[[str], None],
             t0: float) -> GammaBound:
    """Steps 1-4 of the module docstring (the zero-output and unstable cases apart)."""
    est = hinf_norm(approx, rtol=opts.norm_rtol)
    if not est.stable:
        return _unstable(data, approx, est.spectral_abscissa, t0, opts)
    w_peak, v = float(est.peak_frequency), np.asarray(est.v)
    gamma_hat = float(est.value)
    gamma_lo = proven_lower_bound(data, w_peak, v, opts.prec)
    if _zero_output(data):
        got = _zero_gain(data, approx, opts, w_peak, v, t0)
        if got is not None:
            return got
    # the proven lower bound is a better estimate of the peak than a float norm below it (a
    # lightly damped peak's sigma_max is evaluated to a few 1e-6 only): inflate from it
    gamma_hat = max(gamma_hat, gamma_lo)
    if gamma_hat <= 0:
        gamma_hat = fallback_scale(approx)
    search = InflationSearch(data, approx, opts, note, t0, gamma_hat, gamma_lo, w_peak, v)
    best = search.inflate()  # (delta, gamma, P_terms, prec, congruence) or None
    if best is not None:
        best = search.tighten(best)
    method = "riccati" if best is None or best[4] is None else "riccati-modal"
    if best is None and 0 < approx.n_states <= opts.lmi_fallback_states \
            and not search.out_of_time():
        left = None if search.deadline is None else max(1.0, search.deadline - time.perf_counter())
        lmi = _lmi_candidate(data, approx, search.gamma_hat, opts, left)
        if lmi is not None:
            best, method = lmi, "lmi"
            search.attempts += 1
    if best is None:
        return _not_certified(data, opts, search, t0)
    return _certified(data, opts, search, best, method, t0)


def _stop_text(opts: CertifyOptions, search: InflationSearch) -> str:
    return f"; stopped at the time limit of {opts.time_limit:g} s" if search.timed_out else ""


def _not_certified(data, opts: CertifyOptions, search: InflationSearch, t0: float
                   ) -> GammaBound:
    """No candidate verified: what is known about stability, and the proven lower bound."""
    timed = search.timed_out
    stop = _stop_text(opts, search)
    # the eigenvalue enclosures (up to 150 states) cannot be interrupted: skipped once
    # the time is up, leaving stability unknown
    proven = None if timed else exact.proven_unstable(data[0], prec=opts.prec)
    proof = "eigenvalue enclosure"
    if proven is None and not search.out_of_time() and data[0].nrows() <= _EXACT_STATES:
        proven, proof = not exact.routh_hurwitz(data[0]), _ROUTH
    elapsed = time.perf_counter() - t0
    if proven:
        return GammaBound(False, False, None, None, math.nan, "none", elapsed,
                          "not stable: an eigenvalue with a nonnegative real part was proven "
                          "(floating point had called the system stable)",
                          gamma_hat=search.gamma_hat, stability_proof=proof,
                          attempts=search.attempts, exact_system=data)
    return GammaBound(False, True if proven is False else None, search.gamma_lo, None,
                      search.lo_w, "none", elapsed,
                      f"no candidate P verified up to inflation "
                      f"{min(search.delta, opts.max_inflation):.3g} (ill-conditioned, nearly "
                      f"unstable, or out of time){stop}",
                      gamma_hat=search.gamma_hat, lower_vector=search.lo_v,
                      attempts=search.attempts, exact_system=data, time_limited=timed,
                      stability_proof=proof if proven is False else "none")


def _certified(data, opts: CertifyOptions, search: InflationSearch, best, method: str,
               t0: float) -> GammaBound:
    """The verified candidate ``best = (delta, gamma_hi, P_terms, prec, congruence)``."""
    timed = search.timed_out
    stop = _stop_text(opts, search)
    elapsed = time.perf_counter() - t0
    gamma_lo, gamma_hat = search.gamma_lo, search.gamma_hat
    delta, gamma_hi, terms, prec, congruence = best
    reached = gamma_lo > 0 and gamma_hi / gamma_lo - 1.0 <= opts.target_rtol
    reason = ("certified" + ("" if reached else f"; target {opts.target_rtol:.1e} not reached")
              + stop)
    return GammaBound(True, True, gamma_lo, gamma_hi, search.lo_w, method, elapsed, reason,
                      P_terms=tuple(terms),
                      gamma_hat=gamma_hat, lower_vector=search.lo_v,
                      inflation=gamma_hi / gamma_hat - 1.0,
                      stability_proof="bounded-real inequality", attempts=search.attempts,
                      prec=prec, exact_system=data, congruence=congruence, time_limited=timed)


def _zero_output(data) -> bool:
    """True when the exact ``C`` and ``D`` are zero: the transfer function is identically 0."""
    C, D = data[2], data[3]
    return all(C[i, j] == 0 for i in range(C.nrows()) for j in range(C.ncols())) and \
        all(D[i, j] == 0 for i in range(D.nrows()) for j in range(D.ncols()))


def _zero_gain(data, approx: System, opts: CertifyOptions, w_peak: float, v: np.ndarray,
               t0: float) -> GammaBound | None:
    """Certify a stable system with ``C = 0, D = 0`` at the level ``2^-40``.

    The level is :func:`fallback_scale`'s
    (:data:`~lmi_codesign.certify.tolerances.ZERO_GAIN_SCALE`).

    Its norm is 0, and the bounded-real inequality is homogeneous there: with ``C = 0, D = 0``
    the matrix ``[[A^T P + P A, P B], [B^T P, -g^2 I]]`` is negative definite for ``P = t X``,
    ``A^T X + X A = -I`` (Lyapunov), as soon as ``t ||X B||^2 < g^2`` (Schur complement, up to the
    Lyapunov residual). So ``t`` is the power of two below ``g^2 / (2 ||X B||^2)`` (an exact
    scaling of the float ``X``), and the exact test decides. The Riccati route at such a level
    works with solutions of size ``g^2`` and fails on poorly conditioned loops (an ELMO voltage
    channel whose piezo gains are exactly zero, found on the embedded design of a nested
    strategy). ``approx`` is already known stable (floating point); ``w_peak`` and ``v`` are
    the norm estimate's witness, reported with the zero lower bound. Returns None when the test
    fails.
    """
    from scipy.linalg import solve_continuous_lyapunov

    A, B = approx.A, approx.B
    n = A.shape[0]
    if n == 0 or not np.all(np.isfinite(A)):
        return None
    g = fallback_scale(approx)
    try:
        X = solve_continuous_lyapunov(A.T, -np.eye(n))
    except (ValueError, np.linalg.LinAlgError):
        return None
    X = 0.5 * (X + X.T)
    c = float(np.linalg.norm(X @ B, 2) ** 2) if B.size else 0.0
    t = 2.0 ** math.floor(math.log2(g * g / (2.0 * c))) if c > 0 else 1.0
    P = X * t
    if not np.all(np.isfinite(P)) or not np.any(P):
        return None
    for prec in (opts.prec, 2 * opts.prec):
        pos, neg = exact.brl_holds(*data, P, g, prec=prec)
        if pos and neg:
            return GammaBound(True, True, 0.0, g, w_peak, "lyapunov",
                              time.perf_counter() - t0,
                              "certified; C = 0 and D = 0 exactly (the norm is 0), a "
                              "Lyapunov P scaled to the level",
                              P_terms=(P,), gamma_hat=0.0, lower_vector=v,
                              inflation=None, stability_proof="bounded-real inequality",
                              attempts=1, prec=prec, exact_system=data)
        if not pos:
            break
    return None


def _lmi_candidate(data, approx: System, gamma_hat: float, opts: CertifyOptions,
                   time_left: float | None = None):
    """The KYP LMI route (cvxpy imported only here); (delta, gamma, P_terms, prec, None) or None."""
    try:
        from ..lmi.kyp import brl_analysis
    except ImportError:  # pragma: no cover - cvxpy is a dependency
        return None
    for margin in LMI_MARGINS:
        try:
            res = brl_analysis(approx, margin=margin, time_limit=time_left,
                               gain=gamma_hat if gamma_hat > 0 else None)
        except Exception as exc:  # a solver failure is not a proof of anything
            log.info("certify: LMI fallback failed (%s)", exc)
            return None
        if not res.ok:
            continue
        for infl in LMI_INFLATIONS:
            gamma = float(res.gamma) * (1.0 + infl)
            X = gamma * np.asarray(res.P)
            X = 0.5 * (X + X.T)
            for prec in (opts.prec, 2 * opts.prec):
                pos, neg = exact.brl_holds(*data, X, gamma, prec=prec)
                if pos and neg:
                    return gamma / gamma_hat - 1.0, gamma, (X,), prec, None
    return None


def _unstable(data, approx: System, alpha: float, t0: float, opts: CertifyOptions
              ) -> GammaBound:
    """Floating point saw an eigenvalue with ``Re >= 0``: decide with verified enclosures."""
    proven = exact.proven_unstable(data[0], prec=opts.prec)
    elapsed = time.perf_counter() - t0
    alpha = float(alpha) + 0.0  # no "-0" in messages
    if proven:
        return GammaBound(False, False, None, None, math.nan, "none", elapsed,
                          f"unstable: an eigenvalue with positive real part was proven "
                          f"(spectral abscissa ~ {alpha:.3g})", stability_proof="eigenvalue "
                          "enclosure", gamma_hat=math.inf, exact_system=data)
    if proven is None and data[0].nrows() <= _EXACT_STATES:
        if exact.routh_hurwitz(data[0]):
            return GammaBound(False, True, None, None, math.nan, "none",
                              time.perf_counter() - t0,
                              f"not certified: stability proven exactly (Routh-Hurwitz), but the "
                              f"floating-point eigenvalues (largest real part {alpha:.3g}) gave "
                              "no norm estimate to certify from (defective or clustered "
                              "eigenvalues near the axis)", stability_proof=_ROUTH,
                              gamma_hat=math.inf, exact_system=data)
        return GammaBound(False, False, None, None, math.nan, "none", time.perf_counter() - t0,
                          "not stable: the exact Routh-Hurwitz criterion fails (an eigenvalue "
                          "with a nonnegative real part, possibly on the imaginary axis)",
                          stability_proof=_ROUTH, gamma_hat=math.inf, exact_system=data)
    if proven is False:
        return GammaBound(False, True, None, None, math.nan, "none", elapsed,
                          f"not certified: every eigenvalue was proven to have a negative real "
                          f"part, but the floating-point eigenvalues (largest real part "
                          f"{alpha:.3g}) gave no norm estimate to certify from",
                          stability_proof="eigenvalue enclosure", gamma_hat=math.inf,
                          exact_system=data)
    return GammaBound(False, None, None, None, math.nan, "none", elapsed,
                      f"not certified; stability unknown: the floating-point eigenvalues reach "
                      f"Re >= 0 (largest real part {alpha:.3g}) but no eigenvalue with a "
                      "positive real part could be proven (eigenvalues on or near the axis, "
                      "or multiple/defective ones, which floating point spreads around their "
                      "true value)", stability_proof="none", gamma_hat=math.inf,
                      exact_system=data)

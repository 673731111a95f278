"""Alternation of the LMI path and the nonsmooth optimizer; the ``"lmi"`` and ``"alternate"`` methods.

The two local methods stall in different places: the nonsmooth optimizer (bundle/BFGS on
``max_j ||T_j||``, :mod:`.nonsmooth`) at kinks it cannot resolve, the convex-overbounding
iteration (:mod:`.convex_concave`) where its inner approximation becomes too conservative (its
steps shrink with the overbound). Handing the point from one to the other lets each escape the
other's stall. :func:`alternate` runs ``nonsmooth -> LMI -> nonsmooth -> ...`` until neither
lowers ``gamma`` by more than ``tol`` (relative); every hand-over is recorded
(:class:`Handover`). Because each phase starts at the previous phase's point and only returns a
point with a lower or equal ``gamma``, the result is never worse than the first nonsmooth phase
alone from the same start -- which is exactly the ``"nonsmooth"`` method's run for that start.

Plant parameters with feedthrough (the payload mass, whose LFR channel has ``D_ΔΔ != 0``): the
closed loop is then not affine in the parameter. What is built here is the *fixed-parameter
LMI step*: parameters whose basis matrices meet a nonzero ``D22`` (``Ms_i D22 != 0``) are held
at their current value inside the LMI phase -- the loop is affine in the others, with
``B̃ -> B̃ (I - M_F D22)^-1``, ``D̃12 -> D̃12 (I - M_F D22)^-1`` (:func:`lmi_problem`) -- and
after each LMI phase they are moved by a bounded golden-section line search on the exact
objective, one parameter at a time, accepted only if ``gamma`` decreases (so they move in the
LMI path too; the nonsmooth phase moves them jointly with the rest). Why not the descriptor
BRL (Masubuchi et al., Automatica 33(4), 1997): it doubles the algebraic states and adds a
non-strict equality structure to every step; with a scalar parameter a line search is cheap
and exact. The LMI phase's certificates are those of its own iterates; the final result is
certified by the certification core (:func:`.result.make_result`).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Sequence

import numpy as np
from scipy.optimize import minimize_scalar

from ..errors import LmiCodesignError, SolverError, StabilizationError, StructureError
from . import register_method
from .affine_lft import AffineChannel, AffineLftProblem
from .convex_concave import ConvexConcaveOptions, LmiPathResult, convex_concave, prove_iterate
from .nonsmooth import NonsmoothOptions, minimize, stabilize
from .problem import TuningProblem

__all__ = ["AlternateOptions", "Handover", "AlternateResult", "lmi_problem", "alternate",
           "run_alternate", "run_lmi"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class AlternateOptions:
    """Options of :func:`alternate`.

    Attributes
    ----------
    mode : {"alternate", "lmi", "nonsmooth"}
        Both phases, or one of them alone (the LMI path alone starts from a stabilized point).
    tol : float
        A phase "improves" when it lowers gamma by more than ``tol`` relative.
    max_rounds : int
        Cap on LMI + nonsmooth rounds.
    time_limit : float or None
        Wall-clock limit (seconds) for the whole alternation.
    lmi : ConvexConcaveOptions
    nonsmooth : NonsmoothOptions
    parameter_search : bool
        Move the parameters held fixed in the LMI phase (feedthrough) by a line search.
    line_search_evals : int
        Objective evaluations per parameter line search.
    first : {"nonsmooth", "lmi"}
        Which phase runs first in the "alternate" mode (the LMI path first starts from a
        stabilized point).
    """

    mode: str = "alternate"
    tol: float = 1e-4
    max_rounds: int = 8
    time_limit: float | None = None
    lmi: ConvexConcaveOptions = field(default_factory=ConvexConcaveOptions)
    nonsmooth: NonsmoothOptions = field(default_factory=NonsmoothOptions)
    parameter_search: bool = True
    line_search_evals: int = 25
    first: str = "nonsmooth"

    def __post_init__(self) -> None:
        if self.mode not in ("alternate", "lmi", "nonsmooth"):
            raise StructureError(f"alternate options: mode must be 'alternate', 'lmi' or "
                                 f"'nonsmooth', found {self.mode!r}")
        if not (self.tol >= 0 and math.isfinite(self.tol)):
            raise StructureError(f"alternate options: expected tol >= 0, found {self.tol}")
        if int(self.max_rounds) < 1:
            raise StructureError(f"alternate options: expected max_rounds >= 1, found "
                                 f"{self.max_rounds}")
        if self.time_limit is not None and not self.time_limit > 0:
            raise StructureError(f"alternate options: expected a positive time limit, found "
                                 f"{self.time_limit}")
        if self.first not in ("nonsmooth", "lmi"):
            raise StructureError(f"alternate options: first must be 'nonsmooth' or 'lmi', "
                                 f"found {self.first!r}")
        if int(self.line_search_evals) < 3:
            raise StructureError("alternate options: line_search_evals must be >= 3")


@dataclass(frozen=True)
class Handover:
    """One phase of the alternation: where it started and ended."""

    round: int
    phase: str
    gamma_in: float
    gamma_out: float
    iterations: int
    time_s: float
    status: str

    def to_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True, eq=False)
class AlternateResult:
    """Outcome of :func:`alternate`.

    ``gamma`` is the floating-point ``max_j ||T_j(theta)||``; ``lmi_gamma`` the level at which
    the LMI path's last ``P`` passed the floating-point check, when the last improvement came
    from it, and ``lmi_proven`` whether that certificate was then proven in ball arithmetic
    (:func:`.convex_concave.prove_iterate`).
    """

    theta: np.ndarray
    gamma: float
    handovers: tuple[Handover, ...]
    phase_iterations: dict
    time_s: float
    status: str
    fixed_in_lmi: tuple[str, ...] = ()
    lmi_gamma: float | None = None
    lmi_proven: bool | None = None


# ====================================================================== LMI data
def _fixed_indices(problem: TuningProblem, pairs) -> list[int]:
    """Parameters whose basis matrices meet a nonzero ``D22`` in some channel."""
    fixed = set()
    for ch, (M0, Ms) in zip(problem.channels, pairs):
        if not ch.has_d22:
            continue
        for i in range(Ms.shape[0]):
            if np.any(np.abs(Ms[i]) @ np.abs(ch.D22) > 0):
                fixed.add(i)
    return sorted(fixed)


def lmi_problem(problem: TuningProblem, theta: Sequence[float]
                ) -> tuple[AffineLftProblem, list[int]]:
    """The affine channels of ``problem`` at ``theta``, and the parameters held fixed.

    Raises
    ------
    StructureError
        When a block is not affine in its parameters (no ``affine()``), or when ``D22`` couples
        the constant part of the controller in a way that no fixing of parameters removes.
    """
    s = problem.structure
    theta = np.asarray(theta, float)
    pairs = []
    for ch in problem.channels:
        aff = ch.affine(s)
        if aff is None:
            raise StructureError(f"channel {ch.name!r}: a block of the structure is not affine "
                                 "in its parameters; the LMI path needs affine blocks")
        pairs.append(aff)
    fixed = _fixed_indices(problem, pairs)
    lower = np.array(s.lower, float)
    upper = np.array(s.upper, float)
    chans = []
    for ch, (M0, Ms) in zip(problem.channels, pairs):
        Ms = np.array(Ms, float)
        M0f = np.array(M0, float)
        Bt, D12t = ch.B2, ch.D12
        if ch.has_d22:
            for i in fixed:
                M0f = M0f + theta[i] * Ms[i]
                Ms[i] = 0.0
            if np.any(np.abs(Ms).sum(axis=0) @ np.abs(ch.D22) > 0):
                raise StructureError(f"channel {ch.name!r}: D22 couples parameters that "
                                     "cannot be held fixed")
            L = np.linalg.inv(np.eye(M0f.shape[0]) - M0f @ ch.D22)
            Bt, D12t = ch.B2 @ L, ch.D12 @ L
        n_K = ch.assembly.n_states
        chans.append(AffineChannel(ch.name, ch.A, Bt, ch.C2, ch.B1, ch.C1, D12t, ch.D21, ch.D11,
                                   np.ones(ch.A.shape[0]), M0f, Ms, n_K))
    lower[fixed] = theta[fixed]
    upper[fixed] = theta[fixed]
    return AffineLftProblem(tuple(chans), lower, upper, problem.parameter_names), fixed


# ====================================================================== phases
def _lmi_phase(problem: TuningProblem, theta: np.ndarray, opts: ConvexConcaveOptions,
               progress, round_: int
               ) -> tuple[np.ndarray, float, LmiPathResult | None, str, AffineLftProblem]:
    aff, fixed = lmi_problem(problem, theta)

    def cb(d: dict) -> None:
        if progress:
            progress(f"  lmi       round {round_} step {d['iteration']:3d}: gamma "
                     f"{d['gamma']:.9g}  ({d['step_time']:.3f} s, {d['status']})")

    try:
        res = convex_concave(aff, theta, opts, callback=cb)
    except (SolverError, StabilizationError) as exc:
        log.info("LMI phase not run: %s", exc)
        return theta, problem.objective(theta), None, f"not run: {exc}", aff
    th = np.asarray(res.theta, float)
    return th, problem.objective(th), res, res.stopped, aff


def _line_search(problem: TuningProblem, theta: np.ndarray, idx: Sequence[int], evals: int
                 ) -> tuple[np.ndarray, int]:
    """Golden-section search on each parameter in ``idx`` (bounded); keep only decreases."""
    s = problem.structure
    th = theta.copy()
    f0 = problem.objective(th)
    used = 0
    for i in idx:
        lo, hi = float(s.lower[i]), float(s.upper[i])
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
            continue

        def f(v, i=i):
            t = th.copy()
            t[i] = v
            val = problem.objective(t)
            return val if math.isfinite(val) else 1e300

        r = minimize_scalar(f, bounds=(lo, hi), method="bounded",
                            options={"maxiter": evals, "xatol": 1e-9 * (hi - lo)})
        used += int(r.nfev)
        if r.fun < f0:
            th[i] = float(r.x)
            f0 = float(r.fun)
    return th, used


def alternate(problem: TuningProblem, theta0: Sequence[float] | None = None,
              options: AlternateOptions | None = None,
              progress: Callable[[str], None] | None = None) -> AlternateResult:
    """Alternate nonsmooth and LMI phases from ``theta0`` (module docstring).

    Parameters
    ----------
    problem : TuningProblem
    theta0 : sequence of float, optional
        Start (default: the structure's initial values). Need not be stabilizing.
    options : AlternateOptions
    progress : callable, optional
        Receives one line per LMI step and per phase.

    Raises
    ------
    StabilizationError
        When no stabilizing point is found.
    """
    opts = options or AlternateOptions()
    t0 = time.monotonic()
    deadline = None if opts.time_limit is None else t0 + opts.time_limit
    s = problem.structure
    theta = s.initial() if theta0 is None else s.clip(theta0)
    handovers: list[Handover] = []
    counts = {"lmi": 0, "nonsmooth": 0, "stabilization": 0, "line_search": 0}
    fixed_names: tuple[str, ...] = ()
    lmi_gamma = None
    lmi_proven = None

    def remaining() -> float | None:
        return None if deadline is None else max(1e-3, deadline - time.monotonic())

    def say(line: str) -> None:
        log.info(line)
        if progress:
            progress(line)

    def nonsmooth_phase(th: np.ndarray, rnd: int) -> np.ndarray:
        g_in = problem.objective(th)
        tl = remaining()
        ns = opts.nonsmooth if tl is None else replace(
            opts.nonsmooth, time_limit=min(tl, opts.nonsmooth.time_limit or tl))
        r = minimize(problem, th, ns, raise_unstable=False)
        counts["nonsmooth"] += r.iterations
        counts["stabilization"] += r.stab_iterations
        out = np.asarray(r.theta, float) if r.stable and r.gamma <= g_in else th
        g_out = problem.objective(out)
        handovers.append(Handover(rnd, "nonsmooth", g_in, g_out, r.iterations, r.time_s,
                                  r.status))
        say(f"  nonsmooth round {rnd}: gamma {g_in:.9g} -> {g_out:.9g}  ({r.iterations} "
            f"iterations, {r.time_s:.2f} s, {r.status})")
        return out

    # ---- a stabilizing start
    if opts.mode == "nonsmooth" or (opts.mode == "alternate" and opts.first == "nonsmooth"):
        theta = nonsmooth_phase(theta, 0)
    if not math.isfinite(problem.objective(theta)):
        th, alpha, it = stabilize(problem, theta, opts.nonsmooth)
        counts["stabilization"] += it
        if not (alpha < 0 and math.isfinite(problem.objective(th))):
            raise StabilizationError(f"problem {problem.name!r}: no stabilizing start "
                                     f"(spectral abscissa {alpha:.6g} after {it} iterations)")
        theta = th
    gamma = problem.objective(theta)
    status = "converged"
    if opts.mode != "nonsmooth":
        for rnd in range(1, opts.max_rounds + 1):
            if deadline is not None and time.monotonic() >= deadline:
                status = "time limit"
                break
            g_start = gamma
            # ---- LMI phase (parameters with feedthrough held, then line-searched)
            tl = remaining()
            lopts = opts.lmi if tl is None else replace(
                opts.lmi, time_limit=min(tl, opts.lmi.time_limit or tl))
            t1 = time.monotonic()
            try:
                th, g, res, st, aff = _lmi_phase(problem, theta, lopts, progress, rnd)
            except StructureError as exc:
                say(f"  lmi       round {rnd}: not applicable ({exc})")
                status = f"lmi not applicable: {exc}"
                break
            its = res.n_steps if res is not None else 0
            counts["lmi"] += its
            if g <= gamma:
                theta, gamma = th, g
                lmi_gamma = res.gamma if res is not None else None
                # the LMI path's own last certificate, proven in ball arithmetic
                lmi_proven = (prove_iterate(aff, res.theta, res.P, res.gamma)
                              if res is not None else None)
            handovers.append(Handover(rnd, "lmi", g_start, gamma, its,
                                      time.monotonic() - t1, st))
            say(f"  lmi       round {rnd}: gamma {g_start:.9g} -> {gamma:.9g}  ({its} steps, "
                f"{time.monotonic() - t1:.2f} s, {st})")
            _, fixed = lmi_problem(problem, theta)
            fixed_names = tuple(problem.parameter_names[i] for i in fixed)
            if fixed and opts.parameter_search:
                g_in = gamma
                t2 = time.monotonic()
                th, n_eval = _line_search(problem, theta, fixed, opts.line_search_evals)
                counts["line_search"] += n_eval
                g = problem.objective(th)
                if g < gamma:
                    theta, gamma = th, g
                    lmi_gamma = lmi_proven = None
                handovers.append(Handover(rnd, "parameter line search", g_in, gamma, n_eval,
                                          time.monotonic() - t2, f"{list(fixed_names)}"))
                say(f"  line search round {rnd} on {list(fixed_names)}: gamma {g_in:.9g} -> "
                    f"{gamma:.9g}")
            lmi_gain = g_start - gamma
            if opts.mode == "lmi":
                if lmi_gain <= opts.tol * g_start:
                    break
                continue
            # ---- nonsmooth phase
            g_mid = gamma
            theta = nonsmooth_phase(theta, rnd)
            gamma = problem.objective(theta)
            if gamma < g_mid:
                lmi_gamma = lmi_proven = None
            if g_start - gamma <= opts.tol * g_start:
                break
        else:
            status = "round cap"
    return AlternateResult(theta, float(gamma), tuple(handovers), counts,
                           time.monotonic() - t0, status, fixed_names, lmi_gamma, lmi_proven)


# ====================================================================== methods
def _gamma_full(problem: TuningProblem, extra: dict, options) -> None:
    """Add ``gamma_full`` (None when not trustworthy) and its details to ``extra``."""
    if not options.extra.get("gamma_full", True):
        return
    from .fullorder import gamma_full

    try:
        b = gamma_full(problem.channel_plants(),
                       time_limit=options.extra.get("gamma_full_time_limit", 60.0))
    except (LmiCodesignError, ValueError, np.linalg.LinAlgError) as exc:
        extra["gamma_full"] = None
        extra["gamma_full_reason"] = f"not computed: {exc}"
        return
    extra["gamma_full"] = b.value
    extra["gamma_full_estimate"] = b.gamma
    extra["gamma_full_trustworthy"] = b.trustworthy
    extra["gamma_full_reason"] = b.reason


def _run(problem: TuningProblem, options, progress, mode: str):
    from .multistart import run_starts, start_point
    from .result import make_result

    t0 = time.monotonic()
    extra_opts = dict(options.extra)
    lmi_opts = extra_opts.get("lmi_options") or ConvexConcaveOptions()
    alt_total = options.time_limit
    history = []
    candidates = []  # (gamma, index, theta)
    if mode == "alternate":
        # the nonsmooth method's starts (same seeds), then alternation from the best ones
        ns_opts = options if options.time_limit is None else replace(
            options, time_limit=0.5 * options.time_limit)
        starts = run_starts(problem, ns_opts, progress)
        history = [r.to_dict() for r in starts]
        ok = sorted((r for r in starts if r.stable and math.isfinite(r.gamma)),
                    key=lambda r: (r.gamma, r.index))
        if not ok:
            raise StabilizationError(f"problem {problem.name!r}: no start stabilized")
        n_alt = int(extra_opts.get("alternate_starts", 1))
        # from each selected start two chains: nonsmooth first (from its nonsmooth result,
        # so never worse than the "nonsmooth" method) and LMI first (from the start itself:
        # the LMI path often reaches another local minimum)
        seeds = []
        for r in ok[:max(1, n_alt)]:
            seeds.append((r.index, np.asarray(r.theta, float), "nonsmooth"))
            if extra_opts.get("lmi_first", True):
                seeds.append((r.index, np.asarray(r.theta0, float), "lmi"))
    else:
        seeds = [(i, start_point(problem, i, options.seed, options.include_initial), "lmi")
                 for i in range(options.starts)]
    deadline = None if alt_total is None else t0 + alt_total
    results = []
    for k, (idx, th0, first) in enumerate(seeds):
        tl = None if deadline is None else max(1e-3, (deadline - time.monotonic())
                                               / max(1, len(seeds) - k))
        aopts = AlternateOptions(mode="lmi" if mode == "lmi" else "alternate",
                                 time_limit=tl, lmi=lmi_opts, nonsmooth=options.nonsmooth,
                                 tol=float(extra_opts.get("tol", 1e-4)), first=first)
        if progress:
            progress(f"{mode} from start {idx + 1} ({first} phase first)")
        try:
            r = alternate(problem, th0, aopts, progress)
        except StabilizationError as exc:
            if progress:
                progress(f"start {idx + 1}: {exc}")
            continue
        results.append((k, r))
        candidates.append((r.gamma, k, r.theta))
    if not results:
        raise StabilizationError(f"problem {problem.name!r}: method {mode!r} found no "
                                 f"stabilizing start ({len(seeds)} tried)")
    best_gamma, best_k, best_theta = min(candidates, key=lambda c: (c[0], c[1]))
    best = dict(results)[best_k]
    best_idx = seeds[best_k][0]
    extra: dict[str, Any] = {
        "method": mode,
        "first_phase": seeds[best_k][2],
        "phase_iterations": dict(best.phase_iterations),
        "handovers": [h.to_dict() for h in best.handovers],
        "fixed_in_lmi": list(best.fixed_in_lmi),
        "lmi_gamma": best.lmi_gamma,
        "lmi_gamma_proven": best.lmi_proven,
    }
    _gamma_full(problem, extra, options)
    if progress:
        progress(f"best: start {best_idx + 1}, gamma = {best_gamma:.9g}; certifying "
                 f"{len(problem.channels)} channel(s)")
    res = make_result(problem, best_theta, method=mode, certify=options.certify,
                      certify_rtol=options.certify_rtol,
                      certify_time_limit=options.certify_time_limit,
                      iterations=int(sum(best.phase_iterations.values())),
                      time_s=time.monotonic() - t0, seed=options.seed, starts=options.starts,
                      best_start=best_idx, history=history, status=best.status, extra=extra,
                      progress=progress)
    gf = extra.get("gamma_full")
    if gf:
        gap = res.gamma / gf - 1.0
        res = replace(res, extra={**dict(res.extra), "gap": gap})
    return res


def run_alternate(problem: TuningProblem, options, progress=None):
    """The ``"alternate"`` method: nonsmooth multistart, then alternation from the best start.

    From the best start (``options.extra["alternate_starts"]`` starts) two chains run:
    nonsmooth first from its nonsmooth result, and LMI first from the start itself
    (``extra["lmi_first"]``, default True); the better one is kept. The first chain makes the
    result never worse than the ``"nonsmooth"`` method with the same options and seeds
    (without a time limit: with one, the multistart gets half of it).
    """
    return _run(problem, options, progress, "alternate")


def run_lmi(problem: TuningProblem, options, progress=None):
    """The ``"lmi"`` method: from each seeded start, stabilization then the LMI path alone."""
    return _run(problem, options, progress, "lmi")


register_method("lmi", run_lmi)
register_method("alternate", run_alternate, default=True)

"""The ``"alternate"`` and ``"lmi"`` tuning methods (registered for ``lmi-codesign tune``).

``"alternate"`` (the default): the seeded nonsmooth multistart of :mod:`.multistart`, then the
alternation of :mod:`.alternate` from the best start's result -- LMI phase first, stopped after
a few steps when it does not beat that result (so a problem where the LMI path does not pay
costs a handful of steps), nonsmooth phase after every LMI phase that moved the point. The
result is never worse than the ``"nonsmooth"`` method with the same options and seeds.
``"lmi"``: from every start, stabilization then the LMI path alone.

Options: :class:`.multistart.TuneOptions` (starts, seeds, budgets, certification), whose
``method_options`` is a :class:`MethodOptions` for these two methods (None: its defaults):
which starts are alternated, the LMI path's options, the alternation's rounds and tolerance, and
whether the full-order bound is computed. Every budget is an iteration count;
``TuneOptions.time_limit`` is a safety stop, and a run it ends says so in ``status`` and
``extra["safety_stops"]``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..errors import LmiCodesignError, StabilizationError, StructureError
from . import register_method
from .alternate import AlternateOptions, alternate
from .lmi_path.convex_concave import ConvexConcaveOptions
from .bounds.fullorder import gamma_full
from .nonsmooth.multistart import run_starts, scaled_restarts, start_point
from .problem import TuningProblem
from .result import make_result
from .tolerances import MIN_TIME_LIMIT

__all__ = ["MethodOptions", "run_alternate", "run_lmi"]

#: A later chain's alternation seed within this distance of a seed an earlier chain alternated
#: (max-norm, relative to ``max(1, ||theta||_inf)``), at no lower gamma (beyond the rounds'
#: ``tol``), where that alternation did not lower gamma by more than ``tol``, is not alternated
#: again (:func:`_repeats`): the two chains' starts often end at the same point (TF2: the same
#: bits; NN2, EB3, AC4, DIS2 within 1e-5 relative, COMPleib 3 starts seed 1), and an alternation
#: from it repeats the same unproductive LMI phase (0.44 s of TF2's 2.1 s).
REPEAT_SEED_RTOL = 1e-5


@dataclass(frozen=True)
class MethodOptions:
    """Options of the ``"alternate"`` and ``"lmi"`` methods beyond :class:`.TuneOptions`.

    Every default is here (those of the alternation are :class:`.AlternateOptions`').

    Parameters
    ----------
    alternate_starts : int
        ``"alternate"``: alternate from the best ``k`` nonsmooth starts [1].
    lmi_first : bool
        ``"alternate"``: also run an LMI-first chain from the best start's initial point
        [False].
    lmi_options : ConvexConcaveOptions
        Options of every LMI phase [``AlternateOptions().lmi``].
    max_rounds : int
        Rounds of LMI and nonsmooth phases per chain [``AlternateOptions.max_rounds``].
    tol : float
        Relative decrease of gamma that continues the rounds [``AlternateOptions.tol``].
    gamma_full : bool
        Compute the full-order bound as the gap reference of the result [True].
    gamma_full_time_limit : float or None
        Safety stop of that computation in seconds [60].
    quasi_newton_chain : bool
        ``"alternate"`` with the modified-Newton metric (``NonsmoothOptions.second_order``):
        also run the whole chain (multistart, alternation from its best starts) with HIFOO's
        BFGS metric from the same starts, and keep the better result [True]. The two metrics
        reach different local minima from the same starts and neither is better on every
        problem (COMPleib, 3 starts, seed 1: modified Newton AC12 0.311 against 1.228; BFGS
        ROC8 3.39 against 4.20, ROC10 0.0764 against 0.0916, HE2 3.90 against 4.25); about
        twice the CPU of one chain.
    gain_scales : tuple of float
        ``"alternate"``: after the chains, a local run from the best start's result scaled
        away from the box centre by each factor, where the closed loop there is stable
        (:func:`.multistart.scaled_restarts`); one whose result beats every result so far is
        alternated too [(10.0,)]. DIS2 (3 starts, seed 1): every start ends at the local minimum
        1.05477 (``||K|| = 8.3``), the restart from 10 times it at 1.0227.
    """

    alternate_starts: int = 1
    lmi_first: bool = False
    lmi_options: ConvexConcaveOptions = field(default_factory=lambda: AlternateOptions().lmi)
    max_rounds: int = AlternateOptions.max_rounds
    tol: float = AlternateOptions.tol
    gamma_full: bool = True
    gamma_full_time_limit: float | None = 60.0
    quasi_newton_chain: bool = True
    gain_scales: tuple[float, ...] = (10.0,)

    def __post_init__(self) -> None:
        def bad(what: str, found) -> StructureError:
            return StructureError(f"method options: expected {what}, found {found!r}")

        for name in ("alternate_starts", "max_rounds"):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < 1:
                raise bad(f"{name} >= 1 (an integer)", v)
        if not isinstance(self.lmi_options, ConvexConcaveOptions):
            raise bad("lmi_options as ConvexConcaveOptions", type(self.lmi_options).__name__)
        if not self.tol > 0:
            raise bad("tol > 0", self.tol)
        if not isinstance(self.gain_scales, (tuple, list)):
            raise bad("gain_scales as a tuple of factors", self.gain_scales)
        scales = tuple(self.gain_scales)
        if not all(isinstance(c, (int, float)) and not isinstance(c, bool)
                   and math.isfinite(c) and c > 0 and c != 1 for c in scales):
            raise bad("gain_scales as finite positive factors other than 1", self.gain_scales)
        object.__setattr__(self, "gain_scales", tuple(float(c) for c in scales))
        if self.gamma_full_time_limit is not None and not self.gamma_full_time_limit > 0:
            raise bad("a positive gamma_full_time_limit (or None)", self.gamma_full_time_limit)


def _method_options(options) -> MethodOptions:
    """``options.method_options``, checked (None: the defaults)."""
    mo = getattr(options, "method_options", None)
    if mo is None:
        return MethodOptions()
    if not isinstance(mo, MethodOptions):
        raise StructureError(f"tune options: the \"alternate\" and \"lmi\" methods expect "
                             f"method_options as MethodOptions, found {type(mo).__name__}")
    return mo


def _gamma_full(problem: TuningProblem, extra: dict, mopts: MethodOptions) -> None:
    """Add ``gamma_full`` (None when not trustworthy) and its details to ``extra``."""
    if not mopts.gamma_full:
        return
    try:
        b = gamma_full(problem.channel_plants(), time_limit=mopts.gamma_full_time_limit)
    except (LmiCodesignError, ValueError, np.linalg.LinAlgError) as exc:
        extra["gamma_full"] = None
        extra["gamma_full_reason"] = f"not computed: {exc}"
        return
    extra["gamma_full"] = b.value
    extra["gamma_full_estimate"] = b.gamma
    extra["gamma_full_trustworthy"] = b.trustworthy
    extra["gamma_full_reason"] = b.reason


def _alternate_seeds(problem: TuningProblem, options, progress, mopts: MethodOptions,
                     stabilized: list | None = None):
    """The nonsmooth multistart and the alternation's seeds from its best results:
    ``(seeds, fallback, history, safety, stabilized)``, the last the starts' stabilization
    outcomes (``stabilized``: those of an earlier chain, reused)."""
    starts = run_starts(problem, options, progress, stabilized)
    history = [r.to_dict() for r in starts]
    safety = [f"start {r.index + 1}" for r in starts if r.status == "time limit"]
    ok = sorted((r for r in starts if r.stable and math.isfinite(r.gamma)),
                key=lambda r: (r.gamma, r.index))
    if not ok:
        raise StabilizationError(f"problem {problem.name!r}: none of the {options.starts} "
                                 f"starts (seed {options.seed}) found stabilizing "
                                 f"parameters; statuses: "
                                 f"{sorted({r.status for r in starts})}")
    seeds = []
    for r in ok[:mopts.alternate_starts]:
        # from the nonsmooth result: the rounds start with the LMI phase
        seeds.append((r.index, np.asarray(r.theta, float), "lmi", "its nonsmooth result"))
        if mopts.lmi_first:
            seeds.append((r.index, np.asarray(r.theta0, float), "lmi", "its start point"))
    fallback = (ok[0].gamma, ok[0].index, np.asarray(ok[0].theta, float))
    return seeds, fallback, history, safety, [r.stabilized for r in starts]


def _chain_options(options, mopts: MethodOptions) -> list:
    """The options of each chain of the ``"alternate"`` method: the given ones, and with
    ``quasi_newton_chain`` (when those use the modified-Newton metric) the same with HIFOO's
    BFGS metric."""
    chains = [options]
    if mopts.quasi_newton_chain and options.nonsmooth.second_order:
        chains.append(replace(options, nonsmooth=replace(options.nonsmooth,
                                                         second_order=False)))
    return chains


def _alternate_chains(problem: TuningProblem, options, progress, mopts: MethodOptions,
                      t0: float, safety: list[str]):
    """Every chain of the ``"alternate"`` method (:func:`_chain_options`): its multistart
    and its alternation from its best starts, then the scaled restarts
    (:func:`_scaled_restarts`). Returns ``(seeds, fallback, results, history)`` over the
    chains (the results' seed numbers count across them); raises
    :class:`StabilizationError` only when no chain found a stabilizing start."""
    seeds: list = []
    results: list = []
    history: list[dict] = []
    fallback = None
    errors = []
    bests = []
    done: list[tuple] = []      # (seed theta, gamma there, gamma of its alternation)
    stab = None
    chains = _chain_options(options, mopts)
    for c, opts in enumerate(chains):
        label = "modified-Newton" if opts.nonsmooth.second_order else "BFGS"
        if progress and len(chains) > 1:
            progress(f"chain {c + 1}/{len(chains)}: {label} metric")
        if options.time_limit is not None:
            left = max(MIN_TIME_LIMIT, options.time_limit - (time.monotonic() - t0))
            opts = replace(opts, time_limit=left / (len(chains) - c))
        tc = time.monotonic()
        try:
            # the chains differ in the H-infinity phase only: the first chain's stabilization
            # of each start serves the others
            sd, fb, hist, sf, stab = _alternate_seeds(problem, opts, progress, mopts, stab)
        except StabilizationError as exc:
            # no start stabilized: the other chains' stabilization is the same, and fails too
            errors.append(str(exc))
            break
        safety += sf
        history += [{**h, "chain": label} for h in hist]
        sd = [(i, th, first, f"{what}, {label}") for i, th, first, what in sd]
        sd = [x for x in sd if not _repeats(problem, x, done, mopts.tol, progress)]
        rs = _run_seeds(problem, opts, progress, "alternate", sd, tc, mopts, safety)
        done += [(sd[k][1], r.handovers[0].gamma_in if r.handovers else r.gamma, r.gamma)
                 for k, r in rs]
        results += [(k + len(seeds), r) for k, r in rs]
        seeds += sd
        bests.append((opts, label, fb))
        if fallback is None or fb[0] < fallback[0]:
            fallback = fb
    if fallback is None:
        raise StabilizationError("; ".join(errors))
    for cand in _scaled_restarts(problem, progress, mopts, bests, seeds, results, history,
                                 safety):
        fallback = min(fallback, cand, key=lambda f: f[0])
    return seeds, fallback, results, history


def _repeats(problem: TuningProblem, seed: tuple, done: list[tuple], tol: float,
             progress) -> bool:
    """Whether the alternation ``seed`` ``(index, theta, first, what)`` repeats one in
    ``done`` (:data:`REPEAT_SEED_RTOL`): a seed within that distance of a seed already
    alternated, at no lower gamma, whose alternation lowered gamma by at most ``tol``
    (relative); that alternation's result stands for it."""
    th = np.asarray(seed[1], float)
    g = problem.objective(th)
    for th0, g0, g1 in done:
        near = np.max(np.abs(th - th0), initial=0.0) <= REPEAT_SEED_RTOL * max(
            1.0, float(np.max(np.abs(th0), initial=0.0)))
        if near and g >= g0 * (1.0 - tol) and g0 - g1 <= tol * abs(g0):
            if progress:
                progress(f"alternate from start {seed[0] + 1} ({seed[3]}): skipped, the point "
                         f"an earlier chain alternated without improvement (gamma {g:.9g})")
            return True
    return False


def _scaled_restarts(problem: TuningProblem, progress, mopts: MethodOptions, bests: list,
                     seeds: list, results: list, history: list[dict],
                     safety: list[str]) -> list[tuple]:
    """After every chain (so that the chains' own runs are those without it): from the best
    start over the chains (the first chain's on a tie), with that chain's options, the
    restarts of :func:`.multistart.scaled_restarts`; one whose nonsmooth result beats every
    result so far is alternated too (appended to ``seeds`` and ``results``) and returned as a
    fallback candidate ``(gamma, index, theta)``. The chains' results stay candidates: never
    worse than without the restarts. One restart, not one per chain: on AC4 a restart that
    returns to the same minimum costs a quarter of the chains' CPU."""
    cands = []
    first = min(range(len(bests)), key=lambda c: (bests[c][2][0], c))   # first chain on a tie
    opts, label, (_, idx, theta) = bests[first]
    rs = scaled_restarts(problem, opts, theta, mopts.gain_scales, progress,
                         origin=f"start {idx + 1} ({label})")
    history += [{**r.to_dict(), "chain": label, "restart_from": idx} for r in rs]
    safety += [f"restart {r.index + 1}" for r in rs if r.status == "time limit"]
    for r in rs:
        so_far = min([b[2][0] for b in bests] + [res.gamma for _, res in results])
        if not (r.stable and math.isfinite(r.gamma) and r.gamma < so_far):
            continue
        cands.append((r.gamma, r.index, np.asarray(r.theta, float)))
        sd = [(r.index, np.asarray(r.theta, float), "lmi",
               f"its nonsmooth result (scaled restart), {label}")]
        rr = _run_seeds(problem, opts, progress, "alternate", sd, time.monotonic(), mopts,
                        safety)
        results += [(k + len(seeds), x) for k, x in rr]
        seeds += sd
    return cands


def _run_seeds(problem: TuningProblem, options, progress, mode: str, seeds, t0: float,
               mopts: MethodOptions, safety: list[str]) -> list:
    """The alternation (or the LMI path alone) from every seed, each with its share of the
    time left: ``[(k, AlternateResult)]`` for the seeds with a stabilizing start."""
    deadline = None if options.time_limit is None else t0 + options.time_limit
    results = []
    for k, (idx, th0, first, what) in enumerate(seeds):
        tl = None if deadline is None else max(MIN_TIME_LIMIT, (deadline - time.monotonic())
                                               / max(1, len(seeds) - k))
        aopts = AlternateOptions(mode="lmi" if mode == "lmi" else "alternate",
                                 time_limit=tl, lmi=mopts.lmi_options,
                                 nonsmooth=options.nonsmooth, tol=mopts.tol,
                                 max_rounds=mopts.max_rounds, first=first,
                                 verbose=bool(getattr(options, "verbose", False)))
        if progress:
            progress(f"{mode} from start {idx + 1} ({what})")
        try:
            r = alternate(problem, th0, aopts, progress)
        except StabilizationError as exc:
            if progress:
                progress(f"start {idx + 1}: {exc}")
            continue
        safety += [f"start {idx + 1}: {s}" for s in r.safety_stops]
        results.append((k, r))
    return results


def _best_extra(best, mode: str, safety: list[str]) -> tuple[dict[str, Any], str]:
    """The result's ``extra`` entries of the best run and its status."""
    extra: dict[str, Any] = {"method": mode, "safety_stops": list(safety)}
    if best is not None:
        extra.update({
            "phase_iterations": dict(best.phase_iterations),
            "handovers": [h.to_dict() for h in best.handovers],
            "fixed_in_lmi": list(best.fixed_in_lmi),
            "lmi_gamma": best.lmi_gamma,
            "lmi_gamma_proven": best.lmi_proven,
        })
        status = best.status
    else:
        status = "converged"
    if safety:
        status = f"time limit (safety stop: {len(safety)} phase(s))"
    return extra, status


def _run(problem: TuningProblem, options, progress, mode: str):
    """The ``mode`` method: seeds, a run from each, the best one certified."""
    t0 = time.monotonic()
    mopts = _method_options(options)
    history: list[dict] = []
    safety: list[str] = []
    if mode == "alternate":
        seeds, fallback, results, history = _alternate_chains(problem, options, progress,
                                                              mopts, t0, safety)
    else:
        seeds = [(i, start_point(problem, i, options.seed, options.include_initial), "lmi",
                  "its start point") for i in range(options.starts)]
        fallback = None
        results = _run_seeds(problem, options, progress, mode, seeds, t0, mopts, safety)
    if not results and fallback is None:
        raise StabilizationError(f"problem {problem.name!r}: method {mode!r} found no "
                                 f"stabilizing start ({len(seeds)} tried)")
    cands = [(r.gamma, k, r.theta) for k, r in results]
    if fallback is not None:
        cands.append((fallback[0], len(seeds), fallback[2]))
    best_gamma, best_k, best_theta = min(cands, key=lambda c: (c[0], c[1]))
    best = dict(results).get(best_k)
    best_idx = seeds[best_k][0] if best_k < len(seeds) else fallback[1]
    extra, status = _best_extra(best, mode, safety)
    _gamma_full(problem, extra, mopts)
    if progress:
        progress(f"best: start {best_idx + 1}, gamma = {best_gamma:.9g}; certifying "
                 f"{len(problem.channels)} channel(s)")
    iters = int(sum(best.phase_iterations.values())) if best is not None else 0
    res = make_result(problem, best_theta, method=mode, certify=options.certify,
                      certify_rtol=options.certify_rtol,
                      certify_time_limit=options.certify_time_limit, iterations=iters,
                      time_s=time.monotonic() - t0, seed=options.seed, starts=options.starts,
                      best_start=best_idx, history=history, status=status, extra=extra,
                      progress=progress)
    gf = extra.get("gamma_full")
    if gf:
        res = replace(res, extra={**dict(res.extra), "gap": res.gamma / gf - 1.0})
    return res


def run_alternate(problem: TuningProblem, options, progress=None):
    """The ``"alternate"`` method (module docstring)."""
    return _run(problem, options, progress, "alternate")


def run_lmi(problem: TuningProblem, options, progress=None):
    """The ``"lmi"`` method: from each seeded start, stabilization then the LMI path alone."""
    return _run(problem, options, progress, "lmi")


register_method("lmi", run_lmi)
register_method("alternate", run_alternate, default=True)

"""ELMO co-design: multi-start synthesis, nesting, certification on the full model, Pareto front.

Pipeline for one strategy (:func:`design_strategy`):

1. **Search** on a modal truncation of the design plant (:mod:`.reduce`), from seeded starts:
   the warm starts (a simpler strategy's design embedded with the extra gains at 0, see
   :func:`~.strategies.embed_theta`), the rigid-body PID start, then random starts. Each start
   runs the nonsmooth optimizer (:func:`lmi_codesign.synthesis.nonsmooth.minimize`, or any
   function with its signature passed as ``local_solver``).
2. **Selection and polish on the full model**: every candidate (including the warm starts
   themselves) is evaluated on the full plant; the best is refined there for a few iterations.
   The nonsmooth optimizer only accepts descent steps, so the result is never worse than the
   best candidate -- in particular never worse than the embedded simpler design, which gives
   ``gamma_II <= gamma_I`` and ``gamma_IV <= gamma_III`` in floating point.
3. **Certification** of every channel closed loop of the full model with
   :func:`lmi_codesign.certify.certify_system` (proven ``gamma_lo <= ||T_j|| <= gamma_hi``);
   gamma_perf's interval is ``[max_j lo_j, max_j hi_j]``. If the certified upper bound of the
   richer strategy exceeds the simpler one's, the embedded simpler design (a valid design of
   the richer structure with the same closed loops) is certified and used instead, so that the
   nesting holds for the *certified* bounds too (reported as ``fallback``).

Payload mass, two ways: the paper's single formulation (the mass ``delta`` tuned in the
augmented controller against the ``W_Delta`` channel) gives ``payload_mass``; the trade-off
(:func:`pareto_front`) re-tunes the controller at fixed masses across [60, 70] kg and
certifies each, giving the best certified gamma_perf per mass and the largest grid mass whose
certified gamma_perf is ``<= target``.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import numpy as np

from ..errors import StructureError
from ..systems import System
from .strategies import ElmoDesignOptions, StrategyConfig, embed_theta, strategy_config

__all__ = ["CodesignOptions", "ChannelBound", "StrategyDesign", "design_strategy",
           "certify_design", "ParetoPoint", "ParetoFront", "pareto_front", "design_all"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CodesignOptions:
    """Options of the co-design run.

    Parameters
    ----------
    starts : int
        Random starts per strategy, besides the warm and rigid-body starts [3].
    seed : int
        Seed of the random starts [0].
    time_limit : float
        Wall-clock budget of the search per strategy [s] [60].
    max_iter : int
        Iteration cap per start [150].
    polish_iter : int
        Iterations of the refinement on the full model [20].
    polish_time : float
        Time limit of the refinement [s] [25].
    reduced_hz : float or None
        Modes kept in the search model [Hz] [30]; None searches on the full model (slow).
        Every candidate is re-evaluated on the full model, which decides.
    certify_rtol : float
        Target tightness of each certified interval [1e-5].
    certify_time : float
        Time limit of one certification [s] [60].
    certify_fallbacks : int
        When the selected design cannot be certified, how many next-best distinct candidates
        are certified in turn (the first certified one is kept) [2].
    stability_margin : float
        Candidates whose closed-loop spectral abscissa exceeds ``-stability_margin`` [rad/s]
        are rejected [1e-4]: near-marginal loops (an almost cancelled pole at 0, e.g. an
        integral gain driven to 0) have finite norms but cannot be certified.
    pareto_masses : int
        Number of masses of the trade-off grid over the mass range (0 disables) [4].
    pareto_time : float
        Search time per Pareto mass [s] [10].
    target : float
        gamma_perf target for the largest admissible mass [1.05].
    """

    starts: int = 3
    seed: int = 0
    time_limit: float = 60.0
    max_iter: int = 150
    polish_iter: int = 20
    polish_time: float = 25.0
    reduced_hz: float | None = 30.0
    certify_rtol: float = 1e-5
    certify_time: float = 60.0
    stability_margin: float = 1e-4
    certify_fallbacks: int = 2
    pareto_masses: int = 4
    pareto_time: float = 10.0
    target: float = 1.05

    def __post_init__(self) -> None:
        ints = {"starts": 0, "max_iter": 1, "polish_iter": 0, "pareto_masses": 0,
                "certify_fallbacks": 0}
        for name, lo in ints.items():
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < lo:
                raise StructureError(f"co-design options: {name} must be an integer >= {lo}, "
                                     f"found {v!r}")
        if self.pareto_masses == 1:
            raise StructureError("co-design options: pareto_masses must be 0 or >= 2, found 1")
        for name in ("time_limit", "polish_time", "certify_rtol", "certify_time",
                     "pareto_time", "target", "stability_margin"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise StructureError(f"co-design options: {name} must be positive and finite, "
                                     f"found {getattr(self, name)!r}")
        if self.reduced_hz is not None and not self.reduced_hz > 0:
            raise StructureError(f"co-design options: reduced_hz must be positive or None, "
                                 f"found {self.reduced_hz!r}")


@dataclass(frozen=True, eq=False)
class ChannelBound:
    """Certified interval of one channel of the full model."""

    name: str
    gamma_lo: float | None
    gamma_hi: float | None
    certified: bool
    stable: bool | None
    estimate: float
    peak_frequency: float
    time_s: float
    reason: str

    def to_dict(self) -> dict:
        return {"name": self.name, "gamma_lo": self.gamma_lo, "gamma_hi": self.gamma_hi,
                "certified": self.certified, "stable": self.stable,
                "estimate": _num(self.estimate), "peak_frequency": _num(self.peak_frequency),
                "time_s": self.time_s, "reason": self.reason}


def _num(x):
    if x is None:
        return None
    x = float(x)
    return None if math.isnan(x) else ("inf" if math.isinf(x) else x)


@dataclass(frozen=True, eq=False)
class StrategyDesign:
    """A certified design of one strategy (search on the reduced model, proof on the full one).

    Attributes
    ----------
    strategy : str
    config : StrategyConfig
        Full-model configuration (the one certified).
    theta : ndarray
        Tuned parameters (design units, see :mod:`.strategies`).
    values : dict
        Tuned values by name.
    gamma : float
        Floating-point gamma_perf on the full model.
    channels : tuple of ChannelBound
    gamma_lo, gamma_hi : float or None
        Certified interval of gamma_perf (``gamma_hi`` None if a channel is not certified).
    certified : bool
    payload_mass : float
        Co-designed payload mass [kg].
    starts : tuple of dict
        One summary per start (kind, seed, reduced gamma, full gamma, status, iterations, time).
    synthesis_time, certification_time : float
    warm_start : str or None
        Strategy whose design was embedded as a start.
    fallback : bool
        True when the embedded simpler design was kept (nesting of the certified bounds).
    """

    strategy: str
    config: StrategyConfig
    theta: np.ndarray
    values: dict
    gamma: float
    channels: tuple
    gamma_lo: float | None
    gamma_hi: float | None
    certified: bool
    payload_mass: float
    starts: tuple = ()
    synthesis_time: float = 0.0
    certification_time: float = 0.0
    warm_start: str | None = None
    fallback: bool = False

    @property
    def controller(self) -> System:
        """The augmented controller (design units), blocks and mass parameter."""
        return self.config.structure.controller(self.theta, name=f"K_{self.strategy}")

    def channel(self, name: str) -> ChannelBound:
        for c in self.channels:
            if c.name == name:
                return c
        raise KeyError(name)

    def to_dict(self) -> dict:
        return {"strategy": self.strategy, "gamma": self.gamma, "gamma_lo": self.gamma_lo,
                "gamma_hi": self.gamma_hi, "certified": self.certified,
                "payload_mass": self.payload_mass, "values": dict(self.values),
                "channels": [c.to_dict() for c in self.channels], "starts": list(self.starts),
                "synthesis_time_s": self.synthesis_time,
                "certification_time_s": self.certification_time,
                "warm_start": self.warm_start, "fallback": self.fallback}


LocalSolver = Callable[..., object]


def checked_gamma(problem, theta, margin: float = 0.0) -> float:
    """gamma_perf of ``problem`` at ``theta``, cross-checked at every closed-loop pole frequency.

    Returns ``inf`` when a channel closed loop has a pole with real part ``> -margin``
    (unstable, or too close to the axis to be certified: such designs are not selected).

    :func:`lmi_codesign.norms.hinf_norm` can miss a peak of these stiff, lightly damped loops
    (seen on the tip channel: a level-set crossing lost in the Hamiltonian's eigenvalue
    errors). The largest singular value is therefore also evaluated at ``|Im p|`` and ``|p|`` of
    every closed-loop pole; the max of all is a floating-point *lower* estimate of the norm that
    never misses a resonance. Only the certification proves bounds.
    """
    from ..norms import hinf_norm, sigma_max

    worst = 0.0
    for cl in problem.closed_loops(theta):
        if cl.n_states == 0:
            worst = max(worst, float(np.linalg.norm(cl.D, 2)))
            continue
        p = cl.poles()
        if float(np.max(p.real)) > -margin:
            return math.inf
        h = hinf_norm(cl, rtol=1e-8)
        if not h.stable:
            return math.inf
        ws = np.unique(np.concatenate([np.abs(p.imag), np.abs(p)]))
        vals = [h.value] + [float(sigma_max(cl, float(w))[0]) for w in ws if w > 0]
        worst = max(worst, max(vals))
    return worst


def _default_solver() -> LocalSolver:
    from ..synthesis.nonsmooth import minimize

    return minimize


def _local(problem, theta0, max_iter: int, time_limit: float, solver: LocalSolver):
    from ..synthesis.nonsmooth import NonsmoothOptions

    opts = NonsmoothOptions(max_iter=max_iter, time_limit=max(time_limit, 1e-3))
    return solver(problem, theta0, opts, raise_unstable=False)


def certify_design(config: StrategyConfig, theta: np.ndarray, *, rtol: float = 1e-5,
                   time_limit: float | None = 60.0) -> tuple[tuple[ChannelBound, ...], float]:
    """Certify every channel closed loop of ``config`` (full model) at ``theta``.

    Each channel gets its own certificate
    (:func:`lmi_codesign.certify.certificate.system_certificate`), attached to its
    :class:`ChannelBound` as ``certificate``; gamma_perf's interval is the max over channels.
    Returns ``(bounds, time)``.
    """
    from ..certify.certificate import system_certificate

    t0 = time.monotonic()
    problem = config.problem()
    out = []
    for ch, cl in zip(problem.channels, problem.closed_loops(theta)):
        cert = system_certificate(cl, target_rtol=rtol, time_limit=time_limit)
        b = cert.bound
        cb = ChannelBound(ch.name, b.gamma_lo, b.gamma_hi, bool(b.certified), b.stable,
                          float(b.gamma_hat), float(b.peak_frequency), float(b.time_s), b.reason)
        object.__setattr__(cb, "certificate", cert)
        out.append(cb)
        log.info("certified %s/%s: [%s, %s] (%s, %.1f s)", config.strategy, ch.name,
                 b.gamma_lo, b.gamma_hi, b.reason, b.time_s)
    return tuple(out), time.monotonic() - t0


def _stable_embedding(problem, theta: np.ndarray, margin: float = 1e-6) -> np.ndarray:
    """Make an embedded start with zero-gain PI blocks strictly stable.

    With ``ki = 0`` a PI block's integrator is an uncontrollable, unobservable pole at exactly 0
    of the closed loop (the loop is only marginally stable). A small integral gain moves that
    pole to about ``-ki g`` with ``g`` the loop's DC gain from the PI output to its input; for
    the piezo loops ``g`` is tiny (sub-micrometre per volt), so the gain is searched on a
    geometric scale, both signs, and the smallest one giving a spectral abscissa below
    ``-margin`` is kept (the closed loops then differ from the embedded design only by that
    slow, almost pole-zero-cancelled mode).
    """
    names = problem.structure.parameter_names
    idx = [i for i, n in enumerate(names) if n.startswith("pi_y.ki") and theta[i] == 0.0]
    if not idx or problem.stability(theta, gradients=False)[0] < -margin:
        return theta
    for mag in 10.0 ** np.arange(-6, 3):
        for sign in (1.0, -1.0):
            t = np.array(theta, float)
            t[idx] = sign * mag
            if problem.stability(t, gradients=False)[0] < -margin:
                return t
    return theta


def _overall(bounds: Sequence[ChannelBound]) -> tuple[float | None, float | None, bool]:
    ok = all(b.certified for b in bounds)
    los = [b.gamma_lo for b in bounds if b.gamma_lo is not None]
    lo = max(los) if los else None
    hi = max(b.gamma_hi for b in bounds) if ok else None
    return lo, hi, ok


def design_strategy(strategy: str, model, *, options: ElmoDesignOptions | None = None,
                    codesign: CodesignOptions | None = None,
                    warm: StrategyDesign | None = None,
                    local_solver: LocalSolver | None = None,
                    progress: Callable[[str], None] | None = None) -> StrategyDesign:
    """Tune, select, polish and certify one strategy (module docstring, steps 1-3).

    Parameters
    ----------
    strategy : {"I", "II", "III", "IV"}
    model : ElmoModel
    options : ElmoDesignOptions, optional
    codesign : CodesignOptions, optional
    warm : StrategyDesign, optional
        A design of a strategy nested in this one (I for II, III for IV, or the same
        strategy), embedded as the first start and used as the certified fallback.
    local_solver : callable, optional
        ``solver(problem, theta0, NonsmoothOptions, raise_unstable=False) -> LocalResult``
        (default :func:`lmi_codesign.synthesis.nonsmooth.minimize`).
    progress : callable, optional
        Receives one line per start and per phase.
    """
    co = codesign or CodesignOptions()
    opts = options or ElmoDesignOptions()
    solver = local_solver or _default_solver()
    say = progress or (lambda msg: None)
    t0 = time.monotonic()
    full = strategy_config(strategy, model, opts)
    search = full if co.reduced_hz is None else strategy_config(strategy, model, opts,
                                                                reduced_hz=co.reduced_hz)
    sp, fp = search.problem(), full.problem()
    rng = np.random.default_rng(co.seed)
    starts: list[tuple[str, np.ndarray]] = []
    margin = co.stability_margin
    if warm is not None:
        starts.append((f"warm({warm.strategy})",
                       _stable_embedding(fp, embed_theta(warm.config, warm.theta, full), margin)))
    starts.append(("rigid-body PID", _stable_embedding(fp, full.structure.initial(), margin)))
    starts += [(f"random#{k + 1}", full.structure.random_start(rng)) for k in range(co.starts)]
    deadline = t0 + co.time_limit
    candidates: list[tuple[float, np.ndarray]] = []
    log_rows = []
    for k, (kind, th0) in enumerate(starts):
        left = deadline - time.monotonic()
        if left <= 0 and candidates:
            say(f"  {strategy} start {kind}: skipped (time limit)")
            break
        per = max(min(left / max(len(starts) - k, 1), co.time_limit / 2), 2.0)
        ts = time.monotonic()
        candidates.append((checked_gamma(fp, th0, co.stability_margin), np.asarray(th0, float)))
        try:
            r = _local(sp, th0, co.max_iter, per, solver)
        except (np.linalg.LinAlgError, ValueError, ArithmeticError) as exc:
            # a numerical failure of one start (e.g. a singular matrix at a random point) must
            # not end the run: the start is reported and skipped
            log.warning("ELMO %s start %s failed: %s", strategy, kind, exc)
            say(f"  {strategy} start {kind:>16}: failed ({exc})")
            continue
        g_full = checked_gamma(fp, r.theta, co.stability_margin) if r.stable else math.inf
        candidates.append((g_full, np.asarray(r.theta, float)))
        row = {"start": kind, "gamma_search": _num(r.gamma), "gamma_full": _num(g_full),
               "status": r.status, "iterations": int(r.iterations),
               "time_s": time.monotonic() - ts}
        log_rows.append(row)
        say(f"  {strategy} start {kind:>16}: search gamma {r.gamma:9.4f}, full model "
            f"{g_full:9.4f} ({r.status}, {r.iterations} it, {row['time_s']:.1f} s)")
    g_best, th_best = min(candidates, key=lambda c: c[0])
    if not math.isfinite(g_best):
        raise StructureError(f"ELMO strategy {strategy}: no start stabilized the full model "
                             f"({len(candidates)} candidates)")
    if co.polish_iter:
        r = _local(fp, th_best, co.polish_iter, co.polish_time, solver)
        g_pol = checked_gamma(fp, r.theta, co.stability_margin) if r.stable else math.inf
        if g_pol <= g_best:
            say(f"  {strategy} polish on the full model: {g_best:.5g} -> {g_pol:.5g} "
                f"({r.iterations} it)")
            g_best, th_best = g_pol, np.asarray(r.theta, float)
    synth_t = time.monotonic() - t0
    bounds, cert_t = certify_design(full, th_best, rtol=co.certify_rtol,
                                    time_limit=co.certify_time)
    lo, hi, ok = _overall(bounds)
    # the best candidate could not be certified: try the next distinct candidates (by
    # floating-point gamma) so that the reported design carries a proven bound
    tried = 0
    for g_c, th_c in sorted(candidates, key=lambda c: c[0]):
        if ok or tried >= co.certify_fallbacks or not math.isfinite(g_c):
            break
        if np.allclose(th_c, th_best, rtol=1e-9, atol=0):
            continue
        tried += 1
        b2, t2 = certify_design(full, th_c, rtol=co.certify_rtol, time_limit=co.certify_time)
        cert_t += t2
        lo2, hi2, ok2 = _overall(b2)
        say(f"  {strategy}: best design not certified; candidate with gamma {g_c:.6g}: "
            f"certified {ok2}")
        if ok2:
            th_best, g_best, bounds, lo, hi, ok = th_c, g_c, b2, lo2, hi2, ok2
    fallback = False
    if warm is not None and warm.certified and (not ok or hi > warm.gamma_hi):
        th_w = _stable_embedding(fp, embed_theta(warm.config, warm.theta, full), margin)
        b2, t2 = certify_design(full, th_w, rtol=co.certify_rtol, time_limit=co.certify_time)
        cert_t += t2
        lo2, hi2, ok2 = _overall(b2)
        if ok2 and (not ok or hi2 < hi):
            say(f"  {strategy}: certified bound {hi} above the embedded {warm.strategy} design's;"
                f" keeping the embedded design ({hi2:.6g})")
            th_best, bounds, lo, hi, ok, fallback = th_w, b2, lo2, hi2, ok2, True
            g_best = checked_gamma(fp, th_w, co.stability_margin)
    say(f"  {strategy}: gamma_perf in [{lo}, {hi}] (certified: {ok}; {synth_t:.1f} s search, "
        f"{cert_t:.1f} s certification)")
    return StrategyDesign(strategy, full, th_best, full.structure.values(th_best), float(g_best),
                          bounds, lo, hi, ok, full.mass_of(th_best), tuple(log_rows), synth_t,
                          cert_t, None if warm is None else warm.strategy, fallback)


# ====================================================================== Pareto front
@dataclass(frozen=True, eq=False)
class ParetoPoint:
    """Best certified gamma_perf found at one fixed payload mass."""

    mass: float
    gamma: float
    gamma_lo: float | None
    gamma_hi: float | None
    certified: bool
    theta: np.ndarray

    def to_dict(self) -> dict:
        return {"mass": self.mass, "gamma": _num(self.gamma), "gamma_lo": self.gamma_lo,
                "gamma_hi": self.gamma_hi, "certified": self.certified}


@dataclass(frozen=True, eq=False)
class ParetoFront:
    """The trade-off gamma_perf vs payload mass of one strategy."""

    strategy: str
    points: tuple
    target: float
    time_s: float

    @property
    def max_mass_at_target(self) -> float | None:
        """Largest grid mass whose certified gamma_perf upper bound is ``<= target``."""
        ok = [p.mass for p in self.points if p.certified and p.gamma_hi <= self.target]
        return max(ok) if ok else None

    def to_dict(self) -> dict:
        return {"strategy": self.strategy, "target": self.target, "time_s": self.time_s,
                "max_mass_at_target": self.max_mass_at_target,
                "points": [p.to_dict() for p in self.points]}


def pareto_front(design: StrategyDesign, *, codesign: CodesignOptions | None = None,
                 masses: Sequence[float] | None = None, local_solver: LocalSolver | None = None,
                 progress: Callable[[str], None] | None = None) -> ParetoFront:
    """Re-tune ``design``'s strategy at fixed masses and certify each (the trade-off curve).

    Each mass is tuned from the co-designed controller (mass channel removed, mass fixed),
    searched on the reduced model for ``pareto_time`` seconds, polished briefly on the full
    model, and certified on the full model (the performance channels only: hub, tip,
    roll-off).
    """
    co = codesign or CodesignOptions()
    solver = local_solver or _default_solver()
    say = progress or (lambda msg: None)
    t0 = time.monotonic()
    model = design.config.model
    lo, hi = model.config.mass_range
    grid = list(masses) if masses is not None else list(np.linspace(lo, hi, co.pareto_masses))
    points = []
    theta_prev = None
    for m in grid:
        full = strategy_config(design.strategy, model,
                               replace(design.config.options, tune_mass=False,
                                       payload_mass=float(m)))
        search = full if co.reduced_hz is None else strategy_config(
            design.strategy, model, full.options, reduced_hz=co.reduced_hz)
        th0 = embed_theta(design.config, design.theta, full)
        cands = [th0] if theta_prev is None else [th0, theta_prev]
        fp = full.problem()
        best = min(((checked_gamma(fp, t, co.stability_margin), t) for t in cands),
                   key=lambda c: c[0])
        for prob in ((search.problem(), fp) if search is not full else (fp,)):
            r = _local(prob, best[1], co.max_iter, co.pareto_time, solver)
            g = checked_gamma(fp, r.theta, co.stability_margin) if r.stable else math.inf
            if g < best[0]:
                best = (g, np.asarray(r.theta, float))
        bounds, _ = certify_design(full, best[1], rtol=co.certify_rtol,
                                   time_limit=co.certify_time)
        glo, ghi, ok = _overall(bounds)
        points.append(ParetoPoint(float(m), float(best[0]), glo, ghi, ok, best[1]))
        theta_prev = best[1]
        say(f"  {design.strategy} Pareto: Mt = {m:6.2f} kg -> gamma_perf in [{glo}, {ghi}]")
    return ParetoFront(design.strategy, tuple(points), co.target, time.monotonic() - t0)


def design_all(model, strategies: Sequence[str] = ("I", "II", "III", "IV"), *,
               options: ElmoDesignOptions | None = None,
               codesign: CodesignOptions | None = None,
               local_solver: LocalSolver | None = None,
               progress: Callable[[str], None] | None = None) -> dict[str, StrategyDesign]:
    """Design the strategies in nesting order (I, II from I, III, IV from III)."""
    out: dict[str, StrategyDesign] = {}
    nest = {"II": "I", "IV": "III"}
    say = progress or (lambda msg: None)
    for s in ("I", "II", "III", "IV"):
        if s not in strategies:
            continue
        warm = out.get(nest.get(s, ""))
        say(f"strategy {s}" + (f" (warm start from {warm.strategy})" if warm else ""))
        out[s] = design_strategy(s, model, options=options, codesign=codesign, warm=warm,
                                 local_solver=local_solver, progress=progress)
    return out


# ====================================================================== full-order gap
def full_order_bound(design: StrategyDesign, *, channels: Sequence[str] = ("hub", "tip"),
                     time_limit: float | None = 60.0) -> dict:
    """Controller-independent lower bound of gamma_perf: ``max_j gamma_full(P_j)``.

    Every controller of the strategy's structure (at any payload mass the structure can
    tune: the mass ``delta`` is then one more controller gain) is a full-order controller of
    each channel plant ``P_j``, so ``||T_j(K)|| >= gamma_full(P_j)`` and the maximum over any
    subset of channels is a lower bound of gamma_perf = ``max_j ||T_j||``
    (:func:`lmi_codesign.synthesis.fullorder.gamma_full`). Only the performance channels are
    used by default (the others are far from binding). The bound is reported only when the
    full-order computation flags it trustworthy.

    Returns ``{"gamma_full", "trustworthy", "reason", "per_channel", "gap", "time_s"}`` with
    ``gap = gamma_hi / gamma_full - 1`` (None when a value is missing).
    """
    from ..synthesis.fullorder import gamma_full_channel

    t0 = time.monotonic()
    problem = design.config.problem()
    per = {}
    for ch, plant in zip(problem.channels, problem.channel_plants()):
        if ch.name not in channels:
            continue
        b = gamma_full_channel(plant, time_limit=time_limit)
        per[ch.name] = {"gamma": b.gamma, "trustworthy": bool(b.trustworthy),
                        "reason": b.reason}
    vals = [v["gamma"] for v in per.values()]
    trust = bool(per) and all(v["trustworthy"] for v in per.values())
    g = max(vals) if vals and all(v is not None for v in vals) else None
    value = g if trust else None
    gap = (design.gamma_hi / value - 1.0) if value and design.gamma_hi is not None else None
    return {"gamma_full": value, "gamma_full_untrusted": g, "trustworthy": trust,
            "reason": "ok" if trust else "; ".join(f"{k}: {v['reason']}" for k, v in per.items()
                                                   if not v["trustworthy"]),
            "per_channel": per, "gap": gap, "time_s": time.monotonic() - t0}

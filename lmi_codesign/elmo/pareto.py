"""Trade-off of the ELMO co-design: gamma_perf vs payload mass at fixed masses (Pareto front).

Each grid mass is one job (:func:`pareto_job`): the strategy is re-tuned with the payload mass
closed at that value (no ``W_Delta`` channel, no mass ``delta``), from the best of the
co-designed controller and the points of the nested strategies' fronts at the same mass
(embedded with :func:`~.strategies.embed_theta`), then certified on the full model.
:func:`adopt_pareto` makes the co-design consistent with its own front: a certified point that
is better becomes the co-design (the point *is* a design of the single formulation, with the
mass ``delta`` set to its mass).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Callable, Sequence

import numpy as np

from .strategies import ElmoDesignOptions, StrategyConfig, embed_theta, strategy_config

__all__ = ["ParetoPoint", "ParetoFront", "pareto_job", "pareto_front", "adopt_pareto"]

LocalSolver = Callable[..., object]


@dataclass(frozen=True, eq=False)
class ParetoPoint:
    """Best certified gamma_perf found at one fixed payload mass.

    ``seed`` names the start the point was tuned from ("codesign", or a nested strategy's
    point at the same mass, e.g. "I@65"); ``fallback`` is True when the certified embedding of
    a nested strategy's point was kept (nesting of the certified bounds along the front).
    """

    mass: float
    gamma: float
    gamma_lo: float | None
    gamma_hi: float | None
    certified: bool
    theta: np.ndarray
    strategy: str = ""
    seed: str = ""
    fallback: bool = False
    time_s: float = 0.0

    def to_dict(self) -> dict:
        return {"mass": self.mass, "gamma": _num(self.gamma), "gamma_lo": self.gamma_lo,
                "gamma_hi": self.gamma_hi, "certified": self.certified, "seed": self.seed,
                "fallback": self.fallback, "time_s": self.time_s}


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

    def point(self, mass: float, atol: float = 1e-9) -> ParetoPoint | None:
        """The point at ``mass`` (kg), or None."""
        for p in self.points:
            if abs(p.mass - mass) <= atol * max(1.0, abs(mass)):
                return p
        return None

    def to_dict(self) -> dict:
        return {"strategy": self.strategy, "target": self.target, "time_s": self.time_s,
                "max_mass_at_target": self.max_mass_at_target,
                "points": [p.to_dict() for p in self.points]}


def _fixed_mass(strategy: str, model, options: ElmoDesignOptions, mass: float
                ) -> StrategyConfig:
    return strategy_config(strategy, model, replace(options, tune_mass=False,
                                                    payload_mass=float(mass)))


def pareto_job(strategy: str, model, options: ElmoDesignOptions, mass: float, seeds: tuple,
               co: "CodesignOptions", solver: LocalSolver | None = None) -> ParetoPoint:
    """Tune and certify ``strategy`` at the fixed payload ``mass`` (one Pareto point; a job).

    ``seeds`` is a tuple of ``(label, theta, certified_hi)`` in the fixed-mass parameter
    vector of this strategy (``certified_hi`` of the design it was embedded from, or None).
    The best seed on the full model is searched on the reduced model (restarted rounds,
    ``pareto_time``), polished on the full model (``pareto_time``), certified; the next-best
    candidates are certified when it fails, and a certified seed with a lower bound than the
    result is kept instead (``fallback``).
    """
    from .codesign import _default_solver, _overall, certify_design, checked_gamma
    from .search import SearchSpec, distinct, polish_job, search_job

    t0 = time.monotonic()
    solver = solver or _default_solver()
    margin = co.stability_margin
    full = _fixed_mass(strategy, model, options, mass)
    hz = co.reduced_hz[0]     # the first search model only (cost)
    search = full if hz is None else strategy_config(strategy, model, full.options,
                                                     reduced_hz=hz)
    fp = full.problem()
    scored = [(checked_gamma(fp, th, margin), label, np.asarray(th, float), hi)
              for label, th, hi in seeds]
    g0, label, th0, _ = min(scored, key=lambda c: c[0])
    cands = [(g, th) for g, _, th, _ in scored]
    if math.isfinite(g0):
        spec = SearchSpec(co.max_iter, co.rounds, co.round_tol, co.pareto_time, margin)
        out = search_job(search.problem() if search is not full else fp, fp, th0,
                         f"pareto {mass:g} kg", spec, solver)
        cands += list(out.candidates)
        ranked = distinct(cands)
        # the seeds are full-model designs already (polished): polish only a better point
        # found on the search model
        if ranked and co.polish_iter and ranked[0][0] < g0 * (1.0 - co.round_tol):
            g1, th1, _ = polish_job(fp, ranked[0][1], ranked[0][0], max(co.polish_iter, 1),
                                    co.pareto_time, margin, solver)
            cands.append((g1, th1))
    ranked = distinct(cands) or [(math.inf, th0)]
    g_best, th_best = ranked[0]
    bounds, _ = certify_design(full, th_best, rtol=co.certify_rtol, time_limit=co.certify_time)
    lo, hi, ok = _overall(bounds)
    for g_c, th_c in ranked[1:1 + co.certify_fallbacks]:
        if ok:
            break
        b2, _ = certify_design(full, th_c, rtol=co.certify_rtol, time_limit=co.certify_time)
        lo2, hi2, ok2 = _overall(b2)
        if ok2:
            g_best, th_best, lo, hi, ok = g_c, th_c, lo2, hi2, ok2
    fallback = False
    for g_s, lab, th_s, hi_s in sorted((s for s in scored if s[3] is not None),
                                       key=lambda s: s[3]):
        if ok and hi <= hi_s:
            continue
        b2, _ = certify_design(full, th_s, rtol=co.certify_rtol, time_limit=co.certify_time)
        lo2, hi2, ok2 = _overall(b2)
        if ok2 and (not ok or hi2 < hi):
            g_best, th_best, lo, hi, ok, label, fallback = g_s, th_s, lo2, hi2, ok2, lab, True
    return ParetoPoint(float(mass), float(g_best), lo, hi, ok, th_best, strategy, label,
                       fallback, time.monotonic() - t0)


def pareto_front(design: "StrategyDesign", *, codesign: "CodesignOptions | None" = None,
                 masses: Sequence[float] | None = None, local_solver: LocalSolver | None = None,
                 progress: Callable[[str], None] | None = None,
                 nested: Sequence[ParetoFront] = ()) -> ParetoFront:
    """Re-tune ``design``'s strategy at fixed masses and certify each (the trade-off curve).

    Each mass is tuned (:func:`pareto_job`) from the best, on the full model, of the
    co-designed controller (mass channel removed, mass fixed) and of the points of the
    ``nested`` fronts (strategies nested in this one: I in II and III, II and III in IV) at
    the same mass, embedded; a certified nested point is also the certified fallback, so the
    fronts nest like the strategies. The masses are independent jobs on
    ``codesign.executor``. Only the performance channels are certified (hub, tip, roll-off).
    """
    from ..parallel import run_jobs
    from .codesign import CodesignOptions, _default_solver, _stable_embedding

    co = codesign or CodesignOptions()
    solver = local_solver or _default_solver()
    say = progress or (lambda msg: None)
    t0 = time.monotonic()
    model = design.config.model
    lo, hi = model.config.mass_range
    grid = list(masses) if masses is not None else list(np.linspace(lo, hi, co.pareto_masses))
    jobs = []
    for m in grid:
        target = _fixed_mass(design.strategy, model, design.config.options, m)
        seeds = [("codesign", embed_theta(design.config, design.theta, target), None)]
        for f in nested:
            p = f.point(m)
            if p is None:
                continue
            src = _fixed_mass(f.strategy, model, design.config.options, m)
            th = _stable_embedding(target.problem(), embed_theta(src, p.theta, target),
                                   co.stability_margin)
            seeds.append((f"{f.strategy}@{m:g}", th, p.gamma_hi if p.certified else None))
        jobs.append((design.strategy, model, design.config.options, float(m), tuple(seeds), co,
                     solver))

    def report(_i, p) -> None:
        say(f"  {design.strategy} Pareto: Mt = {p.mass:6.2f} kg -> gamma_perf in "
            f"[{p.gamma_lo}, {p.gamma_hi}] (from {p.seed}{', fallback' if p.fallback else ''};"
            f" {p.time_s:.1f} s)")

    points = run_jobs(pareto_job, jobs, co.executor, report)
    return ParetoFront(design.strategy, tuple(points), co.target, time.monotonic() - t0)


def adopt_pareto(design: "StrategyDesign", front: ParetoFront, *,
                 codesign: "CodesignOptions | None" = None,
                 progress: Callable[[str], None] | None = None) -> "StrategyDesign":
    """The co-design, or a certified Pareto point of the same strategy if it is better.

    A point tuned at the fixed mass ``m`` is a design of the single formulation too (the mass
    ``delta`` set to ``m``'s); its single-formulation gamma_perf adds the ``W_Delta`` channel
    ``w_Delta (1 - delta)``. When that design certifies below the co-design's certified
    bound, it replaces the co-design (``origin`` says so); an uncertified co-design is replaced
    by a certified point whose floating-point gamma is not larger. Hence, after this step, a
    certified co-design's ``gamma_hi`` is at most ``max(point.gamma_hi, w_Delta (1 -
    delta(m)))`` for every certified point of ``front``, up to the certification tolerance:
    the embedded point is the same closed loop as the fixed-mass one only up to the rounding
    of the mass LFR, and its own certificate is a fresh interval of relative width
    ``codesign.certify_rtol``, so its ``gamma_hi`` may exceed the point's by that much (then
    the co-design is kept, whose ``gamma_hi`` is below the embedded point's).
    """
    from .codesign import CodesignOptions, _overall, certify_design, checked_gamma

    co = codesign or CodesignOptions()
    say = progress or (lambda msg: None)
    cfg = design.config
    if not cfg.options.tune_mass:
        return design
    fp = cfg.problem()
    names = cfg.structure.parameter_names
    i_delta = names.index("payload_mass.delta")
    out = design
    for p in sorted((p for p in front.points if p.certified), key=lambda p: p.gamma_hi):
        if out.certified and out.gamma_hi <= p.gamma_hi:
            break
        src = _fixed_mass(design.strategy, cfg.model, cfg.options, p.mass)
        th = embed_theta(src, p.theta, cfg)
        th[i_delta] = float(cfg.model.parameter.to_delta(p.mass))
        g = checked_gamma(fp, th, co.stability_margin)
        # an uncertified co-design is replaced only by a point that is not worse in floating
        # point (a certified but worse design would break the nesting of the strategies)
        if not math.isfinite(g) or (not out.certified and g > out.gamma):
            continue
        bounds, t_c = certify_design(cfg, th, rtol=co.certify_rtol, time_limit=co.certify_time)
        lo, hi, ok = _overall(bounds)
        if ok and (not out.certified or hi < out.gamma_hi):
            say(f"  {design.strategy}: the Pareto point at {p.mass:g} kg is better than the "
                f"co-design ({out.gamma_hi} -> {hi:.6g}); adopted")
            out = replace(out, theta=th, values=cfg.structure.values(th), gamma=float(g),
                          channels=bounds, gamma_lo=lo, gamma_hi=hi, certified=True,
                          payload_mass=cfg.mass_of(th),
                          certification_time=out.certification_time + t_c,
                          origin=f"pareto({p.mass:g} kg)")
    return out


def _num(x):
    from .codesign import _num as num

    return num(x)

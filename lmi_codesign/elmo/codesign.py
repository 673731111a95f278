"""ELMO co-design: multi-start synthesis, nesting, certification on the full model, Pareto front.

Pipeline for one strategy (:func:`design_strategy`):

1. **Search** on modal truncations of the design plant (:mod:`.reduce`; every start on each
   of ``CodesignOptions.reduced_hz``), from seeded starts:
   the warm starts (the designs of the strategies nested in this one -- I in II and III, II
   and III in IV -- embedded with the extra gains at 0, see :func:`~.strategies.embed_theta`),
   the rigid-body PID start (only without warm starts: it is the start of strategy I, whose
   design is embedded), then random perturbations of it
   (:func:`~.search.perturbed_start`). Each start is a job (:func:`~.search.search_job`):
   restarted runs of the nonsmooth optimizer (:func:`lmi_codesign.synthesis.nonsmooth.minimize`,
   or any function with its signature passed as ``local_solver``) on a fixed time share, on
   ``CodesignOptions.executor`` (serial, processes, Dask: same results).
2. **Selection and polish on the full model**: every candidate (including the warm starts
   themselves) is evaluated on the full plant; the ``polish_candidates`` best are refined
   there. The nonsmooth optimizer only accepts descent steps, so the result is never worse than
   the best candidate -- in particular never worse than the embedded simpler designs, which
   gives ``gamma_II <= gamma_I``, ``gamma_III <= gamma_I`` and ``gamma_IV <= gamma_III,
   gamma_II`` in floating point (exactly for II and III; for IV up to the small integral gain
   that makes the embedded design's ``PI(y)`` integrator strictly stable, see
   :func:`_stable_embedding`).
3. **Certification** of every channel closed loop of the full model with
   :func:`lmi_codesign.certify.certify_system` (proven ``gamma_lo <= ||T_j|| <= gamma_hi``);
   gamma_perf's interval is ``[max_j lo_j, max_j hi_j]``. If the best design cannot be
   certified, the next-best distinct candidates are tried. If the certified upper bound of the
   richer strategy exceeds a simpler one's, the embedded simpler design (a valid design of the
   richer structure with the same closed loops) is certified and used instead, so that the
   nesting holds for the *certified* bounds too, to the certification tolerance (reported as
   ``fallback``) -- whenever that embedding certifies.

Payload mass, two ways: the paper's single formulation (the mass ``delta`` tuned in the
augmented controller against the ``W_Delta`` channel) gives ``payload_mass``; the trade-off
(:func:`~.pareto.pareto_front`) re-tunes the controller at fixed masses across [60, 70] kg and
certifies each, giving the best certified gamma_perf per mass and the largest grid mass whose
certified gamma_perf is ``<= target``. :func:`codesign_all` runs both for every strategy and
reconciles them (:func:`~.pareto.adopt_pareto`): a certified point of the front that is better
than the co-design becomes the co-design.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, replace
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import StructureError
from ..systems import System
from .strategies import ElmoDesignOptions, StrategyConfig, embed_theta, strategy_config

__all__ = ["CodesignOptions", "ChannelBound", "StrategyDesign", "design_strategy",
           "certify_design", "ParetoPoint", "ParetoFront", "pareto_front", "pareto_job",
           "adopt_pareto", "design_all", "codesign_all", "CodesignRun", "checked_gamma"]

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
        Time limit of the refinement (shared by the ``polish_candidates``) [s] [25].
    reduced_hz : float, None, or a tuple of them
        Search models: the flexible modes kept [Hz] (None = the full model, slow). Every start
        runs on every search model (each with the per-start time share of ``time_limit``), and
        every candidate is re-evaluated on the full model, which decides [(30, 100)]. Two
        fidelities because neither wins everywhere: on the calibrated model, strategy III
        reaches 6.2985 from the 100 Hz model and 6.4980 from the 30 Hz one, strategy IV 3.6830
        from the 30 Hz model and 3.7270 from the 100 Hz one. The Pareto re-tuning uses the
        first model only.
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
    rounds : int
        Local runs per start, each restarted from the previous end point while it decreases
        gamma by more than ``round_tol`` (relative) [4] (:mod:`.search`).
    round_tol : float
        [1e-4].
    polish_candidates : int
        Distinct best candidates polished on the full model [2].
    executor : str, ExecutorSpec or dask Client
        Where the starts, polishes and Pareto masses run
        (:func:`lmi_codesign.parallel.resolve_executor`: "serial", "processes", a Dask
        scheduler address or Client) ["serial"]. Every job is seeded and gets a fixed time
        share, so the executors give the same designs unless a time limit is hit.
    """

    starts: int = 3
    seed: int = 0
    time_limit: float = 60.0
    max_iter: int = 150
    polish_iter: int = 20
    polish_time: float = 25.0
    reduced_hz: float | None | tuple = (30.0, 100.0)
    certify_rtol: float = 1e-5
    certify_time: float = 60.0
    stability_margin: float = 1e-4
    certify_fallbacks: int = 2
    pareto_masses: int = 4
    pareto_time: float = 10.0
    target: float = 1.05
    rounds: int = 4
    round_tol: float = 1e-4
    polish_candidates: int = 2
    executor: Any = "serial"

    def __post_init__(self) -> None:
        from ..parallel import resolve_executor

        resolve_executor(self.executor)  # raises InputFormatError for a bad executor
        ints = {"starts": 0, "max_iter": 1, "polish_iter": 0, "pareto_masses": 0,
                "certify_fallbacks": 0, "rounds": 1, "polish_candidates": 0}
        for name, lo in ints.items():
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < lo:
                raise StructureError(f"co-design options: {name} must be an integer >= {lo}, "
                                     f"found {v!r}")
        if self.pareto_masses == 1:
            raise StructureError("co-design options: pareto_masses must be 0 or >= 2, found 1")
        for name in ("time_limit", "polish_time", "certify_rtol", "certify_time",
                     "pareto_time", "target", "stability_margin", "round_tol"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v > 0):
                raise StructureError(f"co-design options: {name} must be positive and finite, "
                                     f"found {getattr(self, name)!r}")
        hz = self.reduced_hz if isinstance(self.reduced_hz, (tuple, list)) else (self.reduced_hz,)
        if not hz or any(h is not None and (isinstance(h, bool) or not isinstance(h, (int, float))
                                            or not h > 0 or not math.isfinite(h)) for h in hz):
            raise StructureError(f"co-design options: reduced_hz must be a positive frequency, "
                                 f"None, or a non-empty tuple of them, found {self.reduced_hz!r}")
        object.__setattr__(self, "reduced_hz", tuple(None if h is None else float(h) for h in hz))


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
    origin : str
        "search", or "pareto(<m> kg)" when a certified point of the strategy's own Pareto
        front was better and was adopted (:func:`adopt_pareto`).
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
    origin: str = "search"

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
                "warm_start": self.warm_start, "fallback": self.fallback,
                "origin": self.origin}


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
    slow, almost pole-zero-cancelled mode). Among the stabilizing gains, the one with the
    smallest gamma_perf is kept.
    """
    names = problem.structure.parameter_names
    idx = [i for i, n in enumerate(names) if n.startswith("pi_y.ki") and theta[i] == 0.0]
    if not idx or problem.stability(theta, gradients=False)[0] < -margin:
        return theta
    best, g_best = theta, math.inf
    for mag in 10.0 ** np.arange(-6, 3):
        for sign in (1.0, -1.0):
            t = np.array(theta, float)
            t[idx] = sign * mag
            if problem.stability(t, gradients=False)[0] < -margin:
                # the smallest stabilizing gain is not always the least disturbing one (the
                # slow pole sits under a template weight ~ 1/s^2): keep the best gamma
                g = checked_gamma(problem, t, margin)
                if g < g_best:
                    best, g_best = t, g
    return best


def _overall(bounds: Sequence[ChannelBound]) -> tuple[float | None, float | None, bool]:
    ok = all(b.certified for b in bounds)
    los = [b.gamma_lo for b in bounds if b.gamma_lo is not None]
    lo = max(los) if los else None
    hi = max(b.gamma_hi for b in bounds) if ok else None
    return lo, hi, ok


def _warm_list(warm) -> list:
    if warm is None:
        return []
    if isinstance(warm, StrategyDesign):
        return [warm]
    return [w for w in warm if w is not None]


def design_strategy(strategy: str, model, *, options: ElmoDesignOptions | None = None,
                    codesign: CodesignOptions | None = None,
                    warm: "StrategyDesign | Sequence[StrategyDesign] | None" = None,
                    local_solver: LocalSolver | None = None,
                    progress: Callable[[str], None] | None = None) -> StrategyDesign:
    """Tune, select, polish and certify one strategy (module docstring, steps 1-3).

    Parameters
    ----------
    strategy : {"I", "II", "III", "IV"}
    model : ElmoModel
    options : ElmoDesignOptions, optional
    codesign : CodesignOptions, optional
    warm : StrategyDesign or sequence of them, optional
        Designs of strategies nested in this one (I in II and III, II and III in IV, or the
        same strategy): each is embedded as a start, and the certified ones are the fallback
        that keeps the certified nesting (the result's ``gamma_hi`` is at most each certified
        warm design's, whenever the embedding certifies).
    local_solver : callable, optional
        ``solver(problem, theta0, NonsmoothOptions, raise_unstable=False) -> LocalResult``
        (default :func:`lmi_codesign.synthesis.nonsmooth.minimize`; module-level for a
        process or Dask executor).
    progress : callable, optional
        Receives one line per start and per phase.
    """
    from ..parallel import run_jobs
    from .search import SearchSpec, distinct, polish_job, search_job, start_points

    co = codesign or CodesignOptions()
    opts = options or ElmoDesignOptions()
    solver = local_solver or _default_solver()
    say = progress or (lambda msg: None)
    warms = _warm_list(warm)
    t0 = time.monotonic()
    full = strategy_config(strategy, model, opts)
    fp = full.problem()
    sps = [fp if hz is None else strategy_config(strategy, model, opts, reduced_hz=hz).problem()
           for hz in co.reduced_hz]
    margin = co.stability_margin
    starts: list[tuple[str, np.ndarray]] = []
    for w in warms:
        starts.append((f"warm({w.strategy})",
                       _stable_embedding(fp, embed_theta(w.config, w.theta, full), margin)))
    if not warms:
        # with warm starts, the rigid-body PID (the start of strategy I, whose design is
        # embedded) only duplicates them; its time share goes to the others
        starts.append(("rigid-body PID", _stable_embedding(fp, full.structure.initial(),
                                                           margin)))
    stream = "I II III IV".split().index(strategy)
    starts += [(f"random#{k + 1}", th)
               for k, th in enumerate(start_points(full.structure, co.starts, co.seed, stream))]
    spec = SearchSpec(co.max_iter, co.rounds, co.round_tol, co.time_limit / len(starts), margin)
    jobs, job_kinds = [], []
    for hz, sp in zip(co.reduced_hz, sps):
        for kind, th in starts:
            label = f"{kind} @{_hz(hz)}" if len(sps) > 1 else kind
            jobs.append((sp, fp, th, label, spec, solver))
            job_kinds.append(label)

    def report(_i, out) -> None:
        r = out.row
        if out.error is not None and len(out.candidates) <= 1:
            say(f"  {strategy} start {r['start']:>16}: failed ({out.error})")
            return
        say(f"  {strategy} start {r['start']:>16}: full model {_fmt(r['gamma_start'])} -> "
            f"search {_fmt(r['gamma_search'])}, full {_fmt(r['gamma_full'])} "
            f"({r['status']}, {r['rounds']} rounds, "
            f"{r['iterations']} it, {r['time_s']:.1f} s)")

    outcomes = run_jobs(search_job, jobs, co.executor, report)
    candidates = [c for o in outcomes for c in o.candidates]
    log_rows = [o.row for o in outcomes]
    ranked = distinct(candidates)
    if not ranked:
        raise StructureError(f"ELMO strategy {strategy}: no start stabilized the full model "
                             f"({len(candidates)} candidates)")
    # polish the best distinct candidates on the full model (the search model is truncated)
    if co.polish_iter and co.polish_candidates:
        top = ranked[:co.polish_candidates]
        share = co.polish_time / len(top)
        pol = run_jobs(polish_job, [(fp, th, g, co.polish_iter, share, margin, solver)
                                    for g, th in top], co.executor)
        for (g0, _), (g1, th1, info) in zip(top, pol):
            if g1 < g0:
                say(f"  {strategy} polish on the full model: {g0:.6g} -> {g1:.6g} "
                    f"({info.get('iterations', 0)} it)")
            candidates.append((g1, th1))
        ranked = distinct(candidates)
    g_best, th_best = ranked[0]
    synth_t = time.monotonic() - t0
    bounds, cert_t = certify_design(full, th_best, rtol=co.certify_rtol,
                                    time_limit=co.certify_time)
    lo, hi, ok = _overall(bounds)
    # the best candidate could not be certified: try the next distinct candidates (by
    # floating-point gamma) so that the reported design carries a proven bound -- only those
    # not worse than the embedded simpler designs (a certified but worse design would break
    # the floating-point nesting; the best design is then reported with its lower bound only)
    limit = min((o.candidates[0][0] for o, kind in zip(outcomes, job_kinds)
                 if kind.startswith("warm(")), default=math.inf)
    for g_c, th_c in [c for c in ranked[1:] if c[0] <= limit][:co.certify_fallbacks]:
        if ok:
            break
        b2, t2 = certify_design(full, th_c, rtol=co.certify_rtol, time_limit=co.certify_time)
        cert_t += t2
        lo2, hi2, ok2 = _overall(b2)
        say(f"  {strategy}: best design not certified; candidate with gamma {g_c:.6g}: "
            f"certified {ok2}" + (f" ({hi2:.6g})" if ok2 else ""))
        if ok2:
            th_best, g_best, bounds, lo, hi, ok = th_c, g_c, b2, lo2, hi2, ok2
    fallback = False
    # nesting of the certified bounds: a richer strategy is never reported worse than an
    # embedded simpler design that certifies
    for w in sorted((w for w in warms if w.certified), key=lambda w: w.gamma_hi):
        if ok and hi <= w.gamma_hi:
            continue
        th_w = _stable_embedding(fp, embed_theta(w.config, w.theta, full), margin)
        b2, t2 = certify_design(full, th_w, rtol=co.certify_rtol, time_limit=co.certify_time)
        cert_t += t2
        lo2, hi2, ok2 = _overall(b2)
        if ok2 and (not ok or hi2 < hi):
            say(f"  {strategy}: certified bound {hi} above the embedded {w.strategy} design's;"
                f" keeping the embedded design ({hi2:.6g})")
            th_best, bounds, lo, hi, ok, fallback = th_w, b2, lo2, hi2, ok2, True
            g_best = checked_gamma(fp, th_w, margin)
    say(f"  {strategy}: gamma_perf in [{lo}, {hi}] (certified: {ok}; {synth_t:.1f} s search, "
        f"{cert_t:.1f} s certification)")
    return StrategyDesign(strategy, full, th_best, full.structure.values(th_best), float(g_best),
                          bounds, lo, hi, ok, full.mass_of(th_best), tuple(log_rows), synth_t,
                          cert_t, ",".join(w.strategy for w in warms) or None, fallback)


def _hz(hz: float | None) -> str:
    return "full" if hz is None else f"{hz:g} Hz"


def _fmt(x) -> str:
    return f"{x:9.4f}" if isinstance(x, float) else f"{str(x):>9}"


from .pareto import ParetoFront, ParetoPoint, adopt_pareto, pareto_front, pareto_job  # noqa: E402


@dataclass(frozen=True, eq=False)
class CodesignRun:
    """Designs and trade-off fronts of :func:`codesign_all` (by strategy)."""

    designs: dict
    fronts: dict
    time_s: float


NESTED = {"I": (), "II": ("I",), "III": ("I",), "IV": ("II", "III")}


def design_all(model, strategies: Sequence[str] = ("I", "II", "III", "IV"), *,
               options: ElmoDesignOptions | None = None,
               codesign: CodesignOptions | None = None,
               local_solver: LocalSolver | None = None,
               progress: Callable[[str], None] | None = None) -> dict[str, StrategyDesign]:
    """Design the strategies in nesting order, each seeded by the designs nested in it.

    I in II and III (zero ``PD(y)`` / piezo gains), II and III in IV; see
    :func:`design_strategy` for the certified nesting. No Pareto front: see
    :func:`codesign_all`.
    """
    return codesign_all(model, strategies, options=options,
                        codesign=replace(codesign or CodesignOptions(), pareto_masses=0),
                        local_solver=local_solver, progress=progress).designs


def codesign_all(model, strategies: Sequence[str] = ("I", "II", "III", "IV"), *,
                 options: ElmoDesignOptions | None = None,
                 codesign: CodesignOptions | None = None,
                 local_solver: LocalSolver | None = None,
                 progress: Callable[[str], None] | None = None) -> CodesignRun:
    """The whole co-design: every strategy, its Pareto front, and their reconciliation.

    For each strategy in nesting order (I, II, III, IV): :func:`design_strategy` seeded with
    the (final) designs nested in it; then, if ``codesign.pareto_masses``, its
    :func:`pareto_front` seeded with the co-design and the nested fronts, and
    :func:`adopt_pareto` (a better certified point replaces the co-design). So the
    co-design is never worse than a certified point of its own front (up to the ``W_Delta``
    term and the certification tolerance, see :func:`adopt_pareto`), and the certified
    nesting ``gamma_II <= gamma_I``, ``gamma_IV <= gamma_III`` (and ``<= gamma_II``) holds
    whenever the embedded designs certify.
    """
    co = codesign or CodesignOptions()
    say = progress or (lambda msg: None)
    t0 = time.monotonic()
    designs: dict[str, StrategyDesign] = {}
    fronts: dict[str, ParetoFront] = {}
    for s in ("I", "II", "III", "IV"):
        if s not in strategies:
            continue
        warms = [designs[n] for n in NESTED[s] if n in designs]
        say(f"strategy {s}" + (f" (warm starts from {', '.join(w.strategy for w in warms)})"
                               if warms else ""))
        d = design_strategy(s, model, options=options, codesign=co, warm=warms,
                            local_solver=local_solver, progress=progress)
        if co.pareto_masses:
            fronts[s] = pareto_front(d, codesign=co, local_solver=local_solver,
                                     progress=progress,
                                     nested=[fronts[n] for n in NESTED[s] if n in fronts])
            d = adopt_pareto(d, fronts[s], codesign=co, progress=progress)
        designs[s] = d
    return CodesignRun(designs, fronts, time.monotonic() - t0)

"""The ELMO run end to end: co-design, limits, floors, robust certificates, simulation.

:func:`run` is what ``lmi-codesign elmo`` calls: one frozen :class:`RunOptions` in, one
:class:`ElmoRun` out (the report is written from it by :func:`lmi_codesign.elmo.report.
write_report`). Every stage is bounded by budgets in iterations or evaluations; wall-clock
limits are safety stops, and whatever a stage promised but could not prove is listed in
:attr:`ElmoRun.missing` (the CLI then exits with status 3).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace
from typing import Callable

from ..errors import StructureError
from .codesign import codesign_all
from .options import CodesignOptions
from .simulation import ScenarioOptions, simulate
from .strategies import STRATEGY_NAMES, ElmoDesignOptions

__all__ = ["RunOptions", "ElmoRun", "run", "quick_codesign"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunOptions:
    """Everything an ELMO run needs (defaults: the README's main job).

    Parameters
    ----------
    variant : {"calibrated", "tabulated"}
        Mast EI (:mod:`lmi_codesign.models.elmo`) ["calibrated"].
    strategies : tuple of str
        ["I", "II", "III", "IV"].
    modes : int or None
        Clamped modes per segment (None: the model's default, 4).
    damping_model : {"assembled", "component"}
        Where the modal damping sits ["assembled"].
    design : ElmoDesignOptions
        The formulation (channels, weights, limits).
    codesign : CodesignOptions
        Search, certification and Pareto budgets.
    limit_masses : tuple of float
        Masses [kg] of the certified limits of performance [(60, 65, 70)]; empty: none.
    limit_evaluations : int
        Limit computations of the scale search of the hard channels, per mass [4].
    robust_range : (float, float) or None
        Masses [kg] over which each design is certified robustly [None: not computed here].
    robust_time : float
        Safety stop of one robust certificate [s] [600].
    scenario : ScenarioOptions
        The tip thermal-torque pulse of the simulation.
    """

    variant: str = "calibrated"
    strategies: tuple = STRATEGY_NAMES
    modes: int | None = None
    damping_model: str = "assembled"
    design: ElmoDesignOptions = field(default_factory=ElmoDesignOptions)
    codesign: CodesignOptions = field(default_factory=CodesignOptions)
    limit_masses: tuple = (60.0, 65.0, 70.0)
    limit_evaluations: int = 4
    robust_range: tuple | None = None
    robust_time: float = 600.0
    scenario: ScenarioOptions = field(default_factory=ScenarioOptions)

    def __post_init__(self) -> None:
        bad = [s for s in self.strategies if s not in STRATEGY_NAMES]
        if bad or not self.strategies:
            raise StructureError(f"ELMO run: expected strategies among {list(STRATEGY_NAMES)},"
                                 f" found {list(self.strategies)}")
        object.__setattr__(self, "strategies",
                           tuple(s for s in STRATEGY_NAMES if s in self.strategies))
        if isinstance(self.limit_evaluations, bool) or int(self.limit_evaluations) < 1:
            raise StructureError(f"ELMO run: limit_evaluations must be a positive integer, "
                                 f"found {self.limit_evaluations!r}")
        object.__setattr__(self, "limit_masses", tuple(float(m) for m in self.limit_masses))


@dataclass(frozen=True, eq=False)
class ElmoRun:
    """The results of :func:`run` (by strategy)."""

    options: RunOptions
    model: object
    designs: dict
    fronts: dict
    limits: dict
    floors: dict
    robust: dict
    simulations: dict
    timings: dict
    missing: tuple
    time_s: float


def _limit_job(model, strategy: str, design: ElmoDesignOptions, masses: tuple,
               evaluations: int):
    """The limits of one strategy (a job for the executors)."""
    from threadpoolctl import threadpool_limits

    from .limits import strategy_limits

    threadpool_limits(limits=1, user_api="blas")
    t = time.monotonic()
    return strategy_limits(model, strategy, design, masses, evaluations=evaluations), \
        time.monotonic() - t


def _robust_job(design, rng, time_limit):
    """One strategy's robust mass certificate (a job for the executors)."""
    from threadpoolctl import threadpool_limits

    from ..certify.robust import RobustOptions
    from .robust import robust_mass_certificate

    threadpool_limits(limits=1, user_api="blas")
    t = time.monotonic()
    rc = robust_mass_certificate(design, rng, options=RobustOptions(time_limit=time_limit))
    return rc, time.monotonic() - t


def run(options: RunOptions | None = None, *,
        progress: Callable[[str], None] | None = None) -> ElmoRun:
    """Run the ELMO co-design and everything the report needs (module docstring)."""
    from ..models import build_elmo
    from ..parallel import run_jobs
    from .floors import integral_voltage_floor

    opts = options or RunOptions()
    say = progress or (lambda msg: None)
    t0 = time.monotonic()
    kw = {"variant": opts.variant, "damping_model": opts.damping_model}
    if opts.modes is not None:
        kw["modes"] = opts.modes
    model = build_elmo(**kw)
    co = opts.codesign
    say(f"ELMO co-design: {opts.variant} model ({opts.damping_model} damping), "
        f"{model.system.n_states} states, strategies {list(opts.strategies)}, {co.starts} "
        f"random starts, seed {co.seed}")
    cd = codesign_all(model, opts.strategies, options=opts.design, codesign=co, progress=say)
    designs, fronts = cd.designs, dict(cd.fronts)
    timings = {s: {"synthesis": d.synthesis_time, "certification": d.certification_time,
                   "pareto": fronts[s].time_s if s in fronts else 0.0}
               for s, d in designs.items()}
    missing = [f"strategy {s}: design not certified" for s, d in designs.items()
               if not d.certified]
    limits: dict = {}
    if opts.limit_masses:
        say(f"certified limits of performance at {list(opts.limit_masses)} kg")
        jobs = [(model, s, opts.design, opts.limit_masses, opts.limit_evaluations)
                for s in designs]
        for s, (lims, dt) in zip(designs, run_jobs(_limit_job, jobs, co.executor)):
            limits[s] = lims
            timings[s]["limits"] = dt
            for lim in lims:
                say(f"  {s} at {lim.mass:g} kg: every controller ({lim.scope}) has "
                    f"gamma_performance >= {lim.gamma_lo:.6g}" if lim.certified else
                    f"  {s} at {lim.mass:g} kg: limit not proven")
                if not lim.certified:
                    missing.append(f"strategy {s}: limit at {lim.mass:g} kg not proven")
    floors = {}
    if "IV" in designs and opts.design.voltage_limit is not None and \
            not opts.design.integral_on_y:
        floors["IV"] = integral_voltage_floor(model, disturbance_torque=opts.design
                                              .disturbance_torque,
                                              voltage_limit=opts.design.voltage_limit)
    robust: dict = {}
    if opts.robust_range is not None:
        todo = [s for s, d in designs.items() if d.certified]
        say(f"robust certificates over [{opts.robust_range[0]:g}, {opts.robust_range[1]:g}] "
            f"kg: strategies {todo}")
        jobs = [(replace(designs[s], channels=()), opts.robust_range, opts.robust_time)
                for s in todo]

        def report(i, out) -> None:
            rc, dt = out
            say(f"  {todo[i]}: robust certificate {'obtained' if rc.certified else 'NOT obtained'}"
                f" ({dt:.0f} s)")

        for s, (rc, dt) in zip(todo, run_jobs(_robust_job, jobs, co.executor, report)):
            robust[s] = rc
            timings[s]["robust"] = dt
            if not rc.certified:
                missing.append(f"strategy {s}: robust certificate over "
                               f"[{opts.robust_range[0]:g}, {opts.robust_range[1]:g}] kg not "
                               "obtained")
    sims = {}
    for s, d in designs.items():
        ts = time.monotonic()
        try:
            sims[s] = simulate(d, opts.scenario)
        except StructureError as exc:   # unstable closed loop: reported, not fatal
            say(f"  {s}: simulation skipped ({exc})")
        timings[s]["simulation"] = time.monotonic() - ts
    return ElmoRun(opts, model, designs, fronts, limits, floors, robust, sims, timings,
                   tuple(missing), time.monotonic() - t0)


def quick_codesign(codesign: CodesignOptions) -> CodesignOptions:
    """The ``--quick`` budgets: no random start, one search model, short runs, no Pareto."""
    return replace(codesign, starts=0, max_iter=25, rounds=2, polish_iter=3,
                   polish_candidates=1, reduced_hz=codesign.reduced_hz[:1], pareto_masses=0,
                   certify_rtol=1e-4)

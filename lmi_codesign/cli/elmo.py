"""``lmi-codesign elmo``: the ELMO co-design end to end, writing a report folder."""

from __future__ import annotations

import logging
import math
import sys
import time
from pathlib import Path

__all__ = ["register", "run", "run_elmo"]


def register(subparsers) -> None:
    p = subparsers.add_parser("elmo", help="ELMO co-design: strategies I-IV, certified report",
                              description=__doc__)
    p.add_argument("--strategy", action="append", choices=["I", "II", "III", "IV"],
                   help="strategy to design (repeatable; default all four)")
    p.add_argument("--variant", default="calibrated", choices=["calibrated", "tabulated"])
    p.add_argument("--starts", type=int, default=2, help="random starts per strategy [2]")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--modes", type=int, default=None,
                   help="FE modes per segment of the model (default: the model's, 4); smaller "
                        "is faster (tests)")
    p.add_argument("--out", default="elmo_report", help="report folder [elmo_report]")
    p.add_argument("--time-limit", type=float, default=45.0,
                   help="search time per strategy and search model in seconds [45]")
    p.add_argument("--search-hz", default="30,100", metavar="HZ[,HZ...]",
                   help="search models: flexible modes kept [Hz], comma-separated, 'full' for "
                        "the untruncated model; every start runs on each, the full model "
                        "decides [30,100] (--quick: the first only)")
    p.add_argument("--xi", type=float, default=0.7, help="template damping [0.7]")
    p.add_argument("--target", type=float, default=1.05, help="gamma_perf target [1.05]")
    p.add_argument("--pareto-masses", type=int, default=3,
                   help="masses of the certified trade-off grid over [60, 70] kg (0 = off) [3]")
    p.add_argument("--full-order", choices=["auto", "on", "off"], default="on",
                   help="report the controller-independent lower bound gamma_full per strategy "
                        "and the optimality gap (lmi_codesign.elmo.gap; milliseconds: on the "
                        "singular ELMO channels only the feedthrough bound is defensible, see "
                        "the report); 'auto' = on unless --quick [on]")
    p.add_argument("--robust-range", default="auto", metavar="LO:HI|auto|off",
                   help="payload masses [kg] over which each design is certified robustly (every "
                        "mass of the interval, verified covering); 'auto' = [Mt, Mt + 1] with Mt "
                        "the co-designed mass; the full range 60:70 costs minutes per strategy "
                        "[auto]")
    p.add_argument("--torque", type=float, default=0.5, help="tip thermal torque [N m]")
    p.add_argument("--executor", "--scheduler", dest="executor", default="processes",
                   help="where the seeded starts and Pareto masses run: serial, processes, or "
                        "a Dask scheduler address tcp://HOST:PORT (same designs unless a time "
                        "limit binds) [processes]")
    p.add_argument("--workers", type=int, default=2,
                   help="local processes of the 'processes' executor [2]")
    p.add_argument("--quick", action="store_true",
                   help="small budgets for tests (1 start, short search, 2 Pareto masses)")
    p.set_defaults(func=run)


def _check(args) -> None:
    from ..errors import StructureError

    if args.starts < 0:
        raise StructureError(f"--starts must be >= 0, found {args.starts}")
    modes = getattr(args, "modes", None)
    if modes is not None and modes < 1:
        raise StructureError(f"--modes must be >= 1, found {modes}")
    if not args.time_limit > 0:
        raise StructureError(f"--time-limit must be positive, found {args.time_limit}")
    if getattr(args, "workers", 1) < 1:
        raise StructureError(f"--workers must be >= 1, found {args.workers}")
    if args.pareto_masses == 1 or args.pareto_masses < 0:
        raise StructureError(f"--pareto-masses must be 0 or >= 2, found {args.pareto_masses}")
    _robust_range(getattr(args, "robust_range", "off"), 60.0, (60.0, 70.0))
    _search_hz(getattr(args, "search_hz", "30"))


def _search_hz(text: str) -> tuple[float | None, ...]:
    """Parse ``--search-hz``: positive frequencies [Hz] or 'full' (checked)."""
    from ..errors import StructureError

    out = []
    for item in str(text).split(","):
        item = item.strip().lower()
        if item == "full":
            out.append(None)
            continue
        try:
            hz = float(item)
        except ValueError:
            hz = math.nan
        if not (math.isfinite(hz) and hz > 0):
            raise StructureError(f"--search-hz: expected positive frequencies in Hz or 'full', "
                                 f"comma-separated, found {text!r}")
        out.append(hz)
    return tuple(out)


def _robust_range(text: str, mass: float, limits: tuple[float, float], width: float = 1.0
                  ) -> tuple[float, float] | None:
    """Parse ``--robust-range``: None for 'off', the interval otherwise (checked).

    'auto' is ``[mass, mass + width]`` (shifted to stay inside ``limits``).
    """
    from ..errors import StructureError

    text = str(text).strip().lower()
    if text == "off":
        return None
    lo_lim, hi_lim = limits
    if text == "auto":
        lo = min(max(mass, lo_lim), hi_lim - width)
        return lo, lo + width
    try:
        lo, hi = (float(x) for x in text.split(":"))
    except ValueError:
        raise StructureError(f"--robust-range: expected LO:HI in kg, 'auto' or 'off', found "
                             f"{text!r}") from None
    if not lo_lim <= lo <= hi <= hi_lim:
        raise StructureError(f"--robust-range: expected {lo_lim} <= LO <= HI <= {hi_lim} kg "
                             f"(the model's mass range), found {lo}:{hi}")
    return lo, hi


def run_elmo(args, say=print) -> dict:
    """Run the co-design described by parsed ``args`` and write the report; returns summary."""
    from ..elmo.codesign import CodesignOptions, codesign_all
    from ..elmo.gap import full_order_bound
    from ..parallel import ExecutorSpec, resolve_executor
    from ..elmo.report import write_report
    from ..elmo.simulation import ScenarioOptions, simulate
    from ..elmo.strategies import ElmoDesignOptions
    from ..models import build_elmo

    _check(args)
    t0 = time.monotonic()
    strategies = args.strategy or ["I", "II", "III", "IV"]
    model = (build_elmo(variant=args.variant) if getattr(args, "modes", None) is None
             else build_elmo(variant=args.variant, modes=args.modes))
    opts = ElmoDesignOptions(xi=args.xi)
    kind = getattr(args, "executor", "serial")
    executor = (ExecutorSpec("processes", workers=getattr(args, "workers", 2))
                if kind == "processes" else resolve_executor(kind))
    if args.quick:
        co = CodesignOptions(executor=executor, starts=min(args.starts, 1), seed=args.seed,
                             reduced_hz=_search_hz(getattr(args, "search_hz", "30"))[0],
                             time_limit=min(args.time_limit, 8.0), max_iter=30, polish_iter=3,
                             polish_time=5.0, pareto_masses=min(args.pareto_masses, 2) and 2,
                             pareto_time=3.0, target=args.target, certify_rtol=1e-4)
    else:
        co = CodesignOptions(executor=executor, starts=args.starts, seed=args.seed,
                             time_limit=args.time_limit,
                             reduced_hz=_search_hz(getattr(args, "search_hz", "30,100")),
                             polish_time=15.0, certify_time=30.0, pareto_time=6.0,
                             pareto_masses=args.pareto_masses, target=args.target)
    say(f"ELMO co-design: {args.variant} model, {model.system.n_states} states, strategies "
        f"{strategies}, {co.starts} random starts, seed {co.seed}")
    run = codesign_all(model, strategies, options=opts, codesign=co, progress=say)
    designs, fronts = run.designs, dict(run.fronts)
    timings = {s: {"synthesis": d.synthesis_time, "certification": d.certification_time,
                   "states": d.config.problem().channels[0].plant.n_states
                   + d.config.structure.n_states} for s, d in designs.items()}
    gamma_full = {}
    fo = getattr(args, "full_order", "off")
    if fo == "on" or (fo == "auto" and not args.quick):
        for s, d in designs.items():
            ts = time.monotonic()
            say(f"  {s}: full-order lower bound (hub and tip channels)...")
            fb = full_order_bound(d, time_limit=60.0)
            gamma_full[s] = fb
            timings[s]["full_order"] = time.monotonic() - ts
            say(f"  {s}: gamma_full = {fb['gamma_full']} (trustworthy: {fb['trustworthy']}; "
                f"{fb['time_s']:.1f} s)")
    robust = _robust_certificates(args, designs, model, executor, timings, say)
    sims = {}
    sc = ScenarioOptions(magnitude=args.torque)
    for s, d in designs.items():
        ts = time.monotonic()
        try:
            sims[s] = simulate(d, sc)
        except Exception as exc:  # unstable closed loop: reported, not fatal
            say(f"  {s}: simulation skipped ({exc})")
        timings[s]["simulation"] = time.monotonic() - ts
        if s in fronts:
            timings[s]["pareto"] = fronts[s].time_s
    summary = write_report(Path(args.out), model=model, designs=designs, sims=sims,
                           fronts=fronts, options=opts, codesign=co, timings=timings,
                           gamma_full=gamma_full, robust=robust,
                           run_info={"starts": co.starts, "seed": co.seed,
                                     "search_hz": list(co.reduced_hz),
                                     "quick": bool(args.quick),
                                     "total_time_s": time.monotonic() - t0})
    say(f"report written to {args.out}/report.md ({time.monotonic() - t0:.1f} s)")
    for s, r in summary["strategies"].items():
        say(f"  {s}: gamma_perf in [{r['gamma_lo']}, {r['gamma_hi']}], Mt {r['payload_mass']:.2f}"
            f" kg, misalignment {r['misalignment_mm']} mm, pointing {r['pointing_deg']} deg")
    return summary


def _robust_job(design, rng, options):
    """One strategy's robust mass certificate (a pure job for the executors)."""
    from threadpoolctl import threadpool_limits

    from ..elmo.robust import robust_mass_certificate

    threadpool_limits(limits=1, user_api="blas")   # a worker process of the executor
    t = time.monotonic()
    return robust_mass_certificate(design, rng, options=options), time.monotonic() - t


def _robust_certificates(args, designs, model, executor, timings, say) -> dict:
    """Robust certificates of the certified designs over ``--robust-range`` (in parallel)."""
    from dataclasses import replace

    from ..certify.robust import RobustOptions
    from ..parallel import run_jobs

    ropts = RobustOptions(time_limit=60.0 if args.quick else 600.0,
                          max_pieces=64 if args.quick else 256)
    jobs, names = [], []
    for s, d in designs.items():
        rng = _robust_range(getattr(args, "robust_range", "off"), d.payload_mass,
                            tuple(model.config.mass_range), 0.25 if args.quick else 1.0)
        if rng is None or not d.certified:
            continue
        # the channel certificates (exact rational data) are not needed by the job
        jobs.append((replace(d, channels=()), rng, ropts))
        names.append(s)
    if not jobs:
        return {}
    say(f"robust certificates over the payload-mass intervals: strategies {names}")
    out = {}
    for s, (rc, dt) in zip(names, run_jobs(_robust_job, jobs, executor)):
        out[s] = rc
        timings[s]["robust"] = dt
        lo, hi = rc.value_range
        say(f"  {s}: every Mt in [{lo:.2f}, {hi:.2f}] kg: sup gamma_perf in "
            f"[{rc.gamma_lo}, {rc.gamma_hi}] ({sum(len(c.pieces) for c in rc.channels)} "
            f"pieces, {dt:.1f} s)")
    return out


def run(args) -> int:
    from ..errors import LmiCodesignError

    logging.basicConfig(level=logging.WARNING)
    try:
        run_elmo(args)
    except LmiCodesignError as exc:
        print(f"lmi-codesign elmo: error: {exc}", file=sys.stderr)
        return 2
    return 0

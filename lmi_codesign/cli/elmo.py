"""``lmi-codesign elmo``: the ELMO co-design end to end, writing a report folder."""

from __future__ import annotations

import argparse
import logging
import math
import sys
import time
from pathlib import Path

__all__ = ["register", "run", "run_elmo", "build_options", "EXIT_MISSING"]

#: Exit status when the run completed but a promised certificate could not be obtained.
EXIT_MISSING = 3

_DESCRIPTION = """\
ELMO co-design (Perez et al., IFAC 2016): strategies I-IV tuned by structured H-infinity
synthesis, every design certified on the full model, the certified limits of performance
beneath them, the payload-mass trade-off, a simulation of the tip thermal torque, and a report
folder (report.md/html, figures, certificates, summary.json).

Exit status: 0 everything promised was proven; 3 the run completed but a promised
certificate (a design, a limit, a robust certificate) could not be obtained (listed at the end
and in the report); 2 bad input."""


def _frequencies(text: str) -> tuple[float | None, ...]:
    """Parse ``--search-hz``: positive frequencies [Hz] or 'full', comma-separated."""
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


def _masses(text: str, flag: str, limits: tuple[float, float] = (60.0, 70.0)
            ) -> tuple[float, ...]:
    """Parse a comma-separated list of masses [kg] inside the design range, or 'off'."""
    from ..errors import StructureError

    if str(text).strip().lower() == "off":
        return ()
    try:
        vals = tuple(float(x) for x in str(text).split(","))
    except ValueError:
        vals = (math.nan,)
    if not vals or any(not (limits[0] <= v <= limits[1]) for v in vals):
        raise StructureError(f"{flag}: expected masses in [{limits[0]:g}, {limits[1]:g}] kg, "
                             f"comma-separated, or 'off', found {text!r}")
    return vals


def _range(text: str, limits: tuple[float, float] = (60.0, 70.0)
           ) -> tuple[float, float] | None:
    """Parse ``--robust-range``: None for 'off', else LO:HI inside the design range."""
    from ..errors import StructureError

    text = str(text).strip().lower()
    if text == "off":
        return None
    try:
        lo, hi = (float(x) for x in text.split(":"))
    except ValueError:
        raise StructureError(f"--robust-range: expected LO:HI in kg or 'off', found "
                             f"{text!r}") from None
    if not limits[0] <= lo < hi <= limits[1]:
        raise StructureError(f"--robust-range: expected {limits[0]:g} <= LO < HI <= "
                             f"{limits[1]:g} kg (the design range), found {text}")
    return lo, hi


def _optional_positive(text: str, flag: str) -> float | None:
    from ..errors import StructureError

    if str(text).strip().lower() in ("none", "off"):
        return None
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v > 0):
        raise StructureError(f"{flag}: expected a positive number or 'none', found {text!r}")
    return v


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "elmo", help="ELMO co-design: strategies I-IV, certified report",
        description=_DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--strategy", action="append", choices=["I", "II", "III", "IV"],
                   help="strategy to design (repeatable; default all four)")
    p.add_argument("--variant", default="calibrated", choices=["calibrated", "tabulated"],
                   help="mast EI as tabulated, or calibrated to the paper's 0.62 Hz first "
                        "mode (default: calibrated)")
    p.add_argument("--damping-model", default="assembled", choices=["assembled", "component"],
                   help="0.5 %% modal damping on the assembled modes or on the clamped segment "
                        "modes (default: assembled)")
    p.add_argument("--starts", type=int, default=2, help="random starts per strategy (default 2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random starts (default 0)")
    p.add_argument("--max-iter", type=int, default=150,
                   help="iterations of one local run: the search budget (default 150)")
    p.add_argument("--method", default="alternate", choices=["alternate", "nonsmooth"],
                   help="local method of every search: LMI path steps alternating with the "
                        "nonsmooth optimizer, or the nonsmooth optimizer alone (default "
                        "alternate)")
    p.add_argument("--modes", type=int, default=None,
                   help="FE modes per segment (default: the model's 4; smaller is faster)")
    p.add_argument("--out", default="elmo_report", help="report folder (default elmo_report)")
    p.add_argument("--search-hz", default="30,100", metavar="HZ[,HZ...]",
                   help="search models: flexible modes kept [Hz], comma-separated, 'full' for "
                        "the untruncated model; the full model decides (default 30,100)")
    p.add_argument("--xi", type=float, default=0.7, help="template damping (default 0.7)")
    p.add_argument("--target", type=float, default=1.05,
                   help="gamma_performance target (default 1.05)")
    p.add_argument("--pareto-masses", type=int, default=3,
                   help="masses of the certified trade-off grid over [60, 70] kg, 0 = off "
                        "(default 3)")
    p.add_argument("--limit-masses", default="60,65,70", metavar="KG[,KG...]|off",
                   help="masses of the certified limits of performance (default 60,65,70)")
    p.add_argument("--robust-range", default="60:70", metavar="LO:HI|off",
                   help="payload masses [kg] over which each design is certified for every "
                        "mass, and the range of the certified max payload mass M* (default "
                        "60:70; --quick: 60:65)")
    p.add_argument("--max-mass-target", type=float, default=None, metavar="GAMMA",
                   help="target of the certified max payload mass M* (default: strategy I's "
                        "certified gamma_performance at 60 kg)")
    p.add_argument("--robust-codesign", default="off", metavar="KG[,KG...]|off",
                   help="also tune one controller per strategy for these masses at once (e.g. "
                        "60,65,70) and certify it over the robust range (default off)")
    p.add_argument("--torque", type=float, default=0.5,
                   help="tip thermal torque [N m]: the simulated pulse and the design level of "
                        "the actuator limits (default 0.5)")
    p.add_argument("--voltage-limit", default="400", metavar="V|none",
                   help="patch voltage limit [V] of strategies III and IV (default 400)")
    p.add_argument("--torque-limit", default="none", metavar="NM|none",
                   help="hub torque limit [N m] (default none)")
    p.add_argument("--tip-disturbance", action="store_true",
                   help="add the paper's eq. 4 channel (disturbance entering at the mast tip)")
    p.add_argument("--no-tip-template", action="store_true",
                   help="leave out the template transported to the tip")
    p.add_argument("--executor", "--scheduler", dest="executor", default="processes",
                   help="where the jobs run: serial, processes, or a Dask scheduler address "
                        "tcp://HOST:PORT (same results; default processes)")
    p.add_argument("--workers", type=int, default=2,
                   help="local processes of the 'processes' executor (default 2)")
    p.add_argument("--quick", action="store_true",
                   help="small budgets: no random start, one search model, short runs, no "
                        "Pareto grid, the limit at 60 kg only")
    p.set_defaults(func=run)


def _check(args) -> None:
    """Validate every option before any work starts (raises a named error)."""
    from ..errors import StructureError

    for name, lo in (("starts", 0), ("workers", 1), ("max_iter", 1), ("modes", 1),
                     ("pareto_masses", 0), ("seed", 0)):
        v = getattr(args, name, None)
        if v is not None and v < lo:
            raise StructureError(f"--{name.replace('_', '-')} must be >= {lo}, found {v}")
    if getattr(args, "pareto_masses", 0) == 1:
        raise StructureError("--pareto-masses must be 0 or >= 2, found 1")
    for name in ("xi", "target", "torque"):
        v = getattr(args, name, None)
        if v is not None and not (math.isfinite(v) and v > 0):
            raise StructureError(f"--{name} must be positive and finite, found {v}")
    _frequencies(getattr(args, "search_hz", "30"))
    _masses(getattr(args, "limit_masses", "off"), "--limit-masses")
    _range(getattr(args, "robust_range", "off"))
    _masses(getattr(args, "robust_codesign", "off"), "--robust-codesign")
    mt = getattr(args, "max_mass_target", None)
    if mt is not None and not (math.isfinite(mt) and mt > 0):
        raise StructureError(f"--max-mass-target must be positive and finite, found {mt}")
    _optional_positive(getattr(args, "voltage_limit", "none"), "--voltage-limit")
    _optional_positive(getattr(args, "torque_limit", "none"), "--torque-limit")
    out = Path(getattr(args, "out", "elmo_report"))
    if out.exists() and not out.is_dir():
        raise StructureError(f"--out: {out} exists and is not a folder")


def build_options(args):
    """The :class:`~lmi_codesign.elmo.pipeline.RunOptions` of parsed (checked) ``args``."""
    from ..elmo.options import CodesignOptions
    from ..elmo.pipeline import RunOptions, quick_codesign
    from ..elmo.simulation import ScenarioOptions
    from ..elmo.strategies import ElmoDesignOptions
    from ..parallel import ExecutorSpec, resolve_executor

    kind = getattr(args, "executor", "serial")
    executor = (ExecutorSpec("processes", workers=getattr(args, "workers", 2))
                if kind == "processes" else resolve_executor(kind))
    design = ElmoDesignOptions(
        xi=args.xi, disturbance_torque=args.torque,
        voltage_limit=_optional_positive(args.voltage_limit, "--voltage-limit"),
        torque_limit=_optional_positive(args.torque_limit, "--torque-limit"),
        tip_disturbance=bool(args.tip_disturbance), tip_template=not args.no_tip_template)
    co = CodesignOptions(starts=args.starts, seed=args.seed, max_iter=args.max_iter,
                         method=args.method, reduced_hz=_frequencies(args.search_hz),
                         pareto_masses=args.pareto_masses, target=args.target,
                         executor=executor)
    masses = _masses(args.limit_masses, "--limit-masses")
    rng = _range(args.robust_range)
    if args.quick:
        co = quick_codesign(co)
        masses = masses[:1]
        if rng is not None and args.robust_range == "60:70":
            rng = (60.0, 65.0)
    return RunOptions(variant=args.variant, strategies=tuple(args.strategy or
                                                             ("I", "II", "III", "IV")),
                      modes=args.modes, damping_model=args.damping_model, design=design,
                      codesign=co, limit_masses=masses, robust_range=rng,
                      max_mass_target=getattr(args, "max_mass_target", None),
                      robust_codesign_masses=_masses(getattr(args, "robust_codesign", "off"),
                                                     "--robust-codesign"),
                      scenario=ScenarioOptions(magnitude=args.torque))


def run_elmo(args, say=print) -> tuple[dict, tuple]:
    """Run the co-design of parsed ``args``, write the report; returns (summary, missing)."""
    from ..elmo.pipeline import run as run_pipeline
    from ..elmo.report import fmt, write_report

    _check(args)
    opts = build_options(args)
    t0 = time.monotonic()
    result = run_pipeline(opts, progress=say)
    summary = write_report(Path(args.out), result)
    say(f"report written to {args.out}/report.md ({time.monotonic() - t0:.0f} s)")
    for s, r in summary["strategies"].items():
        lo, hi = r["gamma_performance"]
        lim = r["performance_limit"]
        say(f"  {s}: gamma_performance in [{fmt(lo, 6)}, {fmt(hi, 6)}]"
            + (f", limit >= {fmt(lim['gamma_lo_any_controller'], 5)}"
               if lim and lim["certified"] else "")
            + f", Mt {fmt(r['payload_mass'], 4, 'kg')}")
    if result.missing:
        say("NOT OBTAINED: " + "; ".join(result.missing))
    return summary, result.missing


def run(args) -> int:
    from ..errors import LmiCodesignError

    logging.basicConfig(level=logging.WARNING)
    try:
        _, missing = run_elmo(args)
    except LmiCodesignError as exc:
        print(f"lmi-codesign elmo: error: {exc}", file=sys.stderr)
        return 2
    return EXIT_MISSING if missing else 0

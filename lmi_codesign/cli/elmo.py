"""``lmi-codesign elmo``: the ELMO co-design end to end, writing a report folder."""

from __future__ import annotations

import argparse
import logging
import math
import time
from pathlib import Path

from ..defaults import ELMO_DEFAULT_VARIANT, ELMO_VARIANTS
from ..sizes import (MAX_ELMO_ITER, MAX_ELMO_STARTS, MAX_MASSES, MAX_MODES, MAX_SEARCH_MODELS,
                     MAX_WORKERS)

__all__ = ["register", "run", "run_elmo", "build_options", "EXIT_MISSING", "DEFAULTS", "QUICK"]

#: Exit status when the run completed but a promised certificate could not be obtained.
EXIT_MISSING = 3

#: Defaults of the options ``--quick`` changes (the parser's defaults are None, so that an
#: option given on the command line can be told from its default).
DEFAULTS = {"starts": 2, "max_iter": 150, "pareto_masses": 3, "search_hz": "30,100",
            "limit_masses": "60,65,70", "robust_range": "60:70"}
#: What ``--quick`` fixes: the values of :func:`lmi_codesign.elmo.pipeline.quick_codesign`
#: (starts, iterations, Pareto grid) and one search model and one limit mass (the first given).
#: Giving one of these options with another value together with ``--quick`` is refused.
QUICK = {"starts": 0, "max_iter": 25, "pareto_masses": 0}

_DESCRIPTION = """\
ELMO co-design (Perez et al., IFAC 2016): strategies I-IV tuned by structured H-infinity
synthesis, every design certified on the full model, the certified limits of performance
beneath them, the payload-mass trade-off, a simulation of the tip thermal torque, and a report
folder (report.md/html, figures, certificates, summary.json).

Exit status: 0 everything promised was proven; 3 the run completed but a promised
certificate (a design, a limit, a robust certificate) could not be obtained (listed at the end
and in the report); 2 bad input; 1 a failed computation or an internal error (one line, as
for every command)."""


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
    p.add_argument("--variant", default=ELMO_DEFAULT_VARIANT, choices=list(ELMO_VARIANTS),
                   help="mast EI as tabulated, or calibrated to the paper's 0.62 Hz first "
                        f"mode (default: {ELMO_DEFAULT_VARIANT})")
    p.add_argument("--damping-model", default="assembled", choices=["assembled", "component"],
                   help="0.5 %% modal damping on the assembled modes or on the clamped segment "
                        "modes (default: assembled)")
    p.add_argument("--starts", type=int, default=None,
                   help=f"random starts per strategy, 0..{MAX_ELMO_STARTS} (default 2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random starts (default 0)")
    p.add_argument("--max-iter", type=int, default=None,
                   help=f"iterations of one local run: the search budget, 1..{MAX_ELMO_ITER} "
                        "(default 150)")
    p.add_argument("--method", default="alternate", choices=["alternate", "nonsmooth"],
                   help="local method of every search: LMI path steps alternating with the "
                        "nonsmooth optimizer, or the nonsmooth optimizer alone (default "
                        "alternate)")
    p.add_argument("--modes", type=int, default=None,
                   help=f"FE modes per segment, 1..{MAX_MODES} (default: the model's 4; "
                        "smaller is faster)")
    p.add_argument("--out", default="elmo_report", help="report folder (default elmo_report)")
    p.add_argument("--search-hz", default=None, metavar="HZ[,HZ...]",
                   help=f"search models (at most {MAX_SEARCH_MODELS}): flexible modes kept "
                        "[Hz], comma-separated, 'full' for the untruncated model; the full "
                        "model decides (default 30,100)")
    p.add_argument("--xi", type=float, default=0.7, help="template damping (default 0.7)")
    p.add_argument("--target", type=float, default=1.05,
                   help="gamma_performance target (default 1.05)")
    p.add_argument("--pareto-masses", type=int, default=None,
                   help=f"masses of the certified trade-off grid over [60, 70] kg, 0 = off, "
                        f"else 2..{MAX_MASSES} (default 3)")
    p.add_argument("--limit-masses", default=None, metavar="KG[,KG...]|off",
                   help=f"masses of the certified limits of performance, at most {MAX_MASSES} "
                        "(default 60,65,70)")
    p.add_argument("--robust-range", default=None, metavar="LO:HI|off",
                   help="payload masses [kg] over which each design is certified for every "
                        "mass, and the range of the certified max payload mass M* (default "
                        "60:70; with --quick 60:65, a range given is kept)")
    p.add_argument("--max-mass-target", type=float, default=None, metavar="GAMMA",
                   help="target of the certified max payload mass M* (default: strategy I's "
                        "certified gamma_performance at 60 kg)")
    p.add_argument("--robust-codesign", default="off", metavar="KG[,KG...]|off",
                   help="also tune one controller per strategy for these masses at once (e.g. "
                        f"60,65,70; at most {MAX_MASSES}) and certify it over the robust range "
                        "(default off)")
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
                        "tcp://HOST:PORT, which must answer within 2 s (same results; default "
                        "processes)")
    p.add_argument("--workers", type=int, default=2,
                   help=f"local processes of the 'processes' executor, 1..{MAX_WORKERS} "
                        "(default 2)")
    p.add_argument("--bracket", action="store_true",
                   help="also bracket what any controller of each strategy can do: L (proven "
                        "for every controller, roll-offs included) and U (a certified "
                        "unstructured controller, every sensor to every actuator) at 60 kg, "
                        "in summary.json as any_controller (default off: it costs more "
                        "than the main job's 20 %% budget)")
    p.add_argument("--quick", action="store_true",
                   help="small budgets: no random start (--starts 0), short runs (--max-iter "
                        "25), no Pareto grid (--pareto-masses 0), one search model and one "
                        "limit mass (the first given; default 30 Hz and 60 kg); giving one of "
                        "these options with another value is refused")
    p.set_defaults(func=run)


def _opt(args, name: str):
    """An option's value: given on the command line, else its default (:data:`DEFAULTS`)."""
    v = getattr(args, name, None)
    return DEFAULTS[name] if v is None else v


def _check_counts(args) -> None:
    """Every count within its bounds (lmi_codesign.sizes), before anything else."""
    from ..errors import StructureError

    for name, lo, hi in (("starts", 0, MAX_ELMO_STARTS), ("workers", 1, MAX_WORKERS),
                         ("max_iter", 1, MAX_ELMO_ITER), ("modes", 1, MAX_MODES),
                         ("pareto_masses", 0, MAX_MASSES)):
        v = getattr(args, name, None)
        if v is not None and not lo <= v <= hi:
            raise StructureError(f"--{name.replace('_', '-')}: expected {lo}..{hi}, found {v}")
    if getattr(args, "seed", None) is not None and args.seed < 0:
        raise StructureError(f"--seed: expected an integer >= 0, found {args.seed}")
    if getattr(args, "pareto_masses", None) == 1:
        raise StructureError("--pareto-masses must be 0 or >= 2, found 1")
    hz = _frequencies(_opt(args, "search_hz"))
    if len(hz) > MAX_SEARCH_MODELS:
        raise StructureError(f"--search-hz: at most {MAX_SEARCH_MODELS} search models, found "
                             f"{len(hz)}")
    for flag, text in (("--limit-masses", _opt(args, "limit_masses")),
                       ("--robust-codesign", getattr(args, "robust_codesign", "off"))):
        masses = _masses(text, flag)
        if len(masses) > MAX_MASSES:
            raise StructureError(f"{flag}: at most {MAX_MASSES} masses, found {len(masses)}")


def _check_quick(args) -> None:
    """``--quick`` with an option it fixes set to another value is refused (:data:`QUICK`)."""
    from ..errors import StructureError

    if not getattr(args, "quick", False):
        return
    for name, fixed in QUICK.items():
        v = getattr(args, name, None)
        if v is not None and v != fixed:
            flag = "--" + name.replace("_", "-")
            raise StructureError(f"{flag} {v}: --quick fixes {flag} to {fixed}; leave out "
                                 f"--quick or {flag}")
    for name, what in (("search_hz", "search model"), ("limit_masses", "limit mass")):
        v = getattr(args, name, None)
        if v is not None and len(v.split(",")) > 1 and v.strip().lower() != "off":
            flag = "--" + name.replace("_", "-")
            raise StructureError(f"{flag} {v}: --quick uses one {what} (the first given); give "
                                 f"one value or leave out --quick")


def _check(args) -> None:
    """Validate every option before any work starts (raises a named error).

    Order: counts and their bounds, the ``--quick`` conflicts, the values, the executor (a
    scheduler address must answer now), and last the ``--out`` folder (created and written to
    as a test, then removed).
    """
    from ..errors import StructureError
    from ._checks import check_executor, check_out_folder

    _check_counts(args)
    _check_quick(args)
    for name in ("xi", "target", "torque"):
        v = getattr(args, name, None)
        if v is not None and not (math.isfinite(v) and v > 0):
            raise StructureError(f"--{name} must be positive and finite, found {v}")
    _range(_opt(args, "robust_range"))
    mt = getattr(args, "max_mass_target", None)
    if mt is not None and not (math.isfinite(mt) and mt > 0):
        raise StructureError(f"--max-mass-target must be positive and finite, found {mt}")
    _optional_positive(getattr(args, "voltage_limit", "none"), "--voltage-limit")
    _optional_positive(getattr(args, "torque_limit", "none"), "--torque-limit")
    if getattr(args, "executor", None) not in (None, "serial", "processes"):
        check_executor("", args.executor)
    if getattr(args, "out", None) is not None:
        check_out_folder("", "--out", args.out)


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
    co = CodesignOptions(starts=_opt(args, "starts"), seed=args.seed,
                         max_iter=_opt(args, "max_iter"), method=args.method,
                         reduced_hz=_frequencies(_opt(args, "search_hz")),
                         pareto_masses=_opt(args, "pareto_masses"), target=args.target,
                         executor=executor)
    masses = _masses(_opt(args, "limit_masses"), "--limit-masses")
    rng = _range(_opt(args, "robust_range"))
    if args.quick:
        co = quick_codesign(co)
        masses = masses[:1]
        if rng is not None and getattr(args, "robust_range", None) is None:
            rng = (60.0, 65.0)
    return RunOptions(variant=args.variant, strategies=tuple(args.strategy or
                                                             ("I", "II", "III", "IV")),
                      modes=args.modes, damping_model=args.damping_model, design=design,
                      codesign=co, limit_masses=masses, robust_range=rng,
                      max_mass_target=getattr(args, "max_mass_target", None),
                      robust_codesign_masses=_masses(getattr(args, "robust_codesign", "off"),
                                                     "--robust-codesign"),
                      scenario=ScenarioOptions(magnitude=args.torque),
                      bracket=_bracket_options(args))


def _bracket_options(args):
    """The bracket stage's budget of ``--bracket`` (None without it; ``--quick``: one hop and
    no reduced orders)."""
    from ..elmo.anyctrl import BracketOptions
    from ..elmo.anyctrl import UpperBudget

    if not getattr(args, "bracket", False):
        return None
    if args.quick:
        return BracketOptions(upper=UpperBudget(hops=1), reduce=False, fullorder_masses=())
    return BracketOptions()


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
    _check(args)         # bad input: exit 2 with one line, before any model is built
    logging.basicConfig(level=logging.WARNING)
    # a named error raised during the run is reported by the common handler of
    # lmi_codesign.cli: bad input (exit 2) or a failed computation (exit 1)
    _, missing = run_elmo(args)
    return EXIT_MISSING if missing else 0

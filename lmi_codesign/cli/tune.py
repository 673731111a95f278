"""``lmi-codesign tune (PLANT | --compleib NAME) [options]``: structured H-infinity tuning.

Without ``--structure`` the controller is a full static gain (``--order 0``, static output
feedback) or a full state-space controller of ``--order K`` states, and the requirement is the
plant's ``w -> z`` norm. ``--structure FILE`` (TOML or JSON, see
:mod:`lmi_codesign.synthesis.config`) gives blocks, requirements and fixed plant parameters.
One progress line per start and per phase goes to stderr (``--verbose``: also one per iteration
and per LMI step); the result (certified interval) to stdout, or one JSON object with
``--json`` (its ``best_start`` is the start number as the progress lines print it, 1-based).
Iteration budgets decide every run; ``--time-limit`` is a safety stop, and a run it ends says
so (a line on stderr and the result's ``status``). Every option, the output paths' suffixes
and folders, the executor (a scheduler address must answer within 2 s) and the controller
order (at most the plant's state count: a full-order H-infinity controller needs no more) are
checked before any work starts; a plant file may have at most
:data:`~lmi_codesign.sizes.MAX_TUNE_STATES` states. Exit codes: 0
certified, 1 not certified (or no stabilizing start), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from ..sizes import MAX_ITER, MAX_PLANT_FILE_BYTES, MAX_STARTS, MAX_TUNE_STATES

__all__ = ["register", "run", "MAX_STARTS", "MAX_ITER"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "tune", help="tune a structured controller (multistart, certified)",
        description="Tune a structured controller minimizing the largest normalized "
                    "closed-loop H-infinity norm from seeded random starts, then certify the "
                    "best one. Exit: 0 certified, 1 not certified or not stabilized, "
                    "2 bad input.")
    p.add_argument("plant", nargs="?", help="plant file (.json or .mat, as 'certify' reads)")
    p.add_argument("--compleib", metavar="NAME", help="a shipped COMPleib problem (e.g. AC15)")
    p.add_argument("--order", type=int, default=None, metavar="K",
                   help="controller order without --structure (default 0: static output "
                        "feedback)")
    p.add_argument("--structure", metavar="FILE",
                   help="TOML/JSON file of blocks, requirements and fixed parameters")
    p.add_argument("--starts", type=int, default=5,
                   help=f"number of starts, 1..{MAX_STARTS} (default 5)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random starts (default 0)")
    p.add_argument("--method", default=None,
                   help="synthesis method: nonsmooth, lmi or alternate (default: the "
                        "registered default; nonsmooth when the LMI path is not installed)")
    p.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                   help="wall-clock safety stop of the synthesis, shared equally by the starts "
                        "(the iteration budgets decide a run; a run this stops is reported, "
                        "its result then depends on the machine's load)")
    p.add_argument("--max-iter", type=int, default=None, metavar="N",
                   help=f"iteration budget of each start and nonsmooth phase, 0..{MAX_ITER} "
                        "(default 500)")
    p.add_argument("--executor", "--scheduler", dest="executor", default="serial",
                   help="where starts run: serial, processes, or a Dask scheduler address "
                        "tcp://HOST:PORT (--scheduler is the same option)")
    p.add_argument("--no-certify", action="store_true", help="skip the certification")
    p.add_argument("--no-bracket", action="store_true",
                   help="do not place the design in the certified bracket [L, U] of any "
                        "controller")
    p.add_argument("--bracket", action="store_true",
                   help="compute the full-order bracket even above the state bound "
                        "(lmi_codesign.sizes.MAX_BRACKET_STATES)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("-o", "--output", metavar="RESULT.json", help="write the full result")
    p.add_argument("--controller-out", metavar="K.mat|K.json",
                   help="write the tuned controller (HIFOO a, b, c, d)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    p.add_argument("--verbose", dest="progress_verbose", action="store_true",
                   help="progress lines for every iteration and LMI step, not only one per "
                        "start and phase")
    p.set_defaults(func=run)


def _plant(args):
    from ..errors import InputFormatError

    if bool(args.plant) == bool(args.compleib):
        raise InputFormatError("tune: give either a PLANT file or --compleib NAME")
    if getattr(args, "bracket", False) and getattr(args, "no_bracket", False):
        raise InputFormatError("tune: expected at most one of --bracket and --no-bracket, "
                               "found both")
    if args.compleib:
        from .. import compleib

        return compleib.load(args.compleib)
    from ..io import read_plant

    return read_plant(args.plant, MAX_TUNE_STATES, MAX_PLANT_FILE_BYTES)


def build_problem(args, plant=None):
    """The tuning problem of the command line (plant, structure, requirements)."""
    from ..errors import InputFormatError
    from ..synthesis.config import default_structure, load_config
    from ..synthesis.problem import TuningProblem

    plant = plant if plant is not None else _plant(args)
    if args.structure:
        if args.order is not None:
            raise InputFormatError("tune: --order applies to the default full controller; it "
                                   "cannot be combined with --structure")
        cfg = load_config(args.structure, plant)
        return TuningProblem(plant, cfg.structure, cfg.requirements,
                             fixed_parameters=cfg.fixed_parameters or None)
    order = 0 if args.order is None else args.order
    _check_order(order, plant)
    return TuningProblem(plant, default_structure(plant, order))


def _check_order(order: int, plant) -> None:
    from ..errors import InputFormatError

    n = plant.n_states
    if order < 0 or order > max(n, 1):
        raise InputFormatError(f"tune: expected --order in 0..{max(n, 1)} for {plant.name} "
                               f"({n} states; a full-order H-infinity controller has as many "
                               f"states as the plant, more never helps), found {order}")


def _check_output(path: str | None, option: str, suffixes: tuple[str, ...]) -> None:
    from ..errors import InputFormatError

    if path is None:
        return
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise InputFormatError(f"tune: {option} {path}: expected a {' or '.join(suffixes)} "
                               f"file, found suffix {p.suffix!r}")
    if not p.parent.is_dir():
        raise InputFormatError(f"tune: {option} {path}: the folder {str(p.parent)!r} does not "
                               "exist")


def _check(args: argparse.Namespace) -> None:
    """Fail fast: every option checked before the plant is read or any work starts."""
    from ..errors import InputFormatError
    from ._checks import check_executor

    if bool(args.plant) == bool(args.compleib):
        raise InputFormatError("tune: give either a PLANT file or --compleib NAME")
    if not 1 <= args.starts <= MAX_STARTS:
        raise InputFormatError(f"tune: expected --starts in 1..{MAX_STARTS}, found "
                               f"{args.starts}")
    if args.seed < 0:
        raise InputFormatError(f"tune: expected --seed >= 0, found {args.seed}")
    if args.time_limit is not None and not (math.isfinite(args.time_limit)
                                            and args.time_limit > 0):
        raise InputFormatError(f"tune: expected a positive --time-limit, found "
                               f"{args.time_limit}")
    if args.max_iter is not None and not 0 <= args.max_iter <= MAX_ITER:
        raise InputFormatError(f"tune: expected --max-iter in 0..{MAX_ITER}, found "
                               f"{args.max_iter}")
    if args.order is not None and args.order < 0:
        raise InputFormatError(f"tune: expected --order >= 0, found {args.order}")
    if args.structure and args.order is not None:
        raise InputFormatError("tune: --order applies to the default full controller; it "
                               "cannot be combined with --structure")
    if args.structure and not Path(args.structure).is_file():
        raise InputFormatError(f"tune: --structure {args.structure}: no such file")
    _check_output(args.output, "-o", (".json",))
    _check_output(args.controller_out, "--controller-out", (".json", ".mat"))
    check_executor("tune", args.executor)


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    _check(args)
    from ..errors import InputFormatError
    from ..synthesis import KNOWN_METHODS, default_method, run_method
    from ..synthesis.nonsmooth.multistart import TuneOptions
    from ..synthesis.nonsmooth.optimizer import NonsmoothOptions

    method = args.method or default_method()
    if method not in KNOWN_METHODS:
        raise InputFormatError(f"tune: unknown method {method!r}; expected one of "
                               f"{list(KNOWN_METHODS)}")
    plant = _plant(args)
    if not args.structure:
        _check_order(0 if args.order is None else args.order, plant)
    problem = build_problem(args, plant)
    ns = NonsmoothOptions()
    if args.max_iter is not None:
        ns = replace(ns, max_iter=args.max_iter)
    opts = TuneOptions(starts=args.starts, seed=args.seed, time_limit=args.time_limit,
                       nonsmooth=ns, certify=not args.no_certify, executor=args.executor,
                       verbose=bool(getattr(args, "progress_verbose", False)))

    def progress(line: str) -> None:
        if not args.quiet:
            print(line, file=sys.stderr, flush=True)

    progress(f"tune {problem.name}: method {method}, {problem.n_parameters} parameters, "
             f"{len(problem.channels)} channel(s), {args.starts} starts, seed {args.seed}")
    result = run_method(method, problem, opts, progress)
    stops = result.extra.get("safety_stops") or []
    if stops:
        print(f"tune {problem.name}: the --time-limit safety stop ended {len(stops)} phase(s) "
              f"({', '.join(stops)}): the result depends on this machine's speed and load "
              f"(status: {result.status})", file=sys.stderr, flush=True)
    if args.output:
        result.write(args.output)
    if args.controller_out:
        result.write_controller(args.controller_out)
    ac = _any_controller(problem, args)
    if args.json:
        d = result.to_dict()
        keys = ("gamma_lo", "gamma_hi", "certified", "gamma", "stable", "controller", "time_s",
                "starts", "seed", "method", "gamma_per_requirement", "values",
                "plant_parameters", "best_start", "iterations", "status", "extra")
        out = {"problem": result.problem, **{k: d[k] for k in keys}}
        # the start number as the progress lines print it ("start 3/5"), not a 0-based index
        if out["best_start"] is not None:
            out["best_start"] = int(out["best_start"]) + 1
        # the LMI-path methods' summary keys (gamma_full is None when not trustworthy)
        for k in ("gamma_full", "gap", "phase_iterations"):
            if k in d["extra"]:
                out[k] = d["extra"][k]
        design = result.gamma_hi if result.certified else None
        out["any_controller"] = None if ac is None else ac.to_dict()
        out["cost_vs_U"] = None if ac is None else ac.cost_vs_U(design)
        out["gap_vs_L"] = None if ac is None else ac.gap_vs_L(design)
        print(json.dumps(out))
    else:
        print(result.summary())
        if ac is not None:
            print(ac.interval_text())
            print(ac.design_text(result.gamma_hi if result.certified else None))
    if ac is not None and ac.bracket is None and ac.notes and not args.quiet:
        print(f"tune {problem.name}: {ac.notes[0]}", file=sys.stderr)
    return 0 if result.certified and result.stable else 1


def _any_controller(problem, args):
    """The certified bracket ``[L, U]`` the tuned design is placed in (None with
    ``--no-bracket``): the proven limit of the problem and, for one channel of a plant of at
    most :data:`~lmi_codesign.sizes.MAX_BRACKET_STATES` states (or with ``--bracket``), the
    full-order bracket of that channel."""
    import logging

    from ..certify.fullorder.place import any_controller_bracket, combine
    from ..errors import LmiCodesignError
    from ..synthesis.bounds.limits_problem import combined_plant, problem_limit
    from ..synthesis.bounds.upper_polish import refined_bracket

    if getattr(args, "no_bracket", False):
        return None
    try:
        lim = problem_limit(problem)
        plant, _ = combined_plant(problem)
    except LmiCodesignError as exc:   # e.g. a tuned plant parameter or an open-loop channel
        logging.getLogger(__name__).info("no performance limit: %s", exc)
        return combine(None, None, (f"no bound for every controller: {exc}",))
    if len(problem.channels) != 1:
        return combine(lim, None, ("full-order bracket skipped: it applies to one channel, "
                                   f"the problem has {len(problem.channels)}",))
    return any_controller_bracket(plant, lim, force=getattr(args, "bracket", False),
                                  refine=refined_bracket)

"""``lmi-codesign compare``: certify several designs on one plant and tabulate the verdicts.

Each design is placed in the certified bracket ``[L, U]`` of any controller
(:mod:`lmi_codesign.certify.fullorder.place`), computed by default on plants of at most
:data:`~lmi_codesign.sizes.MAX_BRACKET_STATES` states (``--bracket`` forces it above, where a
note says it was skipped; ``--no-bracket`` skips it and the float full-order estimate).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..sizes import (MAX_BRACKET_STATES, MAX_DESIGNS, MAX_FULL_ORDER_STATES, MAX_LOOP_STATES,
                     MAX_PLANT_FILE_BYTES)

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compare", help="certify designs from several tools on the same plant, in one table",
        description="Certify each design (HIFOO/hinfstruct/systune/our own) on the same plant and "
                    "compare the gamma each tool reported with the proven interval. Exit code: 0 "
                    "when no reported gamma is contradicted, 1 when one is, 2 on bad input.")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--plant", type=Path, help="plant file (.json/.mat, the certify format)")
    src.add_argument("--compleib", metavar="NAME", help="a shipped COMPleib problem")
    p.add_argument("designs", nargs="+", metavar="DESIGN",
                   help="design files: .mat/.json with a,b,c,d (or d) or Kp,Ki,Kd,Tf, and an "
                        "optional 'gamma' (reported) and 'tool'; TOOL=FILE sets the tool name; "
                        "a SynthesisResult JSON from 'lmi-codesign tune -o' is accepted too")
    p.add_argument("--no-bracket", "--no-gap", dest="no_bracket", action="store_true",
                   help="skip the certified bracket [L, U] of any controller (and the float "
                        "full-order estimate)")
    p.add_argument("--bracket", action="store_true",
                   help=f"compute the bracket even above {MAX_BRACKET_STATES} states")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    p.add_argument("--csv", type=Path, metavar="FILE", help="also write the table as CSV")
    p.set_defaults(func=run)


def _load_design(spec: str, plant):
    from ..compare import Design, read_design

    tool = None
    if "=" in spec and not Path(spec).exists():
        tool, spec = spec.split("=", 1)
    path = Path(spec)
    from ..io import load_fields

    fields = load_fields(path, MAX_PLANT_FILE_BYTES)
    if "controller" in fields and isinstance(fields["controller"], dict):
        # a SynthesisResult written by 'lmi-codesign tune -o'
        from ..io import controller_from_dict

        ctrl = controller_from_dict(fields["controller"], plant, name=path.stem, where=str(path))
        reported = fields.get("gamma_hi", fields.get("gamma"))
        design = Design(tool or "lmi_codesign", ctrl,
                        _reported(reported, path) if reported is not None else None, str(path))
    else:
        design = read_design(path, plant, tool=tool)
    if design.reported_gamma is not None:
        _reported(design.reported_gamma, path)
    n = plant.n_states + design.controller.n_states
    if n > MAX_LOOP_STATES:
        from ..errors import InputFormatError

        raise InputFormatError(f"compare: {path}: the closed loop has {n} states, more than "
                               f"the {MAX_LOOP_STATES} the certifier accepts (lmi_codesign.sizes)")
    return design


def _reported(value, path: Path) -> float:
    """A design's reported gamma: a positive finite number (NaN is not silently ignored)."""
    from ..errors import InputFormatError
    from ..strictread import describe

    try:
        g = float(value)
    except (TypeError, ValueError):
        raise InputFormatError(f"{path}: field 'gamma' (the reported gamma) must be a number, "
                               f"found {describe(value)}") from None
    if math.isnan(g) or not g > 0:
        raise InputFormatError(f"{path}: field 'gamma' (the reported gamma) must be a positive "
                               f"number (or inf for a design its tool reported unstable), found "
                               f"{g!r}; leave the field out if the tool reported none")
    return g


def run(args: argparse.Namespace) -> int:
    from ..compare import compare
    from ..errors import InputFormatError

    if len(args.designs) > MAX_DESIGNS:
        raise InputFormatError(f"compare: at most {MAX_DESIGNS} designs, found "
                               f"{len(args.designs)}")
    if args.csv is not None and not args.csv.parent.is_dir():
        raise InputFormatError(f"compare: --csv {args.csv}: the folder {str(args.csv.parent)!r} "
                               "does not exist")
    if args.compleib:
        from .. import compleib

        plant = compleib.load(args.compleib)
    else:
        from ..io import read_plant

        plant = read_plant(args.plant, MAX_LOOP_STATES, MAX_PLANT_FILE_BYTES)
    if args.bracket and args.no_bracket:
        raise InputFormatError("compare: expected at most one of --bracket and --no-bracket, "
                               "found both")
    designs = [_load_design(s, plant) for s in args.designs]
    ac, gf = None, None
    if not args.no_bracket:
        from ..certify.fullorder.place import any_controller_bracket
        from ..certify.limits import performance_limit
        from ..synthesis.bounds.upper_polish import refined_bracket

        ac = any_controller_bracket(plant, performance_limit(plant), force=args.bracket,
                                    refine=refined_bracket)
        for note in ac.notes[:1] if ac.bracket is None else ():
            print(f"lmi-codesign compare: {note}", file=sys.stderr)
        gf = _gamma_full(plant)
    result = compare(plant, designs, any_controller=ac, gamma_full=gf)
    if args.csv:
        args.csv.write_text(result.to_csv())
    print(result.to_json() if args.json else result.table())
    return 1 if any(r.flagged for r in result.rows) else 0


def _gamma_full(plant) -> float | None:
    """The float full-order optimum of the plant's w -> z channel (an estimate shown for
    information, never a bound), or None."""
    if plant.n_states > MAX_FULL_ORDER_STATES:
        print(f"lmi-codesign compare: full-order bound skipped ({plant.n_states} states, more "
              f"than {MAX_FULL_ORDER_STATES}: its float estimate is not computed)",
              file=sys.stderr)
        return None
    try:
        from ..synthesis.bounds.fullorder import gamma_full
    except ImportError as exc:  # cvxpy missing: the comparison itself still runs
        print(f"lmi-codesign compare: full-order estimate unavailable ({exc})", file=sys.stderr)
        return None
    try:
        res = gamma_full(plant)
    except Exception as exc:  # a failed bound must not hide the comparison itself
        print(f"lmi-codesign compare: full-order estimate unavailable ({exc})", file=sys.stderr)
        return None
    if not res.trustworthy:
        print(f"lmi-codesign compare: full-order float estimate not trustworthy ({res.reason})",
              file=sys.stderr)
    elif res.details.get("method", "full") != "full" or any(
            b.details.get("method", "full") != "full" for b in res.per_channel):
        # a singular plant: the float value is that of a relaxation of gamma_full
        print(f"lmi-codesign compare: the float estimate gamma_full is a relaxation's "
              f"({res.reason})", file=sys.stderr)
    return res.value

"""``lmi-codesign limits (PLANT | --compleib NAME) [--channels ...] [--json] [-o CERT]``.

Proves a lower bound of the closed-loop H-infinity norm that holds for *every* stabilizing
controller (:func:`lmi_codesign.certify.limits.prove.performance_limit`) and writes its certificate
(``lmi_codesign.limit-certificate/1``, checked by ``lmi-codesign verify``). ``--channels`` gives
several channels sharing the loop as ``NAME=z1,z2:w1,w2`` (the bound is then on the largest
channel norm); ``--integral y:u`` adds the DC floor of a loop that every admissible controller
integrates. JSON keys: ``gamma_lo_any_controller``, ``frequency``, ``certificate``, ``method``
(and the rest of :meth:`PerformanceLimit.to_dict`).

On one ``w -> z`` channel of a plant of at most :data:`~lmi_codesign.sizes.MAX_BRACKET_STATES`
states the certified full-order bracket ``[L, U]`` is computed too
(:mod:`lmi_codesign.certify.fullorder.place`; ``--no-bracket`` skips it, ``--bracket`` forces
it above the bound, where a one-line note on stderr says it was skipped): then
``gamma_lo_any_controller`` is ``L``, the larger of the frequency-wise and the full-order
bound, ``lower_method`` names the one that proved it, and ``gamma_hi_any_controller``,
``upper_method``, ``controller_certificate`` and ``ratio`` (``U / L``) are added. With
``--channels`` (and no ``--integral``) the bracket is that of the largest channel norm
(:func:`lmi_codesign.certify.fullorder.multichannel.multichannel_bracket`: ``L`` the larger of
the frequency-wise limit and the channels' full-order bounds, ``U`` one certified full-order
controller on every channel); ``--bracket-output`` writes its file
(``lmi_codesign.multichannel-bracket/1``, checked by ``lmi-codesign verify``) and the JSON adds
``gamma_lo_fullorder_by_channel``, ``binding_channel`` and ``bracket_certificate``. Exit codes:
0 proven, 1 not proven, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from ..sizes import (MAX_BRACKET_STATES, MAX_CHANNELS, MAX_GRID_POINTS, MAX_PLANT_FILE_BYTES,
                     MAX_PLANT_STATES)

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "limits", help="prove the best gamma any controller can reach (a lower bound)",
        description="Prove a lower bound of the closed-loop H-infinity norm valid for every "
                    "stabilizing controller of any order and structure (Parrott / dual bound at "
                    "one frequency, proven in ball arithmetic). Exit: 0 proven, 1 not proven, "
                    "2 bad input.")
    p.add_argument("plant", nargs="?", help="plant file (.json or .mat, as 'certify' reads)")
    p.add_argument("--compleib", metavar="NAME", help="a shipped COMPleib problem (e.g. AC15)")
    p.add_argument("--channels", nargs="+", metavar="NAME=Z:W",
                   help="channels sharing the loop, each NAME=z1,z2:w1,w2 (signal names); "
                        "default one channel from every w to every z")
    p.add_argument("--integral", nargs="+", metavar="Y:U", default=(),
                   help="loops integrated by every admissible controller (adds the DC floor)")
    p.add_argument("--grid", type=int, default=None, metavar="N",
                   help=f"frequency grid points, 2..{MAX_GRID_POINTS} (default 120)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("-o", "--output", metavar="CERT.json", help="write the certificate")
    p.add_argument("--bracket", action="store_true",
                   help="prove the full-order bracket [L, U] (elimination-LMI Farkas "
                        "certificates and a certified full-order controller) even "
                        f"above {MAX_BRACKET_STATES} states, where it is skipped by default")
    p.add_argument("--no-bracket", action="store_true",
                   help="skip the full-order bracket (only the frequency-wise limit)")
    p.add_argument("--fullorder-output", metavar="CERT.json",
                   help="write the full-order lower-bound certificate (needs the bracket)")
    p.add_argument("--controller-output", metavar="CERT.json",
                   help="write the controller's closed-loop certificate (needs the bracket)")
    p.add_argument("--bracket-output", metavar="BRACKET.json",
                   help="with --channels: write the multi-channel bracket file (every "
                        "channel's full-order bound and the controller's certificates)")
    p.set_defaults(func=run)


def _channels(specs):
    from ..errors import InputFormatError

    if not specs:
        return None
    out = []
    for s in specs:
        name, sep, rest = s.partition("=")
        zs, sep2, ws = rest.partition(":")
        if not (sep and sep2 and name and zs and ws):
            raise InputFormatError(f"limits: --channels expects NAME=z1,z2:w1,w2, found {s!r}")
        out.append((name, zs.split(","), ws.split(",")))
    if len(out) > MAX_CHANNELS:
        raise InputFormatError(f"limits: at most {MAX_CHANNELS} --channels, found {len(out)}")
    names = [c[0] for c in out]
    if len(set(names)) != len(names):
        raise InputFormatError(f"limits: --channels names must be distinct, found "
                               f"{sorted({n for n in names if names.count(n) > 1})} repeated")
    return out


def _integral(specs) -> list[tuple[str, str]]:
    """``--integral Y:U ...``: each measurement and each control in one loop at most."""
    from ..errors import InputFormatError

    loops = []
    for s in specs:
        y, sep, u = s.partition(":")
        if not (sep and y and u):
            raise InputFormatError(f"limits: --integral expects Y:U, found {s!r}")
        loops.append((y, u))
    for i, what in ((0, "measurement"), (1, "control")):
        names = [lp[i] for lp in loops]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise InputFormatError(f"limits: --integral names each {what} once (one "
                                   f"integrated loop per signal), found {twice} repeated")
    return loops


def run(args: argparse.Namespace) -> int:
    from ..errors import InputFormatError

    _check_bracket_options(args)
    if bool(args.plant) == bool(args.compleib):
        raise InputFormatError("limits: give either a PLANT file or --compleib NAME")
    loops = _integral(args.integral)
    if args.grid is not None and not 2 <= args.grid <= MAX_GRID_POINTS:
        raise InputFormatError(f"limits: expected --grid in 2..{MAX_GRID_POINTS}, found "
                               f"{args.grid}")
    channels = _channels(args.channels)
    if args.output:
        from pathlib import Path

        if not Path(args.output).parent.is_dir():
            raise InputFormatError(f"limits: -o {args.output}: the folder "
                                   f"{str(Path(args.output).parent)!r} does not exist")
    if args.compleib:
        from .. import compleib

        plant = compleib.load(args.compleib)
    else:
        from ..io import read_plant

        plant = read_plant(args.plant, MAX_PLANT_STATES, MAX_PLANT_FILE_BYTES)
    from ..certify.limits import LimitOptions, performance_limit

    opts = LimitOptions() if args.grid is None else LimitOptions(grid_points=args.grid)
    res = performance_limit(plant, channels, opts, integral_loops=loops or None)
    if _wants_bracket(args, plant):
        if channels:
            return _multichannel_bracket(args, plant, res, channels)
        return _bracket(args, plant, res)
    if args.output and res.certified:
        res.write(args.output)
    if args.json:
        out = res.to_dict()
        out["certificate"] = args.output if (args.output and res.certified) else None
        print(json.dumps(out))
    elif res.certified:
        f = res.frequency
        where = "infinite frequency" if math.isinf(f) else f"omega = {f:.6g} rad/s"
        print(f"{plant.name}: every controller has gamma >= {res.gamma_lo_any_controller:.8g} "
              f"({res.method} bound at {where}; {res.assumption})"
              + (f"; certificate {args.output}" if args.output else ""))
    if not res.certified:
        print(f"lmi-codesign limits: not proven: {res.reason}", file=sys.stderr)
        return 1
    return 0


def _outputs(args: argparse.Namespace) -> list[tuple[str, str]]:
    return [(opt, val) for opt, val in
            (("--fullorder-output", getattr(args, "fullorder_output", None)),
             ("--controller-output", getattr(args, "controller_output", None))) if val]


def _check_bracket_options(args: argparse.Namespace) -> None:
    """The bracket options, checked before any work."""
    from ..errors import InputFormatError

    bracket, skip = getattr(args, "bracket", False), getattr(args, "no_bracket", False)
    if bracket and skip:
        raise InputFormatError("limits: expected at most one of --bracket and --no-bracket, "
                               "found both")
    if bracket and args.integral:
        raise InputFormatError("limits: --bracket does not apply with --integral (the "
                               "integrated loops restrict the controllers; the full-order "
                               "bracket is over all of them)")
    for opt, val in _outputs(args):
        if skip or args.channels or args.integral:
            raise InputFormatError(f"limits: {opt} needs the full-order bracket of one "
                                   f"channel, found {opt} {val!r} with " +
                                   ("--no-bracket" if skip else "--integral" if args.integral
                                    else "--channels (use --bracket-output)"))
    out = getattr(args, "bracket_output", None)
    if out and (skip or not args.channels or args.integral):
        raise InputFormatError(f"limits: --bracket-output needs the multi-channel bracket, "
                               f"found --bracket-output {out!r} " +
                               ("with --no-bracket" if skip else "with --integral"
                                if args.integral else "without --channels (one channel: use "
                                "--fullorder-output and --controller-output)"))
    for opt, val in _outputs(args) + ([("--bracket-output", out)] if out else []):
        from pathlib import Path

        if not Path(val).parent.is_dir():
            raise InputFormatError(f"limits: {opt} {val}: the folder "
                                   f"{str(Path(val).parent)!r} does not exist")


def _wants_bracket(args: argparse.Namespace, plant) -> bool:
    """Whether the bracket runs (one channel; the size rule of
    :func:`~lmi_codesign.certify.fullorder.place.bracket_decision`)."""
    from ..certify.fullorder.place import bracket_decision
    from ..errors import InputFormatError

    if args.integral:
        return False
    run, note = bracket_decision(plant.n_states, force=getattr(args, "bracket", False),
                                 skip=getattr(args, "no_bracket", False))
    if note:
        for opt, val in _outputs(args) + ([("--bracket-output", args.bracket_output)]
                                          if getattr(args, "bracket_output", None) else []):
            raise InputFormatError(f"limits: {opt} {val!r} needs the full-order bracket, "
                                   f"which is skipped above {MAX_BRACKET_STATES} states "
                                   f"({plant.n_states} here): add --bracket")
        print(f"lmi-codesign limits: {note}", file=sys.stderr)
    return run


def _bracket(args: argparse.Namespace, plant, res) -> int:
    """The bracket: ``L = max(frequency-wise limit, full-order L)`` and ``U``."""
    from ..certify.fullorder.bracket import certified_bracket
    from ..certify.fullorder.place import combine
    from ..synthesis.bounds.upper_polish import refined_bracket

    # without --fullorder-output only the larger bound matters: the proven limit is the floor
    # of the Farkas search (levels at or below it are not tried)
    floor = res.gamma_lo_any_controller if (res.certified and not args.fullorder_output) \
        else None
    b = refined_bracket(plant, certified_bracket(plant, floor=floor))
    ac = combine(res, b)
    if args.output and res.certified:
        res.write(args.output)
    if args.fullorder_output and b.L is not None:
        b.lower.write(args.fullorder_output)
    if args.controller_output and b.U is not None:
        b.upper.certificate.write(args.controller_output)
    if args.json:
        out = res.to_dict()
        out.update({"gamma_lo_any_controller": ac.lo, "lower_method": ac.lower_method,
                    "gamma_lo_frequency_wise": ac.lo_frequency_wise,
                    "gamma_lo_fullorder": b.L, "gamma_hi_any_controller": ac.hi,
                    "upper_method": ac.upper_method, "ratio": ac.ratio,
                    "certificate": args.output if (args.output and res.certified) else None,
                    "fullorder_certificate": args.fullorder_output if b.L is not None else None,
                    "controller_certificate": args.controller_output if b.U is not None
                    else None, "bracket_notes": list(b.notes)})
        print(json.dumps(out))
    else:
        fmt = (lambda v: "-" if v is None else f"{v:.8g}")
        print(f"{plant.name}: best gamma of any controller in [{fmt(ac.lo)}, {fmt(ac.hi)}] "
              f"(L: {ac.lower_method or 'not proven'}; U: {ac.upper_method or 'not proven'}); "
              f"U/L = {fmt(ac.ratio)}" + ("; " + "; ".join(b.notes) if b.notes else ""))
    if ac.lo is None:
        print("lmi-codesign limits: not proven: " + (res.reason or "no lower bound"),
              file=sys.stderr)
        return 1
    return 0


def _multichannel_bracket(args: argparse.Namespace, plant, res, channels) -> int:
    """The bracket of the largest channel norm (module docstring)."""
    from ..certify.fullorder.multichannel import multichannel_bracket
    from ..certify.fullorder.multichannel_cert import write_bracket_certificate
    from ..synthesis.bounds.multichannel_upper import refined_multichannel

    b = multichannel_bracket(plant, channels, limit=res if res.certified else None,
                             refine=refined_multichannel)
    if args.output and res.certified:
        res.write(args.output)
    written = None
    if args.bracket_output and (b.lo_fullorder is not None or b.hi is not None):
        written = str(write_bracket_certificate(plant, b, args.bracket_output))
    if args.json:
        out = res.to_dict()
        out.update({"gamma_lo_any_controller": b.lo, "lower_method": b.lower_method or None,
                    "gamma_lo_frequency_wise": b.lo_frequency_wise,
                    "gamma_lo_fullorder": b.lo_fullorder,
                    "gamma_lo_fullorder_by_channel": {c.name: c.L for c in b.channels},
                    "binding_channel": b.binding, "gamma_hi_any_controller": b.hi,
                    "upper_method": b.upper_method or None, "ratio": b.ratio,
                    "order": b.order,
                    "certificate": args.output if (args.output and res.certified) else None,
                    "bracket_certificate": written, "bracket_notes": list(b.notes)})
        print(json.dumps(out))
    else:
        fmt = (lambda v: "-" if v is None else f"{v:.8g}")
        per = ", ".join(f"{c.name} {fmt(c.L)}" for c in b.channels)
        print(f"{plant.name}: best max channel gamma of any controller in [{fmt(b.lo)}, "
              f"{fmt(b.hi)}] (L: {b.lower_method or 'not proven'}; full-order L per channel: "
              f"{per}; U: {b.upper_method or 'not proven'}); U/L = {fmt(b.ratio)}"
              + (f"; bracket file {written}" if written else "")
              + ("; " + "; ".join(b.notes) if b.notes else ""))
    if b.lo is None:
        print("lmi-codesign limits: not proven: " + (res.reason or "no lower bound"),
              file=sys.stderr)
        return 1
    return 0

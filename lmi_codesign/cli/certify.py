"""``lmi-codesign certify (PLANT | --compleib NAME) CONTROLLER [-o CERT.json] [--json]``.

Reads a plant (HIFOO fields, or A, B, C, D with nw, nu, nz, ny; ``.json`` or ``.mat``) or a
shipped COMPleib problem, and a controller (HIFOO ``a, b, c, d``), proves bounds on the
closed-loop H-infinity norm and writes the certificate. ``--example`` certifies the built-in
example (COMPleib AC15 with the shipped static output-feedback controller) and needs no files.
Every option is checked before any work starts. Exit codes: 0 certified, 1 not certified,
2 bad input.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from ..certify.tolerances import CERTIFY_RTOL
from ..sizes import MAX_LOOP_STATES, MAX_PLANT_FILE_BYTES

__all__ = ["register", "run"]

#: Default ``--target-rtol``: the certifier's own default tightness (``target_rtol`` of
#: :func:`lmi_codesign.certify.certify`; its tolerances module imports nothing).
TARGET_RTOL = CERTIFY_RTOL


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "certify", help="prove bounds on the closed-loop H-infinity norm",
        description="Prove gamma_lo <= ||T_wz||_inf <= gamma_hi for a plant and a controller "
                    "(float64 data taken as exact) and write a certificate that "
                    "'lmi-codesign verify' re-checks. Exit: 0 certified, 1 not certified, "
                    "2 bad input.")
    p.add_argument("plant", nargs="?", help="plant file (.json or .mat); omitted with "
                                            "--compleib")
    p.add_argument("controller", nargs="?", help="controller file (.json or .mat)")
    p.add_argument("--compleib", metavar="NAME",
                   help="a shipped COMPleib problem as the plant (e.g. AC15); then the only "
                        "file is the controller")
    p.add_argument("--example", action="store_true",
                   help="certify the built-in example (COMPleib AC15 with a shipped static "
                        "output-feedback controller)")
    p.add_argument("-o", "--output", metavar="CERT.json",
                   help="certificate path (default: <plant>.cert.json in the current directory)")
    p.add_argument("--no-certificate", action="store_true", help="do not write a certificate")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--target-rtol", type=float, default=TARGET_RTOL,
                   help="aim for gamma_hi/gamma_lo - 1 <= this (default 1e-6)")
    p.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                   help="safety stop of the certification (default none: candidate budgets "
                        "decide); checked inside the search, the result says when it stopped")
    p.set_defaults(func=run)


def _check(args: argparse.Namespace) -> None:
    """Fail fast: the options and the output path, before any file is read."""
    from ..errors import InputFormatError

    if args.example and (args.plant or args.controller or args.compleib):
        raise InputFormatError("certify: give either --example or the plant and controller, "
                               "not both")
    if args.compleib and args.controller:
        raise InputFormatError(f"certify: with --compleib {args.compleib} give only the "
                               f"CONTROLLER file, found {args.plant!r} and {args.controller!r}")
    if not args.example and not args.compleib and not (args.plant and args.controller):
        raise InputFormatError("certify: expected PLANT and CONTROLLER files (or --compleib "
                               "NAME CONTROLLER, or --example)")
    if args.compleib and not args.plant:
        raise InputFormatError(f"certify: --compleib {args.compleib} needs the CONTROLLER file")
    if not (math.isfinite(args.target_rtol) and args.target_rtol > 0):
        raise InputFormatError(f"certify: expected --target-rtol > 0, found {args.target_rtol}")
    if args.time_limit is not None and not (math.isfinite(args.time_limit)
                                            and args.time_limit > 0):
        raise InputFormatError(f"certify: expected a positive --time-limit in seconds, found "
                               f"{args.time_limit}")
    if args.output:
        out = Path(args.output)
        if out.suffix.lower() != ".json":
            raise InputFormatError(f"certify: -o {args.output}: a certificate is a .json file, "
                                   f"found suffix {out.suffix!r}")
        if not out.parent.is_dir():
            raise InputFormatError(f"certify: -o {args.output}: the folder "
                                   f"{str(out.parent)!r} does not exist")


def _check_loop(plant, controller) -> None:
    """The closed loop (plant plus controller states) within the certifier's size bound."""
    from ..errors import InputFormatError

    n = plant.n_states + controller.n_states
    if n > MAX_LOOP_STATES:
        raise InputFormatError(f"certify: the closed loop has {n} states ({plant.n_states} of "
                               f"the plant, {controller.n_states} of the controller), more "
                               f"than the {MAX_LOOP_STATES} the certifier accepts "
                               "(lmi_codesign.sizes)")


def run(args: argparse.Namespace) -> int:
    _check(args)
    from ..certify.certificate import certify
    from ..certify.report import summary
    from ..io import read_controller, read_plant
    from ..jsonvalues import json_number

    if args.example:
        from ..certify.example import example_ac15

        plant, controller = example_ac15()
        stem = "ac15_example"
        sources = {"plant": "built-in COMPleib AC15", "controller": "built-in example"}
    elif args.compleib:
        from .. import compleib

        plant = compleib.load(args.compleib)
        controller = read_controller(args.plant, plant, MAX_LOOP_STATES, MAX_PLANT_FILE_BYTES)
        stem = plant.name.lower()
        sources = {"plant": f"built-in COMPleib {plant.name}", "controller": args.plant}
    else:
        plant = read_plant(args.plant, MAX_LOOP_STATES, MAX_PLANT_FILE_BYTES)
        controller = read_controller(args.controller, plant, MAX_LOOP_STATES,
                                     MAX_PLANT_FILE_BYTES)
        stem = Path(args.plant).stem
        sources = {"plant": args.plant, "controller": args.controller}
    _check_loop(plant, controller)
    cert = certify(plant, controller, target_rtol=args.target_rtol, time_limit=args.time_limit)
    path = None
    if cert.certified and not args.no_certificate:
        path = str(cert.write(args.output or f"{stem}.cert.json"))
    b = cert.bound
    if args.json:
        out = {"certified": b.certified, "stable": b.stable,
               "gamma_lo": json_number(b.gamma_lo), "gamma_hi": json_number(b.gamma_hi),
               "peak_frequency": json_number(b.peak_frequency),
               "peak_at_infinity": bool(b.peak_frequency == math.inf),
               "certificate": path, "tightness": b.tightness, "method": b.method,
               "time_s": b.time_s, "reason": b.reason, "stability_proof": b.stability_proof,
               **sources}
        print(json.dumps(out))
    else:
        print(summary(cert, path))
    return 0 if b.certified else 1

"""``lmi-codesign certify PLANT CONTROLLER [-o CERT.json] [--json]``.

Reads a plant (HIFOO fields, or A, B, C, D with nw, nu, nz, ny; ``.json`` or ``.mat``) and a
controller (HIFOO ``a, b, c, d``), proves bounds on the closed-loop H-infinity norm and writes
the certificate. ``--example`` certifies the built-in example (COMPleib AC15 with the shipped
static output-feedback controller) and needs no files. Exit codes: 0 certified, 1 not
certified, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "certify", help="prove bounds on the closed-loop H-infinity norm",
        description="Prove gamma_lo <= ||T_wz||_inf <= gamma_hi for a plant and a controller "
                    "(float64 data taken as exact) and write a certificate that "
                    "'lmi-codesign verify' re-checks. Exit: 0 certified, 1 not certified, "
                    "2 bad input.")
    p.add_argument("plant", nargs="?", help="plant file (.json or .mat)")
    p.add_argument("controller", nargs="?", help="controller file (.json or .mat)")
    p.add_argument("--example", action="store_true",
                   help="certify the built-in example (COMPleib AC15 with a shipped static "
                        "output-feedback controller)")
    p.add_argument("-o", "--output", metavar="CERT.json",
                   help="certificate path (default: <plant>.cert.json in the current directory)")
    p.add_argument("--no-certificate", action="store_true", help="do not write a certificate")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--target-rtol", type=float, default=1e-6,
                   help="aim for gamma_hi/gamma_lo - 1 <= this (default 1e-6)")
    p.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                   help="time budget of the upper-bound search")
    p.set_defaults(func=run)


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def run(args: argparse.Namespace) -> int:
    from ..certify.certificate import certify
    from ..certify.report import summary
    from ..errors import InputFormatError
    from ..io import read_controller, read_plant

    if args.example:
        if args.plant or args.controller:
            raise InputFormatError("certify: give either --example or PLANT CONTROLLER, not both")
        from ..certify.example import example_ac15

        plant, controller = example_ac15()
        stem = "ac15_example"
        sources = {"plant": "built-in COMPleib AC15", "controller": "built-in example"}
    else:
        if not args.plant or not args.controller:
            raise InputFormatError("certify: expected PLANT and CONTROLLER files (or --example)")
        plant = read_plant(args.plant)
        controller = read_controller(args.controller, plant)
        stem = Path(args.plant).stem
        sources = {"plant": args.plant, "controller": args.controller}
    cert = certify(plant, controller, target_rtol=args.target_rtol, time_limit=args.time_limit)
    path = None
    if cert.certified and not args.no_certificate:
        path = str(cert.write(args.output or f"{stem}.cert.json"))
    b = cert.bound
    if args.json:
        out = {"certified": b.certified, "stable": b.stable, "gamma_lo": _finite(b.gamma_lo),
               "gamma_hi": _finite(b.gamma_hi), "peak_frequency": _finite(b.peak_frequency),
               "peak_at_infinity": bool(b.peak_frequency == math.inf),
               "certificate": path, "tightness": b.tightness, "method": b.method,
               "time_s": b.time_s, "reason": b.reason, "stability_proof": b.stability_proof,
               **sources}
        print(json.dumps(out))
    else:
        print(summary(cert, path))
    return 0 if b.certified else 1

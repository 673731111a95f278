"""``lmi-codesign verify CERT.json [--plant F --controller F]``.

Re-checks a certificate with the independent verifier (:mod:`lmi_codesign.certify.verify`, or
:mod:`lmi_codesign.certify.robust.verify` for parameter-interval certificates, or
:mod:`lmi_codesign.certify.fullorder.verify` for full-order lower bounds). For a robust
certificate, ``--plant`` takes a channel plant set file
(:func:`lmi_codesign.channel_plants.read_channel_plants`) and the certificate must be about
exactly those plants.
Exit codes: 0 verified, 1 rejected (reason on stderr), 2 unreadable certificate or input files.
"""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "verify", help="independently re-check a certificate",
        description="Re-check every claim of a certificate from its own data (digest, closed "
                    "loop re-derived from plant and controller, P > 0, bounded-real inequality, "
                    "lower bound). Exit: 0 verified, 1 rejected, 2 unreadable.")
    p.add_argument("certificate", help="certificate file (JSON)")
    p.add_argument("--plant", help="check that the certificate is about this plant file (for "
                                   "a robust certificate: its channel plant set, "
                                   "<stem>.plants.json)")
    p.add_argument("--controller", help="check that the certificate is about this controller "
                                        "file (needs --plant)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..certify import format as fmt
    from ..certify.format import UnreadableCertificate
    from ..certify.verify import verify_document
    from ..certify.robust.verify import verify_robust_document

    plant_blocks = controller_blocks = None
    if args.plant and _is_plant_set(args.plant):
        return _robust(args)
    if args.controller and not args.plant:
        print("lmi-codesign verify: bad input: --controller needs --plant (the controller's "
              "signals are matched to the plant's)", file=sys.stderr)
        return 2
    if args.plant:
        from ..certify.certificate import controller_blocks as kb
        from ..certify.certificate import plant_blocks as pb
        from ..io import read_controller, read_plant

        plant = read_plant(args.plant)
        plant_blocks = pb(plant)
        if args.controller:
            controller_blocks = kb(read_controller(args.controller, plant))
    try:
        from ..certify.fullorder.verify import FULLORDER_FORMAT
        from ..certify.fullorder.verify_multi import MULTICHANNEL_FORMAT
        from ..certify.fullorder.verify_riccati import RICCATI_FORMAT
        from ..certify.limits.exact import LIMIT_FORMAT

        doc = fmt.load(args.certificate, (fmt.FORMAT, fmt.ROBUST_FORMAT, LIMIT_FORMAT,
                                          fmt.ROBUST_FORMAT_V1, FULLORDER_FORMAT,
                                          RICCATI_FORMAT, MULTICHANNEL_FORMAT))
        if doc["format"] == LIMIT_FORMAT:
            return _limit(args, plant_blocks)
        if doc["format"] in (FULLORDER_FORMAT, RICCATI_FORMAT):
            return _fullorder(args, doc, plant_blocks)
        if doc["format"] == MULTICHANNEL_FORMAT:
            return _multichannel(args, doc, plant_blocks)
        if doc["format"] in (fmt.ROBUST_FORMAT, fmt.ROBUST_FORMAT_V1):
            if args.plant:
                print("lmi-codesign verify: bad input: --plant for a robust certificate "
                      "expects a channel plant set file (format 'lmi_codesign.channel-plants/1',"
                      f" as written next to the certificate), not the plant {args.plant}",
                      file=sys.stderr)
                return 2
            report = verify_robust_document(doc)
        else:
            report = verify_document(doc, plant=plant_blocks, controller=controller_blocks)
    except UnreadableCertificate as exc:
        print(f"lmi-codesign verify: unreadable certificate: {exc}", file=sys.stderr)
        return 2
    return _answer(args, report, {"gamma_lo": report.gamma_lo, "gamma_hi": report.gamma_hi,
                                  "stable": report.stable})


def _is_plant_set(path: str) -> bool:
    """True for a channel plant set file (the ``--plant`` of robust certificates)."""
    from ..channel_plants import is_channel_plant_file

    return is_channel_plant_file(path)


def _robust(args: argparse.Namespace) -> int:
    """Verify a robust certificate against a channel plant set file (``--plant``)."""
    from ..certify import format as fmt
    from ..certify.format import UnreadableCertificate
    from ..certify.limits.exact import LIMIT_FORMAT
    from ..certify.robust.verify import verify_robust_document
    from ..channel_plants import channel_lfr_blocks, read_channel_plants

    if args.controller:
        print("lmi-codesign verify: bad input: --controller does not apply to robust "
              "certificates (their controller is checked as part of the certificate)",
              file=sys.stderr)
        return 2
    try:
        doc = fmt.load(args.certificate, (fmt.FORMAT, fmt.ROBUST_FORMAT, LIMIT_FORMAT,
                                          fmt.ROBUST_FORMAT_V1))
    except UnreadableCertificate as exc:
        print(f"lmi-codesign verify: unreadable certificate: {exc}", file=sys.stderr)
        return 2
    if doc["format"] not in (fmt.ROBUST_FORMAT, fmt.ROBUST_FORMAT_V1):
        print(f"lmi-codesign verify: bad input: {args.plant} is a channel plant set, which "
              f"applies to robust certificates, not to {doc['format']!r} ones", file=sys.stderr)
        return 2
    plants = {}
    for name, plant in read_channel_plants(args.plant).items():
        if len(plant.parameters) != 1:
            print(f"lmi-codesign verify: bad input: {args.plant}: channel {name!r}: expected "
                  f"exactly one open parameter, found {[p.name for p in plant.parameters]}",
                  file=sys.stderr)
            return 2
        p = plant.parameters[0]
        blocks, k = channel_lfr_blocks(plant, p.name)
        plants[name] = (blocks, k, {"name": p.name, "unit": p.unit,
                                    "nominal": float(p.nominal), "scale": float(p.scale)})
    try:
        report = verify_robust_document(doc, plants=plants)
    except UnreadableCertificate as exc:
        print(f"lmi-codesign verify: unreadable certificate: {exc}", file=sys.stderr)
        return 2
    return _answer(args, report, {"gamma_lo": report.gamma_lo, "gamma_hi": report.gamma_hi,
                                  "stable": report.stable})


def _answer(args: argparse.Namespace, report, fields: dict) -> int:
    """Print a verifier's verdict (JSON with ``fields`` after verdict and reason, or the reason)
    and return the exit status: 0 verified, 1 rejected."""
    if args.json:
        print(json.dumps({"verified": report.verified, "reason": report.reason, **fields,
                          "time_s": report.time_s,
                          "checks": [[name, ok] for name, ok in report.checks]}))
    if report.verified:
        if not args.json:
            print(report.reason)
        return 0
    print(f"lmi-codesign verify: rejected: {report.reason}", file=sys.stderr)
    return 1


def _limit(args: argparse.Namespace, plant_blocks: dict | None) -> int:
    """Verify a ``lmi_codesign.limit-certificate/1`` file (strict reading, own verifier);
    with ``--plant`` the certificate must be about that plant (same identity)."""
    from ..certify.format import UnreadableCertificate
    from ..certify.limits.verify import verify_limit_file
    from ..jsonvalues import json_number

    if args.controller:
        print("lmi-codesign verify: bad input: --controller applies to controller "
              "certificates; a limit certificate is about every controller of its plant",
              file=sys.stderr)
        return 2
    try:
        report = verify_limit_file(args.certificate, plant=plant_blocks)
    except UnreadableCertificate as exc:
        print(f"lmi-codesign verify: unreadable certificate: {exc}", file=sys.stderr)
        return 2
    return _answer(args, report, {"gamma_lo_any_controller": report.gamma_lo,
                                  "frequency": json_number(report.frequency),
                                  "method": report.method,
                                  "plant_digest": report.plant_digest})


def _fullorder(args: argparse.Namespace, doc: dict, plant_blocks) -> int:
    """Verify a full-order bound document (``lmi_codesign.fullorder-certificate/1`` or
    ``lmi_codesign.fullorder-riccati-certificate/1``, their own verifiers);
    with ``--plant`` the stored plant must be that file's (the first differing block is
    named)."""
    from ..certify.format import UnreadableCertificate
    from ..certify.fullorder.verify import verify_fullorder_document

    if args.controller:
        print("lmi-codesign verify: bad input: --controller applies to controller "
              "certificates, not to full-order bound certificates", file=sys.stderr)
        return 2
    try:
        report = verify_fullorder_document(doc, plant=plant_blocks)
    except UnreadableCertificate as exc:
        print(f"lmi-codesign verify: unreadable certificate: {exc}", file=sys.stderr)
        return 2
    return _answer(args, report, {"gamma_lo_any_controller": report.gamma_lo,
                                  "mode": report.mode})


def _multichannel(args: argparse.Namespace, doc: dict, plant_blocks) -> int:
    """Verify a ``lmi_codesign.multichannel-bracket/1`` document (its own verifier); with
    ``--plant`` the stored plant must be that file's."""
    from ..certify.format import UnreadableCertificate
    from ..certify.fullorder.verify_multi import verify_multichannel_document

    if args.controller:
        print("lmi-codesign verify: bad input: --controller does not apply to multi-channel "
              "bracket files (their controller is checked as part of the file)",
              file=sys.stderr)
        return 2
    try:
        report = verify_multichannel_document(doc, plant=plant_blocks)
    except UnreadableCertificate as exc:
        print(f"lmi-codesign verify: unreadable certificate: {exc}", file=sys.stderr)
        return 2
    return _answer(args, report, {"gamma_lo_any_controller": report.gamma_lo,
                                  "gamma_hi_any_controller": report.gamma_hi})

"""Command-line interface: ``lmi-codesign <command> ...``.

The CLI is thin: each sub-command module in this package parses its options, makes one call into
the library and writes the result. Sub-command modules define ``register(subparsers)``, which adds
their parser and sets ``func`` (a callable ``args -> exit code``).

Exit codes common to every command: 0 success, 1 a negative answer (not certified, rejected,
specifications not met where the command says so), 2 bad input.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import logging
import sys
from typing import Sequence

from ..errors import InputFormatError, LmiCodesignError

__all__ = ["main", "COMMANDS"]

#: Sub-command modules, in the order shown by ``--help``.
COMMANDS = ("certify", "verify", "limits", "model", "tune", "elmo", "compare")


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = argparse.ArgumentParser(
        prog="lmi-codesign",
        description="Structured H-infinity control/structure co-design with certified gamma "
                    "bounds.")
    parser.add_argument("--version", action="version", version=f"lmi_codesign {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="more log output (repeat for debug)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        modname = f"{__name__}.{name}"
        if importlib.util.find_spec(modname) is None:
            continue
        importlib.import_module(modname).register(sub)
    return parser


def _limit_blas_threads() -> None:
    """Use one BLAS thread for this command unless the user chose a thread count.

    The package works on many small dense matrices (tens to a few hundred rows): there a
    multi-threaded OpenBLAS only adds synchronization, and on a busy 2-core machine it was
    measured ~100x slower (a 52-state H-infinity norm: 1.5 s with threads, 0.02 s without).
    Setting OPENBLAS_NUM_THREADS, OMP_NUM_THREADS or MKL_NUM_THREADS keeps the user's choice.
    The library itself never changes thread settings; only the command-line program does.
    """
    import os

    if any(os.environ.get(v) for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                        "MKL_NUM_THREADS")):
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        return
    threadpool_limits(limits=1, user_api="blas")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``lmi-codesign`` console script; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code or 0)
    _limit_blas_threads()
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s",
                        stream=sys.stderr)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except (InputFormatError, LmiCodesignError, ValueError, OSError) as exc:
        if isinstance(exc, LmiCodesignError) and not isinstance(exc, (InputFormatError,
                                                                       ValueError)):
            print(f"lmi-codesign {args.command}: error: {exc}", file=sys.stderr)
            return 1
        print(f"lmi-codesign {args.command}: bad input: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"lmi-codesign {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

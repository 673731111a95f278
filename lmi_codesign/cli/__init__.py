"""Command-line interface: ``lmi-codesign <command> ...``.

The CLI is thin: each sub-command module in this package parses its options, makes one call into
the library and writes the result. Sub-command modules define ``register(subparsers)``, which adds
their parser and sets ``func`` (a callable ``args -> exit code``).

Exit codes common to every command:

* 0 success;
* 1 a negative answer (not certified, rejected, specifications not met where the command says
  so), a failed computation (a named error of the package that is not about the input, or a
  floating-point failure: ``lmi-codesign CMD: error: ...``), or an internal error (a built-in
  ``ValueError``, ``TypeError``, ``IndexError``, ``KeyError``, ... that is not one of the
  package's named errors, i.e. a bug: ``lmi-codesign CMD: internal error (ValueError): ...
  (please report; -v shows the traceback)``, the traceback logged when ``-v`` is given);
* 2 bad input: a named error of the package that is also a ``ValueError``
  (:class:`~lmi_codesign.errors.InputFormatError`, ``DimensionError``, ``OptionError``, ...),
  an ``OSError`` on a file, or a usage error found by the argument parser
  (``lmi-codesign CMD: bad input: ...``);
* 130 interrupted (Ctrl-C);
* 141 the output pipe was closed by its reader (``lmi-codesign model elmo --json | head -1``;
  128 + SIGPIPE, as other Unix tools report it; nothing more is written).

The parser and the sub-command modules import only the standard library at module level (the
library is imported inside each command's ``run``), so that ``lmi-codesign --help`` and
``lmi-codesign COMMAND --help`` do not load numpy, scipy, cvxpy or matplotlib.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import logging
import os
import sys
from typing import Sequence

from ..errors import LmiCodesignError

__all__ = ["main", "COMMANDS", "EXIT_BROKEN_PIPE", "INTERNAL_ERRORS"]

log = logging.getLogger(__name__)

#: Sub-command modules, in the order shown by ``--help``.
COMMANDS = ("certify", "verify", "limits", "model", "tune", "elmo", "compare")
#: Exit code when the reader of the output pipe closed it (128 + SIGPIPE).
EXIT_BROKEN_PIPE = 141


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
    if any(os.environ.get(v) for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                        "MKL_NUM_THREADS")):
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        return
    threadpool_limits(limits=1, user_api="blas")


def _quiet_stdout() -> None:
    """Point stdout at /dev/null after its reader went away (no error at interpreter exit)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # pragma: no cover - stdout replaced
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``lmi-codesign`` console script; returns the exit code."""
    try:
        code = _run(argv)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        # the reader of our output closed the pipe (e.g. '| head -1'): not bad input
        _quiet_stdout()
        return EXIT_BROKEN_PIPE


def _run(argv: Sequence[str] | None) -> int:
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
    except BrokenPipeError:
        raise
    except KeyboardInterrupt:
        print(f"lmi-codesign {args.command}: interrupted", file=sys.stderr)
        return 130
    except (LmiCodesignError, OSError) as exc:
        return _input_error(args.command, exc)
    except Exception as exc:
        if _numerical_failure(exc):
            # a floating-point failure inside a computation (not the user's input): a named
            # error and exit 1, never a Python traceback
            print(f"lmi-codesign {args.command}: error: numerical failure "
                  f"({type(exc).__name__}): {exc}", file=sys.stderr)
            return 1
        if isinstance(exc, INTERNAL_ERRORS):
            return _internal_error(args.command, exc)
        raise


#: Built-in exceptions that, raised by the package and not one of its named errors, mean a bug of
#: the package: reported as an internal error (exit 1), never blamed on the input.
INTERNAL_ERRORS = (ValueError, TypeError, LookupError, AssertionError, AttributeError)


def _numerical_failure(exc: BaseException) -> bool:
    """True for a floating-point failure of a computation: an ``ArithmeticError`` (division by
    zero, overflow) or numpy's ``LinAlgError`` (an eigenvalue or SVD iteration that did not
    converge), as opposed to an error about the input."""
    if isinstance(exc, LmiCodesignError):
        return False
    if isinstance(exc, ArithmeticError):
        return True
    np_mod = sys.modules.get("numpy")
    return np_mod is not None and isinstance(exc, np_mod.linalg.LinAlgError)


def _input_error(command: str, exc: BaseException) -> int:
    """Report a named library error (exit 1) or bad input (exit 2) in one line.

    Bad input is a named error that is also a ``ValueError`` (``InputFormatError``,
    ``DimensionError``, ``OptionError``, ...) or an ``OSError`` (a file that cannot be read or
    written). A message that already starts with the command's
    name (the checks of a subcommand name themselves, e.g. ``limits: expected --grid ...``) is
    printed without that name repeated."""
    text = _without_prefix(str(exc), command)
    if isinstance(exc, LmiCodesignError) and not isinstance(exc, ValueError):
        print(f"lmi-codesign {command}: error: {text}", file=sys.stderr)
        return 1
    print(f"lmi-codesign {command}: bad input: {text}", file=sys.stderr)
    return 2


def _internal_error(command: str, exc: BaseException) -> int:
    """Report a built-in exception escaping the package (a bug, not bad input): exit 1.

    One line on standard error; the traceback is logged at INFO level, so that ``-v`` shows it."""
    log.info("lmi-codesign %s: traceback of the internal error", command, exc_info=exc)
    text = _without_prefix(str(exc), command)
    print(f"lmi-codesign {command}: internal error ({type(exc).__name__}): {text} "
          f"(please report; -v shows the traceback)", file=sys.stderr)
    return 1


def _without_prefix(text: str, command: str) -> str:
    """``text`` without a leading ``"<command>: "`` (the line already names the command)."""
    prefix = f"{command}: "
    return text[len(prefix):] if text.startswith(prefix) else text


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

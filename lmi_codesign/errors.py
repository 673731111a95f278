"""The exception hierarchy of :mod:`lmi_codesign`.

Every error raised on purpose by the package derives from :class:`LmiCodesignError`, and also
from the built-in exception that fits it best (``ValueError`` for bad data, ``RuntimeError`` for a
failed computation), so that callers can catch either. Messages say what was expected, what was
found, and which channel, block or file was concerned.

The split matters to the command-line program: an error deriving from both
:class:`LmiCodesignError` and ``ValueError`` is the user's (bad input, exit status 2); every
other :class:`LmiCodesignError` is a failed computation (exit status 1), and a built-in
exception that is *not* one of these (a plain ``ValueError``, ``TypeError``, ``IndexError`` or
``KeyError``) is reported as an internal error of the package, never as bad input. A check of
data or options given by a caller therefore raises one of the ``ValueError`` classes below; a
consistency check of what the package computed itself raises :class:`InternalError` (or
:class:`SolverError` when a numerical method is concerned).
"""

from __future__ import annotations

__all__ = [
    "LmiCodesignError",
    "DimensionError",
    "ChannelError",
    "InputFormatError",
    "ModelError",
    "StructureError",
    "OptionError",
    "ArgumentTypeError",
    "SolverError",
    "StabilizationError",
    "CertificationError",
    "VerificationError",
    "InternalError",
]


class LmiCodesignError(Exception):
    """Base class of every error raised by lmi_codesign."""


class DimensionError(LmiCodesignError, ValueError):
    """A matrix or signal vector has the wrong shape."""


class ChannelError(LmiCodesignError, ValueError):
    """A named signal or channel group is missing, duplicated or inconsistent."""


class InputFormatError(LmiCodesignError, ValueError):
    """A file or data structure given by the user cannot be read as the expected format."""


class ModelError(LmiCodesignError, ValueError):
    """A physical model was given invalid data (non-positive length, mass, modulus, ...)."""


class StructureError(LmiCodesignError, ValueError):
    """A tunable controller structure or a requirement is inconsistent with the plant."""


class OptionError(LmiCodesignError, ValueError):
    """An option or argument value is out of its allowed range or not one of its choices."""


class ArgumentTypeError(OptionError, TypeError):
    """An argument is of the wrong kind (not callable, given without the argument it needs).

    Also a ``TypeError``, as Python reports a wrong kind of argument, so that callers catching
    either keep working."""


class SolverError(LmiCodesignError, RuntimeError):
    """A numerical solver failed or returned an answer that cannot be used."""


class StabilizationError(LmiCodesignError, RuntimeError):
    """No stabilizing parameter value was found within the allowed effort."""


class CertificationError(LmiCodesignError, RuntimeError):
    """A certificate could not be built (the claim could not be proven)."""


class VerificationError(LmiCodesignError, ValueError):
    """A certificate file was rejected: its data do not prove its claims, or it was modified."""


class InternalError(LmiCodesignError, RuntimeError):
    """A consistency check of the package's own computation failed (not the caller's input).

    For example shapes assembled by the package that do not fit together, or a result object
    built with values it cannot hold. Such an error is a bug to report, never bad input."""

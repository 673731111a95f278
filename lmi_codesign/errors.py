"""The exception hierarchy of :mod:`lmi_codesign`.

Every error raised on purpose by the package derives from :class:`LmiCodesignError`, and also
from the built-in exception that fits it best (``ValueError`` for bad data, ``RuntimeError`` for a
failed computation), so that callers can catch either. Messages say what was expected, what was
found, and which channel, block or file was concerned.
"""

from __future__ import annotations

__all__ = [
    "LmiCodesignError",
    "DimensionError",
    "ChannelError",
    "InputFormatError",
    "ModelError",
    "StructureError",
    "SolverError",
    "StabilizationError",
    "CertificationError",
    "VerificationError",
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


class SolverError(LmiCodesignError, RuntimeError):
    """A numerical solver failed or returned an answer that cannot be used."""


class StabilizationError(LmiCodesignError, RuntimeError):
    """No stabilizing parameter value was found within the allowed effort."""


class CertificationError(LmiCodesignError, RuntimeError):
    """A certificate could not be built (the claim could not be proven)."""


class VerificationError(LmiCodesignError, ValueError):
    """A certificate file was rejected: its data do not prove its claims, or it was modified."""

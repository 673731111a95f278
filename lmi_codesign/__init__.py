"""lmi_codesign: structured H-infinity control/structure co-design with certified gamma bounds.

The pipeline reads from the package tree: ``models`` (TITOP substructures, ELMO) ->
``systems`` (plants with named channels, LFTs) -> ``requirements`` and ``tunable`` (what to
achieve, what to tune) -> ``synthesis`` (nonsmooth and LMI paths) -> ``certify`` (proven gamma
bounds and an independent verifier) -> ``report``.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import (CertificationError, ChannelError, DimensionError, InputFormatError,
                     LmiCodesignError, ModelError, SolverError, StabilizationError,
                     StructureError, VerificationError)
from .norms import HinfNorm, hinf_norm, sigma, sigma_max
from .plants import Plant, PlantParameter
from .systems import System, append, connect, feedback, series, static_gain

__all__ = [
    "__version__",
    "System", "Plant", "PlantParameter", "connect", "series", "feedback", "append",
    "static_gain",
    "HinfNorm", "hinf_norm", "sigma", "sigma_max",
    "LmiCodesignError", "DimensionError", "ChannelError", "InputFormatError", "ModelError",
    "StructureError", "SolverError", "StabilizationError", "CertificationError",
    "VerificationError",
]

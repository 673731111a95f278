"""lmi_codesign: structured H-infinity control/structure co-design with certified gamma bounds.

The pipeline reads from the package tree: ``models`` (TITOP substructures, ELMO) ->
``systems`` (plants with named channels, LFTs) -> ``requirements`` and ``tunable`` (what to
achieve, what to tune) -> ``synthesis`` (nonsmooth and LMI paths) -> ``certify`` (proven gamma
bounds and an independent verifier) -> ``report``.

The names below are loaded on first use (:pep:`562`): ``import lmi_codesign`` itself imports
nothing heavy, so that the command-line help and the independent certificate verifiers
(:mod:`lmi_codesign.certify.verify`, which loads only numpy, python-flint and its own modules)
do not pull in scipy or the norm code.
"""

from __future__ import annotations

from ._lazy import lazy_attributes

__version__ = "0.1.0"

_LAZY = {
    "System": ".systems", "append": ".systems", "connect": ".systems", "feedback": ".systems",
    "series": ".systems", "static_gain": ".systems",
    "Plant": ".plants", "PlantParameter": ".plants",
    "HinfNorm": ".norms", "hinf_norm": ".norms", "sigma": ".norms", "sigma_max": ".norms",
    **{name: ".errors" for name in (
        "CertificationError", "ChannelError", "DimensionError", "InputFormatError",
        "LmiCodesignError", "ModelError", "SolverError", "StabilizationError",
        "StructureError", "VerificationError", "OptionError", "ArgumentTypeError",
        "InternalError")},
}

__all__ = [
    "__version__",
    "System", "Plant", "PlantParameter", "connect", "series", "feedback", "append",
    "static_gain",
    "HinfNorm", "hinf_norm", "sigma", "sigma_max",
    "LmiCodesignError", "DimensionError", "ChannelError", "InputFormatError", "ModelError",
    "StructureError", "SolverError", "StabilizationError", "CertificationError",
    "VerificationError", "OptionError", "ArgumentTypeError", "InternalError",
]


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())

"""Numerical tolerances of the physical models (finite elements, TITOP, ELMO calibration).

Each decides how a model computation treats rounding (a rank, a rigid-body mode, a node
lookup); none is a physical datum. Constants shared with other packages (the range-check slack
:data:`~lmi_codesign.tolerances.BOUND_RTOL`, the denominator floor
:data:`~lmi_codesign.tolerances.TINY`) are in :mod:`lmi_codesign.tolerances`; two private ones
stay next to their single use (``fe._NODE_MERGE_RTOL``, ``damping._STRUCTURE_RTOL``).
"""

from __future__ import annotations

__all__ = [
    "RIGID_RESIDUAL_RTOL",
    "STATIC_MODE_RTOL",
    "NODE_LOOKUP_RTOL",
    "EIG_SHIFT_RATIO",
    "RIGID_EIG_RTOL",
    "CALIBRATION_XTOL",
    "CALIBRATION_RTOL",
]

#: Largest rigid-body block of ``T' K T`` (relative to ``max |K|``) accepted after the change
#: to clamped coordinates: the exact value is 0, a larger one means a wrong transformation.
RIGID_RESIDUAL_RTOL = 1e-9

#: Relative eigenvalue threshold (to the largest) below which a static-augmentation shape is
#: dependent on the others and dropped (a rank decision on a Gram matrix).
STATIC_MODE_RTOL = 1e-10

#: Distance (relative to the beam length, at least 1 m) within which a node is found at a
#: requested abscissa.
NODE_LOOKUP_RTOL = 1e-7

#: Spectral shift ``sigma = EIG_SHIFT_RATIO * max(K_ii / M_ii)`` of the shift-and-invert
#: eigenvalue solve: makes ``K + sigma M`` positive definite for a free-floating structure
#: while keeping the low eigenvalues accurate.
EIG_SHIFT_RATIO = 1e-6

#: Eigenvalues ``|w^2| <= RIGID_EIG_RTOL * sigma`` are rigid-body modes (exact zeros up to the
#: shifted solve's rounding).
RIGID_EIG_RTOL = 1e-9

#: Absolute tolerance of the root finder calibrating the ELMO bending stiffness factor (the
#: factor is of order 1: about 100 doubles).
CALIBRATION_XTOL = 1e-14

#: Relative tolerance of that root finder.
CALIBRATION_RTOL = 1e-12

"""Numerical constants of the KYP LMI route (:mod:`lmi_codesign.lmi.kyp`), each defined once.

They only shape the convex program that proposes a candidate ``P``: the certifier
(:mod:`lmi_codesign.certify`) decides every claim in exact or outward-rounded arithmetic and
tries its own margins (:data:`lmi_codesign.certify.tolerances.LMI_MARGINS`). The shared ones
are in :mod:`lmi_codesign.tolerances`. Each constant carries its reason on the line above it.
"""

from __future__ import annotations

__all__ = ["BRL_MARGIN", "GAIN_RTOL", "GRAMIAN_REGULARIZATION"]

#: Default definiteness margin of both inequalities of the normalized bounded-real LMI.
BRL_MARGIN = 1e-9
#: Relative tolerance of the norm estimate that normalizes the gain: only its power of two
#: is used, so a coarse estimate suffices.
GAIN_RTOL = 1e-6
#: Regularization of each Gramian, relative to ``trace / n``, so that a non-minimal system
#: still gets a well-defined balancing transformation.
GRAMIAN_REGULARIZATION = 1e-12

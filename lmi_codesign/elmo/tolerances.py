"""Numerical tolerances and default budgets-as-tolerances of the ELMO co-design.

Each decides how a search, a comparison or a report treats rounding; none enters a certificate
(the certifier decides its claims exactly). ELMO model data are in
:mod:`lmi_codesign.models.elmo_config`; the shared denominator floor is
:data:`lmi_codesign.tolerances.TINY`. Two named constants stay in their single module
(``search.IMPROVEMENT_RTOL``, ``evaluate.NORM_RTOL``).
"""

from __future__ import annotations

__all__ = [
    "CERTIFY_RTOL",
    "QUICK_CERTIFY_RTOL",
    "MAX_MASS_TARGET_RTOL",
    "ROUND_TOL",
    "STABILITY_MARGIN",
    "EMBED_STABILITY_MARGIN",
    "SCALE_STEP_RTOL",
    "COMPLEX_EIG_RTOL",
    "PROJECTOR_ATOL",
    "DUPLICATE_RTOL",
    "MASS_ATOL",
    "POSITION_OUTPUT_RTOL",
    "SAME_CURVE_RTOL",
]

#: Target tightness ``gamma_hi / gamma_lo - 1`` of each channel's certificate (design
#: certification and :class:`~lmi_codesign.elmo.options.ElmoDesignOptions.certify_rtol`).
CERTIFY_RTOL = 1e-5

#: The looser certificate tightness of the ``--quick`` budgets (a smoke run, faster).
QUICK_CERTIFY_RTOL = 1e-4

#: Relative slack added to strategy I's certified gamma_performance when it becomes the
#: default target of the maximum-mass certificates, so that strategy I's own re-certification
#: (another rounding of the same interval) still meets it.
MAX_MASS_TARGET_RTOL = 1e-4

#: A search round counts as progress only when it lowers the objective by more than this
#: (relative); below it the rounds stop.
ROUND_TOL = 1e-4

#: Candidates whose closed-loop spectral abscissa exceeds ``-STABILITY_MARGIN`` [rad/s] are
#: rejected: near-marginal loops have finite norms but cannot be certified.
STABILITY_MARGIN = 1e-4

#: Stability margin [rad/s] of a search start built from an embedded design (looser: the
#: start only has to be stable for the optimizer; the candidates still meet STABILITY_MARGIN).
EMBED_STABILITY_MARGIN = 1e-6

#: The actuator-limit scale search stops when its next scale is within this (relative) of
#: the current one.
SCALE_STEP_RTOL = 1e-3

#: An eigenvalue with ``|Im| > COMPLEX_EIG_RTOL * max(|lambda|, 1)`` is one of a complex
#: pair in the modal truncation (below: a real eigenvalue computed with rounding).
COMPLEX_EIG_RTOL = 1e-12

#: Largest ``||W T - I||`` accepted of the modal projector (beyond it the eigenvector basis is
#: too ill-conditioned for a truncation).
PROJECTOR_ATOL = 1e-6


#: Two search candidates are the same point when their parameters agree to this (relative).
DUPLICATE_RTOL = 1e-9

#: Two payload masses [kg] are the same point of a Pareto front or a limit table when they
#: differ by less than this (relative to ``max(1, mass)`` where the table scales it).
MASS_ATOL = 1e-9

#: A position output has ``C B = 0``: accepted up to this times ``max|C| max|B|`` (rounding of
#: the assembled model).
POSITION_OUTPUT_RTOL = 1e-12

#: Two plotted sensitivity curves coincide (and are labelled so) when they agree to this.
SAME_CURVE_RTOL = 1e-3

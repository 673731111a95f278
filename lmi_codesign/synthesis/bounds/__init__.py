"""Lower bounds of the tuning problem: the limits of performance of any controller.

* :mod:`.fullorder` -- the full-order H-infinity optimum ``gamma_full`` (Gahinet-Apkarian
  elimination LMIs, checked in floating point): an unproven gap indicator for small plants;
* :mod:`.limits_problem` -- the limits of a :class:`~lmi_codesign.synthesis.problem.TuningProblem`
  (all requirements at once), which :mod:`lmi_codesign.certify.limits` proves: the
  certified lower bounds for every controller.
"""

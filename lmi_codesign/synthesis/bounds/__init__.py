"""Lower bounds of the tuning problem: the limits of performance of any controller.

* :mod:`.fullorder` -- the full-order H-infinity optimum ``gamma_full`` (Gahinet-Apkarian
  elimination LMIs, checked in floating point): an unproven gap indicator for small plants;
* :mod:`.upper_polish` -- the certified full-order upper bound ``U`` of the bracket
  (:mod:`lmi_codesign.certify.fullorder`) refined by the nonsmooth optimizer from its
  controller, and certified again;
* :mod:`.limits_problem` -- the limits of a :class:`~lmi_codesign.synthesis.problem.TuningProblem`
  (all requirements at once), which :mod:`lmi_codesign.certify.limits` proves: the
  certified lower bounds for every controller.
"""

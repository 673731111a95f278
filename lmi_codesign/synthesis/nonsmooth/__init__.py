"""The nonsmooth local optimizer (the hinfstruct / HIFOO path) and its seeded restarts.

* :mod:`.optimizer` -- :func:`~.optimizer.minimize`, the local minimization of the largest
  normalized H-infinity norm (a stabilization phase, then bundle / quasi-Newton steps with
  QP subproblems), and :class:`~.optimizer.NonsmoothOptions`;
* :mod:`.multistart` -- seeded random restarts, :class:`~.multistart.TuneOptions` and the
  ``"nonsmooth"`` tuning method :func:`~.multistart.tune`.

The QP subproblems (OSQP) and the modified-Newton steps are private modules of this package.
"""

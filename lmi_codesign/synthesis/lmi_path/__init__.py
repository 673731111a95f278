"""The LMI path: convex-concave steps on the bounded-real LMI, certified iterate by iterate.

* :mod:`.affine_lft` -- closed loops affine in the tunable parameters (the data of every step);
* :mod:`.convex_concave` -- the path itself (:func:`~.convex_concave.convex_concave`): a
  sequence of convex inner approximations of the bounded-real BMI, each solved as an LMI;
* :mod:`.lmi_step` -- one step with a full ``dP`` per channel (Clarabel through cvxpy, or the
  small interior-point solver);
* :mod:`.reduced_step` -- the same step searched on reduced channel models and certified on
  the full ones (the measured choice for large channels, see the theory page);
* :mod:`.lmi_iterate` -- the iterate and its floating-point and exact checks;
* :mod:`.small_lmi` -- a primal-dual interior-point method for LMIs with few variables.

Importing this package imports nothing; its modules load cvxpy where they need it.
"""

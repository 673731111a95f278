"""Certified full-order bounds: the best any controller can do, bracketed as ``[L, U]``.

* :mod:`.dual_exact` -- the exact check of a Farkas certificate of the elimination LMIs
  (numpy and flint only);
* :mod:`.dual` -- the dual SDP search for ``L``;
* :mod:`.recession` -- the state directions along which every multiplier must vanish (singular
  structure, stable zeros), in exact rationals, and the bases restricted to them;
* :mod:`.controller` -- a full-order controller (primal LMIs, or the central controller of
  :mod:`.central` on regular plants), certified for ``U``;
* :mod:`.central` -- the Riccati level test and central controller of a regular plant;
* :mod:`.bracket` -- :func:`certified_bracket` and :class:`Bracket`;
* :mod:`.place` -- ``L = max(frequency-wise limit, full-order L)`` with ``U``, the state bound
  of the default runs, and a design's place in the bracket;
* :mod:`.verify` -- the independent verifier of ``lmi_codesign.fullorder-certificate/1``.
"""

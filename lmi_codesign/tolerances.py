"""Numerical tolerances shared by the package's floating-point layers, each defined once.

A tolerance here decides only how a *search* or a *model computation* behaves (when a rank is
taken as deficient, when a peak is refined enough, how far a division is kept from zero). No
certificate depends on one: the certifier (:mod:`lmi_codesign.certify`) decides every claim in
exact or outward-rounded arithmetic, and its own few constants are in
:mod:`lmi_codesign.certify.tolerances`. Constants used by one package only live in that
package's ``tolerances`` module (for example :mod:`lmi_codesign.synthesis.tolerances`); a
signature default that is a tolerance names the constant instead of repeating its value.

Each constant carries its reason on the line above it.
"""

from __future__ import annotations

__all__ = ["TINY"]

#: Floor of a denominator or a scale (``max(x, TINY)``): keeps a ratio finite when the scale
#: is exactly zero, and far below any scale a model or a search meets (smallest normal double
#: is 2.2e-308).
TINY = 1e-300

"""Numerical tolerances shared by the package's floating-point layers, each defined once.

A tolerance here decides only how a *search* or a *model computation* behaves (when a rank is
taken as deficient, when a peak is refined enough, how far a division is kept from zero). No
certificate depends on one: the certifier (:mod:`lmi_codesign.certify`) decides every claim in
exact or outward-rounded arithmetic, and its own few constants are in
:mod:`lmi_codesign.certify.tolerances`. Constants used by one package only live in that
package's ``tolerances`` module (for example :mod:`lmi_codesign.synthesis.tolerances`,
:mod:`lmi_codesign.models.tolerances`, :mod:`lmi_codesign.elmo.tolerances`); this module holds
those used by several packages and those of the top-level modules (:mod:`lmi_codesign.systems`,
:mod:`lmi_codesign.plants`, :mod:`lmi_codesign.norms`, :mod:`lmi_codesign.compare`). A
signature default that is a tolerance names the constant instead of repeating its value.

Each constant carries its reason on the line above it.
"""

from __future__ import annotations

__all__ = [
    "TINY",
    "BOUND_RTOL",
    "WELL_POSED_COND",
    "D_MARGIN",
    "HINF_RTOL",
    "IMAG_AXIS_RTOL",
    "IMAG_AXIS_FLOOR",
    "POLISH_BRACKET",
    "POLISH_BRACKET_AT_ZERO",
    "POLISH_XATOL",
    "POLISH_XRTOL",
    "REPORT_RTOL",
    "NO_POLE_GRID_LO",
    "NO_POLE_GRID_HI",
    "LEVEL_SCALE_LO",
    "LEVEL_SCALE_HI",
]

#: Floor of a denominator or a scale (``max(x, TINY)``): keeps a ratio finite when the scale
#: is exactly zero, and far below any scale a model or a search meets (smallest normal double
#: is 2.2e-308).
TINY = 1e-300

#: Relative slack of a range check (a payload mass in its range, a piezo patch inside its
#: segment, a normalized parameter in [-1, 1]): accepts a value computed to sit *on* a bound
#: and off by a few roundings, refuses anything measurably outside.
BOUND_RTOL = 1e-12

#: Largest condition number of a loop matrix (``I - D_block D_loop`` in :func:`lmi_codesign.
#: systems.connect`, the equilibrated ``I - H D`` of a model assembly) for which a loop is
#: closed: beyond it the closed-loop matrices would lose all their digits (the loop is reported
#: as not well posed).
WELL_POSED_COND = 1e12

#: Relative margin above ``sigma_max(D)`` of the lowest Hamiltonian test level: peaks closer
#: to the feedthrough than this are not resolved (the estimate is then low by at most this).
#: Shared by the reference norm (:mod:`lmi_codesign.norms`) and the optimizer's norm.
D_MARGIN = 1e-6

#: Default relative tolerance of the H-infinity norm estimate (:func:`lmi_codesign.norms.
#: hinf_norm`): the level-set iteration stops when no frequency beats the level by this.
HINF_RTOL = 1e-10

#: Relative distance to the imaginary axis below which an eigenvalue of the Hamiltonian is
#: taken as a level crossing (an extra candidate costs one evaluation; a missed one a peak).
IMAG_AXIS_RTOL = 1e-7

#: Fraction of the Hamiltonian's spectral scale used instead of ``|lambda|`` in that test for
#: eigenvalues near zero (a crossing at a very low frequency is still recognised).
IMAG_AXIS_FLOOR = 1e-3

#: Relative half-width of the bracket around the best frequency in which the peak is polished.
POLISH_BRACKET = 1e-3

#: Bracket [rad/s] of the polish when the best frequency is exactly 0 (DC).
POLISH_BRACKET_AT_ZERO = 1e-6

#: Absolute floor [rad/s] of the polish's frequency tolerance (about the spacing of doubles
#: near 1e2 rad/s: a finer target is not representable).
POLISH_XATOL = 1e-14

#: Relative frequency tolerance of the polish (and the floor of the frequency it scales).
POLISH_XRTOL = 1e-12

#: Relative rounding allowed on a tool's reported gamma when it is compared with the certified
#: interval (:func:`lmi_codesign.compare.compare`): the tools print 4-6 digits.
REPORT_RTOL = 1e-4
#: Frequency band (rad/s) of a grid or a search for a system with no nonzero pole to place it
#: by (the grids otherwise span a decade around the poles' magnitudes).
NO_POLE_GRID_LO = 1e-3
NO_POLE_GRID_HI = 1e3
#: Outside ``[LEVEL_SCALE_LO, LEVEL_SCALE_HI]`` a Hamiltonian test level ``gamma`` is divided
#: out of the realization first (the test of ``G / gamma`` at level 1): ``gamma^2`` in
#: ``R = D'D - gamma^2 I`` underflows below ~1e-154 and overflows above ~1e154 (a closed loop
#: driven to gamma ~ 0, or a huge one); inside the range the usual form is used unchanged.
LEVEL_SCALE_LO = 1e-100
LEVEL_SCALE_HI = 1e100

"""Numerical constants of the certifier's floating-point searches, each defined once.

These constants only steer searches and floating-point pre-checks: how tight a norm estimate
is asked for, which inflations, margins and regularizations a candidate is tried with, when a
bisection stops, how wide a frequency grid is. No claim depends on them: every claim is
decided in exact or outward-rounded (ball) arithmetic, whatever candidate a search produced.
A constant with another value could only make a search slower, or fail to find a candidate
that verifies.

The constants shared with the other floating-point layers (the denominator floor ``TINY``)
are in :mod:`lmi_codesign.tolerances`. This module imports nothing, so the verifier modules
(which read only their own package's code) may use it too. Each constant carries its reason
on the line above it.
"""

from __future__ import annotations

__all__ = [
    "CERTIFY_RTOL", "NORM_RTOL", "NORM_RTOL_MAX", "TIGHTEN_LOWER_RATIO", "LMI_MARGINS",
    "LMI_INFLATIONS", "ZERO_GAIN_SCALE", "POLE_WINDOW_FLOOR", "RANK_RTOL",
    "ZERO_EIGENVALUE_RTOL", "AXIS_POLE_RTOL", "ON_POLE_RTOL", "POLE_OFFSETS",
    "DC_OFFSETS", "GRID_FREQUENCY_FLOOR", "SEARCH_NORM_RTOL", "PEAK_FREQUENCY_RTOL",
    "WIDTH_SLACK", "SPLIT_TOL_MULTIPLIER", "SPLIT_TOL_DSCALING", "SCALING_XATOL",
    "SCALING_FATOL", "LEVEL_MARGIN", "LEVEL_RTOL", "GRID_LEVEL_SLACK", "POINT_LEVEL_RTOL_FLOOR",
    "PIECE_CERTIFY_RTOL", "POINT_BUMPS", "PIECE_BUMPS", "MAX_PARAMETER_RTOL",
    "RETRY_SPLIT_TOL_MIN", "ROOM_MARGIN_FRACTION", "RETRY_MARGIN_FRACTION", "ROOM_MARGIN_MIN",
    "MULTIPLIER_CLARABEL", "MULTIPLIER_X_MARGIN", "MULTIPLIER_BOX", "FACE_WEIGHT", "SDP_MARGIN",
    "GRID_MARGIN_REL", "CUT_OFFSET", "PERFORMANCE_SCALE_FLOOR", "LEVEL2_FLOOR",
    "SUPPLY_INFLATION", "MULTIPLIER_BUMPS", "RICCATI_REGULARIZATIONS", "BALANCE_LIMIT",
]

# -- the certification of one system (bounds, certificate) -----------------------------------

#: Default tightness goal ``gamma_hi / gamma_lo - 1`` of a certificate (of one system, and of
#: each piece of a robust certificate).
CERTIFY_RTOL = 1e-6
#: Relative tolerance of the floating-point norm estimate the inflation starts from: well
#: below :data:`CERTIFY_RTOL`, so the estimate does not limit the tightness.
NORM_RTOL = 1e-10
#: Largest ``norm_rtol`` accepted: a coarser estimate would make every target unreachable.
NORM_RTOL_MAX = 1e-3
#: When the first inflation tried verifies, the bisection in ``log delta`` starts from this
#: fraction of it (there is no failed inflation to start from).
TIGHTEN_LOWER_RATIO = 1e-3
#: Definiteness margins of the KYP LMI fallback, tried in order (a larger margin gives the
#: exact test more room, a looser gamma).
LMI_MARGINS = (1e-9, 1e-7, 1e-5)
#: Relative inflations of the LMI's gamma tried in the exact test, in order.
LMI_INFLATIONS = (1e-7, 1e-5, 1e-3)
#: Level of a system whose norm estimate is 0 (``C = 0``, ``D = 0``): a small exact power of
#: two, so that the certificate's scalings (``P = t X``, ``t`` a power of two) stay exact and
#: the certified bound ``gamma_hi = 2^-40`` is small against any gain the package meets.
ZERO_GAIN_SCALE = 2.0 ** -40
#: Lower end of a pole's peak search, relative to ``|p|``, for a pole with ``Im p ~ 0``.
POLE_WINDOW_FLOOR = 1e-3

# -- performance limits (limits.prove, limits.search) ----------------------------------------

#: Relative rank threshold of the float search for the limits (the proof never uses it).
RANK_RTOL = 1e-10
#: An eigenvalue below this fraction of the largest one is taken as 0 when the frequency
#: grid's span is chosen (an integrator does not set the lowest frequency).
ZERO_EIGENVALUE_RTOL = 1e-9
#: An eigenvalue with ``|Re| <=`` this times ``max(1, |lambda|)`` is treated by the search as a
#: pole on the imaginary axis (the plant is infinite there; candidates go beside it).
AXIS_POLE_RTOL = 1e-9
#: A frequency closer than this (relative to ``max(1, omega)``) to an eigenvalue is "on the
#: pole": the float plant there is rounding noise, so the search gives it no value.
ON_POLE_RTOL = 1e-9
#: Relative offsets ``omega_p (1 +- d)`` of the points searched beside an axis pole
#: ``j omega_p`` (the bound can tend to a finite limit, or grow, as the pole is approached).
POLE_OFFSETS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
#: Points below the grid, as fractions of its lowest frequency, searched when ``A`` has an
#: eigenvalue at 0 (the plant is infinite at DC, so DC itself is not a candidate).
DC_OFFSETS = (1e-1, 1e-2, 1e-3)

# -- frequency grids (limits.search, robust.dscale, robust.multiplier) -----------------------

#: Lowest frequency (rad/s) of the robust certifier's grids (a pole at the origin must not
#: stretch the logarithmic grid without limit).
GRID_FREQUENCY_FLOOR = 1e-6

# -- robust certificates (robust.cover, robust.dscale, robust.result, robust.max) ------------

#: Relative tolerance of the float norms evaluated inside the robust searches (nominal
#: samples of the covering, scaled norms of the level bisection).
SEARCH_NORM_RTOL = 1e-9
#: Relative tolerance of the norm whose peak frequency places the multiplier's basis pole
#: (rounded to float32 afterwards, so a coarse norm suffices).
PEAK_FREQUENCY_RTOL = 1e-6
#: Relative slack of the piece-width comparisons of the covering (halved widths carry
#: rounding errors: a piece of exactly the minimum width must still count as splittable).
WIDTH_SLACK = 1e-12
#: Default ``split_tol`` with the D-G multipliers (measured on ELMO: the tip channel's 1.7 %
#: gap over [60, 70] kg becomes 0.2 % with 3 pieces).
SPLIT_TOL_MULTIPLIER = 0.005
#: Default ``split_tol`` with the constant D-scaling (its first default).
SPLIT_TOL_DSCALING = 0.02
#: Nelder-Mead step tolerance in ``log t`` of the D-scaling search.
SCALING_XATOL = 1e-3
#: Nelder-Mead value tolerance of the D-scaling search (on the grid bound).
SCALING_FATOL = 1e-7
#: The level bisection asks for a scaled norm ``<= 1 - LEVEL_MARGIN``, so that the proof
#: (``<= 1``) has a little room.
LEVEL_MARGIN = 1e-6
#: Relative width at which the level bisection of a piece of positive width stops.
LEVEL_RTOL = 1e-4
#: First trial of the level bisection, relative to the grid level (a lower estimate).
GRID_LEVEL_SLACK = 2e-4
#: Smallest bisection tolerance of a single parameter value (a tight pointwise bound).
POINT_LEVEL_RTOL_FLOOR = 1e-8
#: Tightness asked of a scaled piece's certificate: only "scaled norm <= 1" matters there.
PIECE_CERTIFY_RTOL = 1e-3
#: Relative raises of a single value's level before its proof, tried in order.
POINT_BUMPS = (1e-7, 1e-6, 1e-5, 1e-4, 1e-3)
#: Relative raises of a piece's level before its proof, tried in order.
PIECE_BUMPS = (1e-5, 1e-4, 1e-3)
#: Relative width at which the bisection of the certified maximum parameter stops.
MAX_PARAMETER_RTOL = 1e-9
#: Smallest split tolerance of a failed max-parameter candidate's retry (a finer covering is
#: asked for half the room between the sampled norms and the target, but not below this).
RETRY_SPLIT_TOL_MIN = 1e-4
#: A max-parameter candidate's covering uses the multiplier grid margin (``RobustOptions.
#: margin``) this fraction of the room ``target / sampled - 1`` when that is below the default
#: margin: a multiplier bound stays about ``margin / 2`` above the norm, so with the default
#: (1e-3) a target within 5e-4 of the sampled norms could never be proven (measured on ELMO
#: strategy III, target 3.4e-4 above its norm at 60 kg: every piece 5e-4 above).
ROOM_MARGIN_FRACTION = 0.5
#: The same fraction for a failed candidate's retry.
RETRY_MARGIN_FRACTION = 0.25
#: Smallest grid margin the max-parameter search asks for (measured on ELMO strategy III's
#: channels: multipliers still found and proven at 1e-5, and at 5.1e-6 over [60, 60.0234] kg).
ROOM_MARGIN_MIN = 1e-6

# -- D-G multipliers (robust.multiplier) -----------------------------------------------------

#: Clarabel settings: the lag basis makes some multiplier directions redundant (e.g.
#: ``g + conj(g) = 2 |g|^2`` for ``g = p / (j w + p)``), which leaves the KKT systems nearly
#: singular; a larger static regularization keeps the interior-point steps going.
MULTIPLIER_CLARABEL = {"tol_gap_abs": 1e-8, "tol_gap_rel": 1e-7, "tol_feas": 1e-8,
                       "tol_ktratio": 1e-6, "max_iter": 150,
                       "static_regularization_constant": 1e-6}
#: Definiteness margin of the multiplier's ``X`` in the grid SDP.
MULTIPLIER_X_MARGIN = 1e-6
#: Box on the multiplier's coefficients in the grid SDP (keeps the program bounded).
MULTIPLIER_BOX = 1e6
#: Weight of the trace and l1 terms that pick one point of the (redundant) optimal face.
FACE_WEIGHT = 1e-6
#: Negative-definiteness margin ``mu`` of the grid SDP's inequalities.
SDP_MARGIN = 1e-9
#: Relative margin ``rel`` of the performance terms of the grid SDP.
GRID_MARGIN_REL = 1e-3
#: Relative offsets of the cut points added on both sides of a crossing frequency.
CUT_OFFSET = 1e-3
#: Floor of the performance channel's gain before its power-of-two normalization.
PERFORMANCE_SCALE_FLOOR = 1e-12
#: Floor of the grid SDP's ``gamma^2`` (a zero level gives no supply rate).
LEVEL2_FLOOR = 1e-12
#: Relative raise of the grid level for the crossing test of the frequency-domain inequality.
SUPPLY_INFLATION = 1e-6
#: Relative raises of the multiplier's level before its proof, tried in order.
MULTIPLIER_BUMPS = (1e-6, 1e-5, 1e-4, 1e-3)
#: Riccati regularizations (relative to ``max(1, max |Q|)``) of the storage, tried in order.
RICCATI_REGULARIZATIONS = (1e-6, 1e-4, 1e-8)
#: The balance factor between the parameter and performance channels is clamped to
#: ``[1 / BALANCE_LIMIT, BALANCE_LIMIT]`` (exact powers of two: the scaling stays exact).
BALANCE_LIMIT = 2.0 ** 40

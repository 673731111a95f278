"""The certified bracket ``L <= inf_K ||T(K)||_inf <= U`` over controllers of any order.

``L`` is proven by a Farkas certificate of the elimination LMIs or, on regular plants, by a
Riccati-characterization certificate (:mod:`.lower`, both checked by :mod:`.verify`), ``U`` by
the closed-loop certificate of a full-order controller (:mod:`.controller`).

Regular plants (``D12`` of full column rank, ``D21`` of full row rank): the float optimum
``g_r`` of the Riccati level test (:func:`.controller.riccati_level`) steers the coupled dual
search (its target level), and ``U`` is the smallest certified norm of the central
controllers at ``g_r (1 + r)``, ``r`` in :data:`CENTRAL_STEPS` (tried while the level is below
the best certified norm so far). Elsewhere, or when no central controller is certified,
controllers are built at the levels ``g0 (1 + r)``, ``r`` in :data:`UPPER_STEPS`, while the
level is below the best certified norm so far, and the smallest certified norm is ``U``;
``g0`` is the larger of ``L`` and the float minimum of the coupled primal LMIs
(:func:`.controller.primal_level`). On singular plants the
infimum is in general not attained and ``L`` may come from a one-sided relaxation: ``U / L``
is then larger and the controller's gains can be large (``Bracket.notes`` says so).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from ...plants import Plant
from .controller import FullOrderUpper, certified_upper, primal_level, riccati_level, setup
from .lower import FullOrderLower, certified_lower

__all__ = ["Bracket", "certified_bracket", "UPPER_STEPS", "UPPER_ROUTES", "CENTRAL_STEPS"]

#: Relative steps above the Riccati optimum at which central controllers are built, in
#: order. The closed-loop norm of the central controller at ``g`` is close to ``g``, and
#: below ``1e-7`` the controller's gains (up to 1e8 on COMPleib HE5) cost more accuracy than
#: the level gains: on AC4 the step ``1e-7`` certified 0.5573000, ``5e-7`` 0.5572911.
CENTRAL_STEPS = (2e-7, 5e-7, 1e-6, 3e-6, 1e-5, 1e-4, 1e-3, 1e-2, 0.1)

#: Relative steps above ``L`` at which a controller is tried, in order.
UPPER_STEPS = (5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 5e-2, 0.2, 1.0)
#: The constructions of the controller tried at each level (:func:`.controller.certified_upper`),
#: the second where the first certifies nothing: on the dev set the elimination route is the
#: better one where it works (AC15: 14.870 against 15.578 linearized), the linearized one
#: where it fails (HE5: solver errors below 2.1; 1.828 linearized).
UPPER_ROUTES = ("elimination", "linearized")
#: When no level ``base (1 + r)`` certifies anything (a base far below what the primal LMIs
#: can realize: COMPleib AC12, whose float primal minimum is 3e-5 while the first controller
#: certified comes from level 1, 0.548), the levels ``base * LADDER_FACTOR^k``,
#: ``k = 1 .. LADDER_STEPS``, are tried in turn until one certifies.
LADDER_FACTOR = 10 ** 0.5
LADDER_STEPS = 16
#: Rungs tried after the first certified one (its controller's norm can be far above the
#: level; AC12: level 0.03 certified 4.97, level 1 certified 0.548).
LADDER_AFTER = 4
#: ``U / L`` above this on a singular plant gets a note (the issue's 1 %).
WIDE_RATIO = 1.01
#: Controller gains above this are reported in the notes (singular plants).
LARGE_GAIN = 1e4


@dataclass(frozen=True)
class Bracket:
    """``L <= best ||T||_inf over all stabilizing controllers <= U``, both certified.

    Attributes
    ----------
    L, U : float or None
        The certified bounds (None: not proven).
    lower : FullOrderLower
        ``L``'s search and certificate (``lower.document``).
    upper : FullOrderUpper or None
        ``U``'s controller and closed-loop certificate (``upper.certificate``).
    method : str
        How each was proven.
    notes : tuple of str
    time_lower_s, time_upper_s : float
        CPU seconds.
    """

    L: float | None
    U: float | None
    lower: FullOrderLower
    upper: FullOrderUpper | None
    method: str
    notes: tuple[str, ...] = ()
    time_lower_s: float = 0.0
    time_upper_s: float = 0.0

    @property
    def ratio(self) -> float | None:
        """``U / L`` (None unless both are proven)."""
        if self.L is None or self.U is None or self.L <= 0:
            return None
        return self.U / self.L

    @property
    def lower_certificate(self) -> dict | None:
        return self.lower.document

    @property
    def upper_certificate(self) -> Any:
        return None if self.upper is None else self.upper.certificate


def _at_level(plant: Plant, level: float, solver: str, time_limit, data: tuple, *,
              first: bool) -> tuple[FullOrderUpper | None, FullOrderUpper]:
    """The routes of :data:`UPPER_ROUTES` at ``level`` in order (stopping at the first that
    certifies when ``first``): ``(smallest certified result or None, last attempt)``."""
    best = last = None
    for route in UPPER_ROUTES:
        last = certified_upper(plant, level, solver=solver, time_limit=time_limit, route=route,
                               data=data)
        if last.gamma_hi is not None:
            if best is None or last.gamma_hi < best.gamma_hi:
                best = last
            if first:
                break
    return best, last


def _best_upper(plant: Plant, base: float, solver: str, time_limit, data: tuple
                ) -> FullOrderUpper:
    """The smallest certified norm over the levels ``base (1 + r)`` below the best so far; at
    each level the routes of :data:`UPPER_ROUTES` in order, the next one only where the
    previous one certified nothing at that level; when none certifies, the ladder
    :data:`LADDER_FACTOR`, :data:`LADDER_STEPS` (every route at each rung) up to
    :data:`LADDER_AFTER` rungs past the first certified one (and below the best norm so far),
    keeping the smallest norm."""
    best = last = None
    for step in UPPER_STEPS:
        level = base * (1 + step)
        if best is not None and level >= best.gamma_hi:
            break
        got, last = _at_level(plant, level, solver, time_limit, data, first=True)
        if got is not None and (best is None or got.gamma_hi < best.gamma_hi):
            best = got
    if best is None:
        found = None
        for k in range(1, LADDER_STEPS + 1):
            if found is not None and k > found + LADDER_AFTER:
                break
            level = base * LADDER_FACTOR ** k
            if best is not None and level >= best.gamma_hi:
                break
            got, last = _at_level(plant, level, solver, time_limit, data, first=False)
            if got is not None and (best is None or got.gamma_hi < best.gamma_hi):
                best, found = got, k if found is None else found
    return best if best is not None else last


def _best_central(plant: Plant, base: float, data: tuple) -> FullOrderUpper | None:
    """The smallest certified norm of the central controllers at ``base (1 + r)``, ``r`` in
    :data:`CENTRAL_STEPS`, while the level is below the best so far (None if none is
    certified)."""
    best = None
    for step in CENTRAL_STEPS:
        level = base * (1 + step)
        if best is not None and level >= best.gamma_hi:
            break
        up = certified_upper(plant, level, route="riccati", data=data)
        if up.gamma_hi is not None and (best is None or up.gamma_hi < best.gamma_hi):
            best = up
    return best


def certified_bracket(plant: Plant, *, solver: str = "CLARABEL",
                      time_limit: float | None = None, upper: bool = True,
                      floor: float | None = None) -> Bracket:
    """Certified ``[L, U]`` for the full-order problem of ``plant`` (module docstring).

    ``floor``: a lower bound already proven otherwise (the frequency-wise limit); the Farkas
    search skips the levels at or below it (:func:`.lower.certified_lower`)."""
    t0 = time.process_time()
    data = setup(plant)
    gr = riccati_level(plant, data=data)
    tr = time.process_time() - t0
    t0 = time.process_time()
    lo = certified_lower(plant, solver=solver, time_limit=time_limit, target=gr, floor=floor)
    tl = time.process_time() - t0
    notes = [] if lo.level is not None else [f"L not proven: {lo.reason}"]
    if lo.mode == "riccati" and gr is None:
        which = ("full-information (state-feedback)" if lo.riccati.kind.startswith("X")
                 else "full-control (output-injection)")
        notes.append(f"L from the {which} Riccati bound (singular plant: the other side's "
                     "condition is not used" + (f"; {lo.free_directions}" if lo.free_directions
                                                else "") + ")")
    if lo.level is not None and lo.mode in ("R", "S"):
        notes.append(f"L from the one-sided {lo.mode} relaxation ("
                     + (lo.free_directions or
                        ("regular plant: no definite coupled multiplier was found" if gr is not
                         None else "singular plant: no definite coupled multiplier was found"))
                     + ")")
    base = lo.level if lo.level is not None or lo.dual is None else lo.dual.dual_optimum
    up = None
    t1 = time.process_time()
    if upper and gr is not None:
        up = _best_central(plant, gr, data)
    if upper and up is None:
        # the float primal minimum (not proven) when it is above L: near L the primal LMIs
        # are too thin for the solver, and on singular plants L may be a relaxation's
        gp = primal_level(plant, solver=solver, time_limit=time_limit, data=data)
        base = gp if base is None or (gp is not None and gp > base) else base
        if base:
            up = _best_upper(plant, base, solver, time_limit, data)
    if up is not None:
        if up.gamma_hi is None:
            notes.append(f"U not proven: {up.reason}")
        elif up.gain is not None and up.gain > LARGE_GAIN:
            why = ("the central controller's gains grow without bound as its level approaches "
                   "the optimum" if up.route == "riccati" else
                   "singular plant: the infimum is not attained")
            notes.append(f"controller gains up to {up.gain:.3g} ({why})")
    if (lo.level is not None and up is not None and up.gamma_hi is not None and gr is None
            and up.gamma_hi > WIDE_RATIO * lo.level and not any(n.startswith("L from") for n in notes)):
        notes.append(f"U/L above {WIDE_RATIO:g} on a singular plant (D12 or D21 rank "
                     "deficient): the coupled bound is proven, but the infimum need not be "
                     "attained, and which side is loose is not established")
    tu = time.process_time() - t1 + tr
    how = ("the central (Riccati) controller" if up is not None and up.route == "riccati"
           else "a full-order controller from the primal LMIs")
    lower = ("Riccati-characterization certificate (regular plant)" if lo.mode == "riccati"
             else f"{lo.mode or '-'} elimination-LMI Farkas certificate")
    method = f"L: {lower}; U: {how}, closed-loop certificate"
    return Bracket(lo.level, None if up is None else up.gamma_hi, lo, up, method, tuple(notes),
                   tl, tu)

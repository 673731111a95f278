"""Place a design in the certified bracket ``[L, U]`` of the best norm any controller reaches.

Two proven lower bounds exist for every stabilizing controller of any order: the
frequency-wise limit (:func:`lmi_codesign.certify.limits.prove.performance_limit`) and the
full-order Farkas bound of :mod:`.bracket`; ``L`` is the larger of the two and the result says
which one proved it. ``U`` is the certified norm of a full-order controller
(:mod:`.controller`). For a design whose certified norm is ``D``:

* ``D / U - 1`` is what the design's structure and its search cost *at least*: a controller
  reaching ``U`` exists, so the best any controller reaches, ``B <= U``, is below the design
  by at least that much (``D / B - 1 >= D / U - 1``); negative when the design beats the
  full-order controller found;
* ``D / L - 1`` is what they cost *at most*, proven: ``B >= L``, so the design is at most that
  much above the best any controller can do.

Either is None ("not available") when its side of the bracket is not proven. The full-order
computation is run by default on plants of at most :data:`lmi_codesign.sizes.MAX_BRACKET_STATES`
states (:func:`bracket_decision`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from ...plants import Plant
from ...sizes import MAX_BRACKET_STATES
from .bracket import Bracket, certified_bracket

__all__ = ["AnyControllerBracket", "combine", "bracket_decision", "any_controller_bracket",
           "UPPER_METHOD"]

#: How ``U`` is proven.
UPPER_METHOD = "certified full-order controller"


@dataclass(frozen=True)
class AnyControllerBracket:
    """``L <= best ||T||_inf over every stabilizing controller <= U`` and who proved each.

    Attributes
    ----------
    lo, hi : float or None
        ``L`` (the larger proven lower bound) and ``U`` (None: not proven).
    lower_method, upper_method : str or None
        What proved ``L`` ("frequency-wise ..." or "full-order dual (MODE)") and ``U``.
    lo_frequency_wise, lo_fullorder : float or None
        The two candidates for ``L``.
    bracket : Bracket or None
        The full-order computation (None when skipped).
    notes : tuple of str
        The bracket's notes, and why the full-order part was skipped when it was.
    """

    lo: float | None
    hi: float | None
    lower_method: str | None
    upper_method: str | None
    lo_frequency_wise: float | None = None
    lo_fullorder: float | None = None
    bracket: Bracket | None = None
    notes: tuple[str, ...] = ()

    @property
    def ratio(self) -> float | None:
        """``U / L`` (None unless both are proven)."""
        if self.lo is None or self.hi is None or self.lo <= 0:
            return None
        return self.hi / self.lo

    def cost_vs_U(self, design: float | None) -> float | None:
        """``D / U - 1``: what the structure and the search cost at least (a controller
        reaching ``U`` exists)."""
        return None if (design is None or self.hi is None) else design / self.hi - 1

    def gap_vs_L(self, design: float | None) -> float | None:
        """``D / L - 1``: what they cost at most, the proven gap to the best any controller
        can do."""
        return None if (design is None or not self.lo) else design / self.lo - 1

    def to_dict(self) -> dict[str, Any]:
        """The JSON member ``any_controller``."""
        return {"lo": self.lo, "hi": self.hi, "lower_method": self.lower_method,
                "upper_method": self.upper_method}

    def interval_text(self) -> str:
        """``any controller: [L, U]`` with who proved each side."""
        return (f"any controller: [{_num(self.lo)}, {_num(self.hi)}] "
                f"(L: {self.lower_method or 'not proven'}; U: {self.upper_method or 'not proven'})")

    def design_text(self, design: float | None) -> str:
        """The position of a design of certified norm ``design`` in the bracket."""
        c, g = self.cost_vs_U(design), self.gap_vs_L(design)
        return (f"this design: {_num(design)}; structure and search cost at least "
                f"{_pct(c)}; proven gap to the best possible at most {_pct(g)}")


def _kind(mode: str | None) -> str:
    """How a full-order ``L`` was proven, in words."""
    return "Riccati characterization" if mode == "riccati" else f"dual ({mode})"


def _num(x: float | None) -> str:
    return "not available" if x is None else f"{x:.8g}"


def _pct(x: float | None) -> str:
    return "not available" if x is None else f"{x:.4g} ({100 * x:.3g} %)"


def combine(limit: Any, bracket: Bracket | None, notes: tuple[str, ...] = ()
            ) -> AnyControllerBracket:
    """``L = max(frequency-wise limit, full-order L)``, ``U`` from the bracket.

    Parameters
    ----------
    limit : PerformanceLimit or None
        The frequency-wise limit (:func:`lmi_codesign.certify.limits.prove.performance_limit`).
    bracket : Bracket or None
        The full-order bracket (None: not computed).
    notes : tuple of str
        Extra notes (for example why the bracket was skipped).

    Returns
    -------
    AnyControllerBracket
    """
    lim = limit.gamma_lo_any_controller if (limit is not None and limit.certified) else None
    fo = None if bracket is None else bracket.L
    cands = []
    if lim is not None:
        cands.append((lim, f"frequency-wise {limit.method}"))
    if fo is not None:
        cands.append((fo, f"full-order {_kind(bracket.lower.mode)}"))
    lo, who = max(cands) if cands else (None, None)
    hi = None if bracket is None else bracket.U
    all_notes = tuple(notes) + (() if bracket is None else tuple(bracket.notes))
    return AnyControllerBracket(lo, hi, who, UPPER_METHOD if hi is not None else None, lim, fo,
                                bracket, all_notes)


def bracket_decision(n_states: int, *, force: bool = False, skip: bool = False
                     ) -> tuple[bool, str | None]:
    """Whether to compute the full-order bracket, and the note when it is skipped by size.

    Parameters
    ----------
    n_states : int
        States of the plant.
    force, skip : bool
        ``--bracket`` and ``--no-bracket``.

    Returns
    -------
    (bool, str or None)
    """
    if skip:
        return False, None
    if force or n_states <= MAX_BRACKET_STATES:
        return True, None
    return False, (f"full-order bracket skipped ({n_states} states, more than "
                   f"{MAX_BRACKET_STATES}; --bracket forces it)")


def any_controller_bracket(plant: Plant, limit: Any, *, force: bool = False,
                           skip: bool = False, solver: str = "CLARABEL",
                           refine: Callable[[Plant, Bracket], Bracket] | None = None
                           ) -> AnyControllerBracket:
    """The combined bracket of ``plant`` under the size rule of :func:`bracket_decision`.

    ``refine`` may replace the bracket by one with a smaller certified ``U`` (the commands pass
    :func:`lmi_codesign.synthesis.bounds.upper_polish.refined_bracket`, which this layer cannot
    import); ``L`` and its certificate are never changed by it. The proven frequency-wise
    ``limit`` is the Farkas search's floor (levels at or below it are not tried: the combined
    bracket keeps the larger one anyway).
    """
    run, note = bracket_decision(plant.n_states, force=force, skip=skip)
    floor = limit.gamma_lo_any_controller if (limit is not None and limit.certified) else None
    b = certified_bracket(plant, solver=solver, floor=floor) if run else None
    if b is not None and refine is not None:
        b = refine(plant, b)
    return combine(limit, b, () if note is None else (note,))

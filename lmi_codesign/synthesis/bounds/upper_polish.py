"""A smaller certified ``U``: the full-order LMI controller refined by the nonsmooth optimizer.

The controller behind the bracket's ``U`` (:mod:`lmi_codesign.certify.fullorder.controller`)
is built from the synthesis LMIs at a level a little above ``L``; its certified closed-loop
norm can stay above the full-order optimum when those LMIs are thin or badly conditioned
(measured on the COMPleib dev set: AC4 0.56037 against 0.5573145 for python-control's
``hinfsyn`` controller; HE5 2.893 with the elimination route alone, refined here to 2.236,
before the linearized route gave 1.789). Any controller of the
plant's order is a valid ``U`` once its closed loop is certified, so this module starts the
local nonsmooth optimizer (:func:`lmi_codesign.synthesis.nonsmooth.optimizer.minimize`, the
same one as ``lmi-codesign tune``) from that controller, over every entry of a state-space
controller of the same order, and certifies the result with
:func:`lmi_codesign.certify.certify`. The smaller of the two certified norms is ``U``; the
claim is always the closed-loop certificate's, never the optimizer's value. The budget is an
iteration count (:data:`POLISH_MAX_ITER`), so the result does not depend on the machine's load.
"""

from __future__ import annotations

import dataclasses
import time

from ...certify.certificate import certify
from ...certify.fullorder.bracket import Bracket
from ...errors import LmiCodesignError
from ...plants import Plant
from ...systems import System
from ...tunable.blocks import StateSpaceBlock
from ...tunable.structure import ControllerStructure
from ..nonsmooth.optimizer import NonsmoothOptions, minimize
from ..problem import TuningProblem

__all__ = ["PolishedUpper", "polish_upper", "polished_bracket", "refined_bracket",
           "POLISH_MAX_ITER"]

#: Iterations of the nonsmooth optimizer from the LMI controller.
POLISH_MAX_ITER = 200


@dataclasses.dataclass(frozen=True)
class PolishedUpper:
    """Outcome of :func:`polish_upper`.

    Attributes
    ----------
    gamma_hi : float or None
        Certified closed-loop norm of ``controller`` (None: not certified).
    controller : System or None
    certificate : Certificate or None
    start_gamma_hi : float
        The certified norm of the start (the LMI controller).
    iterations : int
    status : str
        The optimizer's stopping reason, or why nothing was certified.
    time_s : float
        CPU seconds (optimizer and certificate).
    """

    gamma_hi: float | None
    controller: System | None
    certificate: object
    start_gamma_hi: float
    iterations: int
    status: str
    time_s: float


def polish_upper(plant: Plant, start: System, start_gamma_hi: float, *,
                 max_iter: int = POLISH_MAX_ITER) -> PolishedUpper:
    """Refine the full-order controller ``start`` locally and certify the result.

    Parameters
    ----------
    plant : Plant
    start : System
        A stabilizing controller from ``plant.y`` to ``plant.u`` (the bracket's ``U``
        controller).
    start_gamma_hi : float
        Its certified closed-loop norm.
    max_iter : int
        Iteration budget of the optimizer (both phases).
    """
    t0 = time.process_time()
    block = StateSpaceBlock("K", tuple(start.inputs), tuple(start.outputs),
                            order=start.n_states, initial=start)
    problem = TuningProblem(plant, ControllerStructure([block]))
    # the start is certified stabilizing; where the optimizer's own norm refuses it (a
    # closed-loop pole within its relative axis margin), there is nothing to refine, and its
    # stabilization retries (rescaled starts, the smoothed abscissa in boxes) would only
    # search far from the controller: AC9 spent minutes there for no improvement
    opts = NonsmoothOptions(max_iter=max_iter, stab_rescale=0, stab_smoothed=False)
    try:
        res = minimize(problem, None, opts, raise_unstable=False)
    except (LmiCodesignError, ArithmeticError, ValueError) as exc:
        return PolishedUpper(None, None, None, start_gamma_hi, 0, f"optimizer failed: {exc}",
                             time.process_time() - t0)
    if not res.stable or not res.gamma < start_gamma_hi:
        return PolishedUpper(None, None, None, start_gamma_hi, res.iterations,
                             f"no improvement ({res.status})", time.process_time() - t0)
    K = problem.controller(res.theta, name="K_full_polished")
    cert = certify(plant, K)
    if not cert.certified:
        return PolishedUpper(None, K, cert, start_gamma_hi, res.iterations,
                             f"not certified: {cert.bound.reason}", time.process_time() - t0)
    return PolishedUpper(float(cert.gamma_hi), K, cert, start_gamma_hi, res.iterations,
                         res.status, time.process_time() - t0)


def polished_bracket(plant: Plant, bracket: Bracket, *, max_iter: int = POLISH_MAX_ITER
                     ) -> tuple[Bracket, PolishedUpper | None]:
    """``bracket`` with ``U`` replaced by the polished controller's when that is smaller.

    A central (Riccati) controller, within a relative step of
    :data:`~lmi_codesign.certify.fullorder.bracket.CENTRAL_STEPS` of the float optimum, is
    returned unrefined (``None`` in place of the polish result).

    The returned bracket's ``upper`` keeps the type of the bracket's upper bound
    (:class:`~lmi_codesign.certify.fullorder.controller.FullOrderUpper`) with the polished
    controller and its certificate; ``method`` and ``notes`` say what was done.
    """
    up = bracket.upper
    if up is None or up.gamma_hi is None or up.controller is None:
        return bracket, None
    if getattr(up, "route", None) == "riccati":
        # the central controller sits a relative 1e-6 or so above the Riccati optimum, and its
        # gains (up to 1e8) leave the local optimizer nothing to gain
        return bracket, None
    pol = polish_upper(plant, up.controller, up.gamma_hi, max_iter=max_iter)
    if pol.gamma_hi is None or not pol.gamma_hi < up.gamma_hi:
        return bracket, pol
    upper = dataclasses.replace(up, gamma_hi=pol.gamma_hi, controller=pol.controller,
                                certificate=pol.certificate,
                                reason=f"ok (polished from {up.gamma_hi:.8g})")
    method = bracket.method + "; U refined by the nonsmooth optimizer from that controller"
    notes = bracket.notes + (f"U refined from {up.gamma_hi:.8g} to {pol.gamma_hi:.8g} "
                             f"({pol.iterations} iterations)",)
    return dataclasses.replace(bracket, U=pol.gamma_hi, upper=upper, method=method,
                               notes=notes, time_upper_s=bracket.time_upper_s + pol.time_s), pol


def refined_bracket(plant: Plant, bracket: Bracket) -> Bracket:
    """:func:`polished_bracket` with the default budget, the bracket alone (the ``refine``
    hook of :func:`lmi_codesign.certify.fullorder.place.any_controller_bracket`)."""
    return polished_bracket(plant, bracket)[0]

"""Requirements: each one turns the design plant into weighted, normalized closed-loop channels.

A requirement receives the *design plant* (the plant seen by the tunable structure: disturbances
``w`` and performance outputs ``z`` of the user's plant, controls ``u`` = the structure's outputs,
measurements ``y`` = the structure's inputs, tuned plant-parameter channels among ``u``/``y``) and
returns :class:`Channel` objects. A channel's plant ``P_j`` has its own ``w_j -> z_j`` already
weighted and divided by the requirement's bound, so that

.. math::  \\gamma_j = \\| \\mathcal F_l(P_j, K(\\theta)) \\|_\\infty, \\qquad
           \\gamma_j \\le 1 \\text{ means the requirement is met},

and the tuning objective is ``max_j gamma_j`` (the paper's gamma_perf).

Signal points. Channel inputs and outputs are named points of the design plant: an input may be a
disturbance ``w`` (its plant column), a control ``u`` (an additive disturbance at the plant
input) or a measurement ``y`` (additive sensor noise, seen by the controller); an output may be a
performance output ``z``, a measurement ``y`` (the value the controller reads) or a control
``u`` (the controller's output). In a channel plant they are named ``"<requirement>:<point>"``.

SOTAS template (Second Order Template on Acceleration Sensitivity; Fezans, Alazard et al.;
Perez et al. 2016, eqs. 2-4). The template on the acceleration sensitivity is

.. math::  W_z(s) S_{\\ddot q}(s), \\qquad W_z(s) = \\frac{s^2 + 2\\xi\\omega s + \\omega^2}{s^2}.

``W_z`` has a double pole at ``s = 0``: as a weight filter in series with the loop it is an
unstable, uncontrollable part of the weighted plant, and no controller makes that channel stable
(:class:`HinfBound` rejects unstable weights for this reason). But if ``v`` and ``p`` are the
velocity and position whose derivatives are the acceleration ``a`` (``a = s v = s^2 p`` as
transfer functions from every input), then

.. math::  W_z(s)\\, a = a + 2\\xi\\omega\\, \\frac{a}{s} + \\omega^2 \\frac{a}{s^2}
           = a + 2\\xi\\omega\\, v + \\omega^2 p,

a *static* combination of three plant outputs: the weight's double pole at 0 cancels exactly
against the plant's rigid-body double integrator (it is never formed). The weighted channel is
proper (``a`` may have feedthrough) and stable whenever the closed loop is. :class:`SotasTemplate`
builds it this way and checks the kinematic relations on the plant (``H_v(s) = H_p(s) s``,
``H_a(s) = H_v(s) s`` at test points). For a rigid body ``J p'' = u + J w`` with the PD law
``u = -J(\\omega^2 p + 2\\xi\\omega v)`` one gets ``W_z S = 1``: the optimal gamma is 1.

Transport (paper eqs. 3-4). With the kinematic model ``a_P = phi_GP a_G`` of a rigid motion from
G to P, the template of G carried to P is the channel ``phi_GP^+ W_zG(a_P)`` (built from P's
acceleration, velocity and position with the same disturbance and normalization as at G): for a
rigid structure ``phi_GP^+ a_P = a_G`` and the norm is the same as at G, so any excess measures
the flexible motion at P (:meth:`SotasTemplate.transported_to`). A disturbance entering at P and
weighted at G uses an ``output_map`` (``phi_PG``) and P's own signals
(:meth:`SotasTemplate.transported_from`).

Parameter maximization (paper eq. 5, ``W_Delta``). For a normalized parameter ``delta`` in
``[-1, 1]`` the static channel ``z = W_Delta (w - w_delta)`` with ``z_delta = w`` closed by the
parameter block ``w_delta = delta z_delta`` has the constant transfer ``W_Delta (1 - delta)``:
its norm is 1 at ``delta = 0`` (nominal) and decreases as the parameter grows, so minimizing the
max of all channels pushes ``delta`` up until the performance channels balance it
(:class:`ParameterMaximization`; ``maximize=False`` gives ``W_Delta (1 + delta)``).
"""

from .base import ControllerRollOff, HinfBound, ParameterMaximization, Requirement
from .channels import Channel, as_weight, channel_plant, highpass_weight
from .sotas import SotasTemplate

__all__ = ["Channel", "Requirement", "HinfBound", "SotasTemplate", "ParameterMaximization",
           "ControllerRollOff", "as_weight", "highpass_weight", "channel_plant"]

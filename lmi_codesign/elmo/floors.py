"""Proven DC floors of the ELMO strategies: what integral action forces at zero frequency.

**The voltage floor of integral action on the misalignment** (strategy IV's ``PI(s) y`` on the
patch voltages). If every loop of the hub angle and of the misalignment ``y`` has integral
action, a constant tip torque ``T`` is rejected with ``theta = 0`` and ``y = 0`` in steady
state. The spacecraft is then at rest (no net external force; the hub torque balances ``T``),
so the mast is in static equilibrium on a hub at rest -- the static solution of the mast
clamped at the hub -- and

.. math::  y = c\\, T + \\sum_i a_i v_i = 0, \\qquad
           c = \\frac{\\partial y}{\\partial T_{tip}}\\Big|_{DC}, \\quad
           a_i = \\frac{\\partial y}{\\partial v_i}\\Big|_{DC}

(static gains of the clamped-hub model). Hence ``max_i |v_i| >= |c| |T| / sum_i |a_i|`` for
every such controller, whatever its other gains: the steady state is a DC interpolation
constraint, and the hard voltage channel ``|| T_tip -> v_i ||_inf T0 / v_max`` is at least its
DC value, so it exceeds 1 when ``|c| T0 / sum |a_i| > v_max``.

:func:`integral_voltage_floor` computes ``c`` and ``a_i`` *exactly* from the float data of the
model (rational arithmetic, python-flint ``fmpq_mat``: ``D - C A^{-1} B`` with ``A`` the clamped
model's state matrix), so the floor is a proven property of the model, not an estimate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..certify import exact
from ..models.elmo_build import assemble
from .strategies import DISTURBANCE_TORQUE, VOLTAGE_LIMIT

__all__ = ["VoltageFloor", "integral_voltage_floor"]


@dataclass(frozen=True)
class VoltageFloor:
    """The proven voltage floor of integral action on ``y`` (module docstring).

    Attributes
    ----------
    compliance : float
        ``c`` [m / (N m)]: static misalignment per N m of tip torque (hub at rest).
    authority : tuple of float
        ``a_i`` [m / V] per patch.
    volts_per_Nm : float
        ``|c| / sum |a_i|`` [V / (N m)]: the smallest largest patch voltage that cancels the
        misalignment of one N m.
    disturbance_torque, voltage_limit : float
        The design torque [N m] and the limit [V].
    floor : float
        ``volts_per_Nm * disturbance_torque / voltage_limit``: a lower bound of the hard
        voltage channel for every controller with integral action on ``y`` (> 1: the limit
        cannot be met).
    payload_mass : float
    exceeds_limit : bool
        ``floor > 1``, decided in exact arithmetic.
    """

    compliance: float
    authority: tuple
    volts_per_Nm: float
    disturbance_torque: float
    voltage_limit: float
    floor: float
    payload_mass: float
    exceeds_limit: bool

    def to_dict(self) -> dict:
        return {"compliance_m_per_Nm": self.compliance, "authority_m_per_V": list(self.authority),
                "volts_per_Nm": self.volts_per_Nm, "disturbance_torque_Nm":
                self.disturbance_torque, "voltage_limit_V": self.voltage_limit,
                "floor": self.floor, "payload_mass_kg": self.payload_mass,
                "exceeds_limit": self.exceeds_limit, "status": "proven"}


def _exact_dcgain(sys, inputs, output) -> list:
    """Exact static gains ``D - C A^{-1} B`` (rationals) from ``inputs`` to ``output``."""
    sub = sys.subsystem(list(inputs), [output])
    A, B, C, D = (exact.fmpq_matrix(M) for M in (sub.A, sub.B, sub.C, sub.D))
    X = A.solve(B)
    G = D - C * X
    return [G[0, j] for j in range(G.ncols())]


def integral_voltage_floor(model, payload_mass: float | None = None, *,
                           disturbance_torque: float = DISTURBANCE_TORQUE,
                           voltage_limit: float = VOLTAGE_LIMIT) -> VoltageFloor:
    """The proven floor of :mod:`this module <lmi_codesign.elmo.floors>` for an ELMO model.

    The static gains come from the clamped-hub model at ``payload_mass`` (default the model's
    nominal mass), without the attitude integrator: its state matrix is nonsingular (all
    modes flexible), and the gains are computed in exact rational arithmetic.
    """
    cfg = model.config
    m = cfg.nominal_mass if payload_mass is None else float(payload_mass)
    clamped = assemble(cfg, model.ei_factor, lfr=False, payload_mass=m, hub="clamped")
    keep = [i for i, s in enumerate(clamped.states) if s not in model.rigid_states]
    flex = type(clamped)(clamped.A[np.ix_(keep, keep)], clamped.B[keep], clamped.C[:, keep],
                         clamped.D, clamped.inputs, clamped.outputs,
                         [clamped.states[i] for i in keep], "elmo_clamped")
    gains = _exact_dcgain(flex, ["T_tip"] + list(model.voltages), "y_tip")
    c, a = gains[0], gains[1:]
    total = sum((abs(x) for x in a), exact.to_fmpq(0.0))
    vpn = abs(c) / total
    t0, vmax = exact.to_fmpq(float(disturbance_torque)), exact.to_fmpq(float(voltage_limit))
    floor = vpn * t0 / vmax
    # the claim "the limit cannot be met" is decided on the exact rationals; the floats are for
    # reporting
    return VoltageFloor(float(c), tuple(float(x) for x in a), float(vpn),
                        float(disturbance_torque), float(voltage_limit), float(floor), m,
                        bool(floor > 1))

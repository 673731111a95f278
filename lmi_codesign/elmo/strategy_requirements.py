"""The requirements of an ELMO strategy: templates, roll-offs, actuator limits, mass copies.

Built by :func:`lmi_codesign.elmo.strategies.strategy_config` (its module docstring states the
requirements and their defaults); one function per group, in the order of the channels.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import StructureError
from ..plants import Plant
from ..requirements import (ControllerRollOff, HinfBound, ParameterMaximization, SotasTemplate,
                            highpass_weight)
from ..systems import System
from .conventions import CHARGE_UNIT, MASS_CHANNEL, TORQUE_UNIT

__all__ = ["strategy_requirements"]


def strategy_requirements(strategy: str, model, opts: Any, plant: Plant, J: float, *,
                          check_kinematics: bool) -> list:
    """The requirement list of ``strategy`` (``opts`` an ``ElmoDesignOptions``, ``J`` the hub
    inertia at the nominal mass that scales the weights)."""
    piezo = strategy in ("III", "IV")
    reqs = _templates(model, opts, check_kinematics)
    reqs += _rolloffs(model, opts, J, piezo)
    reqs += _limits(model, opts, J, piezo)
    if opts.robust_masses:
        reqs = _mass_copies(reqs, model, opts, plant)
    return reqs


def _templates(model, opts: Any, kin: bool) -> list:
    """The hub template, its transports to the tip (eqs. 3 and 4), the mass maximization."""
    hub = SotasTemplate(("theta_ddot",), ("theta_dot",), ("theta",), ("a_dist_hub",),
                        opts.omega, opts.xi, check_kinematics=kin, name="hub")
    reqs: list = [hub]
    L = model.config.mast_length
    if opts.tip_template:
        reqs.append(hub.transported_to([[L]], ("tip_acc",), ("tip_vel",), ("tip_pos",),
                                       name="tip"))
    if opts.tip_disturbance:
        reqs.append(SotasTemplate.transported_from([[1.0 / L]], ("tip_acc",), ("tip_vel",),
                                                   ("tip_pos",), ("Fy_tip",), opts.omega,
                                                   opts.xi, check_kinematics=kin,
                                                   name="tip_disturbance"))
    if opts.tune_mass:
        reqs.append(ParameterMaximization("payload_mass", weight=opts.mass_weight,
                                          name=MASS_CHANNEL))
    return reqs


def _rolloffs(model, opts: Any, J: float, piezo: bool) -> list:
    """The controller roll-offs of the hub PID and of the piezo laws."""
    n = model.segments
    reqs: list = []
    if opts.rolloff:
        kref = J * opts.omega ** 2 / TORQUE_UNIT * opts.rolloff_gain
        reqs.append(ControllerRollOff(_rolloff_weight(opts.rolloff_hz, kref),
                                      inputs=("theta",), outputs=("T_hub",), name="rolloff"))
    if piezo and opts.piezo_rolloff:
        c_s = float(model.config.patch(0).blocked_capacitance)
        kref_v = opts.piezo_rolloff_gain * CHARGE_UNIT / c_s            # V per design unit
        reqs.append(ControllerRollOff(_rolloff_weight(opts.piezo_rolloff_hz, kref_v),
                                      inputs=tuple(f"gc{k + 1}" for k in range(n)),
                                      outputs=tuple(f"v{k + 1}" for k in range(n)),
                                      name="piezo_rolloff"))
    return reqs


def _limits(model, opts: Any, J: float, piezo: bool) -> list:
    """The actuator limits (voltages, hub torque) under the two design disturbances."""
    n = model.segments
    reqs: list = []
    # the design disturbances of the limits, both at the level of the design torque T0: the
    # template's hub acceleration perturbation as the rigid-body acceleration T0 / J_G, and the
    # thermal torque T0 at the tip
    # (one channel per disturbance, normalized on the output side: the disturbance columns stay
    # the plant's own, which lets the certified limits merge them exactly across channels)
    t0 = opts.disturbance_torque
    dists = (("a_dist_hub", t0 / J, "_hub"), ("T_tip", t0, ""))
    if piezo and opts.voltage_limit is not None:
        for w_name, level, tag in dists:
            for k in range(n):
                reqs.append(HinfBound((w_name,), (f"v{k + 1}",),
                                      bound=opts.voltage_limit / level,
                                      name=f"voltage{tag}[{k + 1}]"))
    if opts.torque_limit is not None:
        for w_name, level, tag in dists:
            reqs.append(HinfBound((w_name,), ("T_hub",),
                                  bound=opts.torque_limit / (level * TORQUE_UNIT),
                                  name=f"torque{tag}"))
    return reqs


def _mass_copies(reqs: list, model, opts: Any, plant: Plant) -> list:
    """Every requirement repeated at each of the robust design masses (checked in range)."""
    from .multimass import MassCopy

    lo, hi = model.config.mass_range
    for m in opts.robust_masses:
        if not lo <= m <= hi:
            raise StructureError(f"ELMO: robust mass {m} kg is outside the model's range "
                                 f"[{lo}, {hi}] kg")
    return [MassCopy(r, plant, model.parameter.name, m) for m in opts.robust_masses for r in reqs]


def _rolloff_weight(hz: float, kref: float) -> System:
    """``W / (10 kref)`` with the high-pass ``W`` of :func:`highpass_weight` at ``hz``.

    ``|W(j inf)| = 10``: ``|| W K S / (10 kref) || <= 1`` bounds ``|K S|`` by ``kref`` well
    above the corner (by ``10 kref`` at the corner and ``100 kref`` at low frequency).
    """
    W = highpass_weight(2 * np.pi * hz, low_gain=0.1, high_gain=10.0)
    return System(W.A, W.B, W.C / (10.0 * kref), W.D / (10.0 * kref))

"""Rigid blocks of a planar multibody chain: kinematic transport, hub, payload, attitude states.

Conventions are those of :doc:`/titop` and 3: port vectors ``a = [x'', y'', theta'']``
and ``W = [F_x, F_y, T_z]``; for ``r`` the vector from Y to X,

.. math::

    \\tau_{XY} = \\begin{bmatrix}1&0&-r_y\\\\0&1&r_x\\\\0&0&1\\end{bmatrix},\\qquad
    a_X = \\tau_{XY} a_Y,\\qquad W_{@Y} = \\tau_{XY}^T W_{@X}.

* The **hub** is the root body, modelled by its *direct* dynamics (a static block):
  ``a_G = (D_G^h)^{-1} (W_ext,G + sum_k tau_{P_k G}' W_{k/h,P_k})``, ``a_{P_k} = tau_{P_k G} a_G``.
* The **payload** is a leaf, modelled by its *inverse* dynamics,
  ``W_{pl/N,Q} = -D_Q^{pl} a_Q + W_ext`` with ``D_Q^{pl} = tau_CQ' diag(M, M, J) tau_CQ``; its mass
  can be an LFR parameter ``M = M0 + dM delta``, ``|delta| <= 1`` (:doc:`/titop`):
  ``z = sqrt(dM) E a_Q``, ``W = -D^{pl}(M0) a_Q - sqrt(dM) E' w``, ``w = delta z``, with
  ``E = [I_2 0] tau_CQ``; closing ``w = delta I_2 z`` gives ``-D^{pl}(M0 + dM delta)``.
* The **attitude integrator** turns the hub angular acceleration into angle and rate states:
  the rigid-body double integrator of the free-floating spacecraft.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import ModelError
from ..plants import PlantParameter
from ..systems import System
from ..tolerances import BOUND_RTOL
from .fe import planar_rotation
from .ports import AXES, DOWNSTREAM, UPSTREAM, Port, Substructure, port_signals

__all__ = ["kinematic_transport", "frame_rotation", "RigidHub", "hub_block", "Payload",
           "payload_block", "attitude_integrator", "rigid_mass_matrix"]


def kinematic_transport(r: Sequence[float]) -> np.ndarray:
    """``tau_XY`` for ``r = vector from Y to X`` (moves accelerations from Y to X)."""
    rx, ry = (float(v) for v in np.asarray(r, dtype=float).reshape(2))
    return np.array([[1.0, 0.0, -ry], [0.0, 1.0, rx], [0.0, 0.0, 1.0]])


def frame_rotation(alpha: float) -> np.ndarray:
    """``R(alpha)``: frame of body i+1 turned by ``alpha`` from body i; ``a^(i+1) = R' a^(i)``."""
    return planar_rotation(alpha)


def rigid_mass_matrix(mass: float, inertia: float, r: Sequence[float] = (0.0, 0.0)) -> np.ndarray:
    """Mass matrix at a point X of a rigid body with centre of mass C, ``r = vector X -> C``:
    ``tau_CX' diag(m, m, J_C) tau_CX``."""
    tau = kinematic_transport(r)
    return tau.T @ np.diag([mass, mass, inertia]) @ tau


def _finite_point(p: Sequence[float], what: str) -> tuple[float, float]:
    arr = np.asarray(p, dtype=float).reshape(-1)
    if arr.size != 2 or not np.all(np.isfinite(arr)):
        raise ModelError(f"{what}: expected a finite 2-D point (x, y), found {p!r}")
    return float(arr[0]), float(arr[1])


@dataclass(frozen=True)
class RigidHub:
    """A rigid hub (platform), centre of mass G.

    Parameters
    ----------
    mass, inertia : float
        ``m_h`` [kg] and ``J_h`` about G [kg m^2] (ELMO: 500 kg, 250 kg m^2).
    attachments : tuple of (x, y)
        Attachment points ``P_k`` relative to G in the hub frame [m] (ELMO: one, (0, 1)).
    """

    mass: float = 500.0
    inertia: float = 250.0
    attachments: tuple[tuple[float, float], ...] = ((0.0, 1.0),)

    def __post_init__(self) -> None:
        for name in ("mass", "inertia"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v <= 0:
                raise ModelError(f"rigid hub: {name} must be positive and finite, found {v}")
            object.__setattr__(self, name, v)
        pts = tuple(_finite_point(p, "rigid hub attachment") for p in self.attachments)
        if not pts:
            raise ModelError("rigid hub: expected at least one attachment point, found none")
        object.__setattr__(self, "attachments", pts)

    @property
    def mass_matrix(self) -> np.ndarray:
        """``D_G^h = diag(m_h, m_h, J_h)``."""
        return np.diag([self.mass, self.mass, self.inertia])


def hub_block(hub: RigidHub, name: str = "hub", *, clamped: bool = False) -> Substructure:
    """Direct dynamics of the hub as a static :class:`Substructure`.

    Inputs ``{name}.W_ext[.]`` (external wrench at G, hub frame) and ``{name}.W_P{k}[.]``
    (wrench of appendage k on the hub at ``P_k``); outputs ``{name}.a_G[.]`` and
    ``{name}.a_P{k}[.]``. Ports ``P1``, ``P2``, ... (downstream). With ``clamped=True`` the hub
    is fixed: every acceleration output is zero (cantilevered appendages).
    """
    npt = len(hub.attachments)
    Dinv = np.linalg.inv(hub.mass_matrix)
    taus = [kinematic_transport(r) for r in hub.attachments]
    gain_in = np.hstack([np.eye(3)] + [t.T for t in taus])        # wrench sum at G
    aG = np.zeros((3, 3 + 3 * npt)) if clamped else Dinv @ gain_in
    D = np.vstack([aG] + [t @ aG for t in taus])
    ins = list(port_signals(name, "W", "ext"))
    outs = list(port_signals(name, "a", "G"))
    ports = []
    for k in range(npt):
        W = port_signals(name, "W", f"P{k + 1}")
        a = port_signals(name, "a", f"P{k + 1}")
        ins += W
        outs += a
        ports.append(Port(f"P{k + 1}", DOWNSTREAM, a, W, hub.attachments[k]))
    system = System(np.zeros((0, 0)), np.zeros((0, len(ins))), np.zeros((len(outs), 0)), D,
                    ins, outs, [], name)
    return Substructure(system, tuple(ports), kind="hub",
                        metadata={"hub": hub, "clamped": clamped})


@dataclass(frozen=True)
class Payload:
    """A rigid payload attached at the tip point Q.

    Parameters
    ----------
    mass : float
        ``M_t`` [kg] (ELMO: in [60, 70] kg).
    inertia : float
        ``J_t`` about its centre of mass C [kg m^2]; default 0 (point mass, as in the ELMO
        check values).
    offset : (x, y)
        Vector from Q to C in the frame of the attachment [m]; default (0, 0).
    """

    mass: float
    inertia: float = 0.0
    offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        m = float(self.mass)
        if not np.isfinite(m) or m <= 0:
            raise ModelError(f"payload: mass must be positive and finite, found {m}")
        J = float(self.inertia)
        if not np.isfinite(J) or J < 0:
            raise ModelError(f"payload: inertia must be >= 0 and finite, found {J}")
        object.__setattr__(self, "mass", m)
        object.__setattr__(self, "inertia", J)
        object.__setattr__(self, "offset", _finite_point(self.offset, "payload offset"))


def payload_block(payload: Payload, name: str = "payload", *,
                  mass_range: tuple[float, float] | None = None,
                  parameter_name: str = "payload_mass", nominal: float | None = None,
                  scale: float | None = None) -> Substructure:
    """Inverse dynamics of the payload, optionally with its mass as an LFR parameter.

    Inputs ``{name}.a_P[.]`` (acceleration of the attachment point) and ``{name}.W_ext[.]``
    (external wrench on the payload, reduced at the attachment point); output
    ``{name}.W_P[.]`` (wrench of the payload on its parent). Port ``P`` (upstream).

    With ``mass_range = (lo, hi)`` the block is realized at the nominal mass ``M0`` (``nominal``,
    default the midpoint) with scale ``dM`` (``scale``, default the larger distance from ``M0``
    to an end of the range, so that ``[lo, hi]`` lies in ``M0 + dM [-1, 1]``) and has the
    parameter channels
    ``{name}.w_m[x|y]`` (inputs) and ``{name}.z_m[x|y]`` (outputs), described by the
    :class:`PlantParameter` in ``metadata["parameter"]`` (``delta`` repeated twice). The mass of
    ``payload`` must lie in the range; its normalized value is ``metadata["delta"]``.

    Raises
    ------
    ModelError
        On an empty or non-positive range, or a payload mass outside it.
    """
    tau = kinematic_transport(payload.offset)
    E = tau[:2, :]
    J_part = payload.inertia * np.outer(tau[2], tau[2])
    ins = list(port_signals(name, "a", "P")) + list(port_signals(name, "W", "ext"))
    outs = list(port_signals(name, "W", "P"))
    meta: dict[str, object] = {"payload": payload}
    if mass_range is None:
        Dpl = payload.mass * E.T @ E + J_part
        D = np.hstack([-Dpl, np.eye(3)])
    else:
        lo, hi = (float(v) for v in mass_range)
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
            raise ModelError(f"payload {name!r}: mass range must satisfy 0 < low < high, found "
                             f"[{lo}, {hi}] kg")
        if not lo - BOUND_RTOL * hi <= payload.mass <= hi * (1 + BOUND_RTOL):
            raise ModelError(f"payload {name!r}: mass {payload.mass} kg is outside its declared "
                             f"range [{lo}, {hi}] kg")
        M0 = 0.5 * (lo + hi) if nominal is None else float(nominal)
        dM = max(hi - M0, M0 - lo) if scale is None else float(scale)
        if not (lo <= M0 <= hi and np.isfinite(dM) and dM >= max(hi - M0, M0 - lo) > 0):
            raise ModelError(f"payload {name!r}: nominal {M0} kg and scale {dM} kg do not cover "
                             f"the range [{lo}, {hi}] kg with |delta| <= 1")
        sq = np.sqrt(dM)
        D0 = M0 * E.T @ E + J_part
        wn = [f"{name}.w_m[{a}]" for a in AXES[:2]]
        zn = [f"{name}.z_m[{a}]" for a in AXES[:2]]
        D = np.block([[-D0, np.eye(3), -sq * E.T], [sq * E, np.zeros((2, 5))]])
        ins += wn
        outs += zn
        par = PlantParameter(parameter_name, M0, dM, tuple(wn), tuple(zn), "kg")
        meta.update(parameter=par, delta=par.to_delta(payload.mass))
    system = System(np.zeros((0, 0)), np.zeros((0, len(ins))), np.zeros((len(outs), 0)), D,
                    ins, outs, [], name)
    port = Port("P", UPSTREAM, port_signals(name, "a", "P"), port_signals(name, "W", "P"))
    return Substructure(system, (port,), kind="payload", metadata=meta)


def attitude_integrator(name: str = "att") -> System:
    """Double integrator from an angular acceleration to angle and rate.

    Input ``{name}.alpha`` [rad/s^2]; states ``{name}.theta``, ``{name}.theta_dot``; outputs
    ``{name}.theta``, ``{name}.theta_dot``, ``{name}.theta_ddot`` (the input, fed through).
    Its two poles at 0 are the rigid-body rotation of a free-floating spacecraft.
    """
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    D = np.array([[0.0], [0.0], [1.0]])
    return System(A, B, C, D, [f"{name}.alpha"],
                  [f"{name}.theta", f"{name}.theta_dot", f"{name}.theta_ddot"],
                  [f"{name}.theta", f"{name}.theta_dot"], name)

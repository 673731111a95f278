"""The SOTAS template (Second Order Template on Acceleration Sensitivity) and its transport."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..errors import StructureError
from ..plants import Plant
from ..systems import System
from ..tolerances import TINY
from .base import Requirement, check_bound, names
from .channels import Channel, channel_plant, points

__all__ = ["SotasTemplate"]

#: Relative singular-value threshold below which the disturbance feedthrough used for the
#: automatic normalization counts as rank deficient.
_RANK_RTOL = 1e-12

#: Relative mismatch allowed between a velocity (acceleration) response and ``s`` times the
#: position (velocity) response in the kinematics check: rounding of the model, not physics.
_KINEMATICS_RTOL = 1e-6

#: Absolute part of that check, relative to the largest response entry (entries near zero).
_KINEMATICS_ATOL = 1e-12

#: Poles of modulus up to this [rad/s] are taken as at 0 (rigid-body) and left out of the
#: geometric mean that places the kinematics test points.
_ZERO_POLE = 1e-9


def _per_axis(value: float | Sequence[float], m: int, label: str) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=float), (m,)) if np.ndim(value) == 0 else \
        np.asarray(value, dtype=float)
    if arr.shape != (m,) or not np.all(np.isfinite(arr)):
        raise StructureError(f"{label}: expected a number or {m} numbers, found {value!r}")
    return np.array(arr)


@dataclass(frozen=True, eq=False)
class SotasTemplate(Requirement):
    """SOTAS template ``W_z S_qdd`` built from acceleration, velocity and position signals.

    Parameters
    ----------
    acceleration, velocity, position : sequence of str
        Plant outputs (``z`` or ``y``), one per axis of the point (same length ``m_P``), with
        ``a = s v = s^2 p`` from every input (checked unless ``check_kinematics=False``).
    disturbance : sequence of str
        Plant inputs where the acceleration perturbation enters.
    omega : float or sequence
        Template bandwidth(s) ``omega_req`` (rad/s), per template axis.
    xi : float or sequence
        Template damping ratio(s); default 0.7 (the paper does not give it; 0.7 is a
        well-damped second-order closed loop).
    output_map : array, shape (m, m_P), optional
        ``z = output_map (a + ...)``: the kinematic transport ``phi^+`` (default identity).
    disturbance_gain : "auto" or array, shape (n_disturbance, m)
        ``w_phys = gain w_j``. "auto" normalizes the high-frequency acceleration sensitivity to
        the identity: ``gain = pinv(map D_{a,w})`` computed on ``normalize_on`` (default: this
        template's own acceleration signals and map).
    normalize_on : (accelerations, map), optional
        Signals and map used by the "auto" gain (transported templates keep G's normalization).
    bound : float
    name : str
    """

    acceleration: tuple[str, ...]
    velocity: tuple[str, ...]
    position: tuple[str, ...]
    disturbance: tuple[str, ...]
    omega: Any
    xi: Any = 0.7
    output_map: Any = None
    disturbance_gain: Any = "auto"
    normalize_on: Any = None
    bound: float = 1.0
    check_kinematics: bool = True
    name: str = "sotas"

    def __post_init__(self) -> None:
        lab = f"requirement {self.name!r}"
        for attr in ("acceleration", "velocity", "position", "disturbance"):
            object.__setattr__(self, attr, names(getattr(self, attr), f"{lab}: {attr}"))
        mp = len(self.acceleration)
        if len(self.velocity) != mp or len(self.position) != mp:
            raise StructureError(f"{lab}: expected as many velocity and position signals as "
                                 f"acceleration signals ({mp}), found {len(self.velocity)} and "
                                 f"{len(self.position)}")
        phi = np.eye(mp) if self.output_map is None else np.atleast_2d(
            np.asarray(self.output_map, dtype=float))
        if phi.shape[1] != mp:
            raise StructureError(f"{lab}: output map must have {mp} columns, found {phi.shape}")
        object.__setattr__(self, "output_map", phi)
        m = phi.shape[0]
        om = _per_axis(self.omega, m, f"{lab}: omega")
        xi = _per_axis(self.xi, m, f"{lab}: xi")
        if np.any(om <= 0) or np.any(xi <= 0):
            raise StructureError(f"{lab}: expected omega > 0 and xi > 0, found omega={om}, "
                                 f"xi={xi}")
        object.__setattr__(self, "omega", om)
        object.__setattr__(self, "xi", xi)
        object.__setattr__(self, "bound", check_bound(self.bound, lab))

    @property
    def n_axes(self) -> int:
        return self.output_map.shape[0]

    def weight(self) -> list[System]:
        """The template weights ``W_z(s)`` per axis as systems *for display only* (they have a
        double pole at 0 and are never put in series with the loop)."""
        out = []
        for w, x in zip(self.omega, self.xi):
            out.append(System([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[w**2, 2 * x * w]],
                              [[1.0]]))
        return out

    def channels(self, design: Plant, structure: Any) -> tuple[Channel, ...]:
        lab = f"requirement {self.name!r}"
        sigs = self.acceleration + self.velocity + self.position
        points(design, sigs, ("z", "y"), f"{lab}: kinematic signal")
        points(design, self.disturbance, ("w", "u"), f"{lab}: disturbance")
        if self.check_kinematics:
            _check_kinematics(design, self.acceleration, self.velocity, self.position, lab)
        phi, m = self.output_map, self.n_axes
        # z = a' + 2 xi w v' + w^2 p' with (a', v', p') = phi (a, v, p): one static map
        omap = np.hstack([phi, (2 * self.xi * self.omega)[:, None] * phi,
                          (self.omega**2)[:, None] * phi])
        gain = self._gain(design, m, lab)
        p = channel_plant(design, self.disturbance, sigs, requirement=self.name,
                          input_map=gain, output_map=omap, scale=1.0 / self.bound)
        return (Channel(self.name, self.name, p),)

    def _gain(self, design: Plant, m: int, lab: str) -> np.ndarray:
        if not (isinstance(self.disturbance_gain, str) and self.disturbance_gain == "auto"):
            g = np.atleast_2d(np.asarray(self.disturbance_gain, dtype=float))
            if g.shape != (len(self.disturbance), m):
                raise StructureError(f"{lab}: disturbance gain must have shape "
                                     f"({len(self.disturbance)}, {m}), found {g.shape}")
            return g
        accs, amap = (self.acceleration, self.output_map) if self.normalize_on is None else \
            (tuple(self.normalize_on[0]), np.atleast_2d(np.asarray(self.normalize_on[1], float)))
        s = design.system
        rows = s.output_index(accs)
        D = np.zeros((len(accs), len(self.disturbance)))
        for j, nm in enumerate(self.disturbance):
            D[:, j] = s.D[rows, s.input_index([nm])[0]]
        F = amap @ D
        sv = np.linalg.svd(F, compute_uv=False)
        if F.shape[0] > F.shape[1] or sv.size == 0 or sv[-1] <= _RANK_RTOL * max(sv[0], TINY):
            raise StructureError(
                f"{lab}: cannot normalize the disturbance automatically: the acceleration "
                f"signals {list(accs)} have no full-rank direct feedthrough from "
                f"{list(self.disturbance)} (singular values {sv.tolist()}); give "
                "disturbance_gain explicitly")
        return np.linalg.pinv(F)

    def transported_to(self, phi_GP: Any, acceleration: Sequence[str],
                       velocity: Sequence[str], position: Sequence[str],
                       name: str | None = None) -> "SotasTemplate":
        """The template of this point carried to another point P (paper eq. 3).

        ``phi_GP`` maps this template's axes to P's signals (``a_P = phi_GP a_G`` for a rigid
        motion, shape ``(m_P, m)``); the new channel is ``phi_GP^+ W_zG(a_P)`` with the same
        disturbance, bandwidths and normalization as here.
        """
        phi = np.atleast_2d(np.asarray(phi_GP, dtype=float))
        if phi.shape != (len(names(acceleration, "transport")), self.n_axes):
            raise StructureError(f"requirement {self.name!r}: phi_GP must have shape "
                                 f"({len(acceleration)}, {self.n_axes}), found {phi.shape}")
        norm = self.normalize_on or (self.acceleration, self.output_map)
        return SotasTemplate(tuple(acceleration), tuple(velocity), tuple(position),
                             self.disturbance, self.omega, self.xi, np.linalg.pinv(phi),
                             self.disturbance_gain, norm, self.bound, self.check_kinematics,
                             name or f"{self.name}@P")

    @staticmethod
    def transported_from(phi_PG: Any, acceleration: Sequence[str], velocity: Sequence[str],
                         position: Sequence[str], disturbance: Sequence[str], omega: Any,
                         xi: Any = 0.7, name: str = "sotas_from_P", **kw: Any
                         ) -> "SotasTemplate":
        """A disturbance entering at P, template of P, mapped to G by ``phi_PG`` (paper eq. 4).

        P's acceleration, velocity and position are weighted by ``W_zP`` and mapped by
        ``phi_PG`` (shape ``(m_G, m_P)``); "auto" normalization uses P's own signals.
        """
        phi = np.atleast_2d(np.asarray(phi_PG, dtype=float))
        return SotasTemplate(tuple(acceleration), tuple(velocity), tuple(position),
                             tuple(disturbance), omega, xi, phi, name=name, **kw)


def _check_kinematics(design: Plant, acc: Sequence[str], vel: Sequence[str],
                      pos: Sequence[str], label: str, rtol: float = _KINEMATICS_RTOL) -> None:
    """Check ``H_v(s) = s H_p(s)`` and ``H_a(s) = s H_v(s)`` at three test points."""
    s = design.system
    poles = s.poles()
    mags = np.abs(poles[np.abs(poles) > _ZERO_POLE])
    w0 = float(np.exp(np.mean(np.log(mags)))) if mags.size else 1.0
    ia, iv, ip = (s.output_index(x) for x in (acc, vel, pos))
    for pt in (w0 * (0.13 + 0.71j), w0 * (0.05 + 1.9j), w0 * (0.3 + 0.37j)):
        H = s.evaluate(pt)
        for hi_name, lo_name, hi_rows, lo_rows in (("velocity", "position", iv, ip),
                                                   ("acceleration", "velocity", ia, iv)):
            hi, lo = H[hi_rows], pt * H[lo_rows]
            err = np.abs(hi - lo)
            tol = rtol * (np.abs(hi) + np.abs(lo)) + _KINEMATICS_ATOL * (np.abs(H).max() + TINY)
            if np.any(err > tol):
                r, c = np.unravel_index(np.argmax(err - tol), err.shape)
                raise StructureError(
                    f"{label}: signal {[acc, vel, pos][0 if hi_name == 'acceleration' else 1][r]!r}"
                    f" ({hi_name}) is not the derivative of {lo_name} signal "
                    f"{(vel if lo_name == 'velocity' else pos)[r]!r} (input {s.inputs[c]!r}, "
                    f"s = {pt:.3g}: {hi[r, c]:.6g} vs s*H = {lo[r, c]:.6g}); the SOTAS channel "
                    "W_z S = a + 2 xi w v + w^2 p needs v = a/s and p = a/s^2")

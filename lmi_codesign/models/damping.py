"""Modal damping placed on the *assembled* modes of a TITOP chain.

A TITOP segment carries damping on its own clamped-at-P modes (``2 Z Omega`` in its modal
equation, :func:`~lmi_codesign.models.titop.titop_segment`). Once the segments, the hub and a
heavy payload are assembled, the free-floating modes are combinations of many component modes
and of the interface motion; damping put on the component modes then ends up far from the
assembled modes (on ELMO, 0.5 % on every clamped segment mode leaves ~0.04 % on the first
bending mode and ~0.06 % on the axial payload mode). The common modelling assumption when no
damping data are given -- a fixed ratio on each mode of the *structure* -- is the classical
modal damping of the assembled system (Craig & Kurdila, *Fundamentals of Structural Dynamics*,
2nd ed., Wiley 2006, sec. 10.6).

The construction. With zero component damping, the modal coordinates ``eta`` of all segments
obey ``M_a eta'' + K_a eta = f + (external loads)``, where ``K_a = diag(Omega_i^2)`` (block
diagonal over the segments) and ``M_a`` is the assembled mass in modal coordinates (the
interface accelerations couple the segments through the hub and the payload). A generalized
force ``f`` enters each segment's modal equation with the identity (the ``modal_force`` ports
of :func:`~lmi_codesign.models.titop.titop_segment`), so from the undamped assembly

* ``M_a^{-1}`` is the block of ``B`` from ``f`` to the modal accelerations (and the block of
  ``A`` from ``Omega eta`` to ``eta''`` is ``-M_a^{-1} Omega``, which is checked: the TITOP
  states are ``[Omega eta; eta']``).

With the mass-normalized eigenvectors ``K_a V = M_a V Lambda``, ``V' M_a V = I``, the viscous
damping matrix

.. math::  C_a = 2 \\xi\\, M_a V \\Lambda^{1/2} V^T M_a

gives every assembled mode the ratio ``xi`` (``V' C_a V = 2 xi Lambda^{1/2}``). It is closed as
the static feedback ``f = -C_a eta'`` (the ``rate`` outputs), so the accelerations of every port
still include the damping force and remain the derivatives of the velocities. ``C_a`` is a
fixed physical damping matrix: computed at one payload mass (the nominal one), it gives the
other masses of the LFR ratios close to, not exactly, ``xi``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import ModelError
from ..systems import System
from ..tolerances import TINY

__all__ = ["AssembledModes", "assembled_modes", "damping_matrix", "damper_block",
           "modal_frequencies_and_damping"]

#: Relative tolerance of the structural checks on the undamped assembly (exact zeros up to the
#: rounding of the assembly's loop solve, whose conditioning is ~1e2 after equilibration).
_STRUCTURE_RTOL = 1e-8


@dataclass(frozen=True, eq=False)
class AssembledModes:
    """The assembled modes of an undamped TITOP chain, in the segments' modal coordinates.

    Attributes
    ----------
    omega : (n,) array
        Assembled natural frequencies [rad/s], ascending.
    W : (n, n) array
        Orthonormal eigenvectors of ``S = Omega M_a^{-1} Omega`` (``S W = W diag(omega^2)``).
    component_omega : (n,) array
        The component (clamped) frequencies ``Omega``.
    """

    omega: np.ndarray
    W: np.ndarray
    component_omega: np.ndarray


def assembled_modes(system: System, displacement_states: Sequence[str],
                    rate_states: Sequence[str], forces: Sequence[str],
                    omega: Sequence[float]) -> AssembledModes:
    """Assembled modes from an undamped assembly (module docstring), without any inversion.

    ``M_a^{-1}`` is read off ``B`` (modal forces to modal accelerations), and with
    ``K_a = Omega^2`` the assembled eigenproblem ``M_a^{-1} K_a v = lambda v`` is the symmetric
    ``S w = lambda w``, ``S = Omega M_a^{-1} Omega``, ``w = Omega v`` (``M_a`` itself is
    ill-conditioned for long chains: ``cond ~ 1e10`` at 5 segments).

    Parameters
    ----------
    system : System
        The assembled system with zero component damping and the modal-force inputs.
    displacement_states, rate_states : sequence of str
        The states ``Omega_i eta_i`` and ``eta_i'`` of every segment mode, in matching order.
    forces : sequence of str
        The modal-force inputs ``f_i``, same order.
    omega : sequence of float
        The component (clamped) frequencies ``Omega_i``, same order.

    Raises
    ------
    ModelError
        If the assembly does not have the undamped second-order structure (a damping term, or
        a stiffness block that is not ``M_a^{-1} Omega^2``).
    """
    pos = {s: k for k, s in enumerate(system.states)}
    ix = [pos[s] for s in displacement_states]
    iv = [pos[s] for s in rate_states]
    jf = system.input_index(forces)
    Om = np.asarray(omega, dtype=float)
    A, B = system.A, system.B
    scale = max(float(np.abs(A).max()), TINY)
    Minv = B[np.ix_(iv, jf)]
    Minv = 0.5 * (Minv + Minv.T)
    # structure: d(Omega eta)/dt = Omega eta', and eta'' = -M_a^{-1} Omega^2 eta
    #            = -(M_a^{-1} Omega) (Omega eta), no damping term
    if (np.abs(A[np.ix_(ix, ix)]).max() > _STRUCTURE_RTOL * scale
            or np.abs(A[np.ix_(ix, iv)] - np.diag(Om)).max() > _STRUCTURE_RTOL * scale
            or np.abs(A[np.ix_(iv, iv)]).max() > _STRUCTURE_RTOL * scale
            or np.abs(A[np.ix_(iv, ix)] + Minv * Om[None, :]).max() > _STRUCTURE_RTOL * scale):
        raise ModelError("assembled damping: the assembly is not an undamped second-order "
                         "system in the segments' modal coordinates (build it with zero "
                         "component damping and the modal-force ports)")
    S = Om[:, None] * Minv * Om[None, :]
    lam, W = np.linalg.eigh(0.5 * (S + S.T))
    if np.any(lam <= 0):
        raise ModelError(f"assembled damping: non-positive assembled eigenvalue {lam.min():.3g}")
    return AssembledModes(np.sqrt(lam), W, Om)


def damping_matrix(modes: AssembledModes, ratio: float | Sequence[float]) -> np.ndarray:
    """``C_a = 2 M_a V diag(xi omega) V' M_a`` with mass-normalized ``V``: ratio ``xi`` on
    every assembled mode.

    In the variables of :func:`assembled_modes`, ``M_a v_k = Omega w_k / omega_k``, so
    ``C_a = Omega W diag(2 xi / omega) W' Omega`` (no inverse of ``M_a``).
    """
    xi = np.broadcast_to(np.asarray(ratio, dtype=float), modes.omega.shape)
    if np.any(~np.isfinite(xi)) or np.any(xi < 0) or np.any(xi >= 1):
        raise ModelError(f"assembled damping: ratios must be in [0, 1), found {ratio!r}")
    OW = modes.component_omega[:, None] * modes.W
    C = OW @ np.diag(2.0 * xi / modes.omega) @ OW.T
    return 0.5 * (C + C.T)


def damper_block(C: np.ndarray, rates: Sequence[str], forces: Sequence[str],
                 name: str = "damper") -> tuple[System, list[tuple[str, str]]]:
    """The static block ``f = -C eta'`` and the links that close it in an assembly.

    Returns the block (inputs ``{name}.in{i}``, outputs ``{name}.out{i}``) and the
    ``(output, input)`` pairs to pass to :meth:`~lmi_codesign.models.assembly.Assembly.link`:
    each segment's ``rate`` output to the block, the block to each ``f`` input.
    """
    n = len(rates)
    if C.shape != (n, n) or len(forces) != n:
        raise ModelError(f"damper: expected a {n} x {n} damping matrix and {n} forces, found "
                         f"{C.shape} and {len(forces)}")
    ins = [f"{name}.in{i + 1}" for i in range(n)]
    outs = [f"{name}.out{i + 1}" for i in range(n)]
    block = System(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((n, 0)), -np.asarray(C, float),
                   ins, outs, [], name)
    links = [(r, i) for r, i in zip(rates, ins)] + [(o, f) for o, f in zip(outs, forces)]
    return block, links


def modal_frequencies_and_damping(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies [Hz] and damping ratios of the oscillatory poles of ``A``, ascending."""
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    order = np.argsort(np.abs(lam))
    lam = lam[order]
    wn = np.abs(lam)
    return wn / (2 * np.pi), -lam.real / wn

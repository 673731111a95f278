"""Modal truncation of the ELMO design plant for the *search* (certification uses the full model).

The ELMO system is block triangular: the flexible states ``x_f`` (damped modes of the
free-floating assembly) do not depend on the attitude states ``(theta, theta_dot)``, which
integrate the hub acceleration (a signal of ``x_f`` and the inputs). The flexible part is put in
real modal form (2 x 2 blocks ``[Re V, Im V]`` of the eigenvectors, left projector from
``V^{-1}``) and the modes above ``max_hz`` are residualized (singular perturbation: their
static contribution ``-C_d A_d^{-1} B_d`` is added to the feedthrough, so the DC gains and the
rigid inertia are exact). The attitude states are kept exactly; the residual also enters their
derivative, so ``theta_ddot`` stays the derivative of ``theta_dot``.

Designs found on the reduced plant are always re-evaluated and certified on the full plant:
the reduction only makes the search cheap (:doc:`/elmo`: piezo designs that look good on a
truncated model can fail on the full model).
"""

from __future__ import annotations

import numpy as np

from typing import Sequence

from ..errors import ModelError
from ..systems import System
from ..tolerances import TINY
from .tolerances import COMPLEX_EIG_RTOL, PROJECTOR_ATOL

__all__ = ["modal_truncation"]


def modal_truncation(sys: System, keep_states: tuple[str, ...], max_hz: float, *,
                     peak_channel: tuple[Sequence[str], Sequence[str]] | None = None,
                     peak_rtol: float = 0.1) -> System:
    """Keep the modes of the flexible part with natural frequency ``<= max_hz``.

    With ``peak_channel = (inputs, outputs)``, a mode above ``max_hz`` is kept too when its
    resonance peak in that block, ``||c_k b_k|| / |Re lambda_k|`` (residue over damping), is at
    least ``peak_rtol`` times the largest one: for the piezo loops of ELMO (voltages to
    charges) the local patch modes near 1-3.5 kHz dominate the loop at high frequency (their
    peaks are 30-60 times those of the low modes), and a search model without them produces
    designs that fail the piezo roll-off on the full model.

    Parameters
    ----------
    sys : System
        Full system (all signals).
    keep_states : tuple of str
        States kept exactly (the attitude integrator); no other state may depend on them.
    max_hz : float
        Highest natural frequency ``|lambda| / 2 pi`` kept [Hz].

    Raises
    ------
    ModelError
        If a flexible state depends on a kept state, or the modal basis is singular.
    """
    if not max_hz > 0:
        raise ModelError(f"modal truncation: expected max_hz > 0, found {max_hz}")
    ia = [sys.states.index(s) for s in keep_states]
    iff = [i for i in range(sys.n_states) if i not in ia]
    A = sys.A
    if np.any(A[np.ix_(iff, ia)]):
        raise ModelError("modal truncation: flexible states depend on the kept states")
    Aff = A[np.ix_(iff, iff)]
    lam, V = np.linalg.eig(Aff)
    Vinv = np.linalg.inv(V)
    keep_peak = _peak_modes(sys, iff, lam, V, Vinv, peak_channel, peak_rtol)
    basis: dict[bool, tuple[list, list]] = {True: ([], []), False: ([], [])}
    for k in np.argsort(np.abs(lam)):
        l = lam[k]
        if l.imag < 0:
            continue
        cols, rows = basis[bool(abs(l) / (2 * np.pi) <= max_hz or k in keep_peak)]
        if abs(l.imag) > COMPLEX_EIG_RTOL * max(abs(l), 1.0):
            cols += [V[:, k].real, V[:, k].imag]
            rows += [2 * Vinv[k].real, -2 * Vinv[k].imag]
        else:
            cols.append(V[:, k].real)
            rows.append(Vinv[k].real)
    nf = len(iff)
    (tk, wk), (td, wd) = basis[True], basis[False]
    T = np.array(tk).T if tk else np.zeros((nf, 0))
    W = np.array(wk) if wk else np.zeros((0, nf))
    Td = np.array(td).T if td else np.zeros((nf, 0))
    Wd = np.array(wd) if wd else np.zeros((0, nf))
    full_T, full_W = np.hstack([T, Td]), np.vstack([W, Wd])
    if np.linalg.norm(full_W @ full_T - np.eye(nf)) > PROJECTOR_ATOL:
        raise ModelError("modal truncation: the modal projector is ill-conditioned")
    r = T.shape[1]
    # residualization of the dropped modes: x_d = -A_d^{-1} B_d u (their static contribution)
    Bd = Wd @ sys.B[iff]
    Xd = -np.linalg.solve(Wd @ Aff @ Td, Bd) if Td.shape[1] else np.zeros((0, sys.n_inputs))
    na = len(ia)
    Ar = np.zeros((r + na, r + na))
    Ar[:r, :r] = W @ Aff @ T
    Ar[r:, :r] = A[np.ix_(ia, iff)] @ T
    Ar[r:, r:] = A[np.ix_(ia, ia)]
    Br = np.vstack([W @ sys.B[iff], sys.B[ia] + A[np.ix_(ia, iff)] @ Td @ Xd])
    Cr = np.hstack([sys.C[:, iff] @ T, sys.C[:, ia]])
    Dr = sys.D + sys.C[:, iff] @ Td @ Xd
    states = [f"mode[{i}]" for i in range(r)] + list(keep_states)
    return System(Ar, Br, Cr, Dr, sys.inputs, sys.outputs, states, f"{sys.name}_reduced")


def _peak_modes(sys: System, iff: list[int], lam: np.ndarray, V: np.ndarray, Vinv: np.ndarray,
                channel: tuple[Sequence[str], Sequence[str]] | None, rtol: float) -> set[int]:
    """Indices of the modes whose resonance peak in ``channel`` is >= ``rtol`` x the largest."""
    if channel is None:
        return set()
    iu, io = sys.input_index(channel[0]), sys.output_index(channel[1])
    B = sys.B[np.ix_(iff, iu)]
    C = sys.C[np.ix_(io, iff)]
    peaks = np.zeros(lam.size)
    for k in range(lam.size):
        R = np.outer(C @ V[:, k], Vinv[k] @ B)
        peaks[k] = np.linalg.norm(R, 2) / max(abs(lam[k].real), TINY)
    top = float(peaks.max()) if peaks.size else 0.0
    return {k for k in range(lam.size) if top > 0 and peaks[k] >= rtol * top}

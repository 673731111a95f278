r"""Exact second derivatives of a peak function (the modified-Newton model of :mod:`._newton`).

At a frequency ``w`` the closed loop of a channel is the lower LFT of its augmented plant and
the static realization matrix ``M`` (:mod:`.problem`). With ``T_zr``, ``T_yw`` and ``T_yr`` the
closed-loop transfers from an input added at the controller output to ``z``, from ``w`` to the
controller input, and between the two, a perturbation gives the Redheffer expansion

.. math::  T(M + \Delta) = T + T_{zr}\Delta (I - T_{yr}\Delta)^{-1} T_{yw},

so ``T' = T_zr M_i T_yw`` and ``T'' = T_zr (M_i T_yr M_j + M_j T_yr M_i) T_yw`` along the
parameter directions (``M_i = dM/dtheta_i``; a block that is not affine in its parameters adds
``T_zr (d^2 M/dtheta_i dtheta_j) T_yw``, taken by a difference of its Jacobian). The frequency
direction has ``T' = -j C (jwI - A)^{-2} B``, ``T'' = -2 C (jwI - A)^{-3} B`` and the mixed
term ``T_zr' M_i T_yw + T_zr M_i T_yw'``. A simple singular value ``sigma_k`` then has the
second-order expansion of :func:`sigma_bilinear` (the perturbation of the eigenvalue
``sigma_k^2`` of ``T^H T``), and the peak function ``f(theta) = max_w sigma_k`` the Hessian
``phi_thth - phi_thw phi_thw^T / phi_ww`` (implicit function theorem, the peak frequency
following ``theta``). One LU factorization per peak replaces the ``p + 3`` fixed-frequency
gradients of a finite-difference Hessian.
"""

from __future__ import annotations

import numpy as np
from .tolerances import HESSIAN_SIGMA_GAP
from ._lu import lu_factor, lu_solve

__all__ = ["channel_jacobian", "sigma_bilinear", "peak_hessian_exact"]


def channel_jacobian(assembly, jacobians, slices, n_parameters: int) -> np.ndarray:
    """``dM_j / dtheta`` of a channel's assembled realization, shape ``(p,) + M.shape``."""
    J = np.zeros((n_parameters,) + tuple(assembly.shape))
    for b, r, c in zip(assembly.blocks, assembly.rows, assembly.cols):
        Jb = jacobians[b]
        if Jb.shape[0]:
            J[slices[b], r[:, None], c[None, :]] += Jb
    return J


def sigma_bilinear(U: np.ndarray, s: np.ndarray, Vh: np.ndarray, k: int, D1: np.ndarray,
                   F: np.ndarray) -> np.ndarray | None:
    r"""Second derivatives of the ``k``-th singular value of ``T`` along ``q`` directions.

    ``D1`` holds the first derivatives of ``T`` (shape ``(q, p, m)``), ``F`` the complex
    ``u_k^H T''_{xy} v_k`` (shape ``(q, q)``). With ``E = U^H T' V`` in the full singular bases,

    .. math::  \partial^2_{xy}\sigma_k = \mathrm{Re} F_{xy}
               + \frac{\mathrm{Im} E^x_{kk}\, \mathrm{Im} E^y_{kk}}{\sigma_k}
               + \sum_{l \ne k} \frac{\sigma_k \mathrm{Re}(E^x_{lk}\bar E^y_{lk} + E^x_{kl}
               \bar E^y_{kl}) + \sigma_l \mathrm{Re}(E^x_{lk} E^y_{kl} + E^y_{lk} E^x_{kl})}
               {\sigma_k^2 - \sigma_l^2}

    (``sigma_l = 0`` beyond the rank; a missing ``E_{lk}`` or ``E_{kl}`` is 0). Returns None
    when ``sigma_k`` is zero or (numerically) repeated: the expansion does not exist there.
    """
    p, m = U.shape[0], Vh.shape[0]
    sk = float(s[k])
    if sk <= 0.0:
        return None
    E = (U.conj().T @ D1) @ Vh.conj().T
    L = max(p, m)
    sig = np.zeros(L)
    sig[:s.size] = s
    col = np.zeros((D1.shape[0], L), complex)
    row = np.zeros((D1.shape[0], L), complex)
    col[:, :p] = E[:, :, k]
    row[:, :m] = E[:, k, :]
    ekk = E[:, k, k]
    keep = np.ones(L, bool)
    keep[k] = False
    den = sk * sk - sig[keep] ** 2
    if np.any(np.abs(den) <= HESSIAN_SIGMA_GAP * sk * sk):
        return None
    c, r, sl = col[:, keep], row[:, keep], sig[keep]
    H = F.real + np.outer(ekk.imag, ekk.imag) / sk
    H += sk * ((c / den) @ c.conj().T + (r / den) @ r.conj().T).real
    w = sl / den
    cross = (c * w) @ r.T
    H += (cross + cross.T).real
    return 0.5 * (H + H.T)


def _transfers(cl, Dyr: np.ndarray, w: float):
    """``T, T_zr, T_yw, T_yr`` at ``w`` and, for a finite ``w``, the frequency derivatives
    ``T', T'', T_zr', T_yw'`` (else None)."""
    n = cl.A.shape[0]
    if n == 0 or not np.isfinite(w):
        return (cl.D.astype(complex), cl.Dzr.astype(complex), cl.Dyw.astype(complex),
                Dyr.astype(complex), None)
    nw = cl.B.shape[1]
    lu = lu_factor(1j * w * np.eye(n) - cl.A)
    X = lu_solve(lu, np.hstack([cl.B, cl.Br]).astype(complex))
    Y = lu_solve(lu, X)
    Z = lu_solve(lu, Y[:, :nw])
    XB, XR, YB, YR = X[:, :nw], X[:, nw:], Y[:, :nw], Y[:, nw:]
    T = cl.C @ XB + cl.D
    Tzr = cl.C @ XR + cl.Dzr
    Tyw = cl.Cy @ XB + cl.Dyw
    Tyr = cl.Cy @ XR + Dyr
    der = (-1j * (cl.C @ YB), -2.0 * (cl.C @ Z), -1j * (cl.C @ YR), -1j * (cl.Cy @ YB))
    return T, Tzr, Tyw, Tyr, der


def peak_hessian_exact(cl, Dyr: np.ndarray, JM: np.ndarray, w: float, k: int,
                       extra=None) -> np.ndarray | None:
    """Hessian of the peak function of ``sigma_k`` at the frequency ``w`` (module docstring).

    ``cl`` is the channel's closed-loop data (``A, B, C, D, Br, Dzr, Cy, Dyw``), ``Dyr`` the
    feedthrough of ``T_yr``, ``JM`` the channel Jacobian ``dM/dtheta``. ``extra(G)`` (optional)
    returns the contribution ``<G, d^2 M / dtheta_i dtheta_j>`` of blocks that are not affine,
    for ``G = d sigma_k / dM``. Returns None where ``sigma_k`` is repeated.
    """
    T, Tzr, Tyw, Tyr, der = _transfers(cl, Dyr, w)
    U, s, Vh = np.linalg.svd(T)
    if k >= s.size:
        return None
    uk, vk = U[:, k], Vh[k].conj()
    a = Tzr.conj().T @ uk                 # T_zr^H u
    b = Tyw @ vk                          # T_yw v
    P = a.conj() @ JM                                 # a^H M_i   (p, nc)
    Q = (JM @ b).T                                    # M_i b     (nr, p)
    D1 = (Tzr @ JM) @ Tyw                             # T_zr M_i T_yw
    F1 = P @ Tyr @ Q
    F = F1 + F1.T
    freq = der is not None and w > 0
    if freq:
        dT, d2T, dTzr, dTyw = der
        D1 = np.concatenate([D1, dT[None]], axis=0)
        mixed = (uk.conj() @ dTzr) @ Q + P @ (dTyw @ vk)
        Fw = np.zeros((F.shape[0] + 1, F.shape[0] + 1), complex)
        Fw[:-1, :-1] = F
        Fw[:-1, -1] = Fw[-1, :-1] = mixed
        Fw[-1, -1] = uk.conj() @ d2T @ vk
        F = Fw
    Hb = sigma_bilinear(U, s, Vh, k, D1, F)
    if Hb is None:
        return None
    if freq:
        H, c, pww = Hb[:-1, :-1], Hb[:-1, -1], Hb[-1, -1]
        if pww < 0:
            H = H - np.outer(c, c) / pww
    else:
        H = Hb
    if extra is not None:
        H = H + extra(np.real(np.outer(a.conj(), b)))
    return 0.5 * (H + H.T)

"""A full-order controller for several channels from one convex LMI with a common Lyapunov matrix.

The multi-objective synthesis of Scherer, Gahinet & Chilali ("Multiobjective output-feedback
control via LMI optimization", IEEE TAC 42(7), 1997): with the linearizing change of variables
``(X, Y, A^, B^, C^, D^)`` the bounded-real inequality of the closed loop ``w_j -> z_j`` is
affine in these variables for *one* Lyapunov matrix shared by every channel, so

.. math:: \\min \\gamma \\text{ s.t. } \\mathcal{M}_j(X, Y, \\hat A, \\hat B, \\hat C, \\hat D,
          \\gamma) \\prec 0 \\; (j = 1..J), \\quad \\begin{bmatrix} Y & I\\\\ I & X
          \\end{bmatrix} \\succ 0

is one semidefinite program, and any feasible point gives a controller with
``||T_j||_inf < gamma`` for every ``j`` (the common Lyapunov matrix makes this conservative: its
optimum is an upper estimate of the best ``max_j ||T_j||``, never a lower bound). Nothing here
is a claim: the controller is certified channel by channel afterwards
(:mod:`.multichannel`).

Numerics (a search aid; the certificate decides): the plant is scaled by powers of two (state
balancing, one common factor on every ``w`` and ``z`` so that the channels keep one common
level, unit columns of ``[B2; D12]`` and rows of ``[C2, D21]``, undone on the controller); the
LMIs hold with a strict margin; the level is minimized directly, then the controller is built
from a second solve at a level a little above that minimum that minimizes ``tr X + tr Y``
(a bounded, better-conditioned point: at the minimum itself ``I - X Y`` is close to singular);
the factors ``M N^T = I - X Y`` are taken balanced from an SVD. ``D22`` is handled by the loop
shift of :func:`controller_from_theta`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import cvxpy as cp
import numpy as np

from ...errors import OptionError
from ...lmi.solve import SolveStatus, solve_detailed
from ...systems import System
from . import dual as dl
from .controller import linearized_brl, loop_shifted_controller

__all__ = ["ScaledChannels", "scaled_channels", "min_level", "controller_at",
           "controller_from_theta", "MULTI_MARGIN", "COUPLING_KAPPAS"]

#: Definiteness margin of the multi-channel LMIs (scaled plant, unit level scale).
MULTI_MARGIN = 1e-7
#: The conditioning factors ``kappa`` of :func:`controller_at` tried at each level, in order
#: (the next only where the previous certified nothing).
COUPLING_KAPPAS = (1.1, 1.0)
_OK = (SolveStatus.OPTIMAL, SolveStatus.OPTIMAL_INACCURATE)


@dataclass(frozen=True)
class ScaledChannels:
    """The scaled float data of the synthesis and how to undo the scaling.

    Attributes
    ----------
    f : dict
        ``A, B2, C2`` and the channel blocks (scaled).
    channels : tuple of (w indices, z indices)
        Into the scaled ``B1`` columns and ``C1`` rows.
    factor : float
        ``gamma_scaled = factor * gamma`` (a power of two).
    du, dy : ndarray
        Control and measurement scalings (powers of two): ``K = diag(du) K_s diag(dy)``.
    """

    f: dict
    channels: tuple
    factor: float
    du: np.ndarray
    dy: np.ndarray


def _pow2(x: np.ndarray) -> np.ndarray:
    x = np.where(x > 0, x, 1.0)
    return 2.0 ** np.round(-np.log2(x))


def scaled_channels(pb: dict, channels: Sequence[tuple[Sequence[int], Sequence[int]]]
                    ) -> ScaledChannels:
    """Scale the plant blocks ``pb`` (``A .. D22`` of all channels' ``w`` and ``z``) once for
    every channel (module docstring); ``channels`` gives each channel's ``(w, z)`` indices."""
    e, a, b = dl.pow2_scaling(pb)
    t = 2.0 ** np.asarray(e, float)
    ga, gb = 2.0 ** a, 2.0 ** b
    F = {k: np.asarray(pb[k], float) for k in ("A", "B1", "B2", "C1", "C2", "D11", "D12",
                                               "D21")}
    A = F["A"] * t[None, :] / t[:, None] if t.size else F["A"]
    B1, B2 = F["B1"] / t[:, None] * ga, F["B2"] / t[:, None]
    C1, C2 = F["C1"] * t[None, :] * gb, F["C2"] * t[None, :]
    D11, D12, D21 = F["D11"] * (ga * gb), F["D12"] * gb, F["D21"] * ga
    du = _pow2(np.linalg.norm(np.vstack([B2, D12]), axis=0))
    dy = _pow2(np.linalg.norm(np.hstack([C2, D21]), axis=1))
    B2, D12 = B2 * du[None, :], D12 * du[None, :]
    C2, D21 = C2 * dy[:, None], D21 * dy[:, None]
    f = {"A": A, "B1": B1, "B2": B2, "C1": C1, "C2": C2, "D11": D11, "D12": D12, "D21": D21}
    chans = tuple((tuple(int(i) for i in w), tuple(int(i) for i in z)) for w, z in channels)
    return ScaledChannels(f, chans, ga * gb, du, dy)


_VARIABLES = ("X", "Y", "Ah", "Bh", "Ch", "Dh")


def _variables(n: int, nu: int, ny: int) -> dict:
    return {"X": cp.Variable((n, n), symmetric=True), "Y": cp.Variable((n, n), symmetric=True),
            "Ah": cp.Variable((n, n)), "Bh": cp.Variable((n, ny)),
            "Ch": cp.Variable((nu, n)), "Dh": cp.Variable((nu, ny))}


def _channel_lmi(f: dict, v: dict, w: Sequence[int], z: Sequence[int], g):
    """The bounded-real LMI of channel ``(w, z)`` in linearizing variables (``D22 = 0``)."""
    A, B2, C2 = f["A"], f["B2"], f["C2"]
    B1, C1 = f["B1"][:, list(w)], f["C1"][list(z)]
    D11, D12, D21 = f["D11"][np.ix_(z, w)], f["D12"][list(z)], f["D21"][:, list(w)]
    M = linearized_brl(A, B1, B2, C1, C2, D11, D12, D21, *(v[k] for k in _VARIABLES), g)
    return M << -MULTI_MARGIN * np.eye(M.shape[0])


def _solve(sc: ScaledChannels, g, solver: str, time_limit: float | None,
           kappa: float = 1.0):
    """Solve at the scaled level ``g`` (minimize ``tr X + tr Y`` with
    ``[Y, kappa I; kappa I, X] > 0``) or, ``g`` None, minimize the level (``kappa`` 1).
    Returns ``(values or None, level or None, status)``."""
    f = sc.f
    n, nu, ny = f["A"].shape[0], f["B2"].shape[1], f["C2"].shape[0]
    v = _variables(n, nu, ny)
    free = g is None
    lev = cp.Variable() if free else g
    cons = [_channel_lmi(f, v, w, z, lev) for w, z in sc.channels]
    P = cp.bmat([[v["Y"], kappa * np.eye(n)], [kappa * np.eye(n), v["X"]]])
    cons.append(0.5 * (P + P.T) >> MULTI_MARGIN * np.eye(2 * n))
    obj = lev if free else cp.trace(v["X"]) + cp.trace(v["Y"])
    out = solve_detailed(cp.Problem(cp.Minimize(obj), cons), solver, time_limit=time_limit)
    if out.status not in _OK or v["X"].value is None:
        return None, None, out.status.value
    vals = {k: np.asarray(x.value, float) for k, x in v.items()}
    return vals, (float(lev.value) if free else float(g)), out.status.value


def min_level(sc: ScaledChannels, *, solver: str = "CLARABEL",
              time_limit: float | None = None) -> tuple[float | None, str]:
    """The float minimum of the common level (original units; not proven) and the status."""
    _, g, status = _solve(sc, None, solver, time_limit)
    return (None if g is None else g / sc.factor), status


def _theta(sc: ScaledChannels, vals: dict) -> tuple[np.ndarray | None, str]:
    """Controller matrices ``[DK, CK; BK, AK]`` of the scaled plant from the LMI variables,
    with balanced factors ``N M^T = I - X Y``."""
    f = sc.f
    A, B2, C2 = f["A"], f["B2"], f["C2"]
    X, Y, Ah, Bh, Ch, Dh = (vals[k] for k in ("X", "Y", "Ah", "Bh", "Ch", "Dh"))
    n = A.shape[0]
    U, s, Vt = np.linalg.svd(np.eye(n) - X @ Y)
    if not s.size or s[-1] <= 0 or not np.all(np.isfinite(s)):
        return None, "I - X Y is singular"
    N, M = U * np.sqrt(s)[None, :], Vt.T * np.sqrt(s)[None, :]
    DK = Dh
    try:
        CK = np.linalg.solve(M, (Ch - DK @ C2 @ Y).T).T
        BK = np.linalg.solve(N, Bh - X @ B2 @ DK)
        rhs = Ah - N @ BK @ C2 @ Y - X @ B2 @ CK @ M.T - X @ (A + B2 @ DK @ C2) @ Y
        AK = np.linalg.solve(M, np.linalg.solve(N, rhs).T).T
    except np.linalg.LinAlgError:
        return None, "I - X Y is singular"
    theta = np.block([[DK, CK], [BK, AK]])
    if not np.all(np.isfinite(theta)):
        return None, "controller matrices are not finite"
    return theta, "ok"


def controller_from_theta(theta: np.ndarray, sc: ScaledChannels, pb: dict) -> System:
    """The controller of the original plant: scaling undone, then the loop shift for
    ``D22 != 0`` (:func:`.controller.loop_shifted_controller`)."""
    nu, ny = sc.du.size, sc.dy.size
    t = np.array(theta, dtype=float)
    t[:nu, :ny] = sc.du[:, None] * t[:nu, :ny] * sc.dy[None, :]
    t[:nu, ny:] = sc.du[:, None] * t[:nu, ny:]
    t[nu:, :ny] = t[nu:, :ny] * sc.dy[None, :]
    return loop_shifted_controller(t, pb, nu, ny, name="full-order common-Lyapunov")


def controller_at(sc: ScaledChannels, pb: dict, level: float, *, solver: str = "CLARABEL",
                  time_limit: float | None = None, kappa: float = 1.0
                  ) -> tuple[System | None, float | None, str]:
    """A controller from the LMIs at ``level`` (original units): ``(controller, gain, why)``,
    ``controller`` None when the LMIs or the reconstruction failed (``why`` says so).

    ``kappa >= 1`` asks ``X >= kappa^2 Y^{-1}``, which keeps the singular values of
    ``I - X Y`` at or above ``kappa^2 - 1`` relative to ``X Y``: a better-conditioned
    reconstruction and smaller controller gains (COMPleib AC15 with its ``w`` split in two:
    largest gain 1.0e10 with ``kappa = 1``, 1.5e5 with 1.1), at the price of a little
    feasibility near the minimum level.
    """
    if not (math.isfinite(level) and level > 0):
        return None, None, f"level {level!r} is not a positive number"
    if not kappa >= 1:
        raise OptionError(f"controller_at: expected kappa >= 1, found {kappa!r}")
    vals, _, status = _solve(sc, float(level) * sc.factor, solver, time_limit, kappa)
    if vals is None:
        return None, None, f"common-Lyapunov LMIs at {level:.6g}: {status}"
    theta, why = _theta(sc, vals)
    if theta is None:
        return None, None, why
    gain = float(np.max(np.abs(theta))) if theta.size else 0.0
    return controller_from_theta(theta, sc, pb), gain, "ok"

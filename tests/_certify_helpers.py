"""Shared helpers of the certification, verifier, norm and KYP tests (not a test module)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize_scalar

from lmi_codesign.plants import Plant
from lmi_codesign.systems import System


def lqg_controller(plant: Plant, eps: float = 1e-3) -> System:
    """Observer-based (LQG) controller: ``u = -F x_hat``, Kalman-type observer gain ``L``.

    Closed-loop poles are ``eig(A - B2 F)`` and ``eig(A - L C2)`` (separation principle), both
    stable when the Riccati equations have stabilizing solutions; ``eps`` regularizes the
    weights (COMPleib has ``D21 = 0`` in places). Assumes ``D22 = 0``.
    """
    A, B1, B2, C1, C2, D21 = plant.A, plant.B1, plant.B2, plant.C1, plant.C2, plant.D21
    n, ny = A.shape[0], C2.shape[0]
    X = sla.solve_continuous_are(A, B2, C1.T @ C1 + eps * np.eye(n), np.eye(B2.shape[1]))
    F = B2.T @ X
    V = D21 @ D21.T + eps * np.eye(ny)
    Y = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T + eps * np.eye(n), V)
    L = Y @ C2.T @ np.linalg.inv(V)
    return System(A - B2 @ F - L @ C2, L, -F, np.zeros((B2.shape[1], ny)), plant.y, plant.u,
                  name="K_lqg")


def first_order(k: float, a: float) -> System:
    """``G(s) = k / (s + a)``, ``a > 0``: ``||G||_inf = |k| / a`` at ``w = 0``."""
    return System([[-a]], [[1.0]], [[k]], [[0.0]], name="first_order")


def second_order(wn: float, zeta: float) -> System:
    """``G(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2)``.

    For ``zeta < 1/sqrt(2)`` the peak is ``1 / (2 zeta sqrt(1 - zeta^2))`` at
    ``w = wn sqrt(1 - 2 zeta^2)`` (any control textbook, e.g. Ogata, "Modern Control
    Engineering", section 7-2); otherwise 1 at ``w = 0``.
    """
    return System([[0.0, 1.0], [-wn * wn, -2 * zeta * wn]], [[0.0], [wn * wn]], [[1.0, 0.0]],
                  [[0.0]], name="second_order")


def second_order_peak(zeta: float) -> float:
    return 1.0 / (2 * zeta * np.sqrt(1 - zeta * zeta)) if zeta < 1 / np.sqrt(2) else 1.0


def sweep_norm(sys: System, n: int = 2000) -> float:
    """Independent lower estimate of ``||G||_inf``: a dense log sweep around the poles refined
    by a bounded scalar maximization at the best grid points (every value is an attained
    ``sigma_max``, so the result never exceeds the true norm -- up to the floating-point error
    of evaluating ``G(j w)``, about 1e-10 relative near a pole with damping 1e-6)."""
    return sweep_peak(sys, n)[0]


def sweep_peak(sys: System, n: int = 2000) -> tuple[float, float]:
    """:func:`sweep_norm` with the frequency where it was attained (``inf`` for ``D``)."""
    poles = sys.poles()
    mags = np.abs(poles[np.abs(poles) > 0]) if poles.size else np.array([1.0])
    lo = np.log10(max(mags.min() if mags.size else 1.0, 1e-300)) - 3
    hi = np.log10(mags.max() if mags.size else 1.0) + 3
    grid = np.concatenate([[0.0], np.logspace(lo, hi, n), np.abs(poles.imag)])
    grid = np.unique(grid)

    def smax(w):
        return float(np.linalg.norm(sys.evaluate(1j * w), 2))

    vals = np.array([smax(w) for w in grid])
    k = int(np.argmax(vals))
    best = (float(vals[k]), float(grid[k]))
    d_norm = float(np.linalg.norm(sys.D, 2)) if sys.D.size else 0.0
    if d_norm > best[0]:
        best = (d_norm, np.inf)
    for k in np.argsort(vals)[-5:]:
        a = grid[max(k - 1, 0)]
        b = grid[min(k + 1, grid.size - 1)]
        if b > a:
            r = minimize_scalar(lambda w: -smax(w), bounds=(a, b), method="bounded",
                                options={"xatol": 1e-14 * max(b, 1e-300)})
            if -float(r.fun) > best[0]:
                best = (-float(r.fun), float(r.x))
    return best


def ab13dd(sys: System) -> float | None:
    """SLICOT AB13DD through slycot (optional independent reference; None if missing)."""
    try:
        import slycot
    except ImportError:
        return None
    n, m, p = sys.n_states, sys.n_inputs, sys.n_outputs
    out = slycot.ab13dd("C", "I", "N", "D", n, m, p, sys.A, np.eye(n), sys.B, sys.C, sys.D)
    return float(out[0])


def exact_gain_squared(sys: System, omega: float, v: np.ndarray):
    """``||G(j omega) v||^2 / ||v||^2`` exactly, in Python ``Fraction`` arithmetic.

    Independent of python-flint: the real ``2n x 2n`` system ``[[-A, -w I], [w I, -A]]
    [x_r; x_i] = [Re Bv; Im Bv]`` is solved by Gaussian elimination over the rationals (the
    float data, ``omega`` and ``v`` taken as exact). ``omega = inf`` means ``G = D``.
    """
    from fractions import Fraction as F

    n, m = sys.n_states, sys.n_inputs
    vr = [F(float(x.real)) for x in v]
    vi = [F(float(x.imag)) for x in v]
    A = [[F(float(x)) for x in row] for row in sys.A]
    B = [[F(float(x)) for x in row] for row in sys.B]
    C = [[F(float(x)) for x in row] for row in sys.C]
    D = [[F(float(x)) for x in row] for row in sys.D]
    p = len(C) if n else len(D)
    out_r = [sum(D[i][j] * vr[j] for j in range(m)) for i in range(p)]
    out_i = [sum(D[i][j] * vi[j] for j in range(m)) for i in range(p)]
    if np.isfinite(omega) and n:
        w = F(float(omega))
        N = 2 * n
        M = [[F(0)] * (N + 1) for _ in range(N)]
        for i in range(n):
            for j in range(n):
                M[i][j] = -A[i][j]
                M[n + i][n + j] = -A[i][j]
            M[i][n + i] = -w
            M[n + i][i] = w
            M[i][N] = sum(B[i][j] * vr[j] for j in range(m))
            M[n + i][N] = sum(B[i][j] * vi[j] for j in range(m))
        for col in range(N):
            piv = next(r for r in range(col, N) if M[r][col] != 0)
            M[col], M[piv] = M[piv], M[col]
            for r in range(N):
                if r != col and M[r][col] != 0:
                    f = M[r][col] / M[col][col]
                    M[r] = [a - f * b for a, b in zip(M[r], M[col])]
        x = [M[i][N] / M[i][i] for i in range(N)]
        for i in range(p):
            out_r[i] += sum(C[i][k] * x[k] for k in range(n))
            out_i[i] += sum(C[i][k] * x[n + k] for k in range(n))
    num = sum(a * a + b * b for a, b in zip(out_r, out_i))
    den = sum(a * a + b * b for a, b in zip(vr, vi))
    return num / den

"""A warm-started H-infinity norm for the optimizer's inner loop.

The level-set algorithm of :func:`lmi_codesign.norms.hinf_norm` (Bruinsma & Steinbuch,
Systems & Control Letters 14(4), 1990), arranged for many calls on slowly changing closed
loops so that a call costs about one Hamiltonian eigenvalue problem:

1. **one eigendecomposition** ``A = V diag(lambda) V^-1`` of the (balanced) state matrix gives
   the stability test and, when ``V`` is well conditioned (``cond_1(V) <= COND_MAX``), the
   modal form ``G(j w) = C_m diag(1 / (j w - lambda)) B_m + D``: a response costs
   ``O(n m p)`` instead of a complex solve, and so do its frequency derivatives
   ``G' = C_m diag(-j r^2) B_m``, ``G'' = C_m diag(-2 r^3) B_m`` (``r = 1/(j w - lambda)``).
   With an ill-conditioned (nearly defective) ``V`` the responses come from solves with the
   shifted state matrix instead (:class:`ResponseEvaluator`);
2. **candidates**: the peak frequencies of the previous iterate (``warm``), the lightly damped
   poles' frequencies, DC and infinity; the best one is **polished** by a safeguarded Newton
   iteration on ``d sigma / d w = 0`` with the exact first and second derivatives of the
   largest singular value (second-order perturbation of the Gram eigenvalue
   ``sigma^2``, :func:`sigma_derivatives`), which converges in a few steps where a derivative
   free search needs tens of evaluations;
3. **the Hamiltonian test** at ``(1 + 2 rtol)`` times the best value: no imaginary eigenvalue
   ends the call (the usual case with a good warm start: one ``2n x 2n`` eigenvalue problem);
   otherwise the crossings' midpoints (the Bruinsma-Steinbuch step) raise the lower bound,
   the new best point is polished and the test repeats.

The value is a floating-point estimate: an evaluated singular value (in the modal form, whose
relative rounding is about ``COND_MAX * eps``, or by solves), so it is never above the true norm
by more than rounding;
``benchmarks/bench_norm_speed.py`` compares it with :func:`lmi_codesign.norms.hinf_norm` and
SLICOT AB13DD, the tests with the reference norm and dense sweeps. The evaluator is kept on the
result so that the peak search of the optimizer (:meth:`~.problem.TuningProblem.evaluate`)
reuses the eigendecomposition.

Why a second copy of the level-set loop (on purpose): :func:`lmi_codesign.norms.hinf_norm`
stays the one reference norm (no state between calls; the certifier's seed and the tests'
yardstick), while the optimizer's inner loop evaluates many closed loops that change little
from one call to the next, and this copy keeps the eigendecomposition, warm-starts at the
previous peaks and polishes them by Newton steps. The measured cost of both against SLICOT
AB13DD is in ``docs/theory.rst`` (section "The H-infinity norm (Bruinsma-Steinbuch)": this
norm takes 0.8-1.6 times AB13DD's time at ``n = 30``, the reference 3-75 times).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from scipy.linalg import lapack

from ..norms import hamiltonian_matrix
from ._lu import lu_factor, lu_solve
from .tolerances import MARGINAL_RTOL
from ..tolerances import (D_MARGIN, IMAG_AXIS_FLOOR, IMAG_AXIS_RTOL, LEVEL_SCALE_HI,
                          LEVEL_SCALE_LO, NO_POLE_GRID_HI, NO_POLE_GRID_LO, TINY)
from .tolerances import (HINF_RTOL, LOCAL_GRID_FLOOR, POLISH_GAIN_TOL, POLISH_XTOL, SIGMA_GAP)

__all__ = ["FastNorm", "hinf_fast", "ResponseEvaluator", "make_evaluator", "sigma_derivatives",
           "COND_MAX"]

#: Largest 1-norm condition number of the eigenvector basis for which responses are evaluated
#: in modal form (relative rounding of a response about ``COND_MAX * eps``).
COND_MAX = 1e6


@dataclass(frozen=True, eq=False)
class FastNorm:
    """Value, peak frequency, singular vectors and stability of :func:`hinf_fast`.

    ``evaluator`` (None when unstable or static) evaluates the responses of the balanced
    realization; ``hamiltonians`` counts the Hamiltonian eigenvalue problems solved.
    """

    value: float
    peak_frequency: float
    u: np.ndarray
    v: np.ndarray
    stable: bool
    spectral_abscissa: float
    iterations: int
    hamiltonians: int = 0
    evaluator: "ResponseEvaluator | None" = field(default=None, repr=False)


def sigma_derivatives(G: np.ndarray, G1: np.ndarray, G2: np.ndarray
                      ) -> tuple[float, float, float, np.ndarray, np.ndarray]:
    """``(sigma, sigma', sigma'', u, v)`` of the largest singular value of ``G(t)``.

    ``G1``, ``G2`` are the first and second derivatives of ``G`` (``p x m``). From the
    eigenvalue ``lambda = sigma^2`` of ``G^H G`` (simple), with ``E = U^H G' V`` in the full
    singular bases: ``sigma' = Re E_11`` and

    .. math::  \\sigma'' = \\mathrm{Re}(u^H G'' v) + \\frac{(\\mathrm{Im} E_{11})^2}{\\sigma}
               + \\sum_{k \\ge 2} \\frac{\\sigma (|E_{k1}|^2 + |E_{1k}|^2)
               + 2 \\sigma_k \\mathrm{Re}(E_{k1} E_{1k})}{\\sigma^2 - \\sigma_k^2}

    (``sigma_k = 0`` beyond the rank, a missing ``E_{k1}`` or ``E_{1k}`` counts as 0): the
    second-order perturbation of a simple eigenvalue of a Hermitian matrix, carried to
    ``sigma = sqrt(lambda)``. The three matrices are first divided by ``max |G_ij|`` (the
    derivatives are homogeneous of degree one in ``(G, G', G'')``), so that a tiny or a huge
    response neither underflows nor overflows in ``sigma^3``.

    Degenerate points get a well-defined element of the subdifferential instead of a division
    by a gap: where ``sigma_1`` is (numerically) repeated, ``sigma'`` along the computed top
    pair and ``sigma'' = -inf`` (no second derivative); at ``G = 0`` (``sigma`` is a minimum
    there) ``sigma = sigma' = sigma'' = 0`` with unit vectors; with non-finite entries in
    ``G``, ``sigma = nan`` and zero derivatives (callers treat it as a failed evaluation), and
    non-finite derivatives of a finite ``G`` give ``sigma' = sigma'' = 0``.
    """
    p, m = G.shape
    if not np.isfinite(G).all():
        return math.nan, 0.0, 0.0, _unit(p), _unit(m)
    scale = float(np.abs(G).max()) if G.size else 0.0
    if not scale > 0.0:
        return 0.0, 0.0, 0.0, _unit(p), _unit(m)
    s1, d1, d2, u, v = _sigma_derivatives_scaled(G / scale, G1 / scale, G2 / scale)
    if not (math.isfinite(d1) and (math.isfinite(d2) or d2 == -math.inf)):
        d1, d2 = 0.0, 0.0
    return s1 * scale, d1 * scale, d2 * scale, u, v


def _unit(k: int) -> np.ndarray:
    """The unit vector ``(1, ..., 1) / sqrt(k)`` (a singular vector where any vector is one)."""
    return np.ones(k, complex) / math.sqrt(max(k, 1))


def _sigma_derivatives_scaled(G: np.ndarray, G1: np.ndarray, G2: np.ndarray
                              ) -> tuple[float, float, float, np.ndarray, np.ndarray]:
    """:func:`sigma_derivatives` of a finite ``G`` with ``max |G_ij| = 1``."""
    if G.shape[0] == 1 or G.shape[1] == 1:
        # a row or a column: sigma = ||g||, sigma' = Re(g^H g')/sigma,
        # sigma'' = (||g'||^2 + Re(g^H g''))/sigma - sigma'^2/sigma
        g, g1, g2 = G.reshape(-1), G1.reshape(-1), G2.reshape(-1)
        s1 = float(np.sqrt(np.sum(g.real ** 2 + g.imag ** 2)))
        d1 = float(np.vdot(g, g1).real) / s1
        d2 = (float(np.vdot(g1, g1).real) + float(np.vdot(g, g2).real)) / s1 - d1 * d1 / s1
        if G.shape[0] == 1:
            u, v = np.ones(1, complex), g.conj() / s1
        else:
            u, v = g / s1, np.ones(1, complex)
        return s1, d1, d2, u, v
    p, m = G.shape
    if m > p:          # work with the smaller Gram matrix: sigma(G) = sigma(G^H)
        s1, d1, d2, u, v = _sigma_derivatives_scaled(G.conj().T, G1.conj().T, G2.conj().T)
        return s1, d1, d2, v, u
    # lambda = sigma^2, the largest eigenvalue of M = G^H G (m x m); with its eigenvectors w_k:
    # lambda' = 2 Re(Gv^H G'v), lambda'' = v^H M'' v + 2 sum_k |w_k^H M' v|^2 / (lambda - l_k)
    # (max |G_ij| = 1, so lambda >= 1 and no division below is by a tiny number)
    Gh = G.conj().T
    lam, W = np.linalg.eigh(Gh @ G)
    l1 = float(lam[-1])
    v = W[:, -1]
    s1 = float(np.sqrt(l1))
    Gv, G1v = G @ v, G1 @ v
    lp = 2.0 * float(np.vdot(Gv, G1v).real)
    lpp = 2.0 * float(np.vdot(Gv, G2 @ v).real) + 2.0 * float(np.vdot(G1v, G1v).real)
    den = l1 - lam[:-1]
    if den.size:
        if (den <= SIGMA_GAP * l1).any():
            return s1, lp / (2.0 * s1), -math.inf, Gv / s1, v
        c = W[:, :-1].conj().T @ (G1.conj().T @ Gv + Gh @ G1v)
        lpp += 2.0 * float(np.sum((c.real ** 2 + c.imag ** 2) / den))
    d1 = lp / (2.0 * s1)
    d2 = lpp / (2.0 * s1) - lp * lp / (4.0 * s1 ** 3)
    return s1, d1, d2, Gv / s1, v


class ResponseEvaluator:
    """Frequency responses of a stable ``(A, B, C, D)`` and their frequency derivatives.

    Modal form when the eigenvector basis is well conditioned, else solves with
    ``j w I - A`` (see the module docstring). ``lam`` are the eigenvalues of ``A``.
    """

    def __init__(self, A, B, C, D, lam: np.ndarray, V: np.ndarray | None) -> None:
        self.A, self.B, self.C, self.D = A, B, C, D
        self.n = A.shape[0]
        self.lam = lam
        self.modal = False
        self._bbt = self._ctc = None
        if V is not None and self.n:
            try:
                Vinv = np.linalg.inv(V)
            except np.linalg.LinAlgError:
                Vinv = None
            if Vinv is not None:
                cond = np.abs(V).sum(axis=0).max() * np.abs(Vinv).sum(axis=0).max()
                if np.isfinite(cond) and cond <= COND_MAX:
                    self.modal = True
                    self.Bm = Vinv @ B
                    self.Cm = C @ V

    # ---------------------------------------------------------------- responses
    def responses(self, ws: np.ndarray) -> np.ndarray:
        """``G(j w)`` for every ``w`` (shape ``(N, p, m)``; ``w = inf`` gives ``D``)."""
        ws = np.asarray(ws, float).reshape(-1)
        out = np.empty((ws.size,) + self.D.shape, complex)
        out[:] = self.D
        fin = np.isfinite(ws)
        if self.n == 0 or not fin.any():
            return out
        w = ws[fin]
        if self.modal:
            R = 1.0 / (1j * w[:, None] - self.lam[None, :])
            out[fin] += (self.Cm[None, :, :] * R[:, None, :]) @ self.Bm
        else:
            M = (1j * w)[:, None, None] * np.eye(self.n)[None] - self.A[None]
            X = np.linalg.solve(M, np.broadcast_to(self.B.astype(complex),
                                                   (w.size,) + self.B.shape))
            out[fin] += self.C[None] @ X
        return out

    def smax(self, ws: np.ndarray) -> np.ndarray:
        """Largest singular value of ``G(j w)`` for every ``w`` (via the smaller Gram
        matrix: a closed form for 1 and 2 columns or rows)."""
        G = self.responses(ws)
        return _smax_stack(G)

    def derivatives(self, w: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``G, dG/dw, d^2G/dw^2`` at the finite frequency ``w``."""
        if self.modal:
            r = 1.0 / (1j * w - self.lam)
            G = (self.Cm * r) @ self.Bm + self.D
            G1 = (self.Cm * (-1j * r * r)) @ self.Bm
            G2 = (self.Cm * (-2.0 * r * r * r)) @ self.Bm
            return G, G1, G2
        lu = lu_factor(1j * w * np.eye(self.n) - self.A)
        X1 = lu_solve(lu, self.B.astype(complex))
        X2 = lu_solve(lu, X1)
        X3 = lu_solve(lu, X2)
        return self.C @ X1 + self.D, -1j * (self.C @ X2), -2.0 * (self.C @ X3)

    def direct(self, w: float) -> np.ndarray:
        """``G(j w)`` by a direct solve (an honest evaluation whatever the basis)."""
        if self.n == 0 or not np.isfinite(w):
            return self.D.astype(complex)
        X = np.linalg.solve(1j * w * np.eye(self.n) - self.A, self.B.astype(complex))
        return self.C @ X + self.D

    # ---------------------------------------------------------------- peaks
    def polish(self, w0: float, s0: float, xtol: float = POLISH_XTOL, max_iter: int = 25,
               vectors: bool = False):
        """Local maximization of ``sigma_max(G(j w))`` from ``w0 > 0`` (value ``s0``).

        Newton steps on ``sigma' = 0`` with the exact ``sigma''`` (:func:`sigma_derivatives`),
        uphill steps of 1 % where the model is not concave; a step is accepted only if
        ``sigma`` does not decrease (halved otherwise), and the iteration stops when the step
        or the model's predicted gain is at rounding level. One evaluation of ``G, G', G''``
        per trial point. Returns the best point evaluated, ``(w, sigma)``, and with ``vectors``
        its singular vectors ``(w, sigma, u, v)`` (None when no point was evaluated).
        """
        if not (np.isfinite(w0) and w0 > 0) or self.n == 0:
            return (w0, s0, None, None) if vectors else (w0, s0)
        w = float(w0)
        s, d1, d2, u, v = sigma_derivatives(*self.derivatives(w))
        if not s >= s0:     # rounding (or a failed evaluation): the caller's value to beat
            s, u, v, d1 = float(s0), None, None, (d1 if math.isfinite(s) else 0.0)
        for _ in range(max_iter):
            if d1 == 0.0:
                break
            if d2 < 0 and math.isfinite(d2):
                step = -d1 / d2
                if 0.5 * d1 * step <= POLISH_GAIN_TOL * s:
                    break
            else:
                step = np.sign(d1) * 1e-2 * w
            step = min(max(float(step), -0.5 * w), 0.5 * w)
            for _ in range(30):
                if abs(step) <= xtol * w:
                    return (w, s, u, v) if vectors else (w, s)
                st, e1, e2, ut, vt = sigma_derivatives(*self.derivatives(w + step))
                if st >= s:
                    w, s, d1, d2, u, v = w + step, st, e1, e2, ut, vt
                    break
                step *= 0.5
            else:
                break
        return (w, s, u, v) if vectors else (w, s)

    def local_peaks(self, edges: Sequence[float], level: float, grid: int = 32
                    ) -> list[tuple[float, float]]:
        """Local maxima of ``sigma_max`` above ``level`` on the intervals between ``edges``.

        Each interval is sampled on a logarithmic grid (``0`` included for the first one; all
        intervals in one batch) and every interior local maximum of the samples above
        ``level`` is polished (:meth:`polish`); a sample at ``0`` is a stationary point by
        symmetry and kept as it is. A maximum at an interval's end is skipped: the edge is
        then a spurious crossing (candidates are accepted generously) and the peak lies in
        the neighbouring interval.
        """
        grids = []
        for lo, hi in zip(edges[:-1], edges[1:]):
            if not hi > lo:
                continue
            grids.append(np.geomspace(lo, hi, grid) if lo > 0 else np.concatenate(
                [[0.0], np.geomspace(hi * LOCAL_GRID_FLOOR, hi, grid - 1)]))
        if not grids:
            return []
        s_all = self.smax(np.concatenate(grids))
        out: list[tuple[float, float]] = []
        for k, ws in enumerate(grids):
            s = s_all[k * grid:(k + 1) * grid]
            if s.max() <= level:
                continue
            inner = (s[1:-1] > level) & (s[1:-1] >= s[:-2]) & (s[1:-1] >= s[2:])
            if ws[0] == 0.0 and s[0] > level and s[0] >= s[1]:
                out.append((0.0, float(s[0])))
            for i in np.flatnonzero(inner) + 1:
                out.append(self.polish(float(ws[i]), float(s[i])))
        return out

    def grid_peaks(self, level: float, points: int = 64) -> list[tuple[float, float]]:
        """Local maxima of ``sigma_max`` above ``level`` on a grid: DC, the lightly damped
        poles' frequencies and a logarithmic grid from a tenth of the slowest pole to ten times
        the fastest; interior maxima polished. A heuristic (no guarantee of completeness) for
        levels at or below ``sigma_max(D)``, where the Hamiltonian test does not apply."""
        if self.n == 0:
            return []
        mag = np.abs(self.lam)
        pos = mag[mag > 0]
        if pos.size:
            lo, hi = 0.1 * pos.min(), 10.0 * pos.max()
        else:
            lo, hi = NO_POLE_GRID_LO, NO_POLE_GRID_HI
        ws = np.unique(np.concatenate([[0.0], np.geomspace(lo, hi, points),
                                       _start_frequencies(self.lam)]))
        s = self.smax(ws)
        out: list[tuple[float, float]] = []
        if s[0] > level and s[0] >= s[1]:
            out.append((0.0, float(s[0])))
        inner = (s[1:-1] > level) & (s[1:-1] >= s[:-2]) & (s[1:-1] >= s[2:])
        for i in np.flatnonzero(inner) + 1:
            out.append(self.polish(float(ws[i]), float(s[i])))
        return out

    # ---------------------------------------------------------------- Hamiltonian
    def crossings(self, gamma: float, rel: float = IMAG_AXIS_RTOL) -> np.ndarray | None:
        """Frequencies ``w >= 0`` where a singular value of ``G(j w)`` crosses ``gamma``
        (imaginary eigenvalues of the Hamiltonian, ``gamma > sigma_max(D)``), accepted
        generously: a false candidate costs one evaluation, a missed one an underestimate
        (the rounding allowance of :func:`lmi_codesign.norms._imag_frequencies`). None when
        the Hamiltonian overflows (entries too large for doubles: no test is possible); a
        singular ``R`` or ``S`` (a level so small that ``gamma^2`` underflows) raises
        ``numpy.linalg.LinAlgError``."""
        A, B, C, D = self.A, self.B, self.C, self.D
        if not D.any() and LEVEL_SCALE_LO <= gamma <= LEVEL_SCALE_HI:
            if self._bbt is None:
                self._bbt, self._ctc = B @ B.T, C.T @ C
            n = self.n
            H = np.empty((2 * n, 2 * n))
            H[:n, :n] = A
            H[:n, n:] = self._bbt / gamma
            H[n:, :n] = self._ctc / -gamma
            H[n:, n:] = -A.T
        else:
            H = hamiltonian_matrix(A, B, C, D, gamma)
        if not np.isfinite(H).all():
            return None
        wr, wi, _, _, info = lapack.dgeev(H, compute_vl=0, compute_vr=0)
        ev = wr + 1j * wi if info == 0 else np.linalg.eigvals(H)
        if ev.size == 0:
            return np.zeros(0)
        aev = np.abs(ev)
        scale = max(1.0, float(aev.max()))
        hnorm = max(scale, float(np.abs(H).max()))
        rounding = 100.0 * np.sqrt(np.finfo(float).eps * hnorm * np.maximum(aev, TINY))
        mask = np.abs(ev.real) <= np.maximum(rel * np.maximum(aev, IMAG_AXIS_FLOOR * scale),
                                             rounding)
        w = np.abs(ev[mask].imag)
        return np.unique(np.round(w, 14)) if w.size else w


def _smax_stack(G: np.ndarray) -> np.ndarray:
    """Largest singular value of each matrix of the stack ``G`` (shape ``(N, p, m)``); where
    the Gram matrix overflows (entries beyond ~1e154), each matrix is first divided by its
    largest entry."""
    out = _smax_gram(G)
    bad = ~np.isfinite(out) & np.isfinite(G).all(axis=(1, 2))
    if bad.any():
        c = np.max(np.abs(G[bad]), axis=(1, 2))
        out[bad] = c * _smax_gram(G[bad] / c[:, None, None])
    return out


def _smax_gram(G: np.ndarray) -> np.ndarray:
    """:func:`_smax_stack` by the smaller Gram matrix."""
    N, p, m = G.shape
    if p == 0 or m == 0:
        return np.zeros(N)
    if p == 1 or m == 1:
        return np.sqrt(np.sum(G.real ** 2 + G.imag ** 2, axis=(1, 2)))
    Gh = np.conj(np.swapaxes(G, 1, 2))
    gram = Gh @ G if m <= p else G @ Gh
    if gram.shape[1] == 2:
        a, d, b = gram[:, 0, 0].real, gram[:, 1, 1].real, gram[:, 0, 1]
        half = 0.5 * (a - d)
        top = 0.5 * (a + d) + np.sqrt(half * half + b.real ** 2 + b.imag ** 2)
        return np.sqrt(np.maximum(top, 0.0))
    return np.sqrt(np.maximum(np.linalg.eigvalsh(gram)[:, -1], 0.0))


def _balance(A, B, C):
    """Diagonal similarity ``S^-1 A S`` (LAPACK ``dgebal``, scaling only), applied to B, C."""
    Ab, _, _, scale, info = lapack.dgebal(A, scale=1, permute=0)
    if info != 0:
        return A, B, C
    return Ab, B / scale[:, None], C * scale[None, :]


def _eig(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and (unit) right eigenvectors of a real matrix (LAPACK ``dgeev``)."""
    wr, wi, _, vr, info = lapack.dgeev(A, compute_vl=0, compute_vr=1)
    if info != 0:
        return np.linalg.eig(A)
    lam = wr + 1j * wi
    V = vr.astype(complex)
    idx = np.flatnonzero(wi > 0)
    if idx.size:
        re, im = vr[:, idx], vr[:, idx + 1]
        V[:, idx] = re + 1j * im
        V[:, idx + 1] = re - 1j * im
    return lam, V


def _start_frequencies(lam: np.ndarray, count: int = 12) -> np.ndarray:
    """DC and, for the ``count`` least damped poles, ``|Im lambda|`` and ``|lambda|``."""
    mag = np.abs(lam)
    pos = mag > 0
    damping = np.where(pos, np.abs(lam.real) / np.where(pos, mag, 1.0), 1.0)
    sel = np.argsort(damping, kind="stable")[:count]
    return np.concatenate([[0.0], np.abs(lam[sel].imag), mag[sel]])


def make_evaluator(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray
                   ) -> ResponseEvaluator:
    """A :class:`ResponseEvaluator` of the balanced realization of ``(A, B, C, D)``."""
    if A.shape[0] == 0:
        return ResponseEvaluator(A, B, C, D, np.zeros(0, complex), None)
    A, B, C = _balance(A, B, C)
    lam, V = _eig(A)
    return ResponseEvaluator(A, B, C, D, lam, V)


def hinf_fast(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, *,
              rtol: float = HINF_RTOL, warm: Sequence[float] = (), max_iter: int = 60,
              polish: bool = True) -> FastNorm:
    """H-infinity norm of ``(A, B, C, D)`` with warm-start frequencies ``warm`` (module
    docstring); ``polish`` refines the peak frequency by the Newton iteration (accurate peak
    frequencies for the gradients; without it the value is still within ``~2 rtol``).

    Never NaN: non-finite data, and responses or a Hamiltonian that overflow, give the value
    ``inf`` (a failed evaluation, which a line search rejects); a level so small that its
    square underflows ends the level-set loop at the evaluated best value."""
    out = _hinf_fast(A, B, C, D, rtol, warm, max_iter, polish)
    if math.isnan(out.value):
        empty = np.zeros(0, complex)
        return FastNorm(np.inf, np.nan, empty, empty, out.stable, out.spectral_abscissa,
                        out.iterations, out.hamiltonians, out.evaluator)
    return out


def _hinf_fast(A, B, C, D, rtol, warm, max_iter, polish) -> FastNorm:
    """The level-set loop of :func:`hinf_fast`."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    empty = np.zeros(0, complex)
    if not all(np.isfinite(X).all() for X in (A, B, C, D)):
        # a NaN or an overflow from a solver or a line search: a failed evaluation
        return FastNorm(np.inf, np.nan, empty, empty, False, np.nan, 0)
    if n:
        A, B, C = _balance(A, B, C)
        lam, V = _eig(A)
        alpha = float(lam.real.max())
        if not alpha < -MARGINAL_RTOL * max(1.0, float(np.abs(lam).max())):
            # unstable, or a pole within round-off of the axis: its low-frequency peak
            # (~ |c b| / |alpha|) is below what the level sets resolve, so the value
            # computed there is not the norm (ROC8: a double pole at -6e-17 evaluated at
            # 3.39 where the certified norm is in [4.91, 7.48]); such a point is refused
            return FastNorm(np.inf, np.nan, empty, empty, False, alpha, 0)
    else:
        lam, V, alpha = np.zeros(0, complex), None, -np.inf
    if m == 0 or p == 0:
        return FastNorm(0.0, 0.0, np.zeros(p, complex), np.zeros(m, complex), True, alpha, 0)
    ev = ResponseEvaluator(A, B, C, D, lam, V)
    cands = np.concatenate([[np.inf], [float(w) for w in warm if np.isfinite(w) and w >= 0],
                            _start_frequencies(lam) if n else []])
    cands = np.unique(cands)                     # sorted: cands[-1] = inf
    vals = ev.smax(cands)
    dnorm = float(vals[-1])                      # sigma_max(D)
    k = int(np.argmax(vals))
    best, best_w = float(vals[k]), float(cands[k])
    uv = None
    if polish and n:
        best_w, best, *uv = ev.polish(best_w, best, vectors=True)
    it = ham = 0
    while n and it < max_iter and best > TINY:
        it += 1
        ham += 1
        try:
            freqs = ev.crossings(max((1.0 + 2.0 * rtol) * best, (1.0 + D_MARGIN) * dnorm))
        except np.linalg.LinAlgError:
            break           # gamma^2 underflows: the evaluated best is the estimate
        if freqs is None:   # the Hamiltonian overflows: a failed evaluation
            return FastNorm(np.inf, np.nan, empty, empty, True, alpha, it, ham, ev)
        if freqs.size == 0:
            break
        trial = freqs
        if freqs.size > 1:
            trial = np.concatenate([freqs, 0.5 * (freqs[:-1] + freqs[1:]),
                                    np.sqrt(freqs[:-1] * freqs[1:])])
        if freqs.size % 2:
            # an odd count: sigma(0) is above the level, or a crossing was lost (a tiny
            # eigenvalue of a stiff Hamiltonian computed off the axis, as on ELMO loops with
            # a 1e-6 rad/s pole): the first interval is searched too, as in norms.hinf_norm
            trial = np.concatenate([trial, freqs[0] * np.logspace(-6.0, -0.25, 24)])
        tv = ev.smax(trial)
        k = int(np.argmax(tv))
        if tv[k] > best * (1 + rtol):
            best, best_w = float(tv[k]), float(trial[k])
            uv = None
            if polish:
                best_w, best, *uv = ev.polish(best_w, best, vectors=True)
        else:
            if tv[k] > best:
                best, best_w, uv = float(tv[k]), float(trial[k]), None
            break
    if uv and uv[0] is not None:
        # the polish's last point: its singular pair, evaluated in the modal form (rounding
        # ~ COND_MAX * eps relative) or by solves
        return FastNorm(float(best), best_w, uv[0], uv[1], True, alpha, it, ham, ev)
    G = ev.direct(best_w)
    U, s, Vh = np.linalg.svd(G)
    value = float(s[0])
    if not ev.modal:
        value = max(value, best)
    return FastNorm(value, best_w, U[:, 0], Vh[0].conj(), True, alpha, it, ham, ev)

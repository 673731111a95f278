"""H-infinity norm with peak frequency and singular vectors; frequency responses.

The norm follows the two-step algorithm of Bruinsma and Steinbuch (a refinement of Boyd and
Balakrishnan's level-set method):

* N. A. Bruinsma, M. Steinbuch, "A fast algorithm to compute the H-infinity-norm of a transfer
  function matrix", Systems & Control Letters 14(4), 287-293, 1990.
* S. Boyd, V. Balakrishnan, "A regularity result for the singular values of a transfer matrix
  and a quadratically convergent algorithm for computing its L-infinity norm", Systems & Control
  Letters 15(1), 1-7, 1990.

For a level ``gamma > sigma_max(D)``, ``sigma_max(G(j w)) = gamma`` exactly when ``j w`` is an
eigenvalue of the Hamiltonian matrix (with ``R = D'D - gamma^2 I``, ``S = D D' - gamma^2 I``)

.. math::

    H(\\gamma) = \\begin{bmatrix} A - B R^{-1} D^T C & -\\gamma B R^{-1} B^T \\\\
                 \\gamma C^T S^{-1} C & -A^T + C^T D R^{-1} B^T \\end{bmatrix}.

The iteration raises a lower bound ``gamma_lb`` (a singular value actually evaluated, so always a
true lower bound) until ``H((1 + 2 rtol) gamma_lb)`` has no imaginary eigenvalue. The state
space is balanced first (:func:`scipy.linalg.matrix_balance`), start frequencies include every
lightly damped pole, and the final peak is polished by a local maximization of
``sigma_max(G(j w))``. The floating-point value returned here is an *estimate*; only
:mod:`lmi_codesign.certify` proves bounds.

This is the *reference* level-set loop (the certifier's estimates and the tests use it). The
optimizer's ``lmi_codesign.synthesis._hinf.hinf_fast`` repeats the same loop on purpose,
warm-started and on the modal form, because it is called thousands of times per search; it is
tested against this one. Tolerances are in :mod:`lmi_codesign.tolerances`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize_scalar

from .errors import OptionError
from .systems import System
from .tolerances import (D_MARGIN, HINF_RTOL, IMAG_AXIS_FLOOR, IMAG_AXIS_RTOL, LEVEL_SCALE_HI,
                         LEVEL_SCALE_LO, POLISH_BRACKET, POLISH_BRACKET_AT_ZERO, POLISH_XATOL,
                         POLISH_XRTOL, TINY)

__all__ = ["HinfNorm", "hinf_norm", "sigma_max", "sigma", "hamiltonian_crossings",
           "hamiltonian_matrix"]


@dataclass(frozen=True, eq=False)
class HinfNorm:
    """Result of :func:`hinf_norm`.

    Attributes
    ----------
    value : float
        Estimated ``||G||_inf`` (``inf`` for an unstable system or a pole on the axis).
    peak_frequency : float
        A frequency (rad/s) where the peak is attained; ``inf`` when the peak is ``sigma_max(D)``
        at infinite frequency, ``nan`` when the system is unstable.
    u, v : numpy.ndarray
        Left and right singular vectors of ``G(j peak_frequency)`` for ``value``:
        ``G u``-style identity ``G(jw) v = value * u``. The derivative of ``sigma_max`` along a
        perturbation ``dG`` is ``Re(u^H dG v)``. Empty when unstable.
    stable : bool
        Floating-point stability test (spectral abscissa < 0). Not a proof.
    spectral_abscissa : float
        Largest real part of the poles.
    iterations : int
        Hamiltonian iterations used.
    converged : bool
        True when the last Hamiltonian at ``(1 + 2 rtol) value`` had no imaginary eigenvalue.
    rtol : float
        The relative tolerance asked for.
    """

    value: float
    peak_frequency: float
    u: np.ndarray
    v: np.ndarray
    stable: bool
    spectral_abscissa: float
    iterations: int
    converged: bool
    rtol: float


def _balanced(sys: System) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    A, B, C, D = sys.A, sys.B, sys.C, sys.D
    if sys.n_states == 0:
        return A, B, C, D
    _, (scale, _perm) = sla.matrix_balance(A, permute=False, separate=True)
    Ab = A * scale[None, :] / scale[:, None]
    Bb = B / scale[:, None]
    Cb = C * scale[None, :]
    return Ab, Bb, Cb, D


class _Evaluator:
    """Frequency-response evaluator on a Hessenberg form of the (balanced) realization."""

    def __init__(self, A, B, C, D):
        self.D = D
        self.n = A.shape[0]
        if self.n:
            H, Q = sla.hessenberg(A, calc_q=True)
            self.H = H
            self.QB = (Q.T @ B).astype(complex)
            self.CQ = C @ Q
            self.eye = np.eye(self.n)

    def G(self, w: float) -> np.ndarray:
        if self.n == 0 or not np.isfinite(w):
            return self.D.astype(complex)
        X = np.linalg.solve(1j * w * self.eye - self.H, self.QB)
        return self.CQ @ X + self.D

    def smax(self, w: float) -> float:
        return float(np.linalg.norm(self.G(w), 2))


def sigma_max(sys: System, omega: float) -> tuple[float, np.ndarray, np.ndarray]:
    """Largest singular value of ``G(j omega)`` with its left and right singular vectors."""
    G = sys.evaluate(1j * omega) if np.isfinite(omega) else sys.D.astype(complex)
    U, s, Vh = np.linalg.svd(G)
    if s.size == 0:
        return 0.0, np.zeros(G.shape[0], complex), np.zeros(G.shape[1], complex)
    return float(s[0]), U[:, 0], Vh[0].conj()


def sigma(sys: System, omega) -> np.ndarray:
    """All singular values of ``G(j w)`` for each ``w`` (shape ``(len(omega), min(p, m))``)."""
    resp = sys.freqresp(np.asarray(omega, dtype=float))
    return np.linalg.svd(resp, compute_uv=False)


def hamiltonian_matrix(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                       gamma: float) -> np.ndarray:
    """The Hamiltonian ``H(gamma)`` of the module docstring (``gamma > sigma_max(D)``).

    For a level outside ``[LEVEL_SCALE_LO, LEVEL_SCALE_HI]``
    (:mod:`lmi_codesign.tolerances`) it is formed for ``G / gamma`` at level 1
    (``B / sqrt(gamma)``, ``C / sqrt(gamma)``, ``D / gamma``: the same matrix in exact
    arithmetic), so that ``gamma^2`` neither underflows nor overflows.
    """
    if not LEVEL_SCALE_LO <= gamma <= LEVEL_SCALE_HI:
        r = np.sqrt(gamma)
        return _hamiltonian(A, B / r, C / r, D / gamma, 1.0)
    return _hamiltonian(A, B, C, D, gamma)


def _hamiltonian(A, B, C, D, gamma: float) -> np.ndarray:
    m, p = B.shape[1], C.shape[0]
    R = D.T @ D - gamma**2 * np.eye(m)
    S = D @ D.T - gamma**2 * np.eye(p)
    Rinv_DtC = np.linalg.solve(R, D.T @ C)
    Rinv_Bt = np.linalg.solve(R, B.T)
    top = np.hstack([A - B @ Rinv_DtC, -gamma * B @ Rinv_Bt])
    bot = np.hstack([gamma * C.T @ np.linalg.solve(S, C), -A.T + C.T @ D @ Rinv_Bt])
    return np.vstack([top, bot])


def _imag_frequencies(A, B, C, D, gamma: float, rel: float = IMAG_AXIS_RTOL) -> np.ndarray:
    H = hamiltonian_matrix(A, B, C, D, gamma)
    if not np.all(np.isfinite(H)):
        raise np.linalg.LinAlgError(f"the Hamiltonian at level {gamma:.6g} overflows")
    ev = np.linalg.eigvals(H)
    scale = max(1.0, float(np.max(np.abs(ev)))) if ev.size else 1.0
    hnorm = max(scale, float(np.max(np.abs(H)))) if H.size else 1.0
    # Eigenvalues on the imaginary axis are computed with an error of order
    # sqrt(eps * ||H|| * |lambda|) where two of them are about to meet (next to a peak), which
    # exceeds rel * |lambda| when H has large entries (a stiff closed loop, or a level just
    # above sigma_max(D) where R is nearly singular): accept that much too. A false candidate only
    # costs an evaluation of sigma_max (callers check every
    # candidate), while a missed one makes the norm an underestimate.
    rounding = 100.0 * np.sqrt(np.finfo(float).eps * hnorm * np.maximum(np.abs(ev), TINY))
    mask = np.abs(ev.real) <= np.maximum(rel * np.maximum(np.abs(ev), IMAG_AXIS_FLOOR * scale),
                                         rounding)
    w = np.abs(ev[mask].imag)
    return np.unique(np.round(w, 14)) if w.size else w


def hamiltonian_crossings(sys: System, gamma: float) -> np.ndarray:
    """Frequencies ``w >= 0`` where ``sigma(G(j w))`` crosses the level ``gamma``.

    Useful to locate every peak above a level (for example all active peaks within a tolerance
    of the norm). Requires ``gamma > sigma_max(D)``.
    """
    A, B, C, D = _balanced(sys)
    dn = np.linalg.norm(D, 2) if D.size else 0.0
    if gamma <= dn:
        raise OptionError(f"hamiltonian_crossings: expected gamma > sigma_max(D) = {dn}, found "
                          f"{gamma}")
    return _imag_frequencies(A, B, C, D, gamma)


def _start_frequencies(poles: np.ndarray, count: int = 12) -> list[float]:
    cands = [0.0]
    if poles.size:
        mag = np.abs(poles)
        with np.errstate(divide="ignore", invalid="ignore"):
            damping = np.where(mag > 0, np.abs(poles.real) / mag, 1.0)
        order = np.argsort(damping)
        for i in order[:count]:
            if poles[i].imag != 0:
                cands += [float(abs(poles[i].imag)), float(mag[i])]
            else:
                cands.append(float(mag[i]))
    return cands


def hinf_norm(sys: System, rtol: float = HINF_RTOL, max_iter: int = 100) -> HinfNorm:
    """H-infinity norm of a continuous-time system, with peak frequency and singular vectors.

    Parameters
    ----------
    sys : System
        The system (any number of states; static gains allowed).
    rtol : float
        Relative tolerance on the norm (default :data:`~lmi_codesign.tolerances.HINF_RTOL`).
    max_iter : int
        Cap on the Hamiltonian iterations.

    Returns
    -------
    HinfNorm
        For an unstable system (spectral abscissa >= 0): ``value = inf``, ``stable = False``.
    """
    if not rtol > 0:
        raise OptionError(f"hinf_norm: expected rtol > 0, found {rtol}")
    poles = sys.poles()
    alpha = float(np.max(poles.real)) if poles.size else -np.inf
    if alpha >= 0:
        return HinfNorm(np.inf, np.nan, np.zeros(0, complex), np.zeros(0, complex), False,
                        alpha, 0, False, rtol)
    A, B, C, D = _balanced(sys)
    ev = _Evaluator(A, B, C, D)
    if sys.n_inputs == 0 or sys.n_outputs == 0:
        return HinfNorm(0.0, 0.0, np.zeros(sys.n_outputs, complex),
                        np.zeros(sys.n_inputs, complex), True, alpha, 0, True, rtol)

    dnorm = float(np.linalg.norm(D, 2))
    best_w, best = np.inf, dnorm
    for w in _start_frequencies(poles):
        s = ev.smax(w)
        if s > best:
            best, best_w = s, w
    converged = sys.n_states == 0
    it = 0
    while not converged and it < max_iter:
        it += 1
        if best <= TINY:    # zero up to the last normal doubles: nothing to refine
            break
        # Just above sigma_max(D) the Hamiltonian is too ill-conditioned to show its imaginary
        # eigenvalues (R = D'D - gamma^2 I is nearly singular): test at least D_MARGIN above it.
        gamma = max((1.0 + 2.0 * rtol) * best, (1.0 + D_MARGIN) * dnorm)
        freqs = _imag_frequencies(A, B, C, D, gamma)
        if freqs.size == 0:
            converged = True
            break
        trial = list(freqs)
        if freqs.size > 1:
            trial += list(0.5 * (freqs[:-1] + freqs[1:]))
            trial += list(np.sqrt(freqs[:-1] * freqs[1:]))
        if freqs.size % 2:
            # an odd count: sigma(0) is above the level, or a crossing was lost (a tiny
            # eigenvalue of a stiff Hamiltonian computed off the axis: seen on ELMO loops with
            # a 1e-6 rad/s pole, where the crossing at 1e-4 rad/s was missed and the level-set
            # iteration stopped at 4.0 below a peak of 78.8): search the first interval too
            trial += list(freqs[0] * np.logspace(-6.0, -0.25, 24))
        improved = False
        for w in trial:
            s = ev.smax(w)
            if s > best:
                if s > best * (1 + rtol):
                    improved = True
                best, best_w = s, w
        if not improved:
            # Near-imaginary eigenvalues remain (they split off the axis only like
            # sqrt(gamma - peak) next to a peak), but no point of the level set's intervals
            # beats the level by rtol: the Bruinsma-Steinbuch stopping rule.
            converged = True
            break
    if np.isfinite(best_w):
        best, best_w = _polish(ev, best, best_w)
    G = ev.G(best_w) if np.isfinite(best_w) else D.astype(complex)
    # Singular vectors of the original (unbalanced) transfer matrix: balancing is a state
    # similarity, so G is the same matrix.
    U, s, Vh = np.linalg.svd(G)
    return HinfNorm(float(max(best, s[0])), float(best_w), U[:, 0], Vh[0].conj(), True, alpha, it,
                    converged, rtol)


def _polish(ev: _Evaluator, best: float, w0: float) -> tuple[float, float]:
    """Local maximization of sigma_max around w0 (only ever raises the lower bound)."""
    if not np.isfinite(w0):
        return best, w0
    # Brent's bounded search in linear w on a +-0.1 % bracket, to a frequency tolerance near
    # the spacing of doubles: a last polish of a peak the level set has already isolated. The
    # certifier's golden-section searches (certify.limits.search.golden_refine, certify.peaks)
    # differ on purpose: they scan wide brackets in log w with a fixed evaluation budget, since
    # each evaluation there is costlier and a bounded count matters more than the last digit.
    lo, hi = ((0.0, POLISH_BRACKET_AT_ZERO) if w0 == 0 else
              (w0 * (1 - POLISH_BRACKET), w0 * (1 + POLISH_BRACKET)))
    res = minimize_scalar(lambda w: -ev.smax(w), bounds=(lo, hi), method="bounded",
                          options={"xatol": max(POLISH_XATOL,
                                                POLISH_XRTOL * max(w0, POLISH_XRTOL))})
    if res.success and -res.fun > best:
        return float(-res.fun), float(res.x)
    return best, w0

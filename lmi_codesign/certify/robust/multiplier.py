"""Candidates for the D-G multiplier test of one piece (floating point; nothing here proves).

The inequality proven per piece is :func:`.robust.exact.multiplier_holds` (theorem in
:mod:`.robust.exact` and in the docs' robust page). This module finds its ingredients:

1. **the multiplier** ``(X, Y)`` and the level ``gamma`` from the frequency-domain form of the
   inequality (by the KYP lemma, the state-space inequality with some ``P`` is equivalent to
   it holding at every frequency including infinity): for the re-centred loop ``H(j w)`` and the
   basis ``psi(j w)``, the ``(k + m) x (k + m)`` Hermitian matrix

   .. math::

      F(w)^* \\begin{bmatrix} X & Y \\\\ Y^T & -X \\end{bmatrix} F(w)
      + H_z(w)^* H_z(w) - \\operatorname{diag}(0, \\gamma^2 I) \\preceq -\\mu I,
      \\qquad F = \\begin{bmatrix} \\psi\\, r H_\\Delta \\\\ \\psi\\, [I \\; 0] \\end{bmatrix},

   is imposed on a frequency grid, ``X >= 0``, ``Y`` skew, and ``gamma^2`` minimized: a small
   SDP (real embedding of each Hermitian block) solved with Clarabel through cvxpy. The grid is
   refined by cutting planes: the imaginary-axis eigenvalues of the Hamiltonian of the
   inequality at the found multiplier are frequencies where it fails; they are added and the
   SDP solved again.
2. **the storage** ``P``: with ``(X, Y, gamma)`` fixed, the inequality is a KYP inequality in
   ``P`` with an indefinite supply; ``P`` is the stabilizing solution of its regularized
   Riccati equation, computed in the scaled real modal coordinates of
   :class:`.modal.ModalCandidates` (stiff loops), mapped back to the original coordinates at
   high precision and stored as an exact sum of floats, with the inverse modal transformation
   as the congruence hint of the proof.

The multiplier families are the dynamic D-G scalings of Fan, Tits & Doyle (IEEE TAC 36(1),
1991) for a real repeated scalar, in the factorized form ``psi^* M psi`` of the IQC framework
(Megretski & Rantzer, IEEE TAC 42(6), 1997) with first-order lag bases.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np
import scipy.linalg as sla
from flint import arb, fmpq

from ...errors import SolverError
from ...lmi.solve import solve_detailed
from ...systems import System
from ...tolerances import IMAG_AXIS_FLOOR, IMAG_AXIS_RTOL, NO_POLE_GRID_HI, NO_POLE_GRID_LO
from .. import exact
from . import exact as rx
from ..modal import ModalCandidates
from ..tolerances import (BALANCE_LIMIT, CUT_OFFSET, FACE_WEIGHT, GRID_FREQUENCY_FLOOR,
                          GRID_MARGIN_REL, LEVEL2_FLOOR, MULTIPLIER_BOX, MULTIPLIER_BUMPS,
                          MULTIPLIER_CLARABEL, MULTIPLIER_X_MARGIN, PERFORMANCE_SCALE_FLOOR,
                          RICCATI_REGULARIZATIONS, SDP_MARGIN, SUPPLY_INFLATION)

__all__ = ["MultiplierCandidate", "multiplier_candidate", "basis_response", "lag_basis_float"]

log = logging.getLogger(__name__)

#: Bits of the high-precision mapping of ``P`` back to the original coordinates.
_HIGH_PREC = 320


@dataclass(frozen=True, eq=False)
class MultiplierCandidate:
    """A candidate ``(poles, order, X, Y, gamma, P)`` for one piece, or why there is none."""

    ok: bool
    reason: str
    poles: tuple = ()
    order: int = 0
    X: np.ndarray | None = field(default=None, repr=False)
    Y_upper: tuple = field(default=(), repr=False)
    gamma: float = math.nan
    gamma_grid: float = math.nan
    P_terms: tuple = field(default=(), repr=False)
    congruence: np.ndarray | None = field(default=None, repr=False)
    cuts: int = 0
    frequencies: int = 0


def _pow2(x: float) -> float:
    return math.ldexp(1.0, int(round(math.log2(x)))) if x > 0 and math.isfinite(x) else 1.0


def lag_basis_float(poles, order: int, k: int) -> tuple[np.ndarray, ...]:
    """Float realization of :func:`.robust.exact.lag_basis` (same ordering)."""
    return tuple(exact.fmpq_to_float(X) for X in rx.lag_basis(poles, order, k))


def basis_response(poles, order: int, k: int, omegas: np.ndarray) -> np.ndarray:
    """``psi(j w) (x) I_k`` for each frequency; shape ``(len(omegas), q, k)``."""
    s = 1j * np.asarray(omegas, dtype=float)
    eye = np.eye(k)
    rows = [np.broadcast_to(eye, (s.size, k, k))]
    for p in (poles if order else ()):
        g = p / (s + p)
        for i in range(1, order + 1):
            rows.append((g ** i)[:, None, None] * eye[None])
    return np.concatenate(rows, axis=1)


def _herm_embed(H: np.ndarray) -> np.ndarray:
    """Real embeddings ``[[Re, -Im], [Im, Re]]`` of a stack of complex matrices."""
    return np.concatenate([np.concatenate([H.real, -H.imag], axis=2),
                           np.concatenate([H.imag, H.real], axis=2)], axis=1)


def _coefficients(H: np.ndarray, Hinf: np.ndarray, k: int, r: float, poles, order: int,
                  omegas: np.ndarray, rel: float):
    """Hermitian coefficient matrices of the grid inequality (module docstring, step 1).

    ``H`` is the re-centred loop's response ``(nw, k + p, k + m)`` and ``Hinf`` its
    feedthrough (the point ``w = inf`` is appended). Returns ``(coef, F0, q)`` with ``coef``
    of shape ``(nw + 1, d, d, nv)`` for the variables ``(vech X, upper Y, gamma^2)`` and
    ``F0`` the constant term. Strictness: the negative terms (``-psi^* X psi`` on ``w_hat``
    and ``-gamma^2 I`` on ``w``) enter with the factor ``1 - rel``, a relative margin that
    does not push the multiplier's scale against the performance terms.
    """
    m = H.shape[2] - k
    Psi = basis_response(poles, order, k, omegas)
    q = Psi.shape[1]
    Psi = np.concatenate([Psi, np.eye(q, k)[None]], axis=0)   # w = inf: psi = [I; 0]
    Hall = np.concatenate([H, Hinf[None].astype(complex)], axis=0)
    iw = np.hstack([np.eye(k), np.zeros((k, m))])
    Fz = np.einsum("wqk,wkn->wqn", Psi, r * Hall[:, :k, :])
    Fw = np.einsum("wqk,kn->wqn", Psi, iw)
    Fp = Hall[:, k:, :]
    coef = []
    for i, j in zip(*np.triu_indices(q)):
        c = (np.einsum("wa,wb->wab", Fz[:, i].conj(), Fz[:, j])
             - (1.0 - rel) * np.einsum("wa,wb->wab", Fw[:, i].conj(), Fw[:, j]))
        if i != j:
            c = c + np.conj(np.transpose(c, (0, 2, 1)))
        coef.append(c)
    for i, j in zip(*np.triu_indices(q, 1)):
        c = (np.einsum("wa,wb->wab", Fz[:, i].conj(), Fw[:, j])
             - np.einsum("wa,wb->wab", Fz[:, j].conj(), Fw[:, i]))
        coef.append(c + np.conj(np.transpose(c, (0, 2, 1))))
    nw, d = Hall.shape[0], k + m
    E = np.zeros((d, d))
    E[k:, k:] = np.eye(m)
    coef.append(np.broadcast_to(-(1.0 - rel) * E.astype(complex), (nw, d, d)))
    F0 = np.einsum("wpa,wpb->wab", Fp.conj(), Fp)
    return np.stack(coef, axis=-1), F0, q


def _worst(coef: np.ndarray, F0: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Largest eigenvalue of the grid inequality at each frequency for ``theta``."""
    L = np.einsum("wabv,v->wab", coef, theta) + F0
    return np.linalg.eigvalsh(0.5 * (L + np.conj(np.transpose(L, (0, 2, 1)))))[:, -1]


class _GridSDP:
    """The grid SDP as a cvxpy problem with parameters (compiled once per shape, then re-used).

    ``rows`` frequency blocks of size ``2 d`` (real embeddings), ``nv`` variables; unused rows
    hold the trivially satisfied ``-I``. cvxpy's canonicalization of a few hundred small PSD
    constraints costs several times Clarabel's solve, so the parametrized problem (DPP) is kept
    and only its data change between the active-set rounds, cuts, pieces and channels.
    """

    _cache: dict = {}

    def __init__(self, rows: int, d: int, q: int, mu: float) -> None:
        nv = q * (q + 1) // 2 + q * (q - 1) // 2 + 1
        self.rows, self.d, self.q, self.nv = rows, d, q, nv
        self.th = cp.Variable(nv)
        self.C = [cp.Parameter((4 * d * d, nv)) for _ in range(rows)]
        self.C0 = [cp.Parameter(4 * d * d) for _ in range(rows)]
        cons = [cp.reshape(C @ self.th + C0, (2 * d, 2 * d), order="C") << -mu * np.eye(2 * d)
                for C, C0 in zip(self.C, self.C0)]
        iu, ju = np.triu_indices(q), np.triu_indices(q, 1)
        nx, ny = len(iu[0]), len(ju[0])
        Bx = np.zeros((q * q, nx))
        for t, (i, j) in enumerate(zip(*iu)):
            Bx[i * q + j, t] = Bx[j * q + i, t] = 1.0
        Xe = cp.reshape(Bx @ self.th[:nx], (q, q), order="C")
        cons += [Xe >> MULTIPLIER_X_MARGIN * np.eye(q), cp.abs(self.th[:-1]) <= MULTIPLIER_BOX]
        # a little trace and l1 weight picks one point of the (redundant) optimal face
        obj = cp.Minimize(self.th[-1] + FACE_WEIGHT * cp.trace(Xe)
                          + FACE_WEIGHT * cp.norm1(self.th[nx:nx + ny]))
        self.prob = cp.Problem(obj, cons)

    @classmethod
    def get(cls, rows: int, d: int, q: int, mu: float) -> "_GridSDP":
        cap = 64
        while cap < rows:
            cap *= 2
        key = (cap, d, q, mu)
        if key not in cls._cache:
            cls._cache[key] = cls(cap, d, q, mu)
        return cls._cache[key]

    def solve(self, C: np.ndarray, C0: np.ndarray, time_limit: float | None):
        n = C.shape[0]
        blank = (-np.eye(2 * self.d)).reshape(-1)
        for i in range(self.rows):
            if i < n:
                self.C[i].value, self.C0[i].value = C[i], C0[i]
            else:
                self.C[i].value, self.C0[i].value = np.zeros((4 * self.d ** 2, self.nv)), blank
        out = solve_detailed(self.prob, "CLARABEL", time_limit=time_limit, **MULTIPLIER_CLARABEL)
        if self.th.value is None or not (out.ok or "inaccurate" in out.message):
            return None, out.message
        return np.asarray(self.th.value, dtype=float), out.message


def _sdp(coef: np.ndarray, F0: np.ndarray, q: int, mu: float, time_limit: float | None):
    """Minimize ``gamma^2`` subject to the grid inequality at the given rows (Clarabel)."""
    nw, d, _, nv = coef.shape
    C = _herm_embed(np.moveaxis(coef, -1, 1).reshape(nw * nv, d, d)).reshape(
        nw, nv, 4 * d * d).transpose(0, 2, 1)
    C = 0.5 * (C + C.reshape(nw, 2 * d, 2 * d, nv).transpose(0, 2, 1, 3).reshape(C.shape))
    C0 = _herm_embed(F0).reshape(nw, 4 * d * d)
    return _GridSDP.get(nw, d, q, mu).solve(C, C0, time_limit)


def _unpack(theta: np.ndarray, q: int) -> tuple[np.ndarray, np.ndarray, float]:
    iu, ju = np.triu_indices(q), np.triu_indices(q, 1)
    nx, ny = len(iu[0]), len(ju[0])
    X = np.zeros((q, q))
    X[iu] = theta[:nx]
    X = X + np.triu(X, 1).T
    Y = np.zeros((q, q))
    Y[ju] = theta[nx:nx + ny]
    return X, Y - Y.T, float(theta[-1])


def _active_set(coef, F0, q, mu, start: np.ndarray, rounds: int, deadline, omegas):
    """Solve the grid SDP on a few active rows, adding the worst violated rows (dense grid)."""
    nw = coef.shape[0]
    active = np.zeros(nw, dtype=bool)
    active[start] = True
    active[-1] = True   # w = inf
    theta, msg = None, "not solved"
    for _ in range(rounds):
        left = None if deadline is None else max(1.0, deadline - time.monotonic())
        theta, msg = _sdp(coef[active], F0[active], q, mu, left)
        if theta is None:
            return None, msg, int(active.sum()), omegas[active[:-1]]
        worst = _worst(coef, F0, theta)
        bad = np.flatnonzero((worst > -0.5 * mu) & ~active)
        if bad.size == 0:
            return theta, msg, int(active.sum()), omegas[active[:-1]]
        # local maxima of the violation first, at most 40 rows a round
        order = bad[np.argsort(-worst[bad])]
        active[order[:40]] = True
        if deadline is not None and time.monotonic() > deadline:
            break
    return theta, msg, int(active.sum()), omegas[active[:-1]]


def _augmented(work, k: int, r: float, basis, m: int):
    """Float ``(A_a, B_a, C_o)`` of :func:`.robust.exact.multiplier_system` (work coordinates)."""
    A, B, C, D = work
    n = A.shape[0]
    Bh, Bw, Cd, Cz = B[:, :k], B[:, k:], C[:k], C[k:]
    Ddd, Ddw, Dzh, Dzw = D[:k, :k], D[:k, k:], D[k:, :k], D[k:, k:]
    Ap, Bp, Cp, Dp = basis
    ns, q, p = Ap.shape[0], Cp.shape[0], Cz.shape[0]
    Z = np.zeros
    A_a = np.block([[A, Z((n, ns)), Z((n, ns))], [r * Bp @ Cd, Ap, Z((ns, ns))],
                    [Z((ns, n)), Z((ns, ns)), Ap]])
    B_a = np.block([[Bh, Bw], [r * Bp @ Ddd, r * Bp @ Ddw], [Bp, Z((ns, m))]])
    C_o = np.block([[r * Dp @ Cd, Cp, Z((q, ns)), r * Dp @ Ddd, r * Dp @ Ddw],
                    [Z((q, n)), Z((q, ns)), Cp, Dp, Z((q, m))],
                    [Cz, Z((p, ns)), Z((p, ns)), Dzh, Dzw],
                    [Z((m, n + 2 * ns + k)), np.eye(m)]])
    return A_a, B_a, C_o, q, p


def _supply(X, Y, p: int, m: int, gamma: float) -> np.ndarray:
    return sla.block_diag(np.block([[X, Y], [Y.T, -X]]), np.eye(p), -gamma ** 2 * np.eye(m))


def _kyp_parts(A_a, B_a, C_o, Pi):
    n = A_a.shape[0]
    W = C_o.T @ Pi @ C_o
    W = 0.5 * (W + W.T)
    return W[:n, :n], W[:n, n:], W[n:, n:]


def _crossings(A, B, Q, S, R) -> np.ndarray:
    """Frequencies where the frequency-domain inequality is singular (Hamiltonian test)."""
    try:
        Ri = np.linalg.inv(R)
    except np.linalg.LinAlgError:
        return np.array([np.inf])
    F = A - B @ Ri @ S.T
    Hm = np.block([[F, -B @ Ri @ B.T], [-(Q - S @ Ri @ S.T), -F.T]])
    lam = np.linalg.eigvals(Hm)
    scale = max(1.0, float(np.max(np.abs(lam))))
    on = np.abs(lam.real) <= IMAG_AXIS_RTOL * np.maximum(np.abs(lam), IMAG_AXIS_FLOOR * scale)
    return np.unique(np.abs(lam[on].imag))


def _cut_points(crossings: np.ndarray) -> np.ndarray:
    """Frequencies to add after a failed test: the crossings and points between neighbours.

    The inequality fails between two consecutive crossings (or next to a lone one); adding
    only the ends converges slowly when a lightly damped mode makes the violation window
    move a little at each re-solve, so the interior of each window is sampled too.
    """
    w = np.sort(crossings[np.isfinite(crossings)])
    pts = [w, w * (1 + CUT_OFFSET), w * (1 - CUT_OFFSET)]
    for a, b in zip(w[:-1], w[1:]):
        if b <= 2.0 * a:
            pts.append(np.linspace(a, b, 17)[1:-1])
    return np.concatenate(pts) if pts else np.zeros(0)


def _riccati(A, B, Q, S, R, eps: float) -> np.ndarray | None:
    n = A.shape[0]
    try:
        P = sla.solve_continuous_are(A, B, Q + eps * np.eye(n), R, s=S)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.all(np.isfinite(P)):
        return None
    return 0.5 * (P + P.T)


def _expand(rest, n_terms: int = 3) -> list[np.ndarray]:
    """Exactly symmetric float terms whose exact sum approximates the ball matrix ``rest``."""
    out = []
    for _ in range(n_terms):
        mid = exact._midpoint(rest)
        Pk = np.triu(mid) + np.triu(mid, 1).T
        if not np.all(np.isfinite(Pk)):
            return []
        if out and not np.any(Pk):
            break
        out.append(Pk)
        rest = rest - exact.arb_matrix(Pk)
    return out


def _grid(A: np.ndarray, count: int, lo_hz: float | None = None) -> np.ndarray:
    """Log-spaced frequencies over the loop's poles plus points around each lightly damped mode."""
    lam = np.linalg.eigvals(A)
    mags = np.abs(lam[np.abs(lam) > 0])
    lo = max(float(mags.min()) / 10.0 if mags.size else NO_POLE_GRID_LO, GRID_FREQUENCY_FLOOR)
    hi = float(mags.max()) * 10.0 if mags.size else NO_POLE_GRID_HI
    pts = [np.logspace(np.log10(lo), np.log10(hi), count), [0.0]]
    for z in lam[lam.imag > 0]:
        zeta = -z.real / abs(z)
        if zeta < 0.2:
            pts.append(abs(z.imag) * (1.0 + zeta * np.linspace(-4.0, 4.0, 17)))
    return np.unique(np.concatenate(pts))


@dataclass(frozen=True, eq=False)
class _Work:
    """A piece's re-centred loop, normalized and in the work coordinates (floating point).

    ``r`` is the piece's half-width, ``m`` the performance inputs, ``omegas`` the initial grid,
    ``s`` and ``alpha`` the exact power-of-two normalizations, ``W`` and ``G`` the modal
    transformation and its congruence hint (identities without one), ``wk_s`` the scaled
    realization in the work coordinates.
    """

    r: float
    m: int
    omegas: np.ndarray
    s: float
    alpha: float
    W: np.ndarray
    G: np.ndarray
    wk_s: tuple


def _centre_loop(M, k: int, lo: float, hi: float):
    """``(data, approx, r)``: the exact loop re-centred at the piece centre and its float copy,
    or the failed :class:`MultiplierCandidate` (not well posed, or unstable there)."""
    a, b = exact.to_fmpq(lo), exact.to_fmpq(hi)
    c, r_q = (a + b) / 2, (b - a) / 2
    r = float(r_q)
    try:
        parts = rx.recentered(M, k, c)
    except ZeroDivisionError:
        return MultiplierCandidate(False, "loop not well posed at the piece centre")
    Ac, Bh, Bw, Cd, Ddd, Ddw, Cz, Dzh, Dzw = parts
    data = (Ac, rx.hstack([Bh, Bw]), rx.vstack([Cd, Cz]),
            rx.vstack([rx.hstack([Ddd, Ddw]), rx.hstack([Dzh, Dzw])]))
    approx = tuple(exact.fmpq_to_float(X) for X in data)
    A = approx[0]
    if A.shape[0] and float(np.max(np.linalg.eigvals(A).real)) >= 0:
        return MultiplierCandidate(False, "closed loop unstable at the piece centre")
    return data, approx, r


def _work_coordinates(data, approx, r: float, k: int, prec: int) -> _Work:
    """Normalize the performance channel (exact powers of two) and choose work coordinates."""
    A, B, C, D = approx
    m = B.shape[1] - k
    omegas = _grid(A, 400)
    Hs = System(*approx).freqresp(omegas) if A.shape[0] else \
        np.broadcast_to(D, (omegas.size,) + D.shape)
    # performance normalization (powers of two, exact): z / s so that gamma ~ 1, and the
    # balance w -> w / alpha, z -> alpha z between the parameter and performance channels;
    # the inequality in the scaled signals is the true one times alpha^2 / s^2
    s = _pow2(max(float(np.max(np.abs(Hs[:, k:, k:]))), PERFORMANCE_SCALE_FLOOR))
    a_dw = r * float(np.max(np.abs(Hs[:, :k, k:])))
    a_zd = float(np.max(np.abs(Hs[:, k:, :k]))) / s
    alpha = _pow2(math.sqrt(a_dw / a_zd)) if a_dw > 0 and a_zd > 0 else 1.0
    alpha = min(max(alpha, 1.0 / BALANCE_LIMIT), BALANCE_LIMIT)
    cz, cw = exact.to_fmpq(alpha / s), exact.to_fmpq(1.0 / alpha)
    cols = rx.diagonal([fmpq(1)] * k + [cw] * m)
    rows = rx.diagonal([fmpq(1)] * k + [cz] * (D.shape[0] - k))
    data_s = (data[0], data[1] * cols, rows * data[2], rows * data[3] * cols)
    approx_s = tuple(exact.fmpq_to_float(X) for X in data_s)
    try:
        work = ModalCandidates(*approx_s, data_s, 1.0, prec) if A.shape[0] else None
    except (SolverError, ValueError) as exc:
        work = None
        log.info("multiplier: no modal work coordinates (%s); using the original ones", exc)
    if work is not None:
        W, G = work.W, work.congruence
        wk_s = (work.A, work.B, work.C, work.D)
    else:
        n = A.shape[0]
        W, G, wk_s = np.eye(n), np.eye(n), approx_s
    return _Work(r, m, omegas, s, alpha, W, G, wk_s)


def _cutting_planes(wk: _Work, aug, k: int, poles, order: int, grid: int, max_cuts: int,
                    mu: float, rel: float, deadline: float | None):
    """The grid SDP, with cuts at the crossings of the frequency-domain inequality.

    Returns ``(X, Y, g2, q, cuts, frequencies)`` once no crossing is left, or the failed
    :class:`MultiplierCandidate`.
    """
    A_a, B_a, C_o, _, p = aug
    wk_s, omegas, m = wk.wk_s, wk.omegas, wk.m
    sys_s = System(*wk_s)
    cuts = 0
    theta, kept, new = None, np.zeros(0), np.zeros(0)
    while True:
        H = sys_s.freqresp(omegas) if sys_s.n_states else np.broadcast_to(
            wk_s[3].astype(complex), (omegas.size,) + wk_s[3].shape)
        coef, F0, q = _coefficients(H, wk_s[3], k, wk.r, poles, order, omegas, rel)
        if theta is None:
            start = np.unique(np.concatenate([
                np.linspace(0, omegas.size - 1, min(omegas.size, grid)).astype(int),
                np.argsort(-np.max(np.abs(H), axis=(1, 2)))[:grid // 2]]))
        else:   # the previous active rows and the new cut points
            start = np.flatnonzero(np.isin(omegas, np.concatenate([kept, _cut_points(new)])))
        theta, msg, n_act, kept = _active_set(coef, F0, q, mu, start, 12, deadline, omegas)
        if theta is None:
            return MultiplierCandidate(False, f"multiplier SDP: {msg} (robust stability or "
                                              "the level not reached with this basis)",
                                       poles, order, cuts=cuts, frequencies=n_act)
        X, Y, g2 = _unpack(theta, q)
        g2 = max(g2, LEVEL2_FLOOR)
        Pi = _supply(X, Y, p, m, math.sqrt(g2) * (1.0 + SUPPLY_INFLATION))
        Q, S, R = _kyp_parts(A_a, B_a, C_o, Pi)
        new = _crossings(A_a, B_a, Q, S, R)
        if new.size == 0:
            return X, Y, g2, q, cuts, n_act
        cuts += 1
        if cuts > max_cuts or (deadline is not None and time.monotonic() > deadline):
            return MultiplierCandidate(False, f"frequency-domain inequality still fails at "
                                              f"{new.size} frequencies after {cuts - 1} cuts",
                                       poles, order, cuts=cuts, frequencies=n_act)
        omegas = np.unique(np.concatenate([omegas, _cut_points(new)]))


def _prove(M, k: int, lo: float, hi: float, poles, order: int, wk: _Work, aug, found,
           prec: int, t0: float, time_limit: float | None) -> MultiplierCandidate:
    """Raise the grid level a little, build the storage ``P`` (Riccati) and prove it exactly."""
    A_a, B_a, C_o, _, p = aug
    X, Y, g2, q, cuts, n_act = found
    s, m, W, G = wk.s, wk.m, wk.W, wk.G
    reason = "no multiplier found"
    gamma_grid = s * math.sqrt(g2)
    # level, multiplier and storage in true units: with f = (s / alpha)^2,
    # L(f P; f X, f Y, gamma) = f L_scaled(P; X, Y, gamma / s)
    n_a = A_a.shape[0]
    Ga = np.eye(n_a)
    Ga[:G.shape[0], :G.shape[1]] = G
    Wa = np.eye(n_a)
    Wa[:W.shape[0], :W.shape[1]] = W
    s2 = (s / wk.alpha) ** 2
    Xt = s2 * X
    Xt = np.triu(Xt) + np.triu(Xt, 1).T
    iu = np.triu_indices(q, 1)
    y_up = tuple(float(v) for v in (s2 * Y)[iu])
    Xq = exact.fmpq_matrix(Xt)
    Yq = rx.skew_from_upper(y_up, q)
    for bump in MULTIPLIER_BUMPS:
        gamma = float(np.nextafter(s * math.sqrt(g2) * (1.0 + bump), math.inf))
        Pi = _supply(X, Y, p, m, gamma / s)   # in the scaled signals, gamma_s = gamma / s
        Q, S, R = _kyp_parts(A_a, B_a, C_o, Pi)
        if np.max(np.linalg.eigvalsh(R)) >= 0:
            reason = "the inequality fails at infinite frequency"
            continue
        qs = max(1.0, float(np.max(np.abs(Q))))
        for reg in RICCATI_REGULARIZATIONS:
            eps = reg * qs
            Pw = _riccati(A_a, B_a, Q, S, R, eps)
            if Pw is None:
                reason = "no stabilizing Riccati solution"
                continue
            with exact.working_precision(_HIGH_PREC):
                Wa_b = exact.arb_matrix(Wa)
                rest = Wa_b.transpose() * exact.arb_matrix(Pw) * Wa_b * arb(exact.to_fmpq(s2))
                terms = _expand(rest)
            if not terms:
                reason = "storage mapping failed"
                continue
            P = terms[0] if len(terms) == 1 else exact.exact_sum(terms)
            try:
                xp, pp, neg = rx.multiplier_holds(M, k, lo, hi, poles, order, Xq, Yq, gamma, P,
                                                  prec=prec, congruence=Ga)
            except ValueError as exc:
                reason = f"proof refused: {exc}"
                continue
            if xp and pp and neg:
                return MultiplierCandidate(True, "proven", tuple(poles), order, Xt, y_up, gamma,
                                           gamma_grid, tuple(terms), Ga, cuts, n_act)
            reason = ("X > 0 not proven" if not xp else
                      "P > 0 on (x, xi_zeta) not proven" if not pp else
                      "multiplier inequality not proven")
        if time_limit is not None and time.monotonic() - t0 > time_limit:
            reason += " (time limit)"
            break
    return MultiplierCandidate(False, f"not proven: {reason}", tuple(poles), order,
                               gamma_grid=gamma_grid, cuts=cuts, frequencies=n_act)


def multiplier_candidate(M, k: int, lo: float, hi: float, poles: tuple, order: int, *,
                         grid: int = 40, max_cuts: int = 8, mu: float = SDP_MARGIN,
                         rel: float = GRID_MARGIN_REL,
                         time_limit: float | None = None, prec: int = exact.DEFAULT_PREC
                         ) -> MultiplierCandidate:
    """Find and prove a D-G multiplier certificate for ``delta in [lo, hi]`` (one channel).

    ``M`` is the exact closed loop (parameter channel first, ``k`` copies). Returns a
    :class:`MultiplierCandidate` whose ``ok`` is True only when
    :func:`.robust.exact.multiplier_holds` proved it; ``gamma`` is then the proven bound.
    """
    t0 = time.monotonic()
    centred = _centre_loop(M, k, lo, hi)
    if isinstance(centred, MultiplierCandidate):
        return centred
    wk = _work_coordinates(*centred, k, prec)
    basis = lag_basis_float(poles, order, k)
    aug = _augmented(wk.wk_s, k, wk.r, basis, wk.m)
    deadline = None if time_limit is None else t0 + time_limit
    found = _cutting_planes(wk, aug, k, poles, order, grid, max_cuts, mu, rel, deadline)
    if isinstance(found, MultiplierCandidate):
        return found
    return _prove(M, k, lo, hi, poles, order, wk, aug, found, prec, t0, time_limit)

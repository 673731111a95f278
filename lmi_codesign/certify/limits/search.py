"""Floating-point search for the frequency of a performance limit (candidates only).

Nothing computed here is a proof: :mod:`.limits.prove` proves the best candidates in ball arithmetic
(:mod:`.limits.exact`). The search evaluates the single-channel Parrott value (closed form, a
float SVD) on a frequency grid, refines around the best local maxima, and, for several
channels sharing one loop, solves the dual convex program (cvxpy + Clarabel) at a few
frequencies. Every loop is bounded by a count (grid size, refinement steps, number of convex
solves), never by wall-clock time.
"""

from __future__ import annotations

import logging
import math
import warnings
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np
import scipy.linalg as sla

from ...tolerances import NO_POLE_GRID_HI, NO_POLE_GRID_LO, TINY
from .exact import Merge, control_merge, merge_columns
from ..peaks import golden_section
from ..tolerances import (AXIS_POLE_RTOL, DC_OFFSETS, ON_POLE_RTOL, POLE_OFFSETS,
                          ZERO_EIGENVALUE_RTOL)

log = logging.getLogger(__name__)

__all__ = ["FloatPoint", "float_point", "parrott_float", "parrott_options", "dual_float",
           "dual_bases",
           "frequency_grid", "golden_refine", "Candidate", "axis_poles", "on_pole",
           "pole_side_points", "local_maxima", "search_points"]


@dataclass(frozen=True, eq=False)
class FloatPoint:
    """Float ``P11`` (z x w), ``P12`` (z x kept u), ``P21`` (kept y x w) at one point."""

    P11: np.ndarray
    P12: np.ndarray
    P21: np.ndarray
    E: np.ndarray | None = None     # P21 = P21[:, basis] E (limits.exact.merge_columns)


@dataclass(frozen=True, eq=False)
class Candidate:
    """A float estimate of the bound at one point, with the data its proof needs."""

    value: float
    frequency: float
    kind: str                      # "parrott" | "dual"
    dc_floor: bool = False
    channel: int = 0
    side: str = "left"
    vector: np.ndarray | None = None
    Z: tuple[np.ndarray, ...] = ()
    merged: bool = False
    per_channel: tuple[float, ...] = ()
    # positions, among the point's kept controls ("left") or measurements ("right"), of a
    # basis of the channel's P12 columns or P21 rows (None: the whole block has full rank)
    basis: tuple[int, ...] | None = None
    # a dual proof's bases: positions of kept controls spanning P12 over every channel's
    # outputs and of kept measurements spanning P21 (None: that block whole)
    dual_basis: tuple[tuple[int, ...] | None, tuple[int, ...] | None] | None = None


def float_point(plant: Mapping[str, np.ndarray], omega: float,
                integral: tuple[Sequence[int], Sequence[int]] | None = None,
                merge: Merge | None = None) -> FloatPoint | None:
    """The blocks at ``omega`` (``inf``: feedthrough; ``integral``: the DC floor), or None
    when the plant is not finite there (singular or non-finite solve). ``P12`` and ``P21``
    keep the basis controls and measurements of ``merge`` (default
    :func:`.limits.exact.control_merge` of the point's kind, as the proof does)."""
    A, B1, B2 = plant["A"], plant["B1"], plant["B2"]
    C1, C2 = plant["C1"], plant["C2"]
    D11, D12, D21, D22 = plant["D11"], plant["D12"], plant["D21"], plant["D22"]
    nz, nw, n = C1.shape[0], B1.shape[1], A.shape[0]
    mg = merge if merge is not None else control_merge(plant, omega, integral)
    uk, yk = list(mg.u_basis), list(mg.y_basis)
    if integral is not None:
        yI, uI = list(integral[0]), list(integral[1])
        uF = [k for k in range(B2.shape[1]) if k not in uI]
        yF = [k for k in range(C2.shape[0]) if k not in yI]
        R = np.block([[A, B2[:, uI]], [C2[yI], D22[np.ix_(yI, uI)]]])
        rhs = -np.block([[B1, B2[:, uF]], [D21[yI], D22[np.ix_(yI, uF)]]])
        try:
            if np.linalg.cond(R) > 1e14:
                return None
            X = np.linalg.solve(R, rhs)
        except np.linalg.LinAlgError:
            return None
        G = (np.block([[C1, D12[:, uI]], [C2[yF], D22[np.ix_(yF, uI)]]]) @ X
             + np.block([[D11, D12[:, uF]], [D21[yF], D22[np.ix_(yF, uF)]]]))
        return FloatPoint(G[:nz, :nw].astype(complex), G[:nz, [nw + uF.index(k) for k in uk]],
                          G[[nz + yF.index(k) for k in yk], :nw], _merge(np.vstack([B1, D21])))
    if math.isinf(omega) or n == 0:
        P = np.block([[D11, D12], [D21, D22]]).astype(complex)
    else:
        try:
            X = np.linalg.solve(1j * omega * np.eye(n) - A, np.hstack([B1, B2]))
        except np.linalg.LinAlgError:
            return None
        P = np.vstack([C1, C2]) @ X + np.block([[D11, D12], [D21, D22]])
    if not np.all(np.isfinite(P)):
        return None
    E = _merge(D21) if math.isinf(omega) or n == 0 else _merge(np.vstack([B1, D21]))
    return FloatPoint(P[:nz, :nw], P[:nz, [nw + k for k in uk]], P[[nz + k for k in yk], :nw], E)


def _merge(W: np.ndarray) -> np.ndarray:
    _, E = merge_columns(W)
    return np.array([[float(E[i, j]) for j in range(E.ncols())] for i in range(E.nrows())],
                    dtype=complex).reshape(E.nrows(), E.ncols())


def _numerical_rank(M: np.ndarray, rtol: float) -> int:
    if M.size == 0:
        return 0
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > rtol * max(s[0], TINY)))


def _complement(M: np.ndarray, rank: int) -> np.ndarray:
    """Orthonormal basis of the complement of the ``rank`` leading left singular vectors."""
    if M.shape[1] == 0:
        return np.eye(M.shape[0], dtype=complex)
    U = np.linalg.svd(M, full_matrices=True)[0]
    return U[:, rank:]


def _pivots(M: np.ndarray, rank: int) -> tuple[int, ...]:
    """``rank`` columns of ``M`` chosen by QR with column pivoting (sorted)."""
    if rank == 0:
        return ()
    piv = sla.qr(M, pivoting=True, mode="r")[1]
    return tuple(sorted(int(i) for i in piv[:rank]))


def _ranks(M: np.ndarray, rtol: float) -> list[tuple[int, tuple[int, ...] | None]]:
    """``(rank, basis)`` to try for the columns of ``M``: the numerical rank with a pivoted
    basis when the columns are numerically dependent (the proof then needs the exact rank),
    and the full column rank (no basis) whenever its complement is not empty."""
    r = _numerical_rank(M, rtol)
    out: list[tuple[int, tuple[int, ...] | None]] = []
    if r < M.shape[1]:
        out.append((r, _pivots(M, r)))
    if M.shape[1] < M.shape[0] or not out:
        out.append((M.shape[1], None))
    return out


def parrott_options(pt: FloatPoint, z: Sequence[int], w: Sequence[int], rtol: float
                    ) -> list[tuple[float, str, np.ndarray, tuple[int, ...] | None]]:
    """The positive single-channel Parrott values at a point, best first, as
    ``(value, side, vector, basis)``: each side with the numerical rank of its block (and a
    basis of it) and, where they differ, with the full rank (the proof's projector of the
    whole block); "right-merged" uses the exact merge of disturbances instead."""
    P11 = pt.P11[np.ix_(z, w)]
    out = []
    P12 = pt.P12[list(z)]
    for rank, basis in _ranks(P12, rtol):
        Ul = _complement(P12, min(rank, P12.shape[0]))
        if Ul.shape[1]:
            _, s, vh = np.linalg.svd(Ul.conj().T @ P11)
            if s.size and s[0] > 0:
                out.append((float(s[0]), "left", vh[0].conj(), basis))
    P21 = pt.P21[:, list(w)]
    for rank, basis in _ranks(P21.conj().T, rtol):
        Vr = _complement(P21.conj().T, min(rank, P21.shape[1]))
        if Vr.shape[1]:
            u, s, _ = np.linalg.svd(P11 @ Vr)
            if s.size and s[0] > 0:
                out.append((float(s[0]), "right", u[:, 0], basis))
    if P21.shape[0] and _numerical_rank(P21, rtol) < P21.shape[0] and pt.E is not None:
        Ej = pt.E[:, list(w)]           # rank-deficient P21: the exact merge of disturbances
        Em = Ej[np.any(Ej != 0, axis=1)]
        Vr = _complement(Em.conj().T, _numerical_rank(Em.conj().T, rtol))
        if Vr.shape[1]:
            u, s, _ = np.linalg.svd(P11 @ Vr)
            if s.size and s[0] > 0:
                out.append((float(s[0]), "right-merged", u[:, 0], None))
    # best first; at equal values the proof without a basis (no exact rank needed) first
    out.sort(key=lambda o: (-o[0], o[3] is not None))
    return out


def parrott_float(pt: FloatPoint, z: Sequence[int], w: Sequence[int], rtol: float
                  ) -> tuple[float, str, np.ndarray | None]:
    """``(value, side, vector)`` of the best single-channel Parrott value at a point."""
    opts = parrott_options(pt, z, w, rtol)
    return (opts[0][0], opts[0][1], opts[0][2]) if opts else (0.0, "left", None)


def dual_bases(pt: FloatPoint, channels: Sequence[tuple[Sequence[int], Sequence[int]]],
               rtol: float) -> tuple[tuple[int, ...] | None, tuple[int, ...] | None] | None:
    """Pivoted bases of the columns of ``P12`` over every channel's outputs and of the rows
    of ``P21`` over every channel's disturbances, where they are numerically dependent (None
    for a block of full rank; None overall when both are)."""
    Z = sorted({i for z, _ in channels for i in z})
    W = sorted({i for _, w in channels for i in w})
    P12, P21h = pt.P12[Z], pt.P21[:, W].conj().T
    ru, ry = _numerical_rank(P12, rtol), _numerical_rank(P21h, rtol)
    ub = _pivots(P12, ru) if ru < P12.shape[1] else None
    yb = _pivots(P21h, ry) if ry < P21h.shape[1] else None
    return None if ub is None and yb is None else (ub, yb)


def dual_float(pt: FloatPoint, channels: Sequence[tuple[Sequence[int], Sequence[int]]],
               merged: bool = False,
               bases: tuple[tuple[int, ...] | None, tuple[int, ...] | None] | None = None
               ) -> tuple[float, tuple[np.ndarray, ...]] | None:
    """Float optimum and dual matrices ``Z_j`` of the several-channel problem (cvxpy +
    Clarabel): maximize ``Re sum tr(Z_j^H P11_j)`` over ``sum ||Z_j||_* <= 1`` and
    ``sum_j P12_j^H Z_j P21_j^H = 0``. None when the solver fails.

    The program has the same shape at every frequency of a search: it is compiled once per
    shape with the data as cvxpy parameters (DPP; ``vec(A Z B) = (B^T kron A) vec(Z)`` keeps
    every product parameter-times-variable) and re-solved with new values, which cuts the
    compile time that dominated (0.2 s per solve on the ELMO problems). ``bases`` (from
    :func:`dual_bases`) keeps only those columns of ``P12`` and rows of ``P21``.
    """
    import cvxpy as cp

    if bases is not None:    # the basis controls / measurements only (dual_bases)
        ub, yb = bases
        pt = FloatPoint(pt.P11, pt.P12 if ub is None else pt.P12[:, list(ub)],
                        pt.P21 if yb is None else pt.P21[list(yb)], pt.E)
    s11 = max(float(np.abs(pt.P11).max()), TINY)
    s12 = max(float(np.abs(pt.P12).max()) if pt.P12.size else 1.0, TINY)
    right = pt.E if merged else pt.P21
    if merged and not pt.P21.shape[0]:
        right = pt.P21
    s21 = max(float(np.abs(right).max()) if right.size else 1.0, TINY)
    nu, nr = pt.P12.shape[1], right.shape[0]
    shapes = tuple((len(z), len(w)) for z, w in channels)
    prob, params, Zs = _dual_program(shapes, nu, nr)
    for (z, w), (c, K) in zip(channels, params):
        c.value = np.conj(pt.P11[np.ix_(z, w)]).reshape(-1, order="F") / s11
        if K is not None:
            A = pt.P12[list(z)].conj().T / s12               # nu x |z|
            B = right[:, list(w)].conj().T / s21              # |w| x nr
            K.value = np.kron(B.T, A)                         # vec(A Z B) = (B^T kron A) vec Z
    try:
        # an inaccurate solution is still a usable proposal (it is projected and proven in ball
        # arithmetic afterwards), so cvxpy's warning about it is not the user's concern
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            prob.solve(solver="CLARABEL")
    except (cp.error.SolverError, ValueError, ArithmeticError) as exc:
        log.debug("dual solve failed: %s", exc)
        return None
    if prob.status not in ("optimal", "optimal_inaccurate") or any(Z.value is None for Z in Zs):
        return None
    if prob.status == "optimal_inaccurate":
        log.debug("dual solve inaccurate (value %s): kept as a proposal", prob.value)
    return float(prob.value) * s11, tuple(np.asarray(Z.value, dtype=complex) for Z in Zs)


#: Compiled dual programs by shape (channels' (|z|, |w|), nu, number of right rows).
_PROGRAMS: dict = {}


def _dual_program(shapes: tuple, nu: int, nr: int):
    """The parametrized dual program of one shape, built once (see :func:`dual_float`)."""
    key = (shapes, nu, nr)
    if key in _PROGRAMS:
        return _PROGRAMS[key]
    import cvxpy as cp

    Zs, params, obj, nuc, lin = [], [], 0, 0, 0
    for nz, nw in shapes:
        Zj = cp.Variable((nz, nw), complex=True)
        c = cp.Parameter(nz * nw, complex=True)
        K = cp.Parameter((nu * nr, nz * nw), complex=True) if nu and nr else None
        Zs.append(Zj)
        params.append((c, K))
        vz = cp.vec(Zj, order="F")
        obj = obj + cp.real(c @ vz)
        nuc = nuc + cp.normNuc(Zj)
        if K is not None:
            lin = lin + K @ vz
    cons = [nuc <= 1]
    if nu and nr:
        cons.append(lin == 0)
    prob = cp.Problem(cp.Maximize(obj), cons)
    if len(_PROGRAMS) > 64:
        _PROGRAMS.clear()
    _PROGRAMS[key] = (prob, params, Zs)
    return _PROGRAMS[key]


def _zero_frequencies(A, B, C, D) -> list[float]:
    """Imaginary parts of the finite invariant zeros of a square system (empty otherwise)."""
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    if m != p or m == 0 or n == 0:
        return []
    M = np.block([[A, B], [C, D]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    try:
        ev = sla.eigvals(M, N)
    except (np.linalg.LinAlgError, ValueError):
        return []
    ev = ev[np.isfinite(ev)]
    return [abs(float(e.imag)) for e in ev if abs(e.imag) > 0 and abs(e.real) < 0.3 * abs(e)]


def frequency_grid(plant: Mapping[str, np.ndarray], points: int,
                   span: tuple[float, float] | None = None) -> np.ndarray:
    """Log-spaced grid covering the plant's dynamics, plus its lightly damped pole and zero
    frequencies (sorted, positive, finite)."""
    A = plant["A"]
    ev = np.linalg.eigvals(A) if A.size else np.zeros(0)
    floor = ZERO_EIGENVALUE_RTOL * max(1.0, float(np.abs(ev).max(initial=0.0)))
    mags = np.abs(ev[np.abs(ev) > floor])
    extra = [abs(float(e.imag)) for e in ev if abs(e.imag) > 0 and abs(e.real) < 0.3 * abs(e)]
    extra += _zero_frequencies(A, plant["B2"], plant["C1"], plant["D12"])
    extra += _zero_frequencies(A, plant["B1"], plant["C2"], plant["D21"])
    if span is not None:
        lo, hi = span
    elif mags.size:
        lo, hi = float(mags.min()) / 20.0, float(mags.max()) * 20.0
    else:
        lo, hi = NO_POLE_GRID_LO, NO_POLE_GRID_HI
    grid = np.geomspace(lo, hi, max(int(points), 2))
    extra = [x for x in extra if lo <= x <= hi]
    return np.unique(np.concatenate([grid, np.asarray(extra, dtype=float)]))


def axis_poles(A: np.ndarray) -> list[float]:
    """Frequencies ``omega_p >= 0`` of the eigenvalues of ``A`` on the imaginary axis (within
    :data:`~lmi_codesign.certify.tolerances.AXIS_POLE_RTOL`), sorted, without repeats."""
    ev = np.linalg.eigvals(A) if A.size else np.zeros(0)
    out = sorted({abs(float(e.imag)) for e in ev
                  if abs(e.real) <= AXIS_POLE_RTOL * max(1.0, abs(e))})
    return out


def on_pole(poles: Sequence[float], omega: float) -> bool:
    """``omega`` is numerically on one of the axis poles (the float plant is noise there)."""
    return any(abs(omega - p) <= ON_POLE_RTOL * max(1.0, omega) for p in poles)


def pole_side_points(poles: Sequence[float], low: float) -> list[float]:
    """Frequencies beside each axis pole: ``omega_p (1 +- d)`` for the offsets ``d`` of
    :data:`~lmi_codesign.certify.tolerances.POLE_OFFSETS`, and, for a pole at 0, fractions
    (:data:`~lmi_codesign.certify.tolerances.DC_OFFSETS`) of the grid's lowest frequency
    ``low``."""
    pts: list[float] = []
    for p in poles:
        if p == 0.0:
            pts += [low * f for f in DC_OFFSETS]
        else:
            pts += [p * (1 + s * d) for d in POLE_OFFSETS for s in (-1.0, 1.0)]
    return [float(x) for x in pts if x > 0]


def golden_refine(f: Callable[[float], float], a: float, b: float, steps: int
                  ) -> tuple[float, float]:
    """Golden-section search for a maximum of ``f`` on ``[a, b]`` in ``log(omega)``;
    ``steps`` evaluations; returns ``(omega, value)`` of the best point seen."""
    # the best point seen (not the last bracket's, as pole_peak keeps): the caller proves the
    # bound at the returned frequency, so no evaluated point is wasted
    states = golden_section(lambda x: f(math.exp(x)), math.log(a), math.log(b),
                            max(0, steps - 2))
    x1, f1, x2, f2 = next(states)
    best = max((f1, x1), (f2, x2))
    for x1, f1, x2, f2 in states:
        best = max(best, (f1, x1), (f2, x2))
    return math.exp(best[1]), best[0]


def local_maxima(values: np.ndarray, count: int) -> list[int]:
    """Indices of the ``count`` largest positive local maxima of ``values``."""
    idx = [i for i in range(len(values))
           if values[i] > 0 and (i == 0 or values[i] >= values[i - 1])
           and (i == len(values) - 1 or values[i] >= values[i + 1])]
    idx.sort(key=lambda i: -values[i])
    return idx[:count]


def search_points(ev: Callable[[float], tuple], data: Mapping[str, np.ndarray], opts,
                  poles: Sequence[float], multi: bool) -> tuple[list[float], list[float]]:
    """``(points, beside)``: the frequencies whose candidates are kept (``ev(omega)[0]`` is
    the float value at ``omega``, ``opts`` a :class:`~.limits.prove.LimitOptions`).

    ``points``: the refined local maxima of the grid (points on an axis pole left out), a
    coarse subset of the grid for several channels, DC when the plant is finite there, the
    feedthrough; ``beside``: points beside the axis poles (searched last, so that they draw
    on the budget of convex solves only after everything the search did before them).
    """
    points: list[float] = []
    side: list[float] = []
    if opts.frequencies:
        grid = frequency_grid(data, opts.grid_points, opts.frequency_range)
        grid = np.array([w for w in grid if not on_pole(poles, w)])
        vals = np.array([ev(w)[0] for w in grid])
        for i in local_maxima(vals, opts.refine_points):
            a = grid[max(i - 1, 0)]
            b = grid[min(i + 1, len(grid) - 1)]
            if a < b and opts.refine_steps >= 2:
                w_best, _ = golden_refine(lambda w: ev(w)[0], a, b, opts.refine_steps)
                points.append(w_best)
            points.append(float(grid[i]))
        if multi:   # the joint value can peak where no single channel does: a coarse look
            points += [float(w) for w in grid[:: max(1, len(grid) // 12)]]
        side = pole_side_points(poles, float(grid[0]) if grid.size else 1.0)
        if opts.frequency_range is not None:
            lo, hi = opts.frequency_range
            side = [w for w in side if lo <= w <= hi]
    if opts.include_dc and data["A"].size and np.linalg.matrix_rank(data["A"]) == len(data["A"]):
        points.append(0.0)
    if opts.include_infinity:
        points.append(math.inf)
    return points, side

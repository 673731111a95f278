"""Ball-arithmetic proofs of performance limits (the solver-free core of :mod:`.limits.prove`).

Everything here is shared by the prover (:mod:`.limits.prove`) and the independent verifier
(:mod:`.limits.verify`); it imports only numpy, python-flint and :mod:`.certify.exact`. Plant
data are float64 matrices taken as *exact* rationals; every derived quantity is a complex ball
matrix (``acb_mat``) that contains the exact value.

The plant at one point
----------------------
:func:`plant_point` encloses the frequency response blocks ``P11, P12, P21`` of a plant

* at a finite frequency ``omega >= 0``: ``P(j omega) = C (j omega I - A)^{-1} B + D`` with
  python-flint's verified solver (a matrix ``j omega I - A`` that cannot be proven nonsingular,
  e.g. a pole on the imaginary axis, raises :class:`PointError`);
* at ``omega = inf``: the feedthrough ``D``;
* for the *DC floor* (``omega = 0`` with integral loops ``y_I -> u_I``): the steady state of
  the plant in which the integrated measurements are held at zero. With the Rosenbrock matrix
  ``R = [[A, B2_I], [C2_I, D22_II]]`` proven nonsingular, ``(x, u_I)`` are the unique solution of
  ``R (x, u_I) = -(B1 w + B2_F u_F, D21_I w + D22_IF u_F)`` and the constrained plant maps
  ``(w, u_F) -> (z, y_F)`` (``F``: the remaining, free controls and measurements).

Each column of ``P12`` is one fixed linear map (the same at every frequency of the point's
kind) of the same column of the *control map* ``W_u`` (``[B2; D12]`` at a finite frequency,
``D12`` at ``omega = inf``, ``[B2_F; D12_F; D22_IF]`` for the DC floor), and each row of ``P21``
of the same row of the *measurement map* ``W_y`` (``[C2, D21]``, ``D21``, ``[C2_F, D21_F,
D22_FI]``). :func:`control_merge` computes, in exact rational arithmetic, a column basis of
``W_u`` with ``W_u = W_u[:, basis] F`` and a row basis of ``W_y`` with ``W_y = G W_y[basis, :]``
(a :class:`Merge`); then ``P12 = P12[:, basis] F`` and ``P21 = G P21[basis, :]`` exactly, so
``P12 Q P21 = P12[:, basis] (F Q G) P21[basis, :]`` and every bound proven with the basis
controls and measurements holds for the original ones. Controls that act on nothing (zero
columns), and two controls acting through the same column (``u2 = u1``), leave one basis
column; the point keeps only the basis, whose blocks can have full rank where the original
ones cannot (no exact projector of a rank-deficient ``P12``). :func:`check_merge` re-checks a
stored merge by the exact products (the verifier's side).

The bounds
----------
For every controller the closed loop at the point is ``T = P11 + P12 Q P21`` for some complex
``Q`` (:mod:`.limits.prove` gives the argument). :func:`parrott_bound` encloses, for one channel
``(z_j, w_j)``, ``||Pi_L P11_j v|| / ||v||`` with the exact orthogonal projector
``Pi_L = I - P12_j (P12_j^H P12_j)^{-1} P12_j^H`` onto ``range(P12_j)^perp`` (side "left"), or
``||u^H P11_j Pi_R|| / ||u||`` with ``Pi_R = I - P21_j^H (P21_j P21_j^H)^{-1} P21_j`` (side
"right"). Since ``Pi_L P12_j = 0`` and ``||Pi_L|| <= 1``, ``||T_j|| >= ||Pi_L T_j|| =
||Pi_L P11_j||`` for every ``Q``; the enclosure's lower end is therefore a proven lower bound.

:func:`dual_bound` checks a dual certificate of the several-channel problem
``min_Q max_j ||P11_j + P12_j Q P21_j||``: float matrices ``Z_j`` are projected *in ball
arithmetic* onto ``sum_j P12_j^H Z_j P21_j^H = 0`` (the projection solves the linear system of
``Y -> sum_j P12_j^H P12_j Y P21_j P21_j^H``, proven nonsingular), and then
``max_j ||T_j|| >= Re sum_j tr(Z_j^H P11_j) / sum_j ||Z_j||_*`` for every ``Q``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from flint import acb, acb_mat, arb, arb_mat, fmpq, fmpq_mat

from ...errors import DimensionError, LmiCodesignError, OptionError
from .. import exact

__all__ = ["LIMIT_FORMAT", "PointError", "MergeError", "Merge", "Point", "plant_point",
           "control_merge", "check_merge", "signal_maps", "parrott_bound", "dual_bound", "restrict",
           "nuclear_upper", "to_acb", "acb_to_numpy"]

#: Format identifier of limit certificates.
LIMIT_FORMAT = "lmi_codesign.limit-certificate/1"


class PointError(ValueError):
    """The plant cannot be evaluated (proven finite) at the requested point."""


class MergeError(LmiCodesignError, ValueError):
    """A given merge of controls or measurements is not an exact factorization of the plant's
    control or measurement map (:func:`check_merge`)."""


@dataclass(frozen=True, eq=False)
class Merge:
    """Exact bases of the controls and measurements at one kind of point (module docstring).

    Attributes
    ----------
    u_basis : tuple of int
        Plant control indices whose columns of the control map ``W_u`` are kept.
    u_coef : fmpq_mat
        ``F`` (``len(u_basis)`` x candidate controls) with ``W_u = W_u[:, u_basis] F``.
    y_basis : tuple of int
        Plant measurement indices whose rows of the measurement map ``W_y`` are kept.
    y_coef : fmpq_mat
        ``G`` (candidate measurements x ``len(y_basis)``) with ``W_y = G W_y[y_basis, :]``.

    The candidates are every control and measurement, or for the DC floor the free ones (not
    in an integral loop), in increasing index order.
    """

    u_basis: tuple[int, ...]
    u_coef: fmpq_mat
    y_basis: tuple[int, ...]
    y_coef: fmpq_mat


@dataclass(frozen=True, eq=False)
class Point:
    """Ball enclosures of ``P11`` (all z x all w), ``P12`` (z x kept u), ``P21`` (kept y x w)."""

    P11: acb_mat
    P12: acb_mat
    P21: acb_mat
    u_kept: tuple[int, ...]
    y_kept: tuple[int, ...]
    E: acb_mat | None = None       # exact merge of disturbances: P21 = L E (see merge_columns)
    L: acb_mat | None = None
    merge: Merge | None = None     # the control / measurement bases kept (u_kept, y_kept)


# ---------------------------------------------------------------------- ball helpers
def to_acb(a: np.ndarray) -> acb_mat:
    """Exact complex ball matrix of a float or complex array (at the current precision)."""
    a = np.asarray(a)
    r, c = a.shape
    if r * c == 0:
        return acb_mat(r, c)
    if np.iscomplexobj(a):
        return acb_mat([[acb(float(x.real), float(x.imag)) for x in row] for row in a])
    return acb_mat(exact.arb_matrix(np.asarray(a, dtype=float)))


def acb_to_numpy(m: acb_mat) -> np.ndarray:
    """Midpoints of a complex ball matrix as a numpy array (for floating-point work only)."""
    r, c = m.nrows(), m.ncols()
    out = np.zeros((r, c), dtype=complex)
    for i in range(r):
        for j in range(c):
            e = m[i, j]
            out[i, j] = complex(float(e.real.mid()), float(e.imag.mid()))
    return out


def _sub(m: acb_mat, rows: Sequence[int] | None, cols: Sequence[int] | None) -> acb_mat:
    rows = range(m.nrows()) if rows is None else rows
    cols = range(m.ncols()) if cols is None else cols
    rows, cols = list(rows), list(cols)
    out = acb_mat(len(rows), len(cols))
    for a, i in enumerate(rows):
        for b, j in enumerate(cols):
            out[a, b] = m[i, j]
    return out


def _herm(m: acb_mat) -> acb_mat:
    return m.conjugate().transpose()


def _eye(n: int) -> acb_mat:
    out = acb_mat(n, n)
    for i in range(n):
        out[i, i] = 1
    return out


def _norm2(entries) -> arb:
    total = arb(0)
    for e in entries:
        total += abs(e) ** 2
    return total.sqrt()


def _mul(a: acb_mat, b: acb_mat) -> acb_mat:
    if a.ncols() == 0:
        return acb_mat(a.nrows(), b.ncols())
    return a * b


# ---------------------------------------------------------------------- the plant at a point
def merge_columns(W: np.ndarray) -> tuple[list[int], fmpq_mat]:
    """Exact factorization ``W = W[:, basis] E`` by proportional columns.

    A column that is zero gets a zero column of ``E``; a column that is an exact rational
    multiple ``c`` of an earlier basis column ``b`` gets ``E[b, k] = c``; every other column
    joins the basis. Used on ``[B1; D21]``: then ``P21 = P21[:, basis] E`` at every point.
    """
    W = np.asarray(W, dtype=float)
    cols = [[exact.to_fmpq(x) for x in W[:, k]] for k in range(W.shape[1])]
    basis: list[int] = []
    coef: list[tuple[int, int, fmpq]] = []
    for k, col in enumerate(cols):
        if not any(col):
            continue
        for bi, b in enumerate(basis):
            ref = cols[b]
            i0 = next(i for i, x in enumerate(ref) if x != 0)
            c = col[i0] / ref[i0]
            if all(x == c * y for x, y in zip(col, ref)):
                coef.append((bi, k, c))
                break
        else:
            coef.append((len(basis), k, fmpq(1)))
            basis.append(k)
    E = fmpq_mat(len(basis), W.shape[1])
    for bi, k, c in coef:
        E[bi, k] = c
    return basis, E


def _loop_split(plant: Mapping[str, np.ndarray], integral: tuple[Sequence[int], Sequence[int]]
                ) -> tuple[list[int], list[int], list[int], list[int]]:
    """``(yI, uI, yF, uF)``: the integral loops' signals and the free ones (checked)."""
    yI, uI = list(integral[0]), list(integral[1])
    nu, ny = plant["B2"].shape[1], plant["C2"].shape[0]
    if len(yI) != len(uI) or not yI or len(set(yI)) != len(yI) or len(set(uI)) != len(uI):
        raise PointError(f"integral loops: expected as many distinct measurements as distinct "
                         f"controls (at least one), found y {yI} and u {uI}")
    return (yI, uI, [k for k in range(ny) if k not in yI], [k for k in range(nu) if k not in uI])


def signal_maps(plant: Mapping[str, np.ndarray], omega: float,
                integral: tuple[Sequence[int], Sequence[int]] | None = None
                ) -> tuple[list[int], np.ndarray, list[int], np.ndarray]:
    """``(u candidates, W_u, y candidates, W_y)``: the control and measurement maps of the
    point's kind (module docstring); column ``k`` of ``W_u`` belongs to control
    ``u candidates[k]``, row ``k`` of ``W_y`` to measurement ``y candidates[k]``."""
    B2, C2, D12, D21 = plant["B2"], plant["C2"], plant["D12"], plant["D21"]
    if integral is not None:
        yI, uI, yF, uF = _loop_split(plant, integral)
        D22 = plant["D22"]
        return (uF, np.vstack([B2[:, uF], D12[:, uF], D22[np.ix_(yI, uF)]]),
                yF, np.hstack([C2[yF], D21[yF], D22[np.ix_(yF, uI)]]))
    u_all, y_all = list(range(B2.shape[1])), list(range(C2.shape[0]))
    if math.isinf(omega) or plant["A"].shape[0] == 0:
        return u_all, np.asarray(D12, dtype=float), y_all, np.asarray(D21, dtype=float)
    return u_all, np.vstack([B2, D12]), y_all, np.hstack([C2, D21])


def _column_basis(W: np.ndarray) -> tuple[list[int], fmpq_mat]:
    """``(pivots, F)`` with ``W = W[:, pivots] F`` exactly (reduced row echelon form)."""
    r, c = W.shape
    if r == 0 or c == 0:
        return [], fmpq_mat(0, c)
    R, rank = exact.fmpq_matrix(W).rref()
    pivots = [next(j for j in range(c) if R[i, j] != 0) for i in range(rank)]
    F = fmpq_mat(rank, c)
    for i in range(rank):
        for j in range(c):
            F[i, j] = R[i, j]
    return pivots, F


def control_merge(plant: Mapping[str, np.ndarray], omega: float,
                  integral: tuple[Sequence[int], Sequence[int]] | None = None) -> Merge:
    """The exact control and measurement bases of the point's kind (module docstring)."""
    uc, Wu, yc, Wy = signal_maps(plant, omega, integral)
    pu, F = _column_basis(Wu)
    py, Gt = _column_basis(Wy.T)
    return Merge(tuple(uc[k] for k in pu), F, tuple(yc[k] for k in py), Gt.transpose())


def check_merge(plant: Mapping[str, np.ndarray], omega: float,
                integral: tuple[Sequence[int], Sequence[int]] | None, merge: Merge
                ) -> str | None:
    """None when ``merge`` is an exact factorization of the point's control and measurement
    maps (``W_u = W_u[:, u_basis] F``, ``W_y = G W_y[y_basis, :]``, bases among the
    candidates and distinct); else what is wrong. Exact rational arithmetic."""
    uc, Wu, yc, Wy = signal_maps(plant, omega, integral)
    for name, basis, cands in (("control", merge.u_basis, uc), ("measurement", merge.y_basis,
                                                                 yc)):
        if len(set(basis)) != len(basis) or not set(basis) <= set(cands):
            return (f"the {name} basis {list(basis)} is not a set of distinct {name}s among "
                    f"{cands}")
    F, G = merge.u_coef, merge.y_coef
    if (F.nrows(), F.ncols()) != (len(merge.u_basis), len(uc)):
        return (f"the control coefficients are {F.nrows()}x{F.ncols()}, expected "
                f"{len(merge.u_basis)}x{len(uc)}")
    if (G.nrows(), G.ncols()) != (len(yc), len(merge.y_basis)):
        return (f"the measurement coefficients are {G.nrows()}x{G.ncols()}, expected "
                f"{len(yc)}x{len(merge.y_basis)}")
    Wq = exact.fmpq_matrix(Wu)
    Wb = exact.fmpq_matrix(Wu[:, [uc.index(k) for k in merge.u_basis]])
    if Wq != Wb * F:
        return ("the control map is not its basis columns times the stored coefficients: the "
                "merged controls do not span the range of P12")
    Vq = exact.fmpq_matrix(Wy)
    Vb = exact.fmpq_matrix(Wy[[yc.index(k) for k in merge.y_basis], :])
    if Vq != G * Vb:
        return ("the measurement map is not the stored coefficients times its basis rows: the "
                "merged measurements do not span the row space of P21")
    return None


def _given_merge(plant: Mapping[str, np.ndarray], omega: float,
                 integral: tuple[Sequence[int], Sequence[int]] | None,
                 merge: Merge | None) -> Merge:
    if merge is None:
        return control_merge(plant, omega, integral)
    problem = check_merge(plant, omega, integral, merge)
    if problem:
        raise MergeError(problem)
    return merge


def plant_point(plant: Mapping[str, np.ndarray], omega: float,
                integral: tuple[Sequence[int], Sequence[int]] | None = None,
                merge: Merge | None = None) -> Point:
    """Enclose ``P11, P12, P21`` at ``omega`` (rad/s, ``inf`` allowed) or the DC floor.

    ``plant`` holds the float blocks ``A, B1, B2, C1, C2, D11, D12, D21, D22``. ``integral``
    (only with ``omega = 0``) is ``(y indices, u indices)`` of the integral loops. ``P12`` and
    ``P21`` keep the basis controls and measurements of ``merge`` (default
    :func:`control_merge`; a given one is re-checked by :func:`check_merge`, else
    :class:`MergeError`). Runs at the current python-flint precision. Raises
    :class:`PointError` when a matrix that must be inverted cannot be proven nonsingular.
    """
    A, B1, B2 = plant["A"], plant["B1"], plant["B2"]
    C1, C2 = plant["C1"], plant["C2"]
    D11, D12, D21, D22 = plant["D11"], plant["D12"], plant["D21"], plant["D22"]
    n = A.shape[0]
    if integral is None and (math.isnan(omega) or omega < 0):
        raise PointError(f"expected a frequency >= 0 or inf, found {omega!r}")
    mg = _given_merge(plant, omega, integral, merge)
    if integral is not None:
        return _dc_floor_point(plant, integral, mg)
    if math.isinf(omega) or n == 0:
        P = to_acb(np.block([[D11, D12], [D21, D22]]))
    else:
        lhs = -to_acb(A)
        jw = acb(0, arb(exact.to_fmpq(omega)))
        for i in range(n):
            lhs[i, i] = lhs[i, i] + jw
        try:
            X = lhs.solve(to_acb(np.hstack([B1, B2])))
        except ZeroDivisionError as exc:
            raise PointError(f"j*{omega!r} I - A cannot be proven nonsingular (a pole on or too "
                             "near the imaginary axis at this frequency)") from exc
        P = to_acb(np.vstack([C1, C2])) * X + to_acb(np.block([[D11, D12], [D21, D22]]))
    nz, nw = C1.shape[0], B1.shape[1]
    uk, yk = list(mg.u_basis), list(mg.y_basis)
    if math.isinf(omega) or n == 0:   # only the feedthrough acts
        basis, E = merge_columns(D21)
    else:
        basis, E = merge_columns(np.vstack([B1, D21]))
    P21 = _sub(P, [nz + k for k in yk], range(nw))
    return Point(_sub(P, range(nz), range(nw)), _sub(P, range(nz), [nw + k for k in uk]),
                 P21, tuple(uk), tuple(yk), acb_mat(arb_mat(E)), _sub(P21, None, basis), mg)


def _dc_floor_point(plant: Mapping[str, np.ndarray],
                    integral: tuple[Sequence[int], Sequence[int]], mg: Merge) -> Point:
    A, B1, B2 = plant["A"], plant["B1"], plant["B2"]
    C1, C2 = plant["C1"], plant["C2"]
    D11, D12, D21, D22 = plant["D11"], plant["D12"], plant["D21"], plant["D22"]
    yI, uI, yF, uF = _loop_split(plant, integral)
    R = np.block([[A, B2[:, uI]], [C2[yI], D22[np.ix_(yI, uI)]]])
    rhs = -np.block([[B1, B2[:, uF]], [D21[yI], D22[np.ix_(yI, uF)]]])
    try:
        X = to_acb(R).solve(to_acb(rhs))
    except ZeroDivisionError as exc:
        raise PointError("the DC floor needs the matrix [[A, B2_I], [C2_I, D22_II]] to be "
                         "nonsingular (a unique steady state with the integrated measurements "
                         "at zero); it could not be proven nonsingular") from exc
    out_c = np.block([[C1, D12[:, uI]], [C2[yF], D22[np.ix_(yF, uI)]]])
    out_d = np.block([[D11, D12[:, uF]], [D21[yF], D22[np.ix_(yF, uF)]]])
    G = to_acb(out_c) * X + to_acb(out_d)
    nz, nw = C1.shape[0], B1.shape[1]
    # the free controls and measurements kept are the merge's bases (signal_maps: the columns
    # of [B2_F; D12_F; D22_IF] and the rows of [C2_F, D21_F, D22_FI])
    uk, yk = list(mg.u_basis), list(mg.y_basis)
    cu = [nw + uF.index(k) for k in uk]
    ry = [nz + yF.index(k) for k in yk]
    # each column of G21 is one fixed linear map of the same column of [B1; D21]
    basis, E = merge_columns(np.vstack([B1, D21]))
    P21 = _sub(G, ry, range(nw))
    return Point(_sub(G, range(nz), range(nw)), _sub(G, range(nz), cu), P21, tuple(uk),
                 tuple(yk), acb_mat(arb_mat(E)), _sub(P21, None, basis), mg)

def restrict(point: Point, u_pos: Sequence[int] | None, y_pos: Sequence[int] | None) -> Point:
    """The point with only the kept controls at positions ``u_pos`` (columns of ``P12``) and
    measurements at ``y_pos`` (rows of ``P21``); None keeps them all. A bound proven on it
    holds for the plant only if those columns and rows span ``P12`` and ``P21`` exactly,
    which the caller must have proven (:func:`.rank.check_dual_basis`)."""
    P12, P21, L = point.P12, point.P21, point.L
    uk, yk = point.u_kept, point.y_kept
    if u_pos is not None:
        P12, uk = _sub(P12, None, u_pos), tuple(uk[i] for i in u_pos)
    if y_pos is not None:
        P21, yk = _sub(P21, y_pos, None), tuple(yk[i] for i in y_pos)
        L = None if L is None else _sub(L, y_pos, None)
    return Point(point.P11, P12, P21, uk, yk, point.E, L, point.merge)


# ---------------------------------------------------------------------- Parrott
def _projector(M: acb_mat) -> acb_mat:
    """``I - M (M^H M)^{-1} M^H`` (exact projector onto range(M)^perp; M of full column rank)."""
    m = M.nrows()
    if M.ncols() == 0:
        return _eye(m)
    MH = _herm(M)
    try:
        K = (MH * M).solve(MH)
    except ZeroDivisionError as exc:
        raise PointError("the control or measurement block is not proven of full rank at "
                         "this point (no exact projector)") from exc
    return _eye(m) - M * K


def parrott_bound(point: Point, z: Sequence[int], w: Sequence[int], side: str,
                  vector: np.ndarray, basis: Sequence[int] | None = None) -> arb:
    """Ball whose lower end is a proven lower bound of ``min_Q ||T_j||`` (module docstring).

    ``side`` "left" uses ``v`` (``len(w)`` entries) in ``||Pi_L P11_j v|| / ||v||``; "right"
    uses ``u`` (``len(z)`` entries) in ``||u^H P11_j Pi_R|| / ||u||``. ``basis`` (positions
    among the point's kept controls for "left", kept measurements for "right") builds the
    projector from those columns of ``P12_j`` (rows of ``P21_j``) only: the bound then holds
    only if they span the whole block exactly, which the caller must have proven
    (:func:`.rank.check_rank_basis`).
    """
    if basis is not None and side == "right-merged":
        raise OptionError("parrott_bound: a basis goes with side 'left' or 'right'")
    P11 = _sub(point.P11, z, w)
    vec = np.asarray(vector, dtype=complex).reshape(-1)
    if side == "left":
        if vec.size != len(w):
            raise DimensionError(f"parrott_bound: expected a vector of {len(w)} entries, found "
                                 f"{vec.size}")
        Pi = _projector(_sub(point.P12, z, basis))
        v = to_acb(vec.reshape(-1, 1))
        Mv = Pi * (P11 * v) if len(w) else acb_mat(len(z), 1)
        num = _norm2(Mv.entries())
    elif side in ("right", "right-merged"):
        if vec.size != len(z):
            raise DimensionError(f"parrott_bound: expected a vector of {len(z)} entries, found "
                                 f"{vec.size}")
        if side == "right":
            Pi = _projector(_herm(_sub(point.P21, basis, w)))
        else:   # P21_j = L E_j: null(E_j) lies in null(P21_j); E_j's nonzero rows are exact
            Ej = _sub(point.E, None, w)
            rows = [i for i in range(Ej.nrows()) if any(Ej[i, k] != 0 for k in range(len(w)))]
            Pi = _projector(_herm(_sub(Ej, rows, None)))
        v = to_acb(vec.reshape(1, -1))
        uM = (v.conjugate() * P11) * Pi if len(z) else acb_mat(1, len(w))
        num = _norm2(uM.entries())
    else:
        raise OptionError(f"parrott_bound: side must be 'left', 'right' or 'right-merged', "
                          f"found {side!r}")
    den = _norm2(v.entries())
    if not den > 0:
        raise OptionError("parrott_bound: the vector must be nonzero")
    return num / den


# ---------------------------------------------------------------------- dual certificate
def nuclear_upper(Z: acb_mat) -> arb:
    """A proven upper bound (as an exact ball) of the nuclear norm of the matrix inside ``Z``.

    With the float SVD ``U S V^H`` of the midpoint: ``||Z||_* <= sum_i s_i ||u_i|| ||v_i|| +
    sqrt(min(r, c)) ||Z - U S V^H||_F`` (triangle inequality; ``||E||_* <= sqrt(rank) ||E||_F``).
    """
    r, c = Z.nrows(), Z.ncols()
    if r * c == 0:
        return arb(0)
    mid = acb_to_numpy(Z)
    U, s, Vh = np.linalg.svd(mid, full_matrices=False)
    Ub, Vb = to_acb(U), to_acb(Vh.conj().T)
    Sb = to_acb(np.diag(s).astype(complex))
    E = Z - Ub * Sb * _herm(Vb)
    total = arb(0)
    for i in range(len(s)):
        total += arb(float(s[i])) * _norm2(_sub(Ub, None, [i]).entries()) * _norm2(
            _sub(Vb, None, [i]).entries())
    total += arb(min(r, c)).sqrt() * _norm2(E.entries())
    return arb(total.upper())


def _zero_col(M: acb_mat, j: int) -> bool:
    """Column ``j`` of the ball matrix is exactly zero (every entry the exact ball 0)."""
    return all(M[i, j] == 0 for i in range(M.nrows()))


def _zero_row(M: acb_mat, i: int) -> bool:
    """Row ``i`` of the ball matrix is exactly zero."""
    return all(M[i, j] == 0 for j in range(M.ncols()))


def dual_bound(point: Point, channels: Sequence[tuple[Sequence[int], Sequence[int]]],
               Z: Sequence[np.ndarray], merged: bool = False) -> arb:
    """Ball whose lower end is a proven lower bound of ``min_Q max_j ||T_j||``.

    ``channels`` are ``(z indices, w indices)``; ``Z[j]`` is a complex float matrix of shape
    ``(len(z_j), len(w_j))``. With ``merged``, the stronger constraint
    ``sum_j P12_j^H Z_j E_j^H = 0`` is imposed instead (``P21_j = L E_j`` exactly, so it implies
    the original one; it has fewer equations when disturbances enter along common
    directions). Raises :class:`PointError` if the projection's system cannot be proven
    nonsingular, ``ValueError`` for wrong shapes.
    """
    if len(Z) != len(channels):
        raise DimensionError(f"dual_bound: expected {len(channels)} dual matrices, found {len(Z)}")
    nu, ny = point.P12.ncols(), point.P21.nrows()
    right = point.P21
    if merged:
        if point.E is None:
            raise OptionError("dual_bound: this point has no disturbance merge")
        right, ny = point.E, (point.E.nrows() if ny else 0)
    P11s, P12s, P21s, Zs = [], [], [], []
    for (z, w), Zj in zip(channels, Z):
        Zj = np.asarray(Zj, dtype=complex)
        if Zj.shape != (len(z), len(w)):
            raise DimensionError(f"dual_bound: expected a {len(z)}x{len(w)} dual matrix, found "
                                 f"{Zj.shape}")
        P11s.append(_sub(point.P11, z, w))
        P12s.append(_sub(point.P12, z, None))
        P21s.append(_sub(right, None, w))
        Zs.append(to_acb(Zj))
    if nu and ny:
        R = acb_mat(nu, ny)
        As, Bs = [], []
        for P12, P21, Zj in zip(P12s, P21s, Zs):
            if Zj.nrows() and Zj.ncols():
                R = R + _herm(P12) * Zj * _herm(P21)
            As.append(_mul(_herm(P12), P12))
            Bs.append(_mul(P21, _herm(P21)))
        # unknowns Y[a, b] that no channel couples (for every j, column a of P12_j or row b of
        # P21_j is exactly zero) meet structurally zero equations (R[a, b] = 0 too): they are
        # dropped, so a controller entry that reaches no channel does not make the system
        # singular (ELMO: the hub torque against the tip-torque direction, which only the
        # voltage channels see)
        pairs = [(a, b) for a in range(nu) for b in range(ny)
                 if any(not _zero_col(P12, a) and not _zero_row(P21, b)
                        for P12, P21 in zip(P12s, P21s))]
        N = len(pairs)
        big = acb_mat(N, N)
        for i, (a, b) in enumerate(pairs):
            for k, (c, d) in enumerate(pairs):
                acc = acb(0)
                for Aj, Bj in zip(As, Bs):
                    acc += Aj[a, c] * Bj[d, b]
                big[i, k] = acc
        rv = acb_mat(N, 1)
        for i, (a, b) in enumerate(pairs):
            rv[i, 0] = R[a, b]
        try:
            yv = big.solve(rv) if N else acb_mat(0, 1)
        except ZeroDivisionError as exc:
            raise PointError("the dual projection's system (sum_j P12_j^H P12_j Y P21_j "
                             "P21_j^H) cannot be proven nonsingular at this point") from exc
        Y = acb_mat(nu, ny)
        for i, (a, b) in enumerate(pairs):
            Y[a, b] = yv[i, 0]
        Zs = [Zj - _mul(_mul(P12, Y), P21) for P12, P21, Zj in zip(P12s, P21s, Zs)]
    num = arb(0)
    for P11, Zj in zip(P11s, Zs):
        for e, p in zip(Zj.entries(), P11.entries()):
            num += (e.conjugate() * p).real
    den = arb(0)
    for Zj in Zs:
        den += nuclear_upper(Zj)
    if not (den > 0 and num.lower() > 0):
        return arb(0)
    return arb(num.lower()) / den

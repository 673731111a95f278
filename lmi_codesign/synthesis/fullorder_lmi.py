"""Elimination LMIs of the full-order H-infinity problem in Finsler form, with dual checks.

Gahinet & Apkarian (IJRNC 4(4), 1994, Theorem 4.3): an internally stabilizing controller of
some finite order with ``||T_zw|| < gamma`` exists iff there are symmetric ``R, S`` with

* (X) ``N_12^T M_1(R, gamma) N_12 < 0``, ``M_1 = [[AR + RA', RC1', B1], [C1R, -gI, D11],
  [B1', D11', -gI]]``, ``N_12`` a basis of the null space of ``b' = [B2', D12', 0]``;
* (Y) ``N_21^T M_2(S, gamma) N_21 < 0``, ``M_2 = [[A'S + SA, SB1, C1'], [B1'S, -gI, D11'],
  [C1, D11, -gI]]``, ``N_21`` a basis of the null space of ``c' = [C2, D21, 0]``;
* (C) ``[[R, I], [I, S]] >= 0``.

Finsler's lemma (e.g. Skelton, Iwasaki & Grigoriadis, *A Unified Algebraic Approach to Linear
Control Design*, 1998, Lemma 2.3.9: ``N' M N < 0`` iff ``M - sigma b b' < 0`` for some real
``sigma``) replaces each projection by one scalar multiplier. The projected form is dense in
``R``/``S`` (``N_12`` mixes all states); the Finsler form keeps the sparsity of a modal ``A``
(:mod:`.modal`), which is what makes 50-state flexible plants solvable in seconds.

Relaxations (each a lower bound of ``gamma_full``, because (C) implies ``R > 0`` and
``S > 0``): "X" = (X) with ``R >= 0`` (the full-information problem), "Y" = (Y) with
``S >= 0`` (the full-control / output-estimation problem); "full" = (X), (Y), (C).

Dual value. With multipliers ``Z_i >= 0`` of the constraints ``G_i(v) >= 0`` (``v`` = all
primal variables, ``G_1 = -M_1 + sigma_1 b b'``, ...), the Lagrangian
``l(v) = gamma - sum_i <Z_i, G_i(v)>`` is affine, ``l(v) = l_0 + <grad, v>``; every point
feasible for the *strict* LMIs has ``gamma >= l(v)``, so ``l_0`` is a lower bound of the
infimum whenever ``grad = 0`` (dual feasibility). A solver's multipliers satisfy
``grad = 0`` only approximately; :func:`solve_conditions` reports ``l_0`` and
``<grad, v*>`` at the solver's primal point (the part of the primal-dual gap that comes from
dual infeasibility) so that the caller can refuse a dual value that is not supported.
The margin ``eps`` of the computed constraints (``G_i >= eps I``) is not part of ``l_0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from ..lmi.solve import solve_detailed
from .affine_lft import jacobi_max_eig
from .fullorder import _lmis, ga_data
from ..tolerances import TINY
from .tolerances import FINSLER_MARGIN, FULL_RTOL, PSD_CHECK_TOL

__all__ = ["LmiSolution", "solve_conditions", "CONDITIONS"]

CONDITIONS = ("X", "Y", "full")


@dataclass(frozen=True, eq=False)
class LmiSolution:
    """One solve of the Finsler-form elimination LMIs (in the data it was given).

    Attributes
    ----------
    which : {"X", "Y", "full"}
    status : str
        Solver status (only "optimal" is accepted by callers).
    gamma : float or None
        Primal value.
    dual : float or None
        ``l_0``, the Lagrangian at the origin with the solver's multipliers.
    dual_gap_infeasible : float or None
        ``<grad, v*>`` (see the module docstring), relative to ``gamma``.
    dual_psd : float or None
        Smallest eigenvalue of the multipliers relative to their largest (``>= -1e-8``
        expected).
    attained : bool
        The primal point passes a floating-point check of its LMIs at ``gamma (1 + rtol)``.
    time_s : float
    """

    which: str
    status: str
    gamma: float | None
    dual: float | None = None
    dual_gap_infeasible: float | None = None
    dual_psd: float | None = None
    attained: bool = False
    time_s: float = 0.0
    values: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "optimal" and self.gamma is not None


def _mats(data, R, S, g, s1, s2):
    """``(G_1, G_2)`` (``>= 0`` form) for numpy or cvxpy arguments (None: not built)."""
    A, B1, B2, C1, C2, D11, D12, D21 = data
    nz, nw = C1.shape[0], B1.shape[1]
    is_np = not isinstance(g, cp.Expression)
    bmat = np.block if is_np else cp.bmat
    out = []
    if R is not None:
        b = np.vstack([B2, D12, np.zeros((nw, B2.shape[1]))])
        M1 = bmat([[A @ R + R @ A.T, R @ C1.T, B1], [C1 @ R, -g * np.eye(nz), D11],
                   [B1.T, D11.T, -g * np.eye(nw)]])
        G1 = -M1 + s1 * (b @ b.T)
        out.append(0.5 * (G1 + G1.T))
    else:
        out.append(None)
    if S is not None:
        c = np.vstack([C2.T, D21.T, np.zeros((nz, C2.shape[0]))])
        M2 = bmat([[A.T @ S + S @ A, S @ B1, C1.T], [B1.T @ S, -g * np.eye(nw), D11.T],
                   [C1, D11, -g * np.eye(nz)]])
        G2 = -M2 + s2 * (c @ c.T)
        out.append(0.5 * (G2 + G2.T))
    else:
        out.append(None)
    return out


def _coupling(R, S, n):
    if isinstance(R, np.ndarray):
        return np.block([[R, np.eye(n)], [np.eye(n), S]])
    L = cp.bmat([[R, np.eye(n)], [np.eye(n), S]])
    return 0.5 * (L + L.T)


def _lagrangian(data, which, duals, v):
    """``l(v) = gamma - sum <Z_i, G_i(v)>`` (numpy, v = dict of primal values)."""
    n = data[0].shape[0]
    G1, G2 = _mats(data, v.get("R"), v.get("S"), v["g"], v.get("s1", 0.0), v.get("s2", 0.0))
    val = v["g"]
    if G1 is not None:
        val -= float(np.sum(duals["G1"] * G1))
    if G2 is not None:
        val -= float(np.sum(duals["G2"] * G2))
    if which == "full":
        val -= float(np.sum(duals["C"] * _coupling(v["R"], v["S"], n)))
    elif which == "X":
        val -= float(np.sum(duals["C"] * v["R"]))
    else:
        val -= float(np.sum(duals["C"] * v["S"]))
    return val


def _projected_check(data, which, R, S, gamma) -> bool:
    """Floating-point check of the projected LMIs (and ``R, S >= 0`` or coupling) at gamma."""
    n = data[0].shape[0]
    N12, N21 = ga_data(data)
    Rm = R if R is not None else np.zeros((n, n))
    Sm = S if S is not None else np.zeros((n, n))
    L1, L2, L3 = _lmis(data, Rm, Sm, gamma, N12, N21)
    tests = ([L1] if which in ("X", "full") else []) + ([L2] if which in ("Y", "full") else [])
    if not all(jacobi_max_eig(L) < 0.0 for L in tests if L.shape[0]):
        return False
    P = 0.5 * (L3 + L3.T) if which == "full" else (Rm if which == "X" else Sm)
    ev = np.linalg.eigvalsh(P)
    return bool(ev[0] >= -PSD_CHECK_TOL * max(float(ev[-1]), 1.0))


def solve_conditions(data, which: str, *, margin: float = FINSLER_MARGIN,
                     rtol: float = FULL_RTOL,
                     time_limit: float | None = None, solver: str = "CLARABEL",
                     solver_options: dict | None = None) -> LmiSolution:
    """``min gamma`` subject to the ``which`` conditions (module docstring), Finsler form.

    ``data = (A, B1, B2, C1, C2, D11, D12, D21)``, ideally with a modal (sparse) ``A``.
    """
    if which not in CONDITIONS:
        raise ValueError(f"full-order LMIs: expected which in {CONDITIONS}, found {which!r}")
    A = data[0]
    n = A.shape[0]
    g = cp.Variable()
    R = cp.Variable((n, n), symmetric=True) if which in ("X", "full") else None
    S = cp.Variable((n, n), symmetric=True) if which in ("Y", "full") else None
    s1 = cp.Variable() if R is not None else None
    s2 = cp.Variable() if S is not None else None
    G1, G2 = _mats(data, R, S, g, s1, s2)
    cons, keys = [], []
    for key, G in (("G1", G1), ("G2", G2)):
        if G is not None:
            cons.append(G >> margin * np.eye(G.shape[0]))
            keys.append(key)
    if which == "full":
        cons.append(_coupling(R, S, n) >> 0)
    else:
        cons.append((R if R is not None else S) >> 0)
    keys.append("C")
    prob = cp.Problem(cp.Minimize(g), cons)
    out = solve_detailed(prob, solver, time_limit=time_limit, **(solver_options or {}))
    if not out.ok or g.value is None:
        return LmiSolution(which, out.status.value, None, time_s=out.time_s)
    v = {"g": float(g.value)}
    for name, var in (("R", R), ("S", S), ("s1", s1), ("s2", s2)):
        if var is not None:
            val = np.asarray(var.value, dtype=float)
            v[name] = 0.5 * (val + val.T) if val.ndim == 2 else float(val)
    # floating-point check of the primal point a hair above its value, in the *projected*
    # form (no multiplier sigma: the Finsler form's sigma b b' dominates the rounding)
    attained = _projected_check(data, which, v.get("R"), v.get("S"), v["g"] * (1.0 + rtol))
    # dual value and its consistency (PSD relative to the largest multiplier: they share the
    # normalization tr(E Z) = 1, and a near-zero multiplier is mostly rounding)
    duals = {}
    try:
        for key, cn in zip(keys, cons):
            Z = np.asarray(cn.dual_value, dtype=float)
            duals[key] = 0.5 * (Z + Z.T)
    except (TypeError, ValueError):
        duals = {}
    psd = math.inf
    if duals:
        evs = [np.linalg.eigvalsh(Z) for Z in duals.values() if Z.size]
        top = max(float(e[-1]) for e in evs)
        psd = min(float(e[0]) for e in evs) / max(top, TINY)
    dual = gap_inf = None
    if duals:
        zero = {"g": 0.0, "R": None if R is None else np.zeros((n, n)),
                "S": None if S is None else np.zeros((n, n)), "s1": 0.0, "s2": 0.0}
        dual = _lagrangian(data, which, duals, zero)
        at = _lagrangian(data, which, duals, v)
        gap_inf = (at - dual) / max(abs(v["g"]), TINY)
    return LmiSolution(which, out.status.value, v["g"], dual, gap_inf,
                       None if psd == math.inf else psd, bool(attained), out.time_s,
                       values={"sigma1": v.get("s1"), "sigma2": v.get("s2"),
                               "P_max": max(float(np.max(np.abs(v[k]))) for k in ("R", "S")
                                            if k in v)})

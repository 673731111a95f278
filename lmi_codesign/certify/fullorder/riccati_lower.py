"""Search for a Riccati full-order lower bound (a search aid: the claim rests on
:mod:`.riccati_exact`, checked by the verifier).

Below the float Riccati optimum ``g_r`` (:func:`.controller.riccati_level`) of a regular plant
one of the necessary conditions of the Glover-Doyle theorem fails; on a singular plant with
``D11 = 0``, below one side's float optimum (:func:`one_sided_level`), that side's condition
fails. At the levels ``g_r (1 - eps)``, ``eps`` in :data:`STEPS` (largest level first, then
:data:`REFINE_STEPS` geometric bisection steps), the float stabilizing solutions are computed,
refined by Newton steps on their *exact* residual (the corrections summed exactly), and the
failing condition is read off: ``X`` or ``Y`` indefinite, else the coupling
``rho(X Y) >= g^2`` with ``w = Y v``, ``v`` the top eigenvector of ``X Y`` (for which the
Rayleigh quotient of :mod:`.riccati_exact` equals the top eigenvalue); where a side has no
stabilizing solution and its float Hamiltonian spectrum touches the axis, the axis kind. The
Lyapunov matrix of each enclosure solves ``A0^T P + P A0 = -I`` in floats, with
``kappa = 1/2`` and ``bound`` the power of two above ``2 lambda_max(P)``. This is where the
Farkas route of :mod:`.dual` can stall: a stable invariant zero whose minimal polynomial also
has unstable roots makes every coupled multiplier singular on an irrational subspace (COMPleib
HE5), while the Riccati solutions ``X, Y`` are merely semidefinite there, which costs the
enclosure nothing.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from flint import fmpq

from .. import exact
from . import dual_exact as dx
from . import riccati_exact as rx
from .dual import pow2_scaling

__all__ = ["RiccatiLower", "riccati_lower_bound", "one_sided_level", "STEPS"]

#: Relative steps below the float Riccati optimum, tried in order (largest level first).
STEPS = (1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 0.1)
#: Newton steps on the exact residual before the enclosure (a float solution's residual can
#: be far above what the enclosure tolerates on badly scaled plants).
NEWTON_STEPS = 3
#: Geometric bisection steps between the last step that failed and the first that proved.
REFINE_STEPS = 4
#: Relative width of the bisection for a one-sided float optimum.
BISECTION_RTOL = 1e-10
#: Largest number of level doublings when looking for a level a side passes.
MAX_DOUBLINGS = 60
#: Stability margin of the float test, relative to ``max |A_ij|`` (as in :mod:`.central`).
STABLE_RTOL = 1e-8
#: Relative real part (of the largest eigenvalue modulus) below which a float Hamiltonian
#: eigenvalue counts as on the axis, so that the exact axis check is worth running.
AXIS_RTOL = 1e-6
#: Relative size below which an eigenvalue of ``X`` counts as zero when the kind is chosen.
INDEFINITE_RTOL = 1e-8


@dataclass(frozen=True)
class RiccatiLower:
    """A Riccati lower-bound proof (``level`` None: nothing proven; ``reason`` says why).

    ``scaling`` is the power-of-two scaling ``(state exponents, w, z)``; ``sides`` maps
    ``"X"``/``"Y"`` to :class:`.riccati_exact.SideProof`; ``radii`` the enclosure radii.
    """

    level: float | None
    kind: str | None
    scaling: tuple
    sides: dict
    vector: object
    radii: tuple = ()
    reason: str = ""
    step: float | None = None


def _float(M) -> np.ndarray:
    return exact.fmpq_to_float(M)


def _side(data: tuple, g: fmpq) -> rx.SideProof | None:
    """The enclosure data of one equation (module docstring), or None when the float solution
    fails."""
    Ab, G, Q = rx.are_blocks(*data, g)
    B1, B2, C1 = _float(data[1]), _float(data[2]), _float(data[3])
    D1 = np.hstack([_float(data[4]), _float(data[5])])
    gf = float(g.p) / float(g.q)
    R = D1.T @ D1 - sla.block_diag(gf * gf * np.eye(B1.shape[1]), np.zeros((B2.shape[1],) * 2))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            X = sla.solve_continuous_are(_float(data[0]), np.hstack([B1, B2]), C1.T @ C1, R,
                                         s=C1.T @ D1)
            X = _newton(Ab, G, Q, 0.5 * (X + X.T))
            return None if X is None else _lyapunov(Ab, G, X)
        except (np.linalg.LinAlgError, ValueError):
            return None


def _newton(Ab, G, Q, X: np.ndarray):
    """:data:`NEWTON_STEPS` Newton steps on the exact residual; the float corrections are
    summed exactly (rationals), so the solution can be more accurate than a float matrix
    (near a side's optimum ``X`` is large and a rounded one leaves too large a residual).
    ``(X0 exact, X0 as floats)`` or None."""
    A, Gf = _float(Ab), _float(G)
    Xq = exact.fmpq_matrix(X)
    for _ in range(NEWTON_STEPS):
        F = _float(Ab.transpose() * Xq + Xq * Ab - Xq * G * Xq + Q)
        dX = sla.solve_continuous_lyapunov((A - Gf @ X).T, -F)
        dX = 0.5 * (dX + dX.T)
        if not np.all(np.isfinite(dX)):
            return None
        Xq = Xq + exact.fmpq_matrix(dX)
        X = _float(Xq)
    return Xq, X


def _lyapunov(Ab, G, sol) -> rx.SideProof | None:
    """``P`` with ``A0^T P + P A0 = -I``, ``kappa = 1/2`` and the power-of-two ``bound``."""
    Xq, X = sol
    A0 = _float(Ab) - _float(G) @ X
    if not np.linalg.eigvals(A0).real.max() < 0:
        return None
    P = sla.solve_continuous_lyapunov(A0.T, -np.eye(A0.shape[0]))
    P = 0.5 * (P + P.T)
    top = float(np.linalg.eigvalsh(P).max()) if np.all(np.isfinite(P)) else -1.0
    if not top > 0:
        return None
    k = math.ceil(math.log2(top)) + 1
    bound = fmpq(2) ** k if k >= 0 else fmpq(1, 2 ** -k)
    return rx.SideProof(Xq, exact.fmpq_matrix(P), fmpq(1, 2), bound)


def _looks_on_axis(d: dx.ExactData, side: str, g: fmpq) -> bool:
    """Float test: the side's Hamiltonian has an eigenvalue within :data:`AXIS_RTOL` (relative
    to its largest modulus) of the imaginary axis."""
    Ab, G, Q = (_float(M) for M in rx.are_blocks(*_data(d, side), g))
    ev = np.linalg.eigvals(np.block([[Ab, -G], [-Q, -Ab.T]]))
    scale = max(1.0, float(np.abs(ev).max())) if ev.size else 1.0
    return bool(ev.size and np.abs(ev.real).min() <= AXIS_RTOL * scale)


def _kind(sides: dict):
    """The failing condition read off the float solutions, and its vector."""
    Xf, Yf = (_float(sides[k].X) for k in ("X", "Y"))
    for name, M in (("X_indefinite", Xf), ("Y_indefinite", Yf)):
        w, V = np.linalg.eigh(M)
        if w[0] < -INDEFINITE_RTOL * max(1.0, float(np.abs(w).max())):
            return name, V[:, :1]
    lam, V = np.linalg.eig(Xf @ Yf)
    v = np.real(V[:, [int(np.argmax(lam.real))]])
    return "coupling", Yf @ v


def _data(d: dx.ExactData, side: str) -> tuple:
    return (d.A, d.B1, d.B2, d.C1, d.D11, d.D12) if side == "X" else rx.dual_side(d)


def _attempt(d: dx.ExactData, level: float, prec: int, side: str | None, cache: dict):
    """The check at ``level``: both sides (the kind read off the solutions), or only ``side``
    (``"X"``/``"Y"``: its indefinite kind); ``(check, kind, (sides, vector), why)``."""
    g = exact.to_fmpq(level) * d.factor
    try:
        sides = {k: _side(_data(d, k), g) for k in ((side,) if side else ("X", "Y"))}
    except ValueError:
        return None, None, None, "the Riccati weight is singular"
    missing = [k for k, v in sides.items() if v is None]
    if missing:
        # no stabilizing solution: perhaps the Hamiltonian has an eigenvalue on the axis (the
        # exact check only where the float spectrum shows one)
        k = next((k for k in missing if _looks_on_axis(d, k, g)), None)
        if k is None:
            return None, None, None, "no stabilizing Riccati solution"
        chk = _check(d, level, f"{k}_axis", {}, None, prec, cache)
        return (chk, f"{k}_axis", ({}, None),
                "ok" if chk.ok else "no stabilizing Riccati solution")
    if side is None:
        kind, vec = _kind(sides)
        if kind != "coupling":
            sides = {kind[0]: sides[kind[0]]}
    else:
        kind, vec = f"{side}_indefinite", np.linalg.eigh(_float(sides[side].X))[1][:, :1]
    v = exact.fmpq_matrix(vec)
    chk = _check(d, level, kind, sides, v, prec, cache)
    return chk, kind, (sides, v), "ok" if chk.ok else _why(chk)


def _check(d: dx.ExactData, level: float, kind: str, sides: dict, vector, prec: int,
           cache: dict) -> rx.RiccatiCheck:
    """:func:`.riccati_exact.check_riccati`, with its level-free part
    (:func:`.riccati_exact.applies`: exact zero dynamics, up to 3 s on COMPleib CM1) computed
    once per kind in ``cache``."""
    if kind not in cache:
        cache[kind] = rx.applies(d, kind)
    regular, axis = cache[kind]
    if not (regular and axis):
        return rx.RiccatiCheck(regular, regular and axis, False, False)
    return rx.check_condition(d, exact.to_fmpq(level), kind, sides, vector, prec=prec)


def _why(chk: rx.RiccatiCheck) -> str:
    if not chk.regular:
        return "the theorem's rank conditions fail (D12, D21; D11 = 0 for one side alone)"
    if not chk.axis_free:
        return "an invariant zero on the imaginary axis (the theorem does not apply)"
    if not chk.enclosed:
        return "the stabilizing solutions could not be enclosed"
    return "the failing condition could not be proven"


def riccati_lower_bound(pb: dict, target: float | None, *, prec: int = exact.DEFAULT_PREC,
                        steps: tuple = STEPS, side: str | None = None) -> RiccatiLower:
    """The largest level ``target (1 - eps)``, ``eps`` in ``steps``, proven by
    :func:`.riccati_exact.check_riccati` (module docstring). ``pb``: float plant blocks;
    ``target``: the float Riccati optimum in original units. ``side`` (``"X"``, ``"Y"``):
    only that side's indefinite kind, from the float optimum of that side alone
    (:func:`one_sided_level`; ``target`` is then ignored)."""
    scaling = pow2_scaling(pb)
    d = dx.scaled_data(pb, *scaling)
    ranks = {"X": d.D12.rank() == d.D12.ncols(), "Y": d.D21.rank() == d.D21.nrows()}
    if not all(ranks[k] for k in ((side,) if side else ("X", "Y"))):
        return RiccatiLower(None, None, scaling, {}, None,
                            reason="D12 or D21 is rank deficient")
    if side is not None:
        g1 = one_sided_level(d, side)
        target = None if g1 is None else g1 / float(d.factor)
    if target is None or not (target > 0 and math.isfinite(target)):
        return RiccatiLower(None, None, scaling, {}, None, reason="no Riccati optimum")
    cache: dict = {}          # kind -> rx.applies(d, kind), level-free
    attempt = (lambda eps: _try(d, scaling, target, eps, prec, side, cache))
    best, failed, why = None, None, "no step tried"
    for eps in steps:
        best, why = attempt(eps)
        if best is not None:
            break
        if cache and not any(all(v) for v in cache.values()):
            # the theorem applies to none of the kinds met so far: no level can be proven
            return RiccatiLower(None, None, scaling, {}, None, reason=why)
        failed = eps
    if best is None:
        return RiccatiLower(None, None, scaling, {}, None, reason=why)
    lo, hi = failed, best.step
    for _ in range(REFINE_STEPS if lo is not None else 0):
        mid = math.sqrt(lo * hi)
        got, _ = attempt(mid)
        if got is not None:
            best, hi = got, mid
        else:
            lo = mid
    return best


def _try(d: dx.ExactData, scaling: tuple, target: float, eps: float, prec: int,
         side: str | None, cache: dict):
    """``(RiccatiLower, "ok")`` at ``target (1 - eps)`` when proven, else ``(None, why)``."""
    level = target * (1.0 - eps)          # a float: the level is its exact value
    chk, kind, proof, why = _attempt(d, level, prec, side, cache)
    if chk is None or not chk.ok:
        return None, why
    return RiccatiLower(level, kind, scaling, proof[0], proof[1], chk.radii, "ok", eps), why


def _side_passes(d: dx.ExactData, side: str, g: float) -> bool:
    """Float test at the scaled level ``g``: the side's stabilizing solution exists and is
    semidefinite (:data:`INDEFINITE_RTOL`)."""
    data = tuple(_float(M) for M in _data(d, side))
    A, B1, B2, C1, D11, D12 = data
    B, D1 = np.hstack([B1, B2]), np.hstack([D11, D12])
    R = D1.T @ D1 - sla.block_diag(g * g * np.eye(B1.shape[1]), np.zeros((B2.shape[1],) * 2))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            X = sla.solve_continuous_are(A, B, C1.T @ C1, R, s=C1.T @ D1)
            A0 = A - B @ np.linalg.solve(R, B.T @ X + D1.T @ C1)
        except (np.linalg.LinAlgError, ValueError):
            return False
    scale = max(1.0, float(np.abs(A).max()))
    if not (np.all(np.isfinite(X)) and np.linalg.eigvals(A0).real.max() < -STABLE_RTOL * scale):
        return False
    w = np.linalg.eigvalsh(0.5 * (X + X.T))
    return bool(w[0] >= -INDEFINITE_RTOL * max(1.0, float(np.abs(w).max())))


def one_sided_level(d: dx.ExactData, side: str) -> float | None:
    """The float optimum of one side alone (scaled units): the smallest level at which its
    stabilizing solution is semidefinite, by doubling and bisection (relative
    :data:`BISECTION_RTOL`); None when no level up to ``2^MAX_DOUBLINGS`` passes."""
    hi = 1.0
    for _ in range(MAX_DOUBLINGS):
        if _side_passes(d, side, hi):
            break
        hi *= 2.0
    else:
        return None
    lo = 0.0
    while hi - lo > BISECTION_RTOL * hi:
        mid = 0.5 * (lo + hi)
        if _side_passes(d, side, mid):
            hi = mid
        else:
            lo = mid
    return hi

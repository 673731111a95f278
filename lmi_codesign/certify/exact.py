"""Rigorous arithmetic for certificates: exact rationals, ball matrices, definiteness tests.

This module is deliberately small and imports only numpy and python-flint: the
independent verifier (:mod:`lmi_codesign.certify.verify`) rests on it, so every claim of a
certificate reduces to the few functions below. Data are taken as *exact*: a float64 number is
the rational ``m 2^e`` it denotes (``fmpq``), and every derived matrix is either an exact
``fmpq_mat`` or an ``arb_mat``/``acb_mat`` of balls guaranteed to contain the exact value
(python-flint's Arb, F. Johansson, "Arb: efficient arbitrary-precision midpoint-radius interval
arithmetic", IEEE Trans. Computers 66(8), 2017).

Why this definiteness test
--------------------------
To prove ``S > 0`` for a symmetric matrix ``S`` known as a ball matrix (exact value inside),
:func:`positive_definite` takes a floating-point Cholesky factor ``L`` of the midpoint (after a
diagonal scaling), the floating-point matrix ``X ~ L^{-1}`` and computes ``T = X S X^T`` *in ball
arithmetic*. ``X`` is an arbitrary float matrix (its own rounding does not matter); if the
rigorous upper bound of ``||T - I||_F`` is below 1, then ``T > 0`` (``||T - I||_2 <=
||T - I||_F``), hence ``X`` is nonsingular and ``S > 0`` by Sylvester's law of inertia. When the
bound is not below 1 (``S`` ill-conditioned), the step is repeated on ``T`` (each repetition
reduces ``||T - I||`` by about ``u cond(S)``), up to ``stages`` times. This is the congruence
variant of the verified Cholesky of S. M. Rump, "Verification methods: rigorous results using
floating-point arithmetic", Acta Numerica 19 (2010), section 10.8.

Measured alternatives: an exact fraction-free LU of the integer-scaled
matrix (Sylvester's criterion) costs 0.2-0.4 s at N = 60 and 11 s at N = 130; an interval
Cholesky written in Python over arb is exact-free but loops over N^3/6 ball operations; a float
Cholesky with an a-priori rounding bound is the fastest (< 1 ms) but its proof depends on the
BLAS honouring IEEE rounding for every summation order and on a bound whose derivation must be
audited. The congruence test costs two ``arb_mat`` products (C code; 8 ms at N = 130 and 40 ms
at N = 250 at 128 bits here), is exact-free, independent of how the float factor was obtained,
and its proof fits in the three lines above -- which is what an auditable verifier needs.

The bounded-real test
---------------------
For exact ``(A, B, C, D)``, a float ``gamma > 0`` and a symmetric float ``P``,
:func:`brl_matrix` encloses the gamma-scaled bounded-real matrix

.. math::

    M(P, \\gamma) = \\begin{bmatrix} A^T P + P A + C^T C & P B + C^T D \\\\
                    B^T P + D^T C & D^T D - \\gamma^2 I \\end{bmatrix}.

If ``P > 0`` and ``M < 0`` then ``A`` is Hurwitz (``A^T P + P A < -C^T C <= 0``, Lyapunov) and
``||G||_inf <= gamma``: for ``x = (j w I - A)^{-1} B v``, the quadratic form of ``M`` at
``(x, v) != 0`` equals ``||G(j w) v||^2 - gamma^2 ||v||^2`` (the terms in ``P`` add up to
``2 Re x^H P (A x + B v) = 2 Re(j w x^H P x) = 0``), so it is negative for every ``w``; at
``w = inf`` the (2,2) block gives ``||D|| < gamma``. This is the bounded-real lemma
(K. Zhou, J. C. Doyle, K. Glover, "Robust and Optimal Control", Prentice Hall 1996, Lemma 4.7 and
Corollary 13.24; S. Boyd et al., "Linear Matrix Inequalities in System and Control Theory", SIAM
1994, section 2.7.3) in the form obtained from the standard 3x3 LMI by a Schur complement of its
exactly negative ``-gamma I`` block and a multiplication by ``gamma`` (``P = gamma P_std``).
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from typing import Iterator, Sequence

import numpy as np
from flint import acb, acb_mat, arb, arb_mat, ctx, fmpq, fmpq_mat

from ..errors import ChannelError, DimensionError, OptionError

__all__ = [
    "DEFAULT_PREC",
    "working_precision",
    "to_fmpq",
    "fmpq_matrix",
    "fmpq_to_float",
    "arb_matrix",
    "lower_lft",
    "expand_controller",
    "closed_loop_exact",
    "positive_definite",
    "brl_matrix",
    "brl_holds",
    "exact_sum",
    "gain_lower_bound",
    "proven_unstable",
    "routh_hurwitz",
    "float_below",
]

#: Working precision (bits) of the ball computations.
DEFAULT_PREC = 128


@contextmanager
def working_precision(bits: int) -> Iterator[None]:
    """Temporarily set python-flint's global precision to ``bits`` (restored afterwards)."""
    old = ctx.prec
    ctx.prec = int(bits)
    try:
        yield
    finally:
        ctx.prec = old


# ---------------------------------------------------------------------- exact data
def to_fmpq(x: float) -> fmpq:
    """The exact rational value of a finite float."""
    x = float(x)
    if not math.isfinite(x):
        raise OptionError(f"expected a finite number, found {x}")
    num, den = x.as_integer_ratio()
    return fmpq(num, den)


def fmpq_matrix(a: np.ndarray | Sequence) -> fmpq_mat:
    """Exact rational matrix of a 2-D float array (each entry its exact binary value)."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim != 2:
        raise DimensionError(f"expected a 2-D matrix, found shape {arr.shape}")
    r, c = arr.shape
    return fmpq_mat(r, c, [to_fmpq(x) for x in arr.reshape(-1)])


def fmpq_to_float(m: fmpq_mat) -> np.ndarray:
    """Nearest float64 matrix of an exact rational matrix (for numerical work only)."""
    r, c = m.nrows(), m.ncols()
    out = np.empty((r, c))
    for i in range(r):
        for j in range(c):
            q = m[i, j]
            out[i, j] = int(q.p) / int(q.q)
    return out


def arb_matrix(m: fmpq_mat | np.ndarray) -> arb_mat:
    """Ball enclosure (at the current precision) of an exact rational or float matrix."""
    if isinstance(m, fmpq_mat):
        return arb_mat(m)
    arr = np.asarray(m, dtype=float)
    if arr.size == 0:
        return arb_mat(arr.shape[0], arr.shape[1])
    return arb_mat(arr.tolist())


def _zeros(r: int, c: int) -> fmpq_mat:
    return fmpq_mat(r, c)


def _eye(n: int) -> fmpq_mat:
    m = fmpq_mat(n, n)
    for i in range(n):
        m[i, i] = 1
    return m


def _blocks(rows: list[list[fmpq_mat]]) -> fmpq_mat:
    """Assemble a block matrix from fmpq blocks (row heights and column widths consistent)."""
    heights = [row[0].nrows() for row in rows]
    widths = [b.ncols() for b in rows[0]]
    out = fmpq_mat(sum(heights), sum(widths))
    r0 = 0
    for row, h in zip(rows, heights):
        c0 = 0
        for blk, w in zip(row, widths):
            for i in range(h):
                for j in range(w):
                    out[r0 + i, c0 + j] = blk[i, j]
            c0 += w
        r0 += h
    return out


def lower_lft(A, B1, B2, C1, C2, D11, D12, D21, D22, AK, BK, CK, DK
              ) -> tuple[fmpq_mat, fmpq_mat, fmpq_mat, fmpq_mat]:
    """Exact closed loop ``F_l(P, K)`` of a plant and a controller (all ``fmpq_mat``).

    With ``u = CK xK + DK y``, ``y = C2 x + D21 w + D22 u`` and ``xK' = AK xK + BK y``:
    ``u = M (DK C2 x + CK xK + DK D21 w)`` with ``M = (I - DK D22)^{-1}`` (exact inverse; a
    singular ``I - DK D22`` -- an ill-posed loop -- raises ``ZeroDivisionError``). States are
    ordered plant first, then controller.
    """
    nu = B2.ncols()
    M = _eye(nu) - DK * D22 if nu else _zeros(0, 0)
    Minv = M.inv() if nu else M
    Ux, Uk, Uw = Minv * DK * C2, Minv * CK, Minv * DK * D21
    Yx, Yk, Yw = C2 + D22 * Ux, D22 * Uk, D21 + D22 * Uw
    Acl = _blocks([[A + B2 * Ux, B2 * Uk], [BK * Yx, AK + BK * Yk]])
    Bcl = _blocks([[B1 + B2 * Uw], [BK * Yw]])
    Ccl = _blocks([[C1 + D12 * Ux, D12 * Uk]])
    Dcl = D11 + D12 * Uw
    return Acl, Bcl, Ccl, Dcl


def expand_controller(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray,
                      inputs: Sequence[str], outputs: Sequence[str], y: Sequence[str],
                      u: Sequence[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Controller blocks widened to all plant measurements ``y`` and controls ``u``.

    A controller reading only some measurements (``inputs``, by name) and driving only some
    controls (``outputs``) gets zero columns for the unread measurements and zero rows for the
    undriven controls: exactly the loop that :meth:`lmi_codesign.plants.Plant.closed_loop`
    closes. Raises ``ValueError`` for a name that is not a plant signal.
    """
    yi = {name: k for k, name in enumerate(y)}
    ui = {name: k for k, name in enumerate(u)}
    missing = [n for n in inputs if n not in yi] + [n for n in outputs if n not in ui]
    if missing:
        raise ChannelError(f"controller signals {missing} are not plant measurements {list(y)} "
                           f"or controls {list(u)}")
    nk = a.shape[0]
    B = np.zeros((nk, len(y)))
    C = np.zeros((len(u), nk))
    D = np.zeros((len(u), len(y)))
    for j, name in enumerate(inputs):
        B[:, yi[name]] = b[:, j]
    for i, name in enumerate(outputs):
        C[ui[name], :] = c[i, :]
        for j, name_in in enumerate(inputs):
            D[ui[name], yi[name_in]] = d[i, j]
    return np.array(a, dtype=float), B, C, D


def closed_loop_exact(plant: dict[str, np.ndarray], K: tuple[np.ndarray, ...]
                      ) -> tuple[fmpq_mat, fmpq_mat, fmpq_mat, fmpq_mat]:
    """Exact ``F_l(P, K)`` from float plant blocks ``A..D22`` and widened controller blocks."""
    keys = ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")
    blocks = [fmpq_matrix(plant[k]) for k in keys] + [fmpq_matrix(M) for M in K]
    return lower_lft(*blocks)


# ---------------------------------------------------------------------- definiteness
def _midpoint(m: arb_mat) -> np.ndarray:
    r, c = m.nrows(), m.ncols()
    vals = [float(e.mid()) for e in m.entries()]
    return np.array(vals, dtype=float).reshape(r, c)


def _frobenius_sq_upper(m: arb_mat) -> arb:
    total = arb(0)
    for e in m.entries():
        u = abs(e).upper()
        total += u * u
    return total


def _lower_inverse(L: np.ndarray) -> np.ndarray:
    """``L^{-1}`` of a lower-triangular float matrix by forward substitution (numpy only).

    Any float matrix ``X`` makes the congruence test sound; this one is close to ``L^{-1}``
    so that ``X S X^T`` is close to the identity. Row ``i`` of ``X`` solves
    ``L[i, :i] X[:i] + L[i, i] X[i] = e_i``.
    """
    n = L.shape[0]
    X = np.zeros((n, n))
    for i in range(n):
        row = -(L[i, :i] @ X[:i]) if i else np.zeros(n)
        row[i] += 1.0
        X[i] = row / L[i, i]
    return X


def positive_definite(S: arb_mat, stages: int = 3, congruence: np.ndarray | None = None
                      ) -> bool:
    """Rigorous test that the exact symmetric matrix enclosed by ``S`` is positive definite.

    Returns ``True`` only when proven (see the module docstring); ``False`` means *not proven*
    (the matrix may still be definite, e.g. too ill-conditioned at this precision). The exact
    matrix must be symmetric; ``S`` itself may be a non-symmetric enclosure of it.

    ``congruence`` is an optional square float matrix ``G`` (taken as exact): the test is then
    run on ``G^T S G`` (computed in ball arithmetic). This is sound for *any* ``G``: if
    ``G^T S G > 0`` then ``G x != 0`` for every ``x != 0`` (``G`` is nonsingular), and
    ``S > 0`` by Sylvester's law of inertia. A good ``G`` (e.g. the inverse of a modal
    transformation) removes an ill-conditioning that a float Cholesky cannot handle.
    """
    n = S.nrows()
    if S.ncols() != n:
        raise DimensionError(f"positive_definite: expected a square matrix, found {n}x{S.ncols()}")
    if n == 0:
        return True
    T = S
    if congruence is not None:
        G = np.asarray(congruence, dtype=float)
        if G.shape != (n, n) or not np.all(np.isfinite(G)):
            raise DimensionError(f"positive_definite: expected a finite {n}x{n} congruence, found "
                                 f"shape {G.shape}")
        Ga = arb_mat(G.tolist())
        T = Ga.transpose() * S * Ga
    eye = arb_mat(n, n)
    for i in range(n):
        eye[i, i] = 1
    for _ in range(max(1, int(stages))):
        mid = _midpoint(T)
        if not np.all(np.isfinite(mid)):
            return False
        mid = 0.5 * (mid + mid.T)
        d = np.diag(mid).copy()
        if np.any(d <= 0):
            return False
        s = 1.0 / np.sqrt(d)
        try:
            L = np.linalg.cholesky(mid * s[:, None] * s[None, :])
        except np.linalg.LinAlgError:
            return False
        Xf = _lower_inverse(L) * s[None, :]
        if not np.all(np.isfinite(Xf)):
            return False
        X = arb_mat(Xf.tolist())
        T = X * T * X.transpose()
        if _frobenius_sq_upper(T - eye) < 1:
            return True
    return False


def brl_matrix(A: arb_mat, B: arb_mat, C: arb_mat, D: arb_mat, P: arb_mat, gamma: arb
               ) -> arb_mat:
    """Enclosure of the gamma-scaled bounded-real matrix ``M(P, gamma)`` (module docstring)."""
    n, m = B.nrows(), B.ncols()
    AtP = A.transpose() * P
    M11 = AtP + AtP.transpose()
    M12 = P * B
    M22 = arb_mat(m, m)
    for i in range(m):
        M22[i, i] = -(gamma * gamma)
    if C.nrows():
        Ct = C.transpose()
        M11 = M11 + Ct * C
        M12 = M12 + Ct * D
        M22 = M22 + D.transpose() * D
    N = n + m
    out = arb_mat(N, N)
    for i in range(n):
        for j in range(n):
            out[i, j] = M11[i, j]
        for j in range(m):
            out[i, n + j] = M12[i, j]
            out[n + j, i] = M12[i, j]
    for i in range(m):
        for j in range(m):
            out[n + i, n + j] = M22[i, j]
    return out


def exact_sum(terms: Sequence[np.ndarray]) -> fmpq_mat:
    """The exact rational sum of float matrices (a candidate kept as ``X_0 + dX_1 + ...``)."""
    if not terms:
        raise OptionError("exact_sum: expected at least one term")
    total = fmpq_matrix(terms[0])
    for t in terms[1:]:
        total = total + fmpq_matrix(t)
    return total


def brl_holds(A: fmpq_mat, B: fmpq_mat, C: fmpq_mat, D: fmpq_mat,
              P: np.ndarray | fmpq_mat, gamma: float, prec: int = DEFAULT_PREC,
              congruence: np.ndarray | None = None) -> tuple[bool, bool]:
    """Prove ``P > 0`` and ``M(P, gamma) < 0`` for exact data; returns ``(P > 0, M < 0)``.

    ``P`` is an exactly symmetric float or rational matrix (taken as exact); ``gamma`` a
    positive float. Both ``True`` prove that ``A`` is Hurwitz and
    ``||C (sI - A)^{-1} B + D||_inf <= gamma``. ``congruence`` (optional, ``n x n`` float ``G``)
    is a hint for the definiteness tests: ``G^T P G > 0`` and ``-diag(G, I)^T M diag(G, I) > 0``
    are proven instead, which is equivalent for any ``G`` (:func:`positive_definite`).
    """
    n = A.nrows()
    if isinstance(P, fmpq_mat):
        shape, symmetric = (P.nrows(), P.ncols()), P == P.transpose()
    else:
        P = np.asarray(P, dtype=float)
        shape, symmetric = P.shape, bool(np.array_equal(P, P.T))
    if shape != (n, n):
        raise DimensionError(f"brl_holds: expected P of shape {(n, n)}, found {shape}")
    if not symmetric:
        raise OptionError("brl_holds: P must be exactly symmetric")
    if not (math.isfinite(gamma) and gamma > 0):
        raise OptionError(f"brl_holds: expected a finite gamma > 0, found {gamma}")
    G = GM = None
    if congruence is not None:
        G = np.asarray(congruence, dtype=float)
        if G.shape != (n, n):
            raise DimensionError(f"brl_holds: expected a congruence of shape {(n, n)}, found "
                                 f"{G.shape}")
        m = B.ncols()
        GM = np.zeros((n + m, n + m))
        GM[:n, :n] = G
        GM[n:, n:] = np.eye(m)
    with working_precision(prec):
        Pa = arb_matrix(P)
        pos = positive_definite(Pa, congruence=G)
        if not pos:
            return False, False
        M = brl_matrix(arb_matrix(A), arb_matrix(B), arb_matrix(C), arb_matrix(D), Pa,
                       arb(to_fmpq(gamma)))
        neg = positive_definite(-M, congruence=GM)
    return pos, neg


# ---------------------------------------------------------------------- lower bound
def gain_lower_bound(A: fmpq_mat, B: fmpq_mat, C: fmpq_mat, D: fmpq_mat, omega: float,
                     v: np.ndarray, prec: int = DEFAULT_PREC) -> arb:
    """Ball enclosing ``||G(j omega) v|| / ||v||``, a lower bound of ``sigma_max(G(j omega))``.

    ``omega`` is a float (``inf`` means ``G = D``), ``v`` a nonzero complex float vector (taken
    as exact). ``G(j omega) v`` is computed as ``C (j omega I - A)^{-1} (B v) + D v`` with
    python-flint's verified linear solver. Since ``sigma_max(G) >= ||G v|| / ||v||`` for every
    ``v != 0``, the lower end of the returned ball is a proven lower bound of ``||G||_inf``.
    """
    v = np.asarray(v, dtype=complex).reshape(-1)
    m = B.ncols()
    if v.size != m:
        raise DimensionError(f"gain_lower_bound: expected a vector of {m} entries, found {v.size}")
    with working_precision(prec):
        va = acb_mat([[acb(float(x.real), float(x.imag))] for x in v]) if m else acb_mat(0, 1)
        w = acb_mat(arb_matrix(D)) * va
        if math.isfinite(omega) and A.nrows():
            n = A.nrows()
            lhs = -acb_mat(arb_matrix(A))
            jw = acb(0, arb(to_fmpq(omega)))
            for i in range(n):
                lhs[i, i] = lhs[i, i] + jw
            x = lhs.solve(acb_mat(arb_matrix(B)) * va)
            w = w + acb_mat(arb_matrix(C)) * x
        elif not math.isfinite(omega) and not (omega > 0):
            raise OptionError(f"gain_lower_bound: omega must be a float or +inf, found {omega}")
        num = arb(0)
        for i in range(w.nrows()):
            num += abs(w[i, 0]) ** 2
        den = arb(0)
        for i in range(va.nrows()):
            den += abs(va[i, 0]) ** 2
        if not den > 0:
            raise OptionError("gain_lower_bound: v must be nonzero")
        return (num / den).sqrt()


def float_below(x: arb) -> float:
    """The largest float that is certainly ``<= x`` (``-inf``-safe; 0 floor for norms)."""
    lo = x.lower()
    f = float(lo)
    while not arb(f) <= lo:
        f = math.nextafter(f, -math.inf)
    return f


# ---------------------------------------------------------------------- instability
def proven_unstable(A: fmpq_mat, prec: int = DEFAULT_PREC, max_states: int = 150
                    ) -> bool | None:
    """``True`` if an eigenvalue of ``A`` is proven to have a positive real part.

    Uses python-flint's verified eigenvalue enclosures (all eigenvalues must be isolated).
    Returns ``None`` when the enclosures cannot decide (multiple or clustered eigenvalues,
    eigenvalues on or too near the imaginary axis, or more than ``max_states`` states) and
    ``False`` when every eigenvalue is proven to have a negative real part.
    """
    n = A.nrows()
    if n == 0:
        return False
    if n > max_states:
        return None
    with working_precision(prec):
        try:
            eig = acb_mat(arb_matrix(A)).eig()
        except (ValueError, ZeroDivisionError):
            return None
        if any(e.real > 0 for e in eig):
            return True
        if all(e.real < 0 for e in eig):
            return False
        return None


def routh_hurwitz(A: fmpq_mat) -> bool:
    """Exactly: is every eigenvalue of the rational matrix ``A`` in the open left half plane?

    The Routh-Hurwitz criterion on the exact characteristic polynomial ``a_0 s^n + a_1 s^{n-1}
    + ... + a_n`` (``a_0 = 1``): ``A`` is Hurwitz if and only if every entry of the first
    column of the Routh array is positive (E. J. Routh, "A Treatise on the Stability of a Given
    State of Motion", 1877; K. Ogata, "Modern Control Engineering", section 5-6). Rational
    arithmetic throughout, so the answer is a proof either way -- also for defective or
    clustered eigenvalues and eigenvalues on the imaginary axis, where eigenvalue enclosures
    cannot decide. The cost grows quickly with the size and the bit length of the entries:
    the certifier uses it up to a few tens of states.
    """
    n = A.nrows()
    if n == 0:
        return True
    coeffs = A.charpoly().coeffs()          # constant term first
    a = [coeffs[k] for k in range(n, -1, -1)]
    width = (n + 2) // 2
    prev = a[0::2] + [fmpq(0)] * (width - len(a[0::2]))
    cur = a[1::2] + [fmpq(0)] * (width - len(a[1::2]))
    if not prev[0] > 0:
        return False
    for _ in range(n):
        if not cur[0] > 0:
            return False
        nxt = [(cur[0] * prev[j + 1] - prev[0] * cur[j + 1]) / cur[0]
               for j in range(width - 1)] + [fmpq(0)]
        prev, cur = cur, nxt
    return True

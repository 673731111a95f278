r"""An independent exact reference for certified H-infinity intervals (not a test module).

The certifier proves ``||G||_inf <= gamma_hi`` with a bounded-real inequality (a Riccati
candidate ``P`` checked by a ball-arithmetic congruence test) and ``gamma_lo`` by one verified
frequency response. The reference here uses other theorems and other algorithms on the same
exact data (the float64 entries taken as exact rationals), in exact rational arithmetic with
rigorous root isolation only:

* **stability** -- the roots of the exact characteristic polynomial of ``A``, isolated
  rigorously by python-flint (multiple roots exactly, through the squarefree factorization):
  ``A`` is Hurwitz when every root's ball lies in ``Re < 0`` (the certifier decides its hard
  cases with eigenvalue enclosures of ``A`` and the Routh-Hurwitz criterion instead);
* **the norm** -- the Hamiltonian test of S. Boyd, V. Balakrishnan, P. Kabamba, "A bisection
  method for computing the H-infinity norm of a transfer matrix and related problems", Math.
  Control Signals Systems 2 (1989), Theorem 1: for ``A`` Hurwitz and ``gamma > sigma_max(D)``,
  ``||G||_inf < gamma`` if and only if

  .. math::

      H(\gamma) = \begin{bmatrix} A + B R^{-1} D^T C & B R^{-1} B^T \\
                   -C^T (I + D R^{-1} D^T) C & -(A + B R^{-1} D^T C)^T \end{bmatrix},
      \qquad R = \gamma^2 I - D^T D,

  has no eigenvalue on the imaginary axis. ``H`` is formed exactly (``fmpq_mat``); its
  characteristic polynomial is even, ``p(s) = q(s^2)``, so an imaginary eigenvalue ``j w``
  is a real root ``x = -w^2 <= 0`` of ``q``, found by python-flint's rigorous root isolation
  (real roots come back with an exactly zero imaginary part). ``gamma > sigma_max(D)`` is the
  exact positive definiteness of ``R`` (leading principal minors).

Each check answers ``True`` (the claim holds), ``False`` (the claim is refuted) or ``None``
(undecided: an isolating ball that contains 0 without the root being 0, or
``gamma = sigma_max(D)`` exactly; counted and reported, expected never).

The loop generators (``generate``) make the families of issue 14: lightly damped, badly
scaled, near the imaginary axis, defective (Jordan blocks under an integer unimodular
similarity, exact in float64), large feedthrough, MIMO -- stable, with an unstable variant.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from flint import fmpq, fmpq_mat, fmpq_poly

from lmi_codesign.systems import System

FAMILIES = ("lightly_damped", "badly_scaled", "near_axis", "defective", "large_D", "mimo")


# ---------------------------------------------------------------------- exact reference
def _q(x: float) -> fmpq:
    num, den = float(x).as_integer_ratio()
    return fmpq(num, den)


def _exact(M: np.ndarray) -> fmpq_mat:
    M = np.asarray(M, dtype=float)
    return fmpq_mat(M.shape[0], M.shape[1], [_q(x) for x in M.reshape(-1)])


def _eye(n: int) -> fmpq_mat:
    E = fmpq_mat(n, n)
    for i in range(n):
        E[i, i] = 1
    return E


def stability(A: np.ndarray) -> bool | None:
    """Is ``A`` Hurwitz? Exact: rigorous isolation of the roots of its exact characteristic
    polynomial (multiple roots found exactly by the squarefree factorization); None only if an
    isolating ball straddles ``Re = 0`` without being on it."""
    if A.shape[0] == 0:
        return True
    stable = True
    for root, _mult in _exact(A).charpoly().complex_roots():
        if root.real.upper() < 0:
            continue
        if root.real.lower() >= 0:
            return False                  # Re >= 0 (on the axis or to its right)
        stable = None
    return stable


def _positive_definite(R: fmpq_mat) -> bool:
    m = R.nrows()
    for k in range(1, m + 1):
        sub = fmpq_mat(k, k, [R[i, j] for i in range(k) for j in range(k)])
        if sub.det() <= 0:
            return False
    return True


def _imaginary_eigenvalue(sys: System, gamma: float) -> bool | None:
    """Does the exact ``H(gamma)`` have an eigenvalue on the imaginary axis (None: undecided)?
    Requires ``gamma > sigma_max(D)``."""
    A, B, C, D = (_exact(x) for x in (sys.A, sys.B, sys.C, sys.D))
    n, m, p = A.nrows(), B.ncols(), C.nrows()
    if n == 0:
        return False
    g = _q(gamma)
    Ri = (_eye(m) * (g * g) - D.transpose() * D).inv()
    F = A + B * Ri * D.transpose() * C
    top_right = B * Ri * B.transpose()
    bottom_left = -(C.transpose() * (_eye(p) + D * Ri * D.transpose()) * C)
    Ft = F.transpose()
    H = fmpq_mat(2 * n, 2 * n)
    for i in range(n):
        for j in range(n):
            H[i, j], H[i, n + j] = F[i, j], top_right[i, j]
            H[n + i, j], H[n + i, n + j] = bottom_left[i, j], -Ft[i, j]
    coeffs = H.charpoly().coeffs()
    assert all(coeffs[k] == 0 for k in range(1, len(coeffs), 2)), "not Hamiltonian"
    q = fmpq_poly(coeffs[0::2])          # p(s) = q(s^2)
    if coeffs[0] == 0:
        return True                       # eigenvalue 0
    for root, _mult in q.complex_roots():
        if root.imag == 0:                # a real root x: eigenvalues +-sqrt(x)
            if root.real.upper() < 0:
                return True               # x = -w^2 < 0: eigenvalues +-j w
            if not root.real.lower() > 0:
                return None
    return False


def check_upper(sys: System, gamma_hi: float) -> bool | None:
    """Is ``||G||_inf <= gamma_hi`` (for a Hurwitz ``A``)? True / False (refuted) / None."""
    D = _exact(sys.D)
    m = D.ncols()
    g = _q(gamma_hi)
    R = _eye(m) * (g * g) - D.transpose() * D
    if m and not _positive_definite(R):
        if R.det() == 0 and _positive_definite(R + _eye(m) * fmpq(1, 10 ** 40)):
            return None                   # gamma_hi = sigma_max(D) exactly
        return False                      # ||G|| >= sigma_max(D) > gamma_hi
    imag = _imaginary_eigenvalue(sys, gamma_hi)
    return None if imag is None else not imag


def check_lower(sys: System, gamma_lo: float) -> bool | None:
    """Is ``gamma_lo <= ||G||_inf`` (for a Hurwitz ``A``)? True / False (refuted) / None."""
    if gamma_lo <= 0:
        return True
    D = _exact(sys.D)
    m = D.ncols()
    g = _q(gamma_lo)
    if m and not _positive_definite(_eye(m) * (g * g) - D.transpose() * D):
        return True                       # gamma_lo <= sigma_max(D) <= ||G||
    return _imaginary_eigenvalue(sys, gamma_lo)


# ---------------------------------------------------------------------- loop families
def _modal(rng, k: int, zeta_lo: float, zeta_hi: float, wmin: float, wmax: float):
    A = np.zeros((2 * k, 2 * k))
    for i in range(k):
        w = 10 ** rng.uniform(np.log10(wmin), np.log10(wmax))
        z = 10 ** rng.uniform(np.log10(zeta_lo), np.log10(zeta_hi))
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[-z * w, w * np.sqrt(1 - z * z)],
                                               [-w * np.sqrt(1 - z * z), -z * w]]
    T = rng.standard_normal((2 * k, 2 * k)) + 2 * np.eye(2 * k)
    return np.linalg.solve(T, A @ T)


def _dense_stable(rng, n: int, margin_lo: float = 0.05, margin_hi: float = 1.0):
    A = rng.standard_normal((n, n))
    return A - (np.max(np.linalg.eigvals(A).real) + rng.uniform(margin_lo, margin_hi)) * np.eye(n)


def _unimodular(rng, n: int) -> tuple[list[list[Fraction]], list[list[Fraction]]]:
    """An integer matrix with determinant 1 and its integer inverse (exact Fractions)."""
    T = [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]
    Ti = [row[:] for row in T]
    for _ in range(2 * n):
        i, j = (int(x) for x in rng.choice(n, 2, replace=False))
        c = Fraction(int(rng.integers(-2, 3)))
        # T <- T E with E = I + c e_i e_j^T; T^{-1} <- E^{-1} T^{-1}, E^{-1} = I - c e_i e_j^T
        for r in range(n):
            T[r][j] += c * T[r][i]
        for col in range(n):
            Ti[i][col] -= c * Ti[j][col]
    return T, Ti


def _defective(rng, n: int) -> np.ndarray:
    """Jordan blocks at exact binary eigenvalues, under an integer unimodular similarity:
    ``A = T J T^{-1}`` computed in Fractions and exactly representable in float64."""
    J = [[Fraction(0)] * n for _ in range(n)]
    i = 0
    while i < n:
        b = int(min(n - i, rng.integers(2, 9)))
        lam = -Fraction(1, 2 ** int(rng.integers(0, 11)))
        for k in range(b):
            J[i + k][i + k] = lam
            if k + 1 < b:
                J[i + k][i + k + 1] = Fraction(1)
        i += b
    T, Ti = _unimodular(rng, n)
    TJ = [[sum(T[r][k] * J[k][c] for k in range(n)) for c in range(n)] for r in range(n)]
    A = [[sum(TJ[r][k] * Ti[k][c] for k in range(n)) for c in range(n)] for r in range(n)]
    out = np.array([[float(x) for x in row] for row in A])
    assert all(Fraction(out[r, c]) == A[r][c] for r in range(n) for c in range(n))
    return out


def size(rng, family: str) -> int:
    """State count: mostly 2-10, one in ten 11-20, one in fifty 21-60 (defective: <= 16)."""
    u = rng.random()
    n = int(rng.integers(21, 61)) if u < 0.02 else (int(rng.integers(11, 21)) if u < 0.12
                                                   else int(rng.integers(2, 11)))
    return min(n, 16) if family == "defective" else n


def generate(family: str, seed: int) -> tuple[System, bool]:
    """One loop of ``family`` (``seed`` decides everything) and whether it was made stable."""
    rng = np.random.default_rng([FAMILIES.index(family), seed])
    n = size(rng, family)
    m, p = (int(rng.integers(3, 7)), int(rng.integers(3, 7))) if family == "mimo" else (
        int(rng.integers(1, 4)), int(rng.integers(1, 4)))
    if family == "lightly_damped":
        A = _modal(rng, max(1, n // 2), 1e-4, 1e-2, 0.1, 100.0)
    elif family == "badly_scaled":
        A = _dense_stable(rng, n)
        s = 10.0 ** rng.uniform(-6, 6, size=n)
        A = A * s[None, :] / s[:, None]
    elif family == "near_axis":
        A = _modal(rng, max(1, n // 2), 0.05, 0.5, 0.2, 5.0)
        ev = np.linalg.eigvals(A)
        A = A - (np.max(ev.real) + 10 ** rng.uniform(-8, -5) * np.min(np.abs(ev))) * np.eye(
            A.shape[0])
    elif family == "defective":
        A = _defective(rng, n)
    else:  # large_D, mimo
        A = _dense_stable(rng, n)
    n = A.shape[0]
    stable = rng.random() >= 0.1
    if not stable:
        if family == "defective":
            # a binary shift keeps the data exact: Jordan blocks at 2^-j >= 0 or exactly 0
            A = A + 2.0 ** int(rng.integers(0, 2)) * np.eye(n)
        else:   # the rightmost eigenvalue(s) moved right by a random amount
            ev = np.linalg.eigvals(A)
            A = A + (10.0 ** rng.uniform(-6, 0) * max(1.0, float(np.max(np.abs(ev))))
                     - np.max(ev.real)) * np.eye(n)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    if family == "badly_scaled":
        B = B / s[:, None] * 10.0 ** rng.uniform(-6, 6)
        C = C * s[None, :] * 10.0 ** rng.uniform(-6, 6)
    if family == "large_D":
        D = rng.standard_normal((p, m))
        g = 10.0 ** rng.uniform(-3, 0) / max(float(np.linalg.norm(B) * np.linalg.norm(C)),
                                             1e-300)
        C = C * g
    elif rng.random() < 0.3:
        D = rng.standard_normal((p, m)) * float(np.linalg.norm(C) * np.linalg.norm(B))
    else:
        D = np.zeros((p, m))
    return System(A, B, C, D, name=f"{family}-{seed}"), stable

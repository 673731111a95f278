"""The exact check of a Riccati full-order lower bound: numpy and flint only.

**Theorem** (Glover & Doyle, Systems & Control Letters 11, 1988; Zhou, Doyle & Glover,
"Robust and Optimal Control", 1996, the general H-infinity solutions of ch. 17). Let ``D12``
have full column rank, ``D21`` full row rank, and let neither ``(A, B2, C1, D12)`` nor
``(A, B1, C2, D21)`` have an invariant zero on the imaginary axis. With ``B = [B1, B2]``,
``D1. = [D11, D12]`` and ``R = D1.^T D1. - diag(g^2 I, 0)``, let ``X`` be the stabilizing
solution of

.. math::

    \\bar A^T X + X \\bar A - X G X + Q = 0, \\quad \\bar A = A - B R^{-1} D_{1.}^T C_1,
    \\quad G = B R^{-1} B^T, \\quad Q = C_1^T C_1 - C_1^T D_{1.} R^{-1} D_{1.}^T C_1

(``bar A - G X`` Hurwitz), and ``Y`` the same for the dual data ``(A^T, [C1; C2]^T, B1^T,
[D11; D21]^T)``. A controller of any order with ``||T||_inf < g`` exists only if ``g`` exceeds
the Parrott norms of ``D11``, both stabilizing solutions exist, ``X >= 0``, ``Y >= 0`` and
``rho(X Y) < g^2``. (The theorem is stated for ``D12 = [0; I]``, ``D21 = [0, I]``, ``D22 = 0``;
the orthogonal changes of ``w``, ``z`` and the invertible changes of ``u``, ``y`` that
normalize a regular plant leave ``bar A``, ``G``, ``Q`` unchanged, and ``D22`` is removed by a
loop shift that maps well-posed controllers one to one, so the statement holds as written.
Stabilizability of ``(A, B2)`` and detectability of ``(C2, A)`` are not checked: they are
implied by the existence of any stabilizing controller.)

**One side** (Doyle, Glover, Khargonekar & Francis, IEEE TAC 34(8), 1989, the full-information
problem; Zhou, Doyle & Glover, ch. 16). An output-feedback controller is a full-information
one (``u`` a causal function of ``x`` and ``w``), so a controller with ``||T||_inf < g``
exists only if the full-information problem is solvable at ``g``. With ``D11 = 0``, ``D12`` of
full column rank and no imaginary-axis zero of ``(A, B2, C1, D12)``, that requires the
stabilizing solution ``X >= 0`` of the same equation (``R = diag(-g^2 I, D12^T D12)``), whatever
``C2`` and ``D21`` are; dually the full-control problem requires ``Y >= 0`` when ``D11 = 0``
and ``D21`` has full row rank with no imaginary-axis zero of ``(A, B1, C2, D21)``. So the
one-sided kinds below need only their own side's assumptions when ``D11 = 0``
(:func:`applies`): they prove the state-feedback (output-injection) bound of a singular plant.

**Certificate** at level ``g``: one of the necessary conditions is proven false.

* ``coupling``: both stabilizing solutions are enclosed and ``w^T X Y X w > g^2 w^T X w > 0``
  for every ``X``, ``Y`` in the enclosures. For ``X, Y >= 0``,
  ``rho(X Y) = lambda_max(X^(1/2) Y X^(1/2)) >= (w^T X Y X w) / (w^T X w)`` (Rayleigh
  quotient at ``X^(1/2) w``), so either a solution is not semidefinite or ``rho(X Y) > g^2``.
* ``X_indefinite`` (``Y_indefinite``): the solution is enclosed and ``v^T X v < 0``.
* ``X_axis`` (``Y_axis``): the Hamiltonian ``H = [bar A, -G; -Q, -bar A^T]`` has an eigenvalue on
  the imaginary axis, so no stabilizing solution exists (:func:`axis_eigenvalue`: the spectrum
  of a real Hamiltonian matrix is symmetric under ``lambda -> -conj(lambda)``; an isolating
  enclosure whose mirror image meets no other enclosure holds an eigenvalue equal to its own
  mirror image).

**Enclosure** of the stabilizing solution near a rational symmetric ``X0``
(:func:`enclose`). With ``A0 = bar A - G X0`` and the exact residual ``F0`` of ``X0``,
``X = X0 + D`` solves the equation iff ``A0^T D + D A0 = -F0 + D G D``. A rational ``P``
with ``P > 0``, ``P <= p I`` and ``-(A0^T P + P A0) >= kappa I`` proves ``A0`` Hurwitz and,
with ``l = p / kappa``, ``||L^-1(W)|| <= l ||W||`` for the Lyapunov operator
``L(D) = A0^T D + D A0`` on symmetric matrices (spectral norm: ``-L^-1(I)`` is at most
``P / kappa`` by comparison of Lyapunov solutions). With ``f >= ||F0||``, ``h >= ||G||`` and
``4 l^2 h f < 1``, the map ``D -> L^-1(D G D - F0)`` sends the ball ``||D|| <= r``,
``r = 2 l f / (1 + sqrt(1 - 4 l^2 h f))``, into itself and contracts there
(``2 l h r < 1``): the equation has exactly one symmetric solution in the ball (Banach). Every
``X`` of the ball is stabilizing, since ``(A0 - G D)^T P + P (A0 - G D) <= -(kappa - 2 p h r)
I < 0``; so the solution found is *the* stabilizing one.

Exactness: the Riccati data, the residual ``F0`` and ``A0`` are exact rationals (``g`` is
rational); the definiteness tests use ball arithmetic
(:func:`lmi_codesign.certify.exact.positive_definite`); the norms are Frobenius upper bounds;
the imaginary-axis zero test is exact (:func:`no_axis_zeros`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from flint import acb, acb_mat, arb, arb_mat, fmpq, fmpq_mat, fmpq_poly

from .. import exact
from . import dual_exact as dx

__all__ = ["KINDS", "SideProof", "are_blocks", "no_axis_zeros", "enclose", "RiccatiCheck",
           "applies", "check_riccati", "check_condition"]

#: The kinds of proof: the condition shown to fail (module docstring).
KINDS = ("coupling", "X_indefinite", "Y_indefinite", "X_axis", "Y_axis")
#: The kinds that need no enclosure (and no vector): the Hamiltonian's spectrum is the proof.
AXIS_KINDS = ("X_axis", "Y_axis")


#: Working precision (bits) of the eigenvalue enclosures of the axis kinds.
AXIS_PREC = 128
#: The enclosure methods of python-flint's ``acb_mat.eig`` tried in turn (both certify
#: isolated simple eigenvalues): van der Hoeven-Mourrain (measured 5-6 times faster on 80 x 80
#: matrices: 0.9 s against 5.2 s at 128 bits), then Rump's (tighter).
AXIS_ALGORITHMS = ("vdhoeven_mourrain", "rump")


@dataclass(frozen=True)
class SideProof:
    """One Riccati solution's enclosure data: the rational symmetric ``X0``, the Lyapunov
    matrix ``P`` and the rationals ``kappa``, ``bound`` (module docstring, Enclosure)."""

    X: fmpq_mat
    P: fmpq_mat
    kappa: fmpq
    bound: fmpq


def are_blocks(A, B1, B2, C1, D11, D12, level: fmpq) -> tuple[fmpq_mat, fmpq_mat, fmpq_mat]:
    """``(bar A, G, Q)`` of the Riccati equation at ``level`` (module docstring), exactly;
    ``ValueError`` when ``R`` is singular."""
    B, D1 = dx._hcat(B1, B2), dx._hcat(D11, D12)
    R = D1.transpose() * D1
    for i in range(B1.ncols()):
        R[i, i] -= level * level
    try:
        Ri = R.inv()
    except ZeroDivisionError as exc:
        raise ValueError("the Riccati weight R = D1.^T D1. - diag(g^2 I, 0) is singular "
                         "at this level") from exc
    RD = Ri * D1.transpose() * C1
    Ab = A - B * RD
    G = B * Ri * B.transpose()
    Q = C1.transpose() * C1 - C1.transpose() * D1 * RD
    return Ab, G, Q


def _unobservable(C: fmpq_mat, A: fmpq_mat) -> fmpq_mat:
    """Exact basis of the unobservable subspace of ``(C, A)`` (largest ``A``-invariant
    subspace in ``ker C``)."""
    V = dx.exact_null(C)
    n = A.nrows()
    while 0 < V.ncols() < n:
        comp = dx.exact_null(V.transpose()).transpose()
        T = dx.exact_null(comp * A * V)
        if T.ncols() == V.ncols():
            break
        V = V * T
    return V


def _sturm_real_roots(h: fmpq_poly) -> int:
    """The number of distinct real roots of ``h`` (exact Sturm sequence)."""
    if h.degree() <= 0:
        return 0
    h = h // h.gcd(h.derivative())
    seq = [h, h.derivative()]
    while seq[-1].degree() > 0:
        r = seq[-2] % seq[-1]
        if r == 0:
            break
        seq.append(-r)

    def changes(at_minus: bool) -> int:
        signs = []
        for p in seq:
            s = 1 if p[p.degree()] > 0 else -1
            if at_minus and p.degree() % 2:
                s = -s
            signs.append(s)
        return sum(1 for a, b in zip(signs, signs[1:]) if a != b)

    return changes(True) - changes(False)


def _has_axis_root(f: fmpq_poly) -> bool:
    """True when ``f(j w) = 0`` for some real ``w``: the real and imaginary parts of
    ``f(j w)`` have a common real root."""
    c = list(f.coeffs())
    re = fmpq_poly([(-1) ** (k // 2) * c[k] if k % 2 == 0 else 0 for k in range(len(c))])
    im = fmpq_poly([(-1) ** (k // 2) * c[k] if k % 2 else 0 for k in range(len(c))])
    h = re if im == 0 else (im if re == 0 else re.gcd(im))
    return _sturm_real_roots(h) > 0


def no_axis_zeros(A, B, C, D) -> bool:
    """True when ``D`` has full column rank and ``(A, B, C, D)`` has no invariant zero on the
    imaginary axis, exactly.

    With ``D^+ = (D^T D)^-1 D^T``, ``[A - s I, B; C, D] [x; u] = 0`` forces
    ``u = -D^+ C x`` and ``(I - D D^+) C x = 0``: the zeros are the unobservable eigenvalues of
    ``((I - D D^+) C, A - B D^+ C)``, the roots of the characteristic polynomial of that
    matrix on its unobservable subspace.
    """
    if D.rank() < D.ncols():
        return False
    Dp = (D.transpose() * D).inv() * D.transpose()
    Az = A - B * Dp * C
    Cz = C - D * Dp * C
    V = _unobservable(Cz, Az)
    if V.ncols() == 0:
        return True
    M = (V.transpose() * V).inv() * V.transpose() * Az * V
    return not _has_axis_root(M.charpoly())


def _frobenius_upper(M: fmpq_mat) -> arb:
    """A ball holding the Frobenius norm of ``M`` (its upper end bounds the spectral norm;
    for a column it is the Euclidean norm)."""
    total = fmpq(0)
    for i in range(M.nrows()):
        for j in range(M.ncols()):
            total += M[i, j] * M[i, j]
    return arb(total).sqrt()


def enclose(Ab: fmpq_mat, G: fmpq_mat, Q: fmpq_mat, s: SideProof) -> arb | None:
    """An upper bound ``r`` (a ball) of ``||X - X0||`` for the stabilizing solution ``X``, or
    None when the enclosure is not proven (module docstring, Enclosure). Call under
    :func:`lmi_codesign.certify.exact.working_precision`."""
    n = Ab.nrows()
    X0, P = s.X, s.P
    if not (X0.nrows() == X0.ncols() == P.nrows() == P.ncols() == n):
        raise ValueError(f"expected {n} x {n} matrices X and P")
    if X0 != X0.transpose() or P != P.transpose():
        raise ValueError("X and P must be exactly symmetric")
    if not (s.kappa > 0 and s.bound > 0):
        raise ValueError("kappa and bound must be positive")
    A0 = Ab - G * X0
    F0 = Ab.transpose() * X0 + X0 * Ab - X0 * G * X0 + Q
    eye = exact._eye(n)
    lyap = -(A0.transpose() * P + P * A0) - eye * s.kappa
    pd = exact.positive_definite
    if not (pd(exact.arb_matrix(P)) and pd(exact.arb_matrix(eye * s.bound - P))
            and pd(exact.arb_matrix(lyap))):
        return None
    ell = arb(s.bound / s.kappa)
    f, h = _frobenius_upper(F0), _frobenius_upper(G)
    disc = 1 - 4 * ell * ell * h * f
    if not disc > 0:
        return None
    r = 2 * ell * f / (1 + disc.sqrt())
    r = arb(r.upper())
    if not 2 * ell * h * r < 1:
        return None
    return r


def axis_eigenvalue(Ab: fmpq_mat, G: fmpq_mat, Q: fmpq_mat) -> bool:
    """True when ``H = [Ab, -G; -Q, -Ab^T]`` is proven to have an eigenvalue on the imaginary
    axis. The eigenvalues are enclosed in pairwise disjoint balls, each holding exactly one
    (``acb_mat.eig`` for simple eigenvalues, :data:`AXIS_ALGORITHMS` in turn, each of which
    fails unless it isolates all ``2 n`` of them; disjointness is re-checked here). ``H`` is real and Hamiltonian, so ``-conj(lambda)`` is an
    eigenvalue with ``lambda``; if the mirror image of ball ``i`` meets no other ball, the
    mirror of its eigenvalue lies in ball ``i`` itself and, the eigenvalue there being unique,
    equals it: its real part is 0. Call under
    :func:`lmi_codesign.certify.exact.working_precision`."""
    H = acb_mat(arb_mat(exact._blocks([[Ab, -G], [-Q, -Ab.transpose()]])))
    E = None
    for algorithm in AXIS_ALGORITHMS:
        try:
            E = H.eig(algorithm=algorithm)
            break
        except ValueError:      # not isolated by this method at this precision
            continue
    if E is None:
        return False
    m = len(E)
    if any(E[i].overlaps(E[j]) for i in range(m) for j in range(i + 1, m)):
        return False
    for i in range(m):
        mirror = acb(-E[i].real, E[i].imag)
        if all(not mirror.overlaps(E[j]) for j in range(m) if j != i):
            return True
    return False


def _quad(v: fmpq_mat, M: fmpq_mat, u: fmpq_mat) -> fmpq:
    return (v.transpose() * M * u)[0, 0]


def coupling_fails(X0: fmpq_mat, rx: arb, Y0: fmpq_mat, ry: arb, w: fmpq_mat, level: fmpq
                   ) -> bool:
    """``w^T X Y X w > g^2 w^T X w > 0`` for every ``||X - X0|| <= rx``, ``||Y - Y0|| <= ry``
    (module docstring): with ``a = X w = a0 + d``, ``||d|| <= rx ||w||``."""
    a0 = X0 * w
    ya0 = Y0 * a0
    nw, na = _frobenius_upper(w), _frobenius_upper(a0)
    dlt = rx * nw
    num = (arb((a0.transpose() * ya0)[0, 0]) - 2 * dlt * _frobenius_upper(ya0)
           - dlt * dlt * _frobenius_upper(Y0) - ry * (na + dlt) ** 2)
    wa = arb((w.transpose() * a0)[0, 0])
    return bool(wa - nw * dlt > 0 and num - arb(level * level) * (wa + nw * dlt) > 0)


def indefinite(X0: fmpq_mat, rx: arb, v: fmpq_mat) -> bool:
    """``v^T X v < 0`` for every ``||X - X0|| <= rx``."""
    return bool(arb(_quad(v, X0, v)) + rx * arb((v.transpose() * v)[0, 0]) < 0)


@dataclass(frozen=True)
class RiccatiCheck:
    """Outcome of :func:`check_riccati`: each claim in order (False from the first that
    fails), and the enclosure radii (floats, upper bounds)."""

    regular: bool
    axis_free: bool
    enclosed: bool
    fails: bool
    radii: tuple[float, ...] = ()

    @property
    def ok(self) -> bool:
        return bool(self.regular and self.axis_free and self.enclosed and self.fails)


def dual_side(d: dx.ExactData) -> tuple[fmpq_mat, ...]:
    """The data of the ``Y`` equation: ``(A^T, C1^T, C2^T, B1^T, D11^T, D21^T)``."""
    return (d.A.transpose(), d.C1.transpose(), d.C2.transpose(), d.B1.transpose(),
            d.D11.transpose(), d.D21.transpose())


def applies(d: dx.ExactData, kind: str) -> tuple[bool, bool]:
    """``(ranks, axis)``: whether the theorem behind ``kind`` applies to the scaled plant,
    exactly (module docstring). Coupling: both sides' ranks and axis conditions (the
    output-feedback theorem). One side's kind: that side's rank and axis conditions, and either
    the other side's as well (the output-feedback theorem again) or ``D11 = 0`` (the
    full-information or full-control theorem, which every output-feedback controller is a
    case of)."""
    yd = dual_side(d)
    rank = {"X": d.D12.rank() == d.D12.ncols(), "Y": d.D21.rank() == d.D21.nrows()}
    zeros = {"X": lambda: no_axis_zeros(d.A, d.B2, d.C1, d.D12),
             "Y": lambda: no_axis_zeros(yd[0], yd[2], yd[3], yd[5])}
    if kind == "coupling":
        return (rank["X"] and rank["Y"]), (rank["X"] and rank["Y"] and zeros["X"]()
                                           and zeros["Y"]())
    own, other = kind[0], "Y" if kind[0] == "X" else "X"
    if not rank[own]:
        return False, False
    if not zeros[own]():
        return True, False
    if d.D11 == fmpq_mat(d.D11.nrows(), d.D11.ncols()):
        return True, True
    return rank[other], rank[other] and zeros[other]()


def _validate(d: dx.ExactData, kind: str, sides: Mapping[str, SideProof],
              vector: fmpq_mat | None) -> tuple[str, ...]:
    """The sides ``kind`` needs, after checking that the data fit it (``ValueError``)."""
    if kind not in KINDS:
        raise ValueError(f"expected a kind in {list(KINDS)}, found {kind!r}")
    need = ("X", "Y") if kind == "coupling" else (() if kind in AXIS_KINDS else (kind[0],))
    if set(sides) != set(need):
        raise ValueError(f"kind {kind!r} needs exactly the sides {list(need)}, found "
                         f"{sorted(sides)}")
    n = d.A.nrows()
    if n == 0:
        raise ValueError("expected a plant with states")
    if kind in AXIS_KINDS:
        if vector is not None:
            raise ValueError(f"kind {kind!r} takes no vector")
    elif vector is None or vector.nrows() != n or vector.ncols() != 1:
        raise ValueError(f"expected a {n} x 1 vector")
    return need


def check_riccati(d: dx.ExactData, level: fmpq, kind: str, sides: Mapping[str, SideProof],
                  vector: fmpq_mat | None, prec: int = exact.DEFAULT_PREC) -> RiccatiCheck:
    """Check a Riccati certificate at the *original* level ``level`` (module docstring; the
    scaled level is ``level * d.factor``): :func:`applies`, then :func:`check_condition`.
    ``sides``: ``"X"`` and/or ``"Y"``, as ``kind`` needs (none for the axis kinds);
    ``vector``: ``w`` (coupling) or ``v`` (indefinite), a column, None for the axis kinds.
    ``ValueError`` for data that do not fit the plant."""
    _validate(d, kind, sides, vector)
    regular, axis = applies(d, kind)
    if not regular:
        return RiccatiCheck(False, False, False, False)
    if not axis:
        return RiccatiCheck(True, False, False, False)
    return check_condition(d, level, kind, sides, vector, prec)


def check_condition(d: dx.ExactData, level: fmpq, kind: str, sides: Mapping[str, SideProof],
                    vector: fmpq_mat | None, prec: int = exact.DEFAULT_PREC) -> RiccatiCheck:
    """The level-dependent part of :func:`check_riccati`: the enclosures and the failing
    condition, for a plant on which :func:`applies` holds for ``kind`` (not checked here; a
    search that already knows it calls this at each level)."""
    need = _validate(d, kind, sides, vector)
    g = level * d.factor
    data = {"X": (d.A, d.B1, d.B2, d.C1, d.D11, d.D12), "Y": dual_side(d)}
    if kind in AXIS_KINDS:
        with exact.working_precision(max(prec, AXIS_PREC)):
            fails = axis_eigenvalue(*are_blocks(*data[kind[0]], g))
        return RiccatiCheck(True, True, True, bool(fails))
    radii = {}
    with exact.working_precision(prec):
        for side in need:
            r = enclose(*are_blocks(*data[side], g), sides[side])
            if r is None:
                return RiccatiCheck(True, True, False, False)
            radii[side] = r
        if kind == "coupling":
            fails = coupling_fails(sides["X"].X, radii["X"], sides["Y"].X, radii["Y"],
                                   vector, g)
        else:
            fails = indefinite(sides[need[0]].X, radii[need[0]], vector)
    return RiccatiCheck(True, True, True, bool(fails),
                        tuple(float(radii[k].upper()) for k in need))

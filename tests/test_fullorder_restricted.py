"""The coupled full-order certificate on singular plants: restricted bases, and the exact
kernel in the verifier's definiteness test (certify.fullorder.dual.restricted_bases,
certify.fullorder.dual_exact._restrict_to_range)."""

from __future__ import annotations

import copy
import json

import pytest
from flint import fmpq, fmpq_mat

from lmi_codesign import compleib
from lmi_codesign.certify import exact
from lmi_codesign.certify import format as fmt
from lmi_codesign.certify.certificate import plant_blocks
from lmi_codesign.certify.fullorder import dual as du
from lmi_codesign.certify.fullorder import recession as rc
from lmi_codesign.certify.fullorder import dual_exact as dx
from lmi_codesign.certify.fullorder.lower import certified_lower
from lmi_codesign.certify.fullorder.verify import verify_fullorder_document


def _psd(rows) -> bool:
    M = fmpq_mat([[fmpq(x) for x in r] for r in rows])
    with exact.working_precision(exact.DEFAULT_PREC):
        return exact.positive_definite(exact.arb_matrix(dx._restrict_to_range(M)))


@pytest.mark.parametrize("rows, expected", [
    ([[1, 1], [1, 1]], True),                       # kernel (1, -1), not a zero row
    ([[2, 0, 0], [0, 0, 0], [0, 0, 3]], True),      # a zero row
    ([[1, 2], [2, 4]], True),                       # rank one
    ([[1, 0, 0], [0, -1, 0], [0, 0, 0]], False),    # a kernel, and a negative eigenvalue
    ([[1, 2, 3], [2, 4, 6], [3, 6, 8]], False),     # kernel-free part indefinite
    ([[0, 1], [1, 0]], False),                      # no kernel, indefinite
    ([[1, 0], [0, 1]], True),
])
def test_definiteness_on_the_range(rows, expected):
    """Semidefinite exactly when the part off the exact kernel is definite (hand-checked
    eigenvalues: [[1,2,3],[2,4,6],[3,6,8]] has det 0 and eigenvalues of both signs)."""
    assert _psd(rows) is expected


def _q(rows):
    return fmpq_mat([[fmpq(x) for x in r] for r in rows])


@pytest.mark.parametrize("A, dim, companions", [
    ([[-1, 0], [0, 3]], 1, 0),     # zeros -1 and 3 (rational): only the stable direction
    ([[0, 1], [2, 0]], 2, 1),      # zeros +-sqrt(2): one irreducible factor, both kept
    ([[1, 0], [0, 3]], 0, 0),      # no stable zero
    ([[0, 1], [-2, -3]], 2, 0),    # zeros -1, -2
])
def test_stable_zero_directions_by_hand(A, dim, companions):
    """(A, I, 0, I): z = u, so z = 0 needs u = 0; every state is output-nulling and the zero
    dynamics are x' = A x, so the invariant zeros are eig(A) with its eigenvectors as
    directions (dimensions and companions computed by hand)."""
    W, c = rc.stable_zero_directions(_q(A), _q([[1, 0], [0, 1]]), _q([[0, 0], [0, 0]]),
                                     _q([[1, 0], [0, 1]]))
    assert W.ncols() == dim and c == companions
    if dim == 1:
        assert W[1, 0] == 0 and W[0, 0] != 0      # e1, the direction of the zero -1


def test_forced_directions_of_a_singular_measurement():
    """D21 = 0 (NN2): every direction C2^T y is free for S, so the S basis is restricted and
    W spans at least the range of C2^T (exact)."""
    pb = plant_blocks(compleib.load("NN2"))
    d = dx.scaled_data(pb, *du.pow2_scaling(pb))
    _, M21 = dx.null_matrices(d)
    N21, W = rc.forced_restriction(dx.exact_null(M21), d.A.transpose(), d.B1.transpose(),
                                   d.A.nrows())
    assert W.ncols() >= d.C2.rank()
    # the restriction is exact: Mx^T W = 0 and N21 still in the null space
    Mx = dx._rows(N21, 0, d.A.nrows())
    assert Mx.transpose() * W == fmpq_mat(N21.ncols(), W.ncols())
    assert M21 * N21 == fmpq_mat(M21.nrows(), N21.ncols())


@pytest.fixture(scope="module")
def nn2():
    r = certified_lower(compleib.load("NN2"))
    assert r.document is not None, r.dual.reason
    return r


def test_nn2_coupled_bound(nn2):
    """NN2 (D21 = 0): the coupled certificate beats the one-sided R relaxation (1.498963,
    its proven level before, benchmarks/results/bracket.md of stop 28) and stays under the
    certified closed-loop norm of a full-order controller, 1.766191 (same table, U; a
    different proof kind). Tolerances 1e-6 relative."""
    assert nn2.dual.mode == "full"
    assert nn2.level > 1.498963 * 1.01
    assert nn2.level <= 1.766191 * (1 + 1e-6)
    assert verify_fullorder_document(nn2.document).verified
    pb = plant_blocks(compleib.load("NN2"))
    d = dx.scaled_data(pb, *nn2.dual.scaling)
    Z3 = dx.z3_matrix(d, nn2.dual.N12, nn2.dual.N21, nn2.dual.Z1, nn2.dual.Z2, nn2.dual.Z12)
    # Z3 is singular (exactly), so only the test on the range can prove it
    assert Z3.numer_denom()[0].rank() < Z3.nrows()


def _reseal_with(doc, key, M):
    d = copy.deepcopy(doc)
    d["proof"][key] = fmt.encode_rational_matrix(M)
    return fmt.seal(d)


def test_resealed_coupling_tampering_is_rejected(nn2):
    """Resealed files whose Z3 is not semidefinite are not verified: Z12 scaled by 3, and Z12
    plus eps e1 w^T with w a forced direction of S (then [0; w] has a zero quadratic form
    but Z3 [0; w] != 0: Z3 is indefinite, however small eps is)."""
    doc = nn2.document
    v = verify_fullorder_document(json.loads(json.dumps(
        _reseal_with(doc, "Z12", nn2.dual.Z12 * fmpq(3)))))
    assert not v.verified
    pb = plant_blocks(compleib.load("NN2"))
    d = dx.scaled_data(pb, *nn2.dual.scaling)
    _, M21 = dx.null_matrices(d)
    _, W = rc.forced_restriction(dx.exact_null(M21), d.A.transpose(), d.B1.transpose(),
                                 d.A.nrows())
    n = d.A.nrows()
    Z12 = fmpq_mat(nn2.dual.Z12)
    eps = fmpq(1, 2 ** 40)
    for j in range(n):
        Z12[0, j] = Z12[0, j] + eps * W[j, 0]
    Z3 = dx.z3_matrix(d, nn2.dual.N12, nn2.dual.N21, nn2.dual.Z1, nn2.dual.Z2, Z12)
    w = fmpq_mat(2 * n, 1)
    for j in range(n):
        w[n + j, 0] = W[j, 0]
    assert (w.transpose() * Z3 * w)[0, 0] == 0 and Z3 * w != fmpq_mat(2 * n, 1)
    v = verify_fullorder_document(json.loads(json.dumps(_reseal_with(doc, "Z12", Z12))))
    assert not v.verified and "Z3" in v.reason


def test_resealed_level_above_the_proof_is_rejected(nn2):
    d = copy.deepcopy(nn2.document)
    g = nn2.level * (1 + 1e-3)
    d["claims"]["gamma_lo_any_controller"] = fmt.encode_float(g)
    d["claims"]["gamma_lo_decimal"] = g
    v = verify_fullorder_document(fmt.seal(d))
    assert not v.verified


def test_he4_coupled_bound_is_close_to_the_controller():
    """HE4 (D21 rank deficient): before the restricted bases only the one-sided R relaxation
    was proven, 8.129521 (benchmarks/results/bracket.md of stop 28); the coupled certificate
    reaches within 1e-4 (relative) of 22.838171, the certified closed-loop norm of a
    full-order controller (same table, U), and never above it (tolerance 1e-6 relative)."""
    r = certified_lower(compleib.load("HE4"))
    assert r.dual.mode == "full" and r.document is not None
    assert 22.838171 * (1 - 1e-4) <= r.level <= 22.838171 * (1 + 1e-6)


def test_bracket_notes_say_which_side_is_free():
    """AC2: the output-injection side is free along every state direction (the coupling is
    void), so L is the state-feedback certificate's, and the bracket's notes say so."""
    from lmi_codesign.certify.fullorder.bracket import certified_bracket

    b = certified_bracket(compleib.load("AC2"), upper=False)
    assert b.lower.dual.mode == "R"
    assert any("S side free along 5 of 5 state directions" in n for n in b.notes), b.notes

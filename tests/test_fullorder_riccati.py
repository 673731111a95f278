"""The Riccati proof kind of the full-order lower bound (certify.fullorder.riccati_exact,
riccati_lower, verify_riccati): the exact assumption tests, an analytic optimum, the COMPleib
problems where the Farkas route stalled, and resealed tampering."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from flint import fmpq, fmpq_mat, fmpq_poly
from scipy.optimize import brentq

from lmi_codesign import compleib
from lmi_codesign.certify import format as fmt
from lmi_codesign.certify.certificate import plant_blocks
from lmi_codesign.certify.fullorder import dual_exact as dx
from lmi_codesign.certify.fullorder import riccati_exact as rx
from lmi_codesign.certify.fullorder.bracket import certified_bracket
from lmi_codesign.certify.fullorder.controller import riccati_level
from lmi_codesign.certify.fullorder.lower import certified_lower
from lmi_codesign.certify.fullorder.verify import loads_fullorder, verify_fullorder_document
from lmi_codesign.certify.fullorder.verify_riccati import RICCATI_FORMAT
from lmi_codesign.plants import Plant

from _lmi_helpers import first_order_plant


def _q(rows) -> fmpq_mat:
    rows = [list(r) for r in rows]
    return fmpq_mat(len(rows), len(rows[0]) if rows else 0, [fmpq(x) for r in rows for x in r])


@pytest.mark.parametrize("coeffs, axis", [
    ([1, 0, 1], True),          # s^2 + 1: +-j
    ([0, 1], True),             # s: 0
    ([0, 1, 0, 1], True),       # s^3 + s
    ([2, 2, 1], False),         # s^2 + 2 s + 2: -1 +- j
    ([-1, 0, 1], False),        # s^2 - 1: +-1
    ([1, 0, 0, 0, 1], False),   # s^4 + 1: exp(j pi/4 (2k+1))
    ([4, 0, 5, 0, 1], True),    # (s^2 + 1)(s^2 + 4)
])
def test_axis_roots_exact(coeffs, axis):
    assert rx._has_axis_root(fmpq_poly(coeffs)) is axis


def test_axis_zero_of_the_control_channel_is_found():
    # G(s) = C (s - A)^-1 B + D with A = -1, B = 1, D = 1: C = -1 gives s / (s + 1), a zero
    # at 0 (the theorem does not apply); C = 1 gives (s + 2) / (s + 1), a zero at -2
    A, B, D = _q([[-1]]), _q([[1]]), _q([[1]])
    assert rx.no_axis_zeros(A, B, _q([[-1]]), D) is False
    assert rx.no_axis_zeros(A, B, _q([[1]]), D) is True
    # rank-deficient D: not regular
    assert rx.no_axis_zeros(A, B, _q([[1]]), _q([[0]])) is False


def test_first_order_plant_bound_meets_the_analytic_optimum():
    """For the first-order plant both Riccati equations are
    ``2 a X + 1 - (1 - g^-2) X^2 = 0`` (Doyle, Glover, Khargonekar & Francis, IEEE TAC 34(8),
    1989, with D12' C1 = 0, B1 D21' = 0), so ``X = Y`` and the optimum solves
    ``X(g) = g``. The proven L lies within 1e-5 (relative) below it and never above
    (1e-9 relative: the root is computed in floats)."""
    a = 1.0
    xg = (lambda g: (a + math.sqrt(a * a + 1 - g ** -2)) / (1 - g ** -2))
    g_opt = brentq(lambda g: xg(g) - g, 1.0001, 100.0, xtol=1e-14)
    p = first_order_plant(a)
    r = certified_lower(p, target=riccati_level(p))
    assert r.mode == "riccati" and r.document is not None
    assert g_opt * (1 - 1e-5) <= r.level <= g_opt * (1 + 1e-9)


@pytest.fixture(scope="module")
def he5():
    return certified_lower(compleib.load("HE5"), target=riccati_level(compleib.load("HE5")))


@pytest.mark.parametrize("name, hinfsyn", [("AC8", 1.616482785516271),
                                           ("HE5", 1.7664091401997217),
                                           ("EB2", 25.34911)])
def test_regular_brackets_within_a_thousandth(name, hinfsyn):
    """AC8, HE5 and EB2 are regular; before the Riccati proof L was 0.4998 (AC8, one-sided),
    not proven (HE5: the stable zeros of the control channel share an irreducible factor with
    unstable ones) and 1.767595 (EB2) (benchmarks/results/bracket.md of stop 29). Now
    ``U / L <= 1.001`` (the issue's target on regular plants), and ``L`` is at most the
    closed-loop norm of python-control's hinfsyn controller (the same table)."""
    b = certified_bracket(compleib.load(name))
    assert b.lower.mode == "riccati"
    assert b.ratio is not None and b.ratio <= 1.001
    assert b.L <= hinfsyn
    v = verify_fullorder_document(loads_fullorder(json.dumps(b.lower.document)))
    assert v.verified and v.gamma_lo == b.L and v.mode == "riccati"


def _reseal(doc: dict, edit) -> dict:
    d = copy.deepcopy(doc)
    edit(d)
    return fmt.seal({k: v for k, v in d.items() if k != "digest"})


def _level(doc: dict, g: float) -> dict:
    def edit(d):
        d["claims"]["gamma_lo_any_controller"] = fmt.encode_float(g)
        d["claims"]["gamma_lo_decimal"] = g
    return _reseal(doc, edit)


def test_resealed_level_above_the_optimum_is_rejected(he5):
    # HE5's certified central controller reaches 1.7650368 (bracket.md): a level above it is
    # false, and the stored solutions belong to another level, so the enclosure fails
    doc = he5.document
    assert doc["format"] == RICCATI_FORMAT
    for g in (1.7650369, 1.77, 2.0):
        v = verify_fullorder_document(_level(doc, g))
        assert not v.verified, g


def test_resealed_kind_and_sides_are_rejected(he5):
    doc = he5.document
    # a coupling proof relabelled as an indefinite X: X is semidefinite, so no v^T X v < 0
    def relabel(d):
        d["claims"]["kind"] = "X_indefinite"
        d["proof"]["Y"] = None
    assert not verify_fullorder_document(_reseal(doc, relabel)).verified
    # Y dropped from a coupling proof: the proof does not fit its kind
    def drop(d):
        d["proof"]["Y"] = None
    with pytest.raises(fmt.UnreadableCertificate):
        verify_fullorder_document(_reseal(doc, drop))
    # another mode, or an unknown kind
    for key, val in (("mode", "full"), ("kind", "parrott")):
        def edit(d, key=key, val=val):
            d["claims"][key] = val
        assert not verify_fullorder_document(_reseal(doc, edit)).verified


def test_resealed_vector_and_solution_are_rejected(he5):
    doc = he5.document
    n = doc["proof"]["vector"]["rows"]
    # the zero vector proves nothing (w^T X w > 0 fails)
    def zero(d):
        d["proof"]["vector"] = fmt.encode_rational_matrix(fmpq_mat(n, 1))
    assert not verify_fullorder_document(_reseal(doc, zero)).verified
    # a solution that is not the Riccati solution: X0 scaled by 2 (its residual is large)
    def scale(d):
        X = fmt.decode_rational_matrix(d["proof"]["X"]["solution"], "X")
        d["proof"]["X"]["solution"] = fmt.encode_rational_matrix(X * fmpq(2))
    assert not verify_fullorder_document(_reseal(doc, scale)).verified
    # a non-symmetric solution is unreadable
    def skew(d):
        X = fmt.decode_rational_matrix(d["proof"]["X"]["solution"], "X")
        X[0, 1] += fmpq(1, 1024)
        d["proof"]["X"]["solution"] = fmt.encode_rational_matrix(X)
    with pytest.raises(fmt.UnreadableCertificate):
        verify_fullorder_document(_reseal(doc, skew))


def test_axis_zero_blocks_the_proof_whatever_the_sides():
    """A plant whose control channel has a zero at s = 0 (``s / (s + 1)``): the theorem does
    not apply, and the check refuses before it looks at the solutions."""
    pb = {"A": np.array([[-1.0]]), "B1": np.array([[1.0, 0.0]]), "B2": np.array([[1.0]]),
          "C1": np.array([[-1.0]]), "C2": np.array([[1.0]]), "D11": np.zeros((1, 2)),
          "D12": np.array([[1.0]]), "D21": np.array([[0.0, 1.0]])}
    d = dx.scaled_data(pb, [0], 0, 0)
    side = rx.SideProof(_q([[1]]), _q([[1]]), fmpq(1, 2), fmpq(2))
    chk = rx.check_riccati(d, fmpq(1), "coupling", {"X": side, "Y": side}, _q([[1]]))
    assert chk.regular and not chk.axis_free and not chk.ok


def test_issued_file_verifies_from_disk(he5, tmp_path):
    from lmi_codesign.cli import main
    path = he5.write(tmp_path / "he5.json")
    assert main(["verify", str(path)]) == 0
    # the plant checked bit for bit
    v = verify_fullorder_document(loads_fullorder(path.read_text()),
                                  plant=plant_blocks(compleib.load("HE5")))
    assert v.verified
    v = verify_fullorder_document(loads_fullorder(path.read_text()),
                                  plant=plant_blocks(compleib.load("HE4")))
    assert not v.verified


def test_floor_skips_levels_already_proven():
    """A floor above every provable level (NN2: U = 1.7662 in benchmarks/results/bracket.md;
    floor 10) leaves the Farkas search nothing to try: no full-order level is claimed, and the
    reason says why. Without the floor the coupled certificate is proven (1.76434, same
    table; 1e-4 relative)."""
    p = compleib.load("NN2")
    r = certified_lower(p, floor=10.0)
    assert r.level is None and r.document is None
    assert "cannot beat the level already proven" in r.reason
    r = certified_lower(p)
    assert r.level == pytest.approx(1.76434, rel=1e-4)


@pytest.fixture(scope="module")
def he1():
    return certified_lower(compleib.load("HE1"))


def test_singular_plant_gets_the_full_information_bound(he1):
    """HE1 (D21 rank deficient, D11 = 0): the full-information Riccati bound. Before it, L was
    the output-injection Farkas bound 0.05569784 (benchmarks/results/bracket.md of stop 29);
    the state-feedback side's multipliers had to give up three unstable zeros. Now L is above
    0.0600, and at most U = 0.07394635 (the certified full-order controller, same table)."""
    assert he1.mode == "riccati" and he1.document["claims"]["kind"] == "X_indefinite"
    assert 0.0600 < he1.level <= 0.07394635
    v = verify_fullorder_document(loads_fullorder(json.dumps(he1.document)))
    assert v.verified


def test_one_sided_proof_needs_d11_zero_on_a_singular_plant(he1):
    """The full-information theorem is used only with D11 = 0: the same proof resealed with a
    plant whose D11 is not zero (and a matching digest) is rejected, since the other side is
    singular and the output-feedback theorem does not apply either."""
    from lmi_codesign.certify.certificate import encode_plant
    from lmi_codesign.certify.verify_data import plant_data, plant_digest
    doc = he1.document
    pb = plant_data(doc)
    pb = {k: (np.array(v, dtype=float) if k in ("A", "B1", "B2", "C1", "C2", "D11", "D12",
                                                 "D21", "D22") else v) for k, v in pb.items()}
    pb["D11"][0, 0] = 1.0 / 1024

    def edit(d):
        d["plant"] = encode_plant(pb)
        d["claims"]["plant_digest"] = plant_digest(pb)
    v = verify_fullorder_document(_reseal(doc, edit))
    assert not v.verified
    assert "rank conditions" in v.reason
    # relabelled as a coupling proof: the Y side is missing (unreadable)
    def couple(d):
        d["claims"]["kind"] = "coupling"
    with pytest.raises(fmt.UnreadableCertificate):
        verify_fullorder_document(_reseal(doc, couple))


def test_axis_eigenvalue_hand_cases():
    # n = 1: H = [Ab, -G; -Q, -Ab] with Ab = 0, G = -1, Q = 1 is [[0, 1], [-1, 0]] (+-j: on the
    # axis); Ab = 1, G = Q = 0 gives diag(1, -1) (off it); Ab = 0, G = 1, Q = 1 gives
    # [[0, -1], [-1, 0]] (+-1)
    from lmi_codesign.certify import exact
    with exact.working_precision(256):
        assert rx.axis_eigenvalue(_q([[0]]), _q([[-1]]), _q([[1]]))
        assert not rx.axis_eigenvalue(_q([[1]]), _q([[0]]), _q([[0]]))
        assert not rx.axis_eigenvalue(_q([[0]]), _q([[1]]), _q([[1]]))


def test_eb1_axis_kind_and_its_tampering():
    """EB1 (regular): below the optimum the output-injection Hamiltonian has eigenvalues on the
    axis, so no stabilizing Y exists. Before this kind, L was the coupled Farkas bound 3.104017
    (benchmarks/results/bracket.md); now it is within 1e-6 (relative) of U = 3.104079 (same
    table), never above it. Resealed at 3.2 (above U: false) or relabelled to the other side,
    the file is rejected."""
    p = compleib.load("EB1")
    r = certified_lower(p, target=riccati_level(p))
    assert r.mode == "riccati" and r.document["claims"]["kind"] == "Y_axis"
    assert 3.104079 * (1 - 1e-6) <= r.level <= 3.104079
    assert r.document["proof"]["vector"] is None and r.document["proof"]["Y"] is None
    assert not verify_fullorder_document(_level(r.document, 3.2)).verified

    def relabel(d):
        d["claims"]["kind"] = "X_axis"
    assert not verify_fullorder_document(_reseal(r.document, relabel)).verified


def _random_regular(seed: int, d11: bool, d22: bool) -> Plant:
    """A seeded random regular plant (full-rank D12, D21), optionally with D11, D22."""
    rng = np.random.default_rng(seed)
    n, nw, nz, nu, ny = 4, 3, 3, 1, 2
    A = rng.standard_normal((n, n)) - 0.5 * np.eye(n)
    D11 = 0.3 * rng.standard_normal((nz, nw)) if d11 else np.zeros((nz, nw))
    return Plant.from_matrices(A, rng.standard_normal((n, nw)), rng.standard_normal((n, nu)),
                               rng.standard_normal((nz, n)), rng.standard_normal((ny, n)), D11,
                               rng.standard_normal((nz, nu)), rng.standard_normal((ny, nw)),
                               0.5 * rng.standard_normal((ny, nu)) if d22 else None,
                               name=f"random {seed}")


@pytest.mark.parametrize("seed, d11, d22", [(15, False, False), (15, True, False),
                                            (15, False, True), (16, True, True)])
def test_random_regular_bound_below_the_hinfsyn_controller(seed, d11, d22):
    """An independent implementation (slycot's hinfsyn through python-control) builds a
    controller; L may not exceed its closed-loop norm (lmi_codesign.norms), nor our certified
    U, and it lies within 1e-4 (relative) of U on these regular plants. (Seeds where hinfsyn
    returns a controller; the sweep of benchmarks/bench_riccati_random.py: 100 plants, no
    violation.)"""
    pytest.importorskip("slycot")
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from bench_riccati_random import hinfsyn_norm

    p = _random_regular(seed, d11, d22)
    b = certified_bracket(p)
    assert b.lower.mode == "riccati"
    hs = hinfsyn_norm(p)
    assert hs is not None
    assert b.L <= hs and b.L <= b.U
    assert b.U <= b.L * (1 + 1e-4)

"""D-G multiplier pieces of the robust certificates: analytic cases, soundness, the verifier.

Reference values are analytic. For ``q'' + c q' + k q = w``, ``z = q`` the peak gain is
``1 / (c sqrt(k - c^2 / 4))`` (minimize ``(k - w^2)^2 + c^2 w^2`` over ``w^2``), so over a
stiffness interval ``[k_lo, k_hi]`` the supremum is at ``k_lo``. With light damping the
parameter loop's peak ``||M_DD||_inf`` is far above 1 / r, so the small-gain (complex or
time-varying parameter) test of the constant D-scaling cannot hold one piece while the real
stiffness never destabilizes: exactly what the real-parameter multipliers are for.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from lmi_codesign.certify import exact
from lmi_codesign.certify import format as fmt
from lmi_codesign.certify.robust import exact as rx
from lmi_codesign.certify.robust import RobustOptions, certify_robust
from lmi_codesign.certify.robust.max import certified_max_parameter
from lmi_codesign.certify.robust.verify import verify_robust_document
from lmi_codesign.errors import ChannelError, StructureError
from lmi_codesign.plants import Plant, PlantParameter
from lmi_codesign.systems import System


def _static(d: float, y="y", u="u") -> System:
    return System(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[d]]),
                  [y], [u], name="K")


def _oscillator(k0: float = 1.0, s: float = 0.2, zeta: float = 0.01) -> Plant:
    # q'' + 2 zeta q' + (k0 + s delta) q = w + u; z = q, y = q'; w_d = delta z_d, z_d = -s q
    A = np.array([[0.0, 1.0], [-k0, -2 * zeta]])
    B = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    C = np.array([[-s, 0.0], [1.0, 0.0], [0.0, 1.0]])
    sys = System(A, B, C, np.zeros((3, 3)), ["wd", "w", "u"], ["zd", "z", "y"])
    par = PlantParameter("k", k0, s, ("wd",), ("zd",))
    return Plant(sys, ("w",), ("u",), ("z",), ("y",), ("wd",), ("zd",), (par,))


def _peak(c: float, k: float) -> float:
    return 1.0 / (c * math.sqrt(k - c * c / 4.0))


#: velocity feedback -0.02 on top of 2 zeta = 0.02: c = 0.04; ||M_DD|| = s / (c sqrt k0) ~ 5
_C, _K = 0.04, _static(-0.02)


@pytest.fixture(scope="module")
def osc_certificate():
    return certify_robust({"q": _oscillator()}, _K, "k", (0.9, 1.2))


def test_one_multiplier_piece_holds_the_whole_range_tightly(osc_certificate):
    rc = osc_certificate
    true = _peak(_C, 0.9)   # analytic supremum over k in [0.9, 1.2]
    assert rc.certified
    (ch,) = rc.channels
    assert len(ch.pieces) == 1 and ch.pieces[0].method == "dg-multiplier"
    assert rc.gamma_lo <= true <= rc.gamma_hi
    assert rc.gamma_hi <= true * 1.01   # measured 0.1 % above the analytic value
    rep = verify_robust_document(rc.to_dict())
    assert rep.verified, rep.reason
    assert rep.gamma_hi == rc.gamma_hi


def test_constant_d_scaling_needs_pieces_where_the_multiplier_needs_one():
    plant = _oscillator()
    one = certify_robust({"q": plant}, _K, "k", (0.8, 1.2),
                         options=RobustOptions(method="d-scaling", max_pieces=1))
    # r ||M_DD||_inf = 1 * 0.2 / 0.04 > 1: the small-gain test fails on the whole range
    assert not one.certified
    many = certify_robust({"q": plant}, _K, "k", (0.8, 1.2),
                          options=RobustOptions(method="d-scaling", max_pieces=32))
    assert many.certified
    assert len(many.channels[0].pieces) >= 8


def test_false_level_is_not_proven(osc_certificate):
    # the same multiplier and storage cannot prove a level below the true supremum
    rc = osc_certificate
    piece = rc.channels[0].pieces[0]
    # the stored plant is in physical units: the pieces prove the loop in the normalized delta
    M = rx.normalized_loop(exact.closed_loop_exact(rc.channels[0].plant, exact.expand_controller(
        *(rc.controller[x] for x in "abcd"), rc.controller["inputs"], rc.controller["outputs"],
        rc.channels[0].plant["y"], rc.channels[0].plant["u"])), 1, rc.parameter["nominal"],
        rc.parameter["scale"])
    X = exact.fmpq_matrix(piece.X)
    q = piece.X.shape[0]
    Y = rx.skew_from_upper(piece.Y_upper, q)
    P = exact.exact_sum(list(piece.P_terms))
    ok = rx.multiplier_holds(M, 1, piece.lo, piece.hi, piece.poles, piece.order, X, Y,
                             piece.gamma, P, congruence=piece.congruence)
    assert all(ok)
    low = 0.98 * _peak(_C, 0.9)
    assert not all(rx.multiplier_holds(M, 1, piece.lo, piece.hi, piece.poles, piece.order, X,
                                       Y, low, P, congruence=piece.congruence))
    # a wider interval (softer spring: larger peak) is not proven by the same data either
    assert not all(rx.multiplier_holds(M, 1, -1.0, piece.hi, piece.poles, piece.order, X, Y,
                                       piece.gamma, P, congruence=piece.congruence))


def _resealed(doc: dict, edit) -> dict:
    doc = json.loads(json.dumps(doc))
    edit(doc)
    doc.pop("digest", None)
    return fmt.seal(doc)


def test_verifier_rejects_edited_multiplier_pieces(osc_certificate):
    doc = osc_certificate.to_dict()
    assert verify_robust_document(doc).verified

    def piece(d):
        return d["channels"][0]["pieces"][0]

    def flip_y(d):
        m = piece(d)["multiplier"]
        m["Y_upper"] = [fmt.encode_float(-fmt.decode_float(v, "y")) for v in m["Y_upper"]]

    def lower_gamma(d):
        g = fmt.encode_float(0.95 * _peak(_C, 0.9))
        piece(d)["gamma"] = g
        d["claims"]["gamma_hi"] = g
        d["claims"]["gamma_lo"] = fmt.encode_float(0.0)

    def pole(d):
        piece(d)["multiplier"]["poles"] = fmt.encode_vector([1e3])

    def method(d):
        piece(d)["method"] = "d-scaling"

    def wider(d):
        piece(d)["delta_lo"] = fmt.encode_float(-1.0)
        d["claims"]["delta_lo"] = fmt.encode_float(-1.0)

    for edit in (flip_y, lower_gamma, pole, wider):
        rep = verify_robust_document(_resealed(doc, edit))
        assert not rep.verified, edit.__name__
    with pytest.raises(fmt.UnreadableCertificate):
        verify_robust_document(_resealed(doc, method))   # no scaling field for d-scaling
    bad = _resealed(doc, lambda d: piece(d).update(method="small-gain"))
    with pytest.raises(fmt.UnreadableCertificate, match="method"):
        verify_robust_document(bad)


def test_exact_basis_and_skew_matrix():
    A, B, C, D = rx.lag_basis([2.0], 2, 2)
    assert (A.nrows(), B.ncols(), C.nrows(), D.nrows()) == (4, 2, 6, 6)
    Af = exact.fmpq_to_float(A)
    assert np.allclose(np.linalg.eigvals(Af), -2.0)
    Y = rx.skew_from_upper([1.0, 2.0, 3.0], 3)
    assert Y == -Y.transpose()
    with pytest.raises(ValueError):
        rx.skew_from_upper([1.0], 3)
    with pytest.raises(ValueError):
        rx.lag_basis([-1.0], 1, 1)


def _first_order_rising() -> Plant:
    # x' = -(4 - v) x + w + u, z = y = x, with the parameter v = 2 + delta in [1, 3]
    A = np.array([[-2.0]])
    B = np.array([[1.0, 1.0, 1.0]])
    C = np.ones((3, 1))
    sys = System(A, B, C, np.zeros((3, 3)), ["wd", "w", "u"], ["zd", "z", "y"])
    par = PlantParameter("v", 2.0, 1.0, ("wd",), ("zd",))
    return Plant(sys, ("w",), ("u",), ("z",), ("y",), ("wd",), ("zd",), (par,))


def test_certified_max_parameter_brackets_the_analytic_value():
    # with u = -0.5 y the norm is 1 / (4.5 - v): <= 0.6 exactly for v <= 4.5 - 1 / 0.6
    exact_v = 4.5 - 1.0 / 0.6
    res = certified_max_parameter({"x": _first_order_rising()}, _static(-0.5), "v", 1.0, 0.6,
                                  steps=5)
    assert res.status == "bracketed"
    assert res.value <= exact_v <= res.bad
    assert res.bad - res.value <= 0.1 / 2 ** 4
    assert res.certificate is not None and res.certificate.gamma_hi <= 0.6
    lo, hi = res.certificate.value_range
    assert (lo, hi) == (1.0, res.value)
    assert verify_robust_document(res.certificate.to_dict()).verified
    d = res.to_dict("x.json")
    assert d["bracket"] == [res.value, res.bad] and d["certificate"] == "x.json"
    # a target met over the whole range, and one met nowhere
    whole = certified_max_parameter({"x": _first_order_rising()}, _static(-0.5), "v", 1.0,
                                    1.0, steps=2)
    assert whole.status == "whole range proven" and whole.value == 3.0
    none = certified_max_parameter({"x": _first_order_rising()}, _static(-0.5), "v", 1.0,
                                   0.2, steps=2)
    assert none.value is None and none.bad_status == "refuted"


def test_bad_inputs_get_named_errors():
    with pytest.raises(StructureError, match="method"):
        RobustOptions(method="mu")
    with pytest.raises(StructureError, match="orders"):
        RobustOptions(orders=())
    with pytest.raises(StructureError, match="target"):
        certified_max_parameter({"x": _first_order_rising()}, _static(-0.5), "v", 1.0, -1.0)
    with pytest.raises(ChannelError, match="start"):
        certified_max_parameter({"x": _first_order_rising()}, _static(-0.5), "v", 0.0, 1.0)
    with pytest.raises(ChannelError, match="channels"):
        certified_max_parameter({"x": _first_order_rising()}, _static(-0.5), "v", 1.0, 1.0,
                                channels=["nope"])


def test_d_scaling_pieces_without_method_field_still_verify():
    # files of the first version have no "method": their pieces are constant D-scalings
    rc = certify_robust({"q": _oscillator(zeta=0.2)}, _K, "k", (0.95, 1.05),
                        options=RobustOptions(method="d-scaling"))
    doc = rc.to_dict()
    assert all(p["method"] == "d-scaling" for p in doc["channels"][0]["pieces"])

    def drop(d):
        for p in d["channels"][0]["pieces"]:
            del p["method"]

    rep = verify_robust_document(_resealed(doc, drop))
    assert rep.verified, rep.reason


def test_constant_multipliers_do_not_hold_a_scalar_lightly_damped_loop():
    # order 0 is the constant D-G scaling: for a scalar loop G cancels and D too, so the whole
    # range is not proven (one piece allowed; the D-scaling fallback fails as well), while
    # order 1 holds it (test above)
    rc = certify_robust({"q": _oscillator()}, _K, "k", (0.9, 1.2),
                        options=RobustOptions(orders=(0,), max_pieces=1))
    assert not rc.certified

"""Certification of stiff loops through the modal route (issue 6: ELMO strategy IV).

The fixture ``tests/data/elmo_iv_loops.json`` holds closed loops of ELMO strategy IV that the
balanced-realization Riccati route could not certify (slow shared-PI integrator pole near
-2e-4 rad/s, nearly unobservable slow modes, eigenvector condition ~1e6). Every bound is
checked against quantities computed independently of the certifier: ball-arithmetic
evaluations of ``G(j w)`` at the closed-loop pole frequencies and at a dense grid around the
certified peak (a proven ``gamma_hi`` can never be below them).
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from lmi_codesign.certify import CertifyOptions, certify_system, exact
from lmi_codesign.certify import format as fmt
from lmi_codesign.certify.certificate import system_certificate
from lmi_codesign.certify.verify import verify_document, verify_file
from lmi_codesign.errors import SolverError
from lmi_codesign.systems import System

DATA = Path(__file__).parent / "data" / "elmo_iv_loops.json"


def _loops():
    doc = json.loads(DATA.read_text())
    out = {}
    for r in doc["loops"]:
        hexm = lambda rows: np.array([[float.fromhex(x) for x in row] for row in rows])
        A, B, C, D = (hexm(r[k]) for k in "ABCD")
        out[r["name"]] = System(A, B.reshape(A.shape[0], -1), C.reshape(-1, A.shape[0]),
                                D.reshape(C.shape[0] if C.size else 0, -1), inputs=r["inputs"],
                                outputs=r["outputs"], name=r["name"])
    return out


LOOPS = _loops()
REDUCED = ["m2_cl05", "m2_cl06"]       # 45 states (2 FE modes per segment)
FULL = ["m4_cl05", "m4_cl09"]          # 57 states (tabulated model, 4 FE modes per segment)


def _rigorous_gain(cl: System, w: float) -> float:
    """Lower end of a ball enclosure of sigma_max(G(j w)) >= ||G(j w) v|| for the float v."""
    data = tuple(exact.fmpq_matrix(M) for M in (cl.A, cl.B, cl.C, cl.D))
    G = cl.evaluate(1j * w)
    _u, _s, vh = np.linalg.svd(G)
    return exact.float_below(exact.gain_lower_bound(*data, w, vh[0].conj(), prec=160))


def _check_bound(cl: System, b, rtol: float) -> None:
    assert b.certified and b.stable, b.reason
    assert b.tightness is not None and b.tightness <= rtol, (b.gamma_lo, b.gamma_hi)
    # independent: proven gains at the pole frequencies and around the peak stay below gamma_hi
    p = np.linalg.eigvals(cl.A)
    ws = sorted(set(float(x) for x in np.abs(p.imag[p.imag > 0])))[:12]
    ws += list(b.peak_frequency * (1.0 + np.linspace(-2e-3, 2e-3, 9)))
    for w in ws:
        assert _rigorous_gain(cl, w) <= b.gamma_hi, w


@pytest.mark.parametrize("name", REDUCED)
def test_strategy_iv_loops_certified_tightly(name):
    cl = LOOPS[name]
    b = certify_system(cl, target_rtol=1e-5, time_limit=60.0)
    _check_bound(cl, b, 1e-5)
    assert b.method == "riccati-modal" and b.congruence is not None


@pytest.mark.parametrize("name", FULL)
def test_strategy_iv_loops_full_model_certified_tightly(name):
    cl = LOOPS[name]
    b = certify_system(cl, target_rtol=1e-5, time_limit=60.0)
    _check_bound(cl, b, 1e-5)
    if name == "m4_cl09":
        # the norm estimate of this loop misses its peak near 0.567 rad/s by 3e-5 (relative);
        # the pole search finds it, so the proven interval is tight (reference: ball
        # evaluation of G(j w) at the peak, independent of the certifier's search)
        ref = _rigorous_gain(cl, 0.56706)
        assert b.gamma_lo >= ref * (1 - 1e-7) and b.gamma_hi >= ref


def test_certificate_with_congruence_verifies_and_hint_is_not_trusted(tmp_path):
    cl = LOOPS["m2_cl05"]
    cert = system_certificate(cl, target_rtol=1e-5, time_limit=60.0)
    path = cert.write(tmp_path / "iv.cert.json")
    rep = verify_file(path)
    assert rep.verified, rep.reason
    assert rep.gamma_hi == cert.gamma_hi
    doc = json.loads(path.read_text())
    assert "congruence" in doc["upper_bound"]
    n = cl.n_states
    # a singular hint proves nothing (and is rejected, not trusted)
    bad = json.loads(path.read_text())
    bad["upper_bound"]["congruence"] = fmt.encode_matrix(np.zeros((n, n)))
    rep = verify_document(fmt.seal(bad))
    assert not rep.verified and "P > 0" in rep.reason
    # a hint of the wrong shape makes the file unreadable
    bad["upper_bound"]["congruence"] = fmt.encode_matrix(np.eye(n + 1))
    with pytest.raises(fmt.UnreadableCertificate, match="congruence"):
        verify_document(fmt.seal(bad))
    # the same P with a gamma_hi below the proven lower bound is rejected whatever the hint
    low = json.loads(path.read_text())
    g = fmt.encode_float(cert.gamma_lo * (1 - 1e-3))
    low["upper_bound"]["gamma"] = g
    low["claims"]["gamma_hi"] = g
    low["claims"]["gamma_lo"] = fmt.encode_float(0.0)
    low["lower_bound"]["gamma"] = fmt.encode_float(0.0)
    rep = verify_document(fmt.seal(low))
    assert not rep.verified


def _arb(M):
    return exact.arb_matrix(np.asarray(M, dtype=float))


def test_positive_definite_congruence_is_sound_and_helps():
    rng = np.random.default_rng(3)
    n = 12
    # S = W^T diag(d) W with an ill-conditioned, non-diagonal W: definite, cond(S) ~ 1e20
    Q1, _ = np.linalg.qr(rng.standard_normal((n, n)))
    Q2, _ = np.linalg.qr(rng.standard_normal((n, n)))
    W = Q1 @ np.diag(10.0 ** np.linspace(0, 10, n)) @ Q2
    d = np.linspace(1.0, 2.0, n)
    with exact.working_precision(256):
        Wa = _arb(W)
        Dg = _arb(np.diag(d))
        S = Wa.transpose() * Dg * Wa
        Ginv = exact._midpoint(Wa.inv())
        assert not exact.positive_definite(S)             # float Cholesky cannot handle it
        assert exact.positive_definite(S, congruence=Ginv)
        # an indefinite matrix is never proven, whatever the hint
        d2 = d.copy()
        d2[4] = -1e-3
        S2 = Wa.transpose() * _arb(np.diag(d2)) * Wa
        assert not exact.positive_definite(S2, congruence=Ginv)
        assert not exact.positive_definite(S2, congruence=np.eye(n))
        assert not exact.positive_definite(S, congruence=np.zeros((n, n)))
    with pytest.raises(ValueError, match="congruence"):
        exact.positive_definite(_arb(np.eye(3)), congruence=np.eye(2))


def test_brl_holds_congruence_shape_checked():
    data = tuple(exact.fmpq_matrix(M) for M in ([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))
    assert exact.brl_holds(*data, np.array([[1.0]]), 1.5) == (True, True)
    assert exact.brl_holds(*data, np.array([[1.0]]), 1.5, congruence=np.array([[3.0]])) == (
        True, True)
    with pytest.raises(ValueError, match="congruence"):
        exact.brl_holds(*data, np.array([[1.0]]), 1.5, congruence=np.eye(2))


def test_modal_route_can_be_disabled():
    opts = CertifyOptions(target_rtol=1e-5, time_limit=60.0, modal_route=False)
    b = certify_system(System([[-1.0, 0.0], [0.0, -2.0]], [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]]),
                       options=opts)
    assert b.certified and b.method == "riccati" and b.congruence is None
    assert math.isclose(b.gamma_hi, 1.5, rel_tol=1e-5)


def test_modal_route_refuses_a_defective_matrix_and_certify_still_works():
    from lmi_codesign.certify.modal import ModalCandidates

    # a Jordan block: no eigenvector basis; the balanced route certifies it on its own
    A = np.array([[-1.0, 1.0], [0.0, -1.0]])
    B, C, D = np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.array([[0.0]])
    data = tuple(exact.fmpq_matrix(M) for M in (A, B, C, D))
    with pytest.raises(SolverError, match="modal route"):
        ModalCandidates(A, B, C, D, data, 1.0)
    b = certify_system(System(A, B, C, D), target_rtol=1e-6)
    # G(s) = 1 / (s + 1)^2: ||G||_inf = 1 at w = 0
    assert b.certified and b.gamma_lo <= 1.0 <= b.gamma_hi and b.tightness <= 1e-6

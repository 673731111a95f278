"""Certified bounds: analytic cases, COMPleib closed loops, independent references, edge cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lmi_codesign import compleib
from lmi_codesign.certify import CertifyOptions, GammaBound, certify, certify_system
from lmi_codesign.errors import DimensionError
from lmi_codesign.systems import System, static_gain

from _certify_helpers import (ab13dd, first_order, lqg_controller, second_order,
                              second_order_peak, sweep_norm)


def _check_bracket(b: GammaBound, reference: float, rtol: float = 1e-6) -> None:
    assert b.certified and b.stable is True
    assert b.gamma_lo <= reference * (1 + 1e-12)
    assert reference <= b.gamma_hi
    assert b.gamma_hi / b.gamma_lo - 1 <= rtol


@pytest.mark.parametrize("k,a", [(1.0, 1.0), (3.0, 0.5), (-2.0, 1e-3), (1e6, 1e3)])
def test_first_order_analytic(k, a):
    # ||k/(s+a)||_inf = |k|/a, attained at w = 0
    b = certify_system(first_order(k, a))
    _check_bracket(b, abs(k) / a)
    assert b.peak_frequency == pytest.approx(0.0, abs=1e-6 * a)


@pytest.mark.parametrize("wn,zeta", [(1.0, 0.3), (2.0, 1e-3), (50.0, 1e-3), (1e-3, 0.05),
                                     (1e4, 0.01), (1.0, 0.9)])
def test_second_order_analytic(wn, zeta):
    b = certify_system(second_order(wn, zeta))
    _check_bracket(b, second_order_peak(zeta))
    if zeta < 0.5:
        assert b.peak_frequency == pytest.approx(wn * math.sqrt(1 - 2 * zeta * zeta), rel=1e-6)


def test_feedthrough_peak_at_infinity():
    # G(s) = (s + 1)/(s + 2) = 1 - 1/(s + 2): |G(jw)| increases to 1 as w -> inf
    sys = System([[-2.0]], [[1.0]], [[-1.0]], [[1.0]])
    b = certify_system(sys)
    _check_bracket(b, 1.0)
    assert b.peak_frequency == math.inf


def test_static_gain_system():
    D = np.array([[3.0, 4.0]])  # sigma_max = 5
    b = certify_system(static_gain(D))
    _check_bracket(b, 5.0)
    assert b.P is not None and b.P.shape == (0, 0)


def test_zero_transfer_is_certified_with_zero_lower_bound():
    sys = System([[-1.0]], [[1.0]], [[0.0]], [[0.0]])
    b = certify_system(sys)
    assert b.certified and b.stable is True and b.gamma_lo == 0.0 and b.gamma_hi > 0


def test_mimo_random_against_references():
    rng = np.random.default_rng(5)
    n, m, p = 12, 3, 2
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.3) * np.eye(n)
    sys = System(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)),
                 rng.standard_normal((p, m)))
    b = certify_system(sys)
    ref = sweep_norm(sys)
    assert b.certified and ref <= b.gamma_hi and b.gamma_lo >= ref * (1 - 1e-7)
    assert b.tightness <= 1e-6


@pytest.mark.parametrize("alpha", [1.0, 0.0, 1e-9])
def test_unstable_or_marginal_never_certified(alpha):
    sys = System([[alpha, 1.0], [0.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    b = certify_system(sys)
    assert not b.certified and b.gamma_hi is None and b.stable is False
    # a proof of instability, never a floating-point impression
    # (alpha = 0: an eigenvalue exactly 0, which only the exact criterion can decide)
    assert b.stability_proof == ("Routh-Hurwitz (exact)" if alpha == 0 else
                                 "eigenvalue enclosure")
    assert "unstable" in b.reason or "not stable" in b.reason


def test_unstable_eigenvalue_is_proven():
    sys = System([[0.5, 0.0], [0.0, -1.0]], [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    b = certify_system(sys)
    assert b.stable is False and b.stability_proof == "eigenvalue enclosure"


def test_no_inputs_rejected():
    with pytest.raises(DimensionError):
        certify_system(System([[-1.0]], np.zeros((1, 0)), [[1.0]], np.zeros((1, 0))))


def test_options_are_validated():
    with pytest.raises(ValueError):
        CertifyOptions(target_rtol=0)
    with pytest.raises(ValueError):
        CertifyOptions(time_limit=-1)
    with pytest.raises(ValueError):
        CertifyOptions(prec=20)


def test_looser_target_and_time_limit():
    b = certify_system(second_order(1.0, 1e-3), target_rtol=1e-3, time_limit=30)
    assert b.certified and b.tightness <= 1e-3


def test_to_dict_is_json_ready():
    import json

    d = certify_system(second_order(1.0, 0.1)).to_dict()
    assert json.loads(json.dumps(d))["certified"] is True


# ------------------------------------------------------------------ COMPleib
COMPLEIB_CASES = ["AC15", "AC6", "HE2", "DIS1", "AGS", "REA3", "HE4", "PAS"]


@pytest.mark.parametrize("name", COMPLEIB_CASES)
def test_compleib_lqg_bracket(name):
    plant = compleib.load(name)
    K = lqg_controller(plant)
    cert = certify(plant, K)
    b = cert.bound
    cl = plant.closed_loop(K)
    ref = sweep_norm(cl)
    assert b.certified and b.stable is True
    assert ref <= b.gamma_hi, f"{name}: sweep {ref} above certified gamma_hi {b.gamma_hi}"
    assert b.gamma_lo >= ref * (1 - 1e-6)
    assert b.tightness <= 1e-6
    # the closed loop built exactly agrees with the float interconnection of systems.py
    from lmi_codesign.certify.exact import fmpq_to_float
    assert np.allclose(fmpq_to_float(cert.closed_loop[0]), cl.A, rtol=1e-14, atol=1e-14)


def test_ac15_example_controller():
    from lmi_codesign.certify.example import example_ac15

    plant, K = example_ac15()
    b = certify(plant, K).bound
    # published HIFOO static output feedback value is 15.2919: a local design cannot beat the
    # optimum by much, and the shipped one was 15.3799 when computed
    assert b.certified and 15.2 < b.gamma_lo <= b.gamma_hi < 15.5 and b.tightness <= 1e-6


@pytest.mark.parametrize("name", ["AC15", "HE2", "DIS1"])
def test_slycot_ab13dd_cross_check(name):
    plant = compleib.load(name)
    cl = plant.closed_loop(lqg_controller(plant))
    ref = ab13dd(cl)
    if ref is None:
        pytest.skip("slycot not installed")
    b = certify_system(cl)
    # AB13DD returns an attained value (<= the norm, up to its tolerance): never above gamma_hi;
    # it can underestimate on lightly damped systems (docs: theory, the H-infinity norm), so only a one-sided check
    assert ref <= b.gamma_hi * (1 + 1e-9)
    assert b.gamma_lo <= b.gamma_hi


def test_certify_rejects_foreign_controller_signals():
    from lmi_codesign.errors import ChannelError

    plant = compleib.load("AC15")
    K = static_gain(np.zeros((1, 1)), ["nope"], [plant.u[0]], "K")
    with pytest.raises(ChannelError):
        certify(plant, K)


def test_partial_controller_matches_float_loop():
    # a controller reading one measurement and driving one control: the exact loop widens it
    # (zero columns/rows for the unread measurements and undriven controls)
    from lmi_codesign.certify.exact import fmpq_to_float
    from lmi_codesign.certify.verify import verify_document
    from lmi_codesign.norms import hinf_norm

    plant = compleib.load("AC15")
    K = static_gain([[0.1]], [plant.y[1]], [plant.u[0]], "K1")
    cert = certify(plant, K)
    cl = plant.closed_loop(K)
    # the exact loop rounded to float64 is the float loop up to the rounding of one product
    # A + B2[:, 0] 0.1 C2[1, :] (entries <= 1.25: 2^-52 relative)
    for exact_m, float_m in zip(cert.closed_loop, (cl.A, cl.B, cl.C, cl.D)):
        np.testing.assert_allclose(fmpq_to_float(exact_m), float_m, rtol=0, atol=1e-15)
    # AC15 is open-loop stable and this weak feedback keeps it so: certified, the interval
    # brackets the float norm (relative 1e-9, the estimate's tolerance), and it verifies
    assert cert.certified and cert.stable is True
    g = hinf_norm(cl).value
    assert cert.gamma_lo <= g * (1 + 1e-9) and g <= cert.gamma_hi * (1 + 1e-9)
    assert verify_document(cert.to_dict()).verified


def _flexible(n: int, seed: int) -> System:
    """n/2 lightly damped modes (damping 1e-3 .. 5e-2) in a random basis of condition <= 10."""
    rng = np.random.default_rng(seed)
    k = n // 2
    A = np.zeros((2 * k, 2 * k))
    for i in range(k):
        w = 10 ** rng.uniform(-1, 2)
        z = 10 ** rng.uniform(-3, np.log10(5e-2))
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0.0, w], [-w, -2 * z * w]]
    Q, _ = np.linalg.qr(rng.standard_normal((2 * k, 2 * k)))
    T = Q @ np.diag(10 ** rng.uniform(-0.5, 0.5, 2 * k))
    return System(np.linalg.solve(T, A @ T), np.linalg.solve(T, rng.standard_normal((2 * k, 2))),
                  rng.standard_normal((2, 2 * k)) @ T, np.zeros((2, 2)))


@pytest.mark.slow
@pytest.mark.parametrize("n", [60, 120])
def test_larger_flexible_loops_meet_the_target(n):
    sys = _flexible(n, n)
    b = certify_system(sys)
    assert b.certified and b.tightness <= 1e-6
    ref = ab13dd(sys)
    if ref is not None:
        assert ref <= b.gamma_hi * (1 + 1e-9)


def test_lmi_fallback_when_riccati_gives_nothing(monkeypatch):
    from lmi_codesign.certify import bounds
    from lmi_codesign.certify.riccati import RiccatiCandidates

    monkeypatch.setattr(RiccatiCandidates, "solve", lambda self, *a, **k: None)
    b = certify_system(second_order(1.0, 0.2), options=CertifyOptions(max_inflation=1e-3,
                                                                        modal_route=False))
    assert b.certified and b.method == "lmi" and second_order_peak(0.2) <= b.gamma_hi
    monkeypatch.setattr(bounds, "_lmi_candidate", lambda *a, **k: None)
    b = certify_system(second_order(1.0, 0.2), options=CertifyOptions(max_inflation=1e-3,
                                                                        modal_route=False))
    # no bound, but stability proven by the eigenvalue enclosures
    assert not b.certified and b.gamma_lo > 0 and "no candidate" in b.reason
    assert b.stable is True and b.stability_proof == "eigenvalue enclosure"


def test_progress_callback_and_summary():
    from lmi_codesign.certify import summary

    msgs = []
    b = certify_system(second_order(1.0, 0.1), progress=msgs.append)
    assert b.certified and any("verified gamma_hi" in m for m in msgs)
    text = summary(b)
    assert "certified" in text and "rad/s" in text


def _zero_output_loop(zeta: float = 1e-4) -> System:
    """Lightly damped modes from 1e-2 to 1e2 rad/s with C = 0, D = 0 (the norm is exactly 0)."""
    blocks = []
    for w in np.logspace(-2, 2, 12):
        blocks.append(np.array([[0.0, 1.0], [-w * w, -2.0 * zeta * w]]))
    n = 2 * len(blocks)
    A = np.zeros((n, n))
    for i, b in enumerate(blocks):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = b
    rng = np.random.default_rng(5)
    T = np.eye(n) + 0.1 * rng.normal(size=(n, n))      # not block diagonal any more
    A = T @ A @ np.linalg.inv(T)
    return System(A, rng.normal(size=(n, 2)), np.zeros((1, n)), np.zeros((1, 2)))


def test_zero_output_is_certified_at_the_fallback_level_and_verifies(tmp_path):
    # analytic case: C = 0 and D = 0 exactly, A Hurwitz, so ||G||_inf = 0; the certified
    # interval is [0, 2^-40] and the certificate is re-checked by the verifier
    from lmi_codesign.certify.certificate import system_certificate
    from lmi_codesign.certify.verify import verify_file

    cl = _zero_output_loop()
    cert = system_certificate(cl, target_rtol=1e-4)
    b = cert.bound
    assert b.certified and b.stable and b.gamma_lo == 0.0 and b.gamma_hi == 2.0 ** -40
    assert b.method == "lyapunov"
    path = tmp_path / "zero.json"
    cert.write(path)
    rep = verify_file(path)
    assert rep.verified, rep.reason


def test_zero_output_of_an_unstable_loop_is_not_certified():
    cl = _zero_output_loop()
    A = cl.A.copy()
    A[0, 0] += 1.0                                    # an eigenvalue in the right half plane
    assert np.max(np.linalg.eigvals(A).real) > 0
    b = certify_system(System(A, cl.B, cl.C, cl.D))
    assert not b.certified and b.gamma_hi is None

"""Lower bounds of gamma_full for stiff flexible plants: modal form, Parrott, LMI trust, ELMO."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import minimize_scalar

from lmi_codesign.norms import hinf_norm
from lmi_codesign.synthesis.fullorder import gamma_full_channel
from lmi_codesign.synthesis.fullorder_modal import feedthrough_bound, gamma_full_modal
from lmi_codesign.synthesis.modal import real_modal_form
from lmi_codesign.systems import System

from _lmi_helpers import channel_plant, regular_random_plant


def _flexible_A(rng, modes=6):
    """Double integrator + lightly damped modes (1 .. 1e4 rad/s), mixed by a random basis."""
    blocks = [np.array([[0.0, 1.0], [0.0, 0.0]])]
    for w in np.geomspace(1.0, 1e4, modes):
        z = 10 ** rng.uniform(-3.5, -2)
        blocks.append(np.array([[0.0, 1.0], [-w * w, -2 * z * w]]))
    Ad = sla.block_diag(*blocks)
    Q = 0.3 * rng.standard_normal(Ad.shape) + np.eye(Ad.shape[0])
    return Q @ Ad @ np.linalg.inv(Q)


def test_modal_form_is_an_exact_block_diagonal_similarity():
    rng = np.random.default_rng(0)
    A = _flexible_A(rng)
    mf = real_modal_form(A)
    n = A.shape[0]
    assert mf.blocks[0] == 2 and all(b == 2 for b in mf.blocks[1:]) and sum(mf.blocks) == n
    # block diagonal, and similar to A to rounding
    assert np.linalg.norm(mf.T @ mf.A @ mf.Tinv - A) <= 1e-8 * np.linalg.norm(A)
    assert mf.residual < 1e-9
    # flexible eigenvalues preserved (the rigid pair is a rounded Jordan block: ~1e-5 noise)
    ev = np.sort_complex(np.linalg.eigvals(mf.A[2:, 2:]))
    ev0 = np.linalg.eigvals(A)
    ev0 = np.sort_complex(ev0[np.abs(ev0) > 1e-2])
    assert np.allclose(ev, ev0, rtol=1e-7, atol=0)
    # the 2x2 blocks are nearly normal, [[s, w], [-w, s]] (eigenvector rounding ~ 1e-7 here)
    i, tol = mf.blocks[0], 1e-14 * np.linalg.norm(A)
    for b in mf.blocks[1:]:
        blk = mf.A[i:i + b, i:i + b]
        assert blk[0, 0] == pytest.approx(blk[1, 1], rel=1e-6, abs=tol)
        assert blk[0, 1] == pytest.approx(-blk[1, 0], rel=1e-6, abs=tol)
        i += b


def test_parrott_feedthrough_bound_against_direct_minimization():
    """min_x ||[[a, b], [c, d + x]]|| = max(||[a b]||, ||[a; c]||) (Parrott); checked by a
    one-dimensional minimization (independent of the formula)."""
    D11 = np.array([[0.3, -0.8], [0.5, 0.2]])
    D12 = np.array([[0.0], [2.0]])
    D21 = np.array([[0.0, 0.5]])
    direct = minimize_scalar(lambda x: np.linalg.norm(D11 + D12 * x @ D21, 2),
                             bounds=(-20, 20), method="bounded",
                             options={"xatol": 1e-12}).fun
    b = feedthrough_bound(D11, D12, D21)
    assert b <= direct * (1 + 1e-9)
    assert b == pytest.approx(direct, rel=1e-6)
    # D21 = 0: the controller has no instantaneous information, the bound is ||D11||
    assert feedthrough_bound(D11, D12, np.zeros((1, 2))) == pytest.approx(
        np.linalg.norm(D11, 2), rel=1e-9)
    # a tiny but non-zero D12 counts as authority (rank tolerance 0: only lowers the bound)
    assert feedthrough_bound(np.ones((1, 1)), np.array([[1e-14]]), np.ones((1, 1))) == 0.0


def _rigid_full_control(omega=2 * np.pi * 0.173, xi=0.7):
    """Double integrator with the SOTAS template weight and *full control* (u drives both
    states and z directly), measurement theta only: the ELMO hub channel's Y-relaxation on
    its rigid-body part. Exact infimum 1 (module docstring of the test below)."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B1 = np.array([[0.0], [1.0]])
    C1 = np.array([[omega ** 2, 2 * xi * omega]])
    B2 = np.hstack([np.eye(2), np.zeros((2, 1))])
    D12 = np.array([[0.0, 0.0, 1.0]])
    C2 = np.array([[1.0, 0.0]])
    return channel_plant(A, B1, B2, C1, C2, np.ones((1, 1)), D12, np.zeros((1, 1)), name="rigid-fc")


def test_rigid_body_full_control_infimum_is_one_and_is_not_overestimated():
    """Analytic: the observer u_x = L (y - C2 xh), u_z = -C1 xh gives
    T = 1 + (2 xi w s + w^2 + 2 xi w l1) / (s^2 + l1 s + l2), which tends to 1 uniformly as the
    observer bandwidth W grows (l1 = 2 W, l2 = W^2); T(j inf) = 1, so gamma_full = 1 exactly
    (not attained). Clarabel reports "optimal" values 1.6-5 % above 1 on this LMI (the
    infimum needs unbounded variables): the bound must reject them and stay <= 1."""
    w, xi = 2 * np.pi * 0.173, 0.7
    W = 1e3
    l1, l2 = 2 * W, W * W
    T = System([[-l1, 1.0], [-l2, 0.0]], [[0.0], [1.0]],
               [[w * w, 2 * xi * w]], [[1.0]])
    # the closed loop of the explicit controller: error dynamics e' = (A - L C2) e + B1 w
    achieved = hinf_norm(T).value
    assert 1.0 <= achieved < 1.01
    plant = _rigid_full_control()
    b = gamma_full_modal(plant, conditions=("Y", "full"), time_limit=30)
    assert b.trustworthy and b.details["method"] == "feedthrough"
    assert b.gamma <= 1.0 + 1e-12 and b.gamma <= achieved
    assert "singular" in b.reason and not b.details["conditions"]["Y"]["solves"]
    # solved anyway (values for information): still never used as the bound
    b = gamma_full_modal(plant, conditions=("Y", "full"), time_limit=30, attempt_singular=True)
    assert b.gamma <= 1.0 + 1e-12 and b.details["method"] == "feedthrough"
    assert b.details["conditions"]["Y"]["value"] is None


def test_regular_plant_lmi_bound_is_trusted_and_below_a_tuned_controller():
    """Regular random plant of tests/test_fullorder.py: the order-2 controller tuned there
    reaches 0.4333659 (nonsmooth tuner); the modal Finsler LMIs must give a trustworthy bound
    below it and within 0.3 %, and agree with the projected-form solve."""
    p = regular_random_plant()
    tuned = 0.4333659
    b = gamma_full_modal(p, conditions=("X", "Y", "full"), time_limit=60)
    assert b.trustworthy and b.details["method"] in ("X", "full"), b.reason
    assert b.gamma <= tuned
    assert b.gamma >= tuned * (1 - 3e-3)
    assert b.gamma <= gamma_full_channel(p).gamma * (1 + 1e-9)
    # the coupled conditions' checked primal point: a full-order level at or above tuned
    up = b.details["upper"]
    assert up is not None and up >= b.gamma and up == pytest.approx(tuned, rel=1e-3)


def test_elmo_channels_feedthrough_bound():
    """ELMO hub and tip channels (strategy I, calibrated): D21 = 0 and D11 = 1 (the template's
    high-frequency normalization), so every proper controller has ||T_j|| >= 1."""
    from lmi_codesign.elmo.gap import channel_bounds
    from lmi_codesign.elmo.strategies import strategy_config
    from lmi_codesign.models import build_elmo

    cfg = strategy_config("I", build_elmo(variant="calibrated"))
    res = channel_bounds(cfg)
    assert set(res) == {"hub", "tip"}
    for r in res.values():
        assert r["n_states"] >= 50
        assert r["method"] == "feedthrough" and r["trustworthy"]
        assert r["gamma"] == pytest.approx(1.0, rel=1e-9) and r["gamma"] <= 1.0
    # the Y relaxation is singular there (D21 = 0): skipped, not solved, with the reason
    res = channel_bounds(cfg, channels=("hub",), conditions=("Y",))
    assert "singular" in res["hub"]["conditions"]["Y"]["reason"]
    assert res["hub"]["gamma"] == pytest.approx(1.0, rel=1e-9)


class _Chan:
    def __init__(self, name, hi):
        self.name, self.gamma_hi, self.certified = name, hi, True


class _Design:
    def __init__(self, config, his):
        self.config = config
        self.channels = tuple(_Chan(k, v) for k, v in his.items())
        self.gamma_hi = max(his.values())


def test_full_order_bound_gap_and_contradiction_guard():
    from lmi_codesign.elmo.gap import full_order_bound
    from lmi_codesign.elmo.strategies import strategy_config
    from lmi_codesign.models import build_elmo

    cfg = strategy_config("I", build_elmo(variant="calibrated"))
    out = full_order_bound(_Design(cfg, {"hub": 1.3, "tip": 1.2}))
    for key in ("gamma_full", "gamma_full_untrusted", "trustworthy", "reason", "per_channel",
                "gap", "time_s"):
        assert key in out
    assert out["trustworthy"] and out["gamma_full"] == pytest.approx(1.0)
    assert out["gap"] == pytest.approx(0.3, rel=1e-6)
    # a "certified" channel below the bound is a contradiction: never reported as trusted
    bad = full_order_bound(_Design(cfg, {"hub": 0.9, "tip": 1.2}))
    assert not bad["trustworthy"] and bad["gamma_full"] is None and bad["gap"] is None
    assert "exceeds" in bad["reason"]

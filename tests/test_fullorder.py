"""gamma_full: the full-order optimum as a lower bound, with its trustworthiness flag."""

from __future__ import annotations

import numpy as np
import pytest

from lmi_codesign import compleib
from lmi_codesign.errors import ChannelError
from lmi_codesign.norms import hinf_norm
from lmi_codesign.synthesis.bounds.fullorder import gamma_full, gamma_full_channel
from lmi_codesign.systems import System

from _lmi_helpers import channel_plant, regular_random_plant


def test_no_control_authority_gives_the_open_loop_norm():
    """With B2 = 0, D12 = 0 no controller changes T_zw: gamma_full = ||T_zw|| (analytic)."""
    A = np.array([[-0.2, 1.0], [-1.0, -0.2]])
    B1 = np.array([[0.0], [1.0]])
    C1 = np.array([[1.0, 0.0]])
    p = channel_plant(A, B1, np.zeros((2, 1)), C1, np.array([[1.0, 1.0]]), D21=np.ones((1, 1)))
    ref = hinf_norm(System(A, B1, C1, np.zeros((1, 1)))).value
    b = gamma_full_channel(p)
    assert b.trustworthy, b.reason
    assert b.gamma <= ref * (1 + 1e-9)
    assert b.gamma == pytest.approx(ref, rel=1e-4)


def test_full_information_first_order_analytic():
    """x' = -x + w + u, z = [x; u], y = [x; w]: gamma_full = 1/sqrt(2) (Riccati, by hand).

    Full information: the H-infinity Riccati -2X + (1/g^2 - 1) X^2 + 1 = 0 has a real root iff
    1 + (1 - 1/g^2) >= 0, i.e. g >= 1/sqrt(2); at g = 1/sqrt(2), X = 1 and the closed loop
    -1 + (1/g^2 - 1) X = 0 is marginal, so the infimum is 1/sqrt(2) (not attained).
    """
    p = channel_plant([[-1.0]], [[1.0]], [[1.0]], [[1.0], [0.0]], [[1.0], [0.0]],
               D11=np.zeros((2, 1)), D12=np.array([[0.0], [1.0]]),
               D21=np.array([[0.0], [1.0]]))
    b = gamma_full_channel(p)
    assert b.gamma == pytest.approx(1 / np.sqrt(2), rel=1e-3)
    assert b.gamma <= 1 / np.sqrt(2) * (1 + 1e-6)


@pytest.mark.parametrize("name, structured", [
    ("AC15", 15.1687),   # static output feedback found by the tuner here (certified)
    ("HE4", 22.8382),    # HIFOO SOF value (published, NeurIPS 2023 list)
])
def test_lower_bound_below_structured(name, structured):
    b = gamma_full(compleib.load(name))
    assert b.trustworthy, b.reason
    assert b.gamma <= structured


def test_pas_coupled_value_is_not_reported():
    """PAS is badly scaled and singular on both sides (Clarabel reports "optimal"
    with a value 40x off): its coupled value is never the bound; only the feedthrough bound (0) remains."""
    b = gamma_full(compleib.load("PAS"))
    assert b.details["method"] == "feedthrough" and b.gamma == 0.0
    assert "not trusted" in b.reason
    assert b.gap(1.0) is None            # no gap from a zero bound


def test_disagreeing_scalings_are_flagged_untrustworthy():
    """AC4 is regular, but its two scaled solves disagree by about 1.6 %: not trusted."""
    b = gamma_full(compleib.load("AC4"))
    assert not b.trustworthy and b.value is None
    assert "disagree" in b.reason or "fails" in b.reason or "not solved" in b.reason


def test_singular_plant_falls_back_on_the_regular_relaxation():
    """Most COMPleib plants have ``D21`` of deficient row rank: the coupled LMI infimum is not
    attained, so the state-feedback (R) relaxation, a lower bound of it, is what is reported;
    it is never above the coupled solver value."""
    for name in ("AC15", "AC17", "REA1"):
        b = gamma_full(compleib.load(name))
        assert b.trustworthy and b.details["method"] == "R", (name, b.reason)
        assert "singular problem" in b.reason
        assert b.gamma <= b.details["coupled_estimate"] * (1 + 1e-6)
    # REA1: the relaxation is far below the (untrusted) coupled value (0.50 vs 0.86)
    assert b.gamma < 0.7 * b.details["coupled_estimate"]


def test_multi_channel_is_max_of_channels():
    p = compleib.load("AC15")
    p1 = p.select(w=p.w[:2])
    p2 = p.select(w=p.w[2:])
    b = gamma_full([p1, p2])
    b1, b2 = gamma_full(p1), gamma_full(p2)
    assert b.gamma == pytest.approx(max(b1.gamma, b2.gamma), rel=1e-12)
    assert len(b.per_channel) == 2
    # each channel's bound is below the full problem's (fewer disturbances)
    assert max(b1.gamma, b2.gamma) <= gamma_full(p).gamma * (1 + 1e-3)


def test_gap_and_value_accessors():
    b = gamma_full(compleib.load("AC15"))
    assert b.gap(2 * b.gamma) == pytest.approx(1.0)
    with pytest.raises(ChannelError, match="at least one"):
        gamma_full([])


def test_tight_against_a_tuned_full_order_controller():
    """On a regular random plant the bound is attained by a tuned order-2 controller.

    Independent check: the nonsmooth tuner (a different method) reaches 0.4333659 with a
    state-space controller; gamma_full must be below it and within 1e-4. (python-control's
    ``hinfsyn`` reports gamma = 0.3824 on this plant while its own controller gives 0.4402: its
    gamma is not a usable reference here.)
    """
    from lmi_codesign.synthesis.config import default_structure
    from lmi_codesign.synthesis.nonsmooth.multistart import TuneOptions, tune
    from lmi_codesign.synthesis.problem import TuningProblem

    p = regular_random_plant()
    b = gamma_full(p)
    assert b.trustworthy, b.reason
    tuned = tune(TuningProblem(p, default_structure(p, 2)),
                 TuneOptions(starts=2, seed=1, certify=False)).gamma
    assert b.gamma <= tuned
    assert b.gamma >= tuned * (1 - 1e-4)


def test_parrott_feedthrough_bound_against_direct_minimization():
    """min_x ||[[a, b], [c, d + x]]|| = max(||[a b]||, ||[a; c]||) (Parrott); checked by a
    one-dimensional minimization (independent of the formula)."""
    from scipy.optimize import minimize_scalar

    from lmi_codesign.synthesis.bounds.fullorder import feedthrough_bound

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


def test_rigid_body_full_control_infimum_one_is_not_overestimated():
    """Double integrator with the SOTAS template weight (0.173 Hz, xi 0.7) and full control
    (u drives both states and z), measurement theta only: the rigid part of an ELMO hub
    channel's full-control relaxation. Analytic: the observer u_x = L (y - C2 xh),
    u_z = -C1 xh gives T = 1 + (2 xi w s + w^2 + 2 xi w l1) / (s^2 + l1 s + l2), which tends
    to 1 uniformly as the observer bandwidth grows, and T(j inf) = 1, so gamma_full = 1
    exactly (not attained). The coupled LMI's interior-point value lies above 1 on this
    singular problem; the bound must not trust it and must stay at or below 1."""
    w, xi = 2 * np.pi * 0.173, 0.7
    W = 1e3
    T = System([[-2 * W, 1.0], [-W * W, 0.0]], [[0.0], [1.0]], [[w * w, 2 * xi * w]], [[1.0]])
    achieved = hinf_norm(T).value
    assert 1.0 <= achieved < 1.01
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    p = channel_plant(A, np.array([[0.0], [1.0]]), np.hstack([np.eye(2), np.zeros((2, 1))]),
                      np.array([[w * w, 2 * xi * w]]), np.array([[1.0, 0.0]]), np.ones((1, 1)),
                      np.array([[0.0, 0.0, 1.0]]), np.zeros((1, 1)), name="rigid-fc")
    b = gamma_full_channel(p)
    assert b.trustworthy and "singular" in b.reason and "feedthrough" in b.reason
    assert b.gamma <= 1.0 + 1e-12 and b.gamma <= achieved
    assert b.gamma >= 1.0 - 1e-9

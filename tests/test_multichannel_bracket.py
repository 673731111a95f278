"""The certified bracket for several channels: per-channel L, the common-Lyapunov U, the
stacked fallback, the refinement, the bracket file and its verifier."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from lmi_codesign import compleib
from lmi_codesign.certify import format as fmt
from lmi_codesign.certify.certificate import plant_blocks
from lmi_codesign.certify.fullorder import multichannel as mc
from lmi_codesign.certify.fullorder import multichannel_lmi as ml
from lmi_codesign.certify.fullorder import verify_multi as vm
from lmi_codesign.certify.fullorder.lower import certified_lower
from lmi_codesign.certify.fullorder.multichannel_cert import bracket_document
from lmi_codesign.errors import ChannelError, CertificationError
from lmi_codesign.plants import Plant
from lmi_codesign.requirements import HinfBound
from lmi_codesign.synthesis.bounds.multichannel_upper import refine_multichannel
from lmi_codesign.synthesis.nonsmooth.optimizer import NonsmoothOptions, minimize
from lmi_codesign.synthesis.problem import TuningProblem
from lmi_codesign.tunable.blocks import StaticGain
from lmi_codesign.tunable.structure import ControllerStructure


def _two_channel_analytic() -> tuple[Plant, list]:
    """Two decoupled states. Channel ``a``: x1' = -x1 + wa, seen as y1 = x1 + na, z = [x1; u]:
    no control reaches x1, so ||T_a|| >= ||1/(s+1)|| = 1 for every controller (the plant of
    tests/test_bracket.py's no-authority case). Channel ``b``: x2' = -x2 + wb + u with full
    information (y2 = x2, y3 = wb), z = [x2; u] (optimum 1/sqrt 2 alone, tests/test_fullorder.py).
    A controller using y2, y3 only (channel a then reads 1 exactly) and the optimal
    full-information gain on channel b gives max = 1, so inf_K max_j ||T_j|| = 1 exactly."""
    A = np.diag([-1.0, -1.0])
    B1 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])           # wa, na, wb
    B2 = np.array([[0.0], [1.0]])
    C1 = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0], [0.0, 0.0]])  # x1, u, x2, u
    D12 = np.array([[0.0], [1.0], [0.0], [1.0]])
    C2 = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])          # y1, y2, y3
    D21 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    p = Plant.from_matrices(A, B1, B2, C1, C2, D12=D12, D21=D21,
                            w=["wa", "na", "wb"], u=["u"], z=["x1", "ua", "x2", "ub"],
                            y=["y1", "y2", "y3"], name="two-channel")
    return p, [("a", ["x1", "ua"], ["wa", "na"]), ("b", ["x2", "ub"], ["wb"])]


def _ac15_split() -> tuple[Plant, list]:
    """COMPleib AC15 with its four disturbances split in two channels, every output in each."""
    p = compleib.load("AC15")
    return p, [("w12", list(p.z), list(p.w[:2])), ("w34", list(p.z), list(p.w[2:]))]


@pytest.fixture(scope="module")
def ac15():
    p, ch = _ac15_split()
    return p, ch, mc.multichannel_bracket(p, ch, fallback="always")


def test_analytic_two_channels():
    p, ch = _two_channel_analytic()
    b = mc.multichannel_bracket(p, ch)
    # exact optimum 1 (docstring); L backs off by at most 2e-2 (dual.BACKOFFS)
    assert b.lo is not None and 1.0 * (1 - 2e-2) <= b.lo <= 1.0
    assert b.binding == "a"
    assert b.hi is not None and b.lo <= b.hi
    # U: a controller certified at max_j ||T_j|| <= 1.02 (measured 1.0000; margin for the
    # LMI's levels above its minimum, mc.UPPER_STEPS)
    assert b.hi <= 1.02
    assert set(b.upper_certificates) == {"a", "b"}
    assert all(c.certified for c in b.upper_certificates.values())


def test_ac15_split_bracket_and_designs(ac15):
    p, ch, b = ac15
    # both channels have a proven full-order bound; L is the larger
    assert all(c.L is not None for c in b.channels)
    assert b.lo == max(c.L for c in b.channels)
    assert b.binding == max(b.channels, key=lambda c: c.L).name
    assert b.hi is not None and b.lo <= b.hi
    # each channel is a block of AC15's one channel, so no channel's optimum exceeds the whole
    # plant's, which is at most 14.870253: the certified closed-loop norm of a full-order
    # controller of the whole plant (benchmarks/results/bracket.md, U; tolerance 1e-6 rel.)
    assert b.lo <= 14.870253 * (1 + 1e-6)
    # every controller tried is certified at or above L (U >= L on every route)
    for t in b.tried:
        assert t.gamma_hi is not None and t.gamma_hi >= b.lo


def test_ac15_split_L_below_a_tuned_sof(ac15):
    """L <= the certified max of a static output feedback tuned on the same two channels."""
    p, ch, b = ac15
    chans = mc.channel_plants(p, ch)
    blk = StaticGain("K", tuple(p.y), tuple(p.u))
    reqs = [HinfBound(tuple(q.w), tuple(q.z), name=n) for n, q in chans]
    prob = TuningProblem(p, ControllerStructure([blk]), reqs)
    res = minimize(prob, None, NonsmoothOptions(max_iter=40), raise_unstable=False)
    assert res.stable
    cert = mc.certify_max(chans, prob.controller(res.theta))
    assert cert.gamma_hi is not None
    assert b.lo <= cert.gamma_hi


def test_single_channel_agrees_with_the_single_channel_bracket():
    """channels=None: L is the single-channel certified L; U within 0.3 % of it (AC15:
    measured U/L 1.0015 with the stacked route, 1.0018 common-Lyapunov)."""
    p = compleib.load("AC15")
    b = mc.multichannel_bracket(p, None)
    assert b.lo == certified_lower(p).level
    assert b.hi is not None and b.lo <= b.hi <= b.lo * 1.003


def test_stacked_fallback_when_the_common_lmi_fails(monkeypatch):
    p, ch = _ac15_split()
    monkeypatch.setattr(ml, "min_level", lambda *a, **k: (None, "solver_error"))
    b = mc.multichannel_bracket(p, ch, max_levels=2)
    assert b.hi is not None and b.upper.method == "stacked plant"
    assert any("stacked-plant fallback" in n for n in b.notes)
    # the max is certified channel by channel: U is the largest channel norm
    assert b.hi == max(g for _, g in b.upper.per_channel)
    assert b.lo <= b.hi


def test_fallback_never_and_budget():
    """A CPU budget already spent after the first level stops the level search there."""
    p, ch = _ac15_split()
    b = mc.multichannel_bracket(p, ch, fallback="never", budget_s=1e-3)
    assert [(t.method, t.levels) for t in b.tried] == [("common-Lyapunov LMI", 1)]
    full = mc.multichannel_bracket(p, ch, fallback="never")
    assert full.tried[0].levels == len(mc.UPPER_STEPS)
    assert full.hi is not None and full.lo <= full.hi


def test_refinement_lowers_U_and_stays_above_L(ac15):
    p, ch, b = ac15
    r = refine_multichannel(p, mc.channel_plants(p, ch), b, max_iter=60)
    assert r.hi is not None and r.lo <= r.hi <= b.hi
    assert r.lo == b.lo and r.channels == b.channels


def test_bracket_file_verifies_and_tampering_is_caught(ac15):
    p, ch, b = ac15
    doc = json.loads(json.dumps(bracket_document(p, b)))
    ok = vm.verify_multichannel_document(doc, plant=plant_blocks(p))
    assert ok.verified, ok.reason
    assert ok.gamma_lo == b.lo and ok.gamma_hi == b.hi
    # one channel's closed-loop certificate altered: its own digest fails
    bad = copy.deepcopy(doc)
    bad["channels"][1]["upper"]["claims"]["gamma_hi"] = fmt.encode_float(b.hi * 0.9)
    r = vm.verify_multichannel_document(fmt.seal(bad))
    assert not r.verified and "channel 'w34' upper" in r.reason
    # one channel's lower certificate altered and resealed: its proof fails at the new level
    bad = copy.deepcopy(doc)
    low = bad["channels"][0]["lower"]
    low["claims"]["gamma_lo_any_controller"] = fmt.encode_float(b.hi * 2)
    low["claims"]["gamma_lo_decimal"] = b.hi * 2
    bad["channels"][0]["lower"] = fmt.seal(low)
    r = vm.verify_multichannel_document(fmt.seal(bad))
    assert not r.verified and "channel 'w12' lower" in r.reason
    # the file's claim of U below the largest channel norm
    bad = copy.deepcopy(doc)
    bad["claims"]["gamma_hi_any_controller"] = fmt.encode_float(b.hi * 0.99)
    r = vm.verify_multichannel_document(fmt.seal(bad))
    assert not r.verified and "largest verified channel norm" in r.reason
    # a channel's signals changed: its certificates are about another plant
    bad = copy.deepcopy(doc)
    bad["channels"][0]["w"] = bad["channels"][1]["w"]
    r = vm.verify_multichannel_document(fmt.seal(bad))
    assert not r.verified
    # a channel dropped and the claims recomputed: a true statement about fewer channels,
    # and the verdict names exactly the channels it covers (never the dropped one)
    bad = copy.deepcopy(doc)
    kept = bad["channels"][1]
    bad["channels"] = [kept]
    lo_kept = fmt.decode_float(kept["lower"]["claims"]["gamma_lo_any_controller"], "lo")
    hi_kept = fmt.decode_float(kept["upper"]["claims"]["gamma_hi"], "hi")
    bad["claims"]["gamma_lo_any_controller"] = fmt.encode_float(lo_kept)
    bad["claims"]["gamma_hi_any_controller"] = fmt.encode_float(hi_kept)
    bad["claims"]["binding_channel"] = kept["name"]
    r = vm.verify_multichannel_document(fmt.seal(bad))
    assert r.verified, r.reason
    assert "1 channel (w34: " in r.reason and "w12" not in r.reason
    assert "w12: " in ok.reason and "w34: " in ok.reason


def test_bad_input_is_named():
    p, _ = _ac15_split()
    with pytest.raises(ChannelError, match="channel 'x'"):
        mc.multichannel_bracket(p, [("x", ["nope"], [p.w[0]])])
    with pytest.raises(ValueError, match="fallback"):
        mc.multichannel_bracket(p, None, fallback="sometimes")
    with pytest.raises(ValueError, match="max_levels"):
        mc.multichannel_bracket(p, None, max_levels=0)
    with pytest.raises(ValueError, match="budget_s"):
        mc.multichannel_bracket(p, None, budget_s=-1.0)


def test_no_file_when_nothing_is_proven():
    p, ch = _ac15_split()
    b = mc.multichannel_bracket(p, ch, upper=False)
    nothing = mc.MultiChannelBracket(None, None, tuple(mc.ChannelLower(c.name, c.z, c.w, None,
                                                                       c.lower)
                                                       for c in b.channels), None, None)
    with pytest.raises(CertificationError, match="nothing proven"):
        bracket_document(p, nothing)

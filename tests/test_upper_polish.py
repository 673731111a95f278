"""The bracket's U refined by the nonsmooth optimizer (synthesis.bounds.upper_polish)."""

from __future__ import annotations

import pytest

from lmi_codesign import compleib
from lmi_codesign.certify.fullorder.bracket import certified_bracket
from lmi_codesign.certify.verify import verify_document
from lmi_codesign.synthesis.bounds.upper_polish import polish_upper, polished_bracket


@pytest.fixture(scope="module")
def he5():
    plant = compleib.load("HE5")
    return plant, certified_bracket(plant)


def test_polished_u_is_smaller_certified_and_independently_verified(he5):
    # HE5: the LMI controller certifies at 2.893 (benchmarks/results/bracket.md), while
    # python-control's hinfsyn controller reaches 1.766 (its closed-loop norm, same table): the
    # polished controller must be certified below the LMI one and can never go below what any
    # controller can do
    plant, b = he5
    assert b.U is not None
    b2, pol = polished_bracket(plant, b)
    assert pol is not None and pol.gamma_hi is not None, pol
    assert b2.U == pol.gamma_hi < b.U
    assert b2.L == b.L and b2.lower is b.lower
    assert "refined" in b2.method and any("refined" in n for n in b2.notes)
    rep = verify_document(b2.upper.certificate.to_dict())
    assert rep.verified, rep.reason
    assert rep.gamma_hi == pytest.approx(b2.U, rel=0, abs=0)
    assert b2.upper.controller.n_states == plant.n_states


def test_no_improvement_keeps_the_bracket(he5):
    plant, b = he5
    # a start claimed far below its true norm: the optimizer cannot beat it, so nothing changes
    pol = polish_upper(plant, b.upper.controller, 1e-9, max_iter=5)
    assert pol.gamma_hi is None and "no improvement" in pol.status


def test_bracket_without_u_is_returned_unchanged():
    plant = compleib.load("AC15")
    b = certified_bracket(plant, upper=False)
    b2, pol = polished_bracket(plant, b)
    assert b2 is b and pol is None

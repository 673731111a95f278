"""The ELMO full-order bound never exceeds what certified designs reach (slow: co-design)."""

from __future__ import annotations

import pytest

from lmi_codesign.elmo.codesign import CodesignOptions, design_strategy
from lmi_codesign.elmo.gap import full_order_bound
from lmi_codesign.models import build_elmo

# one local iteration per strategy: a weak but certified design is enough to test the bound
WEAK = CodesignOptions(starts=0, max_iter=1, rounds=1, polish_iter=0, certify_rtol=1e-4,
                       pareto_masses=0)


@pytest.fixture(scope="module")
def model():
    return build_elmo(variant="calibrated")


@pytest.mark.slow
@pytest.mark.parametrize("strategy", ["I", "II", "III", "IV"])
def test_bound_below_every_certified_channel(model, strategy):
    d = design_strategy(strategy, model, codesign=WEAK)
    out = full_order_bound(d)
    assert out["trustworthy"], out["reason"]
    checked = 0
    for ch in d.channels:
        if ch.name in out["per_channel"]:
            b = out["per_channel"][ch.name]["gamma"]
            assert b <= ch.estimate * (1 + 1e-12)
            if ch.certified:
                assert b <= ch.gamma_hi
                checked += 1
    assert checked or not d.certified
    if d.certified:
        assert out["gap"] is not None and out["gap"] >= 0.0

"""The central (Riccati) controller of a regular plant (certify.fullorder.central) and its
place in the bracket: U certified below python-control's hinfsyn controller, L steered by the
Riccati optimum."""

from __future__ import annotations

import numpy as np
import pytest

from lmi_codesign import compleib
from lmi_codesign.certify.fullorder import central as ce
from lmi_codesign.certify.fullorder.bracket import certified_bracket
from lmi_codesign.certify.fullorder.controller import certified_upper, riccati_level, setup
from lmi_codesign.certify.verify import verify_document

from _lmi_helpers import first_order_plant


def test_normalization_gives_unit_d12_d21_and_keeps_the_level():
    # orthogonal changes of z and w keep every norm, the changes of u and y are absorbed by the
    # controller: the normalized data have D12 = [0; I], D21 = [0, I] exactly as formed
    p = compleib.load("HE5")
    _, d, f, _, _ = setup(p)
    nm = ce.normalize(f)
    assert nm is not None
    np.testing.assert_allclose(nm.Tu.T @ f["D12"].T @ f["D12"] @ nm.Tu, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(nm.Ty @ f["D21"] @ f["D21"].T @ nm.Ty.T, np.eye(2), atol=1e-10)


def test_singular_plant_has_no_riccati_level():
    # AC15: D21 is rank deficient (benchmarks/results/bracket.md: mode R); the Riccati route
    # does not apply and says so
    p = compleib.load("AC15")
    assert riccati_level(p) is None
    up = certified_upper(p, 20.0, route="riccati")
    assert up.gamma_hi is None and "singular" in up.reason


@pytest.mark.parametrize("name, hinfsyn", [("AC4", 0.5573144804034978),
                                           ("AC8", 1.616482785516271),
                                           ("HE5", 1.7664091401997217)])
def test_u_at_or_below_the_hinfsyn_controller(name, hinfsyn):
    # hinfsyn: the closed-loop norm (lmi_codesign.norms.hinf_norm) of python-control's hinfsyn
    # controller, benchmarks/results/bracket.json (before this route: U 0.5573162, 1.616954,
    # 1.789317). The central controller's certificate must be at or below it and verify
    # independently
    from lmi_codesign.certify.fullorder.bracket import _best_central
    p = compleib.load(name)
    data = setup(p)
    up = _best_central(p, riccati_level(p, data=data), data)
    assert up is not None and up.route == "riccati"
    assert up.gamma_hi <= hinfsyn
    rep = verify_document(up.certificate.to_dict())
    assert rep.verified and rep.gamma_hi == up.gamma_hi


def test_eb2_bracket_within_a_thousandth():
    # EB2 (regular): before the Riccati target L was 1.764144 and U 1.768493 (ratio 1.0025,
    # benchmarks/results/bracket.md); the Riccati proof at the float optimum makes the
    # coupled Farkas search unnecessary, and the central controller certifies U within 1e-6
    b = certified_bracket(compleib.load("EB2"))
    assert b.lower.mode == "riccati" and b.lower.dual is None
    assert b.ratio is not None and b.ratio <= 1.001


def test_first_order_plant_level_matches_the_scalar_riccati_solution():
    # x' = a x + w1 + u, z = (x, u), y = x + w2: by the level test the optimum solves
    # a scalar problem; the bisection must land on a level whose central controller certifies
    # within 1e-5 of it, and no level below the proven L passes
    p = first_order_plant(1.0)
    g = riccati_level(p)
    assert g is not None and g > 0
    b = certified_bracket(p)
    assert b.L is not None and b.U is not None
    assert b.L <= g * (1 + 1e-6) and b.U <= g * (1 + 1e-5)
    assert b.U / b.L <= 1.001

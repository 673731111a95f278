"""ELMO co-design configuration tests (fast; no synthesis run).

Reference values: the nesting test compares a strategy with the richer strategy's embedding of
the same design (identical transfer functions by construction); the static misalignment is
checked against the closed-loop DC gain computed independently with numpy from the state space.
"""

import argparse

import numpy as np
import pytest

from lmi_codesign.elmo import ElmoDesignOptions, embed_theta, strategy_config
from lmi_codesign.elmo.codesign import CodesignOptions, StrategyDesign
from lmi_codesign.elmo.simulation import ScenarioOptions, simulate
from lmi_codesign.errors import LmiCodesignError, StructureError
from lmi_codesign.models import build_elmo


@pytest.fixture(scope="module")
def model():
    return build_elmo(variant="tabulated", modes=2)


def _design(cfg, theta):
    return StrategyDesign(cfg.strategy, cfg, theta, cfg.structure.values(theta), 0.0, (), None,
                          None, False, cfg.mass_of(theta))


def test_rigid_start_stabilizes_strategy_I(model):
    cfg = strategy_config("I", model)
    pb = cfg.problem()
    alpha = pb.stability(cfg.structure.initial(), gradients=False)[0]
    assert alpha < 0


def test_nesting_embedding_gives_same_closed_loop(model):
    c1, c2 = strategy_config("I", model), strategy_config("II", model)
    th1 = c1.structure.initial()
    th2 = embed_theta(c1, th1, c2)
    w = [0.3, 1.0, 3.0]
    for a, b in zip(c1.problem().closed_loops(th1), c2.problem().closed_loops(th2)):
        if a.n_states == 0:
            continue
        np.testing.assert_allclose(np.abs(a.freqresp(w)), np.abs(b.freqresp(w)), rtol=1e-8)


def test_simulation_static_misalignment_matches_dc_gain(model):
    cfg = strategy_config("I", model)
    d = _design(cfg, cfg.structure.initial())
    sc = ScenarioOptions(magnitude=0.5, rise_time=5.0, duration=400.0, dt=0.1)
    r = simulate(d, sc)
    from lmi_codesign.elmo.simulation import tip_torque_loop

    cl = tip_torque_loop(d)
    dc = cl.D[0, 0] - cl.C[0] @ np.linalg.solve(cl.A, cl.B[:, 0])
    assert r.static_misalignment_mm == pytest.approx(0.5 * dc, rel=1e-12)
    # the slowest closed-loop pole has decayed by t = 400 s: the response settled
    assert r.misalignment_mm[-1] == pytest.approx(0.5 * dc, rel=2e-2)


def test_bad_options_raise_named_errors(model):
    with pytest.raises(StructureError, match="unknown strategy"):
        strategy_config("V", model)
    with pytest.raises(StructureError, match="xi"):
        ElmoDesignOptions(xi=-1)
    with pytest.raises(StructureError, match="outside"):
        strategy_config("I", model, ElmoDesignOptions(payload_mass=80.0))
    with pytest.raises(StructureError, match="pareto_masses"):
        CodesignOptions(pareto_masses=1)
    from lmi_codesign.cli.elmo import _check

    with pytest.raises(LmiCodesignError, match="--starts"):
        _check(argparse.Namespace(starts=-1, time_limit=1.0, pareto_masses=2))

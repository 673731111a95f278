"""ELMO co-design configuration tests (fast; no synthesis run).

Reference values: the nesting tests compare a strategy with the richer strategy's embedding of
the same design (identical transfer functions by construction); the static misalignment is
checked against the closed-loop DC gain computed independently with numpy from the state space;
the voltage floor's static gains against the model summary's tip authorities (a float DC solve).
"""

import argparse

import numpy as np
import pytest

from lmi_codesign.elmo import ElmoDesignOptions, embed_theta, strategy_config
from lmi_codesign.elmo.design import StrategyDesign, certified_indices, ChannelBound
from lmi_codesign.elmo.evaluate import channel_values, evaluate_design
from lmi_codesign.elmo.options import CodesignOptions
from lmi_codesign.elmo.simulation import ScenarioOptions, simulate, tip_torque_loop
from lmi_codesign.errors import LmiCodesignError, StructureError
from lmi_codesign.models import build_elmo
from lmi_codesign.systems import drop_unread_states


@pytest.fixture(scope="module")
def model():
    return build_elmo(variant="tabulated", modes=2)


def _design(cfg, theta):
    return StrategyDesign.build(cfg.strategy, cfg, theta, ())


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


@pytest.mark.parametrize("simple,rich", [("I", "III"), ("II", "IV")])
def test_exact_embedding_after_dropping_unread_states_is_the_same_closed_loop(model, simple,
                                                                              rich):
    """The certified nesting rests on this: the zero-gain blocks' states are read by nothing,
    and once removed the richer strategy's channel loops *are* the simpler one's (same
    matrices, so the same certificates)."""
    cs, cr = strategy_config(simple, model), strategy_config(rich, model)
    th_s = cs.structure.initial()
    th_r = embed_theta(cs, th_s, cr)
    ps, pr = cs.problem(), cr.problem()
    loops_s = dict(zip(cs.channel_names, ps.closed_loops(th_s)))
    for ch, cl in zip(pr.channels, pr.closed_loops(th_r)):
        red = drop_unread_states(cl, range(ch.plant.system.n_states, cl.n_states))
        if ch.name in loops_s:
            ref = loops_s[ch.name]
            ref = drop_unread_states(ref, range(ps.channel(ch.name).plant.system.n_states,
                                                ref.n_states))
            for M, R in zip((red.A, red.B, red.C, red.D), (ref.A, ref.B, ref.C, ref.D)):
                np.testing.assert_array_equal(M, R)
        else:   # piezo roll-off and voltage channels: no piezo gain, no transfer
            resp = red.freqresp([0.1, 1.0, 10.0, 1e3])
            assert np.max(np.abs(resp)) <= 1e-12 * max(1.0, np.abs(red.C).max())


def test_split_separates_the_mass_term_and_the_hard_limits(model):
    cfg = strategy_config("III", model)
    names = cfg.channel_names
    assert "max_payload_mass" in names and "voltage[1]" in names and "piezo_rolloff" in names
    vals = [{"hub": 2.0, "tip": 3.0, "max_payload_mass": 4.0}.get(n, 0.5) for n in names]
    s = cfg.split(vals)
    assert s["gamma_perf"] == 4.0 and s["gamma_performance"] == 3.0
    assert s["hard"] == 0.5 and s["admissible"]
    vals[names.index("voltage[2]")] = 1.5
    assert not cfg.split(vals)["admissible"]
    # the hard channels enter the search objective scaled, the others do not
    th = embed_theta(strategy_config("I", model), strategy_config("I", model).structure.initial(),
                     cfg)
    th[cfg.structure.parameter_names.index("pd_gc1.kp")] = 0.1
    e1 = channel_values(cfg.problem(), th)
    e3 = channel_values(cfg.problem(hard_scale=3.0), th)
    # (floating-point estimates: a peak missed by the level-set iteration is recovered at the
    # closed-loop pole frequencies, within ~1e-4 of the true peak)
    for n, a, b in zip(names, e1, e3):
        assert b == pytest.approx(3.0 * a if n.startswith("voltage") else a, rel=1e-3), n


def test_mass_channel_is_one_at_the_nominal_mass_and_the_delta_range_is_the_design_range(model):
    cfg = strategy_config("I", model)
    i = cfg.structure.parameter_names.index("payload_mass.delta")
    p = cfg.structure.parameters[i]
    assert (p.lower, p.upper) == (0.0, 1.0)        # [60, 70] kg: nothing below the nominal
    ev = evaluate_design(cfg, cfg.structure.initial())
    assert ev.channels["max_payload_mass"] == pytest.approx(1.0, abs=1e-12)
    th = cfg.structure.initial()
    th[i] = 0.5                                     # 65 kg
    assert evaluate_design(cfg, th).channels["max_payload_mass"] == pytest.approx(0.5)


def test_iv_uses_the_proportional_part_of_pi_y_under_a_voltage_limit(model):
    names = strategy_config("IV", model).structure.parameter_names
    assert any(n.startswith("p_y.") for n in names) and not any(n.startswith("pi_y") for n in names)
    names = strategy_config("IV", model, ElmoDesignOptions(voltage_limit=None)).structure \
        .parameter_names
    assert any(n.startswith("pi_y.ki") for n in names)


def test_integral_voltage_floor_is_exact_and_above_the_limit(model):
    from lmi_codesign.elmo.floors import integral_voltage_floor
    from lmi_codesign.models import summarize

    f = integral_voltage_floor(model)
    auth = summarize(model).patch["tip_authority"]
    np.testing.assert_allclose(f.authority, auth, rtol=1e-6)
    # the summary's float DC solve agrees with the exact gains to its rounding (cond ~ 1e9)
    assert f.volts_per_Nm == pytest.approx(abs(f.compliance) / sum(abs(a) for a in auth),
                                           rel=1e-6)
    assert f.exceeds_limit and f.floor > 1.0
    assert f.floor == pytest.approx(f.volts_per_Nm * 0.5 / 400.0, rel=1e-12)


def test_certified_indices_need_every_channel_and_the_limits():
    def b(name, lo, hi, ok=True):
        return ChannelBound(name, lo, hi, ok, True, lo, 1.0, 0.0, "")

    bounds = [b("hub", 2.0, 2.1), b("max_payload_mass", 1.0, 1.0), b("voltage[1]", 0.4, 0.5)]
    idx = certified_indices(bounds)
    assert idx["certified"] and idx["gamma_hi"] == 2.1 and idx["hard_hi"] == 0.5
    idx = certified_indices(bounds[:2] + [b("voltage[1]", 1.2, 1.3)])
    assert not idx["certified"] and not idx["limits_met"] and idx["gamma_hi"] == 2.1
    idx = certified_indices([b("hub", 2.0, None, ok=False), bounds[1]])
    assert not idx["certified"] and idx["gamma_hi"] is None and idx["gamma_lo"] == 2.0


def test_simulation_pulse_static_misalignment_and_per_newton_metre_figures(model):
    cfg = strategy_config("I", model)
    d = _design(cfg, cfg.structure.initial())
    sc = ScenarioOptions(magnitude=0.5, ramp=5.0, hold=400.0, duration=800.0, dt=0.1)
    r = simulate(d, sc)
    cl = tip_torque_loop(d)
    dc = cl.D[0, 0] - cl.C[0] @ np.linalg.solve(cl.A, cl.B[:, 0])
    assert r.static_misalignment_mm == pytest.approx(0.5 * dc, rel=1e-12)
    # settled on the plateau, back near 0 once the torque is off
    k_plateau = np.searchsorted(r.t, sc.t_off) - 1
    assert r.misalignment_mm[k_plateau] == pytest.approx(0.5 * dc, rel=2e-2)
    assert abs(r.misalignment_mm[-1]) < 0.05 * abs(0.5 * dc)
    assert r.torque_tip[0] == 0.0 and r.torque_tip[-1] == 0.0
    out = r.to_dict()
    assert out["misalignment_mm_per_Nm"] == pytest.approx(r.max_misalignment_mm / 0.5)
    assert out["torque_at_misalignment_budget_Nm"] * out["misalignment_mm_per_Nm"] == \
        pytest.approx(17.0)


def test_bad_options_raise_named_errors(model):
    with pytest.raises(StructureError, match="unknown strategy"):
        strategy_config("V", model)
    with pytest.raises(StructureError, match="xi"):
        ElmoDesignOptions(xi=-1)
    with pytest.raises(StructureError, match="voltage_limit"):
        ElmoDesignOptions(voltage_limit=-400.0)
    with pytest.raises(StructureError, match="piezo_integral"):
        ElmoDesignOptions(piezo_integral="yes")
    with pytest.raises(StructureError, match="outside"):
        strategy_config("I", model, ElmoDesignOptions(payload_mass=80.0))
    with pytest.raises(StructureError, match="pareto_masses"):
        CodesignOptions(pareto_masses=1)
    with pytest.raises(StructureError, match="hold"):
        ScenarioOptions(hold=0.0)
    with pytest.raises(StructureError, match="after the simulated duration"):
        ScenarioOptions(hold=1000.0, duration=500.0)
    from lmi_codesign.cli.elmo import _check

    with pytest.raises(LmiCodesignError, match="--starts"):
        _check(argparse.Namespace(starts=-1, pareto_masses=2))


def test_mass_copies_equal_the_single_mass_problems(model):
    """One problem with the channels at 60 and 70 kg: each copy is the fixed-mass problem's
    channel (same closed loop), so the robust co-design optimizes the worst of them."""
    opts = ElmoDesignOptions(tune_mass=False, robust_masses=(60.0, 70.0))
    multi = strategy_config("II", model, opts)
    th = multi.structure.initial()
    vals = dict(zip(multi.channel_names, channel_values(multi.problem(), th)))
    for m in (60.0, 70.0):
        single = strategy_config("II", model, ElmoDesignOptions(tune_mass=False,
                                                                payload_mass=m))
        ref = dict(zip(single.channel_names, channel_values(single.problem(), th)))
        for name, v in ref.items():
            assert vals[f"{name}@{m:g}kg"] == pytest.approx(v, rel=1e-9), (name, m)
    with pytest.raises(StructureError, match="robust_masses"):
        ElmoDesignOptions(robust_masses=(60.0,))            # tune_mass must be False

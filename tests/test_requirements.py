"""Requirements: channel plants checked against analytic transfer functions."""

import numpy as np
import pytest

from lmi_codesign.errors import ChannelError, StructureError
from lmi_codesign.requirements import (ControllerRollOff, HinfBound, ParameterMaximization,
                                       SotasTemplate, highpass_weight)
from lmi_codesign.plants import Plant, PlantParameter
from lmi_codesign.systems import System
from lmi_codesign.synthesis.problem import TuningProblem
from lmi_codesign.tunable import PI, ControllerStructure, PlantParameterBlock, StaticGain

J, L = 3.0, 2.5          # inertia, lever arm of the point P
W_REQ, XI = 0.5, 0.7     # template bandwidth (rad/s) and damping


def rigid_body(with_point: bool = False) -> Plant:
    """J p'' = u + J w (w an angular-acceleration perturbation); outputs a, v, p (and the
    rigid motion of a point P at distance L: L a, L v, L p); measurements p, v."""
    C = [[0, 0], [0, 1], [1, 0]]
    D = [[1 / J, 1], [0, 0], [0, 0]]
    outs = ["a", "v", "p"]
    if with_point:
        C += [[0, 0], [0, L], [L, 0]]
        D += [[L / J, L], [0, 0], [0, 0]]
        outs += ["aP", "vP", "pP"]
    C += [[1, 0], [0, 1]]
    D += [[0, 0], [0, 0]]
    sys = System([[0, 1], [0, 0]], [[0, 0], [1 / J, 1]], C, D, ["u", "w"], outs + ["yp", "yv"])
    return Plant(sys, w=["w"], u=["u"], z=outs, y=["yp", "yv"])


def sof(plant):
    return ControllerStructure([StaticGain("K", plant.y, plant.u)])


def template_pd():
    """The PD law that makes the rigid body's closed loop the template: u = -J(w^2 p + 2 xi w v)."""
    return np.array([-J * W_REQ**2, -2 * XI * W_REQ * J])


# ---------------------------------------------------------------- SOTAS
@pytest.mark.parametrize("s", [0.2j, 0.5 + 0.3j, 3.0j])
def test_sotas_channel_is_wz_times_acceleration_sensitivity(s):
    plant = rigid_body()
    prob = TuningProblem(plant, sof(plant), [SotasTemplate("a", "v", "p", "w", W_REQ, XI)])
    kp, kv = -0.4, -1.3
    cl = prob.closed_loops([kp, kv])[0]
    # u = kp p + kv v: S = J s^2 / (J s^2 - kv s - kp), W_z = (s^2 + 2 xi w s + w^2) / s^2
    S = J * s**2 / (J * s**2 - kv * s - kp)
    Wz = (s**2 + 2 * XI * W_REQ * s + W_REQ**2) / s**2
    assert cl.evaluate(s)[0, 0] == pytest.approx(Wz * S, rel=1e-10)
    assert cl.is_stable() and cl.n_states == 2      # no weight states: W_z is never formed


def test_sotas_optimum_is_one_for_the_rigid_body():
    """With u = -J(w^2 p + 2 xi w v) the closed loop is exactly the template: W_z S = 1."""
    plant = rigid_body()
    prob = TuningProblem(plant, sof(plant), [SotasTemplate("a", "v", "p", "w", W_REQ, XI)])
    assert prob.objective(template_pd()) == pytest.approx(1.0, abs=1e-9)


def test_naive_template_weight_is_rejected():
    plant = rigid_body()
    Wz = SotasTemplate("a", "v", "p", "w", W_REQ, XI).weight()[0]
    assert np.allclose(Wz.poles(), 0)
    with pytest.raises(StructureError, match="unstable or marginal poles"):
        TuningProblem(plant, sof(plant), [HinfBound("w", "a", output_weight=Wz)])


def test_sotas_kinematics_are_checked():
    plant = rigid_body()
    with pytest.raises(StructureError, match="not the derivative"):
        TuningProblem(plant, sof(plant), [SotasTemplate("a", "p", "v", "w", W_REQ, XI)])


def test_sotas_auto_gain_needs_feedthrough():
    plant = rigid_body()
    with pytest.raises(StructureError, match="give disturbance_gain"):
        TuningProblem(plant, sof(plant), [SotasTemplate("v", "p", "p", "w", W_REQ, XI,
                                                        check_kinematics=False)])


def test_transported_template_equals_hub_template_for_a_rigid_structure():
    plant = rigid_body(with_point=True)
    hub = SotasTemplate("a", "v", "p", "w", W_REQ, XI, name="hub")
    tip = hub.transported_to([[L]], ["aP"], ["vP"], ["pP"], name="tip")
    prob = TuningProblem(plant, sof(plant), [hub, tip])
    th = np.array([-0.4, -1.3])
    v = prob.evaluate(th, gradients=False).values
    assert v[0] == pytest.approx(v[1], rel=1e-12)
    for s in (0.1j, 1.0 + 1.0j):
        a, b = (cl.evaluate(s)[0, 0] for cl in prob.closed_loops(th))
        assert a == pytest.approx(b, rel=1e-12)


# ---------------------------------------------------------------- parameter maximization
def parameter_plant() -> Plant:
    """A first-order plant whose pole depends on a normalized parameter (LFR, delta in [-1,1])."""
    # x' = -(2 + delta) x + u + w; z = x; y = x; the LFR: z_d = x, w_d = delta z_d, x' -= w_d
    sys = System([[-2.0]], [[1.0, 1.0, -1.0]], [[1.0], [1.0], [1.0]], np.zeros((3, 3)),
                 ["w", "u", "wd"], ["z", "y", "zd"])
    par = PlantParameter("gain", 1.0, 0.5, ("wd",), ("zd",))
    return Plant(sys, w=["w"], u=["u"], z=["z"], y=["y"], w_delta=["wd"], z_delta=["zd"],
                 parameters=(par,))


@pytest.mark.parametrize("maximize,sign", [(True, -1.0), (False, 1.0)])
def test_parameter_maximization_channel_is_weight_times_one_minus_delta(maximize, sign):
    plant = parameter_plant()
    s = ControllerStructure([StaticGain("K", ["y"], ["u"]),
                             PlantParameterBlock(plant.parameters[0])])
    req = ParameterMaximization("gain", weight=0.8, maximize=maximize)
    prob = TuningProblem(plant, s, [HinfBound("w", "z"), req])
    for delta in (-0.6, 0.0, 0.9):
        ev = prob.evaluate([-1.0, delta])
        assert ev.values[1] == pytest.approx(0.8 * (1 + sign * delta), rel=1e-12)
        np.testing.assert_allclose(ev.channels[1].peaks[0].gradient, [0.0, 0.8 * sign],
                                   atol=1e-12)
    # the static channel involves the parameter block only
    assert [s.blocks[b].name for b in prob.channel(req.name).assembly.blocks] == ["gain"]


def test_parameter_maximization_needs_a_tuned_parameter():
    plant = parameter_plant()
    with pytest.raises(StructureError, match="not tuned by the structure"):
        TuningProblem(plant, ControllerStructure([StaticGain("K", ["y"], ["u"])]),
                      [ParameterMaximization("gain")])


# ---------------------------------------------------------------- roll-off, bounds, weights
def first_order() -> Plant:
    sys = System([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], np.zeros((2, 2)), ["w", "u"],
                 ["z", "y"])
    return Plant(sys, w=["w"], u=["u"], z=["z"], y=["y"])


@pytest.mark.parametrize("s", [0.5j, 2.0 + 1.0j])
def test_rolloff_closed_loop_is_w_k_s_and_open_loop_is_w_k(s):
    plant = first_order()
    Wc = highpass_weight(2.0, low_gain=0.1, high_gain=10.0)
    st = ControllerStructure([PI("c", "y", "u")])
    kp, ki = -0.5, -0.2
    K = kp + ki / s
    G = 1 / (s + 1)
    W = Wc.evaluate(s)[0, 0]
    p1 = TuningProblem(plant, st, [ControllerRollOff(Wc, name="ro")])
    assert p1.closed_loops([kp, ki])[0].evaluate(s)[0, 0] == pytest.approx(
        W * K / (1 - G * K), rel=1e-10)            # u = K (y + n), y = G u: K / (1 - G K)
    st2 = ControllerStructure([StaticGain("g", ["y"], ["u"])])
    p2 = TuningProblem(plant, st2, [ControllerRollOff(Wc, closed_loop=False, name="ro")])
    assert p2.closed_loops([kp])[0].evaluate(s)[0, 0] == pytest.approx(W * kp, rel=1e-12)


def test_highpass_weight_gains():
    W = highpass_weight(3.0, low_gain=0.1, high_gain=10.0, order=2)
    assert abs(W.evaluate(3.0j)[0, 0]) == pytest.approx(1.0, rel=1e-12)
    assert abs(W.evaluate(0.0)[0, 0]) == pytest.approx(0.1, rel=1e-12)
    assert abs(W.D[0, 0]) == pytest.approx(10.0, rel=1e-12)
    with pytest.raises(StructureError):
        highpass_weight(1.0, low_gain=2.0)


def test_hinf_bound_weights_and_normalization():
    plant = first_order()
    st = ControllerStructure([StaticGain("g", ["y"], ["u"])])
    prob = TuningProblem(plant, st, [HinfBound("w", "z", bound=4.0, output_weight=2.0,
                                               input_weight=[3.0])])
    # T = 1 / (s + 1 - k): with k = -1 the norm is 1/2; weighted 2 * 3 / 2 / 4 = 0.75
    assert prob.objective([-1.0]) == pytest.approx(0.75, rel=1e-9)


def test_signal_points_input_at_control_output_at_control():
    plant = first_order()
    st = ControllerStructure([StaticGain("g", ["y"], ["u"])])
    prob = TuningProblem(plant, st, [HinfBound("u", "u", name="ks")])
    k, s = -2.0, 1.0j
    # input disturbance d at u: u = k y, y = G (u + d) -> u = k G d / (1 - k G)
    G = 1 / (s + 1)
    assert prob.closed_loops([k])[0].evaluate(s)[0, 0] == pytest.approx(k * G / (1 - k * G))


def test_unknown_signal_and_duplicate_names_are_named_errors():
    plant = first_order()
    st = ControllerStructure([StaticGain("g", ["y"], ["u"])])
    with pytest.raises(ChannelError, match="unknown signal 'nope'"):
        TuningProblem(plant, st, [HinfBound("w", "nope")])
    with pytest.raises(StructureError, match="used more than once"):
        TuningProblem(plant, st, [HinfBound("w", "z", name="a"), HinfBound("w", "z", name="a")])


def test_config_file_builds_every_block_and_requirement_type():
    from lmi_codesign.synthesis.config import config_from_dict
    from lmi_codesign.errors import InputFormatError

    plant = rigid_body(with_point=True)
    data = {
        "blocks": [{"type": "static", "name": "K", "inputs": ["yp", "yv"], "outputs": ["u"],
                    "bounds": [-10, 10]}],
        "requirements": [
            {"type": "sotas", "name": "hub", "acceleration": ["a"], "velocity": ["v"],
             "position": ["p"], "disturbance": ["w"], "bandwidth_hz": W_REQ / (2 * np.pi)},
            {"type": "transport", "of": "hub", "name": "tip", "phi": [[L]],
             "acceleration": ["aP"], "velocity": ["vP"], "position": ["pP"]},
            {"type": "rolloff", "weight": {"highpass": {"crossover": 2.0}}, "inputs": ["yp"]},
            {"type": "hinf", "inputs": ["w"], "outputs": ["p"],
             "output_weight": {"num": [1.0], "den": [1.0, 1.0]}},
        ]}
    cfg = config_from_dict(data, plant)
    prob = TuningProblem(plant, cfg.structure, cfg.requirements)
    assert prob.channel_names == ("hub", "tip", "rolloff", "hinf")
    v = prob.evaluate(template_pd(), gradients=False).values
    assert v[0] == pytest.approx(1.0, abs=1e-9) and v[1] == pytest.approx(1.0, abs=1e-9)
    with pytest.raises(InputFormatError, match="earlier sotas requirement"):
        config_from_dict({"blocks": data["blocks"],
                          "requirements": [{"type": "transport", "of": "x", "phi": [[1]],
                                            "acceleration": ["aP"], "velocity": ["vP"],
                                            "position": ["pP"]}]}, plant)
    with pytest.raises(InputFormatError, match="unknown block type"):
        config_from_dict({"blocks": [{"type": "lqr", "name": "x"}]}, plant)


def test_siso_weight_repeats_on_a_mimo_channel():
    """A SISO weight on an n-signal channel is repeated on the diagonal (its copies get their
    own signal and state names; found when the piezo roll-off weighted 3 voltages)."""
    from lmi_codesign.requirements import as_weight, highpass_weight

    W = highpass_weight(10.0)
    W3 = as_weight(W, 3, "test")
    assert (W3.n_inputs, W3.n_outputs, W3.n_states) == (3, 3, 3)
    G = W3.evaluate(2.0j)
    np.testing.assert_allclose(G, W.evaluate(2.0j)[0, 0] * np.eye(3), rtol=1e-14)

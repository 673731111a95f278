"""python-control interop: named signals in and out, channel groups, discrete time rejected."""

from __future__ import annotations

import control
import numpy as np
import pytest

from lmi_codesign import Plant, System
from lmi_codesign.errors import ChannelError, DimensionError


def _interconnected_plant() -> control.StateSpace:
    # a mass with a force actuator lag, position sensor with noise, weighted error and effort
    mass = control.ss([[0, 1], [0, -0.1]], [[0, 0], [1, 1]], [[1, 0]], [[0, 0]],
                      inputs=["f", "d"], outputs=["x"], states=["pos", "vel"], name="mass")
    lag = control.tf([1.0], [0.1, 1.0], inputs="u", outputs="f", name="lag")
    sensor = control.summing_junction(inputs=["x", "n"], output="y", name="sensor")
    w_e = control.tf([2.0], [1.0, 0.5], inputs="x", outputs="z_x", name="W_e")
    w_u = control.tf([0.1], [1.0], inputs="u", outputs="z_u", name="W_u")
    return control.interconnect([mass, lag, sensor, w_e, w_u], inputs=["d", "n", "u"],
                                outputs=["z_x", "z_u", "y"], name="P")


def test_plant_from_interconnect_keeps_names_and_groups():
    P = _interconnected_plant()
    # order of the groups differs from the system's signal order on purpose
    plant = Plant.from_control(P, w=["n", "d"], u=["u"], z=["z_u", "z_x"], y=["y"])
    assert plant.name == "P"
    assert plant.system.inputs == ("d", "n", "u") and plant.system.outputs == ("z_x", "z_u", "y")
    assert (plant.w, plant.u, plant.z, plant.y) == (("n", "d"), ("u",), ("z_u", "z_x"), ("y",))
    assert plant.system.states == tuple(P.state_labels)
    # the HIFOO blocks follow the groups' order: B1 columns are (n, d), C1 rows (z_u, z_x)
    ii = [P.input_labels.index(n) for n in ("n", "d")]
    oo = [P.output_labels.index(n) for n in ("z_u", "z_x")]
    np.testing.assert_array_equal(plant.B1, P.B[:, ii])
    np.testing.assert_array_equal(plant.C1, P.C[oo, :])
    np.testing.assert_array_equal(plant.D21, P.D[np.ix_([2], ii)])
    # python-control's own frequency response of a channel equals ours
    w = np.array([0.03, 1.0, 40.0])
    ours = plant.system.subsystem(["d"], ["z_x"]).freqresp(w)[:, 0, 0]
    theirs = np.array([P(1j * wk)[0, 0] for wk in w])
    np.testing.assert_allclose(ours, theirs, rtol=1e-12)


def test_plant_from_control_names_missing_or_unassigned_signals():
    P = _interconnected_plant()
    with pytest.raises(ChannelError, match="'w'.*'dist'"):
        Plant.from_control(P, w=["dist"], u=["u"], z=["z_x", "z_u"], y=["y"])
    with pytest.raises(ChannelError, match=r"\['n'\] belong to no channel group"):
        Plant.from_control(P, w=["d"], u=["u"], z=["z_x", "z_u"], y=["y"])


def test_system_round_trip_keeps_names_and_data():
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    sys = System(A, [[1.0], [0.5]], [[1.0, 0.0], [0.0, 1.0]], [[0.0], [0.25]],
                 inputs=["torque"], outputs=["angle", "rate"], states=["q", "qd"],
                 name="joint")
    pc = sys.to_control()
    assert isinstance(pc, control.StateSpace)
    assert (pc.input_labels, pc.output_labels, pc.state_labels) == (
        ["torque"], ["angle", "rate"], ["q", "qd"])
    assert pc.name == "joint"
    back = System.from_control(pc)
    assert (back.inputs, back.outputs, back.states, back.name) == (
        sys.inputs, sys.outputs, sys.states, sys.name)
    for M in "ABCD":
        np.testing.assert_array_equal(getattr(back, M), getattr(sys, M))


def test_transfer_function_and_static_gain_convert():
    tf = control.tf([1.0, 3.0], [1.0, 3.0, 2.0], inputs="e", outputs="v", name="G")
    sys = System.from_control(tf)
    assert sys.inputs == ("e",) and sys.outputs == ("v",) and sys.n_states == 2
    assert sys.name == "G"      # not python-control's "G$converted"
    assert sys.evaluate(1j)[0, 0] == pytest.approx(complex(tf(1j)), rel=1e-12)
    k = System.from_control(control.ss([], [], [], [[3.0]], inputs="a", outputs="b"))
    assert k.n_states == 0 and k.D[0, 0] == 3.0 and k.inputs == ("a",)
    # an unnamed python-control system gets no name (not its generated 'sys[k]')
    assert System.from_control(control.tf([1.0], [1.0, 1.0])).name == ""


def test_controller_and_closed_loop_back_as_named_statespace():
    P = _interconnected_plant()
    plant = Plant.from_control(P, w=["d", "n"], u=["u"], z=["z_x", "z_u"], y=["y"])
    K = System([[0.0]], [[1.0]], [[-0.5]], [[-2.0]], inputs=["y"], outputs=["u"], name="K")
    cl = plant.closed_loop(K).to_control()
    assert cl.input_labels == ["d", "n"] and cl.output_labels == ["z_x", "z_u"]
    # python-control closes the same loop by names
    ref = control.interconnect([P, K.to_control()], inputs=["d", "n"], outputs=["z_x", "z_u"])
    for wk in (0.01, 0.7, 30.0):
        np.testing.assert_allclose(cl(1j * wk), ref(1j * wk), rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize("make", [
    lambda: control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=0.1),
    lambda: control.tf([1.0], [1.0, -0.5], dt=True),
], ids=["ss dt=0.1", "tf dt=True"])
def test_discrete_time_is_rejected(make):
    sys = make()
    with pytest.raises(DimensionError, match="continuous-time"):
        System.from_control(sys)
    with pytest.raises(DimensionError, match="continuous-time"):
        Plant.from_control(sys, w=["u[0]"], u=[], z=["y[0]"], y=[])


def test_not_a_control_system_is_rejected():
    with pytest.raises(DimensionError, match="expected a control.StateSpace"):
        System.from_control(np.eye(2))

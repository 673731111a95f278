"""Tunable blocks and their stacking: realizations, affine forms, Jacobians, named errors."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lmi_codesign.errors import StructureError
from lmi_codesign.plants import PlantParameter
from lmi_codesign.systems import System
from lmi_codesign.tunable import (PD, PI, PID, ControllerStructure, ParameterSpec,
                                  PlantParameterBlock, StateSpaceBlock, StaticGain)

S_POINTS = (0.3 + 1.1j, 2.0j, 5.0 - 0.5j)


def tf_of(sys: System, s: complex) -> np.ndarray:
    return sys.evaluate(s)


# ---------------------------------------------------------------- realizations (analytic)
@pytest.mark.parametrize("s", S_POINTS)
def test_pid_transfer_function_is_the_parallel_form(s):
    kp, ki, kd, tau = 1.5, -0.7, 0.3, 0.05
    b = PID("c", "e", "u", tau=tau)
    K = tf_of(b.realize([kp, ki, kd]), s)[0, 0]
    assert K == pytest.approx(kp + ki / s + kd * s / (tau * s + 1), rel=1e-12)


@pytest.mark.parametrize("s", S_POINTS)
def test_pi_and_pd_transfer_functions(s):
    assert tf_of(PI("c", "e", "u").realize([2.0, 3.0]), s)[0, 0] == pytest.approx(2 + 3 / s)
    pd = PD("c", "e", "u", tau=0.2, tune_tau=True)
    assert tf_of(pd.realize([1.0, 4.0, 0.5]), s)[0, 0] == pytest.approx(
        1 + 4 * s / (0.5 * s + 1), rel=1e-12)


def test_pid_with_fixed_tau_is_affine_and_tunable_tau_is_not():
    assert PID("c", "e", "u", tau=0.1).affine() is not None
    assert PID("c", "e", "u", tau=0.1, tune_tau=True).affine() is None
    assert PID("c", "e", "u", tune_tau=True).parameter_names == (
        "c.kp", "c.ki", "c.kd", "c.tau")


@pytest.mark.parametrize("block", [
    PID("a", "e", "u", tau=0.1, tune_tau=True), PD("b", "e", "u", tune_tau=True, tau=0.3),
    StaticGain("g", ["y1", "y2"], ["u1", "u2", "u3"]), StateSpaceBlock("k", ["y"], ["u"], 2),
    PI("p", "e", "u")])
def test_jacobian_matches_finite_differences(block):
    rng = np.random.default_rng(3)
    t = np.array([p.initial for p in block.parameters]) + 0.3 * rng.standard_normal(
        block.n_parameters)
    t = np.clip(t, [p.lower for p in block.parameters], [p.upper for p in block.parameters])
    J = block.jacobian(t)
    h = 1e-7
    for i in range(block.n_parameters):
        e = np.zeros_like(t)
        e[i] = h * max(1.0, abs(t[i]))
        fd = (block.matrix(t + e) - block.matrix(t - e)) / (2 * e[i])
        np.testing.assert_allclose(J[i], fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_static_gain_mask_and_fixed_entries():
    mask = [[True, False], [False, True]]
    g = StaticGain("dec", ["y1", "y2"], ["u1", "u2"], mask=mask, fixed=[[0, 7.0], [0, 0]])
    assert g.parameter_names == ("dec.k[0,0]", "dec.k[1,1]")
    np.testing.assert_array_equal(g.matrix([1.0, 2.0]), [[1.0, 7.0], [0.0, 2.0]])
    with pytest.raises(StructureError, match="mask must have shape"):
        StaticGain("bad", ["y1"], ["u1"], mask=[[True, True]])


def test_state_space_block_initial_realization_and_strictly_proper():
    init = System([[-1.0]], [[2.0]], [[3.0]], [[0.5]])
    b = StateSpaceBlock("k", ["y"], ["u"], order=1, initial=init)
    np.testing.assert_array_equal(b.matrix(b.initial_theta()), [[-1, 2], [3, 0.5]])
    sp = StateSpaceBlock("k", ["y"], ["u"], order=2, strictly_proper=True)
    assert not any(".D[" in n for n in sp.parameter_names)
    assert sp.n_parameters == 4 + 2 + 2


def test_plant_parameter_block_is_delta_identity():
    par = PlantParameter("m", 65.0, 5.0, ("wd1", "wd2"), ("zd1", "zd2"), "kg")
    b = PlantParameterBlock(par)
    assert b.inputs == ("zd1", "zd2") and b.outputs == ("wd1", "wd2")
    np.testing.assert_array_equal(b.matrix([0.4]), 0.4 * np.eye(2))
    assert b.physical_value(0.4) == pytest.approx(67.0)
    with pytest.raises(StructureError, match=r"\[-1, 1\]"):
        PlantParameterBlock(par, bounds=(-2.0, 1.0))


# ---------------------------------------------------------------- named errors
def test_inverted_bounds_are_named_errors():
    with pytest.raises(StructureError, match="inverted bounds"):
        ParameterSpec("b.k", 1.0, -1.0)
    with pytest.raises(StructureError, match="inverted bounds"):
        PID("c", "e", "u", bounds={"kp": (3.0, 1.0)})
    with pytest.raises(StructureError, match="inverted tau bounds"):
        PD("c", "e", "u", tune_tau=True, tau_bounds=(1.0, 0.1))
    with pytest.raises(StructureError, match="inverted bounds"):
        PlantParameterBlock(PlantParameter("m", 1.0, 1.0, ("a",), ("b",)), bounds=(0.5, -0.5))


def test_unknown_parameter_and_bad_initial_are_named_errors():
    with pytest.raises(StructureError, match="unknown parameters"):
        PID("c", "e", "u", bounds={"kx": (0, 1)})
    with pytest.raises(StructureError, match="not a finite number within its bounds"):
        PI("c", "e", "u", bounds=(0.0, 1.0), initial_values={"kp": 2.0})
    with pytest.raises(StructureError, match="reads one signal"):
        PID("c", ["e1", "e2"], "u")
    with pytest.raises(StructureError, match="without dots"):
        PI("a.b", "e", "u")


def test_structure_duplicate_names_and_signal_clash():
    with pytest.raises(StructureError, match="more than once"):
        ControllerStructure([PI("c", "e", "u"), PI("c", "f", "v")])
    with pytest.raises(StructureError, match="both read and driven"):
        ControllerStructure([PI("a", "e", "u"), PI("b", "u", "v")])


# ---------------------------------------------------------------- stacking
def test_shared_signals_add_and_parameter_names_are_unique():
    pid = PID("hub", "theta", "T", tau=0.2)
    pd = PD("tip", "y", "T", tau=0.05)
    pi = PI("pz", "y", "v")
    s = ControllerStructure([pid, pd, pi])
    assert s.inputs == ("theta", "y") and s.outputs == ("T", "v")
    assert len(set(s.parameter_names)) == s.n_parameters == 3 + 2 + 2
    th = np.array([1.0, 0.5, 0.2, -2.0, 0.3, 0.7, 0.1])
    K = s.controller(th)
    for z in S_POINTS:
        Kz = K.evaluate(z)
        assert Kz[0, 0] == pytest.approx(pid.realize(th[:3]).evaluate(z)[0, 0])
        assert Kz[0, 1] == pytest.approx(pd.realize(th[3:5]).evaluate(z)[0, 0])
        assert Kz[1, 1] == pytest.approx(pi.realize(th[5:]).evaluate(z)[0, 0])
        assert Kz[1, 0] == 0


def test_structure_values_theta_random_start_and_control_part():
    par = PlantParameter("m", 65.0, 5.0, ("wd",), ("zd",))
    s = ControllerStructure([PI("c", "y", "u", bounds={"kp": (-1.0, 2.0)}),
                             PlantParameterBlock(par, initial=0.25)])
    assert s.values(s.initial()) == {"c.kp": 0.0, "c.ki": 0.0, "m.delta": 0.25}
    np.testing.assert_array_equal(s.theta({"c.ki": 3.0}), [0.0, 3.0, 0.25])
    with pytest.raises(StructureError, match="no parameter named"):
        s.theta({"c.kd": 1.0})
    rng = np.random.default_rng(0)
    for _ in range(50):
        t = s.random_start(rng)
        assert np.all(t >= s.lower) and np.all(t <= s.upper)
    cp = s.control_part(s.initial())
    assert cp.inputs == ("y",) and cp.outputs == ("u",)
    assert [b.name for b in s.parameter_blocks] == ["m"]


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-5, 5), min_size=9, max_size=9))
def test_structure_affine_form_reproduces_the_matrix(values):
    s = ControllerStructure([PID("a", "y1", "u", tau=0.1), PD("b", "y2", "u", tau=0.3),
                             StaticGain("g", ["y1", "y2"], ["v"])])
    # 3 + 2 + 2 = 7 parameters; use the first 7 draws
    th = np.array(values[:7])
    M0, Ms = s.affine()
    np.testing.assert_allclose(M0 + np.tensordot(th, Ms, axes=(0, 0)), s.matrix(th),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(s.jacobian(th), Ms, atol=0)

"""TuningProblem: closed loops against an independent interconnection, exact gradients against
finite differences (norm peaks, all active peaks, spectral abscissa, peak Hessians)."""

import numpy as np
from scipy.optimize import minimize_scalar
import pytest

from lmi_codesign import compleib
from lmi_codesign.errors import StructureError
from lmi_codesign.norms import hinf_norm, sigma_max
from lmi_codesign.plants import Plant, PlantParameter
from lmi_codesign.requirements import HinfBound, ParameterMaximization
from lmi_codesign.synthesis._hinf import hinf_fast
from lmi_codesign.synthesis.problem import TuningProblem
from lmi_codesign.systems import System, connect
from lmi_codesign.tunable import (PD, PID, ControllerStructure, PlantParameterBlock,
                                  StateSpaceBlock, StaticGain)


def lfr_plant() -> Plant:
    """Two lightly damped modes, a parameter channel with feedthrough (D_dd = 0.5) and D22 != 0
    (y depends directly on u), so that every term of the LFT formulas is exercised."""
    A = np.array([[0, 1, 0, 0], [-1, -0.2, 0, 0], [0, 0, 0, 1], [0, 0, -9, -0.6]])
    #            w    u    wd
    B = np.array([[0, 0, 0], [1, 1, 0.3], [0, 0, 0], [0.5, 1, -0.4]])
    C = np.array([[1, 0, 1, 0],        # z
                  [1, 0, 0.5, 0],      # y1
                  [0, 1, 0, 0.2],      # y2
                  [0.4, 0, 0.3, 0]])   # zd
    D = np.array([[0, 0, 0], [0, 0.3, 0], [0, 0, 0], [0, 0.2, 0.5]])
    sys = System(A, B, C, D, ["w", "u", "wd"], ["z", "y1", "y2", "zd"])
    par = PlantParameter("stiff", 1.0, 0.3, ("wd",), ("zd",))
    return Plant(sys, w=["w"], u=["u"], z=["z"], y=["y1", "y2"], w_delta=["wd"],
                 z_delta=["zd"], parameters=(par,))


def lfr_problem():
    plant = lfr_plant()
    s = ControllerStructure([PID("pid", "y1", "u", tau=0.2, tune_tau=True),
                             PD("pd", "y2", "u", tau=0.1),
                             PlantParameterBlock(plant.parameters[0])])
    reqs = [HinfBound("w", "z", name="perf"), HinfBound("u", "y1", name="ds"),
            ParameterMaximization("stiff", weight=0.5)]
    return plant, s, TuningProblem(plant, s, reqs)


THETA = np.array([-0.3, -0.05, -0.1, 0.25, -0.2, 0.05, 0.35])


def fd_grad(f, x, h=1e-6):
    g = np.zeros_like(x)
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h * max(1.0, abs(x[i]))
        g[i] = (f(x + e) - f(x - e)) / (2 * e[i])
    return g


def test_closed_loop_matches_an_independent_interconnection():
    plant, s, prob = lfr_problem()
    K = s.controller(THETA)
    ref = connect(plant.system, K)                  # both LFTs by signal names
    cl = prob.closed_loops(THETA)[0]
    for z in (0.3j, 1.0 + 2.0j, 3.0j):
        assert cl.evaluate(z)[0, 0] == pytest.approx(
            ref.subsystem(["w"], ["z"]).evaluate(z)[0, 0], rel=1e-10)
    assert prob.evaluate(THETA).stable


@pytest.mark.parametrize("channel", [0, 1, 2])
def test_norm_gradient_matches_finite_differences(channel):
    _, _, prob = lfr_problem()
    ev = prob.evaluate(THETA)
    g = ev.channels[channel].peaks[0].gradient
    fd = fd_grad(lambda x: prob.evaluate(x, gradients=False).values[channel], THETA)
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-7 * np.abs(fd).max())


def test_gradient_on_compleib_dynamic_controller():
    p = compleib.load("AC15")
    s = ControllerStructure([StateSpaceBlock("K", p.y, p.u, order=2)])
    prob = TuningProblem(p, s)
    rng = np.random.default_rng(7)
    for _ in range(200):
        th = 0.05 * rng.standard_normal(s.n_parameters)
        th[:4] = [-1.0, 0.3, -0.2, -2.0]
        if prob.evaluate(th, gradients=False).stable:
            break
    ev = prob.evaluate(th)
    fd = fd_grad(prob.objective, th, h=1e-7)
    np.testing.assert_allclose(ev.gradient, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def two_peak_problem():
    """A SISO loop with two resonances of similar height: two active peaks."""
    A = np.array([[0, 1, 0, 0], [-1, -0.1, 0, 0], [0, 0, 0, 1], [0, 0, -16, -0.4]])
    B = np.array([[0, 0], [1, 1], [0, 0], [4.0, 1]])
    C = np.array([[1, 0, 1, 0], [1, 0, 0.2, 0]])
    sys = System(A, B, C, np.zeros((2, 2)), ["w", "u"], ["z", "y"])
    plant = Plant(sys, w=["w"], u=["u"], z=["z"], y=["y"])
    return TuningProblem(plant, ControllerStructure([PD("pd", "y", "u", tau=0.05)]))


def test_every_active_peak_has_the_gradient_of_its_local_maximum():
    prob = two_peak_problem()
    th = np.array([-0.05, -0.08])
    ev = prob.evaluate(th, peak_tol=0.9)
    peaks = [pk for pk in ev.peaks if pk.index == 0]
    assert len(peaks) >= 2 and len({round(pk.frequency, 3) for pk in peaks}) >= 2

    def local_max(x, w0):
        # an independent local maximization (scipy's bounded Brent search on the log frequency)
        cl = prob.closed_loops(x)[0]
        r = minimize_scalar(lambda lw: -sigma_max(cl, float(np.exp(lw)))[0],
                            bounds=(np.log(0.9 * w0), np.log(1.1 * w0)), method="bounded",
                            options={"xatol": 1e-12})
        return -r.fun

    for pk in peaks:
        if pk.frequency == 0:
            continue
        fd = fd_grad(lambda x: local_max(x, pk.frequency), th)
        np.testing.assert_allclose(pk.gradient, fd, rtol=1e-4, atol=1e-6)


def test_spectral_abscissa_gradient_matches_finite_differences():
    _, _, prob = lfr_problem()
    alpha, items = prob.stability(THETA, tol=0.0)
    assert items
    fd = fd_grad(lambda x: prob.stability(x, gradients=False)[0], THETA)
    np.testing.assert_allclose(items[0][1], fd, rtol=1e-5, atol=1e-7 * np.abs(fd).max())


def test_peak_hessian_matches_finite_differences_of_the_gradient():
    _, _, prob = lfr_problem()
    ev = prob.evaluate(THETA)
    pk = ev.channels[0].peaks[0]
    H = prob.peak_hessian(THETA, pk)
    Hfd = np.zeros_like(H)
    for i in range(THETA.size):
        e = np.zeros_like(THETA)
        e[i] = 1e-3          # central differences: O(h^2); smaller h meets the peak's noise
        Hfd[:, i] = (prob.evaluate(THETA + e).channels[0].peaks[0].gradient
                     - prob.evaluate(THETA - e).channels[0].peaks[0].gradient) / 2e-3
    np.testing.assert_allclose(H, Hfd, rtol=2e-3, atol=2e-4 * np.abs(Hfd).max())


def test_fast_norm_agrees_with_the_reference_norm():
    rng = np.random.default_rng(11)
    for k in range(20):
        n = 2 + k % 7
        A = rng.standard_normal((n, n))
        A -= (np.max(np.linalg.eigvals(A).real) + 0.05 + 0.5 * rng.random()) * np.eye(n)
        if k % 3 == 0:   # lightly damped modes
            w = rng.uniform(0.5, 5.0, n // 2)
            A = np.zeros((n, n))
            for i, wi in enumerate(w):
                A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0, 1], [-wi**2, -0.002 * wi]]
            if n % 2:
                A[-1, -1] = -1.0
        B, C = rng.standard_normal((n, 2)), rng.standard_normal((3, n))
        D = 0.1 * rng.standard_normal((3, 2))
        ref = hinf_norm(System(A, B, C, D), rtol=1e-10).value
        assert hinf_fast(A, B, C, D, rtol=1e-10).value == pytest.approx(ref, rel=1e-8)


def test_block_with_missing_signals_is_a_named_error():
    plant = lfr_plant()
    with pytest.raises(StructureError, match="signals missing from plant"):
        TuningProblem(plant, ControllerStructure([StaticGain("K", ["y1", "nope"], ["u"])]))
    with pytest.raises(StructureError, match="not parameters of plant"):
        TuningProblem(plant, ControllerStructure([StaticGain("K", ["y1"], ["u"])]),
                      fixed_parameters={"mass": 1.0})


def test_untuned_parameter_is_closed_at_its_fixed_value():
    plant = lfr_plant()
    s = ControllerStructure([StaticGain("K", ["y1"], ["u"])])
    prob = TuningProblem(plant, s, fixed_parameters={"stiff": 1.3})     # delta = 1
    ref = connect(plant.system, plant.parameters[0].block(1.0))
    ref = connect(ref, s.controller([-0.2])).subsystem(["w"], ["z"])
    assert prob.closed_loops([-0.2])[0].evaluate(1j)[0, 0] == pytest.approx(
        ref.evaluate(1j)[0, 0], rel=1e-10)

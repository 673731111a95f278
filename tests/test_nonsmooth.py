"""The nonsmooth optimizer and the multistart: published COMPleib values, certification,
stabilization, bounds, stopping rules, determinism."""

import math

import numpy as np
import pytest

from lmi_codesign import compleib
from lmi_codesign.compleib import PUBLISHED_SOF
from lmi_codesign.errors import StabilizationError, StructureError
from lmi_codesign.plants import Plant
from lmi_codesign.synthesis import available_methods
from lmi_codesign.synthesis.nonsmooth._qp import direction
from lmi_codesign.synthesis.nonsmooth.multistart import TuneOptions, run_start, start_point, tune
from lmi_codesign.synthesis.nonsmooth.optimizer import NonsmoothOptions, minimize
from lmi_codesign.synthesis.problem import TuningProblem
from lmi_codesign.systems import System
from lmi_codesign.tunable import ControllerStructure, StaticGain


def sof_problem(name: str) -> TuningProblem:
    p = compleib.load(name)
    return TuningProblem(p, ControllerStructure([StaticGain("K", p.y, p.u)]))


def test_ac15_static_output_feedback_reaches_hifoo_and_is_certified():
    """AC15 SOF: HIFOO 15.2919 (PUBLISHED_SOF, NeurIPS 2023 listing); within 1 % or below."""
    prob = sof_problem("AC15")
    lines = []
    res = tune(prob, TuneOptions(starts=5, seed=1), progress=lines.append)
    target = PUBLISHED_SOF["AC15"]["HIFOO"]
    assert res.certified and res.stable
    assert res.gamma_hi <= target * 1.01
    # the optimizer's gamma is a float estimate with relative tolerance hinf_rtol (1e-9): it may
    # sit that much below the proven lower bound (seen: 6e-10), never more
    tol = prob.hinf_rtol
    assert res.gamma_lo <= res.gamma * (1 + tol) and res.gamma <= res.gamma_hi * (1 + tol)
    assert sum(line.startswith("start ") for line in lines) == 5
    assert len(res.history) == 5 and res.best_start is not None
    # every returned start with a finite gamma is stabilizing
    for h in res.history:
        assert h["stable"] == math.isfinite(h["gamma"])


@pytest.mark.slow
def test_he4_static_output_feedback_multistart_reaches_hifoo():
    """HE4 SOF: HIFOO 22.8382 (PUBLISHED_SOF); the best of 4 seeded starts reaches it within 1 %.

    One start alone is not a reproducible reference: the same start of seed 1 ended at 23.38
    with one BLAS thread and at 24.41 with two on the same machine (a nonsmooth descent's path
    depends on the last bits of every product), so only the multistart's best is tested.
    """
    prob = sof_problem("HE4")
    res = tune(prob, TuneOptions(starts=4, seed=1))
    assert res.certified and res.gamma_hi <= PUBLISHED_SOF["HE4"]["HIFOO"] * 1.01


@pytest.mark.slow
def test_he4_multistart_is_certified_within_one_percent():
    prob = sof_problem("HE4")
    res = tune(prob, TuneOptions(starts=5, seed=1))
    assert res.certified and res.gamma_hi <= PUBLISHED_SOF["HE4"]["HIFOO"] * 1.01


def test_unstable_start_is_stabilized_first():
    prob = sof_problem("AC15")
    x0 = start_point(prob, 3, 1)
    assert prob.stability(x0, gradients=False)[0] > 0          # this start is unstable
    r = minimize(prob, x0, NonsmoothOptions(max_iter=5))
    assert r.stab_iterations > 0 and r.stable and math.isfinite(r.gamma)


def unstabilizable_plant() -> Plant:
    # x1' = x1 (unstable, uncontrollable), x2' = -x2 + u
    sys = System([[1.0, 0.0], [0.0, -1.0]], [[1.0, 0.0], [0.0, 1.0]], [[1.0, 1.0], [1.0, 1.0]],
                 np.zeros((2, 2)), ["w", "u"], ["z", "y"])
    return Plant(sys, w=["w"], u=["u"], z=["z"], y=["y"])


def test_no_stabilizing_start_is_a_stabilization_error():
    p = unstabilizable_plant()
    prob = TuningProblem(p, ControllerStructure([StaticGain("K", p.y, p.u)]))
    with pytest.raises(StabilizationError, match="none of the 3 starts"):
        tune(prob, TuneOptions(starts=3, seed=0, nonsmooth=NonsmoothOptions(stab_max_iter=20)))
    with pytest.raises(StabilizationError, match="no stabilizing parameters"):
        minimize(prob, [0.0], NonsmoothOptions(stab_max_iter=20))


def test_bounds_are_respected():
    p = compleib.load("AC15")
    s = ControllerStructure([StaticGain("K", p.y, p.u, bounds=(-0.2, 0.2))])
    prob = TuningProblem(p, s)
    r = minimize(prob, s.initial(), NonsmoothOptions(max_iter=60))
    assert np.all(r.theta >= -0.2 - 1e-15) and np.all(r.theta <= 0.2 + 1e-15)
    assert np.any(np.isclose(np.abs(r.theta), 0.2))          # some bound is active
    assert r.gamma < prob.objective(s.initial())


def test_iteration_cap_and_time_limit_stop_the_run():
    prob = sof_problem("HE4")
    x0 = start_point(prob, 1, 1)
    r = minimize(prob, x0, NonsmoothOptions(max_iter=3))
    assert r.status == "iteration cap" and r.iterations == 3
    r = minimize(prob, x0, NonsmoothOptions(time_limit=0.2))
    assert r.status == "time limit" and r.time_s < 2.0


def test_bfgs_variant_descends():
    prob = sof_problem("AC15")
    x0 = start_point(prob, 1, 1)
    r = minimize(prob, x0, NonsmoothOptions(second_order=False, max_iter=200))
    # this start reaches 15.1687 with either variant (measured); the reference is HIFOO's
    # published AC15 value 15.2919 (PUBLISHED_SOF) with 1 % tolerance -- "gamma < 20" could
    # not fail on a problem whose local minima sit near 15.2
    assert r.stable and r.gamma <= PUBLISHED_SOF["AC15"]["HIFOO"] * 1.01
    assert all(b <= a * (1 + 1e-12) for a, b in zip(r.history, r.history[1:]))


def test_qp_direction_is_the_min_norm_convex_combination():
    # two peaks at the same value with gradients (1, 1) and (-1, 1): the min-norm element of
    # their convex hull is (0, 1), so d = -(0, 1) with H = I
    bundle = [(1.0, np.array([1.0, 1.0]), None), (1.0, np.array([-1.0, 1.0]), None)]
    d, pred, lam = direction(np.zeros(2), 1.0, bundle, np.eye(2), -np.inf * np.ones(2),
                             np.inf * np.ones(2), 1e-10)
    np.testing.assert_allclose(d, [0.0, -1.0], atol=1e-7)
    np.testing.assert_allclose(lam, [0.5, 0.5], atol=1e-7)
    assert pred == pytest.approx(-1.0, abs=1e-7)


def test_starts_are_pure_jobs():
    prob = sof_problem("AC15")
    a = run_start(prob, NonsmoothOptions(max_iter=20), 2, 5)
    b = run_start(sof_problem("AC15"), NonsmoothOptions(max_iter=20), 2, 5)
    np.testing.assert_array_equal(a.theta0, b.theta0)
    np.testing.assert_array_equal(a.theta, b.theta)
    assert a.gamma == b.gamma
    np.testing.assert_array_equal(start_point(prob, 0, 5), prob.structure.initial())


def test_process_executor_gives_the_serial_result():
    prob = sof_problem("AC15")
    opts = dict(starts=2, seed=4, nonsmooth=NonsmoothOptions(max_iter=15), certify=False)
    serial = tune(prob, TuneOptions(**opts))
    procs = tune(prob, TuneOptions(executor="processes", **opts))
    assert serial.theta == procs.theta and serial.gamma == procs.gamma


def test_options_are_validated_and_methods_listed():
    with pytest.raises(StructureError):
        TuneOptions(starts=0)
    with pytest.raises(StructureError):
        NonsmoothOptions(peak_tol=1.5)
    assert "nonsmooth" in available_methods()

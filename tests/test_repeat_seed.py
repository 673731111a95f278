"""The "alternate" method does not alternate again from a point an earlier chain alternated
without improvement (synthesis/methods.py, REPEAT_SEED_RTOL)."""

from __future__ import annotations

import numpy as np
import pytest

from lmi_codesign import compleib
from lmi_codesign.synthesis import default_method, run_method
from lmi_codesign.synthesis.config import default_structure
from lmi_codesign.synthesis.methods import REPEAT_SEED_RTOL, _repeats
from lmi_codesign.synthesis.nonsmooth.multistart import TuneOptions
from lmi_codesign.synthesis.nonsmooth.optimizer import minimize
from lmi_codesign.synthesis.problem import TuningProblem

TOL = 1e-4


@pytest.fixture(scope="module")
def nn2():
    plant = compleib.load("NN2")
    problem = TuningProblem(plant, default_structure(plant, 0))
    theta = np.asarray(minimize(problem).theta, float)
    return problem, theta, problem.objective(theta)


def test_a_repeated_unproductive_seed_is_skipped_and_only_that(nn2):
    """The same point (an earlier alternation that did not improve) is skipped; a point
    beyond REPEAT_SEED_RTOL, an earlier alternation that improved, or a lower gamma is not."""
    problem, th, g = nn2
    seed = (1, th, "lmi", "test")
    assert _repeats(problem, seed, [(th, g, g)], TOL, None)
    far = th + 10 * REPEAT_SEED_RTOL * max(1.0, float(np.max(np.abs(th))))
    assert not _repeats(problem, (1, far, "lmi", "test"), [(th, g, g)], TOL, None)
    assert not _repeats(problem, seed, [(th, g, g * (1 - 10 * TOL))], TOL, None)
    assert not _repeats(problem, seed, [(th, g * (1 + 10 * TOL), g * (1 + 10 * TOL))], TOL,
                        None)


def test_nn2_second_chain_seed_is_skipped_with_the_same_result():
    """NN2, 3 starts, seed 1: both chains end within 1e-6 (relative) of the same gain; the
    BFGS chain's alternation is skipped, and the result is main's before the rule
    (2.2215832939527704 at commit a166667, rel 1e-12)."""
    plant = compleib.load("NN2")
    problem = TuningProblem(plant, default_structure(plant, 0))
    said = []
    res = run_method(default_method(), problem, TuneOptions(starts=3, seed=1, certify=False),
                     progress=said.append)
    assert any("skipped, the point an earlier chain alternated" in s for s in said)
    assert res.gamma == pytest.approx(2.2215832939527704, rel=1e-12)

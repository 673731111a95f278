"""The restarts of the "alternate" method from the best start scaled away from the centre."""

from __future__ import annotations

import numpy as np
import pytest

from lmi_codesign import compleib
from lmi_codesign.errors import StructureError
from lmi_codesign.synthesis import run_method
from lmi_codesign.synthesis.config import default_structure
from lmi_codesign.synthesis.methods import MethodOptions
from lmi_codesign.synthesis.nonsmooth.multistart import (TuneOptions, run_starts,
                                                        scaled_restarts)
from lmi_codesign.synthesis.problem import TuningProblem

#: HIFOO 3.5's best closed-loop norm on DIS2 over its seeds 1-3 (seed 2), recomputed by
#: lmi_codesign.norms.hinf_norm: benchmarks/data/hifoo_compleib.json.
HIFOO_DIS2 = 1.0269034307356255


def _problem(name: str) -> TuningProblem:
    p = compleib.load(name)
    return TuningProblem(p, default_structure(p, 0))


def test_gain_scales_are_checked():
    for bad in ((0.0,), (1.0,), (-10.0,), (float("inf"),), 10.0, (True,)):
        with pytest.raises(StructureError, match="gain_scales"):
            MethodOptions(gain_scales=bad)
    assert MethodOptions(gain_scales=[10, 100]).gain_scales == (10.0, 100.0)
    assert MethodOptions(gain_scales=()).gain_scales == ()


def test_dis2_restart_leaves_the_moderate_gain_minimum():
    """DIS2, 3 starts of seed 1: every start ends at the local minimum 1.05477 (||K|| 8.3,
    measured); the restart from 10 times the best point goes on below 1.05 at a gain of
    norm above 100 (measured 1.0227 at ||K|| ~ 7e3), numbered after the starts."""
    prob = _problem("DIS2")
    opts = TuneOptions(starts=3, seed=1)
    starts = run_starts(prob, opts)
    assert min(r.gamma for r in starts) > 1.05
    best = min(starts, key=lambda r: r.gamma)
    extra = scaled_restarts(prob, opts, best.theta, (10.0,))
    assert [r.index for r in extra] == [3] and extra[0].stable
    assert extra[0].gamma < 1.03 and np.linalg.norm(extra[0].theta) > 100
    assert np.allclose(extra[0].theta0, 10.0 * best.theta)     # the box centre is K = 0
    assert scaled_restarts(prob, opts, best.theta, ()) == []


def test_no_run_where_the_scaled_point_is_unstable():
    """HE1, 3 starts of seed 1: the best point has ||K|| ~ 1.8e6 and ten times it does not
    stabilize (measured): the screening norm is infinite and no restart runs."""
    prob = _problem("HE1")
    opts = TuneOptions(starts=3, seed=1)
    starts = run_starts(prob, opts)
    best = min(starts, key=lambda r: r.gamma)
    assert not np.isfinite(prob.objective(10.0 * best.theta))
    assert scaled_restarts(prob, opts, best.theta, (10.0,)) == []


@pytest.mark.slow
def test_dis2_default_method_within_one_percent_of_hifoo():
    """The default method (3 starts, seed 1), certified, at most 1.01 x HIFOO's best on DIS2
    (issue 24), from the restart (its progress line); without the restart it stays at
    1.05477 (x 1.027)."""
    prob = _problem("DIS2")
    lines: list[str] = []
    res = run_method("alternate", prob, TuneOptions(starts=3, seed=1), progress=lines.append)
    assert any(line.startswith("restart from start") for line in lines)
    assert res.best_start == 3 and res.certified and res.gamma_hi <= 1.01 * HIFOO_DIS2
    plain = run_method("alternate", prob, TuneOptions(
        starts=3, seed=1, certify=False, method_options=MethodOptions(gain_scales=())))
    assert plain.gamma > 1.05

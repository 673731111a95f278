"""ELMO co-design search: seeded starts, executors, nesting and Pareto consistency guarantees.

All runs use the reduced ELMO model (2 FE modes per segment, tabulated EI) and small iteration
budgets with generous time limits, so that no job stops on its time limit (the results are
then independent of the machine load and of the executor). The checks are the properties the
pipeline promises for any run (``lmi_codesign.elmo.codesign`` module docstring), not values:

* a richer strategy is never worse than the simpler one it contains (II vs I, III vs I), in
  floating point and for the certified upper bounds;
* a Pareto front nests like the strategies (II's point at a mass is never above I's);
* after :func:`adopt_pareto`, the co-design is never worse than a certified point of its
  own front (up to the ``W_Delta`` term of the single formulation and the certification
  tolerance: adoption certifies the embedded point afresh);
* serial and process executors give identical designs.
"""

import numpy as np
import pytest

from lmi_codesign.elmo.codesign import (CodesignOptions, adopt_pareto, design_strategy,
                                        pareto_front)
from lmi_codesign.elmo.search import perturbed_start, start_points
from lmi_codesign.elmo.strategies import strategy_config
from lmi_codesign.errors import InputFormatError, StructureError
from lmi_codesign.models import build_elmo
from lmi_codesign.parallel import ExecutorSpec


@pytest.fixture(scope="module")
def model():
    return build_elmo(variant="tabulated", modes=2)


# iteration-limited budgets: the time limits are safety stops only
FAST = CodesignOptions(starts=1, seed=3, time_limit=240.0, max_iter=25, rounds=2,
                       polish_iter=2, polish_time=60.0, polish_candidates=1,
                       pareto_masses=2, pareto_time=60.0, certify_rtol=1e-4,
                       certify_time=60.0)


@pytest.fixture(scope="module")
def designs(model):
    d1 = design_strategy("I", model, codesign=FAST)
    d2 = design_strategy("II", model, codesign=FAST, warm=d1)
    return d1, d2


def test_random_starts_are_seeded_per_start_and_keep_the_rigid_body_signs(model):
    s = strategy_config("II", model).structure
    a = start_points(s, 3, seed=5, stream=1)
    b = start_points(s, 5, seed=5, stream=1)
    for x, y in zip(a, b):          # start k does not depend on how many starts are drawn
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a[0], start_points(s, 1, seed=5, stream=2)[0])
    init = s.initial()
    for x in b:
        assert np.all(x >= s.lower) and np.all(x <= s.upper)
        nz = init != 0
        assert np.all(np.sign(x[nz]) == np.sign(init[nz]))
        ratio = x[nz] / init[nz]
        assert np.all((ratio >= 1 / 4 - 1e-12) & (ratio <= 4 + 1e-12)) or \
            np.any(x[nz] == s.upper[nz]) or np.any(x[nz] == s.lower[nz])
    # the mass delta keeps its initial value (60 kg)
    i = s.parameter_names.index("payload_mass.delta")
    assert perturbed_start(s, np.random.default_rng(0))[i] == init[i]


def test_nesting_II_contains_I_float_and_certified(designs):
    d1, d2 = designs
    assert d1.certified and d2.certified
    # the embedded I design is one of II's candidates (same transfer functions, so the same
    # gamma up to rounding) and its certified embedding is II's fallback (same closed loops,
    # certified again to the certification tolerance)
    assert d2.gamma <= d1.gamma * (1 + 1e-9)
    assert d2.gamma_hi <= d1.gamma_hi * (1 + FAST.certify_rtol)
    assert d2.warm_start == "I"


def test_pareto_fronts_nest_and_adoption_makes_the_codesign_consistent(model, designs):
    d1, d2 = designs
    f1 = pareto_front(d1, codesign=FAST)
    f2 = pareto_front(d2, codesign=FAST, nested=[f1])
    for p1 in f1.points:
        p2 = f2.point(p1.mass)
        assert p2 is not None and p1.certified and p2.certified
        # II's point was seeded with I's point at the same mass, which is also its certified
        # fallback: the front of II never lies above the front of I
        assert p2.gamma_hi <= p1.gamma_hi * (1 + FAST.certify_rtol)
    w = d2.config.options.mass_weight
    for d, f in ((d1, f1), (d2, f2)):
        a = adopt_pareto(d, f, codesign=FAST)
        assert a.certified and a.gamma_hi <= d.gamma_hi
        for p in f.points:
            delta = model.parameter.to_delta(p.mass)
            assert a.gamma_hi <= max(p.gamma_hi, w * (1 - delta)) * (1 + FAST.certify_rtol)


def test_a_weak_codesign_adopts_its_better_front_point(model, designs):
    d1, _ = designs
    weak_opts = CodesignOptions(starts=0, max_iter=1, rounds=1, polish_iter=0,
                                certify_rtol=1e-4, pareto_masses=0)
    weak = design_strategy("I", model, codesign=weak_opts)
    assert weak.gamma_hi > d1.gamma_hi * (1 + 1e-6)   # one iteration: far from converged
    front = pareto_front(d1, codesign=FAST, masses=[60.0])
    a = adopt_pareto(weak, front, codesign=FAST)
    assert a.origin == "pareto(60 kg)"
    assert a.payload_mass == pytest.approx(60.0, abs=1e-9)
    assert a.gamma_hi <= front.points[0].gamma_hi * (1 + 1e-6)
    np.testing.assert_allclose(a.gamma, front.points[0].gamma, rtol=1e-9)


def test_serial_and_process_executors_give_the_same_design(model):
    co = CodesignOptions(starts=1, seed=1, time_limit=240.0, max_iter=15, rounds=2,
                         polish_iter=1, polish_time=60.0, polish_candidates=2,
                         pareto_masses=0, certify_rtol=1e-4)
    a = design_strategy("I", model, codesign=co)
    b = design_strategy("I", model, codesign=CodesignOptions(
        **{**co.__dict__, "executor": ExecutorSpec("processes", workers=2)}))
    np.testing.assert_array_equal(a.theta, b.theta)
    assert a.gamma == b.gamma
    assert [r["iterations"] for r in a.starts] == [r["iterations"] for r in b.starts]


def test_bad_search_options_raise_named_errors():
    with pytest.raises(StructureError, match="rounds"):
        CodesignOptions(rounds=0)
    with pytest.raises(StructureError, match="round_tol"):
        CodesignOptions(round_tol=0.0)
    with pytest.raises(InputFormatError, match="executor"):
        CodesignOptions(executor="threads")
    for bad in (0.0, -30.0, (), (30.0, "100"), (30.0, float("inf")), True):
        with pytest.raises(StructureError, match="reduced_hz"):
            CodesignOptions(reduced_hz=bad)
    # one frequency, None (the full model) or several: always a tuple afterwards
    assert CodesignOptions(reduced_hz=30).reduced_hz == (30.0,)
    assert CodesignOptions(reduced_hz=None).reduced_hz == (None,)
    assert CodesignOptions(reduced_hz=[30, None]).reduced_hz == (30.0, None)


@pytest.mark.slow
def test_codesign_all_guarantees_on_all_four_strategies(model):
    # the whole co-design (quick budgets): minutes of CPU, hence slow
    from lmi_codesign.elmo.codesign import codesign_all

    co = CodesignOptions(starts=1, seed=0, time_limit=8.0, max_iter=30, polish_iter=3,
                         polish_time=5.0, pareto_masses=2, pareto_time=3.0, certify_rtol=1e-4)
    run = codesign_all(model, codesign=co)
    D, F = run.designs, run.fronts
    tol = 1 + 1e-9
    assert D["II"].gamma <= D["I"].gamma * tol and D["III"].gamma <= D["I"].gamma * tol
    # IV contains III and II up to the integral nudge of the embedded PI(y) (a small change
    # of the closed loops), so the float nesting is checked with a loose tolerance only
    assert D["IV"].gamma <= min(D["II"].gamma, D["III"].gamma) * 1.05
    for rich, simple in (("II", "I"), ("III", "I")):
        assert D[rich].gamma_hi <= D[simple].gamma_hi * (1 + co.certify_rtol)
    if D["IV"].certified and D["III"].certified:
        assert D["IV"].gamma_hi <= D["III"].gamma_hi * (1 + co.certify_rtol)
    for s, d in D.items():
        # IV's hub channel (slow shared-PI pole) may not certify yet: then [lo, None]
        assert d.certified or (s == "IV" and d.gamma_hi is None), s
        if not d.certified:
            continue
        w = d.config.options.mass_weight
        for p in F[s].points:
            if p.certified:
                delta = d.config.model.parameter.to_delta(p.mass)
                # adoption re-certifies the embedded point afresh: its upper bound may exceed
                # the point's by the certification tolerance (seen in CI: 6.5e-9 relative)
                assert d.gamma_hi <= max(p.gamma_hi, w * (1 - delta)) * (1 + co.certify_rtol), \
                    (s, p.mass)

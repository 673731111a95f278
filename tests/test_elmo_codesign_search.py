"""ELMO co-design search: seeded starts, executors, nesting and Pareto consistency guarantees.

All runs use the reduced ELMO model (2 FE modes per segment, tabulated EI) and small iteration
budgets with generous time limits, so that no job stops on its time limit (the results are
then independent of the machine load and of the executor). The checks are the properties the
pipeline promises for any run (``lmi_codesign.elmo.codesign`` module docstring), not values:

* a richer strategy is never worse than the simpler one it contains (II vs I, III vs I), in
  floating point and -- exactly -- for the certified upper bounds (the exact embedding of the
  simpler design is the same closed loop, see ``lmi_codesign.elmo.design``);
* a Pareto front nests like the strategies (II's point at a mass is never above I's);
* after :func:`adopt_pareto`, the co-design is never worse than a certified point of its
  own front (up to the ``W_Delta`` term of the single formulation and the certification
  tolerance: adoption certifies the embedded point afresh);
* serial and process executors give identical designs.
"""

import numpy as np
import pytest

from lmi_codesign.elmo.codesign import CodesignOptions, design_strategy
from lmi_codesign.elmo.pareto import adopt_pareto, pareto_front
from lmi_codesign.elmo.search import perturbed_start, start_points
from lmi_codesign.elmo.strategies import strategy_config
from lmi_codesign.errors import InputFormatError, StructureError
from lmi_codesign.models import build_elmo
from lmi_codesign.parallel import ExecutorSpec


@pytest.fixture(scope="module")
def model():
    return build_elmo(variant="tabulated", modes=2)


# iteration budgets decide; the time limits are safety stops only
FAST = CodesignOptions(starts=1, seed=3, max_iter=25, rounds=2, polish_iter=2,
                       polish_candidates=1, pareto_masses=2, pareto_iter=20, certify_rtol=1e-4,
                       reduced_hz=(30.0,))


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
    # the mass delta keeps its initial value (60 kg, delta = 0)
    i = s.parameter_names.index("payload_mass.delta")
    assert perturbed_start(s, np.random.default_rng(0))[i] == init[i]


def test_nesting_II_contains_I_float_and_certified(designs):
    d1, d2 = designs
    assert d1.certified and d2.certified
    # the embedded I design is one of II's candidates (same transfer functions, so the same
    # gamma up to rounding); when II's own best does not certify below I's bound, the exact
    # embedding (the same closed loops, hence the same certificates) is kept
    assert d2.gamma <= d1.gamma * (1 + 1e-9)
    assert d2.gamma_hi <= d1.gamma_hi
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
    # one nonsmooth iteration, no LMI phase (which would converge it)
    weak_opts = CodesignOptions(starts=0, max_iter=1, rounds=1, polish_iter=0,
                                certify_rtol=1e-4, pareto_masses=0, method="nonsmooth")
    weak = design_strategy("I", model, codesign=weak_opts)
    assert weak.gamma_hi > d1.gamma_hi * (1 + 1e-6)   # one iteration: far from converged
    front = pareto_front(d1, codesign=FAST, masses=[60.0])
    a = adopt_pareto(weak, front, codesign=FAST)
    assert a.origin == "pareto(60 kg)"
    assert a.payload_mass == pytest.approx(60.0, abs=1e-9)
    assert a.gamma_hi <= front.points[0].gamma_hi * (1 + 1e-6)
    np.testing.assert_allclose(a.gamma, front.points[0].gamma, rtol=1e-9)


def test_serial_and_process_executors_give_the_same_design(model):
    co = CodesignOptions(starts=1, seed=1, max_iter=15, rounds=2, polish_iter=1,
                         polish_candidates=2, pareto_masses=0, certify_rtol=1e-4,
                         reduced_hz=(30.0,))
    a = design_strategy("I", model, codesign=co)
    b = design_strategy("I", model, codesign=CodesignOptions(
        **{**co.__dict__, "executor": ExecutorSpec("processes", workers=2)}))
    np.testing.assert_array_equal(a.theta, b.theta)
    assert a.gamma == b.gamma and a.gamma_hi == b.gamma_hi
    assert [r["iterations"] for r in a.starts] == [r["iterations"] for r in b.starts]


@pytest.mark.slow
def test_the_same_run_beside_a_cpu_hog_gives_the_same_design(model):
    """Budgets are iterations, not seconds: a busy machine changes nothing (issue: load-
    independent results). The second run shares the machine with a process burning a core."""
    import subprocess
    import sys

    co = CodesignOptions(starts=1, seed=2, max_iter=15, rounds=2, polish_iter=2,
                         polish_candidates=1, pareto_masses=0, certify_rtol=1e-4,
                         reduced_hz=(30.0,))
    a = design_strategy("II", model, codesign=co)
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        b = design_strategy("II", model, codesign=co)
    finally:
        hog.kill()
        hog.wait()
    np.testing.assert_array_equal(a.theta, b.theta)
    assert a.gamma_hi == b.gamma_hi
    assert all("safety stop" not in r["status"] for r in a.starts + b.starts)


def test_search_methods_alternation_records_its_phases_and_nonsmooth_has_none(model):
    """``method="alternate"`` (default) runs LMI phases between nonsmooth phases and records
    what each phase did in the start rows; ``method="nonsmooth"`` is the optimizer alone."""
    import pickle

    from lmi_codesign.synthesis.nonsmooth.optimizer import minimize

    co = CodesignOptions(starts=0, seed=1, max_iter=15, rounds=1, polish_iter=0,
                         pareto_masses=0, certify_rtol=1e-4, reduced_hz=(30.0,))
    assert co.method == "alternate"
    pickle.loads(pickle.dumps(co.local_solver()))    # process / Dask executors
    assert CodesignOptions(method="nonsmooth").local_solver() is minimize
    alt = design_strategy("I", model, codesign=co)
    ns = design_strategy("I", model, codesign=CodesignOptions(**{**co.__dict__,
                                                                 "method": "nonsmooth"}))
    ph = alt.starts[0]["phases"]
    assert ph["nonsmooth"]["calls"] >= 1 and ph["lmi"]["calls"] >= 1
    assert "phases" not in ns.starts[0]
    # the alternation starts with the same nonsmooth phase and never returns a worse point
    assert alt.starts[0]["gamma_search"] <= ns.starts[0]["gamma_search"] * (1 + 1e-9)
    # an LMI phase above the size limit is skipped before any work, and says so
    small = CodesignOptions(**{**co.__dict__, "max_lmi_unknowns": 1})
    sk = design_strategy("I", model, codesign=small).starts[0]["phases"]["lmi"]
    assert sk["skipped"] == sk["calls"] and "unknowns (limit 1)" in sk["skip_reason"]


def test_bad_search_options_raise_named_errors():
    with pytest.raises(StructureError, match="method"):
        CodesignOptions(method="lmi")
    with pytest.raises(StructureError, match="max_lmi_unknowns"):
        CodesignOptions(max_lmi_unknowns=0)
    with pytest.raises(StructureError, match="lmi_probe"):
        CodesignOptions(lmi_probe=0)
    with pytest.raises(StructureError, match="rounds"):
        CodesignOptions(rounds=0)
    with pytest.raises(StructureError, match="safety_time"):
        CodesignOptions(safety_time=0.0)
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

    co = CodesignOptions(starts=1, seed=0, max_iter=30, rounds=2, polish_iter=3,
                         pareto_masses=2, pareto_iter=15, certify_rtol=1e-4,
                         reduced_hz=(30.0,))
    run = codesign_all(model, codesign=co)
    D, F = run.designs, run.fronts
    tol = 1 + 1e-9
    assert D["II"].gamma <= D["I"].gamma * tol and D["III"].gamma <= D["I"].gamma * tol
    assert D["IV"].gamma <= min(D["II"].gamma, D["III"].gamma) * tol
    for s, d in D.items():
        assert d.certified, s
        assert d.indices["limits_met"], s
    # certified nesting, exact (the fallback is the exact embedding: the same closed loops)
    for rich, simple in (("II", "I"), ("III", "I"), ("IV", "II"), ("IV", "III")):
        assert D[rich].gamma_hi <= D[simple].gamma_hi, (rich, simple)
    for rich, simple in (("II", "I"), ("III", "I"), ("IV", "II"), ("IV", "III")):
        for p in F[rich].points:
            q = F[simple].point(p.mass)
            if p.certified and q is not None and q.certified:
                assert p.gamma_hi <= q.gamma_hi, (rich, simple, p.mass)
    for s, d in D.items():
        w = d.config.options.mass_weight
        for p in F[s].points:
            if p.certified:
                delta = d.config.model.parameter.to_delta(p.mass)
                # adoption re-certifies the embedded point afresh: its upper bound may exceed
                # the point's by the certification tolerance (seen in CI: 6.5e-9 relative)
                assert d.gamma_hi <= max(p.gamma_hi, w * (1 - delta)) * (1 + co.certify_rtol), \
                    (s, p.mass)

"""Alternation LMI path <-> nonsmooth: never worse than nonsmooth alone; parameters with
feedthrough; the tune CLI hook."""

from __future__ import annotations

import json

import numpy as np
import pytest

from _lmi_helpers import sof_problem
from lmi_codesign import compleib
from lmi_codesign.cli import main
from lmi_codesign.plants import Plant, PlantParameter
from lmi_codesign.synthesis import default_method, run_method
from lmi_codesign.synthesis.alternate import AlternateOptions, alternate, lmi_problem
from lmi_codesign.synthesis.bounds.fullorder import gamma_full
from lmi_codesign.synthesis.nonsmooth.multistart import start_point
from lmi_codesign.synthesis.nonsmooth.optimizer import minimize
from lmi_codesign.synthesis.problem import TuningProblem
from lmi_codesign.systems import System
from lmi_codesign.tunable import ControllerStructure, PlantParameterBlock, StaticGain


def _compare(name: str, seed: int = 0, index: int = 1):
    tp = sof_problem(name)
    th0 = start_point(tp, index, seed)
    ns = minimize(tp, th0, raise_unstable=False)
    alt = alternate(tp, th0, AlternateOptions(max_rounds=3))
    return tp, ns, alt


@pytest.mark.parametrize("name", ["AC4", "NN2", "REA2", "AC15"])
def test_alternation_no_worse_than_nonsmooth(name):
    tp, ns, alt = _compare(name)
    assert ns.stable
    assert alt.gamma <= ns.gamma * (1 + 1e-12)
    # each hand-over is recorded, the first one is the nonsmooth phase from the start
    assert alt.handovers[0].phase == "nonsmooth"
    assert any(h.phase == "lmi" for h in alt.handovers)
    outs = [h.gamma_out for h in alt.handovers]
    assert all(b <= a * (1 + 1e-12) for a, b in zip(outs, outs[1:]))
    # gamma_full is a lower bound wherever it is trustworthy
    b = gamma_full(tp.channel_plants())
    if b.trustworthy:
        assert b.gamma <= alt.gamma


@pytest.mark.slow
def test_alternation_he1():
    tp, ns, alt = _compare("HE1")
    assert alt.gamma <= ns.gamma * (1 + 1e-12)


def test_ac15_within_one_percent_of_hifoo():
    """AC15, static output feedback: HIFOO 15.2919 (published list, compleib.PUBLISHED_SOF)."""
    tp = sof_problem("AC15")
    alt = alternate(tp, start_point(tp, 0, 0), AlternateOptions(max_rounds=2))
    ref = compleib.PUBLISHED_SOF["AC15"]["HIFOO"]
    assert abs(alt.gamma / ref - 1) <= 0.01


def _feedthrough_plant() -> Plant:
    """A lightly damped oscillator whose stiffness is a parameter with a direct LFR term.

    ``z_d = x1 + 0.5 w_d``, ``w_d = delta z_d``: the loop ``(1 - 0.5 delta)^-1`` is not affine
    in ``delta`` (D_dd = 0.5, the payload-mass situation).
    """
    A = np.array([[0.0, 1.0], [-1.0, -0.05]])
    B = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, -0.5]])       # w, u, w_d
    C = np.array([[1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])  # z1 z2 y1 y2 zd
    D = np.zeros((5, 3))
    D[1, 1] = 0.1          # z2 = 0.1 u
    D[2, 0] = 0.01         # y1 noise
    D[4, 2] = 0.5          # z_d direct term
    sys = System(A, B, C, D, ["w", "u", "wd"], ["z1", "z2", "y1", "y2", "zd"], name="osc")
    par = PlantParameter("k", 1.0, 0.5, ("wd",), ("zd",))
    return Plant(sys, ("w",), ("u",), ("z1", "z2"), ("y1", "y2"), ("wd",), ("zd",), (par,))


def test_parameter_with_feedthrough_moves_in_the_lmi_path():
    p = _feedthrough_plant()
    s = ControllerStructure([StaticGain("K", ("y1", "y2"), ("u",)),
                             PlantParameterBlock(p.parameter("k"))])
    tp = TuningProblem(p, s)
    th0 = s.initial()
    aff, fixed = lmi_problem(tp, th0)
    assert [tp.parameter_names[i] for i in fixed] == ["k.delta"]
    # the held parameter does not move inside the LMI phase: its bounds are pinned
    assert aff.lower[fixed[0]] == aff.upper[fixed[0]] == th0[fixed[0]]
    # the fixed-parameter affine closed loop equals the exact (rational) one
    assert abs(aff.objective(th0) - tp.objective(th0)) <= 1e-9 * tp.objective(th0)
    g0 = tp.objective(th0)
    res = alternate(tp, th0, AlternateOptions(mode="lmi", max_rounds=3))
    assert res.fixed_in_lmi == ("k.delta",)
    assert res.gamma < g0
    phases = [h.phase for h in res.handovers]
    assert "parameter line search" in phases
    i = tp.parameter_names.index("k.delta")
    assert res.theta[i] != th0[i]
    assert -1.0 <= res.theta[i] <= 1.0


def test_lmi_mode_starts_from_an_unstable_point():
    tp = sof_problem("AC4")
    res = alternate(tp, tp.structure.initial(), AlternateOptions(mode="lmi", max_rounds=2))
    assert np.isfinite(res.gamma)
    assert res.phase_iterations["lmi"] > 0 and res.phase_iterations["nonsmooth"] == 0


def test_options_validation():
    from lmi_codesign.errors import StructureError

    with pytest.raises(StructureError, match="mode"):
        AlternateOptions(mode="both")
    with pytest.raises(StructureError, match="max_rounds"):
        AlternateOptions(max_rounds=0)


def test_alternate_is_the_default_method():
    assert default_method() == "alternate"


def test_cli_tune_json(capsys):
    code = main(["tune", "--compleib", "NN2", "--method", "lmi", "--starts", "1", "--json",
                 "--time-limit", "60"])
    captured = capsys.readouterr()
    d = json.loads(captured.out)
    assert code == 0
    assert d["method"] == "lmi"
    assert "gamma_full" in d and (d["gamma_full"] is None or d["gamma_full"] <= d["gamma_hi"])
    assert d["phase_iterations"]["lmi"] > 0
    assert "lmi" in captured.err and "step" in captured.err     # per-iteration progress


def test_method_options_are_one_checked_object():
    """The "alternate"/"lmi" settings are a frozen MethodOptions (no loose string keys): bad
    values and a wrong type are named errors, and "nonsmooth" refuses options it would ignore."""
    from lmi_codesign.errors import StructureError
    from lmi_codesign.synthesis.methods import MethodOptions
    from lmi_codesign.synthesis.nonsmooth.multistart import TuneOptions, tune

    for kw in ({"alternate_starts": 0}, {"max_rounds": 1.5}, {"tol": 0.0},
               {"gamma_full_time_limit": -1.0}, {"lmi_options": {"max_iter": 3}}):
        with pytest.raises(StructureError, match="method options"):
            MethodOptions(**kw)
    with pytest.raises(TypeError):
        TuneOptions(extra={"gamma_full": False})   # the old loose mapping is gone
    prob = sof_problem("AC4")
    with pytest.raises(StructureError, match="expect method_options as MethodOptions"):
        run_method("alternate", prob, TuneOptions(starts=1, method_options={"tol": 1e-3}))
    with pytest.raises(StructureError, match="no method options"):
        tune(prob, TuneOptions(starts=1, method_options=MethodOptions()))

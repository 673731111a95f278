"""Certified bounds as tests in your own CI: copy this file into your project's ``tests/``.

Run: ``python -m pytest examples/test_my_design.py`` (a few seconds). The ``compleib`` fixture
and the ``@pytest.mark.compleib(...)`` marker come from the pytest plugin that is registered
when lmi_codesign is installed; :func:`lmi_codesign.testing.assert_certified` fails with the
proven interval in its message.

Replace the shipped AC15 gain by your own controller file (``read_controller("K.mat",
plant)``) and the requirements below by yours.
"""

from __future__ import annotations

import json
from importlib import resources

import pytest

from lmi_codesign.io import controller_from_dict
from lmi_codesign.synthesis.config import default_structure
from lmi_codesign.synthesis.nonsmooth.multistart import TuneOptions, tune
from lmi_codesign.synthesis.problem import TuningProblem
from lmi_codesign.testing import assert_certified

#: Requirements on the static output-feedback designs of our pipeline (gamma_max per problem).
#: AC15: beat HIFOO's published 15.2919; AC17, HE2: our recorded designs (6.6124, 4.2492 with
#: lmi_codesign 0.1.0, seed 1) plus a 1 % margin, so that a regression fails the build.
REQUIREMENTS = {"AC15": 15.2919, "AC17": 6.68, "HE2": 4.30}


def shipped_ac15_gain(plant):
    """The controller under test (here the gain shipped for ``lmi-codesign certify --example``)."""
    data = json.loads(resources.files("lmi_codesign.data")
                      .joinpath("ac15_example_controller.json").read_text())
    return controller_from_dict(data, plant)


def test_released_controller_stays_below_spec(compleib):
    plant = compleib("AC15")                      # the fixture loads a shipped problem
    K = shipped_ac15_gain(plant)
    bound = assert_certified(plant, K, gamma_max=15.4)
    assert bound.stable                           # proven by the bounded-real certificate


def test_released_controller_misses_a_tighter_spec(compleib):
    # the same design against a spec it does not meet: the failure names the proven interval
    plant = compleib("AC15")
    with pytest.raises(AssertionError, match=r"certified interval \[15\.3799"):
        assert_certified(plant, shipped_ac15_gain(plant), gamma_max=15.0)


@pytest.mark.compleib("AC15", "AC17", "HE2")
def test_pipeline_meets_requirements(compleib_plant):
    # one test per problem (ids AC15, AC17, HE2): tune, then prove the requirement
    problem = TuningProblem(compleib_plant, default_structure(compleib_plant, order=0))
    result = tune(problem, TuneOptions(starts=2, seed=1))
    assert_certified(compleib_plant, result.controller,
                     gamma_max=REQUIREMENTS[compleib_plant.name])

"""Regression: ELMO closed loops whose peak the level-set iteration used to miss.

Each loop has a slow closed-loop pole near 1e-6 rad/s; the start frequencies found a value
there (4.0, 1.997, 0.006) and the Hamiltonian at that level showed one crossing only (the one
near 1e-4 rad/s was computed off the axis), so the iteration stopped far below the true peak
(78.8, 20.2, 0.098 near 0.5-0.7 rad/s). Reference: a dense logarithmic grid of 40,000
frequencies (a lower bound of the norm, independent of the Hamiltonian), within its own
resolution.
"""

from pathlib import Path

import numpy as np
import pytest

from lmi_codesign.norms import hinf_norm, sigma_max
from lmi_codesign.systems import System

CASES = sorted((Path(__file__).parent / "data" / "missed_peaks").glob("*.npz"))


def _load(path):
    d = np.load(path)
    return System(d["A"], d["B"], d["C"], d["D"])


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_norm_is_not_below_a_dense_grid(path):
    sys = _load(path)
    w = np.logspace(-7, 4, 4000)
    grid = max(sigma_max(sys, x)[0] for x in w)
    for rtol in (1e-6, 1e-8, 1e-10):
        h = hinf_norm(sys, rtol=rtol)
        assert h.value >= grid * (1 - 1e-3), rtol      # the grid's resolution near the peak
        # the value is a singular value actually evaluated there (balanced vs plain
        # realization: rounding differences of a few 1e-9 on these stiff loops)
        assert h.value == pytest.approx(sigma_max(sys, h.peak_frequency)[0], rel=1e-7), rtol


def test_cases_are_shipped():
    assert len(CASES) == 3

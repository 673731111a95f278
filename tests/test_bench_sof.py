"""The SOF benchmark against HIFOO: its problem set, the stored HIFOO table and the miss test."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))

import bench_sof  # noqa: E402
import compleib_sets  # noqa: E402
import hifoo_run  # noqa: E402

from lmi_codesign.norms import hinf_norm  # noqa: E402
from lmi_codesign.systems import static_gain  # noqa: E402

#: Relative agreement asked of a stored recomputed norm against a fresh computation: both are
#: ``hinf_norm`` at its default tolerance (HINF_RTOL, 1e-9) on the same gain.
RECOMPUTE_RTOL = 1e-6


def test_problem_sets():
    dev, more = compleib_sets.names("dev"), compleib_sets.names("more")
    assert len(dev) == 34 and len(more) == 75       # COMPleib 1.1, n <= 60, continuous time
    assert not set(dev) & set(more)
    assert "REA4" not in more and "DIS5" not in more  # discrete-time models left out
    p = compleib_sets.load("CM1")
    assert (p.n_states, len(p.u), len(p.y)) == (20, 1, 2)   # COMPleib's declared dims
    assert max(compleib_sets.load(n).n_states for n in more) == 60
    with pytest.raises(Exception, match="expected the set"):
        compleib_sets.names("nope")


def test_setup_error_is_clear(tmp_path):
    with pytest.raises(hifoo_run.SetupError, match="hifoo.m|octave-cli"):
        hifoo_run._check_setup(tmp_path, tmp_path)
    with pytest.raises(hifoo_run.SetupError, match="nothing given|octave-cli"):
        hifoo_run._check_setup(None, None)


def test_miss_and_crash_flags():
    h = {"best": 2.0, "stable": True, "cpu": 1.0, "seeds": 3, "capped": 0}
    ok = {"gamma_hi": 2.01, "certified": True, "stable": True}
    assert bench_sof._flags(ok, h) == (pytest.approx(1.005), False)
    assert bench_sof._flags({**ok, "gamma_hi": 2.03}, h)[1]          # 1.5 % above: a miss
    unstab = {"gamma_hi": None, "certified": False, "stable": False,
              "crash": "exit 1: StabilizationError: no stabilizing parameters"}
    assert bench_sof._flags(unstab, h) == (None, True)
    assert bench_sof._crash(unstab) == ""                            # a clean stop
    assert bench_sof._crash({"crash": "exit 1: ZeroDivisionError"})
    assert bench_sof._flags(ok, {"best": None, "stable": False}) == (None, False)
    # HIFOO's 0 (a zero closed loop): the certifier's bound of a zero system, 2^-40 rounded up
    # (NN10's certificate: 9.094947028513042e-13), is no miss; anything clearly above it is
    zero = {"best": 0.0, "stable": True, "cpu": 1.0, "seeds": 3, "capped": 0}
    assert bench_sof._flags({**ok, "gamma_hi": 9.094947028513042e-13}, zero) == (1.0, False)
    assert bench_sof._flags({**ok, "gamma_hi": 1e-12}, zero)[1]


def _table():
    if not hifoo_run.OUT.exists():
        pytest.skip("no stored HIFOO table")
    return json.loads(hifoo_run.OUT.read_text())


def test_stored_hifoo_table_is_our_recomputation():
    """Every stored ``gamma`` is the closed-loop norm of the stored gain (not HIFOO's word),
    checked again on the smallest problems; HIFOO's own value agrees with it."""
    data = _table()
    for key in ("tool", "hifoo_source", "octave", "options", "machine", "date"):
        assert data[key]
    rows = sorted((r for r in data["runs"] if r.get("stable")), key=lambda r: r["n"])[:6]
    assert rows
    for r in rows:
        plant = compleib_sets.load(r["problem"])
        K = np.asarray(r["K"])
        assert K.shape == (len(plant.u), len(plant.y))
        cl = plant.closed_loop(static_gain(K, inputs=plant.y, outputs=plant.u))
        assert hinf_norm(cl).value == pytest.approx(r["gamma"], rel=RECOMPUTE_RTOL)
        # HIFOO's norm (Octave control package, tolerance 1e-7 in hinfty.m) agrees loosely
        assert r["hifoo_gamma"] == pytest.approx(r["gamma"], rel=1e-5)
        if r.get("gamma_hi_certified") is not None:
            assert r["gamma_hi_certified"] >= r["gamma"] * (1 - RECOMPUTE_RTOL)

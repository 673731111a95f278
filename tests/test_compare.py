"""lmi_codesign.compare and ``lmi-codesign compare``: external designs certified in one table."""

import json

import numpy as np
import pytest
import scipy.io

from lmi_codesign import compleib
from lmi_codesign.cli import main
from lmi_codesign.compare import Design, compare, pid_controller, read_design
from lmi_codesign.errors import InputFormatError
from lmi_codesign.io import controller_from_dict
from lmi_codesign.plants import Plant


@pytest.fixture(scope="module")
def ac15():
    from importlib import resources

    plant = compleib.load("AC15")
    data = json.loads(resources.files("lmi_codesign.data")
                      .joinpath("ac15_example_controller.json").read_text())
    return plant, controller_from_dict(data, plant)


def test_pid_realization_matches_formula():
    # MATLAB's parallel form Kp + Ki/s + Kd s/(Tf s + 1), evaluated directly
    Kp, Ki, Kd, Tf = 2.0, 0.5, 3.0, 0.1
    K = pid_controller(Kp, Ki, Kd, Tf, inputs=["e"], outputs=["u"])
    for w in (0.01, 1.0, 30.0):
        s = 1j * w
        assert K.evaluate(s)[0, 0] == pytest.approx(Kp + Ki / s + Kd * s / (Tf * s + 1), rel=1e-12)
    with pytest.raises(InputFormatError, match="Tf > 0"):
        pid_controller(1.0, 0.0, 1.0, 0.0, inputs=["e"], outputs=["u"])


def test_verdicts_agree_contradicted_conservative(ac15):
    plant, K = ac15
    res = compare(plant, [Design("a", K, None)])
    lo, hi = res.rows[0].gamma_lo, res.rows[0].gamma_hi
    assert res.rows[0].certified and lo <= hi
    res = compare(plant, [Design("ok", K, 0.5 * (lo + hi)), Design("low", K, 0.99 * lo),
                          Design("high", K, 1.05 * hi)])
    assert [r.agreement for r in res.rows] == ["agrees", "contradicted", "conservative"]
    assert [r.flagged for r in res.rows] == [False, True, False]
    csv = res.to_csv().splitlines()
    assert len(csv) == 4 and csv[0].startswith("tool,")


def test_unstable_design_with_finite_claim_is_contradicted():
    # double integrator with a destabilizing positive feedback gain
    plant = Plant.from_matrices([[0, 1], [0, 0]], [[0], [1]], [[0], [1]], [[1, 0]], [[1, 0]],
                                name="dint")
    K = pid_controller(+1.0, inputs=plant.y, outputs=plant.u)
    row = compare(plant, [Design("bad", K, 3.0)]).rows[0]
    assert not row.certified and row.agreement == "contradicted"


def test_cli_table_json_and_exit_codes(ac15, tmp_path, capsys):
    plant, K = ac15
    lo = compare(plant, [Design("x", K)]).rows[0].gamma_lo
    # a HIFOO-style design saved the way MATLAB's save(...) would
    scipy.io.savemat(tmp_path / "hifoo.mat", {"d": np.array(K.D), "gamma": lo * 1.0000001,
                                               "tool": "HIFOO"})
    scipy.io.savemat(tmp_path / "forged.mat", {"d": np.array(K.D), "gamma": lo * 0.9})
    assert read_design(tmp_path / "hifoo.mat", plant).tool == "HIFOO"
    code = main(["compare", "--compleib", "AC15", str(tmp_path / "hifoo.mat"), "--no-gap",
                 "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["rows"][0]["agreement"] == "agrees"
    code = main(["compare", "--compleib", "AC15", str(tmp_path / "hifoo.mat"),
                 f"mytool={tmp_path / 'forged.mat'}", "--no-gap", "--csv",
                 str(tmp_path / "t.csv")])
    text = capsys.readouterr().out
    assert code == 1 and "contradicted" in text and "mytool" in text
    assert (tmp_path / "t.csv").read_text().count("\n") == 3
    assert main(["compare", "--compleib", "AC15", str(tmp_path / "missing.mat")]) == 2


def test_cli_places_each_design_in_the_certified_bracket(ac15, tmp_path, capsys):
    """AC15 (4 states): [L, U] is the certified bracket of any controller (L the coupled
    full-order Farkas bound, above the frequency-wise limit 14.8549, benchmarks/results/
    bracket.md),
    each design gets D/U - 1 and D/L - 1 from its certified gamma_hi, and the float full-order
    value is shown only as an estimate. --no-bracket drops all of it."""
    plant, K = ac15
    scipy.io.savemat(tmp_path / "k.mat", {"d": np.array(K.D)})
    assert main(["compare", "--compleib", "AC15", str(tmp_path / "k.mat"), "--json"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    ac, row = out["any_controller"], out["rows"][0]
    assert set(ac) == {"lo", "hi", "lower_method", "upper_method"}
    assert ac["lower_method"] == "full-order dual (full)"
    assert ac["upper_method"] == "certified full-order controller"
    assert 0 < ac["lo"] <= ac["hi"] <= row["gamma_hi"]
    assert row["cost_vs_U"] == row["gamma_hi"] / ac["hi"] - 1
    assert row["gap_vs_L"] == row["gamma_hi"] / ac["lo"] - 1
    assert "gap" not in row and "gamma_full" not in out
    assert out["gamma_full_float_estimate"] is not None
    # AC15 is singular (D21 of deficient row rank): the float estimate is a relaxation's
    assert "relaxation" in captured.err and "singular" in captured.err
    assert main(["compare", "--compleib", "AC15", str(tmp_path / "k.mat")]) == 0
    text = capsys.readouterr().out
    assert f"any controller: [{ac['lo']:.8g}, {ac['hi']:.8g}]" in text
    assert "structure and search cost at least" in text
    assert "proven gap to the best possible at most" in text
    assert "float estimate, not a bound" in text
    assert main(["compare", "--compleib", "AC15", str(tmp_path / "k.mat"), "--json",
                 "--no-bracket"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["any_controller"]["lo"] is None and out["rows"][0]["gap_vs_L"] is None


def test_cli_skips_the_bracket_above_the_state_bound(tmp_path, capsys):
    """A plant of MAX_BRACKET_STATES + 1 states: a note says the bracket was skipped; U and
    D/U - 1 are "not available" while L (the frequency-wise limit) still places the design."""
    from lmi_codesign import sizes
    from lmi_codesign.io import write_plant
    n = sizes.MAX_BRACKET_STATES + 1
    A = -np.diag(np.arange(1.0, n + 1))
    p = Plant.from_matrices(A, np.ones((n, 1)), np.ones((n, 1)), np.ones((1, n)),
                            np.ones((1, n)), np.zeros((1, 1)), np.ones((1, 1)),
                            np.ones((1, 1)), None, name="big")
    write_plant(p, tmp_path / "big.json")
    scipy.io.savemat(tmp_path / "k.mat", {"d": np.array([[-0.5]])})
    assert main(["compare", "--plant", str(tmp_path / "big.json"), str(tmp_path / "k.mat")]) == 0
    cap = capsys.readouterr()
    assert f"full-order bracket skipped ({n} states, more than {n - 1}" in cap.err
    assert "structure and search cost at least not available" in cap.out
    assert "any controller: [" in cap.out and "U: not proven" in cap.out

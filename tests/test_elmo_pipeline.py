"""ELMO co-design end to end on a reduced model (2 FE modes per segment, --quick budgets).

One module-scoped run of ``lmi-codesign elmo`` (all four strategies, 2 Pareto masses) feeds
every test. The checks are properties that must hold for any correct run: every design's
channel closed loops are stable on the model the certificates are about, every certified
interval is verified by the independent verifier, the nesting of the certified bounds
(II contains I, IV contains III), and the report's sections.
"""

import argparse
import json

import numpy as np
import pytest

from lmi_codesign.certify.verify import verify_file
from lmi_codesign.cli.elmo import _check, run_elmo
from lmi_codesign.elmo.report import SECTIONS
from lmi_codesign.errors import LmiCodesignError

# one co-design run of all four strategies: ~60 s CPU, minutes of wall time on a busy machine
pytestmark = pytest.mark.slow


def _args(out, **kw):
    base = dict(strategy=None, variant="tabulated", starts=0, seed=0, out=str(out),
                time_limit=8.0, xi=0.7, target=1.05, pareto_masses=2, torque=0.5, quick=True,
                modes=2, full_order="off", robust_range="auto")
    base.update(kw)
    return argparse.Namespace(**base)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("elmo_report")
    summary = run_elmo(_args(out), say=lambda msg: None)
    return out, summary


# strategy IV's hub channel (a slow shared-PI pole in a stiff loop) is certified through the
# modal route of the certifier (lmi_codesign.certify.modal; fixture tests/data/elmo_iv_loops.json)
@pytest.mark.parametrize("strategy", ["I", "II", "III", "IV"])
def test_every_strategy_certified_and_stable(run, strategy):
    out, summary = run
    assert set(summary["strategies"]) == {"I", "II", "III", "IV"}
    r = summary["strategies"][strategy]
    assert r["certified"], (strategy, r["design"]["channels"])
    assert r["gamma_lo"] <= r["gamma_hi"]
    for ch in r["design"]["channels"]:
        assert ch["stable"] in (True, None) and ch["certified"], (strategy, ch)


def test_nesting_II_below_I(run):
    S = run[1]["strategies"]
    assert S["II"]["gamma_hi"] <= S["I"]["gamma_hi"]


def test_nesting_IV_below_III(run):
    S = run[1]["strategies"]
    assert S["IV"]["gamma_hi"] is not None and S["III"]["gamma_hi"] is not None
    assert S["IV"]["gamma_hi"] <= S["III"]["gamma_hi"]


def test_uncertified_results_are_reported_as_lower_bounds_only(run):
    # whatever could not be proven is reported as [gamma_lo, None], never as a guess
    for s, r in run[1]["strategies"].items():
        assert r["gamma_lo"] is not None and np.isfinite(r["gamma_lo"]), s
        if not r["certified"]:
            assert r["gamma_hi"] is None, s


def test_report_sections_and_certificates_verify(run):
    out, summary = run
    md = (out / "report.md").read_text()
    for sec in SECTIONS:
        assert f"## {sec}" in md, sec
    assert (out / "report.html").exists()
    on_disk = json.loads((out / "summary.json").read_text())
    for s, r in on_disk["strategies"].items():
        assert r["certificate"] is not None, s
        files = r["certificates"]
        # one certificate per certified channel, each verified independently
        assert set(files) == {c["name"] for c in r["design"]["channels"] if c["certified"]}
        for name, rel in files.items():
            rep = verify_file(out / rel)
            assert rep.verified, (s, name, rep.reason)
            assert rep.gamma_hi == pytest.approx(next(
                c["gamma_hi"] for c in r["design"]["channels"] if c["name"] == name), rel=1e-12)
        for key in ("gamma_lo", "gamma_hi", "payload_mass", "max_payload_mass_at_target",
                    "misalignment_mm", "pointing_deg", "specs_met", "gamma_full",
                    "max_hub_torque_Nm", "max_voltage_V"):
            assert key in r
        assert r["max_hub_torque_Nm"] > 0
        # I and II drive no patch (III and IV may, unless they kept an embedded design)
        assert r["max_voltage_V"] >= 0.0 and (s not in ("I", "II") or r["max_voltage_V"] == 0.0)
    for p in on_disk["strategies"]["I"]["pareto"]["points"]:
        assert p["certified"] and p["gamma_hi"] is not None
    assert any(f.suffix == ".pdf" for f in (out / "figures").iterdir())


def test_robust_mass_certificates_verify(run):
    # every certified design gets a robust certificate over [Mt, Mt + 0.25] kg (--quick)
    from lmi_codesign.certify.verify_robust import verify_robust_file

    out, summary = run
    for s, r in summary["strategies"].items():
        rb = r["robust"]
        assert rb is not None, s
        assert rb["mass_lo"] == pytest.approx(r["payload_mass"]) or rb["mass_hi"] == 70.0
        if rb["certified"]:
            rep = verify_robust_file(out / rb["certificate"])
            assert rep.verified, (s, rep.reason)
            # the interval contains the design mass: the robust bound is above the proven
            # norms of the design's performance channels there
            perf = [c["gamma_lo"] for c in r["design"]["channels"]
                    if c["name"] in rb["channels"] and c["gamma_lo"] is not None]
            assert rb["gamma_hi"] >= max(perf) * (1 - 1e-12)
            assert rb["gamma_lo"] <= rb["gamma_hi"]


def test_simulation_static_value_matches_design(run):
    _, summary = run
    for s, r in summary["strategies"].items():
        assert np.isfinite(r["misalignment_mm"]) and r["misalignment_mm"] >= abs(
            r["static_misalignment_mm"]) * (1 - 1e-9)


@pytest.mark.parametrize("kw, match", [({"starts": -1}, "--starts"),
                                       ({"time_limit": 0.0}, "--time-limit"),
                                       ({"pareto_masses": 1}, "--pareto-masses"),
                                       ({"modes": 0}, "--modes"),
                                       ({"robust_range": "55:61"}, "--robust-range"),
                                       ({"search_hz": "30,-5"}, "--search-hz"),
                                       ({"search_hz": "30,abc"}, "--search-hz")])
def test_bad_cli_options(tmp_path, kw, match):
    with pytest.raises(LmiCodesignError, match=match):
        _check(_args(tmp_path, **kw))

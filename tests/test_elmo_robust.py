"""Robust payload-mass certificates of ELMO designs (reduced model: 2 FE modes per segment).

Soundness cross-checks against independent pointwise certificates: a mass-interval bound must
lie above the proven norm at every mass inside the interval, and its own proven lower bound
must not exceed it.
"""


import numpy as np
import pytest

from lmi_codesign.certify.robust import RobustOptions
from lmi_codesign.certify.robust.verify import verify_robust_document
from lmi_codesign.elmo.codesign import CodesignOptions, design_strategy
from lmi_codesign.elmo.design import certify_design
from lmi_codesign.elmo.robust import (_channel_rows, is_limit_channel, mass_channel_plants,
                                      max_payload_mass, robust_mass_certificate,
                                      robust_mass_report)
from lmi_codesign.elmo.strategies import ElmoDesignOptions, embed_theta
from lmi_codesign.errors import StructureError
from lmi_codesign.models import build_elmo


@pytest.fixture(scope="module")
def design():
    model = build_elmo(variant="calibrated", modes=2)
    co = CodesignOptions(starts=0, max_iter=25, rounds=2, polish_iter=2, pareto_masses=0,
                         certify_rtol=1e-4, reduced_hz=(30.0,))
    # designed at the nominal 60 kg (the mass fixed): the robust range is [60, 70] kg
    return design_strategy("I", model, codesign=co,
                           options=ElmoDesignOptions(tune_mass=False, payload_mass=60.0))


def test_mass_channels_are_open_and_weights_unchanged(design):
    plants = mass_channel_plants(design)
    assert set(plants) == {"hub", "tip", "rolloff"}   # not the W_Delta channel
    for p in plants.values():
        assert [q.name for q in p.parameters] == ["payload_mass"]
        assert not set(p.u) & set(p.w_delta)
    # closing the open channel at the design's mass gives back the design's closed loops
    mass = design.payload_mass
    K = design.controller
    C = K.subsystem([n for n in K.inputs if not n.startswith("z_mass")],
                    [n for n in K.outputs if not n.startswith("w_mass")])
    loops = dict(zip([c.name for c in design.config.problem().channels],
                     design.config.problem().closed_loops(design.theta)))
    for name, p in plants.items():
        cl = p.with_parameters({"payload_mass": mass}).closed_loop(C)
        w = np.logspace(-2, 2, 7)
        assert np.allclose(cl.freqresp(w), loops[name].freqresp(w), rtol=1e-7, atol=1e-9), name


def test_robust_interval_certificate_is_sound_and_verifies(design):
    lo, hi = design.payload_mass, design.payload_mass + 0.25
    rc = robust_mass_certificate(design, (lo, hi), options=RobustOptions(time_limit=120,
                                                                         method="d-scaling"))
    assert rc.certified, [c.reason for c in rc.channels]
    assert rc.gamma_lo <= rc.gamma_hi
    rep = verify_robust_document(rc.to_dict())
    assert rep.verified, rep.reason
    # independent pointwise proofs inside the interval stay below the interval bound
    mid = 0.5 * (lo + hi)
    cfg = design.config.with_mass(mid)
    bounds, _ = certify_design(cfg, embed_theta(design.config, design.theta, cfg), rtol=1e-5)
    perf = [b for b in bounds if b.name in ("hub", "tip", "rolloff")]
    assert all(b.certified for b in perf)
    assert max(b.gamma_lo for b in perf) <= rc.gamma_hi


def test_cli_robust_range_is_checked():
    from lmi_codesign.cli.elmo import _range

    assert _range("off") is None
    assert _range("62:64.5") == (62.0, 64.5)
    assert _range("60:70") == (60.0, 70.0)
    for bad in ("59:61", "65:64", "abc", "60", "auto"):
        with pytest.raises(StructureError, match="--robust-range"):
            _range(bad)



def test_whole_mass_range_by_multipliers_is_sound_and_written_verified(design, tmp_path):
    from lmi_codesign.certify.robust.verify import verify_robust_file

    rep = robust_mass_report(design, (60.0, 70.0), path=tmp_path / "robust.json")
    assert rep.certified, rep.status
    assert rep.range_kg == (60.0, 70.0)
    assert rep.multiplier_orders and rep.pieces <= 6   # one piece per channel, measured
    assert rep.gamma_lo <= rep.gamma_hi
    assert verify_robust_file(rep.certificate).verified
    # the channel plant set written next to it: the certificate is about exactly these plants
    from lmi_codesign.cli import main
    from lmi_codesign.elmo.robust import plant_set_path

    plants = plant_set_path(rep.certificate)
    assert plants.name == "robust.plants.json" and plants.is_file()
    assert main(["verify", str(rep.certificate), "--plant", str(plants)]) == 0
    d = rep.to_dict()
    assert set(d) >= {"range_kg", "gamma_lo", "gamma_hi", "pieces", "multiplier_order",
                      "certificate", "time_s", "status"}
    assert set(d["channels"]) == {"hub", "tip", "rolloff"} and d["limits"] == {}
    # independent pointwise proofs at masses inside the range stay below the range's bound
    for mass in (65.0, 70.0):
        cfg = design.config.with_mass(mass)
        bounds, _ = certify_design(cfg, embed_theta(design.config, design.theta, cfg),
                                   rtol=1e-5)
        perf = [b for b in bounds if b.name in ("hub", "tip", "rolloff")]
        assert all(b.certified for b in perf)
        assert max(b.gamma_lo for b in perf) <= rep.gamma_hi


@pytest.mark.slow
def test_max_payload_mass_is_bracketed_and_certified(design, tmp_path):
    from lmi_codesign.certify.robust.verify import verify_robust_file

    rep = robust_mass_report(design, (60.0, 70.0))
    # a target between the bound at 60 kg and the range's bound: M* strictly inside
    at60 = robust_mass_report(design, (60.0, 60.0))
    target = 0.5 * (at60.gamma_hi + rep.gamma_lo)
    mm = max_payload_mass(design, target, steps=4, path=tmp_path / "max.json")
    assert mm.mass_kg is not None and 60.0 <= mm.mass_kg < 70.0
    assert mm.bracket[1] is not None and mm.bracket[1] > mm.mass_kg
    assert mm.result.certificate.gamma_hi <= target
    v = verify_robust_file(mm.certificate)
    assert v.verified and f"meeting the target {target!r}" in v.reason
    assert mm.to_dict()["target"] == target
    # the upper end is said to miss the target only when refuted
    assert ("not proven beyond" in mm.statement) == (mm.bad_status == "failed")
    upper = f"{mm.bracket[1]:.6g} kg"
    assert (f"{upper} misses the target" in mm.statement) == (mm.bad_status == "refuted")
    assert (f"{upper}: proof failed" in mm.statement) == (mm.bad_status == "failed")


def test_limit_channels_are_reported_apart():
    assert is_limit_channel("voltage[1]") and is_limit_channel("torque")
    assert not is_limit_channel("hub") and not is_limit_channel("rolloff")

    class _C:
        def __init__(self, name):
            self.name, self.gamma_lo, self.gamma_hi, self.certified = name, 0.5, 0.7, True
            self.pieces, self.orders = (1,), (1,)

    class _RC:
        channels = (_C("hub"), _C("voltage[2]"))

    assert set(_channel_rows(_RC(), False)) == {"hub"}
    assert set(_channel_rows(_RC(), True)) == {"voltage[2]"}


def test_report_says_misses_the_target_only_when_refuted():
    from lmi_codesign.elmo.report import _mstar

    failed = _mstar({"mass_kg": 61.39, "bracket": [61.39, 61.398], "bad_status": "failed",
                     "refuted_kg": 61.4375})
    assert failed.startswith("61.39 kg (not proven beyond, first unproven mass 61.4 kg: "
                             "proof failed")
    assert "61.44 kg misses the target: refuted" in failed
    assert "misses" not in _mstar({"mass_kg": 61.39, "bracket": [61.39, 61.398],
                                   "bad_status": "failed", "refuted_kg": None})
    assert "misses the target" in _mstar({"mass_kg": 61.39, "bracket": [61.39, 61.398],
                                          "bad_status": "refuted"})

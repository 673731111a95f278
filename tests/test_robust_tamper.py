"""Resealed edits of robust certificates (issue 21): each is rejected, unreadable, or leaves a
printed claim that is true.

The plant is a first-order loop in a payload mass ``p`` (kg): with ``u = -0.5 y`` the closed
loop is ``x' = -(2.5 - 0.1 (p - 65)) x + w``, ``z = x``, so ``||T(p)||_inf = 1 / (2.5 - 0.1 (p -
65))`` exactly (static peak of a first-order lag), increasing in ``p``: the supremum over an
interval is the value at its upper end (0.4 at 65 kg, 0.5 at 70 kg). Every edit below is
resealed with :func:`lmi_codesign.certify.format.seal`, as an attacker would.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from lmi_codesign.certify import format as fmt
from lmi_codesign.certify.robust import certify_robust
from lmi_codesign.certify.robust.max import MaxParameterResult, certified_max_parameter
from lmi_codesign.certify.verify_data import plant_digest
from lmi_codesign.certify.robust.verify import plant_set_identity, verify_robust_document
from lmi_codesign.channel_plants import (channel_lfr_blocks, read_channel_plants,
                                         write_channel_plants)
from lmi_codesign.plants import Plant, PlantParameter
from lmi_codesign.systems import System

#: Relative slack of the analytic truth check of a printed claim (float rounding of the
#: printed decimals only; the bound itself is proven).
TRUTH_RTOL = 1e-12


def _static(d: float) -> System:
    return System(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[d]]),
                  ["y"], ["u"], name="K")


def _mass_plant(gain: float = 1.0) -> Plant:
    # x' = -(2 - 0.5 delta) x + w + u, z = gain x, y = x; w_d = delta z_d, z_d = x;
    # p = 65 + 5 delta kg, so 2 - 0.5 delta = 2 - 0.1 (p - 65)
    A = np.array([[-2.0]])
    B = np.array([[0.5, 1.0, 1.0]])
    C = np.array([[1.0], [gain], [1.0]])
    sys = System(A, B, C, np.zeros((3, 3)), ["wd", "w", "u"], ["zd", "z", "y"],
                 name=f"lag{gain:g}")
    par = PlantParameter("payload_mass", 65.0, 5.0, ("wd",), ("zd",), unit="kg")
    return Plant(sys, ("w",), ("u",), ("z",), ("y",), ("wd",), ("zd",), (par,))


def _true_sup(lo: float, hi: float, gain: float = 1.0) -> float:
    """Analytic supremum over [lo, hi] kg (increasing in p: the value at hi)."""
    assert 2.5 - 0.1 * (hi - 65.0) > 0
    return gain / (2.5 - 0.1 * (hi - 65.0))


_K = _static(-0.5)
_PLANTS = {"perf": _mass_plant(1.0), "voltage": _mass_plant(0.5)}


@pytest.fixture(scope="module")
def cert():
    """[60, 65] kg, a performance channel and a hard-limit channel."""
    rc = certify_robust(_PLANTS, _K, "payload_mass", (60.0, 65.0), limit_channels=["voltage"])
    assert rc.certified and rc.value_range == (60.0, 65.0)
    return rc


@pytest.fixture(scope="module")
def doc(cert):
    d = cert.to_dict()
    assert verify_robust_document(d).verified
    return d


def _resealed(doc: dict, edit) -> dict:
    doc = json.loads(json.dumps(doc))
    edit(doc)
    doc.pop("digest", None)
    return fmt.seal(doc)


def _claim_is_true(reason: str) -> bool:
    """Parse a verified sentence and check it against the analytic norm of every channel."""
    m = re.search(r"for every payload_mass in \[([^,]+), ([^\]]+)\] kg .* <= ([0-9.e+-]+)",
                  reason)
    assert m, reason
    lo, hi, g = (float(x) for x in m.groups())
    return _true_sup(lo, hi) <= g * (1 + TRUTH_RTOL)


def _rejected_or_true(doc: dict) -> str:
    """'rejected', 'unreadable' or 'true' (a verified claim that holds); asserts no false one."""
    try:
        rep = verify_robust_document(doc)
    except fmt.UnreadableCertificate:
        return "unreadable"
    if not rep.verified:
        return "rejected"
    assert _claim_is_true(rep.reason), rep.reason
    return "true"


def _reparam(nominal=None, scale=None, fix_range=True):
    def edit(d):
        if nominal is not None:
            d["parameter"]["nominal"] = fmt.encode_float(nominal)
        if scale is not None:
            d["parameter"]["scale"] = fmt.encode_float(scale)
        n = fmt.decode_float(d["parameter"]["nominal"], "n")
        s = fmt.decode_float(d["parameter"]["scale"], "s")
        lo = fmt.decode_float(d["claims"]["delta_lo"], "lo")
        hi = fmt.decode_float(d["claims"]["delta_hi"], "hi")
        if fix_range:
            d["claims"]["value_range_decimal"] = [repr(n + s * lo), repr(n + s * hi)]
        digests = d["claims"]["plants"]
        par = {"name": d["parameter"]["name"], "unit": d["parameter"]["unit"],
               "nominal": n, "scale": s}
        d["claims"]["identity"] = plant_set_identity(digests, par)
    return edit


def test_issue_attack_nominal_and_scale_to_claim_60_to_70_is_rejected(doc):
    # nominal 70, scale 10: delta [-1, 0] would read [60, 70] kg <= 0.4; the norm at 70 kg
    # is 0.5 (analytic), so no sound verifier may accept it
    rep = verify_robust_document(_resealed(doc, _reparam(nominal=70.0, scale=10.0)))
    assert not rep.verified and "not proven" in rep.reason


def test_scale_edit_is_rejected_or_true(doc):
    for scale in (10.0, 2.5, 5.0 * (1 + 2 ** -40)):
        assert _rejected_or_true(_resealed(doc, _reparam(scale=scale))) in ("rejected", "true")
    # the attack of the issue's first item: scale doubled makes the claim false -> rejected
    # (nominal 65, scale 10, delta [-1, 0]: [55, 65] kg is true; push it up with the nominal)
    rep = verify_robust_document(_resealed(doc, _reparam(nominal=67.0, scale=10.0)))
    assert not rep.verified


def test_nominal_edit_is_rejected_or_true(doc):
    outcome = [_rejected_or_true(_resealed(doc, _reparam(nominal=v))) for v in (60.0, 70.0)]
    assert outcome[1] == "rejected"     # [65, 70] kg <= 0.4 is false (0.5 at 70 kg)
    assert outcome[0] in ("rejected", "true")


def test_negated_or_zero_scale_is_unreadable(doc):
    for scale in (-5.0, 0.0):
        with pytest.raises(fmt.UnreadableCertificate, match="scale"):
            verify_robust_document(_resealed(doc, _reparam(scale=scale)))


def test_range_fields_are_derived_not_read(doc):
    def widen(d):
        d["claims"]["value_range_decimal"] = ["60.0", "70.0"]

    rep = verify_robust_document(_resealed(doc, widen))
    assert not rep.verified and "value_range_decimal" in rep.reason
    rep = verify_robust_document(_resealed(
        doc, lambda d: d["claims"].update(delta_hi=fmt.encode_float(1.0))))
    assert not rep.verified


def test_name_and_unit_edits_change_the_identity(doc, cert, tmp_path):
    original = verify_robust_document(doc).reason
    ident = doc["claims"]["identity"][:12]
    assert f"plant set {ident}" in original and "payload_mass in [60.0, 65.0] kg" in original
    for key, value in (("name", "fuel_mass"), ("unit", "lb")):
        # edited alone: the stated identity no longer matches
        rep = verify_robust_document(_resealed(
            doc, lambda d: d["parameter"].update({key: value})))
        assert not rep.verified and "identity" in rep.reason

        # edited with the identity recomputed: verified, but about another identity, and the
        # user's own plant set rejects it
        def both(d):
            d["parameter"][key] = value
            _reparam()(d)

        forged = _resealed(doc, both)
        rep = verify_robust_document(forged)
        assert rep.verified and ident not in rep.reason
        rep = verify_robust_document(forged, plants=_user_plants())
        assert not rep.verified and "parameter differs" in rep.reason and key in rep.reason


def _user_plants(plants=None) -> dict:
    out = {}
    for name, plant in (plants or _PLANTS).items():
        p = plant.parameters[0]
        blocks, k = channel_lfr_blocks(plant, p.name)
        out[name] = (blocks, k, {"name": p.name, "unit": p.unit, "nominal": p.nominal,
                                 "scale": p.scale})
    return out


def test_removed_channel_is_rejected(doc):
    def drop(d):
        d["channels"] = [c for c in d["channels"] if c["name"] != "voltage"]
        del d["claims"]["plants"]["voltage"]
        _reparam()(d)

    rep = verify_robust_document(_resealed(doc, drop))
    assert not rep.verified and "requirement set" in rep.reason and "voltage" in rep.reason

    # removed from the declared set too: verified, but the sentence lists one channel, the
    # identity differs, and the user's plant set names the missing channel
    def drop_all(d):
        drop(d)
        d["claims"]["requirements"] = {"channels": ["perf"], "limits": []}

    forged = _resealed(doc, drop_all)
    rep = verify_robust_document(forged)
    assert rep.verified and "1 channels perf (plant set" in rep.reason
    assert "voltage" not in rep.reason
    rep = verify_robust_document(forged, plants=_user_plants())
    assert not rep.verified and "missing []" in rep.reason and "extra ['voltage']" in rep.reason
    # a stated plant digest that is not the stored plant's
    rep = verify_robust_document(_resealed(
        doc, lambda d: d["claims"]["plants"].update(perf="0" * 64)))
    assert not rep.verified and "plant digest" in rep.reason


def test_verdict_names_the_channels_limits_and_identity(doc, cert):
    rep = verify_robust_document(doc)
    digests, ident = cert.identities()
    assert digests == {n: plant_digest(c.plant) for n, c in
                       zip(("perf", "voltage"), cert.channels)}
    assert ("2 channels perf, voltage (hard limits: voltage) (plant set "
            f"{ident[:12]})") in rep.reason
    assert _claim_is_true(rep.reason)


@pytest.fixture(scope="module")
def mstar():
    # 1 / (2.5 - 0.1 (p - 65)) <= 0.45 exactly for p <= 65 + 10 (2.5 - 1 / 0.45) = 67.78 kg
    res = certified_max_parameter({"perf": _PLANTS["perf"]}, _K, "payload_mass", 60.0, 0.45,
                                  steps=3)
    assert res.certificate is not None and res.value <= 65 + 10 * (2.5 - 1 / 0.45)
    return res


def test_max_mass_target_is_in_the_claims_not_the_name(mstar):
    doc = mstar.certificate.to_dict()
    assert fmt.decode_float(doc["claims"]["target"], "t") == 0.45
    rep = verify_robust_document(doc)
    assert rep.verified and "meeting the target 0.45" in rep.reason
    # renaming (a 'target 3.0' in the name) changes nothing printed about the target
    renamed = _resealed(doc, lambda d: d.update(name="max payload_mass at target 3.0"))
    rep2 = verify_robust_document(renamed)
    assert rep2.verified and rep2.reason == rep.reason
    # a target below the proven bound is rejected; a removed target is no longer printed
    low = _resealed(doc, lambda d: d["claims"].update(target=fmt.encode_float(0.3)))
    rep3 = verify_robust_document(low)
    assert not rep3.verified and "target" in rep3.reason
    gone = _resealed(doc, lambda d: d["claims"].pop("target"))
    assert "target" not in verify_robust_document(gone).reason


def test_max_mass_moved_by_scale_is_rejected(mstar):
    doc = mstar.certificate.to_dict()
    # M* pushed to 70 kg: scale and nominal chosen so that delta_hi maps to 70 kg
    d_lo = fmt.decode_float(doc["claims"]["delta_lo"], "lo")
    d_hi = fmt.decode_float(doc["claims"]["delta_hi"], "hi")
    scale = 10.0 / (d_hi - d_lo)
    nominal = 60.0 - scale * d_lo
    rep = verify_robust_document(_resealed(doc, _reparam(nominal=nominal, scale=scale)))
    assert not rep.verified


def test_max_mass_wording_says_not_proven_beyond_unless_refuted(mstar):
    assert mstar.bad_status == "refuted"
    assert "misses the target" in mstar.statement and mstar.status == "bracketed"
    failed = MaxParameterResult("payload_mass", "kg", 60.0, 70.0, 3.0, 65.0, 66.25, "failed")
    assert failed.status == "not proven beyond"
    assert ("proven up to 65 kg" in failed.statement and "not proven beyond (first unproven "
            "payload_mass 66.25 kg: proof failed)" in failed.statement)
    assert "misses" not in failed.statement


def test_first_format_is_unreadable_with_advice(doc):
    old = _resealed(doc, lambda d: d.update(format=fmt.ROBUST_FORMAT_V1))
    with pytest.raises(fmt.UnreadableCertificate, match="re-issue"):
        verify_robust_document(old)


# ---------------------------------------------------------------------- verify --plant
def test_cli_verify_with_the_channel_plant_set(cert, tmp_path, capsys):
    from lmi_codesign.cli import main

    path = cert.write(tmp_path / "r.json")
    plants = write_channel_plants(_PLANTS, tmp_path / "r.plants.json")
    assert set(read_channel_plants(plants)) == {"perf", "voltage"}
    assert main(["verify", str(path), "--plant", str(plants)]) == 0
    out = capsys.readouterr().out
    assert "payload_mass in [60.0, 65.0] kg" in out and "plant set" in out
    # another plant (a different pole) for the same channel: rejected, naming channel and block
    other = dict(_PLANTS)
    sys = _PLANTS["perf"].system
    other["perf"] = Plant(System(sys.A * 1.01, sys.B, sys.C, sys.D, sys.inputs, sys.outputs),
                          ("w",), ("u",), ("z",), ("y",), ("wd",), ("zd",),
                          _PLANTS["perf"].parameters)
    write_channel_plants(other, tmp_path / "other.plants.json")
    assert main(["verify", str(path), "--plant", str(tmp_path / "other.plants.json")]) == 1
    err = capsys.readouterr().err
    assert "rejected" in err and "'perf'" in err and "block A differs" in err
    # a channel missing from the set
    write_channel_plants({"perf": _PLANTS["perf"]}, tmp_path / "one.plants.json")
    assert main(["verify", str(path), "--plant", str(tmp_path / "one.plants.json")]) == 1
    assert "missing ['voltage']" in capsys.readouterr().err


def test_cli_verify_plant_set_bad_input_exits_2(cert, tmp_path, capsys):
    from lmi_codesign.cli import main
    from lmi_codesign.channel_plants import CHANNEL_PLANTS_FORMAT

    path = cert.write(tmp_path / "r.json")
    bad = tmp_path / "bad.plants.json"
    bad.write_text(json.dumps({"format": CHANNEL_PLANTS_FORMAT, "channels": {"perf": [1, 2]}}))
    assert main(["verify", str(path), "--plant", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad input" in err and "channel 'perf'" in err
    bad.write_text(json.dumps({"format": CHANNEL_PLANTS_FORMAT, "channels": {}}))
    assert main(["verify", str(path), "--plant", str(bad)]) == 2
    # a single plant file instead of a set, for a robust certificate
    from lmi_codesign.io import write_plant

    write_plant(_PLANTS["perf"], tmp_path / "single.json")
    assert main(["verify", str(path), "--plant", str(tmp_path / "single.json")]) == 2
    assert "channel plant set" in capsys.readouterr().err


# ---------------------------------------------------------------------- M* search
def _softening(k0: float = 2.0, s: float = 0.2, zeta: float = 0.01) -> Plant:
    # q'' + 2 zeta q' + (k0 - s delta) q = w + u, z = q, y = q'; v = 1 + s delta, so the
    # stiffness is 3 - v and the peak 1 / (c sqrt(3 - v - c^2 / 4)) grows with v (c = 0.04)
    A = np.array([[0.0, 1.0], [-k0, -2 * zeta]])
    B = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    C = np.array([[s, 0.0], [1.0, 0.0], [0.0, 1.0]])
    sys = System(A, B, C, np.zeros((3, 3)), ["wd", "w", "u"], ["zd", "z", "y"])
    par = PlantParameter("v", 1.0, s, ("wd",), ("zd",))
    return Plant(sys, ("w",), ("u",), ("z",), ("y",), ("wd",), ("zd",), (par,))


def test_failed_candidate_is_retried_with_a_finer_covering(monkeypatch):
    from lmi_codesign.certify.robust import max as robust_max
    from lmi_codesign.certify.robust import RobustOptions

    calls, reused, made = [], [], []
    real = robust_max.certify_robust

    def first_fails(*args, options=None, **kw):
        # the first covering of every candidate is made to fail (no time for any piece); the
        # retry runs with the options the search chose, and is handed the first covering
        calls.append(options)
        reused.append(kw.get("reuse"))
        if len(calls) % 2 == 1:
            options = RobustOptions(time_limit=1e-9)
        made.append(real(*args, options=options, **kw))
        return made[-1]

    monkeypatch.setattr(robust_max, "certify_robust", first_fails)
    peak = 1.0 / (0.04 * np.sqrt(3.0 - 1.2 - 0.04 ** 2 / 4))   # analytic, at v = 1.2
    target = 1.01 * peak
    res = certified_max_parameter({"q": _softening()}, _static(-0.02), "v", 0.8, target,
                                  steps=0, grid=2)
    assert res.status == "whole range proven" and res.value == 1.2
    assert res.steps[0]["outcome"] == "proven" and res.steps[0]["coverings"] == 2
    finer = calls[1]
    assert reused[0] is None and reused[1] is made[0] and not made[0].certified
    assert finer.tight_pieces == 4 * RobustOptions().tight_pieces
    assert finer.split_tol <= RobustOptions().split_tol
    # without the retry the same candidate is only "failed": not proven beyond, not missed
    calls.clear()
    res0 = certified_max_parameter({"q": _softening()}, _static(-0.02), "v", 0.8, target,
                                   steps=0, grid=2, retries=0)
    assert res0.steps[0]["outcome"] == "failed" and res0.bad == 1.2
    assert res0.bad_status == "failed" and "misses" not in res0.statement


def test_reused_channels_are_kept_only_when_they_meet_the_target():
    # perf's sup over [60, 62] kg is 1 / (2.5 - 0.1 (62 - 65)) = 0.3571 (analytic, above),
    # voltage's half of it: with target 0.3 only voltage meets it
    from lmi_codesign.errors import ChannelError

    first = certify_robust(_PLANTS, _K, "payload_mass", (60.0, 62.0), target=0.3)
    by = {c.name: c for c in first.channels}
    assert by["voltage"].gamma_hi <= 0.3 < by["perf"].gamma_lo
    again = certify_robust(_PLANTS, _K, "payload_mass", (60.0, 62.0), target=0.3, reuse=first)
    by2 = {c.name: c for c in again.channels}
    assert by2["voltage"] is by["voltage"] and by2["perf"] is not by["perf"]
    assert [c.name for c in again.channels] == [c.name for c in first.channels]
    assert verify_robust_document(certify_robust(
        _PLANTS, _K, "payload_mass", (60.0, 62.0), reuse=first).to_dict()).verified
    # another interval or another controller: refused
    with pytest.raises(ChannelError, match="another controller or parameter interval"):
        certify_robust(_PLANTS, _K, "payload_mass", (60.0, 61.0), target=0.3, reuse=first)
    with pytest.raises(ChannelError, match="another controller or parameter interval"):
        certify_robust(_PLANTS, _static(-0.4), "payload_mass", (60.0, 62.0), reuse=first)
    # another plant under the same name is covered again
    other = {"perf": _PLANTS["perf"], "voltage": _mass_plant(0.4)}
    third = certify_robust(other, _K, "payload_mass", (60.0, 62.0), reuse=first)
    assert {c.name: c for c in third.channels}["voltage"] is not by["voltage"]


def test_target_closer_than_the_default_margin_is_proven_with_the_room_margin():
    # the softening plant's peak grows with v (analytic, above); the target is 2e-4 above the
    # peak at v = 1.2, closer than the 5e-4 a multiplier bound keeps from the norm with the
    # default grid margin (1e-3)
    from lmi_codesign.certify.robust import RobustOptions

    peak = 1.0 / (0.04 * np.sqrt(3.0 - 1.2 - 0.04 ** 2 / 4))
    target = peak * (1.0 + 2e-4)
    plants = {"q": _softening()}
    # the default margin cannot prove it, even split for the target down to tight_pieces:
    # its bound stays about margin / 2 above the norm (measured: 5.0e-4 on one piece, 4.0e-4
    # on the top piece of eight)
    rc = certify_robust(plants, _static(-0.02), "v", (1.19, 1.2), target=target)
    assert rc.certified and rc.gamma_hi > target
    ch = rc.channels[0]
    top = max(ch.pieces, key=lambda p: p.hi)
    assert top.gamma > target and len(ch.pieces) > 1
    assert top.hi - top.lo == pytest.approx((ch.hi - ch.lo) / RobustOptions().tight_pieces,
                                            rel=1e-9)
    # the search asks for a margin below the room, and proves the whole range in one covering
    res = certified_max_parameter(plants, _static(-0.02), "v", 1.19, target, steps=0, grid=2)
    assert res.status == "whole range proven" and res.value == 1.2
    step = res.steps[0]
    assert step["outcome"] == "proven" and step["coverings"] == 1
    assert step["margin"] < 2e-4 and peak <= res.certificate.gamma_hi <= target
    assert verify_robust_document(res.certificate.to_dict()).verified


def test_cli_plant_set_with_another_format_or_the_first_format_exits_2(doc, tmp_path, capsys):
    from lmi_codesign.cli import main

    plants = write_channel_plants(_PLANTS, tmp_path / "r.plants.json")
    other = tmp_path / "ordinary.json"
    other.write_text(json.dumps(fmt.seal({"format": fmt.FORMAT})))
    assert main(["verify", str(other), "--plant", str(plants)]) == 2
    assert "applies to robust certificates" in capsys.readouterr().err
    old = tmp_path / "old.json"
    old.write_text(json.dumps(_resealed(doc, lambda d: d.update(format=fmt.ROBUST_FORMAT_V1))))
    for argv in (["verify", str(old)], ["verify", str(old), "--plant", str(plants)]):
        assert main(argv) == 2
        assert "re-issue" in capsys.readouterr().err

"""The limit-certificate verifier: tampering (with a recomputed digest) is rejected, strict
JSON, CLI exit codes and the verify dispatch."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from flint import fmpq_mat

from lmi_codesign import compleib
from lmi_codesign.certify import format as fmt
from lmi_codesign.certify.limits import performance_limit
from lmi_codesign.certify.limits.verify import (loads_limit, verify_limit_document,
                                                verify_limit_file)
from lmi_codesign.cli import main
from lmi_codesign.plants import Plant


@pytest.fixture(scope="module")
def ac15_doc():
    r = performance_limit(compleib.load("AC15"))
    assert r.certified
    return r.certificate


@pytest.fixture(scope="module")
def dual_doc():
    # two channels sharing q (analytic joint value 2, see test_limits)
    D11, D12, D21 = np.diag([3.0, 1.0]), np.array([[1.0], [-1.0]]), np.array([[1.0, 1.0]])
    p = Plant.from_matrices([[-1.0]], [[0.0, 0.0]], [[0.0]], [[0.0], [0.0]], [[0.0]], D11, D12,
                            D21)
    r = performance_limit(p, [("one", ["z[0]"], ["w[0]"]), ("two", ["z[1]"], ["w[1]"])])
    assert r.certified and r.certificate["proof"]["kind"] == "dual"
    return r.certificate


def _rejected(doc) -> bool:
    try:
        return not verify_limit_document(fmt.seal(doc)).verified
    except fmt.UnreadableCertificate:
        return True


def test_accepts_untouched(ac15_doc, dual_doc):
    assert verify_limit_document(ac15_doc).verified
    assert verify_limit_document(dual_doc).verified


def test_digest_detects_any_edit(ac15_doc):
    doc = copy.deepcopy(ac15_doc)
    doc["metadata"]["estimate"] = 1.0
    rep = verify_limit_document(doc)
    assert not rep.verified and "digest" in rep.reason


def test_raised_bound_rejected(ac15_doc):
    doc = copy.deepcopy(ac15_doc)
    g = fmt.decode_float(doc["claims"]["gamma_lo_any_controller"], "g") * 1.001
    doc["claims"]["gamma_lo_any_controller"] = fmt.encode_float(g)
    doc["claims"]["gamma_lo_decimal"] = g
    assert _rejected(doc)
    doc2 = copy.deepcopy(ac15_doc)             # decimal not matching the proven value
    doc2["claims"]["gamma_lo_decimal"] = 15.0
    assert _rejected(doc2)


def test_frequency_changed_rejected(ac15_doc):
    doc = copy.deepcopy(ac15_doc)
    doc["claims"]["frequency"] = fmt.encode_float(10.0)
    assert _rejected(doc)
    doc["claims"]["frequency"] = "inf"          # feedthrough needs the method to say so
    assert _rejected(doc)


def test_channels_changed_rejected(ac15_doc, dual_doc):
    doc = copy.deepcopy(ac15_doc)
    doc["channels"][0]["z"] = doc["channels"][0]["z"][:2]
    assert _rejected(doc)
    doc = copy.deepcopy(dual_doc)
    doc["channels"][1]["name"] = "other"        # claims name the file's channels
    assert _rejected(doc)
    doc = copy.deepcopy(dual_doc)
    doc["channels"] = doc["channels"][:1]
    doc["claims"]["channels"] = ["one"]
    assert _rejected(doc)


def test_dual_data_changed_rejected(dual_doc):
    doc = copy.deepcopy(dual_doc)
    Z = doc["proof"]["Z"][1]["real"]
    Z["hex"][0] = fmt.encode_float(-fmt.decode_float(Z["hex"][0], "z"))
    assert _rejected(doc)
    doc = copy.deepcopy(dual_doc)
    doc["proof"]["merged"] = "yes"
    assert _rejected(doc)


def test_plant_changed_rejected(ac15_doc, dual_doc):
    doc = copy.deepcopy(ac15_doc)
    C1 = doc["plant"]["C1"]["hex"]
    C1[:] = [fmt.encode_float(0.5 * fmt.decode_float(x, "c")) for x in C1]
    assert _rejected(doc)
    doc = copy.deepcopy(dual_doc)
    doc["plant"]["D11"]["hex"][0] = fmt.encode_float(2.0)    # joint value drops to 1.5
    assert _rejected(doc)


def test_method_and_assumption_bound_to_the_proof(ac15_doc):
    doc = copy.deepcopy(ac15_doc)
    doc["claims"]["method"] = "dual"
    assert _rejected(doc)
    doc = copy.deepcopy(ac15_doc)
    doc["claims"]["assumption"] = "every controller whatsoever"
    assert _rejected(doc)
    doc = copy.deepcopy(ac15_doc)
    doc["integral_loops"] = [{"y": "y[0]", "u": "u[0]"}]     # dc-floor claims need method
    assert _rejected(doc)


def test_strict_json(ac15_doc):
    text = json.dumps(ac15_doc)
    dup = text[:-1] + ', "format": "lmi_codesign.limit-certificate/1"}'
    with pytest.raises(fmt.UnreadableCertificate, match="duplicate"):
        loads_limit(dup)
    with pytest.raises(fmt.UnreadableCertificate):
        loads_limit(text.replace('"certified": true', '"certified": NaN'))


def test_cli_limits_and_verify(tmp_path, capsys):
    cert = tmp_path / "lim.json"
    assert main(["limits", "--compleib", "AC15", "--json", "-o", str(cert)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"gamma_lo_any_controller", "frequency", "certificate", "method"} <= set(out)
    assert out["certificate"] == str(cert) and out["method"] == "parrott"
    assert verify_limit_file(cert).verified
    assert main(["verify", str(cert)]) == 0
    doc = json.loads(cert.read_text())
    doc["claims"]["gamma_lo_any_controller"] = fmt.encode_float(20.0)
    doc["claims"]["gamma_lo_decimal"] = 20.0
    cert.write_text(json.dumps(fmt.seal(doc)))
    assert main(["verify", str(cert)]) == 1
    cert.write_text(json.dumps(doc)[:-1] + ', "proof": {}}')      # duplicate key
    assert main(["verify", str(cert)]) == 2
    assert main(["limits", "--compleib", "PAS"]) == 1             # nothing positive to prove
    assert main(["limits", "--compleib", "AC15", "--channels", "bad"]) == 2
    assert main(["limits"]) == 2


# ---------------------------------------------------------------------- plant identity
def _ac15_file(tmp_path, plant=None):
    from lmi_codesign.io import write_plant

    path = tmp_path / "ac15_plant.json"
    write_plant(plant or compleib.load("AC15"), path)
    return path


def _scaled_outputs(doc, factor=2.0):
    """The attack of issue 21: the performance outputs z of the stored plant scaled by 2
    (C1 and D11), ``plant.name`` still AC15."""
    doc = copy.deepcopy(doc)
    for k in ("C1", "D11"):
        h = doc["plant"][k]["hex"]
        h[:] = [fmt.encode_float(factor * fmt.decode_float(x, k)) for x in h]
    return doc


def test_plant_digest_is_the_stored_plants(ac15_doc):
    from lmi_codesign.certify.certificate import plant_blocks
    from lmi_codesign.certify.verify_data import plant_digest

    digest = plant_digest(plant_blocks(compleib.load("AC15")))
    assert ac15_doc["claims"]["plant_digest"] == digest
    rep = verify_limit_document(ac15_doc)
    assert rep.verified and rep.plant_digest == digest
    assert f"plant AC15 [sha256 {digest[:16]}...]" in rep.reason


def test_scaled_plant_resealed_rejected(ac15_doc, tmp_path, capsys):
    from lmi_codesign.certify.verify_data import plant_data, plant_digest

    # the stored plant scaled, the claimed identity kept: rejected by the identity check
    doc = fmt.seal(_scaled_outputs(ac15_doc))
    rep = verify_limit_document(doc)
    assert not rep.verified and "plant_digest" in rep.reason
    assert dict(rep.checks)["claims.plant_digest is the stored plant's identity"] is False
    # the identity rewritten too: the file is now a true claim about the scaled plant, which
    # is what the verdict prints (its digest, not AC15's) -- accepted without --plant only
    doc = _scaled_outputs(ac15_doc)
    scaled = plant_digest(plant_data(doc))
    doc["claims"]["plant_digest"] = scaled
    doc = fmt.seal(doc)
    rep = verify_limit_document(doc)
    assert rep.verified and rep.plant_digest == scaled != ac15_doc["claims"]["plant_digest"]
    assert scaled[:16] in rep.reason
    cert = tmp_path / "scaled.json"
    cert.write_text(json.dumps(doc))
    plant_file = _ac15_file(tmp_path)
    assert main(["verify", str(cert)]) == 0
    capsys.readouterr()
    assert main(["verify", str(cert), "--plant", str(plant_file)]) == 1
    err = capsys.readouterr().err
    assert "another plant" in err and "block C1 differs at entry (0, 0)" in err


def test_verify_plant_option(ac15_doc, tmp_path, capsys):
    cert = tmp_path / "lim.json"
    cert.write_text(json.dumps(ac15_doc))
    assert main(["verify", str(cert), "--plant", str(_ac15_file(tmp_path))]) == 0
    assert "plant AC15 [sha256" in capsys.readouterr().out
    p = compleib.load("AC15")
    renamed = Plant.from_matrices(p.A, p.B1, p.B2, p.C1, p.C2, p.D11, p.D12, p.D21, p.D22,
                                  w=["gust", "w[1]", "w[2]", "w[3]"], name="AC15")
    other = tmp_path / "renamed"
    other.mkdir()
    assert main(["verify", str(cert), "--plant", str(_ac15_file(other, renamed))]) == 1
    assert "signals w are" in capsys.readouterr().err
    wide = Plant.from_matrices(p.A, p.B1, np.hstack([p.B2, p.B2[:, :1]]), p.C1, p.C2, p.D11,
                               np.hstack([p.D12, p.D12[:, :1]]), p.D21, name="AC15")
    third = tmp_path / "wide"
    third.mkdir()
    assert main(["verify", str(cert), "--plant", str(_ac15_file(third, wide))]) == 1
    assert "block B2 has shape (4, 2) in the certificate, (4, 3)" in capsys.readouterr().err
    assert main(["verify", str(cert), "--plant", str(tmp_path / "missing.json")]) == 2
    assert main(["verify", str(cert), "--plant", str(_ac15_file(tmp_path)),
                 "--controller", str(tmp_path / "k.json")]) == 2
    assert "bad input" in capsys.readouterr().err


def test_missing_plant_digest_unreadable(ac15_doc):
    doc = copy.deepcopy(ac15_doc)
    del doc["claims"]["plant_digest"]
    with pytest.raises(fmt.UnreadableCertificate, match="claims"):
        verify_limit_document(fmt.seal(doc))


# ---------------------------------------------------------------------- merge of controls
def _duplicated(p: Plant) -> Plant:
    """``p`` with a third control acting through the first one's column (u[2] = u[0] in B2,
    D12, D22) and a fourth measurement reading the first one's row: its closed-loop set is
    ``p``'s (a controller of one is a controller of the other)."""
    B2, D12 = np.hstack([p.B2, p.B2[:, :1]]), np.hstack([p.D12, p.D12[:, :1]])
    D22 = np.hstack([p.D22, p.D22[:, :1]])
    return Plant.from_matrices(p.A, p.B1, B2, p.C1, np.vstack([p.C2, p.C2[:1]]), p.D11, D12,
                               np.vstack([p.D21, p.D21[:1]]), np.vstack([D22, D22[:1]]),
                               name=f"{p.name}-dup")


@pytest.fixture(scope="module")
def dup_doc():
    r = performance_limit(_duplicated(compleib.load("AC15")))
    assert r.certified, r.reason
    return r.certificate


def test_merge_stored_and_checked(dup_doc):
    m = dup_doc["proof"]["merge"]
    assert m["u"] == [0, 1] and m["y"] == [0, 1, 2]
    assert m["u_coef"]["rational"] == ["1", "0", "1", "0", "1", "0"]   # u[2] = 1 * u[0]
    rep = verify_limit_document(dup_doc)
    assert rep.verified
    assert dict(rep.checks)["merge of controls / measurements exact"] is True


def test_wrong_merge_rejected(dup_doc, ac15_doc):
    doc = copy.deepcopy(dup_doc)            # a basis column swapped for another control's
    doc["proof"]["merge"]["u"] = [0, 2]
    assert not verify_limit_document(fmt.seal(doc)).verified
    doc = copy.deepcopy(dup_doc)            # wrong coefficient: u[2] = 2 u[0] claimed
    doc["proof"]["merge"]["u_coef"]["rational"][2] = "2"
    rep = verify_limit_document(fmt.seal(doc))
    assert not rep.verified and "wrong merge" in rep.reason and "P12" in rep.reason
    doc = copy.deepcopy(dup_doc)            # the duplicated measurement's row of G altered
    doc["proof"]["merge"]["y_coef"]["rational"][9] = "0"
    rep = verify_limit_document(fmt.seal(doc))
    assert not rep.verified and "P21" in rep.reason
    # dropping an independent control from AC15's basis would enlarge the projector's
    # complement (a larger, false bound): the exact check refuses it
    doc = copy.deepcopy(ac15_doc)
    doc["proof"]["merge"]["u"] = [0]
    doc["proof"]["merge"]["u_coef"] = fmt.encode_rational_matrix(fmpq_mat([[1, 0]]))
    rep = verify_limit_document(fmt.seal(doc))
    assert not rep.verified and "do not span the range of P12" in rep.reason
    doc = copy.deepcopy(dup_doc)
    doc["proof"]["merge"]["u"] = [0, "1"]
    with pytest.raises(fmt.UnreadableCertificate, match="merge.u"):
        verify_limit_document(fmt.seal(doc))


def test_reproven_scaled_plant_names_its_own_identity(ac15_doc):
    """The attack as reported: AC15's outputs scaled by 2, re-proven under the name AC15. The
    limit (2 x 14.85 = 29.71, twice AC15's) is true of the scaled plant; its certificate now
    says which plant that is, and checking it against the real AC15 rejects it."""
    from lmi_codesign.certify.certificate import plant_blocks

    p = compleib.load("AC15")
    scaled = Plant.from_matrices(p.A, p.B1, p.B2, 2 * p.C1, p.C2, 2 * p.D11, 2 * p.D12, p.D21,
                                 p.D22, name="AC15")
    r = performance_limit(scaled)
    assert r.certified and r.gamma_lo_any_controller > 29.7
    doc = r.certificate
    assert doc["claims"]["plant_digest"] != ac15_doc["claims"]["plant_digest"]
    assert verify_limit_document(doc, plant=plant_blocks(scaled)).verified
    rep = verify_limit_document(doc, plant=plant_blocks(p))
    assert not rep.verified and "another plant" in rep.reason and "block C1" in rep.reason

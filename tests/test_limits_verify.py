"""The limit-certificate verifier: tampering (with a recomputed digest) is rejected, strict
JSON, CLI exit codes and the verify dispatch."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from lmi_codesign import compleib
from lmi_codesign.certify import format as fmt
from lmi_codesign.certify.limits import performance_limit
from lmi_codesign.certify.verify_limits import (loads_limit, verify_limit_document,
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

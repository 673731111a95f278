"""``lmi-codesign certify`` and ``lmi-codesign verify`` end to end (exit codes, files, JSON)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.io

from lmi_codesign import compleib
from lmi_codesign.cli import main
from lmi_codesign.io import write_controller, write_plant

from _certify_helpers import lqg_controller


@pytest.fixture(scope="module")
def ac15_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("ac15")
    plant = compleib.load("AC15")
    K = lqg_controller(plant)
    write_plant(plant, d / "ac15.json")
    write_controller(K, d / "ac15_controller.json")
    return d, plant, K


def test_done_when_ac15(ac15_files, capsys):
    """COMPleib AC15 + stabilizing controller: verified interval meeting 1e-6, a certificate
    that verify accepts, and a copy with one digit of P changed that verify rejects."""
    d, _, _ = ac15_files
    cert = d / "ac15.cert.json"
    code = main(["certify", str(d / "ac15.json"), str(d / "ac15_controller.json"), "-o",
                 str(cert), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["certified"] is True and out["stable"] is True
    assert out["gamma_lo"] <= out["gamma_hi"] and out["gamma_hi"] / out["gamma_lo"] - 1 <= 1e-6
    assert out["certificate"] == str(cert) and out["peak_frequency"] > 0
    assert main(["verify", str(cert)]) == 0
    assert "verified" in capsys.readouterr().out
    # one digit of P changed
    doc = json.loads(cert.read_text())
    entry = doc["upper_bound"]["P_terms"][0]["hex"][0]
    i = next(k for k, ch in enumerate(entry) if ch.isdigit() and k > 4)
    doc["upper_bound"]["P_terms"][0]["hex"][0] = (entry[:i] + ("3" if entry[i] != "3" else "4")
                                                  + entry[i + 1:])
    bad = d / "ac15_tampered.cert.json"
    bad.write_text(json.dumps(doc))
    assert main(["verify", str(bad)]) == 1
    assert "modified" in capsys.readouterr().err
    # the certificate is about the user's files
    assert main(["verify", str(cert), "--plant", str(d / "ac15.json"), "--controller",
                 str(d / "ac15_controller.json")]) == 0


def test_human_summary_and_default_path(ac15_files, capsys, monkeypatch, tmp_path):
    d, _, _ = ac15_files
    monkeypatch.chdir(tmp_path)
    assert main(["certify", str(d / "ac15.json"), str(d / "ac15_controller.json")]) == 0
    out = capsys.readouterr().out
    assert "certified" in out and "rad/s" in out and "stable      yes" in out
    assert (tmp_path / "ac15.cert.json").exists()


def test_example_needs_no_files(capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    assert main(["certify", "--example", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["certified"] and out["gamma_hi"] / out["gamma_lo"] - 1 <= 1e-6
    assert main(["verify", out["certificate"]]) == 0


def test_mat_inputs_and_ssdata_form(ac15_files, tmp_path, capsys):
    _, plant, K = ac15_files
    s = plant.system
    scipy.io.savemat(tmp_path / "p.mat", {"A": s.A, "B": s.B, "C": s.C, "D": s.D, "nw": 4.0,
                                          "nu": 2.0, "nz": 6.0, "ny": 3.0})
    scipy.io.savemat(tmp_path / "k.mat", {"a": K.A, "b": K.B, "c": K.C, "d": K.D})
    code = main(["certify", str(tmp_path / "p.mat"), str(tmp_path / "k.mat"), "--json",
                 "--no-certificate"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["certified"] and out["certificate"] is None


def test_unstable_loop_exit_1(ac15_files, tmp_path, capsys):
    d, plant, _ = ac15_files
    # a destabilizing static gain (positive feedback, large)
    (tmp_path / "k.json").write_text(json.dumps({"d": (50.0 * np.ones((2, 3))).tolist()}))
    code = main(["certify", str(d / "ac15.json"), str(tmp_path / "k.json"), "--json", "-o",
                 str(tmp_path / "never.json")])
    out = json.loads(capsys.readouterr().out)
    assert code == 1 and out["certified"] is False and out["stable"] is False
    assert out["gamma_hi"] is None and out["certificate"] is None
    assert not (tmp_path / "never.json").exists()


def test_bad_inputs_exit_2(ac15_files, tmp_path, capsys):
    d, _, _ = ac15_files
    (tmp_path / "nan.json").write_text('{"d": [[NaN, 0, 0], [0, 0, 0]]}')
    assert main(["certify", str(d / "ac15.json"), str(tmp_path / "nan.json")]) == 2
    (tmp_path / "wrong.json").write_text('{"d": [[1, 0], [0, 0]]}')
    assert main(["certify", str(d / "ac15.json"), str(tmp_path / "wrong.json")]) == 2
    assert main(["certify", str(tmp_path / "missing.json"), str(tmp_path / "wrong.json")]) == 2
    assert main(["certify"]) == 2
    assert "bad input" in capsys.readouterr().err


def test_verify_unreadable_exit_2(tmp_path, capsys):
    (tmp_path / "x.json").write_text("{")
    assert main(["verify", str(tmp_path / "x.json")]) == 2
    assert main(["verify", str(tmp_path / "none.json")]) == 2
    assert "unreadable" in capsys.readouterr().err


def test_verify_other_plant_exit_1(ac15_files, tmp_path, capsys):
    d, _, _ = ac15_files
    cert = tmp_path / "c.json"
    assert main(["certify", str(d / "ac15.json"), str(d / "ac15_controller.json"), "-o",
                 str(cert)]) == 0
    other = compleib.load("AC16")
    write_plant(other, tmp_path / "ac16.json")
    assert main(["verify", str(cert), "--plant", str(tmp_path / "ac16.json")]) == 1
    assert "another plant" in capsys.readouterr().err

"""Robust (parameter-interval) certificates: analytic cases, soundness, independent verification.

References are analytic: for ``x' = -(a + s delta) x + w, z = x`` the norm is
``1 / (a + s delta)``, so its supremum over an interval is known exactly; for the lightly damped
oscillator the supremum is evaluated on a dense parameter grid in floating point, which is a
lower estimate of the true supremum (the certified upper bound must lie above it).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from lmi_codesign.certify import format as fmt
from lmi_codesign.certify.robust import RobustOptions, certify_robust
from lmi_codesign.certify.robust.verify import verify_robust_document, verify_robust_file
from lmi_codesign.errors import CertificationError, ChannelError, StructureError
from lmi_codesign.norms import hinf_norm
from lmi_codesign.plants import Plant, PlantParameter
from lmi_codesign.systems import System


def _static(d: float) -> System:
    return System(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[d]]),
                  ["y"], ["u"], name="K")


def _first_order(a0: float = 2.0, s: float = 1.0) -> Plant:
    # x' = -(a0 + s delta) x + w + u, z = y = x; parameter loop w_d = delta z_d, z_d = x
    A = np.array([[-a0]])
    B = np.array([[-s, 1.0, 1.0]])
    C = np.ones((3, 1))
    sys = System(A, B, C, np.zeros((3, 3)), ["wd", "w", "u"], ["zd", "z", "y"])
    par = PlantParameter("a", a0, s, ("wd",), ("zd",), unit="1/s")
    return Plant(sys, ("w",), ("u",), ("z",), ("y",), ("wd",), ("zd",), (par,))


def _oscillator(k0: float = 1.0, s: float = 0.2, zeta: float = 0.05) -> Plant:
    # q'' + 2 zeta q' + (k0 + s delta) q = w + u; z = q, y = q'; w_d = delta z_d, z_d = -s q
    A = np.array([[0.0, 1.0], [-k0, -2 * zeta]])
    B = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    C = np.array([[-s, 0.0], [1.0, 0.0], [0.0, 1.0]])
    sys = System(A, B, C, np.zeros((3, 3)), ["wd", "w", "u"], ["zd", "z", "y"])
    par = PlantParameter("k", k0, s, ("wd",), ("zd",))
    return Plant(sys, ("w",), ("u",), ("z",), ("y",), ("wd",), ("zd",), (par,))


def _grid_sup(plant: Plant, K: System, lo: float, hi: float, n: int = 401) -> float:
    p = plant.parameters[0]
    return max(hinf_norm(plant.with_parameters({p.name: v}).closed_loop(K)).value
               for v in np.linspace(lo, hi, n))


def test_first_order_interval_is_tight_and_verifies(tmp_path):
    rc = certify_robust({"ch": _first_order()}, _static(-0.5), "a", (1.0, 3.0))
    true = 1.0 / (1.0 + 0.5)   # sup at a = 1 (analytic)
    assert rc.certified
    assert rc.gamma_lo <= true <= rc.gamma_hi
    assert rc.gamma_hi <= true * (1 + 1e-3)
    path = rc.write(tmp_path / "robust.json")
    rep = verify_robust_file(path)
    assert rep.verified, rep.reason
    assert rep.gamma_hi == rc.gamma_hi


def test_oscillator_covering_is_sound_and_close(tmp_path):
    plant, K = _oscillator(), _static(-0.3)   # velocity feedback adds damping
    rc = certify_robust([("q", plant)], K, "k", (0.8, 1.2),
                        options=RobustOptions(split_tol=0.01))
    ref = _grid_sup(plant, K, 0.8, 1.2)
    assert rc.certified
    assert rc.gamma_hi >= ref * (1 - 1e-9)
    assert rc.gamma_lo <= ref * (1 + 1e-9)
    assert rc.gamma_hi <= ref * 1.05
    rep = verify_robust_document(rc.to_dict())
    assert rep.verified, rep.reason


def test_unstable_inside_the_interval_is_not_certified():
    # stiffness k0 + s delta = 1 + 2 delta < 0 for delta < -1/2: unstable part of the interval
    plant = _oscillator(k0=1.0, s=2.0, zeta=0.05)
    rc = certify_robust({"q": plant}, _static(-0.3), "k", (-1.0, 3.0),
                        options=RobustOptions(max_pieces=16, time_limit=60))
    assert not rc.certified
    assert rc.gamma_hi is None
    with pytest.raises(CertificationError, match="not certified"):
        rc.to_dict()


def _resealed(doc: dict, edit) -> dict:
    doc = json.loads(json.dumps(doc))
    edit(doc)
    doc.pop("digest", None)
    return fmt.seal(doc)


def test_verifier_rejects_edits_and_false_claims():
    rc = certify_robust({"ch": _first_order()}, _static(-0.5), "a", (1.0, 3.0))
    doc = rc.to_dict()
    assert verify_robust_document(doc).verified
    # any edit without re-sealing: digest
    raw = json.loads(json.dumps(doc))
    raw["claims"]["gamma_hi"] = fmt.encode_float(0.5)
    assert "digest" in verify_robust_document(raw).reason
    # re-sealed false claim: a smaller bound on the piece
    low = fmt.encode_float(0.6)

    def smaller(d):
        d["channels"][0]["pieces"][0]["gamma"] = low
        d["claims"]["gamma_hi"] = low
        d["claims"]["gamma_lo"] = fmt.encode_float(0.5)

    rep = verify_robust_document(_resealed(doc, smaller))
    assert not rep.verified and "not proven" in rep.reason
    # re-sealed wider interval than the pieces cover
    half = certify_robust({"ch": _first_order()}, _static(-0.5), "a", (1.5, 2.5)).to_dict()
    assert verify_robust_document(half).verified
    rep = verify_robust_document(_resealed(
        half, lambda d: d["claims"].update(delta_hi=fmt.encode_float(1.0))))
    assert not rep.verified and "do not cover" in rep.reason
    # re-sealed plant change (faster pole): the P no longer proves the inequality or the loop
    def plant_edit(d):
        d["channels"][0]["plant"]["A"]["hex"][0] = fmt.encode_float(-1.0)

    assert not verify_robust_document(_resealed(doc, plant_edit)).verified
    # a lower bound above what the loop reaches
    def lower_edit(d):
        d["channels"][0]["lower_bounds"][0]["gamma"] = fmt.encode_float(0.7)
        d["claims"]["gamma_lo"] = fmt.encode_float(0.7)

    rep = verify_robust_document(_resealed(doc, lower_edit))
    assert not rep.verified


def test_bad_inputs_get_named_errors():
    plant = _first_order()
    with pytest.raises(ChannelError, match="outside its declared range"):
        certify_robust({"ch": plant}, _static(-0.5), "a", (0.5, 3.0))
    with pytest.raises(ChannelError, match="exactly the parameter"):
        certify_robust({"ch": plant}, _static(-0.5), "b", (1.0, 3.0))
    with pytest.raises(ChannelError, match="lo <= hi"):
        certify_robust({"ch": plant}, _static(-0.5), "a", (3.0, 1.0))
    with pytest.raises(Exception, match="max_pieces"):
        RobustOptions(max_pieces=0)
    for bad in (0.0, 1.0, -1e-3, float("nan"), True, "1e-3"):
        with pytest.raises(StructureError, match="margin must be in"):
            RobustOptions(margin=bad)


def test_cli_verify_dispatches_robust_certificates(tmp_path, capsys):
    from lmi_codesign.cli import main

    rc = certify_robust({"ch": _first_order()}, _static(-0.5), "a", (1.0, 3.0))
    path = rc.write(tmp_path / "r.json")
    assert main(["verify", str(path)]) == 0
    assert "for every a in [1.0, 3.0]" in capsys.readouterr().out
    doc = json.loads(path.read_text())
    doc["channels"][0]["pieces"][0]["gamma"] = fmt.encode_float(0.6)
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path)]) == 1

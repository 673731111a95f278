"""Issue 14: every readable field of a certificate is bound to the proof, or outside the claims.

Each case tampers with a genuine certificate and *recomputes the digest* (an attacker can always
do that: the digest is unkeyed), so only the verifier's checks stand between the edit and a
file that verifies. Before the fix, every case below verified (exit 0). Also: duplicate JSON
keys, the exit codes of unreadable files (2) against rejected ones (1), and the import
isolation of both verifiers, checked in a fresh interpreter.
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys

import numpy as np
import pytest

from lmi_codesign.certify import format as fmt
from lmi_codesign.certify.example import example_ac15
from lmi_codesign.certify.robust import certify_robust
from lmi_codesign.certify.certificate import certify
from lmi_codesign.certify.verify import verify_document
from lmi_codesign.certify.robust.verify import verify_robust_document
from lmi_codesign.cli import main
from lmi_codesign.plants import Plant, PlantParameter
from lmi_codesign.systems import System


@pytest.fixture(scope="module")
def genuine():
    plant, K = example_ac15()
    cert = certify(plant, K)
    assert cert.certified
    doc = cert.to_dict()
    assert verify_document(doc).verified
    return doc


def _first_order() -> tuple[Plant, System]:
    # x' = -(2 + delta) x + w + u, z = y = x (the analytic case of test_robust_certify)
    sys_ = System([[-2.0]], [[-1.0, 1.0, 1.0]], np.ones((3, 1)), np.zeros((3, 3)),
                  ["wd", "w", "u"], ["zd", "z", "y"])
    par = PlantParameter("a", 2.0, 1.0, ("wd",), ("zd",), unit="1/s")
    plant = Plant(sys_, ("w",), ("u",), ("z",), ("y",), ("wd",), ("zd",), (par,))
    K = System(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[-0.5]], ["y"], ["u"],
               name="K")
    return plant, K


@pytest.fixture(scope="module")
def robust_doc():
    plant, K = _first_order()
    rc = certify_robust({"ch": plant}, K, "a", (1.0, 3.0))
    doc = rc.to_dict()
    assert verify_robust_document(doc).verified
    return doc


def _scaled(h: str, f: float) -> str:
    return fmt.encode_float(fmt.decode_float(h, "x") * f)


def _tampered(doc, edit):
    d = copy.deepcopy(doc)
    edit(d)
    return fmt.seal(d)   # digest recomputed: only the checks can catch the edit


# (name, edit, words expected in the rejection) -- each verified before the fix
CASES = [
    ("gamma_hi_decimal halved",
     lambda d: d["claims"].update(gamma_hi_decimal=repr(float(d["claims"]["gamma_hi_decimal"])
                                                        / 2)), "gamma_hi_decimal"),
    ("gamma_lo_decimal doubled",
     lambda d: d["claims"].update(gamma_lo_decimal=repr(float(d["claims"]["gamma_lo_decimal"])
                                                        * 2)), "gamma_lo_decimal"),
    ("decimal in another spelling of the same value",
     lambda d: d["claims"].update(gamma_hi_decimal=d["claims"]["gamma_hi_decimal"] + "0"),
     "gamma_hi_decimal"),
    ("peak_frequency 123.0",
     lambda d: d["claims"].update(peak_frequency=fmt.encode_float(123.0)), "peak_frequency"),
    ("closed_loop.inputs renamed",
     lambda d: d["closed_loop"].update(inputs=[f"q{i}" for i in range(4)]), "plant's w/z"),
    ("closed_loop.outputs permuted",
     lambda d: d["closed_loop"].update(outputs=d["closed_loop"]["outputs"][::-1]),
     "plant's w/z"),
    ("metadata.tightness '0.0'",
     lambda d: d["metadata"].update(tightness="0.0"), "metadata.tightness"),
    ("metadata.method other than the proof's",
     lambda d: d["metadata"].update(method="lmi"), "metadata.method"),
    ("upper_bound.inequality restated",
     lambda d: d["upper_bound"].update(inequality="||G||_inf <= gamma_hi / 2"),
     "inequality"),
    ("lower_bound.statement restated",
     lambda d: d["lower_bound"].update(statement="gamma_lo = ||G||_inf"), "statement"),
]


@pytest.mark.parametrize("name,edit,words", CASES, ids=[c[0] for c in CASES])
def test_readable_field_edit_is_rejected(genuine, name, edit, words):
    rep = verify_document(_tampered(genuine, edit))
    assert not rep.verified and rep.reason.startswith("inconsistent claims") and words in \
        rep.reason, rep.reason


# malformed readable fields: unreadable (exit 2), whatever the digest says
UNREADABLE = [
    ("closed_loop.outputs replaced by integers",
     lambda d: d["closed_loop"].update(outputs=list(range(6))), "closed_loop.outputs"),
    ("closed_loop.inputs deleted", lambda d: d["closed_loop"].pop("inputs"), "inputs"),
    ("an extra claim", lambda d: d["claims"].update(gamma_true="0x1.0p+0"), "gamma_true"),
    ("an extra top-level member", lambda d: d.update(note="gamma <= 1"), "note"),
    ("decimal claim as a number", lambda d: d["claims"].update(gamma_hi_decimal=15.38),
     "gamma_hi_decimal"),
    ("plant name not a string", lambda d: d["plant"].update(name=["x"]), "plant.name"),
    ("metadata not an object", lambda d: d.update(metadata=[1]), "metadata"),
    ("rows as a float", lambda d: d["closed_loop"]["A"].update(rows=4.0), "rows"),
    ("rows as a boolean", lambda d: d["plant"]["D22"].update(rows=True), "rows"),
]


@pytest.mark.parametrize("name,edit,words", UNREADABLE, ids=[c[0] for c in UNREADABLE])
def test_malformed_field_is_unreadable(genuine, name, edit, words):
    with pytest.raises(fmt.UnreadableCertificate, match=words):
        verify_document(_tampered(genuine, edit))


def test_metadata_outside_the_claims_may_say_anything(genuine):
    # documented as provenance, not claims: a changed value (with a new digest) still verifies
    doc = _tampered(genuine, lambda d: d["metadata"].update(created="1970-01-01T00:00:00",
                                                            gamma_estimate="1.0"))
    assert verify_document(doc).verified


def test_duplicate_claims_key_is_unreadable(genuine, tmp_path, capsys):
    text = json.dumps(genuine)
    forged = '{"claims": {"gamma_lo": "0x1.0p+0", "gamma_hi": "0x1.0p+1"}, ' + text[1:]
    p = tmp_path / "dup.json"
    p.write_text(forged)
    with pytest.raises(fmt.UnreadableCertificate, match="duplicate key 'claims'"):
        fmt.load(p)
    assert main(["verify", str(p)]) == 2
    assert "duplicate key" in capsys.readouterr().err


def test_exit_codes_unreadable_2_rejected_1(genuine, tmp_path, capsys):
    nodigest = copy.deepcopy(genuine)
    del nodigest["digest"]
    (tmp_path / "nodigest.json").write_text(json.dumps(nodigest))
    (tmp_path / "garbage.json").write_text(json.dumps(
        {"format": fmt.ROBUST_FORMAT, "claims": 3, "digest": {"algorithm": "sha256",
                                                             "value": "0" * 64}}))
    (tmp_path / "garbage2.json").write_text(json.dumps({"format": fmt.ROBUST_FORMAT,
                                                        "claims": 3}))
    edited = copy.deepcopy(genuine)
    edited["metadata"]["created"] = "2000-01-01"       # well formed, digest stale
    (tmp_path / "edited.json").write_text(json.dumps(edited))
    assert main(["verify", str(tmp_path / "nodigest.json")]) == 2
    assert main(["verify", str(tmp_path / "garbage.json")]) == 2
    assert main(["verify", str(tmp_path / "garbage2.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("unreadable certificate") == 3 and "modified" not in err
    assert main(["verify", str(tmp_path / "edited.json")]) == 1
    assert "modified after issue" in capsys.readouterr().err


# ---------------------------------------------------------------------- robust format
ROBUST_CASES = [
    ("channel gamma_hi below its pieces",
     lambda d: d["channels"][0].update(gamma_hi=_scaled(d["channels"][0]["gamma_hi"], 0.5)),
     "channel ch"),
    ("channel gamma_lo above its samples",
     lambda d: d["channels"][0].update(gamma_lo=_scaled(d["channels"][0]["gamma_lo"], 2.0)),
     "channel ch"),
    ("gamma_hi_decimal halved",
     lambda d: d["claims"].update(gamma_hi_decimal=repr(float(d["claims"]["gamma_hi_decimal"])
                                                        / 2)), "gamma_hi_decimal"),
    ("value range widened",
     lambda d: d["claims"].update(value_range_decimal=["0.5", "3.0"]), "value_range_decimal"),
    ("statement restated", lambda d: d["claims"].update(statement="for every a > 0"),
     "statement"),
    ("claimed gamma_lo below the proven samples (weaker, but not the proven value)",
     lambda d: d["claims"].update(gamma_lo=_scaled(d["claims"]["gamma_lo"], 0.5)),
     "gamma_lo"),
    ("inequality restated", lambda d: d.update(inequality="none"), "inequality"),
]


@pytest.mark.parametrize("name,edit,words", ROBUST_CASES, ids=[c[0] for c in ROBUST_CASES])
def test_robust_readable_field_edit_is_rejected(robust_doc, name, edit, words):
    rep = verify_robust_document(_tampered(robust_doc, edit))
    assert not rep.verified and words in rep.reason, rep.reason


@pytest.mark.parametrize("edit,words", [
    (lambda d: d["channels"][0].pop("gamma_lo"), "gamma_lo"),
    (lambda d: d["parameter"].update(unit=3), "parameter.unit"),
    (lambda d: d["channels"][0]["pieces"][0].update(note="x"), "note"),
    (lambda d: d.pop("digest"), "digest"),
])
def test_robust_malformed_is_unreadable(robust_doc, edit, words):
    d = copy.deepcopy(robust_doc)
    edit(d)
    if "digest" in d:
        d = fmt.seal(d)
    with pytest.raises(fmt.UnreadableCertificate, match=words):
        verify_robust_document(d)


# ---------------------------------------------------------------------- import isolation
# each verifier with its own exact modules (a proof kind's package __init__ loads its names
# lazily, so importing its verifier runs only that light __init__)
OWN_MODULES = {
    "lmi_codesign.certify.verify": set(),
    "lmi_codesign.certify.robust.verify": {"lmi_codesign.certify.robust",
                                           "lmi_codesign.certify.robust.verify",
                                           "lmi_codesign.certify.robust.exact"},
    "lmi_codesign.certify.limits.verify": {"lmi_codesign.certify.limits",
                                           "lmi_codesign.certify.limits.verify",
                                           "lmi_codesign.certify.limits.exact",
                                           "lmi_codesign.certify.limits.rank"},
    # the full-order verifiers reuse the limit verifier's plant comparison
    "lmi_codesign.certify.fullorder.verify": {"lmi_codesign.certify.fullorder",
                                              "lmi_codesign.certify.fullorder.verify",
                                              "lmi_codesign.certify.fullorder.dual_exact",
                                              "lmi_codesign.certify.fullorder.verify_common",
                                              "lmi_codesign.certify.fullorder.verify_riccati",
                                              "lmi_codesign.certify.fullorder.riccati_exact",
                                              "lmi_codesign.certify.limits",
                                              "lmi_codesign.certify.limits.verify",
                                              "lmi_codesign.certify.limits.exact",
                                              "lmi_codesign.certify.limits.rank"},
    "lmi_codesign.certify.fullorder.verify_riccati": {
        "lmi_codesign.certify.fullorder", "lmi_codesign.certify.fullorder.verify_riccati",
        "lmi_codesign.certify.fullorder.riccati_exact",
        "lmi_codesign.certify.fullorder.dual_exact",
        "lmi_codesign.certify.fullorder.verify_common", "lmi_codesign.certify.limits",
        "lmi_codesign.certify.limits.verify", "lmi_codesign.certify.limits.exact",
        "lmi_codesign.certify.limits.rank"},
    "lmi_codesign.certify.fullorder.verify_multi": {
        "lmi_codesign.certify.fullorder", "lmi_codesign.certify.fullorder.verify",
        "lmi_codesign.certify.fullorder.verify_multi", "lmi_codesign.certify.fullorder.dual_exact",
        "lmi_codesign.certify.fullorder.verify_common",
        "lmi_codesign.certify.fullorder.verify_riccati",
        "lmi_codesign.certify.fullorder.riccati_exact",
        "lmi_codesign.certify.limits", "lmi_codesign.certify.limits.verify",
        "lmi_codesign.certify.limits.exact", "lmi_codesign.certify.limits.rank"},
}


@pytest.mark.parametrize("module", sorted(OWN_MODULES))
def test_verifier_process_loads_only_numpy_flint_and_verifier_modules(module):
    code = (f"import sys, {module}; "
            "top = sorted({m.split('.')[0] for m in sys.modules} & {'scipy', 'cvxpy', "
            "'matplotlib', 'control', 'clarabel', 'osqp', 'numpy', 'flint'}); "
            "own = sorted(m for m in sys.modules if m.startswith('lmi_codesign')); "
            "print(top); print(own)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    top, own = (eval(line) for line in r.stdout.strip().splitlines())  # noqa: S307 - own output
    assert top == ["flint", "numpy"], top
    # lmi_codesign._lazy: the packages' lazy-name helper (standard library only)
    allowed = {"lmi_codesign", "lmi_codesign._lazy", "lmi_codesign.errors",
               "lmi_codesign.strictread",
               "lmi_codesign.certify", "lmi_codesign.certify.exact",
               "lmi_codesign.certify.format", "lmi_codesign.certify.verify",
               "lmi_codesign.certify.verify_data"} | OWN_MODULES[module]
    assert set(own) <= allowed, sorted(set(own) - allowed)


def test_robust_certificate_with_a_dynamic_controller_verifies():
    # the pieces' P are of the closed loop's order (plant + controller states), checked when
    # the document is decoded
    plant, _ = _first_order()
    K = System([[-10.0]], [[1.0]], [[-5.0]], [[0.0]], ["y"], ["u"], name="K_lag")
    rc = certify_robust({"ch": plant}, K, "a", (1.0, 3.0))
    doc = rc.to_dict()
    piece = doc["channels"][0]["pieces"][0]
    n = 2                                        # plant + controller states
    if piece.get("method") == "dg-multiplier":   # plus two copies of the multiplier basis
        m = piece["multiplier"]
        n += 2 * doc["channels"][0]["parameter_channels"] * m["order"] * len(m["poles"])
    assert piece["P_terms"][0]["rows"] == n
    assert verify_robust_document(doc).verified

"""The independent verifier: acceptance, integrity (any edit rejected), soundness (forged claims
rejected even with a recomputed digest), unreadable files, and its import isolation."""

from __future__ import annotations

import ast
import copy
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lmi_codesign import compleib
from lmi_codesign.certify import certify, system_certificate
from lmi_codesign.certify import format as fmt
from lmi_codesign.certify.certificate import controller_blocks, plant_blocks
from lmi_codesign.certify.verify import verify_document, verify_file
from lmi_codesign.errors import CertificationError
from lmi_codesign.systems import System

from _certify_helpers import lqg_controller, second_order

VERIFY_PY = Path(__file__).resolve().parents[1] / "lmi_codesign" / "certify" / "verify.py"


@pytest.fixture(scope="module")
def ac15():
    plant = compleib.load("AC15")
    K = lqg_controller(plant)
    cert = certify(plant, K)
    assert cert.certified
    return plant, K, cert.to_dict()


def _resealed(doc):
    return fmt.seal(doc)


def _forged(doc, lo: str | None = None, hi: str | None = None):
    """Claims set to ``lo``/``hi`` (hex) everywhere a reader sees them -- the hex claims, the
    proofs' levels, the decimal renderings, the tightness -- then resealed: only the proofs can
    tell such a forgery from a genuine certificate."""
    c = doc["claims"]
    if hi is not None:
        c["gamma_hi"] = doc["upper_bound"]["gamma"] = hi
    if lo is not None:
        c["gamma_lo"] = doc["lower_bound"]["gamma"] = lo
    flo, fhi = fmt.decode_float(c["gamma_lo"], "lo"), fmt.decode_float(c["gamma_hi"], "hi")
    c["gamma_lo_decimal"], c["gamma_hi_decimal"] = fmt.decimal(flo), fmt.decimal(fhi)
    doc["metadata"]["tightness"] = fmt.decimal(fhi / flo - 1.0) if flo > 0 else None
    return fmt.seal(doc)


def _hex_scaled(h: str, factor: float) -> str:
    return fmt.encode_float(fmt.decode_float(h, "x") * factor)


def test_genuine_certificate_verifies(ac15, tmp_path):
    plant, K, doc = ac15
    path = tmp_path / "c.json"
    path.write_text(json.dumps(doc))
    rep = verify_file(path)
    assert rep.verified, rep.reason
    assert rep.stable is True and rep.gamma_lo <= rep.gamma_hi
    names = [c[0] for c in rep.checks]
    assert "closed loop re-derived from plant and controller" in names and all(
        ok for _, ok in rep.checks)
    # against the user's own files
    rep = verify_document(doc, plant=plant_blocks(plant), controller=controller_blocks(K))
    assert rep.verified, rep.reason


def test_system_certificate_verifies():
    doc = system_certificate(second_order(3.0, 1e-3)).to_dict()
    assert doc["plant"] is None
    assert verify_document(doc).verified


def test_uncertified_result_cannot_be_written():
    unstable = System([[1.0]], [[1.0]], [[1.0]], [[0.0]])
    cert = system_certificate(unstable)
    assert not cert.certified
    with pytest.raises(CertificationError):
        cert.to_dict()


# ------------------------------------------------------------------ integrity
def _first_digit_changed(s: str) -> str:
    """One digit of a hex float, a rational or a decimal changed, keeping the canonical form
    (a well-formed document whose content changed after issue, not a malformed one)."""
    if "0x" in s:
        if float.fromhex(s) == 0.0:
            return (5e-324).hex()
        head, _, exp = s.partition("p")
        last = head[-1]
        return head[:-1] + ("3" if last != "3" else "5") + "p" + exp
    if "/" in s or s.lstrip("-").isdigit():
        from flint import fmpq

        num, _, den = s.partition("/")
        q = fmpq(int(num), int(den or 1))
        return str(q + fmpq(1, int(den or 1)))
    for i, ch in enumerate(s):
        if ch.isdigit():
            return s[:i] + ("1" if ch != "1" else "2") + s[i + 1:]
    raise AssertionError(s)


@pytest.mark.parametrize("where", ["P", "plant", "controller", "gamma_hi", "gamma_lo",
                                   "closed_loop", "metadata"])
def test_one_changed_digit_is_rejected(ac15, where):
    doc = copy.deepcopy(ac15[2])
    if where == "P":
        e = doc["upper_bound"]["P_terms"][0]["hex"]
        e[1] = _first_digit_changed(e[1])
    elif where == "plant":
        e = doc["plant"]["A"]["hex"]
        e[0] = _first_digit_changed(e[0])
    elif where == "controller":
        e = doc["controller"]["d"]["hex"]
        e[0] = _first_digit_changed(e[0])
    elif where in ("gamma_hi", "gamma_lo"):
        doc["claims"][where] = _first_digit_changed(doc["claims"][where])
    elif where == "closed_loop":
        e = doc["closed_loop"]["A"]["rational"]
        e[0] = _first_digit_changed(e[0])
    else:
        doc["metadata"]["time_s"] = _first_digit_changed(doc["metadata"]["time_s"])
    rep = verify_document(doc)
    assert not rep.verified and "modified" in rep.reason


def test_missing_or_malformed_digest_is_unreadable(ac15):
    # not "modified after issue" (exit 1) but not a certificate as issued (exit 2)
    doc = copy.deepcopy(ac15[2])
    del doc["digest"]
    with pytest.raises(fmt.UnreadableCertificate, match="no 'digest' member"):
        verify_document(doc)
    for bad in ({"algorithm": "md5", "value": "0" * 64}, {"algorithm": "sha256", "value": 1},
                {"algorithm": "sha256"}, "abc"):
        doc["digest"] = bad
        with pytest.raises(fmt.UnreadableCertificate, match="digest"):
            verify_document(doc)


# ------------------------------------------------------------------ soundness
def test_forged_gamma_hi_below_norm_rejected(ac15):
    doc = copy.deepcopy(ac15[2])
    low = _hex_scaled(doc["claims"]["gamma_lo"], 0.999)
    rep = verify_document(_forged(doc, lo=_hex_scaled(low, 0.5), hi=low))
    assert not rep.verified and "bounded-real" in rep.reason


def test_forged_gamma_lo_above_norm_rejected(ac15):
    doc = copy.deepcopy(ac15[2])
    up = doc["claims"]["gamma_hi"]
    rep = verify_document(_forged(doc, lo=up))  # a lower bound = gamma_hi
    assert not rep.verified and "gamma_lo" in rep.reason


def test_forged_stability_of_unstable_loop_rejected(ac15):
    """Replace the closed loop by an unstable one (keeping P and claims): rejected."""
    doc = copy.deepcopy(ac15[2])
    doc["plant"] = doc["controller"] = None
    from flint import fmpq

    A = fmt.decode_rational_matrix(doc["closed_loop"]["A"], "A")
    A[0, 0] = A[0, 0] + fmpq(5)  # moves an eigenvalue far right
    doc["closed_loop"]["A"] = fmt.encode_rational_matrix(A)
    rep = verify_document(_resealed(doc))
    assert not rep.verified


def test_forged_unstable_loop_with_fabricated_P_rejected():
    # an unstable system and a "P" (identity) claiming a bound: nothing can prove it
    unstable = System([[0.1, 1.0], [0.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    genuine = system_certificate(second_order(1.0, 0.5)).to_dict()
    doc = copy.deepcopy(genuine)
    for k, M in zip("ABCD", (unstable.A, unstable.B, unstable.C, unstable.D)):
        from lmi_codesign.certify.exact import fmpq_matrix

        doc["closed_loop"][k] = fmt.encode_rational_matrix(fmpq_matrix(M))
    doc["upper_bound"]["P_terms"] = [fmt.encode_matrix(np.eye(2))]
    rep = verify_document(_resealed(doc))
    assert not rep.verified and ("P > 0" in rep.reason or "bounded-real" in rep.reason)


def test_closed_loop_not_matching_plant_rejected(ac15):
    doc = copy.deepcopy(ac15[2])
    d = fmt.decode_matrix(doc["controller"]["d"], "d")
    d[0, 0] += 1e-3
    doc["controller"]["d"] = fmt.encode_matrix(d)
    rep = verify_document(_resealed(doc))
    assert not rep.verified and "closed loop" in rep.reason


def test_nonsymmetric_or_indefinite_P_rejected(ac15):
    doc = copy.deepcopy(ac15[2])
    P = fmt.decode_matrix(doc["upper_bound"]["P_terms"][0], "P")
    Q = P.copy()
    Q[0, 1] *= 1.5
    doc["upper_bound"]["P_terms"] = [fmt.encode_matrix(Q)]
    assert "symmetric" in verify_document(_resealed(doc)).reason
    doc["upper_bound"]["P_terms"] = [fmt.encode_matrix(-P)]
    assert "P > 0" in verify_document(_resealed(doc)).reason


def test_inconsistent_claims_rejected(ac15):
    for field, value in (("certified", False), ("stable", False)):
        doc = copy.deepcopy(ac15[2])
        doc["claims"][field] = value
        rep = verify_document(_resealed(doc))
        assert not rep.verified and "inconsistent" in rep.reason
    doc = copy.deepcopy(ac15[2])
    doc["upper_bound"]["gamma"] = _hex_scaled(doc["upper_bound"]["gamma"], 2.0)
    assert "inconsistent" in verify_document(_resealed(doc)).reason


def test_other_plant_or_controller_rejected(ac15):
    plant, K, doc = ac15
    other = plant_blocks(plant)
    other["A"] = other["A"].copy()
    other["A"][0, 0] = np.nextafter(other["A"][0, 0], 1.0)
    rep = verify_document(doc, plant=other)
    assert not rep.verified and "another plant" in rep.reason
    K2 = System(K.A, K.B, K.C * (1 + 2**-40), K.D, K.inputs, K.outputs)
    rep = verify_document(doc, plant=plant_blocks(plant), controller=controller_blocks(K2))
    assert not rep.verified and "another controller" in rep.reason


# ------------------------------------------------------------------ unreadable
@pytest.mark.parametrize("text", ["not json", "[1, 2]", '{"format": "other"}',
                                  '{"format": "lmi_codesign.certificate/1", "x": NaN}'])
def test_unreadable_text(tmp_path, text):
    p = tmp_path / "bad.json"
    p.write_text(text)
    with pytest.raises(fmt.UnreadableCertificate):
        verify_file(p)


def test_malformed_content_with_valid_digest_is_unreadable(ac15):
    doc = copy.deepcopy(ac15[2])
    doc["upper_bound"]["P_terms"][0]["hex"][0] = "1.5"  # decimal, not hex
    with pytest.raises(fmt.UnreadableCertificate):
        verify_document(_resealed(doc))
    doc = copy.deepcopy(ac15[2])
    doc["closed_loop"]["A"]["rows"] = 3
    with pytest.raises(fmt.UnreadableCertificate):
        verify_document(_resealed(doc))


def test_missing_file_unreadable(tmp_path):
    with pytest.raises(fmt.UnreadableCertificate):
        verify_file(tmp_path / "none.json")


def test_format_round_trips():
    for x in (0.0, -0.0, 1.5, -3.25e-300, 5e-324, 1.7976931348623157e308):
        assert fmt.decode_float(fmt.encode_float(x), "x") == x
    with pytest.raises(fmt.UnreadableCertificate):
        fmt.decode_float("0x1.80p+1", "x")  # not canonical
    M = np.array([[1.0, -2.5], [np.pi, 0.0]])
    assert np.array_equal(fmt.decode_matrix(fmt.encode_matrix(M), "M"), M)
    E = np.zeros((0, 3))
    assert fmt.decode_matrix(fmt.encode_matrix(E), "E").shape == (0, 3)
    from flint import fmpq, fmpq_mat

    Q = fmpq_mat(1, 2, [fmpq(-3, 7), fmpq(4)])
    assert fmt.decode_rational_matrix(fmt.encode_rational_matrix(Q), "Q") == Q
    with pytest.raises(fmt.UnreadableCertificate):
        fmt.decode_rational_matrix({"rows": 1, "cols": 1, "rational": ["2/4"]}, "Q")
    with pytest.raises(fmt.UnreadableCertificate):
        fmt.decode_rational_matrix({"rows": 1, "cols": 1, "rational": ["1/0"]}, "Q")


# ------------------------------------------------------------------ independence
ALLOWED = {"__future__", "time", "dataclasses", "pathlib", "typing", "numpy", "flint"}
ALLOWED_LOCAL = {"exact", "format", "verify_data"}


def test_verify_module_imports_only_allowed_modules():
    tree = ast.parse(VERIFY_PY.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                assert a.name.split(".")[0] in ALLOWED, a.name
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                assert node.module.split(".")[0] in ALLOWED, node.module
            else:
                assert node.level == 1 and (node.module in ALLOWED_LOCAL or (
                    node.module is None and {a.name for a in node.names} <= ALLOWED_LOCAL)), \
                    ast.dump(node)
    stdlib = {"__future__", "contextlib", "typing", "pathlib", "hashlib", "json", "math", "re",
              "numbers"}
    # the plant/controller readers shared with the robust verifier: the same boundary
    data_src = ast.parse((VERIFY_PY.parent / "verify_data.py").read_text())
    for node in ast.walk(data_src):
        if isinstance(node, ast.ImportFrom) and node.level:
            assert node.level == 1 and node.module is None and \
                {a.name for a in node.names} <= {"exact", "format"}, ast.dump(node)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [node.module] if isinstance(node, ast.ImportFrom) else \
                [a.name for a in node.names]
            assert all(n.split(".")[0] in {"__future__", "typing", "numpy"} for n in names), \
                names
    for dep in ("exact.py", "format.py", "../strictread.py"):
        src = ast.parse((VERIFY_PY.parent / dep).read_text())
        for node in ast.walk(src):
            if isinstance(node, ast.ImportFrom) and node.level:
                assert node.module in (None, "errors", "strictread") and node.level <= 2, \
                    ast.dump(node)
                if node.module is None:
                    assert {a.name for a in node.names} <= {"strictread"}, ast.dump(node)
            names = ([node.module] if isinstance(node, ast.ImportFrom) and node.level == 0
                     else [a.name for a in node.names] if isinstance(node, ast.Import) else [])
            for name in names:   # no scipy: the verifier process loads numpy and flint only
                assert name.split(".")[0] in stdlib | {"numpy", "flint"}, (dep, name)


#: The verifiers of the limit and robust proof kinds and their exact modules: the relative
#: imports each may make, as ``(level, module) -> names`` (``None``: any name). Level 1 is the
#: proof kind's own package (its exact modules only), level 2 the shared modules of certify/,
#: level 3 the package's exception classes (``lmi_codesign.errors``, standard library only).
_ERRORS = {(3, "errors"): None}
PROOF_KIND_IMPORTS = {
    "limits/verify.py": {(2, None): {"exact", "format"}, (1, None): {"exact", "rank"},
                         (2, "verify_data"): None, **_ERRORS},
    "limits/exact.py": {(2, None): {"exact"}, **_ERRORS},
    "limits/rank.py": {(2, None): {"exact"}, **_ERRORS},
    "robust/verify.py": {(2, None): {"exact", "format"}, (1, None): {"exact"},
                         (2, "verify"): {"VerificationReport"}, (2, "verify_data"): None,
                         **_ERRORS},
    "robust/exact.py": {(2, "exact"): None, **_ERRORS},
}


@pytest.mark.parametrize("name", sorted(PROOF_KIND_IMPORTS))
def test_proof_kind_verifiers_import_only_their_exact_modules(name):
    stdlib = {"__future__", "json", "math", "re", "time", "dataclasses", "pathlib", "typing"}
    local = PROOF_KIND_IMPORTS[name]
    for node in ast.walk(ast.parse((VERIFY_PY.parent / name).read_text())):
        if isinstance(node, ast.Import):
            assert all(a.name.split(".")[0] in stdlib | {"numpy", "flint"}
                       for a in node.names), (name, ast.dump(node))
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            assert node.module.split(".")[0] in stdlib | {"numpy", "flint"}, (name, node.module)
        elif isinstance(node, ast.ImportFrom):
            key = (node.level, node.module)
            assert key in local, (name, ast.dump(node))
            if local[key] is not None:
                assert {a.name for a in node.names} <= local[key], (name, ast.dump(node))

def test_importing_verifier_pulls_no_solver_or_certifier():
    code = ("import sys, lmi_codesign.certify.verify; "
            "bad = [m for m in sys.modules if m.split('.')[0] == 'cvxpy' or m in "
            "('lmi_codesign.certify.certificate', 'lmi_codesign.certify.bounds', "
            "'lmi_codesign.certify.riccati', 'lmi_codesign.lmi.kyp', 'lmi_codesign.synthesis')]; "
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_plant_digest_claimed_checked_and_printed(ac15):
    from lmi_codesign.certify.verify_data import plant_digest

    plant, _, doc = ac15
    digest = plant_digest(plant_blocks(plant))
    assert doc["claims"]["plant_digest"] == digest
    rep = verify_document(doc)
    assert rep.verified and f"plant AC15 [sha256 {digest[:16]}...]" in rep.reason
    forged = copy.deepcopy(doc)             # another plant's identity claimed, resealed
    forged["claims"]["plant_digest"] = "0" * 64
    rep = verify_document(_resealed(forged))
    assert not rep.verified and "plant_digest" in rep.reason
    older = copy.deepcopy(doc)              # certificates written before the member: still read
    del older["claims"]["plant_digest"]
    rep = verify_document(_resealed(older))
    assert rep.verified and "sha256" not in rep.reason
    bare = copy.deepcopy(doc)               # an identity with no plant to back it
    bare["plant"] = bare["controller"] = None
    rep = verify_document(_resealed(bare))
    assert not rep.verified and "holds no plant" in rep.reason

"""The certified full-order bracket [L, U]: the Farkas lower bound, its verifier, the upper bound."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from lmi_codesign import compleib
from lmi_codesign.certify import format as fmt
from lmi_codesign.certify.fullorder import dual_exact as dx
from lmi_codesign.certify.fullorder.dual import dual_lower_bound
from lmi_codesign.certify.fullorder.lower import certified_lower
from lmi_codesign.certify.fullorder.verify import verify_fullorder_document
from lmi_codesign.certify.certificate import plant_blocks

from _lmi_helpers import channel_plant, regular_random_plant


def _no_authority_plant():
    """x' = -x + w1, z = [x; u], y = x + w2: B2 = 0, so T_{z1 w1} = 1/(s + 1) whatever the
    controller and ||T|| >= 1; K = 0 gives ||T|| = ||[1/(s+1); 0]|| = 1. The full-order
    optimum is exactly 1 (attained). D12 = [0; 1] and D21 = [0, 1] have full rank: regular."""
    return channel_plant([[-1.0]], [[1.0, 0.0]], [[0.0]], [[1.0], [0.0]], [[1.0]],
                         D11=np.zeros((2, 2)), D12=[[0.0], [1.0]], D21=[[0.0, 1.0]])


def _full_information_plant():
    """x' = -x + w + u, z = [x; u], y = [x; w]: optimum 1/sqrt(2) (tests/test_fullorder.py
    derives it from the full-information Riccati equation -2X + (1/g^2 - 1) X^2 + 1 = 0)."""
    return channel_plant([[-1.0]], [[1.0]], [[1.0]], [[1.0], [0.0]], [[1.0], [0.0]],
                         D11=np.zeros((2, 1)), D12=np.array([[0.0], [1.0]]),
                         D21=np.array([[0.0], [1.0]]))


def test_analytic_no_authority_plant_coupled_certificate():
    # the Farkas kind alone (the Riccati kind, tried first by default, is tested in
    # tests/test_fullorder_riccati.py); by default L is at least as high and still <= 1
    assert 1.0 * (1 - 1e-6) <= certified_lower(_no_authority_plant()).level <= 1.0
    r = certified_lower(_no_authority_plant(), riccati=False)
    assert r.level is not None, r.dual.reason
    assert r.dual.mode == "full"
    # optimum exactly 1 (docstring); the search backs off by at most 2e-2 (dual.BACKOFFS)
    assert 1.0 * (1 - 2e-2) <= r.level <= 1.0
    assert r.verification.verified


def test_analytic_full_information_one_sided_certificate():
    """D21 = [0; 1] is not of full row rank: only the R (state-feedback) side is certified;
    its optimum is also 1/sqrt(2) here (the Riccati equation above is the state-feedback one).
    The Farkas kind alone; by default the full-information Riccati kind proves 1/sqrt(2)
    within 1e-6."""
    assert (1 / np.sqrt(2) * (1 - 1e-6) <= certified_lower(_full_information_plant()).level
            <= 1 / np.sqrt(2))
    r = certified_lower(_full_information_plant(), riccati=False)
    assert r.level is not None, r.dual.reason
    assert r.dual.mode == "R"
    assert 1 / np.sqrt(2) * (1 - 2e-2) <= r.level <= 1 / np.sqrt(2)


def test_ac15_lower_bound_between_the_relaxation_and_a_controller():
    """AC15 (D21 rank deficient): the coupled certificate on the restricted bases
    (dual.restricted_bases) must beat the one-sided R relaxation, 14.855319 (its proven level
    before the restricted bases, benchmarks/results/bracket.md of stop 28; tolerance 1e-6
    relative), and stay below 14.870250, the certified closed-loop norm of a full-order
    controller (the same table's U, a different proof kind; tolerance 1e-6 relative)."""
    r = certified_lower(compleib.load("AC15"))
    assert r.level is not None, r.dual.reason
    assert r.dual.mode == "full"
    assert r.level > 14.855319 * (1 + 1e-6)
    assert r.level <= 14.870250 * (1 + 1e-6)


@pytest.fixture(scope="module")
def issued():
    # a Farkas certificate (the tampering tests below edit its multipliers)
    r = certified_lower(_no_authority_plant(), riccati=False)
    assert r.document is not None
    return r.document


def _reseal(doc):
    return fmt.seal(doc)


def test_verifier_accepts_the_issued_file(issued, tmp_path):
    from lmi_codesign.certify.fullorder.verify import verify_fullorder_file
    path = tmp_path / "fo.json"
    path.write_text(json.dumps(issued))
    v = verify_fullorder_file(path)
    assert v.verified, v.reason
    assert v.mode == "full"


def _tampered(doc, where, value):
    d = copy.deepcopy(doc)
    obj = d
    for k in where[:-1]:
        obj = obj[k]
    obj[where[-1]] = value
    return d


def test_unsealed_tampering_is_rejected_by_the_digest(issued):
    d = _tampered(issued, ("claims", "gamma_lo_decimal"), 0.5)
    v = verify_fullorder_document(d)
    assert not v.verified and "digest" in v.reason


def _bump_rational(m, k, factor):
    m = copy.deepcopy(m)
    p, _, q = m["rational"][k].partition("/")
    from flint import fmpq
    val = (fmpq(int(p), int(q)) if q else fmpq(int(p))) * factor
    m["rational"][k] = str(val)
    return m


def test_resealed_level_above_the_proof_is_rejected(issued):
    g = 1.5       # above the optimum 1: the multipliers cannot rule it out
    d = _tampered(issued, ("claims", "gamma_lo_any_controller"), fmt.encode_float(g))
    d["claims"]["gamma_lo_decimal"] = g
    v = verify_fullorder_document(_reseal(d))
    assert not v.verified and "c(gamma) > 0" in v.reason


def test_resealed_multiplier_tampering_is_rejected(issued):
    z1 = issued["proof"]["Z1"]
    # flip the sign of a diagonal entry: Z1 is no longer positive definite
    d = _tampered(issued, ("proof", "Z1"), _bump_rational(z1, 0, -1))
    v = verify_fullorder_document(_reseal(d))
    assert not v.verified
    # Z12[0, 0] raised to 10: -2 tr(Z12) drops the margin far below 0 (the multipliers are
    # normalized to tr(Z1 H1) + tr(Z2 H2) = 1 times the scaling, so c ~ 1 - level)
    z12 = copy.deepcopy(issued["proof"]["Z12"])
    z12["rational"][0] = "10"
    d = _tampered(issued, ("proof", "Z12"), z12)
    v = verify_fullorder_document(_reseal(d))
    assert not v.verified and "fails" in v.reason


def test_resealed_null_basis_tampering_is_rejected(issued):
    n12 = issued["proof"]["N12"]
    k = next(i for i, s in enumerate(n12["rational"]) if s != "0")
    d = _tampered(issued, ("proof", "N12"), _bump_rational(n12, k, 2))
    v = verify_fullorder_document(_reseal(d))
    assert not v.verified


def test_resealed_plant_tampering_is_rejected(issued):
    # a plant entry changed (and the digest and even the plant identity restated)
    d = copy.deepcopy(issued)
    d["plant"]["D11"]["hex"][0] = fmt.encode_float(5.0)
    v = verify_fullorder_document(_reseal(d))
    assert not v.verified and "plant_digest" in v.reason
    # with its identity restated too, a plant whose optimum is lower must be rejected
    from lmi_codesign.certify.verify_data import plant_data, plant_digest
    d = copy.deepcopy(issued)
    d["plant"]["B1"]["hex"][0] = fmt.encode_float(0.25)     # T_{z1 w1} = 0.25/(s+1)
    d["claims"]["plant_digest"] = plant_digest(plant_data(d))
    v = verify_fullorder_document(_reseal(d))
    assert not v.verified, v.reason


def test_level_above_the_optimum_gets_no_certificate():
    """An infeasible claim: at g = 1.2 > 1 the LMIs are feasible (K = 0 reaches 1), so no
    multipliers can exist; the exact check of the issued multipliers at 1.2 fails."""
    pb = plant_blocks(_no_authority_plant())
    r = dual_lower_bound(pb)
    d = dx.scaled_data(pb, *r.scaling)
    from lmi_codesign.certify import exact
    chk = dx.check_dual(d, exact.to_fmpq(1.2), r.N12, r.N21, r.Z1, r.Z2, r.Z12)
    assert not chk.ok and chk.margin < 0
    assert dx.check_dual(d, exact.to_fmpq(r.level), r.N12, r.N21, r.Z1, r.Z2, r.Z12).ok


def test_adjoints_and_constants_match_the_elimination_lmis():
    """tr(Z1 F1(R)) = tr(Phi1*(Z1) R) + tr(Z1 (G1 - g H1)) (and the same for F2), with F1, F2
    from the independent float implementation of synthesis/bounds/fullorder.py; random data,
    double-precision agreement (rtol 1e-10)."""
    from lmi_codesign.certify import exact
    from lmi_codesign.synthesis.bounds.fullorder import _lmis
    p = regular_random_plant()
    pb = plant_blocks(p)
    d = dx.scaled_data(pb, [0] * p.A.shape[0], 0, 0)
    M12, M21 = dx.null_matrices(d)
    N12, N21 = dx.exact_null(M12), dx.exact_null(M21)
    f = {k: exact.fmpq_to_float(getattr(d, k)) for k in ("A", "B1", "B2", "C1", "C2", "D11",
                                                           "D12", "D21")}
    data = tuple(f[k] for k in ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21"))
    rng = np.random.default_rng(7)
    n, g = p.A.shape[0], 1.7
    R = rng.standard_normal((n, n))
    R, S = R + R.T, np.eye(n) + 0.3 * np.outer(R[0], R[0])
    F1, F2, _ = _lmis(data, R, S, g, exact.fmpq_to_float(N12), exact.fmpq_to_float(N21))
    Z1 = rng.standard_normal(F1.shape)
    Z1 = Z1 @ Z1.T
    Z2 = rng.standard_normal(F2.shape)
    Z2 = Z2 @ Z2.T
    Z3 = exact.fmpq_to_float(dx.z3_matrix(d, N12, N21, exact.fmpq_matrix(Z1),
                                          exact.fmpq_matrix(Z2), exact.fmpq_matrix(np.zeros((n, n)))))
    G1, H1, G2, H2 = (exact.fmpq_to_float(M) for M in dx.constants(d, N12, N21))
    lhs1 = np.trace(Z1 @ F1)
    rhs1 = np.trace(Z3[:n, :n] @ R) + np.trace(Z1 @ (G1 - g * H1))
    lhs2 = np.trace(Z2 @ F2)
    rhs2 = np.trace(Z3[n:, n:] @ S) + np.trace(Z2 @ (G2 - g * H2))
    assert lhs1 == pytest.approx(rhs1, rel=1e-10)
    assert lhs2 == pytest.approx(rhs2, rel=1e-10)


def test_cli_limits_bracket_and_verify(tmp_path, capsys):
    """``limits --bracket`` proves [L, U] on AC15 (L above the R relaxation's 14.855319 and
    at most U, see the AC15 test), writes both certificates, and ``verify`` accepts them
    (exit 0)."""
    from lmi_codesign.cli import main
    fo, kc = tmp_path / "fo.json", tmp_path / "k.json"
    rc = main(["limits", "--compleib", "AC15", "--bracket", "--json", "--fullorder-output",
               str(fo), "--controller-output", str(kc)])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert 14.855319 < out["gamma_lo_any_controller"] <= out["gamma_hi_any_controller"]
    assert out["lower_method"].startswith("full-order dual")
    assert out["controller_certificate"] == str(kc)
    assert main(["verify", str(fo)]) == 0
    assert main(["verify", str(kc)]) == 0
    doc = json.loads(fo.read_text())
    assert set(doc) == {"format", "claims", "plant", "proof", "metadata", "digest"}
    assert len(doc["claims"]["plant_digest"]) == 64
    # the plant the certificate is about, and another one: the first differing block is named
    pf = tmp_path / "ac15.json"
    other = tmp_path / "other.json"
    from lmi_codesign.io import plant_to_dict, write_plant
    write_plant(compleib.load("AC15"), pf)
    assert main(["verify", str(fo), "--plant", str(pf)]) == 0
    d = plant_to_dict(compleib.load("AC15"))
    d["A"][0][1] += 1.0
    other.write_text(json.dumps(d))
    capsys.readouterr()
    assert main(["verify", str(fo), "--plant", str(other)]) == 1
    err = capsys.readouterr().err
    assert "another plant" in err and "block A differs at entry (0, 1)" in err, err
    doc["proof"]["Z12"]["rational"][0] = "10"
    fo.write_text(json.dumps(fmt.seal(doc)))
    assert main(["verify", str(fo)]) == 1


def test_cli_limits_bracket_option_errors(capsys, tmp_path):
    # each output belongs to one kind of bracket, and --integral has none: a named error
    # before any work (exit 2)
    from lmi_codesign.cli import main
    cases = [(["--bracket", "--integral", "y[0]:u[0]"], "--bracket does not apply with "
              "--integral"),
             (["--channels", "a=z[0]:w[0]", "--fullorder-output", "x.json"],
              "--channels (use --bracket-output)"),
             (["--bracket-output", "x.json"], "without --channels"),
             (["--channels", "a=z[0]:w[0]", "--no-bracket", "--bracket-output", "x.json"],
              "with --no-bracket"),
             (["--channels", "a=z[0]:w[0]", "--bracket-output",
               str(tmp_path / "no" / "b.json")], "does not exist")]
    for extra, words in cases:
        rc = main(["limits", "--compleib", "AC15", *extra])
        err = capsys.readouterr().err
        assert rc == 2 and "bad input" in err and words in err, (extra, err)


def test_cli_limits_multichannel_bracket_file_verifies_and_tampering_is_caught(capsys,
                                                                              tmp_path):
    """AC15's disturbances in two channels (every output in each, as in
    tests/test_multichannel_bracket.py): ``limits --channels`` gives the bracket of the
    largest channel norm, L the larger of its two proven candidates and never above U; the
    bracket file verifies through ``verify`` and a changed claim is rejected."""
    from lmi_codesign.certify import format as fmt
    from lmi_codesign.cli import main
    z = ",".join(f"z[{i}]" for i in range(6))
    out_file = tmp_path / "bracket.json"
    rc = main(["limits", "--compleib", "AC15", "--json", "--channels", f"w12={z}:w[0],w[1]",
               f"w34={z}:w[2],w[3]", "--bracket-output", str(out_file)])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0
    lo, hi = out["gamma_lo_any_controller"], out["gamma_hi_any_controller"]
    cands = [v for v in (out["gamma_lo_frequency_wise"], out["gamma_lo_fullorder"])
             if v is not None]
    assert cands and lo == max(cands)
    assert hi is not None and lo <= hi and out["ratio"] == pytest.approx(hi / lo, rel=1e-12)
    assert set(out["gamma_lo_fullorder_by_channel"]) == {"w12", "w34"}
    assert out["bracket_certificate"] == str(out_file)
    assert main(["verify", str(out_file), "--json"]) == 0
    ver = json.loads(capsys.readouterr().out)
    assert ver["verified"] and ver["gamma_hi_any_controller"] == hi
    doc = json.loads(out_file.read_text())
    doc["claims"]["gamma_hi_any_controller"] = fmt.encode_float(0.5 * hi)
    out_file.write_text(json.dumps(fmt.seal(doc)))
    assert main(["verify", str(out_file)]) == 1
    assert "rejected" in capsys.readouterr().err


def test_regular_random_plant_within_a_thousandth_of_the_float_optimum():
    """tests/_lmi_helpers.regular_random_plant: gamma_full (float, trusted) 0.43337; the
    Farkas L is proven within 1e-3 below it and not above it (rtol 1e-6, the float value's own
    rounding-down FULL_RTOL is smaller). The default (Riccati first) L is within 1e-6 of
    0.4333659, the tuned order-2 controller's norm of tests/test_fullorder.py, and never above
    it: the float gamma_full itself reads 1e-5 (relative) below the optimum here."""
    from lmi_codesign.synthesis.bounds.fullorder import gamma_full_channel
    p = regular_random_plant()
    r = certified_lower(p, riccati=False)
    ref = gamma_full_channel(p)
    assert ref.trustworthy
    assert r.level is not None, r.dual.reason
    assert r.level <= ref.gamma * (1 + 1e-6)
    assert r.level >= ref.gamma * (1 - 1e-3)
    r = certified_lower(p)
    assert r.mode == "riccati"
    assert 0.4333659 * (1 - 1e-6) <= r.level <= 0.4333659


def test_the_verifier_imports_no_solver_or_search_code():
    """fullorder/verify.py, dual_exact.py and the Riccati kind's verify_riccati.py and
    riccati_exact.py: standard library, numpy, flint, and only the format helpers, exact
    arithmetic, the plant reader and the exact checks of the package (each other)."""
    import ast
    from pathlib import Path
    root = Path(__file__).resolve().parents[1] / "lmi_codesign" / "certify" / "fullorder"
    stdlib = {"__future__", "math", "time", "dataclasses", "pathlib", "typing"}
    local = {(2, None): {"exact", "format"}, (2, "verify_data"): None,
             (1, None): {"dual_exact", "riccati_exact"},
             (2, "limits.verify"): {"plant_difference"},
             (1, "verify_riccati"): {"RICCATI_FORMAT", "verify_riccati_document"},
             (1, "verify_common"): {"FullOrderVerification", "check_given_plant",
                                     "read_members", "verdict"}}
    for name in ("verify.py", "dual_exact.py", "verify_riccati.py", "riccati_exact.py",
                 "verify_common.py"):
        for node in ast.walk(ast.parse((root / name).read_text())):
            if isinstance(node, ast.Import):
                assert all(a.name.split(".")[0] in stdlib | {"numpy", "flint"}
                           for a in node.names), (name, ast.dump(node))
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                assert node.module.split(".")[0] in stdlib | {"numpy", "flint"}, node.module
            elif isinstance(node, ast.ImportFrom):
                key = (node.level, node.module)
                assert key in local, (name, ast.dump(node))
                if local[key] is not None:
                    assert {a.name for a in node.names} <= local[key], (name, ast.dump(node))


def test_cli_bracket_outputs_need_bracket(capsys):
    from lmi_codesign.cli import main
    rc = main(["limits", "--compleib", "AC15", "--no-bracket", "--fullorder-output", "x.json"])
    err = capsys.readouterr().err
    assert rc == 2 and "--fullorder-output needs the full-order bracket" in err, err
    rc = main(["limits", "--compleib", "AC15", "--no-bracket", "--bracket"])
    assert rc == 2 and "at most one of --bracket and --no-bracket" in capsys.readouterr().err


def test_cli_limits_brackets_by_default_and_no_bracket_skips(capsys):
    """AC15 (4 states, under sizes.MAX_BRACKET_STATES): the default run gives the bracket; L is
    the larger bound (the coupled full-order bound > frequency-wise 14.8549, benchmarks/
    results/bracket.md) and U/L is U / L; --no-bracket gives the frequency-wise limit alone."""
    from lmi_codesign.cli import main
    assert main(["limits", "--compleib", "AC15", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["gamma_lo_any_controller"] == max(out["gamma_lo_frequency_wise"],
                                                 out["gamma_lo_fullorder"])
    assert out["lower_method"] == "full-order dual (full)"
    assert out["upper_method"] == "certified full-order controller"
    assert out["ratio"] == out["gamma_hi_any_controller"] / out["gamma_lo_any_controller"]
    assert main(["limits", "--compleib", "AC15"]) == 0
    line = capsys.readouterr().out
    assert "best gamma of any controller in [" in line and "U/L = " in line
    assert main(["limits", "--compleib", "AC15", "--json", "--no-bracket"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "gamma_hi_any_controller" not in out and out["method"] == "parrott"


def test_cli_limits_skips_the_bracket_above_the_state_bound(tmp_path, capsys):
    """A plant of MAX_BRACKET_STATES + 1 states: the frequency-wise limit alone, a one-line
    note on stderr, quickly (no full-order work); an output of the bracket is refused."""
    import time
    from lmi_codesign import sizes
    from lmi_codesign.cli import main
    from lmi_codesign.io import write_plant
    from lmi_codesign.plants import Plant
    n = sizes.MAX_BRACKET_STATES + 1
    A = -np.diag(np.arange(1.0, n + 1))
    p = Plant.from_matrices(A, np.ones((n, 1)), np.ones((n, 1)), np.ones((1, n)),
                            np.ones((1, n)), np.zeros((1, 1)), np.ones((1, 1)),
                            np.ones((1, 1)), None, name="big")
    f = tmp_path / "big.json"
    write_plant(p, f)
    t0 = time.process_time()
    rc = main(["limits", str(f), "--json"])
    cap = capsys.readouterr()
    assert time.process_time() - t0 < 10.0
    assert rc in (0, 1)
    assert "gamma_hi_any_controller" not in json.loads(cap.out)
    note = [ln for ln in cap.err.splitlines() if "bracket skipped" in ln]
    assert len(note) == 1 and f"{n} states, more than {n - 1}" in note[0]
    assert "--bracket forces it" in note[0]
    rc = main(["limits", str(f), "--fullorder-output", str(tmp_path / "fo.json")])
    assert rc == 2 and "add --bracket" in capsys.readouterr().err


def test_state_unseen_by_z_gives_exact_zero_rows():
    """The no-authority plant with a second state x2' = x1 - 2 x2 that y sees but neither z
    nor x1 does: T_{z1 w1} = 1/(s + 1) still, K = 0 reaches 1, so the optimum is 1. The
    search's N12 vanishes on x2 (dual.unseen_states), the certificate's Z3 has an exactly zero
    row there, and the verifier accepts the file."""
    from lmi_codesign.certify.fullorder.dual import unseen_states
    p = channel_plant([[-1.0, 0.0], [1.0, -2.0]], [[1.0, 0.0], [0.0, 0.0]], [[0.0], [0.0]],
                      [[1.0, 0.0], [0.0, 0.0]], [[1.0, 1.0]], D11=np.zeros((2, 2)),
                      D12=[[0.0], [1.0]], D21=[[0.0, 1.0]])
    pb = plant_blocks(p)
    assert unseen_states(dx.scaled_data(pb, [0, 0], 0, 0), "R") == [1]
    r = certified_lower(p, riccati=False)
    assert r.level is not None, r.dual.reason
    assert 1.0 * (1 - 2e-2) <= r.level <= 1.0
    assert verify_fullorder_document(r.document).verified
    Z3 = dx.z3_matrix(dx.scaled_data(pb, *r.dual.scaling), r.dual.N12, r.dual.N21, r.dual.Z1,
                      r.dual.Z2, r.dual.Z12)
    assert all(Z3[1, j] == 0 for j in range(Z3.ncols()))

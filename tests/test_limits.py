"""Performance limits for every controller: analytic cases, COMPleib consistency, ELMO."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from flint import fmpq_mat

from lmi_codesign import compleib
from lmi_codesign.certify import certify
from lmi_codesign.certify.example import example_ac15
from lmi_codesign.certify.limits import LimitOptions, performance_limit
from lmi_codesign.certify.limits.verify import verify_limit_document, verify_limit_file
from lmi_codesign.errors import ChannelError, StructureError
from lmi_codesign.plants import Plant
from lmi_codesign.synthesis.bounds.fullorder import feedthrough_bound

SOF = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "sof.json"


def _static(D11, D12, D21, **names) -> Plant:
    D11, D12, D21 = (np.atleast_2d(np.asarray(m, float)) for m in (D11, D12, D21))
    nz, nw = D11.shape
    return Plant.from_matrices(np.zeros((0, 0)), np.zeros((0, nw)), np.zeros((0, D12.shape[1])),
                               np.zeros((nz, 0)), np.zeros((D21.shape[0], 0)), D11, D12, D21,
                               None, **names)


def test_parrott_closed_form_static():
    # min_x ||[[3 + x, 1], [2, 0.5]]|| = max(||[2, 0.5]||, ||[1, 0.5]||) (Parrott 1978):
    # the row and the column that x cannot touch
    p = _static([[3, 1], [2, 0.5]], [[1], [0]], [[1, 0]])
    r = performance_limit(p)
    exact_value = math.sqrt(4.25)
    assert r.certified, r.reason
    assert r.gamma_lo_any_controller <= exact_value
    assert r.gamma_lo_any_controller == pytest.approx(exact_value, rel=1e-12)
    assert verify_limit_document(r.certificate).verified


def test_no_control_bound_is_the_norm():
    # P11 = 1/(s+1), no control action on z: every controller leaves ||T|| = ||P11|| = 1 (DC)
    p = Plant.from_matrices([[-1.0]], [[1.0]], [[0.0]], [[1.0]], [[1.0]])
    r = performance_limit(p)
    assert r.certified and r.frequency == 0.0
    assert r.gamma_lo_any_controller == pytest.approx(1.0, rel=1e-12)
    assert r.gamma_lo_any_controller <= 1.0


def test_dual_bound_tight_two_channels():
    # T1 = 3 + q, T2 = 1 - q share q: min_q max(|3 + q|, |1 - q|) = (3 + 1)/2 = 2 (analytic);
    # each channel alone can be made 0, so only the joint (dual) bound sees 2
    p = _static(np.diag([3.0, 1.0]), [[1.0], [-1.0]], [[1.0, 1.0]])
    chans = [("one", ["z[0]"], ["w[0]"]), ("two", ["z[1]"], ["w[1]"])]
    r = performance_limit(p, chans)
    assert r.certified, r.reason
    assert r.method in ("dual", "feedthrough")
    assert r.certificate["proof"]["kind"] == "dual"
    assert r.gamma_lo_any_controller <= 2.0
    assert r.gamma_lo_any_controller == pytest.approx(2.0, rel=1e-7)


def test_dc_floor_double_integrator():
    # theta'' = u + d, y = theta, z = u. With an integrator on theta the steady state has
    # theta = 0, so u = -d: |T(0)| = 1 for every such controller (analytic); without the
    # integral assumption no frequency gives a positive bound
    A = [[0.0, 1.0], [0.0, 0.0]]
    p = Plant.from_matrices(A, [[0.0], [1.0]], [[0.0], [1.0]], [[0.0, 0.0]], [[1.0, 0.0]],
                            [[0.0]], [[1.0]], [[0.0]])
    free = performance_limit(p)
    assert not free.certified and free.gamma_lo_any_controller == 0.0
    r = performance_limit(p, integral_loops=[("y[0]", "u[0]")])
    assert r.certified and r.method == "dc-floor" and r.frequency == 0.0
    assert "integrator" in r.assumption
    assert r.gamma_lo_any_controller == pytest.approx(1.0, rel=1e-12)
    assert r.gamma_lo_any_controller <= 1.0
    assert r.certificate["integral_loops"] == [{"y": "y[0]", "u": "u[0]"}]


def test_bad_input_named_errors():
    p = compleib.load("AC15")
    with pytest.raises(ChannelError, match="w\\[9\\]"):
        performance_limit(p, [("a", ["z[0]"], ["w[9]"])])
    with pytest.raises(ChannelError, match="integral loop"):
        performance_limit(p, integral_loops=[("nope", "u[0]")])
    with pytest.raises(ValueError, match="grid_points"):
        LimitOptions(grid_points=1)
    with pytest.raises(StructureError, match="Plant"):
        performance_limit("AC15")


def test_ac15_example_controller_respects_the_limit(tmp_path):
    plant, K = example_ac15()
    cert = certify(plant, K)
    assert cert.certified
    r = performance_limit(plant)
    assert r.certified
    # it bounds every controller, the certified example included
    assert r.gamma_lo_any_controller <= cert.gamma_hi
    r.write(tmp_path / "lim.json")
    assert verify_limit_file(tmp_path / "lim.json").verified


@pytest.mark.parametrize("name", compleib.names())
def test_compleib_limit_below_certified_sof(name):
    """Below our certified SOF gamma (benchmarks/results/sof.json, certified intervals of a
    3-start nonsmooth run), above the feedthrough bound, and verified."""
    sof = {row["problem"]: row for row in json.loads(SOF.read_text())}
    p = compleib.load(name)
    r = performance_limit(p)
    ff = feedthrough_bound(p.D11, p.D12, p.D21)
    row = sof[name]
    if row["certified"]:
        assert r.gamma_lo_any_controller <= row["gamma_hi"]
    if r.certified:
        assert r.gamma_lo_any_controller >= ff * (1 - 1e-9)
        assert verify_limit_document(json.loads(json.dumps(r.certificate))).verified
    else:
        assert ff == 0.0      # nothing to prove only where the feedthrough bound is 0 too
    assert r.time_s < 5.0     # the bench asserts < 1 s on a quiet machine


def test_elmo_strategy_one_hub_tip():
    from lmi_codesign.synthesis.bounds.limits_problem import combined_plant, problem_limit
    from lmi_codesign.elmo.strategies import ElmoDesignOptions, strategy_config
    from lmi_codesign.models import build_elmo

    elmo_model_calibrated = build_elmo(variant="calibrated")
    pr = strategy_config("I", elmo_model_calibrated, ElmoDesignOptions(tune_mass=False)).problem()
    r = problem_limit(pr, ["hub", "tip"])
    assert r.certified and r.gamma_lo_any_controller > 2.0      # well above 1 (hub torque only)
    floor = problem_limit(pr, ["tip"], LimitOptions(frequencies=False, include_infinity=False))
    assert floor.certified and floor.method == "dc-floor"
    assert floor.gamma_lo_any_controller > 1.9
    plant, cmap = combined_plant(pr, ["hub", "tip"])
    assert [c[0] for c in cmap] == ["hub", "tip"]
    tuned = strategy_config("I", elmo_model_calibrated).problem()
    with pytest.raises(StructureError, match="tuned"):
        combined_plant(tuned)


def _integer_plant():
    """A random stable 4-state plant with small integer entries (so that the dependent
    columns and rows below are exact in binary), 3 w, 3 z, 2 u, 2 y."""
    rng = np.random.default_rng(7)

    def ints(lo, hi, shape):
        return rng.integers(lo, hi, shape).astype(float)

    A = ints(-3, 4, (4, 4)) - 6 * np.eye(4)
    B1, C1, B2, C2 = ints(-2, 3, (4, 3)), ints(-2, 3, (3, 4)), ints(-2, 3, (4, 2)), \
        ints(-2, 3, (2, 4))
    D11, D12, D21 = ints(-1, 2, (3, 3)), ints(-1, 2, (3, 2)), ints(-1, 2, (2, 3))
    return A, B1, B2, C1, C2, D11, D12, D21


def test_rank_deficient_controls_and_measurements_merged():
    """Issue 21 item 6: a third control u[2] = u[0] + u[1] (through B2, D12) and a third
    measurement y[2] = y[0] - 2 y[1] (C2, D21) make P12 and P21 exactly rank-deficient at
    every frequency. The version before the merge proved nothing here (one channel: 'parrott
    at 0: not proven', ...; two channels: 'dual at 0: not proven', ...); the reference is the
    same tool on the de-duplicated plant, which has the same closed-loop set (any controller
    of one is a controller of the other), run in the same test."""
    from lmi_codesign.certify.limits import exact as lx

    A, B1, B2, C1, C2, D11, D12, D21 = _integer_plant()
    Tu = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
    Ty = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, -2.0]])
    base = Plant.from_matrices(A, B1, B2, C1, C2, D11, D12, D21, name="int")
    dep = Plant.from_matrices(A, B1, B2 @ Tu, C1, Ty @ C2, D11, D12 @ Tu, Ty @ D21,
                              name="int-dep")
    data = {k: np.asarray(getattr(dep, k), float) for k in ("A", "B1", "B2", "C1", "C2", "D11",
                                                             "D12", "D21", "D22")}
    # without the merge the exact projector of P12 is refused (what the old version hit)
    eye = fmpq_mat([[int(i == j) for j in range(3)] for i in range(3)])
    plain = lx.plant_point(data, 0.0, merge=lx.Merge((0, 1, 2), eye, (0, 1, 2), eye))
    with pytest.raises(lx.PointError, match="full rank"):
        lx.parrott_bound(plain, range(3), range(3), "left", np.ones(3))
    mg = lx.control_merge(data, 0.0)
    assert mg.u_basis == (0, 1) and mg.y_basis == (0, 1)
    chans = [("a", ["z[0]", "z[1]"], ["w[0]", "w[1]"]), ("b", ["z[2]"], ["w[2]", "w[0]"])]
    for ch in (None, chans):
        ref = performance_limit(base, ch)
        r = performance_limit(dep, ch)
        assert ref.certified and r.certified, (ref.reason, r.reason)
        assert r.gamma_lo_any_controller >= ref.gamma_lo_any_controller
        assert verify_limit_document(json.loads(json.dumps(r.certificate))).verified
    assert r.certificate["proof"]["kind"] == "dual"
    assert r.certificate["proof"]["merge"]["y_coef"]["rational"][-2:] == ["1", "-2"]


def test_merge_keeps_full_rank_plants_unchanged():
    # a full-rank control map keeps every control, with identity coefficients
    p = compleib.load("AC15")
    data = {k: np.asarray(getattr(p, k), float) for k in ("A", "B1", "B2", "C1", "C2", "D11",
                                                           "D12", "D21", "D22")}
    from lmi_codesign.certify.limits import exact as lx
    mg = lx.control_merge(data, 1.0)
    assert mg.u_basis == (0, 1) and mg.y_basis == (0, 1, 2)
    assert mg.u_coef == fmpq_mat([[1, 0], [0, 1]])
    assert lx.check_merge(data, 1.0, None, mg) is None
    # at infinity only D12 / D21 act: zero columns / rows are dropped, as before the merge
    mg = lx.control_merge(data, math.inf)
    assert mg.u_basis == tuple(k for k in range(2) if np.any(p.D12[:, k]))
    assert mg.y_basis == tuple(k for k in range(3) if np.any(p.D21[k]))


def test_elmo_report_writes_each_limits_plant(tmp_path):
    """The ELMO limit certificates are about combined, weighted plants: the report writes each
    one next to its certificate, and ``verify CERT --plant`` that file accepts it."""
    from types import SimpleNamespace

    from lmi_codesign.cli import main
    from lmi_codesign.elmo.limits import StrategyLimit
    from lmi_codesign.elmo.report import _write_certificates
    from lmi_codesign.elmo.strategies import ElmoDesignOptions, strategy_config
    from lmi_codesign.models import build_elmo
    from lmi_codesign.synthesis.bounds.limits_problem import problem_limit

    model = build_elmo(variant="calibrated")
    pr = strategy_config("I", model, ElmoDesignOptions(tune_mass=False)).problem()
    lim = problem_limit(pr, ["hub", "tip"])
    assert lim.certified and lim.plant is not None
    entry = StrategyLimit("I", 60.0, lim.gamma_lo_any_controller, "any controller", None, lim,
                          1, 0.0)
    run = SimpleNamespace(designs={}, limits={"I": [entry]})
    (tmp_path / "certificates").mkdir()
    _, files = _write_certificates(run, tmp_path)
    cert = tmp_path / files[("I", 60.0)]
    plant_file = cert.with_name(cert.stem + ".plant.json")
    assert plant_file.exists()
    assert main(["verify", str(cert), "--plant", str(plant_file)]) == 0
    assert main(["verify", str(cert), "--plant", str(_ac15_json(tmp_path))]) == 1


def _ac15_json(tmp_path):
    from lmi_codesign.io import write_plant

    path = tmp_path / "ac15.json"
    write_plant(compleib.load("AC15"), path)
    return path


# ------------------------------------------------------------------ axis poles, exact ranks
def _oscillator(e: float) -> Plant:
    """An undamped pole pair at +-j (x1, x2) and a stable state x3 that only u[1] drives and
    z does not see: ``z = [x1; e u0 + w]``, ``y = [x1 + w; x3]``, so
    ``P12(j omega) = [[a, 0], [e, 0]]`` with ``a = 1 / (1 - omega^2)`` (rank 1 at every
    frequency although the control map [B2; D12] has independent columns),
    ``P11 = [0; 1]`` and ``P21 = [1; 0]`` (full column rank: no right complement). The left
    complement of ``range P12`` is spanned by ``(e, -a) / sqrt(a^2 + e^2)``, so the
    frequency-wise value is ``|a| / sqrt(a^2 + e^2) = 1 / sqrt(1 + e^2 (1 - omega^2)^2)``: below
    1 everywhere, tending to 1 at the pole (the plant is infinite there), ``1 / sqrt(1 + e^2)``
    at DC and 0 at infinity."""
    A = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]
    return Plant.from_matrices(A, np.zeros((3, 1)), [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
                               [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]], [[1.0, 0.0, 0.0],
                                                                     [0.0, 0.0, 1.0]],
                               [[0.0], [1.0]], [[0.0, 0.0], [e, 0.0]], [[1.0], [0.0]],
                               name="oscillator")


def test_axis_pole_pair_limit_closed_form():
    """The version before the exact bases proved nothing here ('parrott at 1: not proven',
    the candidate on the pole, then the same refusal of the projector of the rank-1 P12
    beside it); the closed form (``_oscillator``) bounds the value by 1 and, at the proven
    frequency, by ``1 / sqrt(1 + e^2 (1 - omega^2)^2)`` (relative slack 1e-12: the proof's
    float is the largest one below a ball around that value)."""
    e = 2.0
    r = performance_limit(_oscillator(e))
    assert r.certified and r.method == "parrott", r.reason
    w = r.frequency
    assert w != 1.0 and abs(w - 1.0) < 1e-2                 # beside the pole, not on it
    closed = 1.0 / math.sqrt(1.0 + e ** 2 * (1.0 - w ** 2) ** 2)
    assert r.gamma_lo_any_controller <= closed * (1 + 1e-12) and closed <= 1.0
    # the search reaches within 1e-6 of the pole: the value there is 1 - 2e-12 (closed form)
    assert r.gamma_lo_any_controller >= 1.0 / math.sqrt(1.0 + e ** 2 * (2e-6) ** 2)
    assert r.certificate["proof"]["basis"] == [0]          # u[0] spans P12, u[1] acts on none
    assert verify_limit_document(json.loads(json.dumps(r.certificate))).verified


def test_integrator_limit_near_dc():
    """``x' = u``, ``z = [x; e u + w]``, ``y = x + w``: ``P12 = [1/(j omega); e]``,
    ``P11 = [0; 1]``, so the value is ``1 / sqrt(1 + e^2 omega^2)`` (same derivation as
    ``_oscillator``), tending to 1 at DC, where the plant is infinite. Before the points
    below the grid, the proof stopped at the grid's lowest frequency (1e-3: 0.999998)."""
    e = 2.0
    p = Plant.from_matrices([[0.0]], [[0.0]], [[1.0]], [[1.0], [0.0]], [[1.0]], [[0.0], [1.0]],
                            [[0.0], [e]], [[1.0]], name="integrator")
    r = performance_limit(p)
    assert r.certified, r.reason
    assert 0 < r.frequency < 1e-4
    assert r.gamma_lo_any_controller <= 1.0 / math.sqrt(1.0 + (e * r.frequency) ** 2) * (1 + 1e-12)
    assert r.gamma_lo_any_controller >= 1.0 / math.sqrt(1.0 + (e * 1e-5) ** 2)


# COMPleib ROC7 (F. Leibfritz, "COMPleib: COnstrained Matrix-optimization Problem library",
# Universitaet Trier, 2004), the matrices as given there
ROC7 = {"A": [[0.0, 1.0, 0.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.02, 0.0],
              [0.2, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0]],
        "B1": [[0.0], [1.0], [0.0], [-0.2], [0.0]],
        "B2": [[0.0, 0.0], [0.0, -0.2], [0.0, 0.0], [0.0, 1.0], [1.0, 0.0]],
        "C1": [[0.1, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.1, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0]],
        "C2": [[0.0, 0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0, 0.0]],
        "D11": [[0.0], [0.0], [0.0]], "D12": [[0.0, 0.0], [0.0, 0.0], [0.0, 0.2]],
        "D21": [[0.0], [0.0], [0.0]]}


def _roc7() -> Plant:
    m = ROC7
    return Plant.from_matrices(m["A"], m["B1"], m["B2"], m["C1"], m["C2"], m["D11"], m["D12"],
                               m["D21"], name="ROC7")


def test_roc7_limit_proven_with_an_exact_basis():
    """ROC7 has poles at +-j and a triple pole at 0, and rank P12 = 1 of 2 columns at every
    frequency (u[0] drives x5, which z does not see). Before: 0 ('parrott at 0.995108: not
    proven; parrott at 1: not proven; ...'). The proven value must not exceed the search's
    float estimate (relative slack 1e-9) and reaches our fine-grid float value (3000 points,
    1e-4..1e3 rad/s: 1.115 at 0.996) to 1e-3."""
    r = performance_limit(_roc7())
    assert r.certified, r.reason
    assert r.certificate["proof"]["basis"] == [1]
    assert r.gamma_lo_any_controller <= r.estimate * (1 + 1e-9)
    assert r.gamma_lo_any_controller >= 1.115 * (1 - 1e-3)
    assert abs(r.frequency - 1.0) > 1e-9
    assert verify_limit_document(json.loads(json.dumps(r.certificate))).verified


def test_wrong_basis_is_rejected():
    from lmi_codesign.certify import format as fmt

    doc = performance_limit(_roc7()).certificate
    for basis, why in (([], "wrong basis"), ([0], "wrong basis"), ([0, 1], "wrong basis"),
                       ([7], "wrong basis"), (None, "not proven")):
        bad = json.loads(json.dumps(doc))
        if basis is None:
            del bad["proof"]["basis"]
        else:
            bad["proof"]["basis"] = basis
        del bad["digest"]
        rep = verify_limit_document(fmt.seal(bad))
        assert not rep.verified and why in rep.reason, (basis, rep.reason)


def test_exact_block_rank():
    from lmi_codesign.certify.limits import rank as lr

    # [[1, j], [j, -1]]: the second row is j times the first
    assert lr.complex_rank(np.array([[1.0, 0.0], [0.0, -1.0]]),
                           np.array([[0.0, 1.0], [1.0, 0.0]])) == 1
    assert lr.complex_rank(np.eye(2), np.zeros((2, 2))) == 2
    p = _oscillator(2.0)
    data = {k: np.asarray(getattr(p, k), float) for k in ("A", "B1", "B2", "C1", "C2", "D11",
                                                           "D12", "D21", "D22")}
    assert lr.block_rank(data, 1.0, "P12", [0, 1], [0, 1]) is None     # j I - A singular
    assert lr.block_rank(data, 0.5, "P12", [0, 1], [0, 1]) == 1
    assert lr.block_rank(data, 0.5, "P21", [0, 1], [0]) == 1
    assert lr.check_rank_basis(data, 0.5, "P12", [0, 1], [0, 1], [0]) is None
    assert "rank" in lr.check_rank_basis(data, 0.5, "P12", [0, 1], [0, 1], [1])


def test_two_channels_dual_with_an_exact_basis():
    """Two channels sharing one loop: ``T1 = 3 h + g q``, ``T2 = h - g q`` with
    ``q = Q0 + Q1`` free, ``g = 1/(s + 1)`` (u[0] and u[1] drive two identical first-order
    states, x1 + x2 enters both outputs: ``P12 = g [[1, 1], [-1, -1]]`` has rank 1 at every
    frequency, with independent columns of [B2; D12]) and ``h = 1/(s^2 + 2 zeta s + 1)``.
    Each channel alone can be made 0; jointly ``min_x max(|3h + x|, |h - x|) = 2 |h|``, whose
    supremum is ``1 / (zeta sqrt(1 - zeta^2))`` at ``omega = sqrt(1 - 2 zeta^2)`` (closed
    form; relative slack 1e-12 at the proven frequency). Before the bases: 0 ('dual at
    0.989694: not proven; ...', the projection system singular)."""
    zeta = 0.1
    A = np.zeros((6, 6))
    A[0, 0] = A[1, 1] = -1.0
    A[2:4, 2:4] = A[4:6, 4:6] = [[0.0, 1.0], [-1.0, -2 * zeta]]
    B1 = np.zeros((6, 2))
    B1[3, 0] = B1[5, 1] = 1.0
    B2 = np.zeros((6, 2))
    B2[0, 0] = B2[1, 1] = 1.0
    C1 = np.zeros((2, 6))
    C1[0, :3] = [1.0, 1.0, 3.0]
    C1[1, [0, 1, 4]] = [-1.0, -1.0, 1.0]
    p = Plant.from_matrices(A, B1, B2, C1, np.zeros((1, 6)), np.zeros((2, 2)),
                            np.zeros((2, 2)), [[1.0, 1.0]], name="two-dual")
    r = performance_limit(p, [("one", ["z[0]"], ["w[0]"]), ("two", ["z[1]"], ["w[1]"])])
    assert r.certified and r.method == "dual", r.reason
    w = r.frequency
    closed = 2.0 / math.sqrt((1 - w * w) ** 2 + (2 * zeta * w) ** 2)
    assert r.gamma_lo_any_controller <= closed * (1 + 1e-12)
    assert closed <= 1.0 / (zeta * math.sqrt(1 - zeta ** 2))
    assert r.gamma_lo_any_controller >= 0.999 / (zeta * math.sqrt(1 - zeta ** 2))
    assert r.certificate["proof"]["basis"]["y"] is None
    assert len(r.certificate["proof"]["basis"]["u"]) == 1
    doc = json.loads(json.dumps(r.certificate))
    assert verify_limit_document(doc).verified
    from lmi_codesign.certify import format as fmt

    for bad_basis in ({"u": [], "y": None}, {"u": None, "y": None}, {"u": [0, 1], "y": None}):
        bad = json.loads(json.dumps(doc))
        bad["proof"]["basis"] = bad_basis
        del bad["digest"]
        assert not verify_limit_document(fmt.seal(bad)).verified, bad_basis
    bad["proof"]["basis"] = [0]                       # a Parrott basis in a dual proof
    bad.pop("digest", None)
    with pytest.raises(fmt.UnreadableCertificate, match="proof.basis"):
        verify_limit_document(fmt.seal(bad))

"""The ELMO model: check values of the documentation's ELMO and TITOP pages, analytic rigid-body and beam results.

Reference values come from (a) closed-form mechanics evaluated here (rigid mass matrix, beam
compliance with the patch zones), (b) the check values of the documentation (``docs/elmo.rst`` and
``docs/titop.rst``, Check values) (an independent FE model, 10 elements per segment), quoted with their digits.

Numerical tolerance of DC gains: they are computed through the assembled realization, whose A
matrix is strongly non-normal (condition number ~1e10 for ELMO: the payload and the static
attachment vectors couple the segment coordinates), so ``D - C A^-1 B`` carries a relative error
of order 1e-8; such comparisons use ``rtol = 1e-7``.
"""

RTOL_DC = 1e-7

import json

import numpy as np
import pytest

from lmi_codesign.cli import main
from lmi_codesign.errors import ChannelError, ModelError
from lmi_codesign.io import read_plant
from lmi_codesign.models.elmo import ElmoConfig, build_elmo, mast_section
from lmi_codesign.models.elmo_summary import summarize
from lmi_codesign.models.piezo import PiezoPatch

Ls, ms, RHO = 4.06, 2.737, 2.737 / 4.06
# the check values below are those of the tabulated mast EI (the model's default is calibrated)
TAB = "tabulated"
BARE = dict(patch_stiffness=False, patch_mass=False, variant=TAB)


@pytest.fixture(scope="module")
def tab():
    return build_elmo(variant=TAB)


@pytest.fixture(scope="module")
def bare():
    return build_elmo(**BARE)


def analytic_mass_matrix(n, mt, patches=False):
    """Rigid mass at G of hub + straight mast along x from P = (0, 1) + point payload."""
    Lm = n * Ls
    m = 500 + n * ms + mt
    sx = RHO * Lm**2 / 2 + mt * Lm            # static moment along x (couples y and theta)
    sy = n * ms + mt                          # mass at y = 1 (couples x and theta)
    J = 250 + RHO * (Lm**3 / 3 + Lm) + mt * (Lm**2 + 1)
    if patches:
        p = PiezoPatch(0.0)
        for k in range(n):
            xc = k * Ls + p.length / 2
            m += p.mass
            sx += p.mass * xc
            sy += p.mass
            J += p.mass * (xc**2 + p.length**2 / 12 + 1)
    return np.array([[m, 0, -sy], [0, m, sx], [-sy, sx, J]])


def test_rigid_mass_matrix_matches_titop_check_matrix(bare):
    M = bare.rigid_mass_matrix(60.0)
    check = np.array([[568.2, 0, -68.2], [0, 568.2, 780.8], [-68.2, 780.8, 9625.4]])  # docs/titop.rst
    np.testing.assert_allclose(M, check, atol=0.05)
    np.testing.assert_allclose(M, analytic_mass_matrix(3, 60.0), rtol=RTOL_DC, atol=1e-6)


@pytest.mark.parametrize("n,mt", [(1, 70.0), (3, 65.0), (5, 60.0)])
def test_rigid_mass_matrix_with_patches_is_analytic_and_equals_inverse_dc_dynamics(n, mt):
    model = build_elmo(segments=n, payload_mass=mt, variant=TAB)
    M = model.rigid_mass_matrix()
    np.testing.assert_allclose(M, analytic_mass_matrix(n, mt, patches=True), rtol=RTOL_DC,
                               atol=1e-6)
    # the same matrix through the hub's direct dynamics of the closed assembly
    acc = model.acceleration_system().subsystem(["Fx_hub", "Fy_hub", "T_hub"],
                                                ["ax_hub", "ay_hub", "theta_ddot"])
    np.testing.assert_allclose(np.linalg.inv(acc.dcgain()), M, rtol=RTOL_DC, atol=1e-6)


def test_first_mode_antiresonance_and_mass_sensitivity_match_elmo_check_values(bare):
    f = bare.flexible_frequencies(60.0)
    assert f[0] == pytest.approx(0.4351, abs=5e-5)                      # docs/titop.rst, docs/elmo.rst
    assert bare.flexible_frequencies(70.0)[0] / f[0] - 1 == pytest.approx(-0.014, abs=5e-4)
    acc = bare.acceleration_system(60.0).subsystem(["T_hub"], ["theta_ddot"])
    zeros = np.linalg.eigvals(acc.A - acc.B @ acc.C / acc.D[0, 0])
    z1 = np.min(np.abs(zeros[zeros.imag > 0])) / (2 * np.pi)
    assert z1 == pytest.approx(0.0860, abs=5e-5)                          # docs/elmo.rst
    assert acc.D[0, 0] == pytest.approx(1 / 250, rel=5e-3)               # high-frequency 1/J_h
    clamped = build_elmo(hub="clamped", **BARE).flexible_frequencies(60.0)[0]
    assert clamped == pytest.approx(0.081, abs=5e-4)                      # docs/elmo.rst


@pytest.mark.parametrize("variant", ["tabulated", "calibrated"])
def test_truncation_with_static_augmentation_keeps_first_frequency(variant):
    full = build_elmo(variant=variant, modes=None).flexible_frequencies()
    for modes in (1, 2, 4):
        f = build_elmo(variant=variant, modes=modes).flexible_frequencies()
        assert abs(f[0] / full[0] - 1) < 1e-3
        assert abs(f[1] / full[1] - 1) < 1e-3
    plain = build_elmo(variant=variant, modes=2, static_augmentation=False).flexible_frequencies()
    assert plain[0] / full[0] - 1 > 0.05          # docs/titop.rst: +7.2 % without it


def test_calibration_solves_for_the_paper_first_mode():
    cal = build_elmo(**{**BARE, "variant": "calibrated"})
    assert cal.flexible_frequencies()[0] == pytest.approx(0.62, rel=1e-6)
    assert cal.ei_factor == pytest.approx(2.03, abs=0.005)                # docs/elmo.rst
    acc = cal.acceleration_system().subsystem(["T_hub"], ["theta_ddot"])
    zeros = np.linalg.eigvals(acc.A - acc.B @ acc.C / acc.D[0, 0])
    assert np.min(np.abs(zeros[zeros.imag > 0])) / (2 * np.pi) == pytest.approx(0.1225, abs=5e-5)
    other = build_elmo(variant="calibrated", segments=2)
    assert other.flexible_frequencies()[0] == pytest.approx(0.62, rel=1e-6)
    assert other.ei_factor < cal.ei_factor    # a shorter mast needs less stiffness


def test_tip_misalignment_compliance_bare_mast_is_l3_over_3ei():
    model = build_elmo(hub="clamped", **BARE)
    Lm = 3 * Ls
    c = model.acceleration_system().subsystem(["Fy_tip"], ["y_tip"]).dcgain()[0, 0]
    assert c == pytest.approx(6.2350e-2, abs=5e-6)                      # docs/titop.rst
    assert c == pytest.approx(Lm**3 / (3 * mast_section().EI), rel=RTOL_DC)


def test_tip_misalignment_compliance_with_patch_zones_is_analytic():
    model = build_elmo(hub="clamped", modes=2, variant=TAB)
    Lm, EI = 3 * Ls, mast_section().EI
    p = PiezoPatch(0.0)
    dEI = p.section_increment()[1]
    c = Lm**3 / (3 * EI)
    for k in range(3):
        a, b = k * Ls, k * Ls + p.length
        c -= ((Lm - a) ** 3 - (Lm - b) ** 3) / 3 * (1 / EI - 1 / (EI + dEI))
    got = model.acceleration_system().subsystem(["Fy_tip"], ["y_tip"]).dcgain()[0, 0]
    assert got == pytest.approx(c, rel=RTOL_DC)


def test_piezo_static_authority_matches_check_values_and_beam_theory(tab):
    s = summarize(tab)
    auth = np.array(s.patch["tip_authority"])
    np.testing.assert_allclose(np.abs(auth) * 1e6, [0.63, 0.42, 0.21], atol=0.006)  # docs/titop.rst
    p = PiezoPatch(0.0)
    rot = p.actuation_gain * p.length / (mast_section().EI + p.section_increment()[1])
    lever = np.array([3 * Ls - (k * Ls + p.length / 2) for k in range(3)])
    # rtol 1e-5: a self-equilibrated load excites many assembled modes whose contributions to
    # the static tip deflection largely cancel; the DC gain of the realization loses ~1e-6
    np.testing.assert_allclose(auth, rot * lever, rtol=1e-5)
    np.testing.assert_allclose(s.patch["charge_per_volt_dc"], 1.856e-8, atol=0.0005e-8)


def test_assembled_v_to_q_is_collocated():
    acc = build_elmo(damping=0.0, variant=TAB).acceleration_system()
    for k in (1, 3):
        sub = acc.subsystem([f"v{k}"], [f"Q{k}"])
        p = np.sort(np.abs(sub.poles().imag))[::2]
        z = np.linalg.eigvals(sub.A - sub.B @ sub.C / sub.D[0, 0])
        z = np.sort(np.abs(z.imag))[::2]
        tol = 1e-8 * p
        assert np.all(p <= z + tol) and np.all(z[:-1] <= p[1:] + tol[1:])
        assert z[0] > p[0] * (1 + 1e-6)        # the first flexible mode is coupled
        assert sub.dcgain()[0, 0] > PiezoPatch(0.0).blocked_capacitance


@pytest.mark.parametrize("mass", [60.0, 62.5, 67.3, 70.0])
def test_lfr_at_delta_equals_direct_rebuild_with_that_mass(tab, mass):
    closed = tab.closed_system(mass)
    direct = tab.direct_system(mass)
    assert closed.inputs == direct.inputs and closed.outputs == direct.outputs
    assert closed.states == direct.states
    for a, b in ((closed.A, direct.A), (closed.B, direct.B), (closed.C, direct.C),
                 (closed.D, direct.D)):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())
    plant = tab.plant(["T_tip"], ["T_hub"], ["y_tip"], ["theta"])
    via_plant = plant.with_parameters({"payload_mass": mass}).system
    ref = direct.subsystem(["T_tip", "T_hub"], ["y_tip", "theta"])
    w = np.array([0.3, 2.0, 13.0])
    np.testing.assert_allclose(via_plant.freqresp(w), ref.freqresp(w), rtol=RTOL_DC)


def test_hub_angle_is_a_double_integrator_of_the_hub_acceleration(tab):
    full = tab.closed_system()
    lam = full.poles()
    at_zero = np.abs(lam) < 1e-9
    assert np.count_nonzero(at_zero) == 2
    assert np.all(lam[~at_zero].real < 0)
    assert set(tab.rigid_states) <= set(full.states)
    s = 1j * 1.3
    G = full.subsystem(["T_hub", "T_tip"], ["theta", "theta_dot", "theta_ddot"]).evaluate(s)
    np.testing.assert_allclose(G[2], s**2 * G[0], rtol=1e-10)
    np.testing.assert_allclose(G[1], s * G[0], rtol=1e-10)
    # the misalignment and the charges do not see the rigid motion
    cols = [full.states.index(x) for x in tab.rigid_states]
    rows = full.output_index(["y_tip"] + list(tab.charges))
    assert np.all(full.C[np.ix_(rows, cols)] == 0)
    # the acceleration perturbation enters theta_ddot one-to-one at all frequencies
    a = full.subsystem(["a_dist_hub"], ["theta_ddot", "y_tip"]).evaluate(s)
    assert a[0, 0] == pytest.approx(1.0, rel=1e-12) and abs(a[1, 0]) < 1e-12


def test_strategy_plants_channels_and_no_algebraic_loop(tab):
    sizes = {"I": (1, 1), "II": (1, 2), "III": (4, 4), "IV": (4, 5)}
    for name, (nu, ny) in sizes.items():
        p = tab.strategy_plant(name)
        assert (len(p.u), len(p.y)) == (nu, ny)
        assert p.w_delta == ("w_mass_x", "w_mass_y") and p.parameters[0].name == "payload_mass"
        assert np.all(p.D22 == 0)            # bridged charges: no feedthrough from v or T
        assert p.metadata["strategy"] == name
    p = tab.strategy_plant("IV", lfr=False, payload_mass=66.0)
    assert p.z == ("theta_ddot", "z_y_tip") and not p.parameters
    assert p.metadata["payload_mass"] == 66.0
    with pytest.raises(ChannelError, match="lfr=False"):
        tab.plant(["T_tip"], ["T_hub"], ["y_tip"], ["theta"], payload_mass=61.0)
    with pytest.raises(ChannelError, match="strategy"):
        tab.strategy_plant("V")
    with pytest.raises(ChannelError):
        tab.plant(["T_nowhere"], ["T_hub"], ["y_tip"], ["theta"])


@pytest.mark.parametrize("kwargs,match", [
    (dict(segments=0), "at least one"), (dict(segments=-2), "at least one"),
    (dict(payload_mass=75.0), "outside"), (dict(payload_mass=59.9), "outside"),
    (dict(patch_position=4.0), "outside"), (dict(patch_position=(0.0, 1.0)), "positions"),
    (dict(variant="exact"), "variant"), (dict(damping=-0.01), "damping"),
    (dict(mass_range=(70.0, 60.0)), "range"), (dict(eps33=1.59e-12), "k31"),
    (dict(hub="floating"), "hub"), (dict(modes=0), "modes")])
def test_bad_elmo_options_raise_model_error(kwargs, match):
    with pytest.raises(ModelError, match=match):
        ElmoConfig(**kwargs)


def test_mass_outside_range_on_an_existing_model_raises(tab):
    with pytest.raises(ModelError, match="outside"):
        tab.closed_system(71.0)


def test_summary_lists_ours_beside_the_paper(tab):
    s = summarize(tab)
    d = s.to_dict()
    assert d["flexible_frequencies_hz"] == sorted(d["flexible_frequencies_hz"])
    assert d["paper"]["first_flexible_mode_hz"] == 0.62
    assert d["paper"]["inertia_G_kgm2"] == 9800.0
    text = s.format()
    for needle in ("0.62 Hz", "9800", "1.59e-08", "17", "double integrator"):
        assert needle in text
    assert s.n_states == tab.system.n_states == 2 + 3 * 2 * (4 + 3 + 1)


def test_cli_json_and_export(tmp_path, capsys):
    assert main(["model", "elmo", "--json", "--variant", "calibrated", "--segments", "2"]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("variant", "segments", "payload_mass", "n_states", "flexible_frequencies_hz",
                "rigid_mass_matrix_G"):
        assert key in d
    assert d["variant"] == "calibrated" and d["segments"] == 2
    assert d["flexible_frequencies_hz"][0] == pytest.approx(0.62, rel=1e-6)
    assert np.asarray(d["rigid_mass_matrix_G"]).shape == (3, 3)
    out = tmp_path / "elmo.json"
    assert main(["model", "elmo", "--export", str(out), "--strategy", "III"]) == 0
    capsys.readouterr()
    p = read_plant(out)
    ref = build_elmo().strategy_plant("III")          # the command's default model
    assert p.u == ref.u and p.y == ref.y and p.w_delta == ref.w_delta
    np.testing.assert_allclose(p.system.A, ref.system.A)
    mat = tmp_path / "elmo.mat"
    assert main(["model", "elmo", "--export", str(mat), "--mass", "64"]) == 0
    capsys.readouterr()
    pm = read_plant(mat)
    refm = build_elmo(payload_mass=64.0).strategy_plant("IV", lfr=False)
    np.testing.assert_allclose(pm.B2, refm.B2, rtol=1e-12)
    np.testing.assert_allclose(pm.C1, refm.C1, rtol=1e-12)
    assert main(["model", "elmo", "--mass", "90"]) == 2
    assert main(["model", "elmo", "--segments", "0"]) == 2
    capsys.readouterr()


def test_channel_selection_duplicates_shared_signals_and_convenience_builders(tab):
    from lmi_codesign.models.elmo import elmo_plant, elmo_system
    p = tab.plant(w=["T_hub", "T_tip"], u=["T_hub"], z=["theta", "y_tip"], y=["theta"],
                  lfr=False)
    assert p.w == ("w_T_hub", "T_tip") and p.z == ("z_theta", "y_tip")
    np.testing.assert_allclose(p.B1[:, 0], p.B2[:, 0])
    np.testing.assert_allclose(p.C1[0], p.C2[0])
    sysm = elmo_system(segments=2)
    assert {"v1", "v2", "w_mass_x"} <= set(sysm.inputs)
    assert {"gc1", "gc2", "Q2", "z_mass_y"} <= set(sysm.outputs) and "gc3" not in sysm.outputs
    q = elmo_plant(segments=2, w=["T_tip"], u=["T_hub", "v1", "v2"], z=["y_tip"],
                   y=["theta", "gc1", "gc2"])
    assert q.parameters[0].name == "payload_mass" and len(q.u) == 3
    with pytest.raises(ChannelError, match="twice"):
        tab.plant(["T_tip", "T_tip"], ["T_hub"], ["y_tip"], ["theta"])


# ---------------------------------------------------------------- damping model (issue: v2)
@pytest.mark.parametrize("variant", ["tabulated", "calibrated"])
def test_assembled_damping_puts_the_ratio_on_every_free_floating_mode(variant):
    """Classical modal damping: |lambda| of the damped modes equals the undamped assembled
    frequency and every ratio is the configured one at the nominal mass (analytic property of
    C_a = 2 xi M V Lambda^(1/2) V' M); other masses of the range stay close to it."""
    from lmi_codesign.models.damping import modal_frequencies_and_damping

    damped = build_elmo(variant=variant, damping=0.005)
    undamped = build_elmo(variant=variant, damping=0.0)
    f_d, z_d = modal_frequencies_and_damping(damped.acceleration_system(60.0).A)
    lam0 = np.linalg.eigvals(undamped.acceleration_system(60.0).A)
    f_0 = np.sort(np.abs(lam0[lam0.imag > 0])) / (2 * np.pi)
    np.testing.assert_allclose(f_d, f_0, rtol=1e-8)
    np.testing.assert_allclose(z_d, 0.005, rtol=1e-6)
    _, z70 = modal_frequencies_and_damping(damped.acceleration_system(70.0).A)
    assert np.all(np.abs(z70 - 0.005) < 0.0005)          # a fixed C_a on a heavier payload


def test_component_damping_leaves_the_assembled_modes_lighter():
    """The old model (0.5 % on the clamped segment modes): the first assembled mode gets only
    ~0.04 % (the figure that motivated the assembled default)."""
    from lmi_codesign.models.damping import modal_frequencies_and_damping

    comp = build_elmo(variant="calibrated", damping_model="component")
    _, z = modal_frequencies_and_damping(comp.acceleration_system(60.0).A)
    assert 2e-4 < z[0] < 6e-4


def test_assembled_damping_keeps_the_kinematics_of_the_ports():
    """The damping force enters through eta'', so theta_ddot stays the derivative of
    theta_dot, and the LFR closed at a mass equals the direct rebuild at that mass."""
    model = build_elmo(variant="calibrated")
    sys = model.closed_system(66.0)
    H = [sys.evaluate(s) for s in (0.3j + 0.05, 2.0j)]
    it, itd, itdd = sys.output_index(["theta", "theta_dot", "theta_ddot"])
    for s, h in zip((0.3j + 0.05, 2.0j), H):
        np.testing.assert_allclose(h[itdd], s * h[itd], rtol=1e-9, atol=1e-14)
        np.testing.assert_allclose(h[itd], s * h[it], rtol=1e-9, atol=1e-14)
    direct = model.direct_system(66.0)
    for s in (0.7j, 5.0j + 0.1):
        np.testing.assert_allclose(sys.evaluate(s), direct.evaluate(s), rtol=1e-7, atol=1e-12)


def test_mass_normalization_is_the_papers():
    """delta = 0 at the nominal 60 kg, delta = 1 at 70 kg (paper Sec. 2.3: 0 is the nominal,
    payload expected around 60 kg, range [60, 70] kg); below 60 kg is refused."""
    model = build_elmo(variant=TAB)
    p = model.parameter
    assert (p.nominal, p.scale) == (60.0, 10.0)
    assert p.to_delta(60.0) == 0.0 and p.to_delta(70.0) == 1.0
    with pytest.raises(ModelError, match="outside"):
        model.closed_system(59.0)
    with pytest.raises(ModelError, match="nominal"):
        ElmoConfig(nominal_mass=75.0)


def test_summary_lists_modes_damping_and_hub_zero():
    s = summarize(build_elmo(variant="calibrated")).to_dict()
    assert s["damping_model"] == "assembled"
    assert s["first_mode_hz"] == pytest.approx(0.62, abs=5e-4)
    assert s["first_mode_damping"] == pytest.approx(0.005, rel=1e-6)
    assert s["hub_zeros"][0]["frequency_hz"] == pytest.approx(0.1225, abs=2e-3)  # ELMO check
    assert 0 < s["hub_zeros"][0]["damping"] < 0.005


def test_assembled_damping_on_a_long_chain():
    """Five segments: the assembled modal mass is ill-conditioned (cond ~ 1e10), the damping
    matrix is built without inverting it and still gives the ratio on every mode."""
    from lmi_codesign.models.damping import modal_frequencies_and_damping

    acc = build_elmo(segments=5, variant=TAB).acceleration_system(60.0)
    _, z = modal_frequencies_and_damping(acc.A)
    np.testing.assert_allclose(z, 0.005, rtol=1e-6)


def test_library_and_commands_default_to_the_same_model():
    # one default everywhere: a design tuned by `lmi-codesign elmo` and evaluated through the API
    # (build_elmo()) sees the same mast stiffness
    from lmi_codesign.cli import build_parser
    from lmi_codesign.elmo.pipeline import RunOptions

    parser = build_parser()
    assert ElmoConfig().variant == "calibrated"
    assert RunOptions().variant == ElmoConfig().variant
    assert parser.parse_args(["elmo"]).variant == ElmoConfig().variant
    assert parser.parse_args(["model", "elmo"]).variant == ElmoConfig().variant
    assert build_elmo().ei_factor == pytest.approx(build_elmo(variant="calibrated").ei_factor,
                                                   rel=0, abs=0)

"""Piezo-actuated TITOP segment: patch data, v -> Q collocation, static authority, errors.

Reference values: laminar-piezo formulas evaluated by hand from the ELMO table (Perez et al.
2016) and the check values of docs/titop.rst (independent FE model of the project lead).
"""

import numpy as np
import pytest

from lmi_codesign.errors import ModelError
from lmi_codesign.models.piezo import PiezoPatch
from lmi_codesign.models.titop import BeamSegment, TitopOptions, titop_segment

L, EA, EI, RHO_A = 4.06, 4.448e6, 9660.225, 2.737 / 4.06
PATCH = PiezoPatch(0.0)                                       # ELMO defaults, root of segment
# hand values: g_a = E_p d31 b_p z_p, C_T = eps b l / t, C_S = (eps - d31^2 E_p) b l / t
G_A = 50e9 * -150e-12 * 0.03 * 0.0715
C_T = 1.59e-8 * 0.03 * 0.08 / 0.002
C_S = (1.59e-8 - (150e-12) ** 2 * 50e9) * 0.03 * 0.08 / 0.002
DEI = 50e9 * 0.03 * 0.002 * (0.0715**2 + 0.002**2 / 12)     # patch parallel-axis stiffness


def segment(stiff=True, mass=False, patch=PATCH, n_el=10):
    return BeamSegment(L, EA, EI, RHO_A, (patch,), n_el, patch_stiffness=stiff, patch_mass=mass)


def sys_of(seg, **opts):
    return titop_segment(seg, TitopOptions(**opts), "s").system


def test_patch_constants_match_hand_values_and_titop_check_values():
    assert PATCH.actuation_gain == pytest.approx(G_A, rel=1e-12)
    assert PATCH.free_capacitance == pytest.approx(C_T, rel=1e-12)
    assert PATCH.blocked_capacitance == pytest.approx(C_S, rel=1e-12)
    # docs/titop.rst: g_a = -1.61e-2 N m/V, C_T = 19.1 nF, C_S = 17.7(3) nF, k31^2 = 0.071
    assert PATCH.actuation_gain == pytest.approx(-1.61e-2, abs=5e-5)
    assert PATCH.free_capacitance == pytest.approx(19.1e-9, abs=0.05e-9)
    assert PATCH.blocked_capacitance == pytest.approx(1.773e-8, abs=0.0005e-8)
    assert PATCH.k31_squared == pytest.approx(0.071, abs=5e-4)
    assert PATCH.mass == pytest.approx(7600 * 0.03 * 0.002 * 0.08)


@pytest.mark.parametrize("stiff", [True, False])
def test_dc_capacitance_is_blocked_plus_strain_term(stiff):
    # a self-equilibrated moment pair on a cantilever bends only the patch zone:
    # Q/v(0) = C_S + g_a^2 l_p / EI_local (beam theory)
    s = sys_of(segment(stiff), modes=None)
    q = s.subsystem(["s.v1"], ["s.Q1"]).dcgain()[0, 0]
    ei_local = EI + (DEI if stiff else 0.0)
    assert q == pytest.approx(C_S + G_A**2 * 0.08 / ei_local, rel=1e-9)
    assert q > C_S


def test_dc_capacitance_and_first_pole_zero_pair_match_titop_check_values():
    s = sys_of(segment(stiff=True), modes=None, damping=0.0)
    sub = s.subsystem(["s.v1"], ["s.Q1"])
    assert sub.dcgain()[0, 0] == pytest.approx(1.856e-8, abs=0.0005e-8)   # docs/titop.rst
    poles = np.sort(np.abs(sub.poles().imag))[::2] / (2 * np.pi)
    zeros = np.linalg.eigvals(sub.A - sub.B @ sub.C / sub.D[0, 0])
    zeros = np.sort(np.abs(zeros.imag))[::2] / (2 * np.pi)
    assert poles[0] == pytest.approx(4.163, abs=5e-4)                      # docs/titop.rst
    assert zeros[0] == pytest.approx(4.166, abs=5e-4)


@pytest.mark.parametrize("modes", [None, 3])
def test_v_to_q_is_collocated_poles_and_zeros_interlace(modes):
    sub = sys_of(segment(), modes=modes, damping=0.0).subsystem(["s.v1"], ["s.Q1"])
    p = np.sort(np.abs(sub.poles().imag))[::2]
    z = np.linalg.eigvals(sub.A - sub.B @ sub.C / sub.D[0, 0])
    assert np.max(np.abs(z.real)) < 1e-6 * np.max(np.abs(z))    # zeros on the imaginary axis
    z = np.sort(np.abs(z.imag))[::2]
    assert p.size == z.size
    # p1 <= z1 <= p2 <= z2 <= ... (positive residues Phi_v^2: zeros just above the poles);
    # equality only for modes the patch does not couple to (the axial ones), which cancel
    tol = 1e-9 * p
    assert np.all(p <= z + tol)
    assert np.all(z[:-1] <= p[1:] + tol[1:])
    coupled = (z - p) > tol
    assert np.all(coupled[:4])            # the bending modes are all coupled
    # uncoupled: one axial mode per element (full basis), or the axial static vector at Q
    n_axial = segment().mesh().n_nodes - 1 if modes is None else 1
    assert np.count_nonzero(~coupled) == n_axial


def test_bridged_charge_has_no_feedthrough_and_equals_q_minus_cs_v():
    s = sys_of(segment(), modes=4, damping=0.005)
    i_v = s.input_index(["s.v1"])[0]
    gc, Q = s.output_index(["s.gc1", "s.Q1"])
    assert np.all(s.D[gc] == 0)
    np.testing.assert_allclose(s.C[gc], s.C[Q])
    assert s.D[Q, i_v] == pytest.approx(C_S, rel=1e-12)


def test_static_authority_reciprocity_and_self_equilibrium():
    s = sys_of(segment(stiff=True), modes=2, static_augmentation=True)
    dc = s.dcgain()
    v = s.input_index(["s.v1"])[0]
    dQ = s.output_index(["s.d_Q[x]", "s.d_Q[y]", "s.d_Q[t]"])
    WQ = s.input_index(["s.W_Q[x]", "s.W_Q[y]", "s.W_Q[t]"])
    Q = s.output_index(["s.Q1"])[0]
    WP = s.output_index(["s.W_P[x]", "s.W_P[y]", "s.W_P[t]"])
    ei_local = EI + DEI
    # beam theory: uniform moment g_a v on [0, l_p]
    rot = G_A * 0.08 / ei_local
    assert dc[dQ[2], v] == pytest.approx(rot, rel=1e-9)
    assert dc[dQ[1], v] == pytest.approx(rot * (L - 0.04), rel=1e-9)
    # Maxwell-Betti: d(displacement at Q)/dv == d(charge)/d(load at Q)
    np.testing.assert_allclose(dc[dQ, v], dc[Q, WQ], rtol=1e-9, atol=1e-18)
    # a self-equilibrated load produces no static reaction at the clamp
    np.testing.assert_allclose(dc[WP, v], 0.0, atol=1e-12)


def test_patch_mass_and_stiffness_enter_the_rigid_mass_and_the_modes():
    from lmi_codesign.models.titop import clamped_modes
    bare = clamped_modes(segment(stiff=False, mass=False))
    heavy = clamped_modes(segment(stiff=False, mass=True))
    assert heavy.M_PP[0, 0] - bare.M_PP[0, 0] == pytest.approx(PATCH.mass, rel=1e-12)
    # the patch's static moment about P: m_p * x_c with x_c = 0.04 m
    assert heavy.M_PP[1, 2] - bare.M_PP[1, 2] == pytest.approx(PATCH.mass * 0.04, rel=1e-12)
    stiff = clamped_modes(segment(stiff=True, mass=False))
    assert stiff.omega[0] > bare.omega[0]


def test_several_patches_on_one_segment():
    seg = BeamSegment(L, EA, EI, RHO_A, (PiezoPatch(0.0), PiezoPatch(2.0, offset=-0.0715)))
    s = sys_of(seg, modes=None)
    dc = s.subsystem(["s.v1", "s.v2"], ["s.Q1", "s.Q2"]).dcgain()
    np.testing.assert_allclose(dc, dc.T, rtol=1e-10, atol=1e-12 * dc[0, 0])   # reciprocity
    assert abs(dc[0, 1]) < 1e-3 * dc[0, 0]          # disjoint patches: no static coupling


@pytest.mark.parametrize("start", [-0.01, 4.0, 4.1])
def test_patch_outside_its_segment_raises_model_error(start):
    with pytest.raises(ModelError, match="patch|start"):
        BeamSegment(L, EA, EI, RHO_A, (PiezoPatch(start),))


def test_paper_permittivity_is_rejected_as_non_physical():
    with pytest.raises(ModelError, match="k31"):
        PiezoPatch(0.0, eps33=1.59e-12)


@pytest.mark.parametrize("field", ["length", "width", "thickness", "modulus", "eps33", "density"])
def test_non_positive_patch_data_raise_model_error(field):
    with pytest.raises(ModelError, match=field):
        PiezoPatch(0.0, **{field: 0.0})

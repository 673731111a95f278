"""Planar beam finite elements and the monolithic frame model, against analytic beam theory."""

import numpy as np
import pytest
from scipy.optimize import brentq

from lmi_codesign.errors import ModelError
from lmi_codesign.models.fe import (BeamMesh, BeamSection, FrameModel, element_matrices,
                                    natural_frequencies, planar_rotation)

EA, EI, RHO_A, L = 4.4e6, 9.66e3, 0.674, 4.06
SEC = BeamSection(EA, EI, RHO_A)


def beta_l(equation, guesses):
    """Roots of a frequency equation (Euler-Bernoulli theory), bracketed around guesses."""
    return [brentq(equation, g - 0.3, g + 0.3, xtol=1e-14) for g in guesses]


# cos(bL) cosh(bL) = -1 (clamped-free): 1.8751, 4.6941, 7.8548 (e.g. Géradin & Rixen, table 5.2)
CANTILEVER = beta_l(lambda x: np.cos(x) * np.cosh(x) + 1.0, [1.8751, 4.6941, 7.8548])
# cos(bL) cosh(bL) = 1 (free-free): 4.7300, 7.8532
FREE_FREE = beta_l(lambda x: np.cos(x) * np.cosh(x) - 1.0, [4.7300, 7.8532])


def cantilever_frequencies(n_el):
    K, M = BeamMesh.uniform(L, SEC, n_el).matrices()
    free = slice(3, None)  # clamp node 0
    f, n_rigid = natural_frequencies(K[free, free], M[free, free])
    assert n_rigid == 0
    return f


def test_root_values_are_the_textbook_ones():
    np.testing.assert_allclose(CANTILEVER, [1.8751, 4.6941, 7.8548], atol=1e-4)
    np.testing.assert_allclose(FREE_FREE, [4.7300, 7.8532], atol=1e-4)


def test_element_matrices_symmetric_rigid_null_space_and_mass():
    K, M = element_matrices(0.7, SEC)
    np.testing.assert_allclose(K, K.T, atol=0)
    np.testing.assert_allclose(M, M.T, atol=0)
    # rigid translations and the rigid rotation (v = x * phi) produce no strain
    l = 0.7
    rigid = np.array([[1, 0, 0, 1, 0, 0], [0, 1, 0, 0, 1, 0], [0, 0, 1, 0, l, 1]], float).T
    np.testing.assert_allclose(K @ rigid, 0, atol=1e-9 * np.abs(K).max())
    # kinetic energy of a unit translation = total mass
    for d in rigid.T[:2]:
        assert d @ M @ d == pytest.approx(RHO_A * l, rel=1e-14)
    # rotary inertia about node 1 of the rigid rotation = m l^2 / 3
    assert rigid[:, 2] @ M @ rigid[:, 2] == pytest.approx(RHO_A * l**3 / 3, rel=1e-14)


def test_cantilever_frequencies_match_euler_bernoulli_within_discretization_error():
    exact = np.array(CANTILEVER) ** 2 * np.sqrt(EI / (RHO_A * L**4)) / (2 * np.pi)
    f10 = cantilever_frequencies(10)
    f20 = cantilever_frequencies(20)
    err10 = np.abs(f10[:3] / exact - 1)
    err20 = np.abs(f20[:3] / exact - 1)
    # Hermite cubics with consistent mass converge as h^4 from above
    assert np.all(f10[:3] >= exact * (1 - 1e-12))
    assert np.all(err10 < [2e-6, 5e-5, 4e-4])
    assert np.all(err20 < err10 / 12)   # ~h^4: 16x per halving


def test_cantilever_static_tip_compliance_is_l3_over_3ei():
    mesh = BeamMesh.uniform(L, SEC, 7)
    K, _ = mesh.matrices()
    Kf = K[3:, 3:]
    f = np.zeros(Kf.shape[0])
    f[-2] = 1.0  # unit transverse tip force
    u = np.linalg.solve(Kf, f)
    assert u[-2] == pytest.approx(L**3 / (3 * EI), rel=1e-12)   # Hermite elements: nodally exact
    assert u[-1] == pytest.approx(L**2 / (2 * EI), rel=1e-12)
    f[:] = 0
    f[-3] = 1.0
    assert np.linalg.solve(Kf, f)[-3] == pytest.approx(L / EA, rel=1e-12)


def test_free_free_beam_has_three_rigid_modes_and_the_analytic_frequencies():
    fm = FrameModel()
    n0 = fm.add_node((0.0, 0.0))
    fm.add_beam(n0, 0.3, BeamMesh.uniform(L, SEC, 20))
    f, n_rigid = fm.frequencies()
    assert n_rigid == 3
    exact = np.array(FREE_FREE) ** 2 * np.sqrt(EI / (RHO_A * L**4)) / (2 * np.pi)
    np.testing.assert_allclose(f[:2], exact, rtol=5e-5)   # 20 elements


def test_frame_model_is_rotation_invariant_and_rigid_links_carry_the_body():
    def model(angle):
        fm = FrameModel()
        g = fm.add_rigid_body(500.0, 250.0, (0.0, 0.0))
        p = fm.add_node(planar_rotation(angle)[:2, :2] @ np.array([0.0, 1.0]))
        fm.link(p, g)
        tip = fm.add_beam(p, angle, BeamMesh.uniform(3 * L, SEC, 12))[-1]
        fm.add_mass(tip, np.diag([60.0, 60.0, 0.0]))
        return fm.frequencies(count=8)
    f0, r0 = model(0.0)
    f1, r1 = model(1.1)
    assert r0 == r1 == 3
    np.testing.assert_allclose(f0, f1, rtol=1e-9)


def test_mesh_breakpoints_become_nodes_and_overlays_apply():
    mesh = BeamMesh.uniform(L, SEC, 4, breakpoints=[0.0, 0.08], overlays=[(0.0, 0.08, 1.0, 2.0,
                                                                            3.0)])
    assert mesh.n_nodes == 6
    assert mesh.nodes[1] == pytest.approx(0.08)
    assert mesh.sections[0].EI == pytest.approx(EI + 2.0)
    assert mesh.sections[1].EI == pytest.approx(EI)
    assert mesh.mass == pytest.approx(RHO_A * L + 3.0 * 0.08)
    assert mesh.node_at(0.08) == 1
    with pytest.raises(ModelError, match="no node"):
        mesh.node_at(0.1)


@pytest.mark.parametrize("kwargs", [dict(EA=0.0, EI=1.0, mass_per_length=1.0),
                                    dict(EA=1.0, EI=-2.0, mass_per_length=1.0),
                                    dict(EA=1.0, EI=1.0, mass_per_length=float("nan"))])
def test_bad_sections_raise_model_error(kwargs):
    with pytest.raises(ModelError, match="positive"):
        BeamSection(**kwargs)


def test_bad_meshes_raise_model_error():
    with pytest.raises(ModelError, match="length"):
        BeamMesh.uniform(-1.0, SEC, 3)
    with pytest.raises(ModelError, match="elements"):
        BeamMesh.uniform(1.0, SEC, 0)
    with pytest.raises(ModelError, match="outside"):
        BeamMesh.uniform(1.0, SEC, 3, breakpoints=[1.5])
    with pytest.raises(ModelError, match="element length"):
        element_matrices(0.0, SEC)

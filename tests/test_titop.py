"""Non-actuated TITOP beam segment: clamped modes, DC properties, static compliance, errors."""

import numpy as np
import pytest
from scipy.optimize import brentq

from lmi_codesign.errors import ModelError
from lmi_codesign.models.titop import (BeamSegment, TitopOptions, clamped_modes, titop_segment)

L, EA, EI, RHO_A = 4.06, 4.448e6, 9660.0, 2.737 / 4.06
SEG = BeamSegment(L, EA, EI, RHO_A, n_elements=10)
AX = ("x", "y", "t")


def sig(block, q, port):
    return [f"{block}.{q}_{port}[{a}]" for a in AX]


def analytic_compliance_Q():
    """Cantilever flexibility at the free end (beam theory), [u, v, phi] x [Fx, Fy, Tz]."""
    return np.array([[L / EA, 0, 0], [0, L**3 / (3 * EI), L**2 / (2 * EI)],
                     [0, L**2 / (2 * EI), L / EI]])


def test_clamped_poles_are_the_cantilever_frequencies():
    roots = [brentq(lambda x: np.cos(x) * np.cosh(x) + 1, g - 0.3, g + 0.3, xtol=1e-14)
             for g in (1.8751, 4.6941, 7.8548)]
    exact = np.array(roots) ** 2 * np.sqrt(EI / (RHO_A * L**4))
    sysm = titop_segment(SEG, TitopOptions(damping=0.0), "s").system
    w = np.sort(np.abs(sysm.poles().imag))[::2]
    np.testing.assert_allclose(w[:3], exact, rtol=4e-4)     # 10 elements, see test_fe


def test_rigid_mass_at_P_is_the_uniform_beam_formula():
    m = RHO_A * L
    expected = np.array([[m, 0, 0], [0, m, m * L / 2], [0, m * L / 2, m * L**2 / 3]])
    md = clamped_modes(SEG)
    np.testing.assert_allclose(md.M_PP, expected, rtol=1e-12, atol=1e-12)
    # residual mass is positive definite (well-posed assemblies)
    assert np.all(np.linalg.eigvalsh(md.D_P0) > 0)


@pytest.mark.parametrize("modes,aug", [(None, True), (2, True), (2, False), (1, False)])
def test_dc_wrench_at_P_is_rigid_whatever_the_truncation(modes, aug):
    s = titop_segment(SEG, TitopOptions(modes=modes, static_augmentation=aug), "s").system
    dc = s.dcgain()
    WP = s.output_index(sig("s", "W", "P"))
    aP = s.input_index(sig("s", "a", "P"))
    WQ = s.input_index(sig("s", "W", "Q"))
    aQ = s.output_index(sig("s", "a", "Q"))
    m = RHO_A * L
    M_PP = np.array([[m, 0, 0], [0, m, m * L / 2], [0, m * L / 2, m * L**2 / 3]])
    tau = np.array([[1, 0, 0], [0, 1, L], [0, 0, 1]])
    np.testing.assert_allclose(dc[np.ix_(WP, aP)], -M_PP, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(dc[np.ix_(WP, WQ)], tau.T, atol=1e-9)
    np.testing.assert_allclose(dc[np.ix_(aQ, aP)], tau, atol=1e-9)


@pytest.mark.parametrize("modes", [None, 2, 1])
def test_static_compliance_at_Q_exact_with_all_modes_or_static_augmentation(modes):
    s = titop_segment(SEG, TitopOptions(modes=modes, static_augmentation=True), "s").system
    dc = s.dcgain()
    C = dc[np.ix_(s.output_index(sig("s", "d", "Q")), s.input_index(sig("s", "W", "Q")))]
    np.testing.assert_allclose(C, analytic_compliance_Q(), rtol=1e-9, atol=1e-15)


def test_truncation_without_augmentation_loses_static_compliance():
    s = titop_segment(SEG, TitopOptions(modes=2, static_augmentation=False), "s").system
    dc = s.dcgain()
    C = dc[np.ix_(s.output_index(sig("s", "d", "Q")), s.input_index(sig("s", "W", "Q")))]
    # the axial direction has no mode among the first two: its compliance is lost entirely
    assert C[0, 0] == pytest.approx(0.0, abs=1e-15)
    assert C[1, 1] < analytic_compliance_Q()[1, 1]


def test_mechanical_feedthrough_is_symmetric_and_modes_are_damped_as_asked():
    s = titop_segment(SEG, TitopOptions(modes=3, damping=0.02), "s").system
    idx_o = s.output_index(sig("s", "a", "Q") + sig("s", "W", "P"))
    idx_i = s.input_index(sig("s", "W", "Q") + sig("s", "a", "P"))
    Dm = s.D[np.ix_(idx_o, idx_i)]
    np.testing.assert_allclose(Dm, Dm.T, atol=1e-12)       # reciprocity (docs/titop.rst)
    lam = s.poles()
    np.testing.assert_allclose(-lam.real / np.abs(lam), 0.02, rtol=1e-10)


def test_augmented_basis_counts_and_caching():
    md = clamped_modes(SEG, TitopOptions(modes=4))
    assert (md.n_dynamic, md.n_static, md.n_modes) == (4, 3, 7)
    assert clamped_modes(SEG, TitopOptions(modes=4)) is md
    full = clamped_modes(SEG, TitopOptions(modes=None))
    assert full.n_modes == full.n_fe_modes == 30
    assert full.n_static == 0
    with pytest.raises(ValueError):
        md.omega[0] = 1.0      # read-only modal data (shared through the cache)


@pytest.mark.parametrize("kwargs,match", [
    (dict(length=0.0), "length"), (dict(length=-4.0), "length"), (dict(EA=0.0), "EA"),
    (dict(EI=-1.0), "EI"), (dict(mass_per_length=0.0), "mass_per_length"),
    (dict(n_elements=0), "n_elements"), (dict(EI=float("inf")), "EI")])
def test_bad_segment_data_raise_model_error(kwargs, match):
    data = dict(length=L, EA=EA, EI=EI, mass_per_length=RHO_A)
    data.update(kwargs)
    with pytest.raises(ModelError, match=match):
        BeamSegment(**data)


@pytest.mark.parametrize("kwargs", [dict(modes=0), dict(modes=1.5), dict(damping=-0.1),
                                    dict(damping=1.0)])
def test_bad_options_raise_model_error(kwargs):
    with pytest.raises(ModelError):
        TitopOptions(**kwargs)

"""H-infinity norm (Bruinsma-Steinbuch): analytic cases, references, hard cases, properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lmi_codesign.norms import hamiltonian_crossings, hinf_norm, sigma, sigma_max
from lmi_codesign.systems import System, static_gain

from _certify_helpers import ab13dd, first_order, second_order, second_order_peak, sweep_norm


@pytest.mark.parametrize("k,a", [(1.0, 1.0), (-4.0, 0.01), (1e-6, 1e6)])
def test_first_order(k, a):
    h = hinf_norm(first_order(k, a))
    assert h.value == pytest.approx(abs(k) / a, rel=1e-10) and h.stable and h.converged
    assert h.peak_frequency == pytest.approx(0.0, abs=1e-6 * a)


@pytest.mark.parametrize("wn,zeta", [(1.0, 0.2), (3.0, 1e-3), (1e-4, 1e-3), (1e5, 1e-3),
                                     (1.0, 0.8)])
def test_second_order_lightly_damped(wn, zeta):
    h = hinf_norm(second_order(wn, zeta))
    assert h.value == pytest.approx(second_order_peak(zeta), rel=1e-9)
    if zeta < 0.5:
        assert h.peak_frequency == pytest.approx(wn * math.sqrt(1 - 2 * zeta**2), rel=1e-6)


def test_singular_vectors():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((6, 6)) - 4 * np.eye(6)
    sys = System(A, rng.standard_normal((6, 3)), rng.standard_normal((2, 6)),
                 0.1 * rng.standard_normal((2, 3)))
    h = hinf_norm(sys)
    assert np.isfinite(h.peak_frequency)
    G = sys.evaluate(1j * h.peak_frequency)
    assert np.allclose(G @ h.v, h.value * h.u, atol=1e-8 * h.value)
    assert np.linalg.norm(h.u) == pytest.approx(1) and np.linalg.norm(h.v) == pytest.approx(1)
    s, u, v = sigma_max(sys, h.peak_frequency)
    assert s == pytest.approx(h.value, rel=1e-12)
    assert sigma(sys, [0.0, h.peak_frequency]).shape == (2, 2)


def test_feedthrough_peak_at_infinity():
    sys = System([[-2.0]], [[1.0]], [[-1.0]], [[1.0]])  # (s+1)/(s+2)
    h = hinf_norm(sys)
    assert h.value == pytest.approx(1.0, rel=1e-12) and h.peak_frequency == math.inf


def test_feedthrough_dominated_peak_at_finite_frequency():
    # 1 + 0.1 wn^2 / (s^2 + 2 zeta wn s + wn^2): peak 1 + 0.1/(2 zeta sqrt(1-zeta^2)) near wn
    # (the two terms add in phase only approximately: compare with the dense sweep)
    base = second_order(1.0, 0.01)
    sys = System(base.A, base.B, 0.1 * base.C, [[1.0]])
    h = hinf_norm(sys)
    assert h.value == pytest.approx(sweep_norm(sys), rel=1e-9)


def test_unstable_and_marginal():
    h = hinf_norm(System([[0.1]], [[1.0]], [[1.0]], [[0.0]]))
    assert h.value == math.inf and not h.stable and math.isnan(h.peak_frequency)
    h = hinf_norm(System([[0.0]], [[1.0]], [[1.0]], [[0.0]]))  # integrator
    assert h.value == math.inf and not h.stable


def test_static_and_empty():
    assert hinf_norm(static_gain([[3.0, 4.0]])).value == pytest.approx(5.0)
    h = hinf_norm(System([[-1.0]], np.zeros((1, 0)), [[1.0]], np.zeros((1, 0))))
    assert h.value == 0.0 and h.stable


def test_badly_scaled_states():
    # the same transfer function in coordinates scaled by 1e-6 .. 1e+6
    base = second_order(2.0, 1e-3)
    T = np.diag([1e6, 1e-6])
    sys = base.similarity(T)
    assert hinf_norm(sys).value == pytest.approx(second_order_peak(1e-3), rel=1e-9)


def test_two_peaks_picks_the_higher():
    # two resonances: peaks ~ c_k / (2 zeta_k w_k^2) = 50 at w = 1 and 500 at w = 10
    A = np.zeros((4, 4))
    for k, (w, z) in enumerate(((1.0, 0.01), (10.0, 0.001))):
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[0, 1], [-w * w, -2 * z * w]]
    B = np.array([[0.0], [1.0], [0.0], [1.0]])
    C = np.array([[1.0, 0.0, 100.0, 0.0]])
    sys = System(A, B, C, [[0.0]])
    h = hinf_norm(sys)
    assert h.value == pytest.approx(sweep_norm(sys, 4000), rel=1e-8)
    assert h.peak_frequency == pytest.approx(10.0, rel=1e-3)


def test_hamiltonian_crossings():
    sys = second_order(1.0, 0.1)  # peak 5.025 at 0.99
    w = hamiltonian_crossings(sys, 3.0)
    assert w.size == 2 and w[0] < 0.99 < w[1]
    for x in w:
        assert sigma_max(sys, x)[0] == pytest.approx(3.0, rel=1e-8)
    assert hamiltonian_crossings(sys, 6.0).size == 0
    with pytest.raises(ValueError):
        hamiltonian_crossings(System([[-1.0]], [[1.0]], [[1.0]], [[2.0]]), 1.0)


def test_rtol_validated():
    with pytest.raises(ValueError):
        hinf_norm(first_order(1, 1), rtol=0)


@pytest.mark.parametrize("seed", range(6))
def test_against_slycot_ab13dd(seed):
    rng = np.random.default_rng(100 + seed)
    n = 8 + 4 * seed
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.1) * np.eye(n)
    sys = System(A, rng.standard_normal((n, 2)), rng.standard_normal((3, n)),
                 rng.standard_normal((3, 2)))
    ref = ab13dd(sys)
    if ref is None:
        pytest.skip("slycot not installed")
    # AB13DD can underestimate (it returns an attained value): ours must not be below it
    assert hinf_norm(sys).value >= ref * (1 - 1e-9)
    assert hinf_norm(sys).value == pytest.approx(ref, rel=1e-8)


def _random(seed: int, kind: str) -> System:
    rng = np.random.default_rng(seed)
    m, p = int(rng.integers(1, 3)), int(rng.integers(1, 3))
    if kind == "modal":
        n2 = int(rng.integers(1, 5))
        A = np.zeros((2 * n2, 2 * n2))
        for k in range(n2):
            w = 10 ** rng.uniform(-2, 2)
            z = 10 ** rng.uniform(-3, -1)
            A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[-z * w, w], [-w, -z * w]]
        T = rng.standard_normal(A.shape) + 2 * np.eye(A.shape[0])
        A = np.linalg.solve(T, A @ T)
    else:
        n = int(rng.integers(1, 10))
        A = rng.standard_normal((n, n))
        A -= (np.max(np.linalg.eigvals(A).real) + 10 ** rng.uniform(-3, 0)) * np.eye(n)
    n = A.shape[0]
    s = 10.0 ** rng.uniform(-6, 6, size=n) if kind == "scaled" else np.ones(n)
    A = A * s[None, :] / s[:, None]
    B = rng.standard_normal((n, m)) / s[:, None]
    C = rng.standard_normal((p, n)) * s[None, :]
    D = rng.standard_normal((p, m)) if rng.random() < 0.4 else np.zeros((p, m))
    return System(A, B, C, D)


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from(["dense", "modal", "scaled"]))
def test_never_below_the_dense_sweep(seed, kind):
    sys = _random(seed, kind)
    h = hinf_norm(sys)
    ref = sweep_norm(sys, n=1000)
    assert h.value >= ref * (1 - 1e-8), (h.value, ref)
    # the value is attained: sigma_max at the returned frequency
    s = sigma_max(sys, h.peak_frequency)[0]
    assert h.value == pytest.approx(s, rel=1e-8)

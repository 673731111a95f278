"""Property tests of the certificate: never a false bound, never a certified unstable loop.

Random continuous-time systems (60 seeds per kind for the bracketing test, which also asserts
a certification rate; hypothesis, derandomized, for the unstable loops): dense random, lightly damped modal (damping 1e-3) in a random non-orthogonal basis, state and
gain scalings of 1e-6 .. 1e+6, and poles close to the imaginary axis. The reference is a dense
frequency sweep refined by a scalar maximization (every value attained, so a lower estimate of
the norm): a certified ``gamma_hi`` must never be below it, and ``gamma_lo`` must not exceed
``sigma_max`` at its own frequency.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lmi_codesign.certify import certify_system
from lmi_codesign.systems import System

from _certify_helpers import exact_gain_squared, sweep_peak

KINDS = ("dense", "modal_1e-3", "scaled", "near_axis", "feedthrough")


def _modal(rng, n2: int, zeta: float, wmin: float, wmax: float) -> np.ndarray:
    A = np.zeros((2 * n2, 2 * n2))
    for k in range(n2):
        w = np.exp(rng.uniform(np.log(wmin), np.log(wmax)))
        z = zeta * rng.uniform(0.5, 2.0)
        wd = w * np.sqrt(1 - z * z)
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[-z * w, wd], [-wd, -z * w]]
    T = rng.standard_normal((2 * n2, 2 * n2)) + 2 * np.eye(2 * n2)
    return np.linalg.solve(T, A @ T)


def random_system(seed: int, kind: str, stable: bool = True) -> System:
    rng = np.random.default_rng(seed)
    m, p = int(rng.integers(1, 4)), int(rng.integers(1, 4))
    if kind == "dense" or kind == "feedthrough":
        n = int(rng.integers(1, 9))
        A = rng.standard_normal((n, n))
        A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.01, 1.0)) * np.eye(n)
    elif kind == "modal_1e-3":
        A = _modal(rng, int(rng.integers(1, 4)), 1e-3, 0.1, 10.0)
    elif kind == "scaled":
        A = _modal(rng, int(rng.integers(1, 4)), 0.05, 0.5, 2.0)
        A = A * 10.0 ** rng.choice([-6.0, -3.0, 3.0, 6.0])
    else:  # near_axis: a pole pair or a real pole at distance ~1e-6 (relative) of the axis
        A = _modal(rng, int(rng.integers(1, 4)), 0.2, 0.2, 5.0)
        ev = np.linalg.eigvals(A)
        A = A + (np.max(ev.real) * -1.0 - 1e-6 * np.min(np.abs(ev))) * np.eye(A.shape[0])
    n = A.shape[0]
    if not stable:
        # move the rightmost pole(s) to the right half plane by a random amount
        A = A + (-np.max(np.linalg.eigvals(A).real) + 10.0 ** rng.uniform(-6, 0)
                 * max(1.0, float(np.max(np.abs(np.linalg.eigvals(A)))))) * np.eye(n)
    # state scaling 1e+-6 (a diagonal similarity) and input/output gains 1e+-6
    s = 10.0 ** rng.uniform(-6, 6, size=n) if kind == "scaled" else np.ones(n)
    A = A * s[None, :] / s[:, None]
    B = rng.standard_normal((n, m)) / s[:, None] * 10.0 ** rng.uniform(-6, 6)
    C = rng.standard_normal((p, n)) * s[None, :] * 10.0 ** rng.uniform(-6, 6)
    scale_d = float(np.linalg.norm(C) * np.linalg.norm(B)) or 1.0
    D = (rng.standard_normal((p, m)) * scale_d * rng.uniform(0, 2)
         if kind == "feedthrough" or rng.random() < 0.3 else np.zeros((p, m)))
    return System(A, B, C, D, name=f"{kind}-{seed}")


def _check_bracket(sys: System, b) -> None:
    """A certified interval brackets the norm (references of the module docstring)."""
    from fractions import Fraction

    ref, w_ref = sweep_peak(sys, n=400)
    assert b.stable is True
    if ref > b.gamma_hi:
        # the float sweep can overshoot by its rounding error (up to ~1e-7 relative seen
        # near a pole with damping 1e-6): decide exactly (Fractions) where it was found
        G = sys.evaluate(1j * w_ref) if np.isfinite(w_ref) else sys.D.astype(complex)
        v = np.linalg.svd(G)[2][0].conj()
        g2 = exact_gain_squared(sys, w_ref, v)
        assert g2 <= Fraction(b.gamma_hi) ** 2, (sys.name, ref, b.gamma_hi)
    assert 0.0 <= b.gamma_lo <= b.gamma_hi
    # independent exact check of the lower bound (Fractions, not python-flint)
    if b.gamma_lo > 0:
        g2 = exact_gain_squared(sys, b.peak_frequency, b.lower_vector)
        assert Fraction(b.gamma_lo) ** 2 <= g2


#: Certification rate required per kind of generated loop. Measured: 60/60 of every kind on
#: this project's machine; the margin allows for another BLAS/CPU deciding a borderline
#: proof differently. A certifier that never certifies fails here (it used to pass: every check
#: sat under ``if b.certified``).
MIN_RATE = 0.95


@pytest.mark.parametrize("kind", KINDS)
def test_certified_interval_brackets_the_norm(kind):
    seeds = range(60)
    certified = 0
    for seed in seeds:
        sys = random_system(seed, kind)
        b = certify_system(sys)
        if b.certified:
            certified += 1
            _check_bracket(sys, b)
        else:
            assert b.gamma_hi is None and b.stable is not False, (sys.name, b.reason)
    rate = certified / len(seeds)
    assert rate >= MIN_RATE, f"{kind}: certified {certified}/{len(seeds)}"


@settings(max_examples=120, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), kind=st.sampled_from(KINDS))
def test_unstable_loop_never_certified(seed, kind):
    sys = random_system(seed, kind, stable=False)
    assert np.max(np.linalg.eigvals(sys.A).real) > 0
    b = certify_system(sys)
    assert not b.certified and b.gamma_hi is None and b.stable is not True


def test_well_conditioned_cases_meet_the_target():
    # the 1e-6 target for well-conditioned loops: dense random systems with moderate damping
    missed = []
    for seed in range(40):
        sys = random_system(seed, "dense")
        b = certify_system(sys)
        if not (b.certified and b.tightness is not None and b.tightness <= 1e-6):
            missed.append((seed, b.reason, b.tightness))
    assert not missed, missed

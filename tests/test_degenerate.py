"""Degenerate values never crash the tuner: gamma -> 0, exact zeros, coincident singular values,
NaN/inf closed loops, huge and tiny responses (issue 24, item 1).

The plants of the property test are built so that a static gain decouples ``w`` from ``z``
exactly (the optimum is gamma = 0): with a Hurwitz ``A0``, any ``B2, C2``, a gain ``K*`` and an
invertible ``D12``, the plant ``A = A0 - B2 K* C2``, ``C1 = -D12 K* C2``, ``D11 = 0`` gives, under
``u = K* y``, the closed loop ``A0`` (stable) and ``z = C1 x + D12 K* C2 x = 0``.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lmi_codesign import cli
from lmi_codesign.plants import Plant
from lmi_codesign.synthesis import run_method
from lmi_codesign.synthesis._hinf import hinf_fast, sigma_derivatives
from lmi_codesign.synthesis.config import default_structure
from lmi_codesign.synthesis.nonsmooth.multistart import TuneOptions
from lmi_codesign.synthesis.problem import TuningProblem
from lmi_codesign.norms import hinf_norm
from lmi_codesign.systems import System


def decoupling_plant(seed: int, n: int, nu: int, ny: int, nw: int) -> Plant:
    """A plant whose optimal static-output-feedback gamma is exactly 0 (module docstring)."""
    rng = np.random.default_rng(seed)
    A0 = rng.standard_normal((n, n))
    A0 -= (np.max(np.linalg.eigvals(A0).real) + 1.0) * np.eye(n)
    B2, C2 = rng.standard_normal((n, nu)), rng.standard_normal((ny, n))
    K = rng.standard_normal((nu, ny))
    D12 = rng.standard_normal((nu, nu)) + 3.0 * np.eye(nu)
    return Plant.from_matrices(A0 - B2 @ K @ C2, rng.standard_normal((n, nw)), B2,
                               -D12 @ K @ C2, C2, np.zeros((nu, nw)), D12, np.zeros((ny, nw)),
                               None, name=f"decoupling{seed}")


def _check_result(res) -> None:
    assert math.isfinite(res.gamma) and res.gamma >= 0.0
    assert res.stable and res.certified
    assert 0.0 <= res.gamma_lo <= res.gamma_hi


# derandomized: the same examples on every run, so a CI failure reproduces (a wider random
# search belongs in a local run with the database on)
@settings(max_examples=5, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 4), nu=st.integers(1, 2),
       ny=st.integers(1, 2), nw=st.integers(1, 2))
def test_tuner_on_plants_whose_optimum_is_zero(seed, n, nu, ny, nw):
    """The nonsmooth tuner driven to gamma ~ 0: no exception, a finite gamma >= 0, certified."""
    p = decoupling_plant(seed, n, nu, ny, nw)
    res = run_method("nonsmooth", TuningProblem(p, default_structure(p, 0)),
                     TuneOptions(starts=2, seed=seed % 1000))
    _check_result(res)


def test_alternation_reaches_exact_zero_and_certifies_it():
    """The LMI path and the alternation on a decoupling plant (seed 3, 4 states, SISO: the
    run was seen to reach gamma = 0.0 exactly): they stop at the zero level instead of halving
    gamma towards underflow, and the certificate of the zero closed loop is issued."""
    p = decoupling_plant(3, 4, 1, 1, 1)
    res = run_method("alternate", TuningProblem(p, default_structure(p, 0)),
                     TuneOptions(starts=2, seed=3))
    _check_result(res)
    assert res.gamma <= 1e-12          # GAMMA_FLOOR: the level where the rounds stop


# ---------------------------------------------------------------- the norm's derivatives
def _derivs(p, m, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.standard_normal((p, m)) + 1j * rng.standard_normal((p, m)) for _ in range(3)]


@pytest.mark.parametrize("shape", [(1, 1), (1, 3), (3, 1), (2, 2), (3, 2), (2, 4)])
def test_sigma_derivatives_at_an_exact_zero(shape):
    """At ``G = 0`` (a minimum of sigma) the derivatives are 0 and the vectors finite units."""
    _, G1, G2 = _derivs(*shape)
    s, d1, d2, u, v = sigma_derivatives(np.zeros(shape, complex), G1, G2)
    assert (s, d1, d2) == (0.0, 0.0, 0.0)
    assert np.isclose(np.linalg.norm(u), 1.0) and np.isclose(np.linalg.norm(v), 1.0)


@pytest.mark.parametrize("shape", [(1, 1), (1, 3), (3, 1), (2, 2), (3, 2), (2, 4)])
@pytest.mark.parametrize("scale", [1e-160, 1e-300, 1e150])
def test_sigma_derivatives_are_homogeneous_at_tiny_and_huge_scales(shape, scale):
    """AC1's traceback: ``sigma^3`` underflowed to 0 for a response of 1e-110. Scaling
    ``(G, G', G'')`` by ``c`` scales all three outputs by ``c`` (to rounding, 1e-12)."""
    G, G1, G2 = _derivs(*shape, seed=1)
    ref = sigma_derivatives(G, G1, G2)
    out = sigma_derivatives(scale * G, scale * G1, scale * G2)
    for a, b in zip(out[:3], ref[:3]):
        assert math.isfinite(a)
        assert a == pytest.approx(scale * b, rel=1e-12, abs=1e-12 * scale * abs(ref[0]))


def test_sigma_derivatives_at_coincident_singular_values():
    """``G = I`` (sigma_1 = sigma_2): no division by the zero gap; ``sigma''`` is -inf and
    ``sigma'`` the derivative along the returned pair, an eigenvalue of the Hermitian part of
    ``G'`` within its spectrum (an element of the subdifferential)."""
    _, G1, G2 = _derivs(2, 2, seed=2)
    s, d1, d2, u, v = sigma_derivatives(np.eye(2, dtype=complex), G1, G2)
    assert s == pytest.approx(1.0) and d2 == -math.inf
    herm = np.linalg.eigvalsh(0.5 * (G1 + G1.conj().T))
    assert herm[0] - 1e-12 <= d1 <= herm[-1] + 1e-12
    assert d1 == pytest.approx(float(np.real(u.conj() @ G1 @ v)), abs=1e-12)


def test_sigma_derivatives_with_non_finite_entries():
    G, G1, G2 = _derivs(2, 3, seed=3)
    G[0, 1] = np.nan
    s, d1, d2, u, v = sigma_derivatives(G, G1, G2)
    assert math.isnan(s) and (d1, d2) == (0.0, 0.0)
    G, G1, G2 = _derivs(2, 3, seed=3)
    G1[1, 1] = np.inf
    s, d1, d2, _, _ = sigma_derivatives(G, G1, G2)
    assert math.isfinite(s) and (d1, d2) == (0.0, 0.0)


# ---------------------------------------------------------------- the optimizer's norm
def _stable_system(seed=0, n=4, m=2, p=2):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 1.0) * np.eye(n)
    return A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), np.zeros((p, m))


def test_hinf_fast_of_a_zero_closed_loop():
    A, B, C, D = _stable_system()
    h = hinf_fast(A, B, 0.0 * C, D)
    assert h.value == 0.0 and h.stable


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_hinf_fast_of_non_finite_data_is_a_failed_evaluation(bad):
    A, B, C, D = _stable_system(seed=5)
    A[1, 2] = bad
    h = hinf_fast(A, B, C, D)
    assert h.value == math.inf and not h.stable


def test_hinf_fast_when_the_responses_overflow():
    """``B, C`` of 1e160 with ``B``: the responses (1e320) overflow; no exception and no NaN:
    the value is inf, a failed evaluation."""
    A, B, C, D = _stable_system(seed=6)
    with np.errstate(all="ignore"):
        h = hinf_fast(A, 1e160 * B, 1e160 * C, D)
    assert h.value == math.inf


@pytest.mark.parametrize("scale", [0.0, 1e-300, 1e-160, 1e-8, 1e150, 1e160])
@pytest.mark.parametrize("with_d", [False, True])
def test_both_norms_scale_with_the_response(scale, with_d):
    """``||c G|| = c ||G||`` for the reference norm and the optimizer's, with and without a
    feedthrough: ``gamma^2`` in ``R = D'D - gamma^2 I`` under/overflowed beyond ~1e+-154
    (LinAlgError, OverflowError) before the level was divided out (rounding: 1e-12)."""
    A, B, C, D = _stable_system(seed=4)
    D = 0.1 * np.random.default_rng(9).standard_normal(D.shape) if with_d else D
    ref = hinf_norm(System(A, B, C, D)).value
    with np.errstate(all="ignore"):
        fast = hinf_fast(A, scale * B, C, scale * D).value
        slow = hinf_norm(System(A, scale * B, C, scale * D)).value
    for v in (fast, slow):
        assert v == pytest.approx(scale * ref, rel=1e-12, abs=0.0)


def test_problem_at_a_nan_point_is_a_failed_step():
    """A NaN handed back by a solver: objective inf and spectral abscissa inf, no exception,
    with either norm."""
    p = decoupling_plant(7, 3, 1, 2, 1)
    for fast in (True, False):
        prob = TuningProblem(p, default_structure(p, 0), fast_norm=fast)
        theta = np.full(prob.n_parameters, np.nan)
        assert prob.objective(theta) == math.inf
        assert prob.stability(theta)[0] == math.inf
        assert prob.evaluate(theta).gradient is None


# ---------------------------------------------------------------- the command line
def test_cli_reports_a_numerical_failure_as_a_named_error(monkeypatch, capsys):
    """A floating-point failure deep in a computation: exit 1 and one line, no traceback (and
    not 'bad input': the input was fine)."""
    from lmi_codesign.cli import tune as tune_cli

    def boom(args):
        raise np.linalg.LinAlgError("Eigenvalues did not converge")

    monkeypatch.setattr(tune_cli, "run", boom)
    code = cli.main(["tune", "--compleib", "AC15", "-q"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert err == ["lmi-codesign tune: error: numerical failure (LinAlgError): Eigenvalues "
                   "did not converge"]


def test_a_start_at_a_defective_eigenvalue_is_moved_off_the_centre():
    """A double integrator with ``y = x1 + x2``: at ``K = 0`` the open loop has a Jordan block
    at 0, its eigenvalue derivative does not exist and the stabilization stops at once (as on
    COMPleib ROC1-ROC10 at their default start). Scaling the zero start cannot move it; the
    retry along a fixed seeded direction does (any ``k < 0`` stabilizes: ``s^2 - k s - k``),
    and so does the smoothed-abscissa fallback; without both, the start stays stuck."""
    from lmi_codesign.synthesis.nonsmooth.optimizer import NonsmoothOptions, minimize

    p = Plant.from_matrices([[0.0, 1.0], [0.0, 0.0]], [[1.0], [1.0]], [[0.0], [1.0]],
                            [[1.0, 0.0]], [[1.0, 1.0]], [[0.0]], [[1.0]], [[0.0]], None,
                            name="jordan")
    prob = TuningProblem(p, default_structure(p, 0))
    stuck = minimize(prob, None, NonsmoothOptions(stab_rescale=0, stab_smoothed=False),
                     raise_unstable=False)
    assert not stuck.stable and stuck.stab_iterations == 0
    res = minimize(prob, None, NonsmoothOptions(), raise_unstable=False)
    assert res.stable and math.isfinite(res.gamma) and res.theta[0] < 0

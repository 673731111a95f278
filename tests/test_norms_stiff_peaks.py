"""Regression: the H-infinity norm must not miss a peak when the closed loop is stiff.

On this AC15 closed loop (static output feedback with large gains, a closed-loop pole at
-4.6e3) the Hamiltonian's imaginary eigenvalues near the 0.89 rad/s peak came out with real
parts ~1e-6, above the former relative test (1e-7 |lambda|), and the norm returned the lower
DC value 16.7157906029 instead of the peak 16.7157907428 (checked on a dense frequency grid:
the true peak is at 0.890190 rad/s). The gains were produced by the nonsmooth optimizer.
"""

import numpy as np

from lmi_codesign import compleib, norms, static_gain

K_STIFF = [[67583.49678390486, 19022.000700767094, 15253.248752470086],
           [-22673.46153506465, -6378.421349346023, -5103.699930757255]]


def test_stiff_closed_loop_peak_is_found():
    p = compleib.load("AC15")
    cl = p.closed_loop(static_gain(K_STIFF, p.y, p.u))
    assert np.min(cl.poles().real) < -4e3          # stiff: a fast closed-loop pole
    h = norms.hinf_norm(cl, rtol=1e-10)
    grid = np.linspace(0.8901901218 * (1 - 1e-4), 0.8901901218 * (1 + 1e-4), 2001)
    peak = float(norms.sigma(cl, grid)[:, 0].max())
    dc = float(norms.sigma_max(cl, 0.0)[0])
    assert peak > dc * (1 + 5e-9)                  # the resonance, not DC, is the peak
    assert h.value >= peak * (1 - 1e-10)
    assert abs(h.peak_frequency - 0.8901901218) < 1e-3


def test_peak_above_the_feedthrough_is_found():
    """AC4 with a static gain from the optimizer: sigma_max(D) = 0.9065 (the value at infinite
    frequency) and a resonance of 0.9712 at 0.50 rad/s (dense grid). Testing the Hamiltonian
    just above sigma_max(D) (R = D'D - gamma^2 I nearly singular) showed no imaginary eigenvalue,
    and the norm was reported as 0.9065."""
    p = compleib.load("AC4")
    cl = p.closed_loop(static_gain([[-0.29044936, -0.07334925]], p.y, p.u))
    dn = float(np.linalg.norm(cl.D, 2))
    grid = np.logspace(-3, 3, 6001)
    peak = float(norms.sigma(cl, grid)[:, 0].max())
    assert peak > 1.05 * dn
    h = norms.hinf_norm(cl)
    assert h.value >= peak * (1 - 1e-9)
    assert np.isfinite(h.peak_frequency) and abs(h.peak_frequency - 0.5035) < 0.01

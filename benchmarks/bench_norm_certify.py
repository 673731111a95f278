"""Benchmark: H-infinity norm vs SLICOT AB13DD, and certificate time/tightness vs order.

For each order n in {10, 30, 60, 120, 240} and two families of stable systems (2 inputs,
2 outputs, D = 0):

* ``dense``: random dense A shifted to a spectral abscissa of -0.1;
* ``flexible``: n/2 lightly damped modes (damping 1e-3 .. 5e-2, 0.1 .. 100 rad/s) in a random
  well-conditioned basis (a flexible-structure-like closed loop);

it measures the floating-point norm (:func:`lmi_codesign.norms.hinf_norm`, rtol 1e-10) against
AB13DD (slycot, tol 1e-10; skipped if slycot is missing) -- best of ``REPEAT`` runs each --,
then :func:`lmi_codesign.certify.certify_system` (target 1e-6) and the independent
verification of its certificate, and prints one table. BLAS runs single-threaded
(threadpoolctl) so that the times do not depend on other processes' load
(threaded BLAS on small matrices is several times slower under load). Run:
``python benchmarks/bench_norm_certify.py [n ...]``.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from lmi_codesign.certify import system_certificate
from lmi_codesign.certify.verify import verify_document
from lmi_codesign.norms import hinf_norm
from lmi_codesign.systems import System

ORDERS = (10, 30, 60, 120, 240)
REPEAT = 3
SEED = 7


def dense(n: int, rng) -> System:
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    A -= (np.max(np.linalg.eigvals(A).real) + 0.1) * np.eye(n)
    return System(A, rng.standard_normal((n, 2)), rng.standard_normal((2, n)), np.zeros((2, 2)),
                  name=f"dense{n}")


def flexible(n: int, rng) -> System:
    k = n // 2
    A = np.zeros((2 * k, 2 * k))
    for i in range(k):
        w = 10 ** rng.uniform(-1, 2)
        z = 10 ** rng.uniform(-3, np.log10(5e-2))
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0.0, w], [-w, -2 * z * w]]
    Q, _ = np.linalg.qr(rng.standard_normal((2 * k, 2 * k)))
    T = Q @ np.diag(10 ** rng.uniform(-0.5, 0.5, 2 * k))  # condition number <= 10
    A = np.linalg.solve(T, A @ T)
    return System(A, np.linalg.solve(T, rng.standard_normal((2 * k, 2))),
                  rng.standard_normal((2, 2 * k)) @ T, np.zeros((2, 2)), name=f"flex{n}")


def best_time(f, repeat: int = REPEAT):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    return best, out


def ab13dd_value(sys: System):
    try:
        import slycot
    except ImportError:
        return None
    n = sys.n_states
    return float(slycot.ab13dd("C", "I", "N", "D", n, 2, 2, sys.A, np.eye(n), sys.B, sys.C,
                               sys.D)[0])


def main(orders=ORDERS) -> None:
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=1, user_api="blas")
    except ImportError:  # pragma: no cover
        print("(threadpoolctl missing: BLAS threads not limited)")
    rng = np.random.default_rng(SEED)
    head = (f"{'system':>9} {'n':>4} {'norm s':>9} {'AB13DD s':>9} {'ratio':>6} {'rel diff':>9} "
            f"{'certify s':>9} {'certified':>9} {'tightness':>10} {'cands':>5} {'verify s':>8}")
    print(head)
    print("-" * len(head))
    for n in orders:
        for make in (dense, flexible):
            sys_ = make(n, rng)
            t_norm, h = best_time(lambda: hinf_norm(sys_))
            t_ab, ab = best_time(lambda: ab13dd_value(sys_))
            ratio = f"{t_norm / t_ab:6.2f}" if ab is not None else "     -"
            diff = f"{h.value / ab - 1:9.1e}" if ab is not None else "        -"
            t0 = time.perf_counter()
            cert = system_certificate(sys_)
            t_cert = time.perf_counter() - t0
            b = cert.bound
            t_ver = np.nan
            if b.certified:
                doc = cert.to_dict()
                t0 = time.perf_counter()
                rep = verify_document(doc)
                t_ver = time.perf_counter() - t0
                assert rep.verified, rep.reason
            tight = f"{b.tightness:10.2e}" if b.tightness is not None else "         -"
            print(f"{sys_.name:>9} {n:4d} {t_norm:9.4f} {t_ab if ab is not None else np.nan:9.4f}"
                  f" {ratio} {diff} {t_cert:9.3f} {str(b.certified):>9} {tight} "
                  f"{b.attempts:5d} {t_ver:8.3f}", flush=True)
    print("ratio = our norm time / AB13DD time (best of", REPEAT, "runs); rel diff = ours/AB13DD"
          " - 1; tightness = gamma_hi/gamma_lo - 1 of the proven interval")


if __name__ == "__main__":
    main(tuple(int(a) for a in sys.argv[1:]) or ORDERS)

"""The optimizer's H-infinity norm against SLICOT AB13DD at equal accuracy, n <= 30.

For orders n in {4, 8, 16, 30} and three families of stable systems -- ``dense`` (random A
shifted to a spectral abscissa of -0.1, 3 inputs, 3 outputs), ``flexible`` (n/2 lightly damped
modes, damping 1e-3..5e-2, in a random well-conditioned basis, 2 x 2) and ``compleib`` (closed
loops of COMPleib problems at a point of the nonsmooth optimizer's path, where the n is the
closed loop's) -- it times, in CPU seconds (best of ``--repeat`` runs, one BLAS thread):

* ``fast``: :func:`lmi_codesign.synthesis._hinf.hinf_fast`, cold (no warm start), rtol 1e-9;
* ``warm``: the same on a nearby system (``A`` perturbed by 1e-6 relative) warm-started at
  the first system's peak frequency (the optimizer's situation: the previous iterate's peak);
* ``reference``: :func:`lmi_codesign.norms.hinf_norm` (rtol 1e-9), the certification's seed;
* ``AB13DD``: SLICOT through slycot (GPL, optional), tolerance 1e-9 (equal accuracy).

and prints the ratios to AB13DD and the relative difference of the values. AB13DD is not ground
truth: it returns an attained value that can sit below the norm (it misses a peak on some
lightly damped systems, documented in the tests); a difference below 1e-9 relative is rounding.
AB13DD returns no singular vectors, which the optimizer needs for its gradients (ours does).

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_norm_speed.py [--repeat 20]
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from lmi_codesign import compleib  # noqa: E402
from lmi_codesign.norms import hinf_norm  # noqa: E402
from lmi_codesign.synthesis._hinf import hinf_fast  # noqa: E402
from lmi_codesign.synthesis.config import default_structure  # noqa: E402
from lmi_codesign.synthesis.nonsmooth.multistart import run_start  # noqa: E402
from lmi_codesign.synthesis.nonsmooth.optimizer import NonsmoothOptions  # noqa: E402
from lmi_codesign.synthesis.problem import TuningProblem  # noqa: E402
from lmi_codesign.systems import System  # noqa: E402


def dense(n, rng):
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    A -= (np.max(np.linalg.eigvals(A).real) + 0.1) * np.eye(n)
    return A, rng.standard_normal((n, 3)), rng.standard_normal((3, n)), np.zeros((3, 3))


def flexible(n, rng):
    k = n // 2
    A = np.zeros((2 * k, 2 * k))
    for i in range(k):
        w = 10 ** rng.uniform(-1, 2)
        z = 10 ** rng.uniform(-3, np.log10(5e-2))
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0.0, w], [-w, -2 * z * w]]
    Q, _ = np.linalg.qr(rng.standard_normal((2 * k, 2 * k)))
    T = Q @ np.diag(10 ** rng.uniform(-0.5, 0.5, 2 * k))
    return (np.linalg.solve(T, A @ T), np.linalg.solve(T, rng.standard_normal((2 * k, 2))),
            rng.standard_normal((2, 2 * k)) @ T, np.zeros((2, 2)))


def compleib_loop(name):
    p = compleib.load(name)
    tp = TuningProblem(p, default_structure(p, 0))
    th = run_start(tp, NonsmoothOptions(max_iter=20), 1, 1).theta
    cl = tp.closed_loops(th)[0]
    return cl.A, cl.B, cl.C, cl.D


def cpu_best(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.process_time()
        for _ in range(5):
            out = fn()
        best = min(best, (time.process_time() - t) / 5)
    return best, out


def ab13dd(A, B, C, D):
    try:
        import slycot
    except ImportError:
        return None
    n = A.shape[0]
    return float(slycot.ab13dd("C", "I", "N", "D", n, B.shape[1], C.shape[0], A, np.eye(n), B,
                               C, D, tol=1e-9)[0])


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    a = ap.parse_args(argv)
    rng = np.random.default_rng(7)
    cases = []
    for n in (4, 8, 16, 30):
        cases.append(("dense", n, dense(n, rng)))
        cases.append(("flexible", n, flexible(n, rng)))
    for name in ("AC15", "HE4", "AC9", "BDT1", "AGS"):
        A, B, C, D = compleib_loop(name)
        cases.append((f"compleib {name}", A.shape[0], (A, B, C, D)))
    print("| system | n | fast ms | warm ms | reference ms | AB13DD ms | fast / AB13DD | "
          "warm / AB13DD | reference / AB13DD | fast vs AB13DD (rel) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    ratios = []
    for label, n, (A, B, C, D) in cases:
        h = hinf_fast(A, B, C, D, rtol=1e-9)
        # a nearby system (the next iterate): A perturbed by 1e-6 relative, still stable
        A2 = A + 1e-6 * np.linalg.norm(A) / np.sqrt(A.size) * rng.standard_normal(A.shape)
        if not hinf_fast(A2, B, C, D).stable:
            A2 = A
        t_fast, _ = cpu_best(lambda: hinf_fast(A, B, C, D, rtol=1e-9), a.repeat)
        t_warm, _ = cpu_best(lambda: hinf_fast(A2, B, C, D, rtol=1e-9,
                                               warm=(h.peak_frequency,)), a.repeat)
        t_ref, _ = cpu_best(lambda: hinf_norm(System(A, B, C, D), rtol=1e-9), a.repeat)
        t_ab, ab = cpu_best(lambda: ab13dd(A, B, C, D), a.repeat)
        if ab is None:
            print(f"| {label} | {n} | {1e3 * t_fast:.3f} | {1e3 * t_warm:.3f} | "
                  f"{1e3 * t_ref:.3f} | - | - | - | - | - |")
            continue
        ratios.append((n, t_fast / t_ab, t_warm / t_ab))
        print(f"| {label} | {n} | {1e3 * t_fast:.3f} | {1e3 * t_warm:.3f} | {1e3 * t_ref:.3f} | "
              f"{1e3 * t_ab:.3f} | {t_fast / t_ab:.2f} | {t_warm / t_ab:.2f} | "
              f"{t_ref / t_ab:.1f} | {h.value / ab - 1:+.1e} |", flush=True)
    if ratios:
        for lo, hi in ((1, 10), (11, 20), (21, 30)):
            sel = [r for r in ratios if lo <= r[0] <= hi]
            if sel:
                print(f"n in {lo}..{hi}: median fast/AB13DD {np.median([r[1] for r in sel]):.2f},"
                      f" warm/AB13DD {np.median([r[2] for r in sel]):.2f}")


if __name__ == "__main__":
    main()

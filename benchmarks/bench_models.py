"""Benchmark: ELMO model build time and state count vs segments (1..20) and modes per segment.

Run: ``python benchmarks/bench_models.py [--max-segments 20] [--repeat 3]``.

For each number of segments N and each truncation (clamped modes kept per segment, with static
augmentation, or all FE modes) it prints the state count, the build time (cold: segment modal
data recomputed; warm: taken from the cache that identical segments share), the time to compute
the first flexible frequency (eigenvalues of the assembled A) and that frequency. A last table
gives the build time of the calibrated variant (Brent iterations on the monolithic FE model).

Small dense linear algebra is badly slowed by OpenBLAS threads on a loaded machine, so the
script sets ``OPENBLAS_NUM_THREADS=1`` unless the variable is already set.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from lmi_codesign.models import titop  # noqa: E402
from lmi_codesign.models.elmo import _calibrate, build_elmo  # noqa: E402


def best_of(fn, repeat: int) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-segments", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    segs = list(range(1, args.max_segments + 1))
    modes_list: list[int | None] = [2, 4, 8, None]
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}, best of "
          f"{args.repeat}")
    print(f"{'N':>3} {'modes':>5} {'states':>6} {'cold ms':>8} {'warm ms':>8} "
          f"{'f1 ms':>8} {'f1 Hz':>9}")
    ref_f1: dict[int, float] = {}
    for n in segs:
        for modes in modes_list:
            def cold():
                titop._clamped_modes_cached.cache_clear()
                return build_elmo(segments=n, modes=modes)
            t_cold, _ = best_of(cold, args.repeat)
            t_warm, model = best_of(lambda: build_elmo(segments=n, modes=modes), args.repeat)
            t_f1, f = best_of(lambda: model.flexible_frequencies(), 1)
            if modes is None:
                ref_f1[n] = f[0]
            label = "all" if modes is None else str(modes)
            print(f"{n:>3} {label:>5} {model.system.n_states:>6} {1e3 * t_cold:8.1f} "
                  f"{1e3 * t_warm:8.1f} {1e3 * t_f1:8.1f} {f[0]:9.5f}")
    print("\ncalibrated variant (modes = 4): build time including the EI calibration")
    print(f"{'N':>3} {'cold ms':>8} {'EI factor':>10} {'f1 Hz':>8}")
    for n in [1, 2, 3, 5, 10, 20]:
        if n > args.max_segments:
            continue

        def calibrated():
            _calibrate.cache_clear()
            return build_elmo(segments=n, variant="calibrated")
        t, model = best_of(calibrated, 1)
        print(f"{n:>3} {1e3 * t:8.1f} {model.ei_factor:10.5f} "
              f"{model.flexible_frequencies()[0]:8.5f}")


if __name__ == "__main__":
    main()

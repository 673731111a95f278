"""Cost of one objective evaluation in the optimizer's inner loop.

For a few COMPleib static-output-feedback problems at a stabilizing point: the time of

* ``TuningProblem.evaluate(theta)`` -- closed loop, norm (warm-started, :mod:`._hinf`) and the
  exact gradient at the top peak;
* the same with the reference norm :func:`lmi_codesign.norms.hinf_norm`;
* ``evaluate(theta, peak_tol=0.05)`` -- all active peaks with their gradients;
* ``peak_hessian`` -- the finite-difference Hessian of the top peak function.

All in one run, milliseconds per call (median of repeats), BLAS limited to one thread.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import statistics  # noqa: E402
import time  # noqa: E402

from lmi_codesign import compleib  # noqa: E402
from lmi_codesign.synthesis.config import default_structure  # noqa: E402
from lmi_codesign.synthesis.nonsmooth.multistart import run_start  # noqa: E402
from lmi_codesign.synthesis.nonsmooth.optimizer import NonsmoothOptions  # noqa: E402
from lmi_codesign.synthesis.problem import TuningProblem  # noqa: E402


def timed(fn, repeat: int = 30) -> float:
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return 1e3 * statistics.median(out)


def main() -> None:
    rows = []
    for name in ("AC15", "HE4", "AC9", "REA3", "BDT1"):
        plant = compleib.load(name)
        fast = TuningProblem(plant, default_structure(plant, 0))
        ref = TuningProblem(plant, default_structure(plant, 0), fast_norm=False)
        th = run_start(fast, NonsmoothOptions(max_iter=30), 1, 1).theta

        def ev(prob=fast):
            prob._cache_key = None          # no cached closed loop: a fresh evaluation
            prob.evaluate(th)

        def ev_ref():
            ref._cache_key = None
            ref.evaluate(th)

        def ev_peaks():
            fast._cache_key = None
            fast.evaluate(th, peak_tol=0.05)

        top = fast.evaluate(th).channels[0].peaks[0]
        rows.append((name, plant.n_states, fast.n_parameters, timed(ev), timed(ev_ref),
                     timed(ev_peaks), timed(lambda: fast.peak_hessian(th, top), 10)))
    print("| problem | n | p | evaluate (ms) | with reference norm (ms) | ratio | all peaks (ms) "
          "| peak Hessian (ms) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:.2f} | {r[4]:.2f} | {r[4] / r[3]:.1f} | "
              f"{r[5]:.2f} | {r[6]:.2f} |")


if __name__ == "__main__":
    main()

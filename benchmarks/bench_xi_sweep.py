"""Template damping sweep: certified gamma_performance and limits per strategy at xi 0.3/0.5/0.7.

Usage::

    python benchmarks/bench_xi_sweep.py [calibrated|tabulated]

Reduced budgets (no random start, 80 iterations per local run, rounds 3, polish 10, the 30 Hz
search model, no Pareto grid, the limit at 60 kg only, no robust stage), serial, one BLAS
thread. Prints one JSON line per xi with the certified interval and the limit of each strategy
and the run's wall seconds; writes ``xi_sweep_<variant>.json`` in the working directory.
"""
from __future__ import annotations

import json
import sys
import time


def main() -> None:
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    from lmi_codesign.elmo.options import CodesignOptions
    from lmi_codesign.elmo.pipeline import RunOptions, run
    from lmi_codesign.elmo.strategies import ElmoDesignOptions

    variant = sys.argv[1] if len(sys.argv) > 1 else "calibrated"
    out = {}
    for xi in (0.3, 0.5, 0.7):
        t = time.time()
        co = CodesignOptions(starts=0, max_iter=80, rounds=3, polish_iter=10,
                             reduced_hz=(30.0,), pareto_masses=0, certify_rtol=1e-5,
                             executor="serial")
        r = run(RunOptions(variant=variant, design=ElmoDesignOptions(xi=xi), codesign=co,
                           limit_masses=(60.0,), robust_range=None, max_mass=False))
        out[xi] = {s: {"performance": [d.performance_lo, d.performance_hi],
                       "limit": r.limits[s][0].gamma_lo, "scope": r.limits[s][0].scope}
                   for s, d in r.designs.items()}
        print(xi, json.dumps(out[xi]), f"{time.time() - t:.0f} s", flush=True)
    with open(f"xi_sweep_{variant}.json", "w") as fh:
        json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()

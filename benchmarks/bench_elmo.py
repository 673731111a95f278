"""Benchmark of the ELMO co-design: per strategy, the certified gamma_perf, co-designed mass and
the time of each phase (search, certification, Pareto front, simulation), on one model variant.

Usage::

    python benchmarks/bench_elmo.py [--variant calibrated|tabulated] [--modes N]
                                    [--max-iter N] [--starts K] [--pareto-masses M]
                                    [--executor serial|processes] [--workers W]

The defaults are the ``lmi-codesign elmo`` defaults (iteration budgets: 150 iterations per
local run, 2 random starts, 3 Pareto masses). Prints one table measured in this run (one BLAS
thread per process, as the CLI): the designs do not depend on the machine load (budgets are
iterations), the times do; the wall/CPU split is the informative part.
"""

from __future__ import annotations

import argparse
import resource
import time


def _cpu() -> float:
    me = resource.getrusage(resource.RUSAGE_SELF)
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + ch.ru_utime + ch.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variant", default="calibrated", choices=["calibrated", "tabulated"])
    ap.add_argument("--modes", type=int, default=None)
    ap.add_argument("--max-iter", type=int, default=150)
    ap.add_argument("--starts", type=int, default=2)
    ap.add_argument("--pareto-masses", type=int, default=3)
    ap.add_argument("--executor", default="serial", choices=["serial", "processes"])
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    from lmi_codesign.elmo.codesign import CodesignOptions, codesign_all
    from lmi_codesign.elmo.simulation import simulate
    from lmi_codesign.models import build_elmo
    from lmi_codesign.parallel import ExecutorSpec

    t0, c0 = time.perf_counter(), _cpu()
    model = (build_elmo(variant=a.variant) if a.modes is None
             else build_elmo(variant=a.variant, modes=a.modes))
    t_model = time.perf_counter() - t0
    ex = "serial" if a.executor == "serial" else ExecutorSpec("processes", workers=a.workers)
    co = CodesignOptions(starts=a.starts, max_iter=a.max_iter, pareto_masses=a.pareto_masses,
                         executor=ex)
    run = codesign_all(model, codesign=co)
    sims = {}
    for s, d in run.designs.items():
        ts = time.perf_counter()
        try:
            simulate(d)
            sims[s] = time.perf_counter() - ts
        except Exception:  # unstable design: no simulation time
            sims[s] = float("nan")
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    print(f"ELMO {a.variant}: model {model.system.n_states} states, built in {t_model:.2f} s; "
          f"executor {a.executor}" + (f" ({a.workers} workers)" if a.executor != "serial"
                                      else ""))
    print(f"{'strategy':>8} {'gamma':>9} {'gamma_lo':>10} {'gamma_hi':>10} {'Mt kg':>7} "
          f"{'origin':>16} {'search s':>9} {'certify s':>10} {'pareto s':>9} {'sim s':>6} "
          f"{'best front point':>24}")
    for s, d in run.designs.items():
        hi = "-" if d.gamma_hi is None else f"{d.gamma_hi:.5f}"
        lo = "-" if d.gamma_lo is None else f"{d.gamma_lo:.5f}"
        f = run.fronts.get(s)
        pts = [p for p in (f.points if f else ()) if p.certified]
        best = min(pts, key=lambda p: p.gamma_hi) if pts else None
        bp = "-" if best is None else f"{best.gamma_hi:.5f} @ {best.mass:g} kg"
        print(f"{s:>8} {d.gamma:>9.5f} {lo:>10} {hi:>10} {d.payload_mass:>7.2f} "
              f"{d.origin:>16} {d.synthesis_time:>9.1f} {d.certification_time:>10.1f} "
              f"{(f.time_s if f else 0.0):>9.1f} {sims[s]:>6.2f} {bp:>24}")
    print(f"total: wall {wall:.1f} s, CPU (this process + workers) {cpu:.1f} s")


if __name__ == "__main__":
    main()

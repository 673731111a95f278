"""Benchmark of the ELMO co-design: time per strategy (synthesis, certification, simulation)
and state counts, on one model variant.

Usage::

    python benchmarks/bench_elmo.py [--variant calibrated|tabulated] [--modes N]
                                    [--time-limit S] [--starts K]

Prints one table measured in this run (one BLAS thread, as the CLI). Times depend on the
machine load; the ratios between phases are the informative part.
"""

from __future__ import annotations

import argparse
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variant", default="calibrated", choices=["calibrated", "tabulated"])
    ap.add_argument("--modes", type=int, default=None)
    ap.add_argument("--time-limit", type=float, default=15.0)
    ap.add_argument("--starts", type=int, default=0)
    a = ap.parse_args()
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    from lmi_codesign.elmo.codesign import CodesignOptions, design_all
    from lmi_codesign.elmo.simulation import simulate
    from lmi_codesign.models import build_elmo

    t = time.perf_counter()
    model = (build_elmo(variant=a.variant) if a.modes is None
             else build_elmo(variant=a.variant, modes=a.modes))
    t_model = time.perf_counter() - t
    co = CodesignOptions(starts=a.starts, time_limit=a.time_limit, polish_time=5.0,
                         polish_iter=5, pareto_masses=0, certify_time=30.0)
    designs = design_all(model, options=None, codesign=co)
    print(f"ELMO {a.variant}: model {model.system.n_states} states, built in {t_model:.2f} s")
    print(f"{'strategy':>8} {'plant n':>8} {'ctrl n':>7} {'cl n':>5} {'search s':>9} "
          f"{'certify s':>10} {'sim s':>7} {'gamma_lo':>10} {'gamma_hi':>10} {'cert/search':>11}")
    for s, d in designs.items():
        pb = d.config.problem()
        n_plant = pb.channel_plants()[0].system.n_states
        n_k = d.config.structure.n_states
        ts = time.perf_counter()
        try:
            simulate(d)
            t_sim = time.perf_counter() - ts
        except Exception:  # unstable design: no simulation time
            t_sim = float("nan")
        hi = "-" if d.gamma_hi is None else f"{d.gamma_hi:.5f}"
        print(f"{s:>8} {n_plant:>8} {n_k:>7} {n_plant + n_k:>5} {d.synthesis_time:>9.1f} "
              f"{d.certification_time:>10.1f} {t_sim:>7.2f} {d.gamma_lo:>10.5f} {hi:>10} "
              f"{d.certification_time / max(d.synthesis_time, 1e-9):>11.2f}")


if __name__ == "__main__":
    main()

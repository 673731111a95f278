"""ELMO co-design, nonsmooth optimizer alone against the alternation, at the same budgets.

Usage::

    python benchmarks/bench_elmo_methods.py [--variant calibrated|tabulated] [--modes N]
                                            [--max-iter N] [--starts K] [--pareto-masses M]

Runs :func:`lmi_codesign.elmo.codesign.codesign_all` twice on the same model, with the same
seeds and iteration budgets (the ``lmi-codesign elmo`` defaults unless changed), once with
``method="nonsmooth"`` and once with ``method="alternate"`` (the default), serially in this
process (one BLAS thread), and prints per strategy the certified gamma_performance of each, the
wall seconds of search and Pareto re-tuning, and what each phase of the alternation did (calls,
calls that lowered gamma, summed decrease, LMI phases skipped by the size rule). The CPU seconds
of each whole run are printed below the table. Designs depend on the budgets only; times on the
machine.
"""

from __future__ import annotations

import argparse
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variant", default="calibrated", choices=["calibrated", "tabulated"])
    ap.add_argument("--modes", type=int, default=None)
    ap.add_argument("--max-iter", type=int, default=150)
    ap.add_argument("--starts", type=int, default=2)
    ap.add_argument("--pareto-masses", type=int, default=3)
    a = ap.parse_args()
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    from lmi_codesign.elmo.codesign import CodesignOptions, codesign_all
    from lmi_codesign.elmo.search import merge_phases, phase_text
    from lmi_codesign.models import build_elmo

    model = (build_elmo(variant=a.variant) if a.modes is None
             else build_elmo(variant=a.variant, modes=a.modes))
    runs, cpu, wall = {}, {}, {}
    for method in ("nonsmooth", "alternate"):
        co = CodesignOptions(starts=a.starts, max_iter=a.max_iter,
                             pareto_masses=a.pareto_masses, method=method)
        t0, c0 = time.perf_counter(), time.process_time()
        runs[method] = codesign_all(model, codesign=co)
        wall[method] = time.perf_counter() - t0
        cpu[method] = time.process_time() - c0
    print(f"ELMO {a.variant} model ({model.system.n_states} states), {a.starts} random starts, "
          f"max_iter {a.max_iter}, {a.pareto_masses} Pareto masses; serial, one BLAS thread")
    print()
    print("| strategy | nonsmooth: gamma_performance | search s | Pareto s | alternation: "
          "gamma_performance | search s | Pareto s | ratio alt/ns | nonsmooth phases "
          "calls/improved | LMI phases | parameter line search |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for s in runs["nonsmooth"].designs:
        n, al = runs["nonsmooth"].designs[s], runs["alternate"].designs[s]
        fn, fa = runs["nonsmooth"].fronts.get(s), runs["alternate"].fronts.get(s)
        ph = merge_phases(al.starts)
        ratio = al.performance_hi / n.performance_hi if n.performance_hi else float("nan")
        print(f"| {s} | {n.performance_hi:.6g} | {n.synthesis_time:.1f} | "
              f"{fn.time_s if fn else 0:.1f} | {al.performance_hi:.6g} | "
              f"{al.synthesis_time:.1f} | {fa.time_s if fa else 0:.1f} | {ratio:.6f} | "
              f"{phase_text(ph.get('nonsmooth'))} | {phase_text(ph.get('lmi'))} | "
              f"{phase_text(ph.get('parameter line search'))} |")
    print()
    for m in runs:
        print(f"{m}: {wall[m]:.1f} s wall, {cpu[m]:.1f} s CPU (whole co-design: search, polish, "
              f"certification, Pareto)")
    print(f"alternation / nonsmooth: {wall['alternate'] / wall['nonsmooth']:.2f}x wall, "
          f"{cpu['alternate'] / cpu['nonsmooth']:.2f}x CPU")


if __name__ == "__main__":
    main()

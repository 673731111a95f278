"""Benchmark: lower bounds of gamma_full on the ELMO channel plants (all numbers from one run).

For each model variant (calibrated, tabulated), strategy (I-IV) and performance channel (hub,
tip) it prints the number of states, the feedthrough (Parrott) bound, the reported bound and
its method, and -- with ``--lmi`` -- the Y-relaxation LMI values on the two modal
realizations (primal = dual within solver tolerance on each; the reported bound uses them only
if every trust check passes) and the time. One solver thread, BLAS limited to one thread.

Usage::

    python benchmarks/bench_fullorder_elmo.py [--lmi Y] [--time-limit 60]
        [--variants calibrated,tabulated] [--strategies I,II,III,IV]
"""

from __future__ import annotations

import argparse
import sys
import time

from threadpoolctl import threadpool_limits


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lmi", default="", help="LMI conditions to attempt, e.g. Y or Y,X")
    ap.add_argument("--time-limit", type=float, default=60.0, help="per channel [s]")
    ap.add_argument("--variants", default="calibrated,tabulated")
    ap.add_argument("--strategies", default="I,II,III,IV")
    ap.add_argument("--channels", default="hub,tip")
    args = ap.parse_args(argv)
    conds = tuple(c for c in args.lmi.split(",") if c)
    with threadpool_limits(1):
        from lmi_codesign.elmo.gap import channel_bounds
        from lmi_codesign.elmo.strategies import strategy_config
        from lmi_codesign.models import build_elmo

        hdr = (f"{'strategy':8s} {'variant':10s} {'channel':7s} {'states':>6s} "
               f"{'feedthr':>9s} {'gamma_full_lb':>13s} {'method':11s} {'trust':5s} "
               f"{'Y bal':>9s} {'Y alt':>9s} {'time_s':>7s}")
        print(hdr)
        print("-" * len(hdr))
        total = time.perf_counter()
        per_strategy = {}
        for var in args.variants.split(","):
            model = build_elmo(variant=var)
            for s in args.strategies.split(","):
                t0 = time.perf_counter()
                res = channel_bounds(strategy_config(s, model),
                                     channels=tuple(args.channels.split(",")),
                                     time_limit=args.time_limit, conditions=conds, threads=1,
                                     attempt_singular=True)
                per_strategy[(s, var)] = time.perf_counter() - t0
                for ch, r in res.items():
                    y = r["conditions"].get("Y", {}).get("solves", {})
                    yb = y.get("balanced", {}).get("primal")
                    ya = y.get("alt", {}).get("primal")
                    fmt = (lambda v: f"{v:9.5f}" if v is not None else f"{'-':>9s}")
                    print(f"{s:8s} {var:10s} {ch:7s} {r['n_states']:6d} "
                          f"{r['feedthrough']:9.6f} {r['gamma']:13.6f} {r['method']:11s} "
                          f"{str(r['trustworthy']):5s} {fmt(yb)} {fmt(ya)} {r['time_s']:7.1f}",
                          flush=True)
                    if conds and r["reason"] != "ok":
                        print(f"    reason: {r['reason']}", flush=True)
        print()
        print("time per strategy (both channels) [s]: " + ", ".join(
            f"{s}/{v}: {t:.1f}" for (s, v), t in per_strategy.items()))
        print(f"total {time.perf_counter() - total:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

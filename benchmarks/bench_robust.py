"""Benchmark: robust payload-mass certificates of ELMO designs, D-G multipliers against D-scaling.

For each strategy's tuned controller (parameter vectors saved in
``benchmarks/data/robust_designs_<variant>.json``, so the co-design code is not run), certify
the performance channels for every payload mass of the range and print, per strategy:

* the new covering (``method="dg-multiplier"``) over [60, 70] kg: pieces per channel,
  multiplier orders, the certified ``[gamma_lo, gamma_hi]`` of ``sup_Mt gamma_perf``, issue
  CPU and wall seconds, verification CPU seconds;
* the old covering (``method="d-scaling"``) over [60, 61] kg (``--old-range`` to change it,
  ``--full-old`` for [60, 70]): the same columns;
* with ``--max-mass``, the certified max payload mass at the target (default: strategy I's
  certified gamma_perf at 60 kg from the data file) with its bracket and time.

CPU seconds (``time.process_time``) and wall seconds are both measured in this run; BLAS is
limited to one thread. Usage::

    python benchmarks/bench_robust.py [--variant calibrated] [--strategies I,II,III,IV]
        [--old-range 60:61 | --full-old | --no-old] [--max-mass] [--target 6.0]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from threadpoolctl import threadpool_limits

DATA = Path(__file__).resolve().parent / "data"


def _design(strategy: str, model, entry: dict, mass: float):
    from lmi_codesign.elmo.strategies import ElmoDesignOptions, strategy_config

    cfg = strategy_config(strategy, model, ElmoDesignOptions(tune_mass=False, payload_mass=mass))
    names = list(cfg.structure.parameter_names)
    if names != entry["parameter_names"]:
        raise SystemExit(f"strategy {strategy}: the saved parameters {entry['parameter_names']} "
                         f"do not match the structure's {names}")
    theta = np.array(entry["theta"], dtype=float)
    return SimpleNamespace(config=cfg, controller=cfg.structure.controller(theta),
                           strategy=strategy)


def _run(design, rng, method):
    from lmi_codesign.certify.robust import RobustOptions
    from lmi_codesign.certify.robust.verify import verify_robust_document
    from lmi_codesign.elmo.robust import robust_mass_certificate

    c0, w0 = time.process_time(), time.perf_counter()
    rc = robust_mass_certificate(design, rng, options=RobustOptions(method=method,
                                                                    time_limit=3600.0))
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    v_cpu, note = float("nan"), ""
    if rc.certified:
        c1 = time.process_time()
        rep = verify_robust_document(rc.to_dict())
        v_cpu = time.process_time() - c1
        note = "" if rep.verified else "REJECTED: " + rep.reason
    else:
        note = "not certified"
    return rc, cpu, wall, v_cpu, note


def _row(s, label, rng, rc, cpu, wall, v_cpu, note) -> str:
    from lmi_codesign.elmo.robust import is_limit_channel

    pieces = "/".join(str(len(c.pieces)) for c in rc.channels)
    orders = ",".join(str(o) for o in rc.orders) or "-"
    lo, hi = rc.bounds([c.name for c in rc.channels if not is_limit_channel(c.name)])
    lims = [c.name for c in rc.channels if is_limit_channel(c.name)]
    lim = "-" if not lims else (f"{rc.bounds(lims)[1]:.4f}" if rc.bounds(lims)[1] is not None
                                else "n/c")
    hi = float("nan") if hi is None else hi
    return (f"| {s} | {label} | [{rng[0]:g}, {rng[1]:g}] | {pieces} | {orders} | "
            f"{lo:.5f} | {hi:.5f} | {lim} | {cpu:.1f} | {wall:.1f} | {v_cpu:.2f} | {note} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variant", default="calibrated", choices=["calibrated", "tabulated"])
    ap.add_argument("--strategies", default="I,II,III,IV")
    ap.add_argument("--old-range", default="60:61")
    ap.add_argument("--full-old", action="store_true")
    ap.add_argument("--no-old", action="store_true")
    ap.add_argument("--max-mass", action="store_true")
    ap.add_argument("--target", type=float, default=None)
    args = ap.parse_args()
    threadpool_limits(1)

    from lmi_codesign.elmo.robust import max_payload_mass
    from lmi_codesign.models import build_elmo

    data = json.loads((DATA / f"robust_designs_{args.variant}.json").read_text())
    model = build_elmo(variant=args.variant)
    mass = float(data["payload_mass_kg"])
    new_rng = tuple(float(v) for v in model.config.mass_range)
    old_rng = new_rng if args.full_old else tuple(float(v) for v in args.old_range.split(":"))
    print(f"ELMO {args.variant}: {model.system.n_states} model states; designs at {mass:g} kg")
    print("\n| strategy | method | range [kg] | pieces per channel | orders | perf gamma_lo | "
          "perf gamma_hi | limits gamma_hi | issue CPU [s] | issue wall [s] | verify CPU [s] | "
          "note |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    per = {}
    for s in args.strategies.split(","):
        d = _design(s, model, data["strategies"][s], mass)
        new = _run(d, new_rng, "dg-multiplier")
        print(_row(s, "D-G multiplier", new_rng, *new), flush=True)
        per[s] = (d, new)
        if not args.no_old:
            old = _run(d, old_rng, "d-scaling")
            print(_row(s, "D-scaling (old)", old_rng, *old), flush=True)
            w_new = (new_rng[1] - new_rng[0]) / max(sum(len(c.pieces) for c in new[0].channels), 1)
            w_old = (old_rng[1] - old_rng[0]) / max(sum(len(c.pieces) for c in old[0].channels), 1)
            cpu_kg = (old[1] / (old_rng[1] - old_rng[0])) / (new[1] / (new_rng[1] - new_rng[0]))
            print(f"|   | ratio | | mean piece width new/old = {w_new / w_old:.1f} | | | | | "
                  f"CPU per kg old/new = {cpu_kg:.1f} | | | |", flush=True)
    if args.max_mass:
        target = args.target or float(data["strategies"]["I"]["gamma_perf_certified_60kg"][1])
        print(f"\ncertified max payload mass at target {target:.6g} (one certificate over "
              f"[{new_rng[0]:g}, M*])\n")
        print("| strategy | M* proven [kg] | first refuted/failed [kg] | status | candidates | "
              "CPU [s] | wall [s] |")
        print("|---|---|---|---|---|---|---|")
        for s, (d, _) in per.items():
            mm = max_payload_mass(d, target)   # performance channels only (limits excluded)
            bad = "-" if mm.bracket[1] is None else f"{mm.bracket[1]:.4f} ({mm.bad_status})"
            val = "none" if mm.mass_kg is None else f"{mm.mass_kg:.4f}"
            print(f"| {s} | {val} | {bad} | {mm.status} | {len(mm.steps)} | {mm.cpu_s:.1f} | "
                  f"{mm.time_s:.1f} |", flush=True)


if __name__ == "__main__":
    main()

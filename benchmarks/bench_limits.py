"""Certified limits of performance on the 34 COMPleib development problems.

For every shipped problem: the proven lower bound for every controller
(:func:`lmi_codesign.certify.limits.performance_limit`), where it was proven, our certified
static-output-feedback gamma (``benchmarks/results/sof.json``, a 3-start nonsmooth run), the
full-order LMI value (:func:`lmi_codesign.synthesis.bounds.fullorder.gamma_full`; a lower bound for
controllers of order <= n, or a relaxation of it on singular plants) and the times (CPU and
wall, one run each). Counts the problems whose SOF design is proven within 1 % and within 10 %
of the best any controller can do (``gamma_hi_SOF / limit - 1``). Writes
``limits.md`` / ``limits.json`` to ``--out``.

    python benchmarks/bench_limits.py --out benchmarks/results

BLAS is limited to one thread, set before numpy is imported.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from lmi_codesign import compleib  # noqa: E402
from lmi_codesign.certify.limits import performance_limit  # noqa: E402
from lmi_codesign.certify.verify_limits import verify_limit_document  # noqa: E402

HERE = Path(__file__).resolve().parent


def _fmt(x, d=6):
    return "-" if x is None else (f"{x:.{d}g}" if math.isfinite(x) else "inf")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=None, help="directory for limits.md/json")
    ap.add_argument("--no-fullorder", action="store_true", help="skip gamma_full")
    ap.add_argument("--problems", nargs="*", default=None)
    args = ap.parse_args()
    sof = {r["problem"]: r for r in json.loads((HERE / "results" / "sof.json").read_text())}
    rows = []
    for name in args.problems or compleib.names():
        plant = compleib.load(name)
        c0, t0 = time.process_time(), time.perf_counter()
        r = performance_limit(plant)
        cpu, wall = time.process_time() - c0, time.perf_counter() - t0
        c1, t1 = time.process_time(), time.perf_counter()
        ver = verify_limit_document(r.certificate).verified if r.certified else False
        vcpu = time.process_time() - c1
        gf = None
        if not args.no_fullorder:
            from lmi_codesign.synthesis.bounds.fullorder import gamma_full

            b = gamma_full(plant)
            gf = b.value
        s = sof.get(name, {})
        ghi = s.get("gamma_hi") if s.get("certified") else None
        lim = r.gamma_lo_any_controller if r.certified else None
        gap = (ghi / lim - 1) if (ghi and lim) else None
        rows.append({"problem": name, "limit": lim, "frequency": r.frequency, "method": r.method,
                     "verified": ver, "sof_gamma_hi": ghi, "gamma_full": gf, "gap": gap,
                     "cpu_s": cpu, "wall_s": wall, "verify_cpu_s": vcpu, "reason": r.reason
                     if not r.certified else ""})
        print(f"{name:6s} limit {_fmt(lim):>12} at {_fmt(r.frequency):>9} {str(r.method):11s} "
              f"SOF {_fmt(ghi):>10} full {_fmt(gf):>10} gap {_fmt(gap, 3):>8} "
              f"cpu {cpu:.3f} wall {wall:.3f}", flush=True)
    within1 = sum(1 for r in rows if r["gap"] is not None and r["gap"] <= 0.01)
    within10 = sum(1 for r in rows if r["gap"] is not None and r["gap"] <= 0.10)
    proven = sum(1 for r in rows if r["limit"])
    slowest = max(rows, key=lambda r: r["wall_s"])
    lines = ["# Certified limits of performance on the COMPleib development set", "",
             "limit: proven lower bound of ||T||_inf for every stabilizing controller "
             "(lmi_codesign.certify.limits, default options); SOF: certified gamma_hi of our "
             "static output feedback (benchmarks/results/sof.json); full: full-order LMI value "
             "(gamma_full, a relaxation on singular plants); gap = SOF / limit - 1 (proven: the "
             "SOF design is within this of the best any controller can do). Times of the limit "
             "(search + proof + verification before issue), one run each, BLAS 1 thread.", "",
             "| problem | limit | frequency (rad/s) | method | SOF gamma_hi | full-order | gap "
             "| CPU (s) | wall (s) | verified |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['problem']} | {_fmt(r['limit'], 8)} | {_fmt(r['frequency'])} | "
                     f"{r['method'] or '-'} | {_fmt(r['sof_gamma_hi'], 8)} | "
                     f"{_fmt(r['gamma_full'])} | {_fmt(r['gap'], 3)} | {r['cpu_s']:.3f} | "
                     f"{r['wall_s']:.3f} | {r['verified']} |")
    lines += ["", f"{len(rows)} problems; limit proven on {proven}; SOF design proven within "
              f"1 % of the limit on {within1}, within 10 % on {within10}; slowest "
              f"{slowest['problem']} {slowest['wall_s']:.3f} s wall "
              f"({slowest['cpu_s']:.3f} s CPU); total CPU "
              f"{sum(r['cpu_s'] for r in rows):.2f} s."]
    print("\n".join(lines[-1:]))
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "limits.md").write_text("\n".join(lines) + "\n")
        (args.out / "limits.json").write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()

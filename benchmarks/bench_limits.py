"""Certified limits of performance on the 34 COMPleib development problems.

For every shipped problem: the proven lower bound for every controller
(:func:`lmi_codesign.certify.limits.performance_limit`), where it was proven, our certified
static-output-feedback gamma (``benchmarks/results/sof.json``, a 3-start nonsmooth run), the
full-order LMI value (:func:`lmi_codesign.synthesis.bounds.fullorder.gamma_full`; a lower bound for
controllers of order <= n, or a relaxation of it on singular plants) and the times (CPU and
wall, one run each), and the certified bracket ``[L, U]`` of the best norm any controller
reaches (:mod:`lmi_codesign.certify.fullorder.place`: ``L`` the larger of the limit and the
full-order Farkas bound, ``U`` a certified full-order controller's norm). The SOF design's
position: ``SOF / U - 1`` (an upper estimate of what the static structure and its search cost)
and ``SOF / L - 1`` (proven gap to the best possible). Counts the problems whose SOF design is
proven within 1 % and within 10 % of the best any controller can do (``SOF / L - 1``), and,
for comparison, with the frequency-wise limit alone. Writes ``limits.md`` / ``limits.json`` to
``--out``.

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
from lmi_codesign.certify.fullorder.bracket import certified_bracket  # noqa: E402
from lmi_codesign.synthesis.bounds.upper_polish import refined_bracket  # noqa: E402
from lmi_codesign.certify.fullorder.place import combine  # noqa: E402
from lmi_codesign.certify.limits import performance_limit  # noqa: E402
from lmi_codesign.certify.limits.verify import verify_limit_document  # noqa: E402

HERE = Path(__file__).resolve().parent


def _fmt(x, d=6):
    return "-" if x is None else (f"{x:.{d}g}" if math.isfinite(x) else "inf")


def _row(name: str, sof: dict, fullorder: bool, bracket: bool) -> dict:
    plant = compleib.load(name)
    c0, t0 = time.process_time(), time.perf_counter()
    r = performance_limit(plant)
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    c1 = time.process_time()
    ver = verify_limit_document(r.certificate).verified if r.certified else False
    vcpu = time.process_time() - c1
    gf = None
    if fullorder:
        from lmi_codesign.synthesis.bounds.fullorder import gamma_full

        gf = gamma_full(plant).value
    c2 = time.process_time()
    ac = combine(r, refined_bracket(plant, certified_bracket(plant)) if bracket else None)
    bcpu = time.process_time() - c2
    s = sof.get(name, {})
    ghi = s.get("gamma_hi") if s.get("certified") else None
    lim = r.gamma_lo_any_controller if r.certified else None
    gap = (ghi / lim - 1) if (ghi and lim) else None
    return {"problem": name, "limit": lim, "frequency": r.frequency, "method": r.method,
            "verified": ver, "sof_gamma_hi": ghi, "gamma_full": gf, "gap": gap,
            "L": ac.lo, "L_by": ac.lower_method, "U": ac.hi, "ratio": ac.ratio,
            "sof_vs_U": ac.cost_vs_U(ghi), "sof_vs_L": ac.gap_vs_L(ghi),
            "cpu_s": cpu, "wall_s": wall, "verify_cpu_s": vcpu, "bracket_cpu_s": bcpu,
            "reason": r.reason if not r.certified else ""}


def _table(rows: list[dict]) -> list[str]:
    lines = ["# Certified limits of performance on the COMPleib development set", "",
             "limit: proven lower bound of ||T||_inf for every stabilizing controller "
             "(lmi_codesign.certify.limits, default options); SOF: certified gamma_hi of our "
             "static output feedback (benchmarks/results/sof.json); full: full-order LMI value "
             "(gamma_full, a float estimate, a relaxation on singular plants; not a bound); "
             "gap = SOF / limit - 1. L: certified lower bound for every controller, the larger "
             "of the limit and the full-order Farkas bound (by: which one); U: certified norm "
             "of a full-order controller (lmi_codesign.certify.fullorder). SOF/U-1: an upper "
             "estimate of what the static structure and its search cost; SOF/L-1: proven gap "
             "of the SOF design to the best any controller can do. Times of the limit (search "
             "+ proof + verification before issue) and of the bracket, one run each, BLAS 1 "
             "thread.", "",
             "| problem | limit | frequency (rad/s) | method | SOF gamma_hi | full-order (float) "
             "| gap | L | L by | U | U/L | SOF/U-1 | SOF/L-1 | CPU limit (s) | wall limit (s) "
             "| CPU bracket (s) | verified |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        by = {None: "-"}.get(r["L_by"], "full-order" if str(r["L_by"]).startswith("full")
                             else "frequency-wise")
        lines.append(f"| {r['problem']} | {_fmt(r['limit'], 8)} | {_fmt(r['frequency'])} | "
                     f"{r['method'] or '-'} | {_fmt(r['sof_gamma_hi'], 8)} | "
                     f"{_fmt(r['gamma_full'])} | {_fmt(r['gap'], 3)} | {_fmt(r['L'], 8)} | "
                     f"{by} | {_fmt(r['U'], 8)} | {_fmt(r['ratio'], 5)} | "
                     f"{_fmt(r['sof_vs_U'], 3)} | {_fmt(r['sof_vs_L'], 3)} | "
                     f"{r['cpu_s']:.3f} | {r['wall_s']:.3f} | {r['bracket_cpu_s']:.2f} | "
                     f"{r['verified']} |")
    return lines


def _count(rows: list[dict], key: str, tol: float) -> int:
    return sum(1 for r in rows if r[key] is not None and r[key] <= tol)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=None, help="directory for limits.md/json")
    ap.add_argument("--no-fullorder", action="store_true", help="skip gamma_full")
    ap.add_argument("--no-bracket", action="store_true", help="skip the bracket [L, U]")
    ap.add_argument("--problems", nargs="*", default=None)
    args = ap.parse_args()
    sof = {r["problem"]: r for r in json.loads((HERE / "results" / "sof.json").read_text())}
    rows = []
    for name in args.problems or compleib.names():
        r = _row(name, sof, not args.no_fullorder, not args.no_bracket)
        rows.append(r)
        print(f"{name:6s} limit {_fmt(r['limit']):>12} SOF {_fmt(r['sof_gamma_hi']):>10} "
              f"L {_fmt(r['L']):>10} U {_fmt(r['U']):>10} SOF/L-1 {_fmt(r['sof_vs_L'], 3):>8} "
              f"cpu {r['cpu_s']:.3f} bracket {r['bracket_cpu_s']:.2f}", flush=True)
    proven = sum(1 for r in rows if r["limit"])
    slowest = max(rows, key=lambda r: r["wall_s"])
    lines = _table(rows)
    lines += ["", f"{len(rows)} problems; limit proven on {proven}, L on "
              f"{sum(1 for r in rows if r['L'])}, U on {sum(1 for r in rows if r['U'])}. SOF "
              f"design proven within 1 % of the best any controller can do (SOF / L - 1) on "
              f"{_count(rows, 'sof_vs_L', 0.01)}, within 10 % on "
              f"{_count(rows, 'sof_vs_L', 0.10)} (with the frequency-wise limit alone: "
              f"{_count(rows, 'gap', 0.01)} and {_count(rows, 'gap', 0.10)}); SOF within 1 % "
              f"of U on {_count(rows, 'sof_vs_U', 0.01)}, within 10 % on "
              f"{_count(rows, 'sof_vs_U', 0.10)}; slowest limit "
              f"{slowest['problem']} {slowest['wall_s']:.3f} s wall "
              f"({slowest['cpu_s']:.3f} s CPU); total CPU limits "
              f"{sum(r['cpu_s'] for r in rows):.2f} s, brackets "
              f"{sum(r['bracket_cpu_s'] for r in rows):.1f} s."]
    print("\n".join(lines[-1:]))
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "limits.md").write_text("\n".join(lines) + "\n")
        (args.out / "limits.json").write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()

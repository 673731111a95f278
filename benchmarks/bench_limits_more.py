"""Certified limits of performance on a COMPleib JSON file, with a fine float estimate.

For every continuous-time problem of the file (``Ts`` absent or 0; discrete ones are skipped):
the proven lower bound for every controller
(:func:`lmi_codesign.certify.limits.performance_limit`, default options), where and how it was
proven, CPU and wall time, and, independently of the search, our best float estimate of the
frequency-wise (Parrott) value: the single-channel value of
:func:`lmi_codesign.certify.limits.search.parrott_float` on a fine logarithmic grid (default
4000 points over 1/100 of the search grid's lowest frequency to 10 times its highest), plus
points beside every pole on the imaginary axis (relative offsets 1e-2 .. 1e-7; for a pole at
0, 1/10 and 1/100 of the lowest grid frequency) and DC when the plant is finite there; points
where ``j omega I - A`` has a condition number above 1e10 are skipped (the float plant is
rounding there). The estimate is a float, not a bound.

``--before FILE`` takes the JSON written by an earlier run (for example with the code before
a change: ``PYTHONPATH=<old tree> python benchmarks/bench_limits_more.py ... --no-fine``) and
adds its proven limit as a column; the summary then counts the problems that gained or lost a
limit.

    python benchmarks/bench_limits_more.py                     # the shipped dev set
    python benchmarks/bench_limits_more.py more.json --out benchmarks/results \\
        --before before.json --name limits_more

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
from importlib import resources  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from lmi_codesign.certify.limits import search as ls  # noqa: E402
from lmi_codesign.certify.limits import performance_limit  # noqa: E402
from lmi_codesign.certify.tolerances import RANK_RTOL  # noqa: E402
from lmi_codesign.plants import Plant  # noqa: E402

KEYS = ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")
#: Relative offsets of the estimate's points beside an axis pole.
SIDE_OFFSETS = tuple(10.0 ** -k for k in range(2, 8))
#: Fractions of the fine grid's lowest frequency added for a pole at 0.
DC_FRACTIONS = (1e-1, 1e-2)
#: |Re lambda| / max(1, |lambda|) below which an eigenvalue counts as on the axis.
AXIS = 1e-9
#: Points where ``j omega I - A`` has a condition number above this are skipped: the float
#: plant there is mostly rounding (a multiple pole at 0 makes ``P`` grow like 1/omega^k).
MAX_CONDITION = 1e10


def _plant(name: str, v: dict) -> Plant:
    return Plant.from_matrices(v["A"], v["B1"], v["B"], v["C1"], v["C"], v["D11"], v["D12"],
                               v["D21"], None, name=name)


def fine_estimate(plant: Plant, points: int) -> tuple[float, float | None]:
    """``(value, frequency)`` of the best single-channel float Parrott value found."""
    data = {k: np.array(getattr(plant, k), dtype=float) for k in KEYS}
    span = ls.frequency_grid(data, 2)
    A = data["A"]
    ev = np.linalg.eigvals(A) if A.size else np.zeros(0)
    poles = sorted({abs(float(e.imag)) for e in ev if abs(e.real) <= AXIS * max(1.0, abs(e))})
    grid = list(np.geomspace(span[0] / 100, span[-1] * 10, points))
    for p in poles:
        grid += ([span[0] / 100 * f for f in DC_FRACTIONS] if p == 0 else
                 [p * (1 + s * d) for d in SIDE_OFFSETS for s in (-1, 1)])
    if not poles or 0.0 not in poles:
        grid.append(0.0)
    grid.append(math.inf)
    z, w = tuple(range(len(plant.z))), tuple(range(len(plant.w)))
    best = (0.0, None)
    for omega in grid:
        if math.isfinite(omega) and any(abs(omega - p) <= AXIS * max(1, omega) for p in poles):
            continue
        near = any((omega < span[0]) if p == 0 else abs(omega - p) <= 0.01 * p for p in poles)
        if math.isfinite(omega) and near and np.linalg.cond(
                1j * omega * np.eye(len(A)) - A) > MAX_CONDITION:
            continue
        pt = ls.float_point(data, float(omega))
        if pt is None:
            continue
        v = ls.parrott_float(pt, z, w, RANK_RTOL)[0]
        if v > best[0]:
            best = (v, float(omega))
    return best


def _fmt(x, d=6):
    if x is None:
        return "-"
    return f"{x:.{d}g}" if math.isfinite(x) else "inf"


def run(problems: dict, fine: int, only: list[str] | None) -> list[dict]:
    rows = []
    for name, v in problems.items():
        if v.get("Ts", 0) != 0 or (only and name not in only):
            continue
        plant = _plant(name, v)
        c0, t0 = time.process_time(), time.perf_counter()
        r = performance_limit(plant)
        cpu, wall = time.process_time() - c0, time.perf_counter() - t0
        est, est_w = fine_estimate(plant, fine) if fine else (None, None)
        rows.append({"problem": name, "nx": len(v["A"]),
                     "limit": r.gamma_lo_any_controller if r.certified else None,
                     "frequency": r.frequency, "method": r.method, "estimate": r.estimate,
                     "fine": est, "fine_frequency": est_w, "cpu_s": cpu, "wall_s": wall,
                     "reason": "" if r.certified else r.reason})
        print(f"{name:8s} n={len(v['A']):4d} limit {_fmt(rows[-1]['limit'], 8):>12} at "
              f"{_fmt(r.frequency):>10} fine {_fmt(est):>10} at {_fmt(est_w):>10} "
              f"cpu {cpu:.2f} {rows[-1]['reason'][:60]}", flush=True)
    return rows


def _table(rows: list[dict], before: dict | None) -> list[str]:
    head = "| problem | n | fine float value | at (rad/s) | proven limit | at (rad/s) | method |"
    sep = "|---|---|---|---|---|---|---|"
    if before is not None:
        head += " before |"
        sep += "---|"
    head += " CPU (s) | wall (s) |"
    sep += "---|---|"
    out = [head, sep]
    for r in rows:
        line = (f"| {r['problem']} | {r['nx']} | {_fmt(r['fine'])} | {_fmt(r['fine_frequency'])} "
                f"| {_fmt(r['limit'], 8)} | {_fmt(r['frequency']) if r['limit'] else '-'} | "
                f"{r['method'] or '-'} |")
        if before is not None:
            b = before.get(r["problem"], {})
            line += f" {_fmt(b.get('limit'), 8)} |"
        out.append(line + f" {r['cpu_s']:.3f} | {r['wall_s']:.3f} |")
    return out


def summary(rows: list[dict], before: dict | None) -> str:
    proven = [r for r in rows if r["limit"]]
    text = (f"{len(rows)} continuous-time problems; limit proven on {len(proven)} (of which "
            f"{sum(1 for r in proven if r['limit'] < 1e-12)} below 1e-12, rounding-level); "
            f"total CPU {sum(r['cpu_s'] for r in rows):.2f} s, slowest "
            f"{max(rows, key=lambda r: r['wall_s'])['problem']} "
            f"{max(r['wall_s'] for r in rows):.2f} s wall.")
    if before is not None:
        had = [r for r in rows if before.get(r["problem"], {}).get("limit")]
        lost = [r["problem"] for r in had if not r["limit"]]
        lower = [r["problem"] for r in had if r["limit"]
                 and r["limit"] < before[r["problem"]]["limit"] * (1 - 1e-9)]
        gained = [r["problem"] for r in proven if not before.get(r["problem"], {}).get("limit")]
        text += (f" Before: proven on {len(had)}; gained {len(gained)} ({', '.join(gained)}); "
                 f"lost {len(lost)} ({', '.join(lost) or 'none'}); lower "
                 f"{len(lower)} ({', '.join(lower) or 'none'}).")
    return text


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("json", nargs="?", type=Path, default=None,
                    help="COMPleib JSON file [the shipped development set]")
    ap.add_argument("--out", type=Path, default=None, help="directory for NAME.md / NAME.json")
    ap.add_argument("--name", default="limits_more", help="file stem of the results")
    ap.add_argument("--before", type=Path, default=None, help="JSON of an earlier run")
    ap.add_argument("--fine", type=int, default=4000, help="fine-grid points (0: no estimate)")
    ap.add_argument("--no-fine", action="store_true", help="skip the fine float estimate")
    ap.add_argument("--problems", nargs="*", default=None)
    args = ap.parse_args()
    if args.json is None:
        text = resources.files("lmi_codesign.data").joinpath("compleib_dev.json").read_text()
        source = "the shipped COMPleib development set"
    else:
        text, source = args.json.read_text(), args.json.name
    rows = run(json.loads(text), 0 if args.no_fine else args.fine, args.problems)
    before = None
    if args.before is not None:
        before = {r["problem"]: r for r in json.loads(args.before.read_text())}
    lines = [f"# Certified limits of performance on {source}", "",
             "fine float value: the best single-channel float Parrott value on a fine grid "
             "(not a bound; bench_limits_more.py docstring); proven limit: "
             "lmi_codesign.certify.limits.performance_limit with default options, verified "
             "before issue; before: the same on the code before the change. One run each, "
             "BLAS 1 thread.", "", *_table(rows, before), "", summary(rows, before)]
    print(lines[-1])
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / f"{args.name}.md").write_text("\n".join(lines) + "\n")
        (args.out / f"{args.name}.json").write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()

"""Static output feedback on the 34 COMPleib development problems with the nonsmooth method.

For every shipped problem: seeded multistart (``--starts``, ``--seed``) with a per-problem time
limit, the best start certified per channel (:func:`lmi_codesign.certify.certify_system`).
Prints a table and writes it (Markdown) plus the raw rows (JSON) to ``--out``.

    python benchmarks/bench_sof.py --starts 3 --seed 1 --time-limit 20 --out benchmarks/results

BLAS is limited to one thread (small dense matrices; several benchmark processes may share the
machine), set before numpy is imported.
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
from lmi_codesign.errors import StabilizationError  # noqa: E402
from lmi_codesign.synthesis.config import default_structure  # noqa: E402
from lmi_codesign.synthesis.multistart import TuneOptions, tune  # noqa: E402
from lmi_codesign.synthesis.nonsmooth import NonsmoothOptions  # noqa: E402
from lmi_codesign.synthesis.problem import TuningProblem  # noqa: E402


def run_problem(name: str, starts: int, seed: int, time_limit: float, cert_limit: float,
                max_iter: int) -> dict:
    plant = compleib.load(name)
    prob = TuningProblem(plant, default_structure(plant, 0))
    row = {"problem": name, "n": plant.n_states, "nu": len(plant.u), "ny": len(plant.y),
           "starts": starts, "seed": seed}
    t0 = time.monotonic()
    opts = TuneOptions(starts=starts, seed=seed, time_limit=time_limit,
                       nonsmooth=NonsmoothOptions(max_iter=max_iter),
                       certify_time_limit=cert_limit)
    try:
        res = tune(prob, opts)
    except StabilizationError as exc:
        row.update(stabilized=0, gamma=None, gamma_lo=None, gamma_hi=None, certified=False,
                   time_s=time.monotonic() - t0, note=str(exc)[:120])
        return row
    cert_time = sum(c.time_s for c in res.channels)
    row.update(stabilized=sum(1 for h in res.history if h["stable"]), gamma=res.gamma,
               gamma_lo=res.gamma_lo, gamma_hi=res.gamma_hi, certified=res.certified,
               time_s=res.time_s, cert_time_s=cert_time,
               iterations=res.iterations, status=res.status,
               note="" if res.certified else res.channels[0].reason[:80])
    pub = compleib.PUBLISHED_SOF.get(name)
    if pub:
        row["hifoo"] = pub["HIFOO"]
        row["ratio_hifoo"] = res.gamma / pub["HIFOO"]
    return row


def fmt(x, digits=6):
    if x is None:
        return "-"
    if isinstance(x, float):
        if not math.isfinite(x):
            return "inf"
        return f"{x:.{digits}g}"
    return str(x)


def table(rows: list[dict]) -> str:
    head = ("| problem | n | nu | ny | stabilized | gamma | certified interval | time (s) | "
            "cert (s) | HIFOO | ratio | note |")
    lines = [head, "|" + "---|" * 12]
    for r in rows:
        iv = (f"[{fmt(r['gamma_lo'], 8)}, {fmt(r['gamma_hi'], 8)}]" if r.get("certified")
              else ("not certified" if r.get("gamma") is not None else "not stabilized"))
        lines.append(
            f"| {r['problem']} | {r['n']} | {r['nu']} | {r['ny']} | "
            f"{r['stabilized']}/{r['starts']} | {fmt(r['gamma'])} | {iv} | "
            f"{r['time_s']:.1f} | {fmt(r.get('cert_time_s'), 2)} | {fmt(r.get('hifoo'))} | "
            f"{fmt(r.get('ratio_hifoo'), 4)} | {r.get('note', '')} |")
    n_cert = sum(1 for r in rows if r.get("certified"))
    n_unstab = [r["problem"] for r in rows if not r["stabilized"]]
    lines.append("")
    lines.append(f"{len(rows)} problems, {n_cert} certified; not stabilized: "
                 f"{', '.join(n_unstab) if n_unstab else 'none'}; total time "
                 f"{sum(r['time_s'] for r in rows):.0f} s")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--time-limit", type=float, default=20.0,
                    help="synthesis seconds per problem (shared by its starts)")
    ap.add_argument("--cert-time-limit", type=float, default=60.0,
                    help="certification seconds per channel")
    ap.add_argument("--max-iter", type=int, default=500)
    ap.add_argument("--problems", nargs="*", default=None)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    args = ap.parse_args()
    names = args.problems or compleib.names()
    rows = []
    args.out.mkdir(parents=True, exist_ok=True)
    for name in names:
        r = run_problem(name, args.starts, args.seed, args.time_limit, args.cert_time_limit,
                        args.max_iter)
        rows.append(r)
        print(f"{name:7s} gamma={fmt(r['gamma'])} certified={r['certified']} "
              f"[{fmt(r['gamma_lo'], 8)}, {fmt(r['gamma_hi'], 8)}] {r['time_s']:.1f}s "
              f"stabilized {r['stabilized']}/{r['starts']}", flush=True)
        (args.out / "sof.json").write_text(json.dumps(rows, indent=1))
    text = table(rows)
    print(text)
    (args.out / "sof.md").write_text(
        f"# Static output feedback on the COMPleib development set\n\n"
        f"nonsmooth method, {args.starts} starts, seed {args.seed}, synthesis time limit "
        f"{args.time_limit} s per problem, certification limit {args.cert_time_limit} s per "
        f"channel, iteration cap {args.max_iter} per start.\n\n{text}\n")


if __name__ == "__main__":
    main()

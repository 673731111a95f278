"""CPU of the SOF benchmark's worker in two source trees, interleaved (a before/after check).

For every problem, the worker of ``benchmarks/bench_sof.py`` (``tune --order 0 --starts 3
--seed 1``, certification included, one fresh process: interpreter and imports counted) of tree
A and of tree B, ``--reps`` times each, the order alternating between repetitions, so that a
change in the load of a shared machine falls on both trees alike. Prints one JSON row per
problem: the CPU seconds of every repetition (``a``, ``b``), the certified ``gamma_hi`` of each
tree, and writes the table (minimum CPU over the repetitions, the ratio to HIFOO's median CPU of
``benchmarks/data/hifoo_compleib.json``, ``gamma_hi`` of each tree) to ``--md``.

    OPENBLAS_NUM_THREADS=1 nice python benchmarks/bench_cpu_ab.py --a /work/main \\
        --b . --problems NN2 AC17 --reps 2 --md /tmp/ab.md
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import bench_sof  # noqa: E402


def run(tree: Path, name: str) -> tuple[float, dict]:
    """CPU seconds of one worker process of ``tree`` on ``name``, and its JSON line."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run([sys.executable, str(tree / "benchmarks" / "bench_sof.py"), "--worker",
                        name], capture_output=True, text=True, check=True)
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return cpu, json.loads(p.stdout.strip().splitlines()[-1])


def table(rows: list[dict], hifoo: dict) -> str:
    lines = ["| problem | CPU A s | CPU B s | B/A | HIFOO median s | ratio A | ratio B | "
             "gamma_hi A | gamma_hi B | B/A - 1 |", "|" + "---|" * 10]
    ra, rb = [], []
    for r in rows:
        a, b = min(r["a"]), min(r["b"])
        h = hifoo.get(r["problem"], {}).get("cpu")
        ga, gb = r["gamma_hi_a"], r["gamma_hi_b"]
        if h:
            ra.append(a / h)
            rb.append(b / h)
        lines.append(f"| {r['problem']} | {a:.2f} | {b:.2f} | {b / a:.2f} | "
                     f"{bench_sof.fmt(h, 3)} | {bench_sof.fmt(a / h if h else None, 3)} | "
                     f"{bench_sof.fmt(b / h if h else None, 3)} | {bench_sof.fmt(ga, 9)} | "
                     f"{bench_sof.fmt(gb, 9)} | "
                     f"{bench_sof.fmt(gb / ga - 1 if ga and gb else None, 2)} |")
    ta, tb = sum(min(r["a"]) for r in rows), sum(min(r["b"]) for r in rows)
    lines.append("")
    lines.append(f"Total CPU A {ta:.1f} s, B {tb:.1f} s ({tb / ta - 1:+.1%}).")
    if ra:
        lines.append(f"Median CPU ratio to HIFOO: A {statistics.median(ra):.3g}, "
                     f"B {statistics.median(rb):.3g} ({len(ra)} problems).")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", type=Path, required=True, help="tree A (e.g. main's worktree)")
    ap.add_argument("--b", type=Path, required=True, help="tree B")
    ap.add_argument("--problems", nargs="+", required=True)
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--md", type=Path, default=None)
    a = ap.parse_args(argv)
    trees = {"a": a.a.resolve(), "b": a.b.resolve()}
    rows = []
    for name in a.problems:
        row: dict = {"problem": name, "a": [], "b": []}
        for k in range(a.reps):
            for t in (("a", "b") if k % 2 == 0 else ("b", "a")):
                cpu, d = run(trees[t], name)
                row[t].append(cpu)
                row[f"gamma_hi_{t}"] = d["gamma_hi"] if d.get("certified") else None
        rows.append(row)
        print(json.dumps(row), flush=True)
    text = table(rows, bench_sof.read_hifoo(bench_sof.HIFOO_FILE))
    if a.md:
        a.md.write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()

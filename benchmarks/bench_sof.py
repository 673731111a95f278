"""Static output feedback on the 34 COMPleib development problems with the default ``tune``.

For every shipped problem: ``lmi-codesign tune --compleib NAME`` with the command line's
defaults (method, starts, seed, budgets), run in this process through
:func:`lmi_codesign.cli.main` -- the tuning, the certification of every channel and the gap
reference included -- with CPU seconds (``time.process_time``) and wall seconds per problem.
The start-up of a fresh ``lmi-codesign`` process (interpreter and imports, the same for every
problem) is measured once and reported beside. Beside each problem:

* ``before``: the gamma of ``benchmarks/results/sof_before.json`` (the nonsmooth method, 3 starts,
  seed 1, a 30 s wall-clock limit per problem, as measured before the budgets of issue 12);
* ``HIFOO``: HIFOO 3.5 measured on the same machine (``--hifoo FILE``: lines ``RESULT
  <problem> <seed> <gamma> <cpu_s> <wall_s>``, one HIFOO run per seed with its default options
  -- 3 random starts, BFGS then gradient sampling -- in GNU Octave 7 with the control package;
  HIFOO itself is GPL and not part of this repository), the median over its seeds of gamma and
  of the CPU seconds, and its best gamma.

Prints the table and writes it (Markdown) plus the raw rows (JSON) to ``--out``.

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_sof.py --hifoo benchmarks/results/hifoo_octave.txt
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import contextlib  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from lmi_codesign import compleib  # noqa: E402
from lmi_codesign.cli import main as cli_main  # noqa: E402

HERE = Path(__file__).resolve().parent


def read_hifoo(path: Path | None) -> dict:
    """``{problem: {"gamma": median, "best": min, "cpu": median, "seeds": k, "unfinished": u}}``.

    A run that did not finish (gamma ``nan``; its CPU field the limit it hit, e.g. ``600`` CPU
    seconds, or ``900wall`` for a wall-clock stop) counts in the CPU median at that limit (a
    lower bound) and not in the gamma statistics.
    """
    if path is None or not path.exists():
        return {}
    runs: dict[str, list[tuple[float, float]]] = {}
    for line in path.read_text().splitlines():
        parts = line.split()
        if len(parts) != 6 or parts[0] != "RESULT":
            continue
        cpu_txt = parts[4].replace("wall", "")
        try:
            g, c = float(parts[3]), float(cpu_txt)
        except ValueError:
            continue
        runs.setdefault(parts[1], []).append((g, c))
    out = {}
    for k, v in runs.items():
        done = [g for g, _ in v if math.isfinite(g)]
        cpus = [c for _, c in v if math.isfinite(c)]
        if not done:
            continue
        out[k] = {"gamma": statistics.median(done), "best": min(done),
                  "cpu": statistics.median(cpus) if cpus else math.nan, "seeds": len(v),
                  "unfinished": len(v) - len(done)}
    return out


def startup_cpu() -> tuple[float, float]:
    """CPU and wall seconds of ``lmi-codesign --version`` plus the tune imports."""
    code = ("import sys; from lmi_codesign.cli import main; import lmi_codesign.cli.tune, "
            "lmi_codesign.synthesis.methods, lmi_codesign.certify")
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    w = time.perf_counter() - w0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), w


def run_problem(name: str, args: list[str]) -> dict:
    plant = compleib.load(name)
    out, err = io.StringIO(), io.StringIO()
    c0, w0 = time.process_time(), time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli_main(["tune", "--compleib", name, "--json"] + args)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    row = {"problem": name, "n": plant.n_states, "nu": len(plant.u), "ny": len(plant.y),
           "exit": code, "cpu_s": cpu, "wall_s": wall,
           "progress_lines": len(err.getvalue().splitlines())}
    try:
        d = json.loads(out.getvalue().strip().splitlines()[-1])
    except (ValueError, IndexError):
        row.update(gamma=None, gamma_lo=None, gamma_hi=None, certified=False,
                   note=err.getvalue().strip().splitlines()[-1][:100] if err.getvalue() else "")
        return row
    row.update(gamma=d["gamma"], gamma_lo=d["gamma_lo"], gamma_hi=d["gamma_hi"],
               certified=d["certified"], status=d["status"], iterations=d["iterations"],
               starts=d["starts"], seed=d["seed"], method=d["method"],
               phase_iterations=d.get("phase_iterations"), note="")
    return row


def fmt(x, digits=6):
    if x is None:
        return "-"
    if isinstance(x, float):
        return "inf" if not math.isfinite(x) else f"{x:.{digits}g}"
    return str(x)


def table(rows: list[dict], hifoo: dict) -> str:
    head = ("| problem | n | gamma (certified) | CPU s | wall s | before | vs before | "
            "HIFOO median | HIFOO best | vs HIFOO best | HIFOO CPU s | CPU / HIFOO |")
    lines = [head, "|" + "---|" * 12]
    for r in rows:
        g = r.get("gamma_hi") if r.get("certified") else r.get("gamma")
        mark = "" if r.get("certified") else " (not certified)"
        h = hifoo.get(r["problem"], {})
        vb = g / r["before"] - 1 if (g and r.get("before")) else None
        vh = g / h["best"] - 1 if (g and h) else None
        ch = r["cpu_s"] / h["cpu"] if h else None
        unf = f" ({h['unfinished']} unfinished)" if h.get("unfinished") else ""
        lines.append(
            f"| {r['problem']} | {r['n']} | {fmt(g, 8)}{mark} | {r['cpu_s']:.2f} | "
            f"{r['wall_s']:.1f} | {fmt(r.get('before'))} | {fmt(vb, 2)} | "
            f"{fmt(h.get('gamma'))} | {fmt(h.get('best'))} | {fmt(vh, 2)} | "
            f"{fmt(h.get('cpu'), 3)}{unf} | {fmt(ch, 2)} |")
    cpus = [r["cpu_s"] for r in rows]
    n_cert = sum(1 for r in rows if r.get("certified"))
    worse = [r["problem"] for r in rows if r.get("before") and r.get("gamma_hi")
             and r["gamma_hi"] > r["before"] * (1 + 1e-6)]
    lines += ["", f"{len(rows)} problems, {n_cert} certified; CPU seconds per problem: median "
                  f"{statistics.median(cpus):.2f}, mean {statistics.mean(cpus):.2f}, max "
                  f"{max(cpus):.2f}, total {sum(cpus):.1f}",
              f"worse than before by more than 1e-6 relative: {', '.join(worse) or 'none'}"]
    both = [(r, hifoo[r["problem"]]) for r in rows if r["problem"] in hifoo]
    if both:
        ours = [r["cpu_s"] for r, _ in both]
        theirs = [h["cpu"] for _, h in both]
        better = sum(1 for r, h in both if (r.get("gamma_hi") or math.inf) <= h["gamma"])
        within = sum(1 for r, h in both
                     if (r.get("gamma_hi") or math.inf) <= h["best"] * 1.01)
        lines.append(f"HIFOO measured on {len(both)} problems: CPU median ours "
                     f"{statistics.median(ours):.2f} s vs HIFOO {statistics.median(theirs):.2f} s"
                     f", total {sum(ours):.1f} s vs {sum(theirs):.1f} s; ours <= HIFOO's median "
                     f"gamma on {better}, within 1 % of HIFOO's best on {within}")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", nargs="*", default=None)
    ap.add_argument("--hifoo", type=Path, default=HERE / "results" / "hifoo_octave.txt")
    ap.add_argument("--before", type=Path, default=HERE / "results" / "sof_before.json")
    ap.add_argument("--tune-args", default="", help="extra options of 'tune' (default: none)")
    ap.add_argument("--out", type=Path, default=HERE / "results")
    a = ap.parse_args(argv)
    names = a.problems or compleib.names()
    hifoo = read_hifoo(a.hifoo)
    before = {}
    if a.before.exists():
        before = {r["problem"]: r["gamma"] for r in json.loads(a.before.read_text())}
    extra = a.tune_args.split()
    s_cpu, s_wall = startup_cpu()
    rows = []
    a.out.mkdir(parents=True, exist_ok=True)
    for name in names:
        r = run_problem(name, extra)
        r["before"] = before.get(name)
        rows.append(r)
        print(f"{name:7s} gamma={fmt(r['gamma_hi'] or r['gamma'], 9)} certified={r['certified']}"
              f" cpu={r['cpu_s']:.2f}s wall={r['wall_s']:.1f}s status={r.get('status')}",
              flush=True)
        (a.out / "sof.json").write_text(json.dumps(rows, indent=1))
    text = table(rows, hifoo)
    print(text)
    print(f"start-up of a fresh process (interpreter, package, synthesis and certification "
          f"imports): {s_cpu:.2f} s CPU, {s_wall:.2f} s wall, once per command")
    (a.out / "sof.md").write_text(
        "# Static output feedback on the COMPleib development set, default `tune`\n\n"
        f"`lmi-codesign tune --compleib NAME {a.tune_args}` (the defaults: method, starts, "
        "seed and iteration budgets of the command line), CPU seconds per problem for the "
        "tuning, the certification of every channel and the gap reference, measured in one "
        "process on a shared 2-core machine with one BLAS thread. Start-up of a fresh process "
        f"(once per command, not included): {s_cpu:.2f} s CPU. HIFOO 3.5 measured on the same "
        "machine (GNU Octave 7, control package, default options, one run per seed; median "
        "over the seeds).\n\n" + text + "\n")


if __name__ == "__main__":
    main()

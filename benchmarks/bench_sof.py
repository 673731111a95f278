"""Static output feedback on COMPleib (n <= 60): our default tuner beside HIFOO 3.5.

For every problem of ``benchmarks/compleib_sets.py`` (the 34 shipped development problems and
the 75 other continuous-time COMPleib problems with at most 60 states): the equivalent of
``lmi-codesign tune --compleib NAME --order 0 --starts 3 --seed 1`` as a library call -- the
default method, its default budgets, the certification of the result included (the
any-controller bracket of the command line is not: it bounds every controller, not the tuned
one) -- in a fresh Python process per problem, so that its CPU seconds are the whole process
(interpreter, imports, tuning, certification) and a crash or a hang of one problem is recorded
and does not stop the others (``--cpu-limit`` CPU seconds per problem, default 900).

Beside it, the HIFOO table ``benchmarks/data/hifoo_compleib.json`` written by
``benchmarks/hifoo_run.py`` (HIFOO 3.5 in GNU Octave, one run per seed, the gain's closed-loop
norm recomputed by :func:`lmi_codesign.norms.hinf_norm`): HIFOO's best over its seeds and the
median CPU of its Octave processes. Columns: certified gamma_hi, HIFOO best, ratio, stabilized
by each, CPU (ours, HIFOO median, ratio), miss (ours > 1.01 x HIFOO best, or not stabilized
where HIFOO stabilizes) and crash. The rows go to ``--out``/sof_compleib.json after every
problem; the table to ``--out``/sof.md (``benchmarks/results/sof.json`` is another table: the
development set's 3-start runs that the limit benchmarks compare against).

    OPENBLAS_NUM_THREADS=1 nice python benchmarks/bench_sof.py
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import resource  # noqa: E402
import signal  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent), str(HERE)]  # this tree's package and benchmarks

import compleib_sets  # noqa: E402
from lmi_codesign.certify.tolerances import CERTIFY_RTOL, ZERO_GAIN_SCALE  # noqa: E402

HIFOO_FILE = HERE / "data" / "hifoo_compleib.json"
#: A miss: our certified gamma above HIFOO's best by more than this fraction.
MISS_FRACTION = 0.01
#: Problem size from which the CPU ratio is also summarized separately.
LARGE_STATES = 20
#: CPU seconds one problem may use (its whole process).
DEFAULT_CPU_LIMIT_S = 900.0
STARTS, SEED, ORDER = 3, 1, 0
#: The file of the rows in ``--out``.
ROWS = "sof_compleib.json"


def worker(name: str) -> None:
    """Tune ``name`` in this process and print one JSON line (the parent's row)."""
    c0 = time.process_time()
    from lmi_codesign.synthesis import default_method, run_method
    from lmi_codesign.synthesis.config import default_structure
    from lmi_codesign.synthesis.nonsmooth.multistart import TuneOptions
    from lmi_codesign.synthesis.problem import TuningProblem

    plant = compleib_sets.load(name)
    problem = TuningProblem(plant, default_structure(plant, ORDER))
    c1 = time.process_time()
    res = run_method(default_method(), problem, TuneOptions(starts=STARTS, seed=SEED))
    c2 = time.process_time()
    d = res.to_dict()
    print(json.dumps({"gamma_hi": res.gamma_hi, "gamma": res.gamma, "certified": res.certified,
                      "stable": bool(res.stable), "status": res.status,
                      "method": d.get("method"), "import_cpu_s": c1 - c0,
                      "tune_cpu_s": c2 - c1,
                      "phase_iterations": d["extra"].get("phase_iterations")}))


def run_problem(name: str, cpu_limit: float) -> dict:
    """Run :func:`worker` for ``name`` in a fresh process; CPU of that whole process.

    ``cpu_limit``: CPU seconds the process may use (``RLIMIT_CPU``; CPU, not wall-clock time,
    so that the load of a shared machine does not decide which problems finish).
    """
    limit = int(math.ceil(cpu_limit))

    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_CPU, (limit, limit + 1))

    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    p = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker", name],
                       capture_output=True, text=True, preexec_fn=cap)
    wall = time.perf_counter() - w0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    row = {"problem": name, "set": compleib_sets.source(name),
           "n": compleib_sets.load(name).n_states, "cpu_s": cpu, "wall_s": wall}
    try:
        row.update(json.loads(p.stdout.strip().splitlines()[-1]))
    except (ValueError, IndexError):
        last = (p.stderr.strip().splitlines() or [""])[-1][:160]
        over = p.returncode in (-signal.SIGXCPU, -signal.SIGKILL)
        row.update(gamma_hi=None, gamma=None, certified=False, stable=False,
                   crash=f"over {limit} CPU s" if over else f"exit {p.returncode}: {last}")
    return row


def read_hifoo(path: Path) -> dict:
    """``{problem: {"best", "stable", "cpu", "seeds", "capped"}}`` from the HIFOO table.

    ``best``: the smallest recomputed closed-loop norm over the seeds whose gain stabilizes
    (None when none does); ``cpu``: the median CPU seconds of the Octave processes.
    """
    if not path.exists():
        return {}
    runs: dict[str, list[dict]] = {}
    for r in json.loads(path.read_text())["runs"]:
        runs.setdefault(r["problem"], []).append(r)
    out = {}
    for k, v in runs.items():
        ok = [r["gamma"] for r in v if r.get("stable") and r.get("gamma") is not None]
        out[k] = {"best": min(ok) if ok else None, "stable": bool(ok), "seeds": len(v),
                  "cpu": statistics.median(r["process_cpu_s"] for r in v),
                  "capped": sum(1 for r in v if r.get("capped"))}
    return out


def fmt(x, digits=6) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return "inf" if not math.isfinite(x) else f"{x:.{digits}g}"
    return str(x)


def _crash(r: dict) -> str:
    """The crash text of a row; a clean "no stabilizing gain" stop is not a crash."""
    c = r.get("crash") or ""
    return "" if "StabilizationError" in c else c


def _flags(r: dict, h: dict) -> tuple[float | None, bool]:
    """(gamma ratio ours / HIFOO best, miss)."""
    g = r.get("gamma_hi") if r.get("certified") else None
    if not h or h.get("best") is None:
        return None, False
    if g is None or not r.get("stable"):
        return None, True
    # HIFOO's best 0 (a zero closed loop, NN10: B1 = 0): the certifier proves a zero system at
    # its level ZERO_GAIN_SCALE (2^-40, rounded up within its tightness CERTIFY_RTOL), not at
    # 0, so that bound counts as 0
    zero = g <= ZERO_GAIN_SCALE * (1 + CERTIFY_RTOL)
    ratio = g / h["best"] if h["best"] > 0 else (1.0 if zero else math.inf)
    return ratio, ratio > 1 + MISS_FRACTION


def _summary(rows: list[dict], hifoo: dict) -> list[str]:
    both = [(r, hifoo[r["problem"]]) for r in rows if r["problem"] in hifoo]
    crashes = [r["problem"] for r in rows if _crash(r)]
    unstab = [r["problem"] for r, h in both if h["stable"] and not r.get("stable")]
    misses = [(r["problem"], _flags(r, h)[0]) for r, h in both
              if _flags(r, h)[1] and r.get("stable")]
    cert = sum(1 for r in rows if r.get("certified"))
    have = {r["problem"] for r in rows}
    unmeasured = [k for k in compleib_sets.names("all") if k not in have]
    no_hifoo = [r["problem"] for r in sorted(rows, key=lambda r: (r["n"], r["problem"]))
                if r["problem"] not in hifoo]
    lines = [f"{len(rows)} problems, {cert} certified, {len(both)} with a HIFOO run.",
             f"- not measured yet ({len(unmeasured)} of the set): "
             f"{', '.join(unmeasured) or 'none'}",
             f"- measured by us, no HIFOO run yet: {len(no_hifoo)} "
             f"({', '.join(no_hifoo) or 'none'})",
             f"- crashes: {len(crashes)} ({', '.join(crashes) or 'none'})",
             f"- not stabilized by us where HIFOO stabilizes: {len(unstab)} "
             f"({', '.join(unstab) or 'none'})",
             f"- misses > {MISS_FRACTION:.0%} (certified gamma above HIFOO's best): "
             f"{len(misses)} ({', '.join(f'{p} {x:.3g}' for p, x in misses) or 'none'})"]
    for label, sel in (("all", both), (f"n >= {LARGE_STATES}",
                                       [(r, h) for r, h in both if r["n"] >= LARGE_STATES])):
        ratios = [r["cpu_s"] / h["cpu"] for r, h in sel if h["cpu"] > 0]
        if ratios:
            q = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else [ratios[0]] * 3
            lines.append(f"- CPU ratio ours / HIFOO median ({label}, {len(ratios)} problems): "
                         f"median {statistics.median(ratios):.3g}, quartiles {q[0]:.3g} and "
                         f"{q[2]:.3g}, range {min(ratios):.3g} to {max(ratios):.3g}")
    return lines


def table(rows: list[dict], hifoo: dict) -> str:
    """The Markdown table and its summary lines."""
    head = ("| problem | n | our gamma_hi (certified) | HIFOO best (recomputed) | ratio | "
            "stabilized ours / HIFOO | CPU ours s | CPU HIFOO median s | CPU ratio | miss | "
            "crash |")
    lines = [head, "|" + "---|" * 11]
    for r in sorted(rows, key=lambda r: (r["n"], r["problem"])):
        h = hifoo.get(r["problem"], {})
        ratio, miss = _flags(r, h)
        g = r.get("gamma_hi") if r.get("certified") else None
        mark = "" if g is not None or r.get("gamma") is None else f" ({fmt(r['gamma'])}, not " \
                                                                   "certified)"
        cr = r["cpu_s"] / h["cpu"] if h.get("cpu") else None
        cap = f" ({h['capped']} capped)" if h.get("capped") else ""
        lines.append(
            f"| {r['problem']} | {r['n']} | {fmt(g, 8)}{mark} | {fmt(h.get('best'), 8)} | "
            f"{fmt(ratio, 4)} | {fmt(bool(r.get('stable')))} / "
            f"{fmt(h.get('stable')) if h else '-'} | {r['cpu_s']:.2f} | "
            f"{fmt(h.get('cpu'), 3)}{cap} | {fmt(cr, 3)} | {'MISS' if miss else ''} | "
            f"{_crash(r)} |")
    return "\n".join(lines + [""] + _summary(rows, hifoo))


def _claim(folder: Path, name: str) -> bool:
    """Claim ``name`` for this runner (atomically); False if another runner has it."""
    folder.mkdir(parents=True, exist_ok=True)
    try:
        os.close(os.open(folder / name, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    return True


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worker", metavar="NAME", help=argparse.SUPPRESS)
    ap.add_argument("--problems", nargs="*", default=None)
    ap.add_argument("--set", default="all", choices=("dev", "more", "all"))
    ap.add_argument("--hifoo", type=Path, default=HIFOO_FILE)
    ap.add_argument("--cpu-limit", type=float, default=DEFAULT_CPU_LIMIT_S,
                    help="CPU seconds per problem (default %(default)s)")
    ap.add_argument("--claims", type=Path, default=None,
                    help="a folder shared by several runners: each problem is run by the "
                         "first runner that claims it")
    ap.add_argument("--merge", type=Path, nargs="*", default=[],
                    help="with --table-only: also the rows of these row files")
    ap.add_argument("--resume", action="store_true", help=f"keep the rows of --out/{ROWS}")
    ap.add_argument("--table-only", action="store_true", help=f"rewrite sof.md from {ROWS}")
    ap.add_argument("--out", type=Path, default=HERE / "results")
    a = ap.parse_args(argv)
    if a.worker:
        worker(a.worker)
        return
    a.out.mkdir(parents=True, exist_ok=True)
    rows = json.loads((a.out / ROWS).read_text()) if a.resume or a.table_only else []
    for extra in a.merge:
        rows += [r for r in json.loads(extra.read_text())
                 if r["problem"] not in {q["problem"] for q in rows}]
    done = {r["problem"] for r in rows}
    for name in ([] if a.table_only else a.problems or compleib_sets.names(a.set)):
        if name in done or (a.claims and not _claim(a.claims, name)):
            continue
        r = run_problem(name, a.cpu_limit)
        rows.append(r)
        print(f"{name:9s} n={r['n']:3d} gamma_hi={fmt(r.get('gamma_hi'), 9)} "
              f"certified={r.get('certified')} stable={r.get('stable')} cpu={r['cpu_s']:.2f}s "
              f"wall={r['wall_s']:.1f}s {r.get('crash') or ''}", flush=True)
        (a.out / ROWS).write_text(json.dumps(rows, indent=1))
    text = table(rows, read_hifoo(a.hifoo))
    (a.out / "sof.md").write_text(
        "# Static output feedback on COMPleib (n <= 60): default tuner beside HIFOO 3.5\n\n"
        f"Ours: `tune --order {ORDER} --starts {STARTS} --seed {SEED}` as a library call (default "
        "method and budgets, certification included), one fresh Python process per problem; "
        "CPU = that whole process (start-up and imports included). HIFOO: "
        "`benchmarks/data/hifoo_compleib.json` (see its header: version, Octave, options, "
        "seeds), best recomputed closed-loop norm over its seeds, median CPU of its Octave "
        "processes. Shared 2-core machine, one BLAS thread, `nice`.\n\n" + text + "\n")
    print(text)


if __name__ == "__main__":
    main()

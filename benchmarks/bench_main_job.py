"""Benchmark of the README's main job, ``lmi-codesign elmo`` (defaults, or ``--quick``).

Usage::

    python benchmarks/bench_main_job.py [--quick] [--out DIR] [--md FILE]
                                        [--before FILE] [-- more elmo options]

Runs the job in this process (the CLI's own code path, :func:`lmi_codesign.cli.elmo.run_elmo`,
with its default executor: two local worker processes, one BLAS thread each) and prints

* the CLI start-up: wall time of ``lmi-codesign --help`` and ``lmi-codesign verify --help``
  (a fresh interpreter each, best of three);
* per stage, the CPU seconds summed over every process that worked on it (each job measures
  ``time.process_time`` in its worker; the certification in this process its thread's time),
  from ``summary.json``'s per-strategy ``timing`` (keys ``cpu_*``);
* the wall time of the phases as this process saw them (the stages overlap: the limits,
  robust certificates and max masses run beside the searches, so the phase after the
  co-design is only the wait for what is left of them);
* the total wall and CPU (this process and its children, ``getrusage``) and the ratio to a
  stored before-figure (``--before``, JSON with ``wall_s`` and ``cpu_s``). The worker
  processes are children of multiprocessing's fork server, not of this process: it is stopped
  and reaped after the job (:func:`reap_forkserver`), so that ``RUSAGE_CHILDREN`` holds
  every worker's CPU;
* every certified number of ``summary.json`` (design gamma, limits, robust interval, ``M*``),
  so that two runs can be compared.

With ``--md`` the same is written as a Markdown file. The CPU figures are what to compare on a
loaded machine; the wall time only on a quiet one.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

#: Phases of the main job, by the first progress line of each (this process's view).
PHASES = (("co-design", "strategy I"), ("limits (wait)", "certified limits"),
          ("robust (wait)", "robust certificates"), ("M* (wait)", "certified max payload"),
          ("report", "report written"))
#: CPU keys of summary.json's per-strategy timing, by stage.
STAGES = (("search", "cpu_search"), ("certification", "cpu_certification"),
          ("Pareto", "cpu_pareto"), ("limits", "cpu_limits"), ("robust", "cpu_robust"),
          ("M*", "cpu_max_mass"), ("simulation", "cpu_simulation"))


def _cpu() -> float:
    me = resource.getrusage(resource.RUSAGE_SELF)
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + ch.ru_utime + ch.ru_stime


def reap_forkserver() -> bool:
    """Stop multiprocessing's fork server and wait for it (True if one was running).

    The local workers of :mod:`lmi_codesign.parallel` are started by the fork server
    (start method ``"forkserver"``), which reaps them; their CPU reaches this process's
    ``RUSAGE_CHILDREN`` only once the fork server itself is reaped, which otherwise happens
    at exit, after the total is read. The pools are shut down (workers joined) when the job
    returns, so only the idle server is stopped here. Uses the standard library's
    ``ForkServer._stop`` (the method its own tests use; there is no public one).
    """
    from multiprocessing import forkserver

    server = getattr(forkserver, "_forkserver", None)
    if server is None or getattr(server, "_forkserver_pid", None) is None:
        return False
    server._stop()
    return True


def startup(args: list[str], repeat: int = 3) -> float:
    """Best wall time of ``python -m lmi_codesign ARGS`` in a fresh interpreter [s]."""
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "lmi_codesign", *args], check=True,
                       stdout=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t)
    return best


def certified_numbers(summary: dict) -> dict:
    """Per strategy: design interval, limits, robust interval, M* (from summary.json)."""
    out = {}
    for s, r in summary["strategies"].items():
        rob = r.get("robust") or {}
        mm = r.get("max_payload_mass_certified") or {}
        out[s] = {"design": r["gamma_performance"],
                  "limits": [x.get("gamma_lo_any_controller") for x in r["limits_by_mass"]],
                  "robust": [rob.get("gamma_lo"), rob.get("gamma_hi")],
                  "M*": mm.get("mass_kg")}
    return out


def run_job(out: str, extra: list[str]) -> tuple[dict, list, float, float]:
    """Run the main job; returns (summary, phase marks, wall, cpu)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    from lmi_codesign.cli import build_parser
    from lmi_codesign.cli.elmo import run_elmo

    args = build_parser().parse_args(["elmo", "--out", out, *extra])
    marks: list[tuple[str, float]] = []
    t0, c0 = time.perf_counter(), _cpu()

    def say(msg: str) -> None:
        marks.append((msg, time.perf_counter() - t0))
        print(f"[{marks[-1][1]:7.1f} s] {msg}", flush=True)

    summary, _ = run_elmo(args, say=say)
    wall = time.perf_counter() - t0
    reap_forkserver()
    return summary, marks, wall, _cpu() - c0


def phase_walls(marks: list, total: float) -> list[tuple[str, float]]:
    """Wall seconds between the first lines of the phases of :data:`PHASES`."""
    starts = []
    for name, prefix in PHASES:
        t = next((t for msg, t in marks if msg.startswith(prefix)), None)
        if t is not None:
            starts.append((name, t))
    starts.append(("end", total))
    return [(starts[i][0], starts[i + 1][1] - starts[i][1]) for i in range(len(starts) - 1)]


def table(summary: dict, marks: list, wall: float, cpu: float, before: dict | None,
          helps: tuple[float, float], label: str) -> str:
    S = summary["strategies"]
    L = [f"# Main job benchmark: {label}", "",
         f"CLI start-up: `lmi-codesign --help` {helps[0]:.2f} s, `lmi-codesign verify --help` "
         f"{helps[1]:.2f} s (wall, best of 3).", "",
         "| stage | CPU [s] | " + " | ".join(S) + " |", "|---" * (len(S) + 2) + "|"]
    summed = 0.0
    for name, key in STAGES:
        vals = [float(r["timing"].get(key) or 0.0) for r in S.values()]
        summed += sum(vals)
        L.append(f"| {name} | {sum(vals):.1f} | " + " | ".join(f"{v:.1f}" for v in vals) + " |")
    L.append(f"| other (model, pools, report, verification) | {cpu - summed:.1f} |"
             + " |" * len(S))
    L += ["", "| phase (wall, this process) | wall [s] |", "|---|---|"]
    L += [f"| {n} | {t:.1f} |" for n, t in phase_walls(marks, wall)]
    L += ["", f"Total: wall {wall:.1f} s, CPU {cpu:.1f} s (CPU/wall {cpu / wall:.2f})."]
    if before:
        L.append(f"Before ({before.get('label', 'stored')}): wall {before['wall_s']:.1f} s, CPU "
                 f"{before['cpu_s']:.1f} s; ratio now/before: wall "
                 f"{wall / before['wall_s']:.2f}, CPU {cpu / before['cpu_s']:.2f}.")
    L += ["", "| strategy | design gamma | limits | robust | M* [kg] |", "|---|---|---|---|---|"]
    for s, r in certified_numbers(summary).items():
        L.append(f"| {s} | {r['design']} | {r['limits']} | {r['robust']} | {r['M*']} |")
    return "\n".join(L) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="bench_main_job_report")
    ap.add_argument("--md", default=None, help="write the table to this Markdown file")
    ap.add_argument("--before", default=None, help="JSON with wall_s and cpu_s (and label)")
    ap.add_argument("extra", nargs="*", help="more options of lmi-codesign elmo (after --)")
    a = ap.parse_args()
    helps = (startup(["--help"]), startup(["verify", "--help"]))
    extra = (["--quick"] if a.quick else []) + list(a.extra)
    summary, marks, wall, cpu = run_job(a.out, extra)
    before = json.loads(Path(a.before).read_text()) if a.before else None
    text = table(summary, marks, wall, cpu, before, helps,
                 "lmi-codesign elmo " + " ".join(extra or ["(defaults)"]))
    print(text)
    if a.md:
        Path(a.md).write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()

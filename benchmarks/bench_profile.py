"""Where the time of a ``tune`` run and of an ELMO strategy search goes.

Two kinds of cases, each profiled by wrapping the package's hot functions (counts, CPU seconds
and wall seconds per call, *exclusive* of the wrapped functions they call):

* ``tune`` on COMPleib problems with the command line's defaults (``lmi-codesign tune --compleib
  NAME``, run in this process through :func:`lmi_codesign.cli.main`);
* one ELMO strategy search on a reduced model: ``strategy_config(s, build_elmo(variant=
  "calibrated"), reduced_hz=HZ).problem()`` then one local run of
  :func:`lmi_codesign.synthesis.nonsmooth.optimizer.minimize` from the structure's initial values with
  ``max_iter`` iterations (the budget of one ELMO search round), and optionally the
  alternation (:func:`lmi_codesign.synthesis.alternate.alternate_solver`) at its default budget.

Categories: norm evaluations (the optimizer's warm-started norm, the reference norm, the LMI
path's norms), peak and gradient bookkeeping, peak Hessians, eigenvalues (stabilization), the
bundle QP, LMI steps split into building, cvxpy compilation, the conic solver itself and the
step's own algebra, Riccati certificates and floating-point checks of LMI iterates, ball
arithmetic proofs of iterates, the full-order bound, certification of the result, and what is
left ("overhead": Python glue, closed-loop assembly, the line searches' bookkeeping). The
start-up cost of a fresh process (importing the package and the synthesis stack) is measured
in a subprocess.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_profile.py [--problems AC15,HE1,...]
        [--elmo III] [--elmo-hz 30] [--elmo-iter 100] [--no-alternate] [--label after]
        [--out benchmarks/results/profile_after.md]

The same script profiles an older checkout of the package (``PYTHONPATH=/path/to/old``):
functions that do not exist there are skipped, so "before" and "after" tables come from one
script. CPU time is ``time.process_time`` (this process, all threads); wall time is noisy on a
shared machine.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import contextlib  # noqa: E402
import functools  # noqa: E402
import importlib  # noqa: E402
import io  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections import defaultdict  # noqa: E402
from pathlib import Path  # noqa: E402

# (module, attribute path, category). A function imported by name into another module is
# listed once per module that calls it; missing targets are skipped.
TARGETS = [
    ("lmi_codesign.synthesis.problem", "hinf_fast", "norm: optimizer (warm-started)"),
    ("lmi_codesign.synthesis.problem", "hinf_norm", "norm: reference"),
    ("lmi_codesign.synthesis.problem", "hinf_value", "norm: optimizer (warm-started)"),
    ("lmi_codesign.synthesis.lmi_path.affine_lft", "hinf_norm", "norm: LMI path"),
    ("lmi_codesign.synthesis.lmi_path.affine_lft", "hinf_fast", "norm: LMI path"),
    ("lmi_codesign.synthesis.problem", "TuningProblem.evaluate", "peaks and gradients"),
    ("lmi_codesign.synthesis.problem", "TuningProblem._other_peaks", "peaks and gradients"),
    ("lmi_codesign.synthesis.problem", "TuningProblem.peak_hessian", "peak Hessians"),
    ("lmi_codesign.synthesis.problem", "TuningProblem.stability", "eigenvalues (stabilization)"),
    ("lmi_codesign.synthesis.nonsmooth.optimizer", "_direction", "bundle QP"),
    ("lmi_codesign.synthesis.nonsmooth._newton", "direction", "bundle QP"),
    ("lmi_codesign.synthesis.lmi_path.convex_concave", "DenseStep.__init__", "LMI: build step"),
    ("lmi_codesign.synthesis.lmi_path.convex_concave", "DenseStep.solve", "LMI: step algebra"),
    ("lmi_codesign.synthesis.lmi_path.lmi_step", "DenseStep.__init__", "LMI: build step"),
    ("lmi_codesign.synthesis.lmi_path.lmi_step", "DenseStep.solve", "LMI: step algebra"),
    ("lmi_codesign.synthesis.lmi_path.lmi_step", "HkmStep.solve", "LMI: step algebra"),
    ("lmi_codesign.synthesis.lmi_path.lmi_step", "step_blocks", "LMI: build step"),
    ("lmi_codesign.synthesis.lmi_path.lmi_step", "solve_small_lmi", "LMI: interior-point solver (HKM)"),
    ("lmi_codesign.synthesis.lmi_path.reduced_step", "ReducedModelStep.solve", "LMI: step algebra"),
    ("lmi_codesign.synthesis.lmi_path._status", "solve_detailed", "LMI: cvxpy compile"),
    ("lmi_codesign.synthesis.bounds.fullorder", "gamma_full", "full-order bound"),
    ("cvxpy.reductions.solvers.conic_solvers.clarabel_conif", "CLARABEL.solve_via_data",
     "LMI: conic solver"),
    ("lmi_codesign.synthesis.lmi_path.convex_concave", "initial_certificates",
     "LMI: Riccati certificates and checks"),
    ("lmi_codesign.synthesis.lmi_path.convex_concave", "riccati_certificate",
     "LMI: Riccati certificates and checks"),
    ("lmi_codesign.synthesis.lmi_path.convex_concave", "verify_iterate",
     "LMI: Riccati certificates and checks"),
    ("lmi_codesign.synthesis.lmi_path.reduced_step", "riccati_certificate",
     "LMI: Riccati certificates and checks"),
    ("lmi_codesign.synthesis.lmi_path.reduced_step", "verify_iterate",
     "LMI: Riccati certificates and checks"),
    ("lmi_codesign.synthesis.alternate", "prove_iterate", "LMI: ball-arithmetic proof of iterates"),
    ("lmi_codesign.synthesis.alternate", "_gamma_full", "full-order bound"),
    ("lmi_codesign.synthesis.methods", "_gamma_full", "full-order bound"),
    ("lmi_codesign.synthesis.methods", "prove_iterate", "LMI: ball-arithmetic proof of iterates"),
    ("lmi_codesign.cli.tune", "_any_controller", "performance limit and bracket [L, U]"),
    ("lmi_codesign.synthesis.result", "_certify_channel", "certification"),
]


class Profiler:
    """Exclusive CPU and wall time per category, with a stack of running wrapped calls."""

    def __init__(self) -> None:
        self.stats: dict[str, list] = defaultdict(lambda: [0, 0.0, 0.0])
        self.stack: list[list[float]] = []
        self.patched: list[tuple] = []

    def wrap(self, label: str, fn):
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            c0, w0 = time.process_time(), time.perf_counter()
            self.stack.append([0.0, 0.0])
            try:
                return fn(*args, **kwargs)
            finally:
                dc, dw = time.process_time() - c0, time.perf_counter() - w0
                child = self.stack.pop()
                s = self.stats[label]
                s[0] += 1
                s[1] += dc - child[0]
                s[2] += dw - child[1]
                if self.stack:
                    self.stack[-1][0] += dc
                    self.stack[-1][1] += dw
        return wrapper

    def install(self) -> list[str]:
        found = []
        for mod_name, attr, label in TARGETS:
            try:
                mod = importlib.import_module(mod_name)
            except ImportError:
                continue
            owner, parts = mod, attr.split(".")
            for p in parts[:-1]:
                owner = getattr(owner, p, None)
                if owner is None:
                    break
            if owner is None or not hasattr(owner, parts[-1]):
                continue
            orig = getattr(owner, parts[-1])
            self.patched.append((owner, parts[-1], orig))
            setattr(owner, parts[-1], self.wrap(label, orig))
            found.append(f"{mod_name}.{attr}")
        return found

    def reset(self) -> None:
        self.stats.clear()


def run_case(prof: Profiler, label: str, fn) -> dict:
    prof.reset()
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn()
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    rows = {k: tuple(v) for k, v in prof.stats.items()}
    return {"case": label, "cpu": cpu, "wall": wall, "rows": rows, "result": out}


def tune_case(name: str):
    from lmi_codesign.cli import main as cli_main

    def run():
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(io.StringIO()):
            code = cli_main(["tune", "--compleib", name, "--json", "-q"])
        import json

        d = json.loads(buf.getvalue().strip().splitlines()[-1])
        return {"exit": code, "gamma": d["gamma"], "gamma_hi": d["gamma_hi"],
                "certified": d["certified"], "status": d.get("status")}
    return run


def elmo_case(strategy: str, hz: float, max_iter: int, alternate: bool):
    def run():
        from lmi_codesign.elmo.strategies import strategy_config
        from lmi_codesign.models.elmo import build_elmo
        from lmi_codesign.synthesis.nonsmooth.optimizer import NonsmoothOptions, minimize

        problem = strategy_config(strategy, build_elmo(variant="calibrated"),
                                  reduced_hz=hz).problem()
        opts = NonsmoothOptions(max_iter=max_iter)
        if alternate:
            from lmi_codesign.synthesis.alternate import alternate_solver

            r = alternate_solver(problem, None, opts, raise_unstable=False)
        else:
            r = minimize(problem, None, opts, raise_unstable=False)
        return {"gamma": float(r.gamma), "status": r.status, "iterations": int(r.iterations),
                "states": problem.plant.n_states}
    return run


def startup_cost() -> tuple[float, float]:
    """CPU and wall seconds of a fresh process importing the tune path."""
    code = ("import lmi_codesign.cli.tune, lmi_codesign.synthesis.problem, "
            "lmi_codesign.synthesis.nonsmooth.multistart, lmi_codesign.synthesis.result; "
            "from lmi_codesign.synthesis import default_method; default_method()")
    import resource

    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, env=dict(os.environ))
    w = time.perf_counter() - w0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), w


def table(case: dict) -> str:
    rows = case["rows"]
    known_cpu = sum(v[1] for v in rows.values())
    known_wall = sum(v[2] for v in rows.values())
    lines = [f"### {case['case']}: {case['cpu']:.2f} s CPU, {case['wall']:.2f} s wall; "
             f"result {case['result']}", "",
             "| category | calls | CPU s | wall s | CPU ms/call | share of CPU |",
             "|---|---|---|---|---|---|"]
    items = sorted(rows.items(), key=lambda kv: -kv[1][1])
    items.append(("overhead (unwrapped)", (0, case["cpu"] - known_cpu, case["wall"] - known_wall)))
    for k, (n, c, w) in items:
        per = f"{1e3 * c / n:.3f}" if n else "-"
        share = c / case["cpu"] if case["cpu"] > 0 else 0.0
        lines.append(f"| {k} | {n} | {c:.2f} | {w:.2f} | {per} | {100 * share:.1f} % |")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", default="AC15,HE1,REA1,AC9,HE4")
    ap.add_argument("--elmo", default="III", help="ELMO strategy ('' to skip)")
    ap.add_argument("--elmo-hz", type=float, default=30.0)
    ap.add_argument("--elmo-iter", type=int, default=100)
    ap.add_argument("--no-alternate", action="store_true",
                    help="skip the ELMO alternation case (always skipped where the package "
                         "has no alternate_solver)")
    ap.add_argument("--label", default="")
    ap.add_argument("--out", type=Path, default=None, help="write the tables (Markdown)")
    a = ap.parse_args(argv)
    import lmi_codesign

    prof = Profiler()
    found = prof.install()
    head = [f"# Profile {a.label}".rstrip(), "",
            f"package: {Path(lmi_codesign.__file__).parent}; Python {sys.version.split()[0]}; "
            f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}; "
            f"{len(found)} functions wrapped", ""]
    cpu, wall = startup_cost()
    head += [f"start-up (fresh process importing the tune path): {cpu:.2f} s CPU, "
             f"{wall:.2f} s wall", ""]
    print("\n".join(head), flush=True)
    parts = list(head)
    cases = []
    for name in [p for p in a.problems.split(",") if p]:
        cases.append((f"tune --compleib {name} (CLI defaults)", tune_case(name)))
    if a.elmo:
        cases.append((f"ELMO strategy {a.elmo}, reduced_hz={a.elmo_hz:g}: nonsmooth minimize, "
                      f"max_iter={a.elmo_iter}",
                      elmo_case(a.elmo, a.elmo_hz, a.elmo_iter, False)))
        try:
            from lmi_codesign.synthesis.alternate import alternate_solver  # noqa: F401
            have_alt = True
        except ImportError:
            have_alt = False
        if have_alt and not a.no_alternate:
            cases.append((f"ELMO strategy {a.elmo}, reduced_hz={a.elmo_hz:g}: alternation "
                          f"(alternate_solver), nonsmooth max_iter={a.elmo_iter}",
                          elmo_case(a.elmo, a.elmo_hz, a.elmo_iter, True)))
    totals = []
    for label, fn in cases:
        c = run_case(prof, label, fn)
        text = table(c)
        print(text + "\n", flush=True)
        parts += [text, ""]
        totals.append((label, c["cpu"], c["wall"]))
    parts += ["### totals", "", "| case | CPU s | wall s |", "|---|---|---|"]
    parts += [f"| {lab} | {c:.2f} | {w:.2f} |" for lab, c, w in totals]
    print("\n".join(parts[-len(totals) - 4:]))
    if a.out:
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text("\n".join(parts) + "\n")


if __name__ == "__main__":
    main()

"""ELMO strategy problems: the nonsmooth optimizer alone against the alternation, same budget.

For strategies I and III on the calibrated ELMO model, search models truncated at 30 and 100 Hz
(``strategy_config(s, build_elmo(variant="calibrated"), options, reduced_hz=HZ).problem()``),
with the payload mass tuned or held at its nominal value, from the structure's initial values:

* ``alternation``: :func:`lmi_codesign.synthesis.alternate.alternate_solver` (the drop-in for
  :func:`~lmi_codesign.synthesis.nonsmooth.optimizer.minimize` that ``elmo/search.py`` can take as its
  ``solver``) with nonsmooth phases of ``--max-iter`` iterations, LMI phases of at most
  ``--lmi-steps`` steps (stopped after 3 that do not beat the point handed over), ``--rounds``
  rounds;
* ``nonsmooth``: :func:`~lmi_codesign.synthesis.nonsmooth.optimizer.minimize` with an iteration budget
  equal to the alternation's total count (nonsmooth iterations plus LMI steps), so both use the
  same work budget in counts; their CPU seconds are printed beside.

Per row: gamma of each, the gamma after each phase of the alternation (which phase improved
what), LMI steps and CPU seconds per LMI step, and the parameters the LMI phase holds (those
meeting a plant feedthrough ``D22``: the payload mass, and the piezo PD gains whose charge
measurement has the patch capacitance as feedthrough). All counts, no wall-clock budget.

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_elmo_alternate.py [--strategies I,III]
        [--hz 30,100] [--max-iter 150] [--lmi-steps 20] [--rounds 3]
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402

from lmi_codesign.elmo.strategies import ElmoDesignOptions, strategy_config  # noqa: E402
from lmi_codesign.errors import StructureError  # noqa: E402
from lmi_codesign.models.elmo import build_elmo  # noqa: E402
from lmi_codesign.synthesis.alternate import alternate, lmi_problem, solver_options  # noqa: E402
from lmi_codesign.synthesis.nonsmooth.optimizer import NonsmoothOptions, minimize  # noqa: E402


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strategies", default="I,III")
    ap.add_argument("--hz", default="30,100")
    ap.add_argument("--mass", default="tuned,fixed")
    ap.add_argument("--max-iter", type=int, default=150)
    ap.add_argument("--lmi-steps", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args(argv)
    model = build_elmo(variant="calibrated")
    print("| strategy | search model | mass | states | nonsmooth gamma | CPU s | alternation "
          "gamma | CPU s | gamma after each phase | LMI steps | CPU s / LMI step | held in "
          "the LMI phase | status |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for s in a.strategies.split(","):
        for hz in (float(h) for h in a.hz.split(",")):
            for mass in a.mass.split(","):
                opts = ElmoDesignOptions() if mass == "tuned" else replace(
                    ElmoDesignOptions(), tune_mass=False)
                prob = strategy_config(s, model, opts, reduced_hz=hz).problem()
                try:
                    _, fixed = lmi_problem(prob, prob.structure.initial())
                    held = ", ".join(prob.parameter_names[i] for i in fixed) or "none"
                except StructureError as exc:
                    held = f"not affine: {exc}"
                c0 = time.process_time()
                # what alternate_solver runs, called directly for its hand-over records
                alt = alternate(prob, None, solver_options(
                    NonsmoothOptions(max_iter=a.max_iter), lmi_steps=a.lmi_steps,
                    max_rounds=a.rounds))
                c_alt = time.process_time() - c0
                lmi = [h for h in alt.handovers if h.phase == "lmi"]
                steps = sum(h.iterations for h in lmi)
                lmi_cpu = sum(h.cpu_s for h in lmi)
                count = alt.phase_iterations["nonsmooth"] + alt.phase_iterations["lmi"]
                c0 = time.process_time()
                ns = minimize(prob, None, NonsmoothOptions(max_iter=max(1, count)),
                              raise_unstable=False)
                c_ns = time.process_time() - c0
                per = f"{lmi_cpu / steps:.2f}" if steps else "-"
                hist = "; ".join(f"{h.phase} {h.gamma_in:.5g}->{h.gamma_out:.5g}"
                                 for h in alt.handovers)
                print(f"| {s} | {hz:g} Hz | {mass} | {prob.plant.n_states} | {ns.gamma:.6g} | "
                      f"{c_ns:.1f} | {alt.gamma:.6g} | {c_alt:.1f} | {hist} | {steps} | {per} | "
                      f"{held} | {alt.status} |", flush=True)


if __name__ == "__main__":
    main()

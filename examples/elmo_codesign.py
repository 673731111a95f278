"""ELMO co-design through the API: tune controller and payload mass together, certify, simulate.

Run: ``python examples/elmo_codesign.py [--strategy I] [--quick]`` (seconds with ``--quick``,
about a minute per strategy without).

1. Builds the ELMO model (:func:`lmi_codesign.models.build_elmo`; calibrated EI, N = 3
   segments, payload mass an LFR parameter over [60, 70] kg).
2. :func:`lmi_codesign.elmo.codesign.design_strategy` tunes the strategy's structured
   controller together with the payload mass (the augmented controller ``diag(C(s), delta I)``)
   on a modal truncation, then re-evaluates, polishes and certifies every requirement channel
   on the full model.
3. Prints the certified interval of gamma_perf per channel, the co-designed mass, the paper's
   Table 2 value beside it, and the tip thermal-torque scenario
   (:func:`lmi_codesign.elmo.simulation.simulate`) against the 17 mm / 0.08 deg budgets.

The paper's values are not targets: ELMO.md of the project references explains why its
gamma_perf for strategy I cannot be reached with the published data.
"""

from __future__ import annotations

import argparse

from lmi_codesign.elmo.codesign import CodesignOptions, design_strategy
from lmi_codesign.elmo.simulation import ScenarioOptions, simulate
from lmi_codesign.models import build_elmo

#: Perez et al. (2016), Table 2: (gamma_perf, max payload mass in kg).
PAPER = {"I": (1.3797, 60.82), "II": (2.4231, 60.0), "III": (1.0088, 63.94),
         "IV": (1.1726, 69.34)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strategy", default="I", choices=sorted(PAPER))
    ap.add_argument("--quick", action="store_true", help="one random start, short budgets")
    args = ap.parse_args()

    model = build_elmo(variant="calibrated")
    print(f"ELMO model: {model.system.n_states} states, inputs {len(model.system.inputs)}, "
          f"outputs {len(model.system.outputs)}, parameter {model.parameter.name} "
          f"{model.parameter.low:g}..{model.parameter.high:g} {model.parameter.unit}")
    if args.quick:
        co = CodesignOptions(starts=1, seed=0, time_limit=8.0, max_iter=30, polish_iter=3,
                             polish_time=5.0, pareto_masses=0, certify_rtol=1e-4)
    else:
        co = CodesignOptions(starts=2, seed=0, time_limit=60.0, pareto_masses=0)
    design = design_strategy(args.strategy, model, codesign=co,
                             progress=lambda line: print("  " + line))
    print(f"\nstrategy {design.strategy}: gamma_perf in [{design.gamma_lo:.6g}, "
          f"{design.gamma_hi:.6g}] (certified: {design.certified}), payload mass "
          f"{design.payload_mass:.2f} kg")
    for ch in design.channels:
        iv = (f"[{ch.gamma_lo:.6g}, {ch.gamma_hi:.6g}]" if ch.certified else ch.reason)
        print(f"  channel {ch.name:<12} {iv}")
    g_paper, m_paper = PAPER[design.strategy]
    print(f"  paper (Table 2): gamma_perf {g_paper}, max payload mass {m_paper} kg")
    print("tuned values:", {k: float(f"{v:.5g}") for k, v in design.values.items()})

    sim = simulate(design, ScenarioOptions(magnitude=0.5))
    print(f"tip torque 0.5 N m: max misalignment {sim.max_misalignment_mm:.3g} mm "
          f"(budget 17 mm: {'met' if sim.misalignment_ok else 'exceeded'}), static "
          f"{sim.static_misalignment_mm:.3g} mm; max pointing error {sim.max_pointing_deg:.3g}"
          f" deg (budget 0.08 deg: {'met' if sim.pointing_ok else 'exceeded'})")
    assert design.certified, "the design was not certified on the full model"


if __name__ == "__main__":
    main()

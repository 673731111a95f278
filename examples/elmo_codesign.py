"""ELMO co-design from Python: strategy I then II (warm-started from I), certified, simulated.

Run: ``python examples/elmo_codesign.py`` (about a minute; the full report with all four
strategies is ``lmi-codesign elmo``). Uses a reduced model (2 FE modes per segment) to be quick.
"""

from threadpoolctl import threadpool_limits

from lmi_codesign.elmo.codesign import CodesignOptions, design_strategy
from lmi_codesign.elmo.simulation import ScenarioOptions, simulate
from lmi_codesign.models import build_elmo


def main() -> None:
    threadpool_limits(1)   # small dense matrices: one BLAS thread is much faster
    model = build_elmo(variant="calibrated", modes=2)
    co = CodesignOptions(starts=1, max_iter=40, rounds=2, polish_iter=5, pareto_masses=0,
                         reduced_hz=(30.0,))
    d1 = design_strategy("I", model, codesign=co, progress=print)
    d2 = design_strategy("II", model, codesign=co, warm=d1, progress=print)
    for d in (d1, d2):
        sim = simulate(d, ScenarioOptions(magnitude=0.5))
        print(f"strategy {d.strategy}: gamma_perf in [{d.gamma_lo:.6g}, {d.gamma_hi:.6g}] "
              f"(certified {d.certified}), Mt = {d.payload_mass:.2f} kg, "
              f"max misalignment {sim.max_misalignment_mm:.2f} mm, "
              f"pointing {sim.max_pointing_deg:.4f} deg")
        print("  tuned gains:", {k: round(v, 5) for k, v in d.values.items()})


if __name__ == "__main__":
    main()

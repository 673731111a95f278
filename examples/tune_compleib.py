"""Tune structured controllers on a COMPleib problem and compare with published values.

Run: ``python examples/tune_compleib.py [--problem AC15] [--quick]`` (seconds to a minute).

1. Static output feedback ``u = K y`` (the structure of the published HIFOO/hinfstruct
   baselines), tuned by seeded multistart of the nonsmooth optimizer, certified.
2. A first-order controller (``StateSpaceBlock`` with one state), certified.
3. The full-order optimum ``gamma_full`` (Gahinet-Apkarian LMIs), a lower bound for every
   controller, and the gaps ``gamma_hi / gamma_full - 1``.

For AC15 the published static values are HIFOO 15.2919 and hinfstruct 15.2
(:data:`lmi_codesign.compleib.PUBLISHED_SOF`).
"""

from __future__ import annotations

import argparse

from lmi_codesign import compleib
from lmi_codesign.synthesis.nonsmooth.multistart import TuneOptions, tune
from lmi_codesign.synthesis.problem import TuningProblem
from lmi_codesign.tunable import ControllerStructure, StateSpaceBlock, StaticGain


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="AC15", help="a shipped COMPleib problem")
    ap.add_argument("--starts", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="2 starts, static controller only")
    args = ap.parse_args()
    starts = 2 if args.quick else args.starts

    plant = compleib.load(args.problem)
    print(f"{plant.name}: {plant.n_states} states, nw = {len(plant.w)}, nu = {len(plant.u)}, "
          f"nz = {len(plant.z)}, ny = {len(plant.y)}")
    structures = {"static": ControllerStructure([StaticGain("K", plant.y, plant.u)])}
    if not args.quick:
        structures["order 1"] = ControllerStructure(
            [StateSpaceBlock("K", plant.y, plant.u, order=1)])
    results = {}
    for label, structure in structures.items():
        problem = TuningProblem(plant, structure)
        results[label] = tune(problem, TuneOptions(starts=starts, seed=1, time_limit=60.0))
        r = results[label]
        print(f"{label:>8}: gamma in [{r.gamma_lo:.8g}, {r.gamma_hi:.8g}] (certified: "
              f"{r.certified}), {problem.n_parameters} parameters, {r.time_s:.1f} s")

    published = compleib.PUBLISHED_SOF.get(plant.name)
    if published:
        print("published static output feedback: "
              + ", ".join(f"{tool} {g}" for tool, g in published.items()))
    try:
        from lmi_codesign.synthesis.bounds.fullorder import gamma_full
    except ImportError as exc:   # cvxpy missing
        print(f"full-order bound unavailable ({exc})")
        return
    full = gamma_full(plant)
    if full.value is None:
        print(f"full-order bound not trustworthy here ({full.reason})")
        return
    print(f"full-order optimum gamma_full = {full.value:.8g} (a lower bound for any controller)")
    for label, r in results.items():
        if r.certified:
            print(f"{label:>8}: gap gamma_hi / gamma_full - 1 = {full.gap(r.gamma_hi):.3%}")
            assert r.gamma_lo >= full.value * (1 - 1e-6), "a controller beat the lower bound"


if __name__ == "__main__":
    main()

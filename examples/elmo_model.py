"""ELMO model tour: build, summarize, pick channels, export, and (optionally) plot.

Run: ``python examples/elmo_model.py [--plot out.png] [--export elmo.json]``.

1. Builds the default model (N = 3, calibrated EI, 60 kg) and prints its summary.
2. Prints the figures of N = 1..5 for both variants (first flexible frequencies, inertia at G,
   state count, hub-channel anti-resonance).
3. Builds the plants of the paper's strategies I-IV and shows their channels.
4. Optionally exports the strategy-III plant and plots the hub channel and a piezo channel.
"""

from __future__ import annotations

import argparse

import numpy as np

from lmi_codesign.io import write_plant
from lmi_codesign.models import build_elmo, summarize


def figures_table() -> str:
    rows = [f"{'variant':<11}{'N':>2} {'states':>6} {'EI x':>7} {'f1 Hz':>8} {'f2 Hz':>8} "
            f"{'f1 clamped':>10} {'anti Hz':>8} {'I_G kg m2':>10} {'mass kg':>8}"]
    for variant in ("tabulated", "calibrated"):
        for n in range(1, 6):
            s = summarize(build_elmo(segments=n, variant=variant))
            f = s.flexible_frequencies_hz
            rows.append(f"{variant:<11}{n:>2} {s.n_states:>6} {s.ei_factor:7.4f} {f[0]:8.4f} "
                        f"{f[1]:8.4f} {s.clamped_hub_first_frequency_hz:10.4f} "
                        f"{s.hub_antiresonances_hz[0]:8.4f} {s.inertia_G:10.1f} "
                        f"{s.total_mass:8.2f}")
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plot", metavar="FILE.png", default=None)
    ap.add_argument("--export", metavar="FILE", default=None)
    args = ap.parse_args()

    model = build_elmo()
    print(summarize(model).format())
    print("\nFigures for N = 1..5 (payload 60 kg, patches modelled, 4 modes + static "
          "augmentation per segment):")
    print(figures_table())

    print("\nStrategy plants (payload-mass channels open):")
    for name in ("I", "II", "III", "IV"):
        p = model.strategy_plant(name)
        print(f"  {name:>3}: {p.n_states} states, w = {list(p.w)}, u = {list(p.u)}, "
              f"z = {list(p.z)}, y = {list(p.y)}, w_delta = {list(p.w_delta)}")

    # a custom channel choice: tip torque -> misalignment and hub angle, hub torque control
    custom = model.plant(w=["T_tip"], u=["T_hub"], z=["y_tip"], y=["theta", "theta_dot"],
                         lfr=False, payload_mass=65.0)
    print(f"\nCustom plant at 65 kg: D22 = {custom.D22.ravel()}, "
          f"open-loop poles at 0: {int(np.sum(np.abs(custom.system.poles()) < 1e-9))}")

    if args.export:
        write_plant(model.strategy_plant("III"), args.export)
        print(f"strategy-III plant written to {args.export}")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        acc = model.acceleration_system()
        w = 2 * np.pi * np.logspace(-2, 1.5, 800)
        fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        for variant, m in (("calibrated", model), ("tabulated", build_elmo(variant="tabulated"))):
            g = m.acceleration_system().subsystem(["T_hub"], ["theta_ddot"]).freqresp(w)[:, 0, 0]
            ax[0].loglog(w / (2 * np.pi), np.abs(g), label=variant)
        q = acc.subsystem(["v1"], ["gc1"]).freqresp(w)[:, 0, 0]
        ax[1].loglog(w / (2 * np.pi), np.abs(q))
        ax[0].set_ylabel("|theta_ddot / T_hub| [1/(kg m^2)]")
        ax[1].set_ylabel("|gc1 / v1| [F]")
        ax[1].set_xlabel("frequency [Hz]")
        ax[0].legend()
        for a in ax:
            a.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print(f"plot written to {args.plot}")


if __name__ == "__main__":
    main()

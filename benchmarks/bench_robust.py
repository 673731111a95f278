"""Benchmark: robust payload-mass certificates of an ELMO design (verified covering).

For one design (strategy I, co-designed at 60 kg with a short search), certify the
performance channels for every mass of growing intervals and print, per interval, the number
of pieces per channel, the certified ``[gamma_lo, gamma_hi]`` of the worst channel's supremum,
the issue time, the verification time and the ratio issue / verify, all measured in this run.

Usage::

    python benchmarks/bench_robust.py [--variant calibrated] [--modes 4] [--full]

``--full`` adds the whole range [60, 70] kg (about 15 minutes on a loaded 2-core machine).
"""

from __future__ import annotations

import argparse
import time

from threadpoolctl import threadpool_limits


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variant", default="calibrated", choices=["calibrated", "tabulated"])
    ap.add_argument("--modes", type=int, default=4)
    ap.add_argument("--full", action="store_true")
    args = ap.parse_args()
    threadpool_limits(1)

    from lmi_codesign.certify.robust import RobustOptions
    from lmi_codesign.certify.verify_robust import verify_robust_document
    from lmi_codesign.elmo.codesign import CodesignOptions, design_strategy
    from lmi_codesign.elmo.robust import robust_mass_certificate
    from lmi_codesign.models import build_elmo

    model = build_elmo(variant=args.variant, modes=args.modes)
    co = CodesignOptions(starts=0, time_limit=15.0, max_iter=40, polish_iter=3, polish_time=5.0,
                         pareto_masses=0)
    t = time.perf_counter()
    d = design_strategy("I", model, codesign=co)
    print(f"design: strategy I, {args.variant}, {model.system.n_states} states, "
          f"Mt = {d.payload_mass:.2f} kg, gamma_perf in [{d.gamma_lo}, {d.gamma_hi}] "
          f"({time.perf_counter() - t:.1f} s)")
    widths = [0.25, 1.0] + ([10.0] if args.full else [])
    print(f"{'interval [kg]':>16} {'pieces hub/tip/rolloff':>24} {'gamma_lo':>10} "
          f"{'gamma_hi':>10} {'issue [s]':>10} {'verify [s]':>10} {'ratio':>7}")
    for w in widths:
        rng = (60.0, 60.0 + w)
        t = time.perf_counter()
        rc = robust_mass_certificate(d, rng, options=RobustOptions(time_limit=3600.0))
        t_issue = time.perf_counter() - t
        pieces = "/".join(str(len(c.pieces)) for c in rc.channels)
        if rc.certified:
            t = time.perf_counter()
            rep = verify_robust_document(rc.to_dict())
            t_ver = time.perf_counter() - t
            ok = "" if rep.verified else "  REJECTED: " + rep.reason
        else:
            t_ver, ok = float("nan"), "  not certified"
        print(f"{f'[{rng[0]:g}, {rng[1]:g}]':>16} {pieces:>24} {rc.gamma_lo:10.5f} "
              f"{(rc.gamma_hi or float('nan')):10.5f} {t_issue:10.1f} {t_ver:10.2f} "
              f"{t_issue / t_ver:7.1f}{ok}")


if __name__ == "__main__":
    main()

"""Certification with and without the modal route on the stiff ELMO strategy IV loops.

Usage: ``python benchmarks/bench_certify_modal.py [--rtol 1e-5]``. Prints, for every loop of
``tests/data/elmo_iv_loops.json``, the certified interval, its tightness, the method and the CPU
time with ``CertifyOptions(modal_route=False)`` (the balanced-realization route alone, as before
issue 6) and with the default options, measured in one run (BLAS limited to one thread).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from lmi_codesign.certify import CertifyOptions, certify_system
from lmi_codesign.systems import System

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "elmo_iv_loops.json"


def load_loops() -> list[System]:
    out = []
    for r in json.loads(DATA.read_text())["loops"]:
        A = np.array([[float.fromhex(x) for x in row] for row in r["A"]])
        n = A.shape[0]
        B = np.array([[float.fromhex(x) for x in row] for row in r["B"]]).reshape(n, -1)
        C = np.array([[float.fromhex(x) for x in row] for row in r["C"]]).reshape(-1, n)
        D = np.array([[float.fromhex(x) for x in row] for row in r["D"]]).reshape(
            C.shape[0], B.shape[1])
        out.append(System(A, B, C, D, inputs=r["inputs"], outputs=r["outputs"], name=r["name"]))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rtol", type=float, default=1e-5)
    ap.add_argument("--time-limit", type=float, default=60.0)
    args = ap.parse_args()
    print(f"{'loop':10} {'n':>3} {'route':8} {'certified':>9} {'gamma_lo':>18} {'gamma_hi':>18} "
          f"{'tightness':>10} {'method':>14} {'cpu s':>7}")
    for cl in load_loops():
        for label, modal in (("balanced", False), ("default", True)):
            opts = CertifyOptions(target_rtol=args.rtol, time_limit=args.time_limit,
                                  modal_route=modal)
            c0 = time.process_time()
            b = certify_system(cl, options=opts)
            cpu = time.process_time() - c0
            hi = f"{b.gamma_hi:.12g}" if b.gamma_hi is not None else "-"
            tight = f"{b.tightness:.2e}" if b.tightness is not None else "-"
            print(f"{cl.name:10} {cl.n_states:3d} {label:8} {str(b.certified):>9} "
                  f"{b.gamma_lo:18.12g} {hi:>18} {tight:>10} {b.method:>14} {cpu:7.2f}")


if __name__ == "__main__":
    with threadpool_limits(1):
        main()

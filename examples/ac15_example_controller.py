"""Compute the example controller shipped for ``lmi-codesign certify --example``.

A static output-feedback gain ``u = K y`` for COMPleib AC15 (Leibfritz 2004), found the way
HIFOO starts (Burke, Henrion, Lewis, Overton, IFAC ROCOND 2006): BFGS on the closed-loop
H-infinity norm with its gradient ``d sigma_max / dK = Re((u^H T_zu(jw*))^T (T_yw(jw*) v)^T)``
at the peak frequency, from seeded random stabilizing starts near ``K = 0`` (AC15 is open-loop
stable), keeping the best local minimum. This is only a way to get a good stabilizing example;
it is not the project's synthesis method. The value reached is stored in the file's provenance
next to the published HIFOO value (15.2919). Run from the repository root (about a minute):

    python examples/ac15_example_controller.py  # writes lmi_codesign/data/ac15_example_controller.json

Options: ``--output FILE`` writes elsewhere (the tests do, so that the shipped file is never
overwritten), ``--quick`` runs 4 starts instead of 24.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from lmi_codesign import compleib
from lmi_codesign.norms import hinf_norm
from lmi_codesign.systems import System

SEED = 1
STARTS = 24
OUT = Path(__file__).resolve().parents[1] / "lmi_codesign" / "data" / "ac15_example_controller.json"


def norm_and_gradient(plant, k: np.ndarray) -> tuple[float, np.ndarray]:
    """Closed-loop norm (floating point) and its gradient with respect to the gain entries."""
    A, B1, B2, C1, C2 = plant.A, plant.B1, plant.B2, plant.C1, plant.C2
    D11, D12, D21 = plant.D11, plant.D12, plant.D21
    K = k.reshape(B2.shape[1], C2.shape[0])
    Acl, Bcl = A + B2 @ K @ C2, B1 + B2 @ K @ D21
    Ccl, Dcl = C1 + D12 @ K @ C2, D11 + D12 @ K @ D21
    h = hinf_norm(System(Acl, Bcl, Ccl, Dcl), rtol=1e-10)
    if not np.isfinite(h.value) or not np.isfinite(h.peak_frequency):
        return 1e6, np.zeros_like(k)
    R = np.linalg.inv(1j * h.peak_frequency * np.eye(A.shape[0]) - Acl)
    a = h.u.conj() @ (Ccl @ R @ B2 + D12)
    b = (C2 @ R @ Bcl + D21) @ h.v
    return float(h.value), np.real(np.outer(a, b)).ravel()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", default=str(OUT), help=f"output file (default {OUT})")
    ap.add_argument("--quick", action="store_true", help="4 starts instead of 24")
    args = ap.parse_args()
    starts = 4 if args.quick else STARTS
    out = Path(args.output)
    plant = compleib.load("AC15")
    nk = len(plant.u) * len(plant.y)
    rng = np.random.default_rng(SEED)
    t0 = time.perf_counter()
    best = None
    for s in range(starts):
        x0 = np.zeros(nk) if s == 0 else rng.normal(scale=0.05 * (1 + s % 4), size=nk)
        if norm_and_gradient(plant, x0)[0] >= 1e6:
            continue
        res = minimize(lambda k: norm_and_gradient(plant, k), x0, jac=True, method="BFGS",
                       options={"maxiter": 500, "gtol": 1e-10})
        if best is None or res.fun < best.fun:
            best = res
    d = best.x.reshape(len(plant.u), len(plant.y))
    value = norm_and_gradient(plant, best.x)[0]
    data = {
        "format": "lmi_codesign.controller/1",
        "name": "K_AC15_sof",
        "a": [], "b": [], "c": [], "d": d.tolist(),
        "inputs": list(plant.y), "outputs": list(plant.u),
        "provenance": {
            "plant": "COMPleib AC15 (Leibfritz 2004), lmi_codesign/data/compleib_dev.json",
            "method": "static output feedback u = K y; BFGS on the floating-point closed-loop "
                      "H-infinity norm with its peak-frequency gradient, seeded random starts",
            "script": "examples/ac15_example_controller.py",
            "seed": SEED, "starts": starts,
            "closed_loop_hinf_estimate": value,
            "published_reference": "HIFOO static output feedback 15.2919 (hinfstruct 15.2)",
            "time_s": round(time.perf_counter() - t0, 1),
        },
    }
    out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"closed-loop norm estimate {value:.6f} (HIFOO 15.2919); wrote {out}")


if __name__ == "__main__":
    main()

"""The Riccati full-order lower bound against independent controllers on random plants.

A false lower bound is the worst bug a certifier can have, so the Riccati proof kind
(:mod:`lmi_codesign.certify.fullorder.riccati_exact`) is cross-checked here on seeded random
plants against controllers that exist:

* regular plants (``D12`` of full column rank, ``D21`` of full row rank; ``D11`` and ``D22``
  nonzero in turn): the proven ``L`` must not exceed the closed-loop norm
  (:func:`lmi_codesign.norms.hinf_norm`) of python-control's ``hinfsyn`` controller (slycot,
  an independent implementation), nor the certified norm ``U`` of our central controller;
* singular plants with ``D11 = 0`` (``D21 = 0``: noise-free measurements), where ``L`` is the
  full-information bound: it must not exceed ``U`` (our certified full-order controller).

Columns: seed, kind, n, the float Riccati optimum, ``L`` and its kind, ``U``, the ``hinfsyn``
norm, and whether each check holds; the summary counts violations (must be 0).

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_riccati_random.py --count 60
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402

import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_bracket import _hinfsyn_norm  # noqa: E402
from lmi_codesign.certify.fullorder.bracket import certified_bracket  # noqa: E402
from lmi_codesign.plants import Plant  # noqa: E402


def random_plant(seed: int, kind: str) -> Plant:
    """A seeded random plant: ``kind`` one of ``regular``, ``regular-d11``, ``regular-d22``,
    ``singular`` (``D21 = 0``, ``D11 = 0``)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 9))
    nw, nz, nu, ny = (int(rng.integers(1, 4)) for _ in range(4))
    nz, nw = nz + nu, nw + ny            # room for full-rank D12, D21
    A = rng.standard_normal((n, n)) + float(rng.uniform(-2.0, 0.5)) * np.eye(n)
    B1, B2 = rng.standard_normal((n, nw)), rng.standard_normal((n, nu))
    C1, C2 = rng.standard_normal((nz, n)), rng.standard_normal((ny, n))
    D12, D21 = rng.standard_normal((nz, nu)), rng.standard_normal((ny, nw))
    D11 = 0.3 * rng.standard_normal((nz, nw)) if kind == "regular-d11" else np.zeros((nz, nw))
    D22 = 0.5 * rng.standard_normal((ny, nu)) if kind == "regular-d22" else None
    if kind == "singular":
        D21 = np.zeros((ny, nw))
    return Plant.from_matrices(A, B1, B2, C1, C2, D11, D12, D21, D22,
                               name=f"random {kind} seed {seed}")


def hinfsyn_norm(plant: Plant) -> float | None:
    """Closed-loop norm of python-control's ``hinfsyn`` controller (None if it fails), from
    ``bench_bracket``'s CPU-limited child process."""
    return _hinfsyn_norm(plant)[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=40, help="plants per kind")
    ap.add_argument("--first-seed", type=int, default=1)
    args = ap.parse_args()
    kinds = ("regular", "regular-d11", "regular-d22", "singular")
    print("| seed | kind | n | L | L kind | U | hinfsyn norm | L<=U | L<=hinfsyn | CPU (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    bad, proven, total, cpu = 0, 0, 0, 0.0
    for kind in kinds:
        for seed in range(args.first_seed, args.first_seed + args.count):
            p = random_plant(seed, kind)
            c0 = time.process_time()
            b = certified_bracket(p)
            dt = time.process_time() - c0
            cpu += dt
            hs = hinfsyn_norm(p) if kind != "singular" else None
            ok_u = None if b.L is None or b.U is None else b.L <= b.U
            ok_h = None if b.L is None or hs is None else b.L <= hs
            total += 1
            proven += b.L is not None and b.lower.mode == "riccati"
            bad += (ok_u is False) + (ok_h is False)
            kd = b.lower.riccati.kind if b.lower.mode == "riccati" else (b.lower.mode or "-")
            f = (lambda v: "-" if v is None else f"{v:.7g}")
            print(f"| {seed} | {kind} | {p.n_states} | {f(b.L)} | {kd} | {f(b.U)} | {f(hs)} | "
                  f"{ok_u} | {ok_h} | {dt:.2f} |", flush=True)
    print(f"\n{total} plants; Riccati L proven on {proven}; violations (must be 0): {bad}; "
          f"bracket CPU {cpu:.1f} s")


if __name__ == "__main__":
    main()

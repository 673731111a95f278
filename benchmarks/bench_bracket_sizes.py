"""CPU time of the certified full-order bracket against the plant's state count.

Random regular plants (``D12``, ``D21`` of full rank; ``A`` a random matrix shifted to be
stable; two disturbances, two outputs, one control, one measurement; seed fixed per size) of
10, 20 and 30 states, and the largest shipped COMPleib problems. The times justify
:data:`lmi_codesign.sizes.MAX_BRACKET_STATES`. Run with ``OPENBLAS_NUM_THREADS=1``::

    python benchmarks/bench_bracket_sizes.py [10 20 30]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from lmi_codesign import compleib
from lmi_codesign.certify.fullorder.bracket import certified_bracket
from lmi_codesign.plants import Plant


def random_plant(n: int, seed: int = 0) -> Plant:
    """A regular random plant of ``n`` states (module docstring)."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    A -= (max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    B1, B2 = rng.standard_normal((n, 2)), rng.standard_normal((n, 1))
    C1 = np.vstack([rng.standard_normal((1, n)), np.zeros((1, n))])
    C2 = rng.standard_normal((1, n))
    return Plant.from_matrices(A, B1, B2, C1, C2, np.zeros((2, 2)), np.array([[0.0], [1.0]]),
                               np.array([[0.0, 1.0]]), None, name=f"random{n}")


def main(argv: list[str]) -> None:
    sizes = [int(a) for a in argv] or [10, 20, 30]
    plants = [(f"random n={n}", random_plant(n, seed=n)) for n in sizes]
    plants += [(name, compleib.load(name)) for name in ("AC9", "REA3", "AGS")]
    for label, p in plants:
        t0 = time.process_time()
        b = certified_bracket(p)
        dt = time.process_time() - t0
        sys.stdout.write(f"{label}: {p.system.A.shape[0]} states, L = {b.L}, U = {b.U}, "
                         f"CPU {dt:.1f} s (lower {b.time_lower_s:.1f} s, upper "
                         f"{b.time_upper_s:.1f} s)\n")
        sys.stdout.flush()


if __name__ == "__main__":
    main(sys.argv[1:])

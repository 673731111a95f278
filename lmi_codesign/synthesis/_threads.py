"""One BLAS thread inside the optimizers' loops.

The optimizers work on many small dense matrices (a few to a few hundred rows). There a
multi-threaded BLAS only adds synchronization, and it changes the rounding of the results: on
a shared 2-core machine one nonsmooth start (150 iterations, ``benchmarks/bench_profile.py``
conditions) took 1.6 s CPU on HE4 with one OpenBLAS thread and 9.1 s with two, 1.1 s against
7.6 s on REA1, and on AC9 the two runs ended at different points (gamma 1.036817 with one
thread, 1.037107 with two) because the last bits of the products differ. Running the
optimizer's entry points under a one-thread BLAS limit (threadpoolctl) makes their results
independent of the caller's thread settings and faster. The limit is restored on exit.
"""

from __future__ import annotations

import functools
from typing import Callable, TypeVar

__all__ = ["one_blas_thread"]

F = TypeVar("F", bound=Callable)

_controller = None


def _limit():
    global _controller
    if _controller is None:
        from threadpoolctl import ThreadpoolController

        _controller = ThreadpoolController()
    return _controller.limit(limits=1, user_api="blas")


def one_blas_thread(fn: F) -> F:
    """Run ``fn`` with BLAS limited to one thread (see the module docstring)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with _limit():
            return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]

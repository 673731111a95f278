"""Test-session settings.

BLAS threading: on this project's 2-core CI machines, multi-threaded OpenBLAS made small dense
eigenvalue problems ~100x slower when another process is busy (measured by the models work), so
the test session limits BLAS to one thread. This is a test-run setting only; the library never
changes thread settings.
"""

from __future__ import annotations

try:
    from threadpoolctl import threadpool_limits
except ImportError:  # pragma: no cover - threadpoolctl is in the test extras
    threadpool_limits = None

_LIMIT = None


def pytest_configure(config):
    global _LIMIT
    if threadpool_limits is not None:
        _LIMIT = threadpool_limits(limits=1, user_api="blas")


def pytest_unconfigure(config):
    if _LIMIT is not None:
        _LIMIT.restore_original_limits()

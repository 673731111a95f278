"""Synthesis: the tuning problem and the methods that solve it.

The folder follows the method:

* the problem -- :mod:`.problem` (:class:`~.problem.TuningProblem`: channel plants, closed
  loops, norms, peaks, exact gradients), :mod:`.channels` (channel models), :mod:`.config`
  (tuning configuration files) and :mod:`.result`
  (:class:`~.result.SynthesisResult` and :func:`~.result.make_result`: evaluation and
  certification of any method's parameters);
* the LMI path -- :mod:`lmi_codesign.synthesis.lmi_path` (convex-concave steps on the
  bounded-real LMI);
* the nonsmooth optimizer -- :mod:`lmi_codesign.synthesis.nonsmooth` (the local optimizer, its
  seeded restarts, :class:`~lmi_codesign.synthesis.nonsmooth.multistart.TuneOptions` and the
  ``"nonsmooth"`` method);
* the alternation of the two -- :mod:`.alternate`, and :mod:`.methods` (the ``"alternate"``
  and ``"lmi"`` methods);
* the bounds -- :mod:`lmi_codesign.synthesis.bounds` (the limits of performance of every
  controller, and the full-order indicator);
* the numerical tolerances of all of them -- :mod:`.tolerances`.

Methods are looked up by name through a small registry, which the CLI uses for
``lmi-codesign tune --method NAME``::

    result = run_method("nonsmooth", problem, TuneOptions(starts=5, seed=1), progress=print)

A method is a callable ``fn(problem, options, progress) -> SynthesisResult`` (``options`` a
:class:`~lmi_codesign.synthesis.nonsmooth.multistart.TuneOptions`; ``progress`` a callable
receiving one line at a time, or None). Register one with :func:`register_method`. The
LMI-path methods live in ``lmi_codesign.synthesis.methods``, which is imported on the first
lookup of a name that is not registered yet (so that this package does not import cvxpy) and
registers ``"lmi"`` and ``"alternate"`` there, typically with::

    from . import register_method
    register_method("lmi", run_lmi)
    register_method("alternate", run_alternate, default=True)

``default=True`` makes it the CLI's default method.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
from typing import Callable

from ..errors import ArgumentTypeError, InputFormatError

__all__ = ["register_method", "run_method", "available_methods", "default_method",
           "KNOWN_METHODS"]

log = logging.getLogger(__name__)

#: Method names the CLI accepts (some are provided by optional modules).
KNOWN_METHODS = ("nonsmooth", "lmi", "alternate")

_METHODS: dict[str, Callable] = {}
_DEFAULT: list[str] = []
_OPTIONAL_MODULES = ("lmi_codesign.synthesis.methods",)


def register_method(name: str, fn: Callable, *, default: bool = False) -> None:
    """Register ``fn(problem, options, progress) -> SynthesisResult`` under ``name``."""
    if not callable(fn):
        raise ArgumentTypeError(f"register_method: expected a callable for {name!r}")
    _METHODS[str(name)] = fn
    if default:
        _DEFAULT[:] = [str(name)]


def _load_optional() -> None:
    for mod in _OPTIONAL_MODULES:
        try:
            if importlib.util.find_spec(mod) is not None:
                importlib.import_module(mod)
        except ImportError as exc:   # an optional method whose dependencies are missing
            log.warning("synthesis method module %s not loaded: %s", mod, exc)


def available_methods() -> list[str]:
    """Names of the registered methods (optional modules loaded)."""
    _load_optional()
    return sorted(_METHODS)


def default_method() -> str:
    """The default method: the last one registered with ``default=True``, else
    ``"nonsmooth"``."""
    _load_optional()
    return _DEFAULT[0] if _DEFAULT else "nonsmooth"


def run_method(name: str, problem, options=None, progress: Callable[[str], None] | None = None):
    """Run the method ``name`` on ``problem`` and return its SynthesisResult.

    Raises
    ------
    InputFormatError
        For a method that is neither registered nor provided by an optional module.
    """
    if name not in _METHODS:
        _load_optional()
    if name not in _METHODS:
        raise InputFormatError(f"unknown or unavailable synthesis method {name!r}; available: "
                               f"{sorted(_METHODS)}")
    if options is None:
        from .nonsmooth.multistart import TuneOptions

        options = TuneOptions()
    return _METHODS[name](problem, options, progress)


def _nonsmooth(problem, options, progress):
    from .nonsmooth.multistart import tune

    return tune(problem, options, progress)


register_method("nonsmooth", _nonsmooth)

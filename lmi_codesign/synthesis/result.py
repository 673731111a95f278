"""The synthesis result: tuned values, per-requirement gamma and the certified interval.

:func:`make_result` is the one place a result is built, whichever method produced the
parameters (nonsmooth, LMI path, alternation): it evaluates every channel at ``theta`` and, unless
told not to, calls :func:`lmi_codesign.certify.certify_system` on each channel's closed loop. The
overall interval bounds ``gamma_perf = max_j gamma_j``:

* ``gamma_lo = max_j gamma_lo_j`` (``gamma_perf >= gamma_j >= gamma_lo_j`` for every j);
* ``gamma_hi = max_j gamma_hi_j``, only when every channel is certified.

Certification proves the bounds for the channel closed loops as computed in float64 from the
channel plants and the controller (their data taken as exact); a floating-point estimate is
never reported as certified.
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..certify.tolerances import CERTIFY_RTOL
from ..errors import CertificationError, DimensionError, InputFormatError
from ..io import controller_to_dict, write_controller
from ..systems import System
from .problem import TuningProblem

__all__ = ["ChannelResult", "SynthesisResult", "make_result", "RESULT_FORMAT"]

log = logging.getLogger(__name__)

RESULT_FORMAT = "lmi_codesign.synthesis_result/1"


@dataclass(frozen=True)
class ChannelResult:
    """One channel at the tuned parameters.

    Attributes
    ----------
    name, requirement : str
    gamma : float
        Floating-point norm estimate (normalized: 1 means the requirement is met).
    peak_frequency : float
    certified : bool
    gamma_lo, gamma_hi : float or None
        Proven bounds (``gamma_hi`` None when not certified).
    stable : bool or None
        True proven stable, False unstable, None unknown (no certificate).
    method : str
        How the upper bound was proven, or ``"none"``.
    reason : str
        The certification's one-line explanation.
    time_s : float
        Certification time.
    """

    name: str
    requirement: str
    gamma: float
    peak_frequency: float
    certified: bool = False
    gamma_lo: float | None = None
    gamma_hi: float | None = None
    stable: bool | None = None
    method: str = "none"
    reason: str = "not certified"
    time_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {k: _jsonable(getattr(self, k)) for k in self.__dataclass_fields__}


@dataclass(frozen=True, eq=False)
class SynthesisResult:
    """Result of a tuning run (format ``lmi_codesign.synthesis_result/1``, :meth:`to_dict`).

    Attributes
    ----------
    problem : str
        Name of the tuning problem.
    method : str
        ``"nonsmooth"``, ``"lmi"``, ``"alternate"``, ...
    parameter_names : tuple of str
    theta : tuple of float
    values : mapping name -> float
        Tuned values by name (``"<block>.<param>"``).
    controller : System
        The controller ``C(s)`` (plant-parameter blocks excluded).
    plant_parameters : mapping name -> float
        Physical values of the tuned plant parameters.
    gamma : float
        ``max_j gamma_j`` (floating-point estimate).
    gamma_per_requirement : mapping name -> float
        Max over each requirement's channels (estimates).
    channels : tuple of ChannelResult
    gamma_lo, gamma_hi : float or None
        Certified interval of ``gamma`` (see the module docstring).
    certified : bool
        Every channel certified.
    stable : bool
        Every channel closed loop stable (proven when ``certified``).
    iterations : int
        Iterations of the run that produced ``theta``.
    time_s : float
        Total wall-clock time (synthesis and certification).
    seed : int or None
    starts : int
        Starts run.
    best_start : int or None
        Index of the start that produced ``theta``.
    history : tuple of dict
        One summary per start (index, seed, gamma, stable, iterations, status, time_s, trace).
    status : str
        Why the best run stopped.
    extra : mapping
        Method-specific data (for example ``gamma_full`` or per-phase iteration counts).
    """

    problem: str
    method: str
    parameter_names: tuple[str, ...]
    theta: tuple[float, ...]
    values: Mapping[str, float]
    controller: System
    plant_parameters: Mapping[str, float]
    gamma: float
    gamma_per_requirement: Mapping[str, float]
    channels: tuple[ChannelResult, ...]
    gamma_lo: float | None
    gamma_hi: float | None
    certified: bool
    stable: bool
    iterations: int = 0
    time_s: float = 0.0
    seed: int | None = None
    starts: int = 1
    best_start: int | None = None
    history: tuple[Mapping[str, Any], ...] = ()
    status: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "values", MappingProxyType(dict(self.values)))
        object.__setattr__(self, "plant_parameters", MappingProxyType(dict(self.plant_parameters)))
        object.__setattr__(self, "gamma_per_requirement",
                           MappingProxyType(dict(self.gamma_per_requirement)))
        object.__setattr__(self, "extra", MappingProxyType(dict(self.extra)))
        object.__setattr__(self, "theta", tuple(float(t) for t in self.theta))
        object.__setattr__(self, "channels", tuple(self.channels))
        object.__setattr__(self, "history", tuple(self.history))

    # ------------------------------------------------------------------ export
    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (controller in HIFOO ``a, b, c, d`` form with signal names)."""
        return {
            "format": RESULT_FORMAT,
            "problem": self.problem,
            "method": self.method,
            "gamma": _jsonable(self.gamma),
            "gamma_lo": _jsonable(self.gamma_lo),
            "gamma_hi": _jsonable(self.gamma_hi),
            "certified": self.certified,
            "stable": self.stable,
            "gamma_per_requirement": {k: _jsonable(v)
                                      for k, v in self.gamma_per_requirement.items()},
            "channels": [c.to_dict() for c in self.channels],
            "values": dict(self.values),
            "plant_parameters": dict(self.plant_parameters),
            "controller": controller_to_dict(self.controller),
            "time_s": self.time_s,
            "starts": self.starts,
            "seed": self.seed,
            "best_start": self.best_start,
            "iterations": self.iterations,
            "status": self.status,
            "history": [{k: _jsonable(v) for k, v in h.items()} for h in self.history],
            "extra": {k: _jsonable(v) for k, v in self.extra.items()},
        }

    def to_json(self, indent: int | None = 1) -> str:
        """The result as JSON text (:meth:`to_dict`)."""
        return json.dumps(self.to_dict(), indent=indent)

    def write(self, path: str | Path) -> None:
        """Write :meth:`to_json` to a ``.json`` file."""
        path = Path(path)
        if path.suffix.lower() != ".json":
            raise InputFormatError(f"{path}: a synthesis result is written as .json, found "
                                   f"suffix {path.suffix!r} (use write_controller for .mat)")
        path.write_text(self.to_json())

    def controller_to_control(self):
        """The controller as a :class:`control.StateSpace` (signal names kept)."""
        return self.controller.to_control()

    def write_controller(self, path: str | Path) -> None:
        """Write the controller as ``.json`` or ``.mat`` (HIFOO ``a, b, c, d``)."""
        write_controller(self.controller, path)

    def summary(self) -> str:
        """A few human-readable lines."""
        iv = (f"[{self.gamma_lo:.10g}, {self.gamma_hi:.10g}]" if self.certified
              else f"not certified (lower bound {self.gamma_lo})")
        lines = [f"{self.problem}: gamma = {self.gamma:.9g} ({self.method}, "
                 f"{self.starts} starts, seed {self.seed}, {self.time_s:.2f} s)",
                 f"  certified interval: {iv}; stable: {self.stable}"]
        for c in self.channels:
            civ = (f"[{c.gamma_lo:.10g}, {c.gamma_hi:.10g}]" if c.certified else c.reason)
            lines.append(f"  channel {c.name}: gamma = {c.gamma:.9g}, {civ}")
        for k, v in self.plant_parameters.items():
            lines.append(f"  plant parameter {k} = {v:.6g}")
        return "\n".join(lines)


def _jsonable(v: Any) -> Any:
    if isinstance(v, (np.floating, float)):
        v = float(v)
        return v if math.isfinite(v) else (None if math.isnan(v) else
                                           ("inf" if v > 0 else "-inf"))
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, (tuple, list)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, Mapping):
        return {str(k): _jsonable(x) for k, x in v.items()}
    return v


def make_result(problem: TuningProblem, theta: Sequence[float], *, method: str,
                certify: bool = True, certify_rtol: float = CERTIFY_RTOL,
                certify_time_limit: float | None = None, iterations: int = 0,
                time_s: float = 0.0, seed: int | None = None, starts: int = 1,
                best_start: int | None = None, history: Sequence[Mapping[str, Any]] = (),
                status: str = "", extra: Mapping[str, Any] | None = None,
                progress: Callable[[str], None] | None = None) -> SynthesisResult:
    """Evaluate, certify and package the parameters ``theta`` of ``problem``.

    Parameters
    ----------
    problem : TuningProblem
    theta : sequence of float
    method : str
        Name of the method that produced ``theta``.
    certify : bool
        Call :func:`lmi_codesign.certify.certify_system` on every channel closed loop.
    certify_rtol, certify_time_limit
        Passed to the certification (``target_rtol``, ``time_limit`` per channel).
    time_s : float
        Synthesis time already spent; the certification time is added.
    progress : callable, optional
        Receives one line per certified channel.
    """
    import time

    t0 = time.monotonic()
    s = problem.structure
    t = s.check_theta(theta)
    ev = problem.evaluate(t, gradients=False)
    closed = problem.closed_loops(t)
    channels = []
    for ce, cl in zip(ev.channels, closed):
        cr = ChannelResult(ce.name, ce.requirement, float(ce.value), float(ce.peak_frequency),
                           stable=None if ce.stable else False,
                           reason="not certified" if ce.stable else "unstable closed loop")
        if certify:
            cr = _certify_channel(cr, cl, certify_rtol, certify_time_limit)
            if progress:
                progress(f"certified channel {cr.name}: "
                         + (f"[{cr.gamma_lo:.9g}, {cr.gamma_hi:.9g}]" if cr.certified
                            else f"not certified ({cr.reason})"))
        channels.append(cr)
    certified = bool(channels) and all(c.certified for c in channels)
    los = [c.gamma_lo for c in channels if c.gamma_lo is not None]
    gamma_lo = max(los) if len(los) == len(channels) and los else None
    gamma_hi = max(c.gamma_hi for c in channels) if certified else None
    stable = ev.stable and all(c.stable is not False for c in channels)
    per_req: dict[str, float] = {}
    for c in channels:
        per_req[c.requirement] = max(per_req.get(c.requirement, -math.inf), c.gamma)
    values = s.values(t)
    plant_params = {b.parameter.name: b.physical_value(values[b.parameter_names[0]])
                    for b in s.parameter_blocks}
    return SynthesisResult(
        problem=problem.name, method=method, parameter_names=s.parameter_names, theta=tuple(t),
        values=values, controller=s.control_part(t, name=f"K_{problem.name}"),
        plant_parameters=plant_params, gamma=float(ev.objective), gamma_per_requirement=per_req,
        channels=tuple(channels), gamma_lo=gamma_lo, gamma_hi=gamma_hi, certified=certified,
        stable=bool(stable), iterations=int(iterations),
        time_s=float(time_s + time.monotonic() - t0), seed=seed, starts=int(starts),
        best_start=best_start, history=tuple(history), status=status, extra=dict(extra or {}))


def _certify_channel(cr: ChannelResult, cl: System, rtol: float,
                     time_limit: float | None) -> ChannelResult:
    try:
        from ..certify import certify_system
    except ImportError as exc:  # pragma: no cover - the certification core ships with us
        return replace(cr, reason=f"certification unavailable ({exc})")
    try:
        b = certify_system(cl, target_rtol=rtol, time_limit=time_limit)
    except (CertificationError, DimensionError, ValueError, ArithmeticError) as exc:
        log.warning("certification of channel %r failed: %s", cr.name, exc)
        return ChannelResult(cr.name, cr.requirement, cr.gamma, cr.peak_frequency, False, None,
                             None, cr.stable, "none", f"certification failed: {exc}", 0.0)
    return ChannelResult(cr.name, cr.requirement, cr.gamma, cr.peak_frequency,
                         bool(b.certified), b.gamma_lo, b.gamma_hi if b.certified else None,
                         b.stable, str(b.method), str(b.reason), float(b.time_s))

"""Certified ELMO designs: per-channel certificates on the full model and the reported indices.

A design is certified channel by channel (:func:`certify_design`): each channel's closed loop
of the *full* model gets a proven interval ``gamma_lo <= ||T_j|| <= gamma_hi``
(:func:`lmi_codesign.certify.certificate.system_certificate`, which also proves stability).
The reported indices follow :meth:`~.strategies.StrategyConfig.split`:

* ``gamma_perf`` -- max over the soft channels (the paper's index, with the mass term);
* ``gamma_performance`` -- the same without the mass term;
* the hard (actuator-limit) channels are proven met when each certified ``gamma_hi <= 1``.

Controller states that nothing reads (the integrator of a PI block with an integral gain of
exactly 0, e.g. strategy IV's ``PI(y)`` when strategy II's or III's design is embedded in it)
are removed exactly before certification (:func:`lmi_codesign.systems.drop_unread_states`):
they are not part of a minimal realization of that controller, and with them the loop has a
pole at exactly 0 that no bounded-real certificate can verify. This makes the embedding of a
simpler strategy's design the *same* closed loop, so the certified nesting (II <= I, III <= I,
IV <= II, IV <= III) holds exactly.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..jsonvalues import json_number
from ..systems import System, drop_unread_states
from .evaluate import Evaluation, evaluate_design, score
from .strategies import MASS_CHANNEL, StrategyConfig, is_hard
from .tolerances import CERTIFY_RTOL, EMBED_STABILITY_MARGIN

__all__ = ["ChannelBound", "StrategyDesign", "certify_design", "certified_indices",
           "stable_embedding"]

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class ChannelBound:
    """Certified interval of one channel of the full model (``certificate``: its file)."""

    name: str
    gamma_lo: float | None
    gamma_hi: float | None
    certified: bool
    stable: bool | None
    estimate: float
    peak_frequency: float
    time_s: float
    reason: str
    certificate: object = None

    @property
    def hard(self) -> bool:
        return is_hard(self.name)

    def to_dict(self) -> dict:
        return {"name": self.name, "gamma_lo": self.gamma_lo, "gamma_hi": self.gamma_hi,
                "certified": self.certified, "stable": self.stable, "hard": self.hard,
                "estimate": json_number(self.estimate),
                "peak_frequency": json_number(self.peak_frequency),
                "time_s": self.time_s, "reason": self.reason}


def certified_indices(bounds: Sequence[ChannelBound]) -> dict:
    """Certified intervals of gamma_perf, gamma_performance and the hard channels.

    Returns ``{"gamma_lo", "gamma_hi", "performance_lo", "performance_hi", "hard_hi",
    "limits_met", "certified"}``: an upper end is None unless every channel it covers is
    certified; ``limits_met`` is True only when every hard channel is certified ``<= 1``;
    ``certified`` means every channel is certified and the limits are proven met.
    """
    soft = [b for b in bounds if not b.hard]
    perf = [b for b in soft if b.name != MASS_CHANNEL]
    hard = [b for b in bounds if b.hard]

    def lo(bs):
        vals = [b.gamma_lo for b in bs if b.gamma_lo is not None]
        return max(vals) if vals else None

    def hi(bs):
        return max((b.gamma_hi for b in bs), default=0.0) if all(b.certified for b in bs) \
            else None

    hard_hi = hi(hard)
    limits = hard_hi is not None and hard_hi <= 1.0
    ok = all(b.certified for b in bounds) and limits
    return {"gamma_lo": lo(soft), "gamma_hi": hi(soft), "performance_lo": lo(perf),
            "performance_hi": hi(perf), "hard_hi": hard_hi if hard else None,
            "limits_met": limits, "certified": ok}


def certify_design(config: StrategyConfig, theta: np.ndarray, *, rtol: float = CERTIFY_RTOL,
                   time_limit: float | None = 120.0) -> tuple[tuple[ChannelBound, ...], float]:
    """Certify every channel closed loop of ``config`` (full model) at ``theta``.

    Unread controller states are removed exactly first (module docstring). Each channel gets
    its own certificate (:func:`lmi_codesign.certify.certificate.system_certificate`),
    attached to its :class:`ChannelBound`. Returns ``(bounds, time)``.
    """
    from ..certify.certificate import system_certificate

    t0 = time.monotonic()
    problem = config.problem()
    out = []
    for ch, cl in zip(problem.channels, problem.closed_loops(theta)):
        n_plant = ch.plant.system.n_states
        cl = drop_unread_states(cl, range(n_plant, cl.n_states))
        cert = system_certificate(cl, target_rtol=rtol, time_limit=time_limit)
        b = cert.bound
        out.append(ChannelBound(ch.name, b.gamma_lo, b.gamma_hi, bool(b.certified), b.stable,
                                float(b.gamma_hat), float(b.peak_frequency), float(b.time_s),
                                b.reason, cert))
        log.info("certified %s/%s: [%s, %s] (%s, %.1f s)", config.strategy, ch.name,
                 b.gamma_lo, b.gamma_hi, b.reason, b.time_s)
    return tuple(out), time.monotonic() - t0


def stable_embedding(config: StrategyConfig, theta: np.ndarray,
                     margin: float = EMBED_STABILITY_MARGIN
                     ) -> np.ndarray:
    """A *search* start from an embedded design whose zero-gain PI blocks are marginal.

    With ``ki = 0`` a PI block's integrator is a pole at exactly 0 of the closed loop, which
    the optimizer treats as unstable. A small integral gain moves it to about ``-ki g``
    (``g`` the loop's DC gain from the PI output to its input, tiny for the piezo loops), so
    the gain is searched on a geometric scale, both signs; among the stabilizing gains the one
    with the best score is kept. (Certification does not need this: it removes the unread
    integrator of the exact embedding, see the module docstring.)
    """
    problem = config.problem()
    names = config.structure.parameter_names
    idx = [i for i, n in enumerate(names) if n.startswith("pi_y.ki") and theta[i] == 0.0]
    if not idx or problem.stability(theta, gradients=False)[0] < -margin:
        return theta
    best, g_best = theta, math.inf
    for mag in 10.0 ** np.arange(-6, 3):
        for sign in (1.0, -1.0):
            t = np.array(theta, float)
            t[idx] = sign * mag
            if problem.stability(t, gradients=False)[0] < -margin:
                g = score(config, t, margin, problem=problem)
                if g < g_best:
                    best, g_best = t, g
    return best


@dataclass(frozen=True, eq=False)
class StrategyDesign:
    """A certified design of one strategy (search on the reduced model, proof on the full one).

    Attributes
    ----------
    strategy : str
    config : StrategyConfig
        Full-model configuration (the one certified).
    theta : ndarray
        Tuned parameters (design units, see :mod:`.strategies`).
    values : dict
        Tuned values by name.
    evaluation : Evaluation
        Floating-point channel values on the full model.
    channels : tuple of ChannelBound
    indices : dict
        :func:`certified_indices` of ``channels``.
    payload_mass : float
        Co-designed payload mass [kg].
    starts : tuple of dict
        One summary per start (kind, seed, reduced gamma, full gamma, status, iterations, time).
    synthesis_time, certification_time : float
    warm_start : str or None
        Strategies whose designs were embedded as starts.
    fallback : str or None
        The strategy whose embedded design was kept for the certified nesting, if any.
    origin : str
        "search", or "pareto(<m> kg)" when a certified point of the strategy's own Pareto
        front was better and was adopted.
    """

    strategy: str
    config: StrategyConfig
    theta: np.ndarray
    values: dict
    evaluation: Evaluation
    channels: tuple
    indices: dict
    payload_mass: float
    starts: tuple = ()
    synthesis_time: float = 0.0
    certification_time: float = 0.0
    warm_start: str | None = None
    fallback: str | None = None
    origin: str = "search"

    @classmethod
    def build(cls, strategy: str, config: StrategyConfig, theta: np.ndarray,
              bounds: Sequence[ChannelBound], margin: float = 0.0, **kw) -> "StrategyDesign":
        """A design from its parameters and channel certificates (evaluation recomputed)."""
        th = np.asarray(theta, float)
        return cls(strategy, config, th, config.structure.values(th),
                   evaluate_design(config, th, margin), tuple(bounds),
                   certified_indices(bounds), config.mass_of(th), **kw)

    # the reported quantities -----------------------------------------------------------
    @property
    def gamma_lo(self) -> float | None:
        return self.indices["gamma_lo"]

    @property
    def gamma_hi(self) -> float | None:
        return self.indices["gamma_hi"]

    @property
    def performance_lo(self) -> float | None:
        return self.indices["performance_lo"]

    @property
    def performance_hi(self) -> float | None:
        return self.indices["performance_hi"]

    @property
    def certified(self) -> bool:
        return bool(self.indices["certified"])

    @property
    def gamma(self) -> float:
        """Floating-point gamma_perf on the full model (inf if the limits are not met)."""
        return self.evaluation.score

    @property
    def controller(self) -> System:
        """The augmented controller (design units), blocks and mass parameter."""
        return self.config.structure.controller(self.theta, name=f"K_{self.strategy}")

    def channel(self, name: str) -> ChannelBound:
        for c in self.channels:
            if c.name == name:
                return c
        raise KeyError(name)

    def to_dict(self) -> dict:
        ev = self.evaluation
        return {"strategy": self.strategy, **{k: v for k, v in self.indices.items()},
                "estimate": {"gamma_perf": json_number(ev.gamma_perf),
                             "gamma_performance": json_number(ev.gamma_performance),
                             "hard": json_number(ev.hard),
                             "channels": {k: json_number(v) for k, v in
                                                                ev.channels.items()}},
                "payload_mass": self.payload_mass, "values": dict(self.values),
                "channels": [c.to_dict() for c in self.channels], "starts": list(self.starts),
                "synthesis_time_s": self.synthesis_time,
                "certification_time_s": self.certification_time,
                "warm_start": self.warm_start, "fallback": self.fallback,
                "origin": self.origin}

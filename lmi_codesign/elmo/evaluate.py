"""Floating-point evaluation of ELMO designs: channel values, gamma_perf, admissibility, score.

Every candidate of the search is ranked by :func:`score` on the *full* model: its gamma_perf
(the max over the soft channels, the paper's index) if it meets the hard actuator limits,
``inf`` otherwise (:meth:`~.strategies.StrategyConfig.split`). The values are floating-point
estimates, cross-checked at every closed-loop pole frequency (:func:`channel_values`); only the
certificates (:mod:`.design`) prove bounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..norms import hinf_norm, sigma_max

__all__ = ["channel_values", "Evaluation", "evaluate_design", "score"]

#: Relative tolerance of the norm estimates used for ranking (the certificates decide).
NORM_RTOL = 1e-8


def channel_values(problem, theta: Sequence[float], margin: float = 0.0) -> np.ndarray:
    """Every channel's norm at ``theta``, cross-checked at every closed-loop pole frequency.

    Returns ``inf`` for a channel whose closed loop has a pole with real part ``> -margin``
    (unstable, or too close to the axis to be certified: such designs are not selected).

    :func:`lmi_codesign.norms.hinf_norm` can miss a peak of these stiff, lightly damped loops
    (a level-set crossing lost in the Hamiltonian's eigenvalue errors). The largest singular
    value is therefore also evaluated at ``|Im p|`` and ``|p|`` of every closed-loop pole; the
    max of all is a floating-point *lower* estimate of the norm that does not miss a resonance.
    """
    out = []
    for cl in problem.closed_loops(theta):
        if cl.n_states == 0:
            out.append(float(np.linalg.norm(cl.D, 2)))
            continue
        p = cl.poles()
        if float(np.max(p.real)) > -margin:
            out.append(math.inf)
            continue
        h = hinf_norm(cl, rtol=NORM_RTOL)
        if not h.stable:
            out.append(math.inf)
            continue
        ws = np.unique(np.concatenate([np.abs(p.imag), np.abs(p)]))
        vals = [h.value] + [float(sigma_max(cl, float(w))[0]) for w in ws if w > 0]
        out.append(max(vals))
    return np.array(out, dtype=float)


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Floating-point values of one design on one configuration.

    Attributes
    ----------
    channels : dict
        Channel name -> value.
    gamma_perf : float
        Max over the soft channels (templates, roll-offs, mass term): the paper's index.
    gamma_performance : float
        The same without the mass term.
    hard : float
        Max over the hard (actuator-limit) channels, 0 without any.
    admissible : bool
        ``hard <= 1``.
    """

    channels: dict
    gamma_perf: float
    gamma_performance: float
    hard: float
    admissible: bool

    @property
    def score(self) -> float:
        """gamma_perf if the limits are met, ``inf`` otherwise (the ranking of candidates)."""
        return self.gamma_perf if self.admissible else math.inf


def evaluate_design(config, theta: Sequence[float], margin: float = 0.0, *,
                    problem=None) -> Evaluation:
    """:class:`Evaluation` of ``theta`` on ``config`` (its problem at ``hard_scale = 1``)."""
    prob = problem if problem is not None else config.problem()
    split = config.split(channel_values(prob, theta, margin))
    return Evaluation(split["channels"], split["gamma_perf"], split["gamma_performance"],
                      split["hard"], split["admissible"])


def score(config, theta: Sequence[float], margin: float = 0.0, *, problem=None) -> float:
    """:attr:`Evaluation.score` of ``theta`` on ``config``."""
    return evaluate_design(config, theta, margin, problem=problem).score

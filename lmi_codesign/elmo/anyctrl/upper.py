"""``U``: a certified unstructured controller of one ELMO strategy (every sensor to every actuator).

The upper side of the bracket ``[L, U]`` of the best ``gamma_performance`` any controller of a
strategy reaches (:mod:`lmi_codesign.elmo.anyctrl.bracket`). ``U`` is the certified
``gamma_performance`` of one controller that uses *all* the strategy's measurements and
actuators through one state-space block of fixed order
(:class:`~lmi_codesign.tunable.blocks.StateSpaceBlock`: every entry of ``A, B, C, D`` tuned),
meets the hard (actuator-limit) channels, and is certified on the full model by the same
certifier as the designs (:func:`.design.certify_design`: one closed-loop certificate per
channel, soft and hard).

How it is found (no claim rests on the search):

1. **Start**: the strategy's structured design ``D`` written as a state-space controller
   (its PID / PD / PI blocks are one realization), padded with ``extra`` decoupled stable states
   whose input and output gains are small (:data:`PAD_GAIN` at each signal's scale, backed
   off until the start scores within :data:`PAD_RTOL` of the design), so that the start has
   the design's closed loops up to that perturbation and the optimizer can use the new
   states; or, when it scores lower, the ``U`` of a strategy nested in this one (I in II and
   III, II and III in IV) with zero gains on the signals it does not use (the same loops).
2. **Search**: the ELMO search job (:func:`.search.search_job`: restarted nonsmooth local runs
   on the search model, hard channels scaled by the soft level) over every entry of the block,
   then a short polish on the full model (:func:`.search.polish_job`).
3. **Hops**: from the best point so far, ``hops`` new searches, each started from the best
   entries multiplied by ``1 + spread N(0, 1)`` (seeded, :class:`UpperBudget`). The
   over-parametrized realization has many poor local minima: on strategy I at 60 kg the first
   search stops at 5.26, six hops reach 3.55 and eight more 2.90 (measured, calibrated model).
4. **Certify** the best candidate on the full model (the next one if it fails).

Since the search never accepts an increase and the start is (up to the padding) the design,
``U`` is in practice at or below ``D``; the report says so only from the certified numbers.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from ...errors import StructureError
from ...systems import System
from ...tunable import ControllerStructure
from ...tunable.blocks import StateSpaceBlock
from ..design import certified_indices, certify_design
from ..evaluate import score
from ..search import SearchSpec, polish_job, search_job
from ..strategies import StrategyConfig
from ..tolerances import CERTIFY_RTOL, ROUND_TOL, STABILITY_MARGIN

__all__ = ["AnyUpper", "UpperBudget", "unstructured_config", "padded_controller",
           "certified_upper", "search_config", "hop_search", "certify_best",
           "PAD_GAIN", "PAD_POLES"]

#: Input and output gains of the padding states of the start, relative to the largest gain of
#: the design's realization: small enough to leave the closed loops almost unchanged, nonzero
#: so that the optimizer's gradient sees the new states (a zero ``B`` and ``C`` is a saddle).
PAD_GAIN = 1e-3
#: Padding gains tried (each a tenth of the previous) before the start is left unpadded.
PAD_TRIES = 4
#: A padded start is accepted when its full-model score is at most this much above the
#: design's (relative).
PAD_RTOL = 0.01
#: Poles [rad/s] of the padding states (cycled): spread over the band of the templates and the
#: first flexible modes.
PAD_POLES = (0.5, 2.0, 8.0, 30.0)


@dataclass(frozen=True)
class UpperBudget:
    """Work budget of one ``U`` (iterations, never the clock; times are safety stops).

    Parameters
    ----------
    extra : int
        States added to the design's realization [4].
    search_hz : float or None
        Modes kept by the search model [30 Hz] (None: the full model).
    max_iter, rounds : int
        Iterations per local run and restarted runs of the search [60, 3].
    polish_iter : int
        Iterations of the full-model polish [15] (0: none).
    hops : int
        Perturbed restarts from the best point [8].
    spread : float
        Relative size of a hop's perturbation [0.2].
    seed : int
        Seed of the hops (hop ``k`` uses ``numpy.random.default_rng([seed, k])``) [0].
    safety_time : float
        Safety stop of each job [s] [300].
    certify_rtol : float
        Tightness of each channel's certificate.
    """

    extra: int = 4
    search_hz: float | None = 30.0
    max_iter: int = 60
    rounds: int = 3
    polish_iter: int = 15
    hops: int = 8
    spread: float = 0.2
    seed: int = 0
    safety_time: float = 300.0
    certify_rtol: float = CERTIFY_RTOL


@dataclass(frozen=True, eq=False)
class AnyUpper:
    """A certified unstructured controller of one strategy at one payload mass.

    Attributes
    ----------
    strategy : str
    mass : float
        Payload mass [kg] (fixed).
    order : int
        States of the controller.
    gamma_hi : float or None
        Certified ``gamma_performance`` (None: not certified or a hard channel above 1).
    hard_hi : float or None
        Certified max of the hard channels (None without any).
    config : StrategyConfig
        The full-model configuration with the unstructured block (the one certified).
    theta : ndarray
        The block's entries.
    channels : tuple of ChannelBound
        One certificate per channel.
    start_gamma : float
        Floating-point score of the start on the full model (``inf``: not admissible).
    origin : str
        Where the controller comes from ("design D padded to k states", "balanced truncation
        of the order-k U", ...).
    time_s : float
        CPU seconds (search, polish, certificates).
    """

    strategy: str
    mass: float
    order: int
    gamma_hi: float | None
    hard_hi: float | None
    config: StrategyConfig
    theta: np.ndarray
    channels: tuple
    start_gamma: float
    origin: str
    time_s: float

    @property
    def certified(self) -> bool:
        return self.gamma_hi is not None

    @property
    def controller(self) -> System:
        """The controller (design units, from the strategy's measurements to its actuators)."""
        return self.config.structure.controller(self.theta, name=f"U_{self.strategy}")

    def to_dict(self) -> dict:
        return {"strategy": self.strategy, "mass_kg": self.mass, "order": self.order,
                "gamma_hi": self.gamma_hi, "hard_hi": self.hard_hi,
                "certified": self.certified, "origin": self.origin,
                "start_gamma": self.start_gamma if math.isfinite(self.start_gamma) else None,
                "time_s": self.time_s}


def unstructured_config(config: StrategyConfig, initial: System) -> StrategyConfig:
    """``config`` with one state-space block from every measurement to every actuator.

    The block's order and starting values are those of ``initial`` (a controller from
    ``config.plant.y`` to ``config.plant.u``); the mass must be fixed (no parameter block).
    """
    if config.options.tune_mass:
        raise StructureError("unstructured_config: expected a configuration at a fixed mass")
    block = StateSpaceBlock("K", tuple(config.plant.y), tuple(config.plant.u),
                            order=initial.n_states, initial=initial)
    return replace(config, structure=ControllerStructure([block]))


def padded_controller(K: System, extra: int, gain: float = PAD_GAIN) -> System:
    """``K`` (inputs and outputs reordered as given) with ``extra`` decoupled stable states.

    The new states have the poles :data:`PAD_POLES`; the gain from input ``j`` into them is
    ``gain`` times the largest entry of ``K``'s column ``j`` of ``[B; D]``, and from them to
    output ``i`` ``gain`` times the largest entry of row ``i`` of ``[C, D]`` (deterministic
    signs), so that each signal is padded at its own scale (ELMO's hub gains are ~100 times
    its piezo gains).
    """
    k, ni, no = K.n_states, K.n_inputs, K.n_outputs

    def scale(M: np.ndarray, axis: int) -> np.ndarray:
        m = np.max(np.abs(M), axis=axis) if M.size else np.zeros(M.shape[1 - axis])
        return np.where(m > 0, m, 1.0)

    b = float(gain) * scale(np.vstack([K.B, K.D]), 0)      # one per input
    c = float(gain) * scale(np.hstack([K.C, K.D]), 1)      # one per output
    A = np.zeros((k + extra, k + extra))
    A[:k, :k] = K.A
    B = np.zeros((k + extra, ni))
    B[:k] = K.B
    C = np.zeros((no, k + extra))
    C[:, :k] = K.C
    for j in range(extra):
        A[k + j, k + j] = -PAD_POLES[j % len(PAD_POLES)]
        B[k + j] = b * np.cos(np.arange(ni) + j)
        C[:, k + j] = c * np.sin(np.arange(no) + j + 1.0)
    return System(A, B, C, np.array(K.D, float), K.inputs, K.outputs,
                  name=f"{K.name}_padded")


def _ordered(K: System, inputs: Sequence[str], outputs: Sequence[str]) -> System:
    """``K`` restricted and reordered to ``inputs -> outputs`` (missing ones: zero gains)."""
    B = np.zeros((K.n_states, len(inputs)))
    D = np.zeros((len(outputs), len(inputs)))
    C = np.zeros((len(outputs), K.n_states))
    for j, s in enumerate(inputs):
        if s in K.inputs:
            B[:, j] = K.B[:, K.inputs.index(s)]
    for i, s in enumerate(outputs):
        if s in K.outputs:
            C[i] = K.C[K.outputs.index(s)]
            for j, t in enumerate(inputs):
                if t in K.inputs:
                    D[i, j] = K.D[K.outputs.index(s), K.inputs.index(t)]
    return System(np.array(K.A, float), B, C, D, tuple(inputs), tuple(outputs), name=K.name)


def certify_upper(strategy: str, config: StrategyConfig, theta: np.ndarray, start: float,
                  origin: str, t0: float, rtol: float = CERTIFY_RTOL) -> AnyUpper:
    """Certify ``theta`` of the unstructured ``config`` on the full model (every channel)."""
    bounds, _ = certify_design(config, theta, rtol=rtol)
    idx = certified_indices(bounds)
    hi = idx["performance_hi"] if idx["certified"] else None
    order = config.structure.n_states
    return AnyUpper(strategy, float(config.options.payload_mass), order, hi, idx["hard_hi"],
                    config, np.asarray(theta, float), tuple(bounds), start, origin,
                    time.process_time() - t0)


def _search(search: StrategyConfig, full: StrategyConfig, theta0: np.ndarray,
            budget: UpperBudget) -> tuple[float, np.ndarray, float]:
    """Search job then full-model polish; ``(score, theta, start score)`` of the best."""
    spec = SearchSpec(budget.max_iter, budget.rounds, ROUND_TOL, budget.safety_time,
                      STABILITY_MARGIN)
    out = search_job(search, full, theta0, "unstructured", spec)
    start = out.candidates[0][0]
    g, th = min(out.candidates, key=lambda c: c[0])
    if budget.polish_iter and math.isfinite(g):
        g, th, _ = polish_job(full, th, g, budget.polish_iter, budget.safety_time,
                              STABILITY_MARGIN)
    return g, th, start


def certified_upper(design_config: StrategyConfig, design_theta: np.ndarray,
                    budget: UpperBudget | None = None,
                    warm: Sequence[tuple[str, System]] = ()) -> AnyUpper:
    """``U`` of a strategy at its fixed mass, started from a structured design (module doc).

    Parameters
    ----------
    design_config : StrategyConfig
        The strategy at a fixed payload mass (full model).
    design_theta : ndarray
        The structured design's parameters for ``design_config``.
    budget : UpperBudget, optional
    warm : sequence of (str, System)
        ``(label, controller)``: the ``U`` controllers of strategies nested in this one (I in
        II and III; II and III in IV), embedded with zero gains on the signals they do not
        use (the same closed loop: a nested strategy's sensors and actuators are a subset).
        The start is the one of lowest full-model score among the padded design and these.
    """
    t0 = time.process_time()
    b = budget or UpperBudget()
    K0 = design_config.structure.controller(design_theta, name="D")
    K0 = _ordered(K0, design_config.plant.y, design_config.plant.u)
    full = _admissible_start(design_config, K0, b.extra)
    origin = f"structured design padded to {full.structure.n_states} states"
    best = score(full, full.structure.initial(), STABILITY_MARGIN)
    for label, Kw in warm:
        cfg = unstructured_config(design_config,
                                  _ordered(Kw, design_config.plant.y, design_config.plant.u))
        g = score(cfg, cfg.structure.initial(), STABILITY_MARGIN)
        if g < best:
            full, best = cfg, g
            origin = f"{label} embedded ({cfg.structure.n_states} states)"
    search = search_config(design_config, b.search_hz, full)
    theta0 = full.structure.initial()
    cands = hop_search(search, full, theta0, b)
    return certify_best(design_config.strategy, full, cands, f"{origin}, {b.hops} hops", t0,
                        b.certify_rtol)


def _admissible_start(design_config: StrategyConfig, K0: System, extra: int
                      ) -> StrategyConfig:
    """The unstructured configuration started from ``K0`` padded with ``extra`` states.

    The padding is a small feedback of its own: on strategies III and IV at 60 kg (calibrated
    model) a padding at :data:`PAD_GAIN` of the largest gain destabilizes the loop (measured:
    the padded start scores ``inf``; a search started there ended at 3320 on III, whose design
    scores 6.755). The padding gain is therefore divided by 10 until the padded start's score
    on the full model is within :data:`PAD_RTOL` of ``K0``'s (at most :data:`PAD_TRIES`
    gains); else ``K0`` itself (no padding).
    """
    if extra:
        base = unstructured_config(design_config, K0)
        g0 = score(base, base.structure.initial(), STABILITY_MARGIN)
        gain = PAD_GAIN
        for _ in range(PAD_TRIES):
            full = unstructured_config(design_config, padded_controller(K0, extra, gain))
            g = score(full, full.structure.initial(), STABILITY_MARGIN)
            if math.isfinite(g) and g <= (1.0 + PAD_RTOL) * g0:
                return full
            gain /= 10.0
    return unstructured_config(design_config, K0)


def search_config(design_config: StrategyConfig, hz: float | None,
                  full: StrategyConfig) -> StrategyConfig:
    """The search model of ``full`` (an unstructured configuration of ``design_config``):
    plant and requirements of the modal truncation at ``hz`` (None: ``full`` itself)."""
    if hz is None:
        return full
    red = design_config.reduced(hz)
    return replace(full, plant=red.plant, requirements=red.requirements, reduced_hz=hz)


def hop_search(search: StrategyConfig, full: StrategyConfig, theta0: np.ndarray,
               budget: UpperBudget) -> list[tuple[float, np.ndarray, float]]:
    """The first search and ``budget.hops`` perturbed ones (module docstring, steps 2-3).

    Returns the candidates ``(full-model score, theta, start score)``, best first (the
    start itself among them).
    """
    g, th, g0 = _search(search, full, theta0, budget)
    cands = [(g, th, g0)]
    if math.isfinite(g0):
        cands.append((g0, np.asarray(theta0, float), g0))
    for k in range(budget.hops):
        best = min(cands, key=lambda c: c[0])
        if not math.isfinite(best[0]):
            break
        rng = np.random.default_rng([int(budget.seed), k])
        x = best[1] * (1.0 + budget.spread * rng.standard_normal(best[1].size))
        cands.append(_search(search, full, full.structure.clip(x), budget))
    return sorted(cands, key=lambda c: c[0])


def certify_best(strategy: str, full: StrategyConfig, cands: list, origin: str, t0: float,
                 rtol: float = CERTIFY_RTOL, tries: int = 2) -> AnyUpper:
    """Certify the best finite candidate; the next one when it is not certified."""
    out = None
    finite = [c for c in cands if math.isfinite(c[0])] or cands[:1]
    for g, th, g0 in finite[:tries]:
        out = certify_upper(strategy, full, th, g0, origin, t0, rtol)
        if out.certified:
            return out
    return out

"""Optimality gap of the ELMO strategies: a defensible lower bound of gamma_perf.

Every controller of a strategy's structure -- the PID/PD/PI blocks *and* the payload-mass
``delta``, which the single co-design formulation tunes as one more static gain of the
augmented controller -- is an internally stabilizing finite-order LTI controller of each
channel plant ``P_j`` of the strategy's tuning problem. Hence for every design
``||T_j(K)|| >= gamma_full(P_j) >= b_j`` for any lower bound ``b_j`` of the full-order optimum,
and ``max_j b_j`` over any subset of channels is a lower bound of gamma_perf
``= max_j ||T_j||``; ``gap = gamma_hi / max_j b_j - 1`` bounds how far the certified design
can be from the best controller of any structure.

The bounds ``b_j`` come from :func:`lmi_codesign.synthesis.fullorder_modal.gamma_full_modal`:
the feedthrough (Parrott) bound, always, and the elimination-LMI relaxations in a modal
realization when they pass every trust check. On the ELMO hub and tip channels the
disturbance does not reach the measurements directly (``D21 = 0``) and ``D11 = 1``, so the
feedthrough bound is ``1``: no proper controller can beat the template at high frequency.
The LMI values there are *not* trusted: the channels are singular (``D21 = 0``, and
``D12`` has one row for three to six controls), the infimum of the LMIs is approached only
with unbounded variables, and Clarabel stops at "optimal" points whose value depends on the
realization (1.016 vs 1.041 for strategy I's calibrated hub channel; on a rigid body with
exact infimum 1 it reports 1.016-1.05, see tests/test_fullorder_elmo.py).

A computed bound is also compared with the design's own certified channel bounds: a lower
bound above a certified ``gamma_hi`` is a proven contradiction, and the LMI part is then
discarded (only the feedthrough bound is kept).
"""

from __future__ import annotations

import time
from typing import Sequence

from ..synthesis.fullorder_modal import gamma_full_modal

__all__ = ["full_order_bound", "channel_bounds"]


def channel_bounds(config, *, channels: Sequence[str] = ("hub", "tip"),
                   time_limit: float | None = 60.0, conditions: Sequence[str] = (),
                   threads: int | None = 1, attempt_singular: bool = False) -> dict:
    """Per-channel lower bounds of ``gamma_full`` of a strategy configuration.

    Parameters
    ----------
    config : StrategyConfig
        From :func:`lmi_codesign.elmo.strategies.strategy_config` (or ``design.config``).
    channels : sequence of str
        Requirement channels to bound (default the two performance templates).
    time_limit : float, optional
        Budget per channel [s] for the LMI conditions.
    conditions : sequence of {"X", "Y", "full"}
        LMI conditions to attempt (default none: the feedthrough bound only, which is all
        that can be defended on the ELMO channels; ``("Y",)`` costs ~60 s per channel on
        one core for the 50-state ELMO plants).
    threads : int, optional
        Solver threads.
    attempt_singular : bool
        Solve the LMI conditions even where the channel is singular (``D21 = 0`` on ELMO):
        values for information only, never used as the bound.

    Returns
    -------
    dict
        ``{channel: {"gamma", "method", "feedthrough", "reason", "n_states", "time_s",
        "conditions"}}`` (only the requested channels present in the problem).
    """
    problem = config.problem()
    out = {}
    for ch, plant in zip(problem.channels, problem.channel_plants()):
        if ch.name not in channels:
            continue
        b = gamma_full_modal(plant, conditions=tuple(conditions), time_limit=time_limit,
                             threads=threads, attempt_singular=attempt_singular)
        out[ch.name] = {"gamma": b.gamma, "method": b.details["method"],
                        "feedthrough": b.details["feedthrough"], "reason": b.reason,
                        "n_states": plant.system.n_states, "time_s": b.time_s,
                        "trustworthy": bool(b.trustworthy), "upper": b.details["upper"],
                        "conditions": b.details["conditions"]}
    return out


def full_order_bound(design, *, channels: Sequence[str] = ("hub", "tip"),
                     time_limit: float | None = 60.0, conditions: Sequence[str] = (),
                     threads: int | None = 1) -> dict:
    """Controller-independent lower bound of gamma_perf and the optimality gap of a design.

    Parameters
    ----------
    design : StrategyDesign
        From :func:`lmi_codesign.elmo.codesign.design_strategy` (only ``config``,
        ``channels`` and ``gamma_hi`` are used).
    channels, time_limit, conditions, threads
        See :func:`channel_bounds` (``time_limit`` is per channel).

    Returns
    -------
    dict
        The keys of the earlier ``elmo.codesign.full_order_bound`` (removed):
        ``gamma_full`` (the bound, None only if no channel was bounded),
        ``gamma_full_untrusted`` (same value: every reported bound is defensible),
        ``trustworthy``, ``reason``, ``per_channel``, ``gap`` (``gamma_hi / gamma_full - 1``,
        None without a certified ``gamma_hi``), ``time_s``; plus ``method`` (per channel
        method of the binding channel), ``binding_channel``.
    """
    t0 = time.monotonic()
    per = channel_bounds(design.config, channels=channels, time_limit=time_limit,
                         conditions=conditions, threads=threads)
    certified = {c.name: c.gamma_hi for c in getattr(design, "channels", ())
                 if getattr(c, "certified", False) and c.gamma_hi is not None}
    notes = []
    for name, v in per.items():
        hi = certified.get(name)
        if hi is not None and v["gamma"] > hi:
            # a proven contradiction: keep only the feedthrough bound (exact Parrott value)
            notes.append(f"{name}: bound {v['gamma']:.6g} above the certified gamma_hi "
                         f"{hi:.6g}; LMI part discarded")
            v["gamma"], v["method"] = v["feedthrough"], "feedthrough"
        if hi is not None and v["gamma"] > hi:
            notes.append(f"{name}: even the feedthrough bound exceeds the certified gamma_hi")
            v["gamma"], v["trustworthy"] = None, False
    vals = {k: v["gamma"] for k, v in per.items() if v["gamma"] is not None}
    trust = bool(per) and len(vals) == len(per) and all(v["trustworthy"] for v in per.values())
    g = max(vals.values()) if vals else None
    binding = max(vals, key=vals.get) if vals else None
    gap = None
    if trust and g and design.gamma_hi is not None:
        gap = design.gamma_hi / g - 1.0
    reason = "ok" if not notes else "; ".join(notes)
    if not per:
        reason = f"no channel among {list(channels)}"
    return {"gamma_full": g if trust else None, "gamma_full_untrusted": g,
            "trustworthy": trust, "reason": reason, "per_channel": per, "gap": gap,
            "time_s": time.monotonic() - t0,
            "method": per[binding]["method"] if binding else None,
            "binding_channel": binding}

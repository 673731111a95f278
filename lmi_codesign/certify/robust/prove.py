"""Certified gamma bounds over a plant-parameter interval (robust certificates).

A design tuned at one payload mass must hold for the others: this module proves, for a plant
in LFR form with one real parameter ``delta`` (value ``nominal + scale delta``) and a fixed
controller, that **for every parameter value in an interval** the closed loop is stable and
each channel's norm is ``<= gamma_hi``, and that ``gamma_lo <= sup_delta ||T(delta)||_inf``.

Method, per channel (:mod:`.cover`):

1. the interval is covered by as few pieces as possible; on each piece a **dynamic D-G
   multiplier** for the real repeated parameter (Fan, Tits & Doyle, IEEE TAC 36(1), 1991; in
   the factorized IQC form of Megretski & Rantzer, IEEE TAC 42(6), 1997) and a level
   ``gamma`` are found by a frequency-grid SDP (Clarabel through cvxpy) with cutting planes,
   and a storage matrix ``P`` by a Riccati equation (:mod:`.multiplier`);
2. the inequality :func:`.robust.exact.multiplier_holds` is **proven** in ball arithmetic on
   the exact rational loop: it implies well-posedness, stability and the bound for every
   ``delta`` of the piece (theorem in :mod:`.robust.exact` and the docs' robust page);
3. a piece with no proven multiplier falls back to the constant D-scaling of
   :mod:`.dscale`, and is split in two when neither proves it (or when its bound is far
   above the sampled norms and the binding level);
4. lower bound: the closed loop at the sampled parameter value with the largest norm is formed
   exactly and ``||T(j omega) v|| / ||v||`` enclosed in ball arithmetic.

Soundness rests on the verified inequalities only; every floating-point step just picks
candidates. The file written by :class:`RobustCertificate` is re-checked by
:mod:`.robust.verify`, which re-derives the loop from the plant and controller data.
"""

from __future__ import annotations

import logging
import math
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ...errors import CertificationError, ChannelError
from ...channel_plants import channel_lfr_blocks
from ...plants import Plant
from ...systems import System
from .. import exact
from . import exact as rx
from ..certificate import controller_blocks
from ..verify_data import plant_digest
from .cover import Nominal, robust_channel
from .result import (ROBUST_FORMAT, LowerSample, RobustCertificate, RobustChannel,
                     RobustOptions, RobustPiece)

__all__ = ["RobustOptions", "RobustPiece", "LowerSample", "RobustChannel", "RobustCertificate",
           "certify_robust", "lfr_blocks", "parameter_loops", "ROBUST_FORMAT"]

log = logging.getLogger(__name__)


# ---------------------------------------------------------------------- LFR plant data
def lfr_blocks(plant: Plant, parameter: str) -> tuple[dict[str, Any], int]:
    """HIFOO blocks of ``plant`` with the parameter channel first in ``w`` and ``z``.

    Returns ``(blocks, k)``. The plant must have exactly this one parameter (close the others
    with :meth:`~lmi_codesign.plants.Plant.with_parameters` first). The same extraction as
    :func:`lmi_codesign.channel_plants.channel_lfr_blocks` (which ``lmi-codesign verify --plant`` uses).
    """
    return channel_lfr_blocks(plant, parameter)


def parameter_loops(plants: Mapping[str, Plant] | Sequence[tuple[str, Plant]],
                    controller: System, parameter: str):
    """Exact closed loops of the channel plants with the parameter channel left open.

    Each plant is first put in physical units (:func:`.robust.exact.physical_lfr`, rounded
    once to floats): those blocks are what a certificate stores and what is proven. The loop
    ``M`` is then derived from them exactly in the normalized ``delta``
    (:func:`.robust.exact.normalized_loop`), as the verifier derives it.

    Returns ``(par, kb, loops, p)``: the parameter's description (name, nominal, scale, unit),
    the controller blocks, one ``(name, M, M_float, k, blocks)`` per channel (``M`` exact,
    parameter channel first; ``blocks`` the physical-unit plant) and the
    :class:`~lmi_codesign.plants.PlantParameter`.
    """
    items = list(plants.items()) if isinstance(plants, Mapping) else list(plants)
    if not items:
        raise ChannelError("robust certificate: expected at least one channel plant")
    kb = controller_blocks(controller)
    par = p0 = None
    loops = []
    for cname, plant in items:
        blocks, k = lfr_blocks(plant, parameter)
        p = plant.parameter(parameter)
        if par is None:
            par = {"name": p.name, "nominal": float(p.nominal), "scale": float(p.scale),
                   "unit": p.unit}
            p0 = p
        elif (p.nominal, p.scale, p.unit) != (par["nominal"], par["scale"], par["unit"]):
            raise ChannelError(f"robust certificate: parameter {parameter!r} differs between "
                               f"channel plants (channel {cname!r})")
        try:
            phys = rx.physical_lfr(blocks, k, p.nominal, p.scale)
        except ZeroDivisionError as exc:
            raise CertificationError(f"robust certificate {cname}: the plant is not well posed "
                                     f"at {parameter} = 0 {p.unit}, so it has no LFR in "
                                     "physical units") from exc
        phys.update({x: blocks[x] for x in ("w", "u", "z", "y", "name")})
        K = exact.expand_controller(kb["a"], kb["b"], kb["c"], kb["d"], kb["inputs"],
                                    kb["outputs"], blocks["y"], blocks["u"])
        try:
            M = rx.normalized_loop(exact.closed_loop_exact(phys, K), k, p.nominal, p.scale)
        except ZeroDivisionError as exc:
            raise CertificationError(f"robust certificate {cname}: the loop is not well posed")\
                from exc
        Mf = tuple(exact.fmpq_to_float(X) for X in M)
        loops.append((cname, M, Mf, k, phys))
    return par, kb, loops, p0


def _declared(loops, requirements: Sequence[str] | None, target: float | None) -> list[str]:
    """The channel names, checked against the declared requirement set and the target."""
    names = [c[0] for c in loops]
    if len(set(names)) != len(names) or (requirements is not None
                                         and sorted(requirements) != sorted(names)):
        raise ChannelError(f"robust certificate: the channel plants {names} are not the "
                           f"declared requirement set "
                           f"{names if requirements is None else list(requirements)}")
    if target is not None and not (math.isfinite(target) and target > 0):
        raise ChannelError(f"robust certificate: expected a positive finite target, found "
                           f"{target!r}")
    return names


def _reusable(reuse: RobustCertificate | None, kb: dict, d_lo: float, d_hi: float,
              target: float | None) -> dict:
    """The channels of ``reuse`` that can be kept (by name): certified, meeting ``target``."""
    if reuse is None:
        return {}
    same_k = set(reuse.controller) == set(kb) and all(
        np.array_equal(reuse.controller[x], kb[x]) if isinstance(kb[x], np.ndarray) else
        reuse.controller[x] == kb[x] for x in kb)
    if not same_k or any((c.lo, c.hi) != (d_lo, d_hi) for c in reuse.channels):
        raise ChannelError("robust certificate: the certificate to reuse is of another "
                           "controller or parameter interval")
    return {c.name: c for c in reuse.channels if c.certified and
            (target is None or c.gamma_hi <= target)}


def _same_plant(channel: RobustChannel | None, blocks: dict, k: int) -> bool:
    """True when ``channel`` was proven for exactly these physical plant blocks."""
    return channel is not None and channel.k == k and \
        plant_digest(channel.plant) == plant_digest(blocks)


def _metadata(opts: RobustOptions) -> dict[str, Any]:
    """The certificate's provenance (method and options; outside the claims)."""
    return {"method": ("verified covering by D-G multiplier inequalities (constant "
                       "D-scaling where none is proven)" if opts.method == "dg-multiplier" else
                       "verified covering by constant-D-scaled robust bounded-real "
                       "inequalities") + " (lmi_codesign.certify.robust)",
            "options": {"method": opts.method, "orders": list(opts.orders),
                        "max_pieces": opts.max_pieces, "split_tol": opts.split_tol,
                        "certify_rtol": opts.certify_rtol, "margin": opts.margin}}


def _levels(loops, samplers, limit_channels, opts: RobustOptions,
            target: float | None) -> tuple[set, dict]:
    """The limit channels and the levels below which no channel needs refining: the largest
    sampled nominal norm of the performance channels (key False) and of the limits (True, at
    least each limit's own level), capped by ``target``."""
    floors = dict(limit_channels) if isinstance(limit_channels, Mapping) else {}
    limits = set(limit_channels)
    unknown = limits - {c[0] for c in loops}
    if unknown:
        raise ChannelError(f"robust certificate: limit channels {sorted(unknown)} are not "
                           f"among the channel plants {[c[0] for c in loops]}")

    def level_of(group: bool) -> float:
        norms = [v[0] for (cname, *_), f in zip(loops, samplers) if (cname in limits) == group
                 for v in f.samples.values()]
        return max([v for v in norms if math.isfinite(v)], default=0.0) * (1.0 + opts.split_tol)

    levels = {False: level_of(False),
              True: max([level_of(True)] + [float(v) for v in floors.values()])}
    if target is not None:   # a bound above the target is refined even when near the samples
        # (the level here; robust_channel also splits a piece above the target itself)
        levels = {g: min(v, float(target)) for g, v in levels.items()}
    return limits, levels


def certify_robust(plants: Mapping[str, Plant] | Sequence[tuple[str, Plant]],
                   controller: System, parameter: str, value_range: tuple[float, float], *,
                   options: RobustOptions | None = None, name: str = "",
                   limit_channels: Sequence[str] | Mapping[str, float] = (),
                   requirements: Sequence[str] | None = None, target: float | None = None,
                   reuse: RobustCertificate | None = None,
                   progress: Callable[[str], None] | None = None) -> RobustCertificate:
    """Prove channel bounds of ``controller`` for every parameter value in ``value_range``.

    Parameters
    ----------
    plants : mapping or sequence of (name, Plant)
        Channel plants, each with exactly the parameter ``parameter`` open (its ``w_delta`` /
        ``z_delta`` channels) and the controller's signals among ``u`` / ``y``.
    controller : System
        Fixed controller (it must not read or drive the parameter channel).
    parameter : str
    value_range : (float, float)
        Physical interval, inside the parameter's declared range.
    options : RobustOptions, optional
    limit_channels : sequence of str, or mapping of str to float
        Channels that are hard limits (e.g. actuator voltages): they get their own binding
        level (the largest sampled norm among them) instead of the performance channels', so
        that a loose bound on a limit is refined even when the performance is much larger.
        A mapping also gives each limit's own level (e.g. 1 for a channel normalized by its
        limit): bounds below it are not refined for tightness.
    requirements : sequence of str, optional
        The declared requirement set the certificate is about (default: the channel plants'
        names); the channel plants must be exactly these channels.
    target : float, optional
        A level every channel must meet (max-parameter certificates): the certificate states
        it, and can only be written when ``gamma_hi <= target``.
    reuse : RobustCertificate, optional
        An earlier certificate of the same controller over the same interval (e.g. the first
        covering of a candidate retried with finer options): each of its certified channels
        whose plant blocks are the ones derived here, and whose bound meets ``target`` when
        one is given, is kept as it is instead of being covered again. A certificate of
        another controller or interval is refused (named error).
    progress : callable, optional
        Receives one line per piece.

    Returns
    -------
    RobustCertificate
    """
    opts = options or RobustOptions()
    say = progress or (lambda msg: log.info(msg))
    par, kb, loops, p = parameter_loops(plants, controller, parameter)
    names = _declared(loops, requirements, target)
    lo, hi = (float(v) for v in value_range)
    if not lo <= hi:
        raise ChannelError(f"robust certificate: expected value_range lo <= hi, found "
                           f"{value_range}")
    p.to_delta(lo), p.to_delta(hi)   # inside the declared range (else a named error)
    d_lo, d_hi = rx.delta_cover(p.nominal, p.scale, lo, hi)
    # the level below which no channel needs refining: the largest sampled nominal norm
    samplers = [Nominal(Mf, k) for _, _, Mf, k, _ in loops]
    for f in samplers:   # where the sup over the interval is (for the lower bound)
        f.refine(d_lo, d_hi)
    limits, levels = _levels(loops, samplers, limit_channels, opts, target)
    kept = _reusable(reuse, kb, d_lo, d_hi, target)
    channels = [kept[cname] if _same_plant(kept.get(cname), blocks, k) else
                robust_channel(cname, M, Mf, k, d_lo, d_hi, opts, say, blocks,
                               levels[cname in limits], f, target)
                for (cname, M, Mf, k, blocks), f in zip(loops, samplers)]
    meta = _metadata(opts)
    sources = dict(plants.items()) if isinstance(plants, Mapping) else dict(plants)
    return RobustCertificate(par, tuple(channels), kb, name, meta,
                             tuple(n for n in names if n in limits),
                             None if target is None else float(target), sources)

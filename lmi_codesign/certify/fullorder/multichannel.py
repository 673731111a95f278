"""The certified bracket ``L <= inf_K max_j ||T_{w_j -> z_j}(K)||_inf <= U`` for several channels.

The channels are ``(z_j, w_j)`` blocks of *one* closed loop ``F_l(P, K)`` (the form of
:func:`lmi_codesign.certify.limits.prove.plant_channels`, and of
:func:`lmi_codesign.synthesis.bounds.limits_problem.combined_plant` for a tuning problem's
weighted channels): one plant, every channel seen through all of the controller's
measurements ``y`` and controls ``u``.

* ``L = max_j L_j``, ``L_j`` the certified full-order lower bound
  (:func:`.lower.certified_lower`, a verified Farkas certificate) of the plant restricted to
  ``(w_j, z_j)`` with all of ``u`` and ``y``. It is a lower bound of the max: every
  stabilizing controller ``K`` of any order has ``max_i ||T_i(K)|| >= ||T_j(K)|| >= L_j`` for
  each ``j``. ``binding`` names the channel whose ``L_j`` is ``L``.
* ``U`` = the certified ``max_j ||T_j(K)||`` of one full-order controller ``K``, each channel's
  closed loop certified by :func:`lmi_codesign.certify.certify` (``U`` is the largest proven
  ``gamma_hi``; never a solver's value). ``K`` comes from the common-Lyapunov multi-objective
  LMI (:mod:`.multichannel_lmi`) at the levels ``g0 (1 + r)``, ``r`` in
  :data:`UPPER_STEPS`, ``g0`` the LMI's float minimum; where that certifies nothing (or
  ``fallback="always"``) from the single-channel full-order construction on the *stacked*
  plant (every channel ``w`` to every channel ``z``; :func:`.controller.certified_upper`),
  whose norm bounds every channel's from above since each ``T_j`` is a block of the stacked
  closed loop -- the max is certified channel by channel all the same. A ``refine`` hook (for
  example :func:`lmi_codesign.synthesis.bounds.multichannel_upper.refined_multichannel`) may
  lower ``U`` further; ``L`` never changes.

Budgets: ``time_limit`` (seconds per solve, passed to the solver) and ``budget_s`` (CPU seconds
for the search of ``U``: no new level is started past it), ``max_levels`` (levels per route).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from ...errors import OptionError
from ...errors import ChannelError, CertificationError
from ...plants import Plant
from ...systems import System
from ..certificate import Certificate, certify, plant_blocks
from ..limits.prove import plant_channels
from . import controller as fc
from . import multichannel_lmi as ml
from .lower import FullOrderLower, certified_lower

__all__ = ["ChannelLower", "MultiChannelUpper", "MultiChannelBracket", "multichannel_bracket",
           "channel_plants", "certify_max", "UPPER_STEPS", "FALLBACK_MODES"]

#: Relative steps above the LMI's float minimum at which a controller is built, in order.
UPPER_STEPS = (1e-3, 5e-3, 2e-2, 0.1, 0.5)
#: ``fallback``: the stacked construction only where the common-Lyapunov one certified
#: nothing ("auto"), always beside it ("always"), or never ("never").
FALLBACK_MODES = ("auto", "always", "never")


@dataclass(frozen=True)
class ChannelLower:
    """One channel's certified full-order lower bound.

    Attributes
    ----------
    name : str
    z, w : tuple of str
        The channel's performance outputs and disturbances.
    L : float or None
        Certified: every stabilizing controller has ``||T_{w -> z}||_inf >= L`` (None: not
        proven; ``lower.reason`` says why).
    lower : FullOrderLower
        The search and its certificate (``lower.document``, verified before it was issued).
    """

    name: str
    z: tuple[str, ...]
    w: tuple[str, ...]
    L: float | None
    lower: FullOrderLower


@dataclass(frozen=True)
class MultiChannelUpper:
    """A full-order controller and the certified norm of each of its channels.

    Attributes
    ----------
    gamma_hi : float or None
        ``max_j`` of the proven channel norms (None unless every channel is certified).
    controller : System or None
    certificates : tuple of (str, Certificate)
        Each channel's closed-loop certificate, by channel name.
    per_channel : tuple of (str, float or None)
        Each channel's proven ``gamma_hi``.
    method : str
        "common-Lyapunov LMI", "stacked plant" or a refinement's name.
    level : float or None
        The LMI level the controller was built at (original units).
    gain : float or None
        Largest entry of the controller matrices (scaled plant).
    reason : str
    time_s : float
        CPU seconds.
    levels : int
        Levels tried by its route (set by the level search).
    """

    gamma_hi: float | None
    controller: System | None
    certificates: tuple = ()
    per_channel: tuple = ()
    method: str = ""
    level: float | None = None
    gain: float | None = None
    reason: str = "ok"
    time_s: float = 0.0
    levels: int = 0


@dataclass(frozen=True)
class MultiChannelBracket:
    """``L <= inf_K max_j ||T_j(K)||_inf <= U``, both sides certified (module docstring).

    Attributes
    ----------
    lo, hi : float or None
        ``L`` and ``U`` (None: not proven).
    channels : tuple of ChannelLower
        ``L_j`` per channel, with its certificate.
    binding : str or None
        The channel whose ``L_j`` proves ``L``.
    upper : MultiChannelUpper or None
        The controller behind ``U`` and its per-channel certificates.
    tried : tuple of MultiChannelUpper
        The best result of every route tried (common-Lyapunov, stacked), for the record.
    order : int
        The controller's order (the plant's states).
    lower_method, upper_method : str
    notes : tuple of str
    time_lower_s, time_upper_s : float
        CPU seconds.
    lo_fullorder : float or None
        ``max_j L_j`` (the full-order side of ``L``).
    lo_frequency_wise : float or None
        The caller's frequency-wise limit of the channels, when given (the other side).
    """

    lo: float | None
    hi: float | None
    channels: tuple[ChannelLower, ...]
    binding: str | None
    upper: MultiChannelUpper | None
    tried: tuple[MultiChannelUpper, ...] = ()
    order: int = 0
    lower_method: str = ""
    upper_method: str = ""
    notes: tuple[str, ...] = field(default_factory=tuple)
    time_lower_s: float = 0.0
    time_upper_s: float = 0.0
    lo_fullorder: float | None = None
    lo_frequency_wise: float | None = None

    @property
    def ratio(self) -> float | None:
        """``U / L`` (None unless both are proven)."""
        if self.lo is None or self.hi is None or self.lo <= 0:
            return None
        return self.hi / self.lo

    @property
    def controller(self) -> System | None:
        return None if self.upper is None else self.upper.controller

    @property
    def lower_certificates(self) -> dict[str, dict]:
        """The issued full-order certificates, by channel name (proven channels only)."""
        return {c.name: c.lower.document for c in self.channels if c.L is not None}

    @property
    def upper_certificates(self) -> dict[str, Certificate]:
        """The controller's closed-loop certificates, by channel name."""
        return {} if self.upper is None else dict(self.upper.certificates)


# ---------------------------------------------------------------------- channels
def channel_plants(plant: Plant, channels: Any) -> list[tuple[str, Plant]]:
    """Each channel's plant: ``plant`` restricted to ``(w_j, z_j)`` with all ``u`` and ``y``.

    ``channels`` as :func:`lmi_codesign.certify.limits.prove.plant_channels` reads it (None: one
    channel, every ``w`` to every ``z``); its errors name the channel.
    """
    out = []
    for name, zi, wi in plant_channels(plant, channels):
        sub = plant.select(w=[plant.w[i] for i in wi], z=[plant.z[i] for i in zi])
        out.append((name, sub))
    return out


def _stacked(plant: Plant, chans: list[tuple[str, Plant]]) -> Plant:
    """Every channel's ``w`` to every channel's ``z`` (in the plant's order, each once)."""
    ws = {s for _, p in chans for s in p.w}
    zs = {s for _, p in chans for s in p.z}
    return plant.select(w=[s for s in plant.w if s in ws], z=[s for s in plant.z if s in zs])


def certify_max(chans: Sequence[tuple[str, Plant]], controller: System, *,
                method: str = "", level: float | None = None, gain: float | None = None,
                t0: float | None = None) -> MultiChannelUpper:
    """Certify ``controller`` on every channel plant; ``gamma_hi`` is the largest proven norm
    (None unless every channel is certified; ``reason`` names the first that is not)."""
    t0 = time.process_time() if t0 is None else t0
    certs, per, why = [], [], "ok"
    for name, p in chans:
        try:
            c = certify(p, controller)
        except CertificationError as exc:
            per.append((name, None))
            why = why if why != "ok" else f"channel {name!r}: {exc}"
            continue
        certs.append((name, c))
        per.append((name, float(c.gamma_hi) if c.certified else None))
        if not c.certified and why == "ok":
            why = f"channel {name!r} not certified: {c.bound.reason}"
    ok = why == "ok" and all(g is not None for _, g in per)
    hi = max(g for _, g in per) if ok else None
    return MultiChannelUpper(hi, controller, tuple(certs), tuple(per), method, level, gain, why,
                             time.process_time() - t0)


# ---------------------------------------------------------------------- L
def _lowers(chans: list[tuple[str, Plant]], solver: str, time_limit: float | None
            ) -> tuple[ChannelLower, ...]:
    out = []
    for name, p in chans:
        lo = certified_lower(p, solver=solver, time_limit=time_limit)
        out.append(ChannelLower(name, tuple(p.z), tuple(p.w), lo.level, lo))
    return tuple(out)


# ---------------------------------------------------------------------- U
def _better(best: MultiChannelUpper | None, new: MultiChannelUpper) -> MultiChannelUpper:
    if new.gamma_hi is None:
        return best if best is not None else new
    if best is None or best.gamma_hi is None or new.gamma_hi < best.gamma_hi:
        return new
    return best


def _over_levels(base: float, build: Callable[[float], MultiChannelUpper], max_levels: int,
                 deadline: float | None) -> MultiChannelUpper | None:
    """The smallest certified max over the levels ``base (1 + r)`` (:data:`UPPER_STEPS`),
    within the level count and the CPU deadline. Every level is tried: a channel's certified
    norm can lie well below the common level, and not monotonically in it (AC15 with its
    ``w`` split: 14.05 at ``r = 5e-3``, 12.91 at ``r = 0.1``)."""
    best, count = None, 0
    for step in UPPER_STEPS[:max_levels]:
        if deadline is not None and best is not None and time.process_time() > deadline:
            break
        best = _better(best, build(base * (1 + step)))
        count += 1
    return None if best is None else dataclasses.replace(best, levels=count)


def _common_route(plant: Plant, chans, solver, time_limit, max_levels, deadline
                  ) -> tuple[MultiChannelUpper | None, str | None]:
    """The common-Lyapunov controller: ``(best result, note)``."""
    t0 = time.process_time()
    st = _stacked(plant, chans)
    pb = plant_blocks(st)
    idx = [([st.w.index(s) for s in p.w], [st.z.index(s) for s in p.z]) for _, p in chans]
    sc = ml.scaled_channels(pb, idx)
    g0, status = ml.min_level(sc, solver=solver, time_limit=time_limit)
    if g0 is None or not g0 > 0:
        return (MultiChannelUpper(None, None, method="common-Lyapunov LMI",
                                  reason=f"common-Lyapunov LMI not solved ({status})",
                                  time_s=time.process_time() - t0),
                f"common-Lyapunov LMI not solved ({status})")

    def build(level: float) -> MultiChannelUpper:
        t1 = time.process_time()
        last = None
        for kappa in ml.COUPLING_KAPPAS:
            K, gain, why = ml.controller_at(sc, pb, level, solver=solver,
                                            time_limit=time_limit, kappa=kappa)
            if K is None:
                last = MultiChannelUpper(None, None, method="common-Lyapunov LMI",
                                         level=level, reason=why,
                                         time_s=time.process_time() - t1)
                continue
            last = certify_max(chans, K, method="common-Lyapunov LMI", level=level,
                               gain=gain, t0=t1)
            if last.gamma_hi is not None:
                break
        return last

    return _over_levels(g0, build, max_levels, deadline), None


def _stacked_route(plant: Plant, chans, solver, time_limit, max_levels, deadline
                   ) -> MultiChannelUpper | None:
    """The single-channel full-order controller of the stacked plant, certified per channel."""
    st = _stacked(plant, chans)
    data = fc.setup(st)
    g0 = fc.primal_level(st, solver=solver, time_limit=time_limit, data=data)
    if g0 is None or not g0 > 0:
        return MultiChannelUpper(None, None, method="stacked plant",
                                 reason="stacked plant: primal LMIs not solved")

    def build(level: float) -> MultiChannelUpper:
        t1 = time.process_time()
        last = None
        for route in ("elimination", "linearized"):
            last = fc.certified_upper(st, level, solver=solver, time_limit=time_limit,
                                      route=route, data=data)
            if last.gamma_hi is not None:
                break
        if last.controller is None or last.gamma_hi is None:
            return MultiChannelUpper(None, None, method="stacked plant", level=level,
                                     reason=f"stacked plant: {last.reason}",
                                     time_s=time.process_time() - t1)
        return certify_max(chans, last.controller, method="stacked plant", level=level,
                           gain=last.gain, t0=t1)

    return _over_levels(g0, build, max_levels, deadline)


def _check_options(fallback: str, max_levels: int, budget_s: float | None) -> None:
    if fallback not in FALLBACK_MODES:
        raise OptionError(f"multichannel_bracket: expected fallback in {FALLBACK_MODES}, "
                         f"found {fallback!r}")
    if not (isinstance(max_levels, int) and 1 <= max_levels <= len(UPPER_STEPS)):
        raise OptionError(f"multichannel_bracket: expected max_levels in 1..{len(UPPER_STEPS)}, "
                         f"found {max_levels!r}")
    if budget_s is not None and not budget_s > 0:
        raise OptionError(f"multichannel_bracket: expected budget_s > 0 (CPU seconds), found "
                         f"{budget_s!r}")


def _upper(plant, chans, solver, time_limit, max_levels, budget_s, fallback):
    """``(best, tried, notes)`` over the routes (module docstring)."""
    deadline = None if budget_s is None else time.process_time() + budget_s
    tried, notes = [], []
    best = None
    com, note = _common_route(plant, chans, solver, time_limit, max_levels, deadline)
    if note:
        notes.append(note)
    if com is not None:
        tried.append(com)
        best = _better(best, com)
    want = fallback == "always" or (fallback == "auto" and (best is None
                                                            or best.gamma_hi is None))
    if want and not (deadline is not None and time.process_time() > deadline
                     and best is not None and best.gamma_hi is not None):
        stk = _stacked_route(plant, chans, solver, time_limit, max_levels, deadline)
        if stk is not None:
            tried.append(stk)
            if best is None or best.gamma_hi is None:
                notes.append("U from the stacked-plant fallback (the common-Lyapunov route "
                             "certified nothing)" if stk.gamma_hi is not None else
                             f"stacked-plant fallback: {stk.reason}")
            best = _better(best, stk)
    return best, tuple(tried), notes


def _lower_side(lows: tuple[ChannelLower, ...], limit: Any
                ) -> tuple[float | None, float | None, float | None, str | None, str]:
    """``(L, max_j L_j, frequency-wise, binding channel, method)``."""
    proven = [c for c in lows if c.L is not None]
    top = max(proven, key=lambda c: c.L) if proven else None
    fo = None if top is None else top.L
    fw = (float(limit.gamma_lo_any_controller)
          if limit is not None and getattr(limit, "certified", False) else None)
    if fw is not None and (fo is None or fw > fo):
        return fw, fo, fw, None, f"frequency-wise {limit.method} limit of the channels"
    if top is None:
        return None, None, fw, None, ""
    return (fo, fo, fw, top.name, "max over channels of the full-order elimination-LMI "
            f"Farkas bounds (binding: {top.name}, {top.lower.mode})")


def multichannel_bracket(plant: Plant, channels: Any = None, *, solver: str = "CLARABEL",
                         time_limit: float | None = None, budget_s: float | None = None,
                         max_levels: int = len(UPPER_STEPS), upper: bool = True,
                         fallback: str = "auto", limit: Any = None,
                         refine: Callable[[Plant, list, "MultiChannelBracket"],
                                          "MultiChannelBracket"] | None = None
                         ) -> MultiChannelBracket:
    """Certified ``[L, U]`` of ``max_j ||T_j||_inf`` over every controller (module docstring).

    Parameters
    ----------
    plant : Plant
        One plant holding every channel's ``w`` and ``z``.
    channels : mapping or sequence, optional
        ``name -> (z names, w names)`` or ``(name, z names, w names)`` items (as
        :func:`lmi_codesign.certify.limits.prove.plant_channels`); None: one channel.
    solver : str
    time_limit : float, optional
        Wall-clock seconds per SDP solve.
    budget_s : float, optional
        CPU seconds for the search of ``U`` (no new level or route past it; the levels begun
        are finished and certified).
    max_levels : int
        Levels tried per route (at most ``len(UPPER_STEPS)``).
    upper : bool
        Compute ``U`` (else only ``L``).
    fallback : str
        One of :data:`FALLBACK_MODES`.
    limit : PerformanceLimit, optional
        The frequency-wise limit of the same channels
        (:func:`lmi_codesign.certify.limits.prove.performance_limit`); when proven and larger
        than ``max_j L_j`` it is ``L`` (``lower_method`` says so, ``binding`` is then None).
    refine : callable, optional
        ``refine(plant, channel_plants, bracket) -> bracket`` with a smaller certified ``U``
        (the synthesis layer's nonsmooth refinement; this layer cannot import it).

    Raises
    ------
    ChannelError
        Unknown or empty channel signals, duplicate names, a plant without controls or
        measurements.
    ValueError
        An option out of range (the message names it).
    CertificationError
        If a certified ``U`` came out below the certified ``L`` (a certificate would be wrong).
    """
    _check_options(fallback, max_levels, budget_s)
    if not plant.u or not plant.y:
        raise ChannelError(f"plant {plant.name!r}: the full-order bracket needs controls and "
                           f"measurements, found u={list(plant.u)}, y={list(plant.y)}")
    chans = channel_plants(plant, channels)
    t0 = time.process_time()
    lows = _lowers(chans, solver, time_limit)
    tl = time.process_time() - t0
    lo, fo, fw, binding, lower_method = _lower_side(lows, limit)
    notes = [f"L_{c.name} not proven: {c.lower.reason}" for c in lows if c.L is None]
    t1 = time.process_time()
    best, tried = None, ()
    if upper:
        best, tried, more = _upper(plant, chans, solver, time_limit, max_levels, budget_s,
                                   fallback)
        notes += more
        if best is not None and best.gamma_hi is None:
            notes.append(f"U not proven: {best.reason}")
    hi = None if best is None else best.gamma_hi
    upper_method = ("" if hi is None else
                    f"full-order controller ({best.method}), every channel's closed loop "
                    "certified")
    res = MultiChannelBracket(lo, hi, lows, binding, best, tried, plant.n_states, lower_method,
                              upper_method, tuple(notes), tl, time.process_time() - t1, fo, fw)
    if refine is not None and hi is not None:
        res = refine(plant, chans, res)
    if res.lo is not None and res.hi is not None and res.hi < res.lo:
        raise CertificationError(f"{plant.name}: certified U {res.hi!r} below certified L "
                                 f"{res.lo!r}: a certificate is wrong")
    return res

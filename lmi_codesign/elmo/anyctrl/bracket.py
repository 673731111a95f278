"""ELMO's bracket ``[L, U]``: what any controller of a strategy can do, what its structure costs.

For a strategy at a payload mass, every controller that uses the strategy's measurements and
actuators (any order, any structure) and meets the actuator limits has

    ``L <= gamma_performance``, and one such controller reaches ``U``,

both certified. For a structured design ``D`` (certified), the structure and the search cost
at least ``D / U - 1`` (a controller reaching ``U`` exists) and at most ``D / L - 1`` (the
proven gap to the best possible).

``L`` is the larger of two proven lower bounds, and the result says which one proved it and
on which channels:

* the frequency-wise limit of :mod:`lmi_codesign.elmo.limits` (every channel of the requirement
  set for I and II, the templates and the hard channels through the "within the actuator
  limits" argument for III and IV); only a limit that holds for *every internally
  stabilizing controller* is used (not one resting on a structure's integrators);
* per channel, the certified full-order lower bound of :mod:`lmi_codesign.certify.fullorder`
  (elimination-LMI Farkas certificate, checked exactly) of the plant restricted to that
  channel's ``w`` and ``z`` with all the strategy's measurements and controls: a lower bound of
  that channel, hence of the max over the performance channels. On ELMO these certificates do
  not exist in the form the verifier checks, and the result records why, channel by channel:
  the measurements are noise-free (``D21 = 0``, so the coupled and the ``S``-side conditions
  are singular), and with the piezo patches (III, IV) ``D12`` has more columns than the
  channel has outputs (the ``R``-side condition is singular too); on I and II the ``R``-side
  (full-information) condition is regular, but its bound is about 0 -- a controller that sees
  the state and the disturbance can cancel the templates' feedthrough -- and the dual solver
  finds no point (measured).

``U`` is :mod:`.upper`'s certified unstructured controller; the reduced orders are
:mod:`.reduce`'s.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Sequence

from .upper import AnyUpper
from ..strategies import MASS_CHANNEL, ElmoDesignOptions, is_hard, strategy_config

__all__ = ["ChannelLower", "StrategyBracket", "SealedCertificate", "sealed",
           "fullorder_lowers", "verify_upper",
           "verify_limit", "EVERY_CONTROLLER", "REDUCED_RTOL"]

#: The assumption of a limit that holds for every controller (:mod:`lmi_codesign.elmo.limits`).
EVERY_CONTROLLER = "every internally stabilizing controller"
#: A reduced controller is "within reach of U" when its certified value is at most this much
#: above ``U`` (relative): the issue's 5 %.
REDUCED_RTOL = 0.05


@dataclass(frozen=True, eq=False)
class ChannelLower:
    """One channel's full-order lower-bound attempt.

    Attributes
    ----------
    channel : str
    level : float or None
        Proven bound of the channel for every stabilizing controller (None: not proven).
    mode : str or None
        The certificate's mode ("full", "R" or "S").
    reason : str
        Why nothing was proven (the search's reasons), or "ok".
    time_s : float
        CPU seconds.
    lower : FullOrderLower
        The result (its ``document`` is the certificate when proven).
    """

    channel: str
    level: float | None
    mode: str | None
    reason: str
    time_s: float
    lower: object = None

    def to_dict(self) -> dict:
        return {"channel": self.channel, "level": self.level, "mode": self.mode,
                "reason": self.reason, "time_s": self.time_s}


def fullorder_lowers(model, strategy: str, mass: float,
                     options: ElmoDesignOptions | None = None, *,
                     channels: Sequence[str] | None = None,
                     time_limit: float | None = None) -> tuple[ChannelLower, ...]:
    """The full-order bound of every performance channel (or ``channels``) at ``mass``.

    Each channel plant keeps that channel's ``w`` and ``z`` and all the strategy's
    measurements and controls (:meth:`StrategyConfig.problem`'s channel plants).
    """
    from ...certify.fullorder.lower import certified_lower

    opts = replace(options or ElmoDesignOptions(), tune_mass=False, payload_mass=float(mass))
    cfg = strategy_config(strategy, model, opts)
    want = [n for n in cfg.channel_names if not is_hard(n) and n != MASS_CHANNEL] \
        if channels is None else list(channels)
    out = []
    for ch in cfg.problem().channels:
        if ch.name not in want:
            continue
        t0 = time.process_time()
        r = certified_lower(ch.plant, time_limit=time_limit)
        out.append(ChannelLower(ch.name, r.level, r.mode,
                                "ok" if r.level is not None else r.reason,
                                time.process_time() - t0, r))
    return tuple(out)


@dataclass(frozen=True)
class SealedCertificate:
    """A channel certificate as its sealed file text (picklable, unlike the exact data it was
    built from, so that a bracket job's result can return from a worker process).

    Attributes
    ----------
    text : str
        The certificate's JSON text (:meth:`lmi_codesign.certify.certificate.Certificate.
        to_json`).
    """

    text: str

    def to_json(self, indent: int | None = 1) -> str:
        return self.text

    def write(self, path) -> "Path":
        from pathlib import Path

        path = Path(path)
        path.write_text(self.text + "\n", encoding="utf-8")
        return path


def sealed(upper: AnyUpper) -> AnyUpper:
    """``upper`` with every channel certificate replaced by its :class:`SealedCertificate`."""
    return replace(upper, channels=tuple(
        replace(c, certificate=SealedCertificate(c.certificate.to_json()))
        if c.certificate is not None and c.certified else replace(c, certificate=None)
        for c in upper.channels))


def verify_upper(upper: AnyUpper) -> tuple[bool, str]:
    """Re-check every channel certificate of ``U`` with the independent verifier.

    Each certificate is serialized to its file text and read back by the verifier's own
    reader (:func:`lmi_codesign.certify.verify.verify_document`), exactly as
    ``lmi-codesign verify`` would read the file; ``U`` counts only when every one verifies.

    Returns
    -------
    ok : bool
    reason : str
        "verified (k certificates)" or the first rejection.
    """
    from ...certify import format as fmt
    from ...certify.verify import verify_document

    if not upper.certified:
        return False, "U not certified"
    n = 0
    for c in upper.channels:
        if c.certificate is None or not c.certified:
            return False, f"{c.name}: no certificate"
        rep = verify_document(fmt.loads(c.certificate.to_json(), c.name))
        if not rep.verified:
            return False, f"{c.name}: rejected by the verifier ({rep.reason})"
        if not c.hard and (rep.gamma_hi is None or rep.gamma_hi < c.gamma_hi):
            return False, f"{c.name}: the verified bound is not the claimed one"
        n += 1
    return True, f"verified ({n} certificates)"


def verify_limit(limit) -> tuple[bool, str]:
    """Re-check a limit's certificate (a :class:`~.limits.StrategyLimit`) with the independent
    limit verifier, from its file text."""
    import json

    from ...certify.limits.verify import loads_limit, verify_limit_document

    cert = getattr(getattr(limit, "limit", None), "certificate", None)
    if limit is None or not limit.certified or cert is None:
        return False, "no limit certificate"
    rep = verify_limit_document(loads_limit(json.dumps(cert, sort_keys=True), "limit"))
    return (True, "verified") if rep.verified else (False, f"rejected ({rep.reason})")


@dataclass(frozen=True, eq=False)
class StrategyBracket:
    """``[L, U]`` of one strategy at one payload mass, with the reduced-order controllers.

    Only verified certificates count: ``L`` from a limit whose certificate the independent
    limit verifier accepted (or a full-order bound, verified before it is issued), ``U`` from a
    controller every channel certificate of which the independent verifier accepted
    (:func:`verify_upper`).

    Attributes
    ----------
    strategy : str
    mass : float
        Payload mass [kg].
    limit : StrategyLimit or None
        The frequency-wise limit of the limits stage (:mod:`lmi_codesign.elmo.limits`).
    fullorder : tuple of ChannelLower
        The per-channel full-order attempts (empty: not run at this mass).
    upper : AnyUpper or None
        ``U``'s controller (None: not computed at this mass).
    reduced : tuple of AnyUpper
        Certified controllers of smaller orders from ``upper`` (:mod:`.reduce`).
    time_lower_s, time_upper_s : float
        CPU seconds of the two sides (the limit's own time is in ``limit.time_s``).
    limit_all : StrategyLimit or None
        The limit over every performance channel, roll-offs included (strategies with hard
        channels; :func:`lmi_codesign.elmo.limits.strategy_limit` with ``rolloffs=True``).
    checks : dict
        ``{"limit": (ok, reason), "limit_all": ..., "upper": ..., "reduced_<order>": ...}``:
        the verifiers' verdicts (a reduced controller counts only when verified).
    """

    strategy: str
    mass: float
    limit: object
    fullorder: tuple = ()
    upper: AnyUpper | None = None
    reduced: tuple = ()
    time_lower_s: float = 0.0
    time_upper_s: float = 0.0
    limit_all: object = None
    checks: dict = field(default_factory=dict)

    def _ok(self, key: str) -> bool:
        return bool(self.checks.get(key, (False, ""))[0])

    def _lower(self) -> tuple[float | None, str | None, tuple]:
        cands = []
        for key, lim in (("limit", self.limit), ("limit_all", self.limit_all)):
            if lim is not None and lim.certified and self._ok(key) and \
                    getattr(lim.limit, "assumption", EVERY_CONTROLLER) == EVERY_CONTROLLER:
                chans = tuple(getattr(lim.limit, "channels", ()) or ())
                cands.append((float(lim.gamma_lo), f"frequency-wise limit ({lim.scope})",
                              chans))
        for c in self.fullorder:
            if c.level is not None:
                cands.append((float(c.level), f"full-order dual ({c.mode})", (c.channel,)))
        if not cands:
            return None, None, ()
        return max(cands, key=lambda c: c[0])

    @property
    def lo(self) -> float | None:
        """``L`` (None: nothing proven)."""
        return self._lower()[0]

    @property
    def lower_method(self) -> str | None:
        return self._lower()[1]

    @property
    def lower_channels(self) -> tuple:
        """The channels of the bound that proved ``L``."""
        return self._lower()[2]

    @property
    def hi(self) -> float | None:
        """``U`` (None: not computed, not certified or not verified)."""
        if self.upper is None or not self._ok("upper"):
            return None
        return self.upper.gamma_hi

    @property
    def order(self) -> int | None:
        return None if self.hi is None else self.upper.order

    @property
    def ratio(self) -> float | None:
        """``U / L``."""
        lo, hi = self.lo, self.hi
        return None if (lo is None or hi is None or lo <= 0) else hi / lo

    def smallest_within(self, rtol: float = REDUCED_RTOL) -> AnyUpper | None:
        """The certified controller of least order with value ``<= (1 + rtol) U``."""
        if self.hi is None:
            return None
        ok = [u for u in (self.upper,) + tuple(u for u in self.reduced
                                               if self._ok(f"reduced_{u.order}"))
              if u.certified and u.gamma_hi <= (1.0 + rtol) * self.hi]
        return min(ok, key=lambda u: (u.order, u.gamma_hi)) if ok else None

    def to_dict(self, certificates: dict | None = None) -> dict:
        """The summary member ``any_controller`` of this strategy and mass."""
        small = self.smallest_within()
        return {"mass_kg": self.mass, "lo": self.lo, "hi": self.hi,
                "certificates": dict(certificates or {}), "order": self.order,
                "ratio": self.ratio, "lower_method": self.lower_method,
                "lower_channels": list(self.lower_channels),
                "upper_method": None if self.upper is None else
                "certified unstructured controller (every sensor to every actuator), "
                + self.upper.origin,
                "upper_hard_hi": None if self.upper is None else self.upper.hard_hi,
                "checks": {k: {"verified": bool(v[0]), "reason": v[1]}
                           for k, v in self.checks.items()},
                "fullorder": [c.to_dict() for c in self.fullorder],
                "reduced": [u.to_dict() for u in self.reduced],
                "smallest_within_5pct": None if small is None else
                {"order": small.order, "gamma_hi": small.gamma_hi},
                "time_lower_s": self.time_lower_s, "time_upper_s": self.time_upper_s}

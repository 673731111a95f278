"""Robust certification of an ELMO design over a payload-mass interval, and its max payload mass.

A design is tuned at one mass (the co-designed value, or a Pareto grid mass); this module proves
its channels for **every** mass of an interval (default: the model's whole range, [60, 70] kg)
with :func:`lmi_codesign.certify.robust.prove.certify_robust`: the channel plants keep the
payload-mass LFR channel open (the model's exact LFR in the mass, see
:mod:`lmi_codesign.models.elmo`), the controller ``C(s)`` is the design's without the mass
``delta`` block, and each channel is bounded by D-G multiplier certificates for the real
repeated mass parameter (docs' robust page). The result is a certified interval for
``sup_Mt gamma_perf(Mt)``; the mass-maximization channel ``W_Delta`` (which only measures where
the tuned ``delta`` sits) is not part of it, and channels that are hard limits (names starting
with ``voltage`` or ``torque``) are certified too but reported apart from the performance.

Entry points for the pipeline: :func:`robust_mass_report` (certificate over a range, verified,
written, summarized: ``summary.json``'s ``robust``) and :func:`max_payload_mass` (the largest
``M*`` such that one certificate proves gamma_perf ``<= target`` on ``[60, M*]``:
``max_payload_mass_certified``).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Sequence

from ..certify.robust import RobustCertificate, RobustOptions, certify_robust
from ..certify.robust.max import MaxParameterResult, certified_max_parameter
from ..certify.robust.verify import verify_robust_document
from ..errors import CertificationError, StructureError
from ..channel_plants import channel_lfr_blocks, write_channel_plants
from ..plants import Plant
from ..systems import System
from .strategies import strategy_config

__all__ = ["robust_mass_certificate", "mass_channel_plants", "RobustMassReport",
           "robust_mass_report", "MaxMassReport", "max_payload_mass", "is_limit_channel",
           "LIMIT_PREFIXES", "LIMIT_LEVEL", "write_verified", "plant_set_path",
           "mass_requirements"]

#: Requirements that are not closed-loop performance channels of the mass.
_NOT_PERFORMANCE = ("max_payload_mass",)
#: Channel names that are hard limits (actuator voltages, hub torque), not performance.
LIMIT_PREFIXES = ("voltage", "torque")
#: The limit channels are normalized by their limit: 1 means at the limit, and a bound below
#: it is not refined for tightness.
LIMIT_LEVEL = 1.0


def is_limit_channel(name: str) -> bool:
    """True for a hard-limit channel (``voltage[1]``, ``torque``, ...)."""
    return str(name).startswith(LIMIT_PREFIXES)


def mass_channel_plants(design) -> dict[str, Plant]:
    """The performance channel plants of ``design``'s strategy, payload-mass channel open.

    The weights are those of the design's options (same template, same roll-off scaling);
    only the mass is turned from a fixed value or a tuned gain into the LFR parameter.
    """
    return _mass_channels(design)[0]


def mass_requirements(design) -> tuple[str, ...]:
    """The strategy's declared requirement set of a robust certificate: every closed-loop
    channel of its problem (hard limits included, the mass channel ``max_payload_mass``
    excluded), in the problem's order."""
    return _mass_channels(design)[1]


def _mass_channels(design) -> tuple[dict[str, Plant], tuple[str, ...]]:
    """``(plants, declared names)`` of :func:`mass_channel_plants` / :func:`mass_requirements`."""
    cfg = design.config
    # (a robust co-design's copies at several masses are one channel each here: the LFR)
    open_cfg = strategy_config(cfg.strategy, cfg.model,
                               replace(cfg.options, tune_mass=True, robust_masses=()))
    problem = open_cfg.problem()
    param = cfg.model.parameter
    out = {}
    for ch, plant in zip(problem.channels, problem.channel_plants()):
        if ch.name in _NOT_PERFORMANCE:
            continue
        u = tuple(n for n in plant.u if n not in param.inputs)
        y = tuple(n for n in plant.y if n not in param.outputs)
        if len(u) + len(param.inputs) != len(plant.u) or \
                len(y) + len(param.outputs) != len(plant.y):
            raise StructureError(f"ELMO robust: channel {ch.name!r} does not expose the mass "
                                 f"channels {param.inputs} -> {param.outputs} as u/y")
        out[ch.name] = Plant(plant.system, plant.w, u, plant.z, y, param.inputs,
                             param.outputs, (param,), {"strategy": cfg.strategy})
    declared = tuple(ch.name for ch in problem.channels if ch.name not in _NOT_PERFORMANCE)
    return out, declared


def robust_mass_certificate(design, mass_range: tuple[float, float] | None = None, *,
                            options: RobustOptions | None = None,
                            progress: Callable[[str], None] | None = None
                            ) -> RobustCertificate:
    """Certified bound of ``design``'s gamma_perf channels for every mass in ``mass_range``.

    Parameters
    ----------
    design : StrategyDesign
        From :func:`lmi_codesign.elmo.codesign.design_strategy` (full model).
    mass_range : (float, float), optional
        Masses [kg]; default the model's range.
    options : RobustOptions, optional
    progress : callable, optional

    Returns
    -------
    RobustCertificate
        ``gamma_hi`` holds for every mass in the range (when ``certified``).
    """
    cfg = design.config
    rng = mass_range or tuple(cfg.model.config.mass_range)
    param = cfg.model.parameter
    C = _controller(design)
    plants, declared = _mass_channels(design)
    return certify_robust(plants, C, param.name, rng, options=options,
                          limit_channels={n: LIMIT_LEVEL for n in plants if is_limit_channel(n)},
                          requirements=declared,
                          name=f"ELMO strategy {design.strategy}: payload mass "
                               f"[{rng[0]}, {rng[1]}] kg",
                          progress=progress)


def _controller(design) -> System:
    """The design's controller without the mass ``delta`` block."""
    param = design.config.model.parameter
    K = design.controller
    keep_in = [n for n in K.inputs if n not in param.outputs]
    keep_out = [n for n in K.outputs if n not in param.inputs]
    return K.subsystem(keep_in, keep_out, name=f"C_{design.strategy}")


def plant_set_path(path: str | Path) -> Path:
    """Where the channel plant set of the certificate ``path`` is written:
    ``<stem>.plants.json`` next to it."""
    path = Path(path)
    return path.with_name(path.stem + ".plants.json")


def write_verified(rc: RobustCertificate, path: str | Path) -> Path:
    """Verify the certificate document independently, then write it (raises if rejected).

    The verifier also checks that the certificate is about the channel plants it was issued
    for (``rc.sources``), and those are written next to it as a channel plant set
    (:func:`plant_set_path`), the file ``lmi-codesign verify CERT --plant SET`` reads.
    """
    doc = rc.to_dict()
    plants = {}
    for name, plant in rc.sources.items():
        blocks, k = channel_lfr_blocks(plant, rc.parameter["name"])
        plants[name] = (blocks, k, rc.parameter)
    rep = verify_robust_document(doc, plants=plants or None)
    if not rep.verified:
        raise CertificationError(f"robust certificate {rc.name!r} rejected by the verifier: "
                                 f"{rep.reason}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    if rc.sources:
        write_channel_plants(rc.sources, plant_set_path(path))
    return path


@dataclass(frozen=True, eq=False)
class RobustMassReport:
    """A strategy's robust certificate over a payload-mass range, summarized.

    ``gamma_lo``/``gamma_hi`` bound ``sup_Mt`` of the performance channels (hard-limit
    channels apart in ``limits``); ``certificate`` is the file path, written only after the
    independent verifier accepted the document.
    """

    strategy: str
    range_kg: tuple
    gamma_lo: float | None
    gamma_hi: float | None
    pieces: int
    multiplier_orders: tuple
    certificate: str | None
    time_s: float
    cpu_s: float
    status: str
    channels: dict = field(default_factory=dict)
    limits: dict = field(default_factory=dict)
    verify_s: float = math.nan
    result: RobustCertificate | None = field(default=None, repr=False)

    @property
    def certified(self) -> bool:
        return self.status == "certified"

    def to_dict(self) -> dict:
        return {"range_kg": list(self.range_kg), "gamma_lo": self.gamma_lo,
                "gamma_hi": self.gamma_hi, "pieces": self.pieces,
                "multiplier_order": list(self.multiplier_orders),
                "certificate": self.certificate, "time_s": self.time_s, "cpu_s": self.cpu_s,
                "verify_s": None if math.isnan(self.verify_s) else self.verify_s,
                "status": self.status, "channels": dict(self.channels),
                "limits": dict(self.limits)}


def _channel_rows(rc: RobustCertificate, limit: bool) -> dict:
    return {c.name: {"gamma_lo": c.gamma_lo, "gamma_hi": c.gamma_hi, "pieces": len(c.pieces),
                     "multiplier_order": list(c.orders), "certified": c.certified}
            for c in rc.channels if is_limit_channel(c.name) == limit}


def robust_mass_report(design, mass_range: tuple[float, float] | None = None, *,
                       path: str | Path | None = None, options: RobustOptions | None = None,
                       progress: Callable[[str], None] | None = None) -> RobustMassReport:
    """:func:`robust_mass_certificate`, verified and (with ``path``) written, summarized.

    Parameters
    ----------
    design : StrategyDesign
    mass_range : (float, float), optional
        Masses [kg]; default the model's range ([60, 70] kg).
    path : str or Path, optional
        Where to write the certificate (only when certified and verified).
    options : RobustOptions, optional
    progress : callable, optional

    Returns
    -------
    RobustMassReport
    """
    t0, c0 = time.monotonic(), time.process_time()
    rc = robust_mass_certificate(design, mass_range, options=options, progress=progress)
    t_issue, c_issue = time.monotonic() - t0, time.process_time() - c0
    perf = [c.name for c in rc.channels if not is_limit_channel(c.name)]
    g_lo, g_hi = rc.bounds(perf)
    file, t_ver = None, math.nan
    if rc.certified:
        status = "certified"
        if path is not None:
            tv = time.monotonic()
            file = str(write_verified(rc, path))
            t_ver = time.monotonic() - tv
    else:
        status = "not certified: " + "; ".join(f"{c.name}: {c.reason}" for c in rc.channels
                                               if not c.certified)
    lo, hi = rc.value_range
    return RobustMassReport(design.strategy, (lo, hi), g_lo, g_hi,
                            sum(len(c.pieces) for c in rc.channels), rc.orders, file, t_issue,
                            c_issue, status, _channel_rows(rc, False), _channel_rows(rc, True),
                            t_ver, rc)


@dataclass(frozen=True, eq=False)
class MaxMassReport:
    """The certified max payload mass of a strategy at a target (``summary.json``'s
    ``max_payload_mass_certified``)."""

    strategy: str
    target: float
    mass_kg: float | None
    bracket: tuple
    bad_status: str
    certificate: str | None
    status: str
    time_s: float
    cpu_s: float
    steps: tuple = ()
    result: MaxParameterResult | None = field(default=None, repr=False)
    statement: str = ""
    refuted_kg: float | None = None

    def to_dict(self) -> dict:
        return {"target": self.target, "mass_kg": self.mass_kg, "bracket": list(self.bracket),
                "bad_status": self.bad_status, "certificate": self.certificate,
                "statement": self.statement, "refuted_kg": self.refuted_kg,
                "status": self.status, "time_s": self.time_s, "cpu_s": self.cpu_s,
                "steps": list(self.steps)}


def max_payload_mass(design, target: float, *, start: float | None = None,
                     limit: float | None = None, channels: Sequence[str] | None = None,
                     steps: int = 6, retries: int = 1, path: str | Path | None = None,
                     options: RobustOptions | None = None,
                     progress: Callable[[str], None] | None = None) -> MaxMassReport:
    """Largest ``M*`` with every performance channel ``<= target`` on ``[start, M*]`` kg.

    One robust certificate over ``[start, M*]`` proves it
    (:func:`lmi_codesign.certify.robust.max.certified_max_parameter`: bisection on ``M*``,
    each candidate proven or refuted by a proven lower bound, a failed one retried with a
    finer covering). The upper end ``first refuted/failed`` is reported with its status: only
    a refuted one misses the target; after a failed one the result is "proven up to M*, not
    proven beyond" (``statement``); ``retries`` is the number of finer coverings of a failed
    candidate before it is taken as the upper end. ``start`` defaults to the model's
    lower mass (60 kg), ``limit`` to its upper one (70 kg), ``channels`` to the performance
    channels (hard limits excluded). With ``path`` the certificate of ``M*`` is written after
    the independent verifier accepted it.
    """
    cfg = design.config
    lo_m, hi_m = (float(v) for v in cfg.model.config.mass_range)
    plants = mass_channel_plants(design)
    names = list(channels) if channels is not None else \
        [n for n in plants if not is_limit_channel(n)]
    res = certified_max_parameter(plants, _controller(design), cfg.model.parameter.name,
                                  lo_m if start is None else float(start), float(target),
                                  limit=hi_m if limit is None else float(limit), channels=names,
                                  steps=steps, retries=retries, options=options,
                                  name=f"ELMO strategy {design.strategy}: max payload mass at "
                                       f"target {target:g}", progress=progress)
    file = None
    if res.certificate is not None and path is not None:
        file = str(write_verified(res.certificate, path))
    return MaxMassReport(design.strategy, float(target), res.value, (res.value, res.bad),
                         res.bad_status, file, res.status, res.time_s, res.cpu_s, res.steps,
                         res, res.statement, res.refuted)

"""Robust certification of an ELMO design over a payload-mass interval.

A design is tuned at one mass (the co-designed value, or a Pareto grid mass); this module proves
its performance channels for **every** mass of an interval (default: the model's whole range,
[60, 70] kg) with :func:`lmi_codesign.certify.robust.certify_robust`: the channel plants keep
the payload-mass LFR channel open (the model's exact LFR in the mass, see
:mod:`lmi_codesign.models.elmo`), the controller ``C(s)`` is the design's without the mass
``delta`` block, and a verified covering of the interval by D-scaled robust bounded-real
inequalities bounds each channel. The result is a certified interval for
``sup_Mt gamma_perf(Mt)`` (the mass-maximization channel ``W_Delta``, which only measures
where the tuned ``delta`` sits, is not part of it).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

from ..certify.robust import RobustCertificate, RobustOptions, certify_robust
from ..errors import StructureError
from ..plants import Plant
from .strategies import strategy_config

__all__ = ["robust_mass_certificate", "mass_channel_plants"]

#: Requirements that are not closed-loop performance channels of the mass.
_NOT_PERFORMANCE = ("max_payload_mass",)


def mass_channel_plants(design) -> dict[str, Plant]:
    """The performance channel plants of ``design``'s strategy, payload-mass channel open.

    The weights are those of the design's options (same template, same roll-off scaling);
    only the mass is turned from a fixed value or a tuned gain into the LFR parameter.
    """
    cfg = design.config
    open_cfg = strategy_config(cfg.strategy, cfg.model, replace(cfg.options, tune_mass=True))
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
    return out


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
    K = design.controller
    keep_in = [n for n in K.inputs if n not in param.outputs]
    keep_out = [n for n in K.outputs if n not in param.inputs]
    C = K.subsystem(keep_in, keep_out, name=f"C_{design.strategy}")
    plants = mass_channel_plants(design)
    return certify_robust(plants, C, param.name, rng, options=options,
                          name=f"ELMO strategy {design.strategy}: payload mass "
                               f"[{rng[0]}, {rng[1]}] kg",
                          progress=progress)

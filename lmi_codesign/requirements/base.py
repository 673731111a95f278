"""Requirements: the base class and the bounds (H-infinity, parameter, roll-off)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..errors import StructureError
from ..plants import Plant
from ..systems import System
from .channels import Channel, channel_plant, points

__all__ = ["Requirement", "HinfBound", "ParameterMaximization", "ControllerRollOff",
           "names", "check_bound"]


# ====================================================================== requirements
class Requirement:
    """Base class: a named requirement producing one or more channels."""

    name: str

    def channels(self, design: Plant, structure: Any) -> tuple[Channel, ...]:
        """The weighted, normalized channels on the design plant."""
        raise NotImplementedError

    def describe(self) -> str:
        return f"{type(self).__name__} {self.name!r}"


def names(value: str | Sequence[str], label: str) -> tuple[str, ...]:
    out = (value,) if isinstance(value, str) else tuple(str(v) for v in value)
    if not out:
        raise StructureError(f"{label}: expected at least one signal name, found none")
    return out


def check_bound(bound: float, label: str) -> float:
    bound = float(bound)
    if not (np.isfinite(bound) and bound > 0):
        raise StructureError(f"{label}: expected a positive finite bound, found {bound}")
    return bound


@dataclass(frozen=True, eq=False)
class HinfBound(Requirement):
    """``|| W_o T(inputs -> outputs) W_i ||_inf <= bound``.

    Parameters
    ----------
    inputs, outputs : sequence of str
        Signal points (see the module docstring).
    bound : float
        The normalization: the channel's gamma is the weighted norm divided by ``bound``.
    input_weight, output_weight : optional
        Stable weights (see :func:`as_weight`).
    name : str
    """

    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    bound: float = 1.0
    input_weight: Any = None
    output_weight: Any = None
    name: str = "hinf"

    def __post_init__(self) -> None:
        object.__setattr__(self, "inputs", names(self.inputs, f"requirement {self.name!r}"))
        object.__setattr__(self, "outputs", names(self.outputs, f"requirement {self.name!r}"))
        object.__setattr__(self, "bound", check_bound(self.bound, f"requirement {self.name!r}"))

    def channels(self, design: Plant, structure: Any) -> tuple[Channel, ...]:
        p = channel_plant(design, self.inputs, self.outputs, requirement=self.name,
                          input_weight=self.input_weight, output_weight=self.output_weight,
                          scale=1.0 / self.bound)
        return (Channel(self.name, self.name, p),)


@dataclass(frozen=True, eq=False)
class ParameterMaximization(Requirement):
    """Drive a tuned plant parameter up (or down): the paper's ``W_Delta`` channel.

    The channel's norm is ``weight * (1 - delta)`` (``maximize=True``) or
    ``weight * (1 + delta)``: 1 at the nominal value for ``weight = 1``, see the module
    docstring. The parameter must be tuned by a
    :class:`~lmi_codesign.tunable.PlantParameterBlock` of the structure.
    """

    parameter: str
    weight: float = 1.0
    maximize: bool = True
    name: str = ""

    def __post_init__(self) -> None:
        if not self.name:
            object.__setattr__(self, "name", f"{'max' if self.maximize else 'min'}_"
                                             f"{self.parameter}")
        w = float(self.weight)
        if not (np.isfinite(w) and w > 0):
            raise StructureError(f"requirement {self.name!r}: expected a positive weight, found "
                                 f"{self.weight}")
        object.__setattr__(self, "weight", w)

    def channels(self, design: Plant, structure: Any) -> tuple[Channel, ...]:
        blocks = [b for b in getattr(structure, "parameter_blocks", ())
                  if b.parameter.name == self.parameter]
        if not blocks:
            tuned = [b.parameter.name for b in getattr(structure, "parameter_blocks", ())]
            raise StructureError(f"requirement {self.name!r}: parameter {self.parameter!r} is "
                                 f"not tuned by the structure (tuned parameters: {tuned}); add "
                                 "a PlantParameterBlock for it")
        blk = blocks[0]
        zin, wout = blk.inputs[0], blk.outputs[0]
        ny, nu = len(design.y), len(design.u)
        sign = -1.0 if self.maximize else 1.0
        D11 = np.array([[self.weight]])
        D12 = np.zeros((1, nu))
        D12[0, design.u.index(wout)] = sign * self.weight
        D21 = np.zeros((ny, 1))
        D21[design.y.index(zin), 0] = 1.0
        w, z = [f"{self.name}:w"], [f"{self.name}:z"]
        system = System(np.zeros((0, 0)), np.zeros((0, 1 + nu)), np.zeros((1 + ny, 0)),
                        np.block([[D11, D12], [D21, np.zeros((ny, nu))]]), w + list(design.u),
                        z + list(design.y), (), f"{design.name}:{self.name}")
        return (Channel(self.name, self.name, Plant(system, w, design.u, z, design.y)),)


@dataclass(frozen=True, eq=False)
class ControllerRollOff(Requirement):
    """Controller roll-off ``|| W_C K S ||_inf <= bound`` (or ``|| W_C K ||`` open loop).

    Parameters
    ----------
    weight : weight (see :func:`as_weight`), typically :func:`highpass_weight`.
    inputs : measurements where the noise enters (default: every measurement that is not a
        plant-parameter channel).
    outputs : controls whose roll-off is bounded (default: every control that is not a plant
        parameter channel).
    closed_loop : bool
        True: the closed-loop transfer from sensor noise to control (always finite for a
        stabilizing controller). False: the controller alone, through a static channel
        (requires a stable controller: an integrator makes it infinite).
    """

    weight: Any
    inputs: tuple[str, ...] | None = None
    outputs: tuple[str, ...] | None = None
    closed_loop: bool = True
    bound: float = 1.0
    name: str = "rolloff"

    def __post_init__(self) -> None:
        object.__setattr__(self, "bound", check_bound(self.bound, f"requirement {self.name!r}"))

    def channels(self, design: Plant, structure: Any) -> tuple[Channel, ...]:
        par_y = {s for b in getattr(structure, "parameter_blocks", ()) for s in b.inputs}
        par_u = {s for b in getattr(structure, "parameter_blocks", ()) for s in b.outputs}
        ins = tuple(self.inputs) if self.inputs is not None else tuple(
            y for y in design.y if y not in par_y)
        outs = tuple(self.outputs) if self.outputs is not None else tuple(
            u for u in design.u if u not in par_u)
        lab = f"requirement {self.name!r}"
        points(design, ins, ("y",), f"{lab}: input (a measurement)")
        points(design, outs, ("u",), f"{lab}: output (a control)")
        if self.closed_loop:
            p = channel_plant(design, ins, outs, requirement=self.name,
                              output_weight=self.weight, scale=1.0 / self.bound)
            return (Channel(self.name, self.name, p),)
        ny, nu = len(design.y), len(design.u)
        D21 = np.zeros((ny, len(ins)))
        for j, nm in enumerate(ins):
            D21[design.y.index(nm), j] = 1.0
        D12 = np.zeros((len(outs), nu))
        for i, nm in enumerate(outs):
            D12[i, design.u.index(nm)] = 1.0
        w = [f"{self.name}:{nm}" for nm in ins]
        z = [f"{self.name}:{nm}" for nm in outs]
        system = System(np.zeros((0, 0)), np.zeros((0, len(ins) + nu)),
                        np.zeros((len(outs) + ny, 0)),
                        np.block([[np.zeros((len(outs), len(ins))), D12],
                                  [D21, np.zeros((ny, nu))]]),
                        w + list(design.u), z + list(design.y), (), f"{design.name}:{self.name}")
        static = Plant(system, w, design.u, z, design.y)
        p = channel_plant(static, w, z, requirement=self.name, output_weight=self.weight,
                          scale=1.0 / self.bound, w_names=w, z_names=z)
        return (Channel(self.name, self.name, p),)

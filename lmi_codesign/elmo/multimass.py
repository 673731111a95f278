"""Several payload masses in one tuning problem: the robust co-design of one controller.

:class:`MassCopy` turns a requirement into its channels with the payload mass closed at a given
value, on the *open* design plant (the LFR in the mass): a problem with copies at 60, 65 and
70 kg tunes one controller whose objective is the worst of the three (a multi-model design;
Apkarian & Noll, "Nonsmooth H-infinity synthesis", IEEE TAC 51(1), 2006, discuss such
multi-model objectives as a max of channels). Between the grid masses nothing is proven by the
tuning: the robust certificate over the interval (:mod:`.robust`) does that.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..plants import Plant
from ..requirements import Channel, Requirement
from ..synthesis.channels import design_plant

__all__ = ["MassCopy", "mass_tag"]


def mass_tag(mass: float) -> str:
    """The channel-name suffix of a mass copy: ``"@65kg"``."""
    return f"@{mass:g}kg"


@dataclass(frozen=True, eq=False)
class MassCopy(Requirement):
    """``requirement`` on the design plant with the parameter closed at ``value``.

    Parameters
    ----------
    requirement : Requirement
    plant : Plant
        The user's plant with the parameter open (the design plant is rebuilt from it, so the
        ``design`` argument of :meth:`channels` -- closed at the problem's fixed value -- is
        not used).
    parameter : str
    value : float
        Physical value (kg for the payload mass).
    """

    requirement: Requirement
    plant: Plant
    parameter: str
    value: float
    name: str = ""

    def __post_init__(self) -> None:
        if not self.name:
            object.__setattr__(self, "name", self.requirement.name + mass_tag(self.value))

    def channels(self, design: Plant, structure: Any) -> tuple[Channel, ...]:
        d = design_plant(self.plant, structure, {self.parameter: float(self.value)})
        return tuple(Channel(c.name + mass_tag(self.value), self.name, c.plant)
                     for c in self.requirement.channels(d, structure))

    def describe(self) -> str:
        return f"{self.requirement.describe()} at {self.parameter} = {self.value:g}"
